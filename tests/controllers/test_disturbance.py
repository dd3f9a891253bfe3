"""Hand disturbance model (001 eq 9) and its least-squares identification."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.disturbance import (
    DisturbanceModel,
    DisturbanceParams,
    fit_disturbance,
    load_disturbance,
    save_disturbance,
)
from controllers.errors import ParameterError

TRUE = DisturbanceParams(
    q_o=0.5,
    knots=(2.0, 3.2),
    k_close=(0.14, 0.15, 0.28),
    k_open=(0.07, 0.08, 0.14),
    c_close=0.01,
    c_open=-0.01,
    d_close=0.04,
    d_open=0.03,
)


def sweep_samples(params: DisturbanceParams, noise: float, seed: int = 0):
    """Constant-velocity sweeps at +-0.8 and +-1.6 rad/s over [0.2, 4.3] rad."""
    rng = np.random.default_rng(seed)
    model = DisturbanceModel(params)
    q = np.tile(np.linspace(0.2, 4.3, 2000), 4)
    qd = np.repeat([0.8, -0.8, 1.6, -1.6], 2000)
    tau = np.array([model.torque(a, b) for a, b in zip(q, qd, strict=True)])
    return q, qd, tau + noise * rng.standard_normal(q.size)


def test_eq9_form_and_direction_blend() -> None:
    p = DisturbanceParams.eq9(k_te=0.1, q_o=0.5, n_s1=0.25, n_s2=0.35, d_1=0.04, d_2=0.03)
    m = DisturbanceModel(p)
    # far from qd = 0 the blend is one branch of eq 9
    assert m.torque(2.5, 2.0) == pytest.approx(1.25 * 0.1 * 2.0 + 0.04 * 2.0, rel=1e-6)
    assert m.torque(2.5, -2.0) == pytest.approx(0.65 * 0.1 * 2.0 - 0.03 * 2.0, rel=1e-6)
    assert m.torque(0.3, 2.0) == pytest.approx(0.08, rel=1e-6)  # tendon slack below q_o
    # at rest the average, and continuous through qd = 0
    assert m.torque(2.5, 0.0) == pytest.approx(0.5 * (1.25 + 0.65) * 0.2)
    assert abs(m.torque(2.5, 1e-4) - m.torque(2.5, -1e-4)) < 1e-3
    assert p.coulomb_ratio == pytest.approx(1.25 / 0.65)


def test_piecewise_elastic_torque_is_continuous() -> None:
    m = DisturbanceModel(TRUE)
    for b in TRUE.knots:
        lo, hi = m.elastic(b - 1e-9), m.elastic(b + 1e-9)
        assert lo == pytest.approx(hi, abs=1e-8)
    tc, to = m.elastic(4.0)
    assert tc == pytest.approx(0.14 * 1.5 + 0.15 * 1.2 + 0.28 * 0.8)
    assert to == pytest.approx(0.07 * 1.5 + 0.08 * 1.2 + 0.14 * 0.8)


def test_least_squares_recovers_the_parameters() -> None:
    """With 5 mNm noise and the model's own structure the fit is exact to < 2 %."""
    q, qd, tau = sweep_samples(TRUE, noise=0.005)
    fit = fit_disturbance(q, qd, tau, q_o=TRUE.q_o, knots=TRUE.knots)
    p = fit.params
    assert np.allclose(p.k_close, TRUE.k_close, rtol=0.02)
    assert np.allclose(p.k_open, TRUE.k_open, rtol=0.02)
    assert p.d_close == pytest.approx(0.04, rel=0.02)
    assert p.d_open == pytest.approx(0.03, rel=0.02)
    assert p.c_close == pytest.approx(0.01, abs=0.001)
    assert p.c_open == pytest.approx(-0.01, abs=0.001)
    assert fit.close.rms == pytest.approx(0.005, rel=0.1)
    assert fit.close.r2 > 0.99 and fit.open.r2 > 0.98


def test_fit_needs_both_directions_and_finite_data() -> None:
    q, qd, tau = sweep_samples(TRUE, 0.0)
    with pytest.raises(ParameterError, match="open: need"):
        fit_disturbance(q[qd > 0], qd[qd > 0], tau[qd > 0])
    tau[3] = np.nan
    with pytest.raises(ParameterError, match="finite"):
        fit_disturbance(q, qd, tau)


def test_json_round_trip(tmp_path) -> None:
    path = tmp_path / "hand.json"
    save_disturbance(TRUE, path)
    assert load_disturbance(path) == TRUE
    path.write_text('{"q_o": 0.0, "k_close": [0.1, 0.2], "k_open": [0.1]}')
    with pytest.raises(ParameterError, match="k_close must have len"):
        load_disturbance(path)
    path.write_text("not json")
    with pytest.raises(ParameterError, match="invalid JSON"):
        load_disturbance(path)


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"knots": (0.2,)}, "knots"), ({"d_close": -0.1}, "d_close"), ({"v_smooth": 0.0}, "v_smooth")],
)
def test_bad_params_name_the_field(changes: dict, field: str) -> None:
    bad = DisturbanceParams(**{**vars(TRUE), **changes})
    with pytest.raises(ParameterError, match=field):
        DisturbanceModel(bad)
