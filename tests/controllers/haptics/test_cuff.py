"""Mechanotactile cuff (001 §5.1, eq 12): step response against the closed-loop model,
force range, eq 12 reference, bad parameters.

Model (see controllers/haptics/cuff.py): m x'' + (D_el + c_t) x' + (K_el + k_t) x = K_el dx_load
with dx_load = F_des / K_el, so the tissue force settles at F_ss = F_des k_t / (k_t + K_el),
wn = sqrt((K_el + k_t) / m) and, for zeta = 1, x(t) = x_ss (1 - (1 + wn t) e^(-wn t)): its
10-90 % rise time is (3.8897 - 0.5318) / wn = 3.358 / wn; zeta < 1 (which would overshoot
the arm's force range) is not allowed.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.haptics.cuff import Cuff, CuffParams

DT = 0.0005


def step_response(p: CuffParams, f_des: float, seconds: float = 1.0) -> np.ndarray:
    cuff = Cuff(p, DT)
    tau = f_des / p.a_cuff
    return np.array([cuff.step(tau, 1) for _ in range(int(seconds / DT))])


def rise_time(force: np.ndarray, final: float) -> float:
    t10 = np.argmax(force >= 0.1 * final)
    t90 = np.argmax(force >= 0.9 * final)
    return (t90 - t10) * DT


def test_critically_damped_roots_give_3_358():
    """(1 + u) e^-u = 0.9 at u = 0.5318 and = 0.1 at u = 3.8897."""
    for u, level in ((0.5318, 0.9), (3.8897, 0.1)):
        assert (1 + u) * math.exp(-u) == pytest.approx(level, abs=1e-4)


def test_step_steady_state_and_rise_time_match_model():
    p = CuffParams()
    f = step_response(p, 10.0)
    f_ss = 10.0 * p.tissue_k / (p.tissue_k + p.k_el)
    assert f[-1] == pytest.approx(f_ss, rel=0.005)
    tr = rise_time(f, f_ss)
    assert tr == pytest.approx(3.358 / p.natural_frequency, rel=0.05)
    assert 0.03 < tr < 0.15  # a realistic cuff: tens of milliseconds (docs/haptics.md)
    assert np.max(f) <= f_ss * 1.01  # zeta = 1: no overshoot


def test_overdamped_step_matches_model():
    """zeta = 2: x(t) = x_ss (1 - (p2 e^(-p1 t) - p1 e^(-p2 t)) / (p2 - p1)), poles
    p = wn (zeta -+ sqrt(zeta^2 - 1)); the tissue force k x + c x' follows it (no overshoot)."""
    p = CuffParams(zeta=2.0)
    f = step_response(p, 8.0, seconds=1.5)
    wn, z = p.natural_frequency, 2.0
    p1, p2 = wn * (z - math.sqrt(z * z - 1)), wn * (z + math.sqrt(z * z - 1))
    t = (np.arange(f.size) + 1) * DT
    x_ss = 8.0 / (p.k_el + p.tissue_k)
    x = x_ss * (1 - (p2 * np.exp(-p1 * t) - p1 * np.exp(-p2 * t)) / (p2 - p1))
    v = x_ss * p1 * p2 * (np.exp(-p1 * t) - np.exp(-p2 * t)) / (p2 - p1)
    model = p.tissue_k * x + p.tissue_c * v
    # semi-implicit Euler at wn dt = 0.02: errors of order wn dt of the force
    assert np.max(np.abs(f - model)) < 0.02 * 8.0
    assert np.max(f) <= 8.0 * p.steady_state_ratio + 1e-9


def test_eq12_reference_and_pressure():
    p = CuffParams()
    cuff = Cuff(p, DT)
    cuff.step(1.0, 2000)
    assert cuff.dx_load == pytest.approx(p.a_cuff * 1.0 / p.k_el)  # 001 eq 12
    assert cuff.pressure_kpa == pytest.approx(cuff.force / p.pad_area / 1000.0)
    assert cuff.current == pytest.approx(cuff.force / p.force_per_amp, rel=0.01)


#: Corners of the allowed parameter box that shape the force response (others at defaults).
CORNERS = [
    dict(
        zip(("zeta", "tissue_k", "tissue_k3", "tissue_c", "k_el", "current_limit"), v, strict=True)
    )
    for v in itertools.product(
        (1.0, 5.0), (500.0, 5e4), (0.0, 1e9), (0.0, 100.0), (1.0, 200.0, 1e5), (1.0, 20.0)
    )
]


def _allowed(kw: dict) -> CuffParams | None:
    try:
        p = CuffParams(a_cuff=1000.0, **kw)  # as aggressive as the gain allows
        Cuff(p, DT)
    except ParameterError:
        return None
    return p


@pytest.mark.parametrize("kw", [k for k in CORNERS if _allowed(k)], ids=str)
def test_physical_force_stays_in_0_14_newton_for_every_allowed_parameter(kw):
    """The physical tissue force k x + k3 x^3 + c v (from the cuff's state, not the reported
    number) under steps and bang-bang torques at 5-500 ms half-periods, with the motor
    switched off and on again, never leaves [0, 14] N."""
    p = _allowed(kw)
    assert p is not None
    worst = 0.0
    for half in (10, 40, 100, 200, 1000):  # half-periods in physics steps (5 ms ... 0.5 s)
        cuff = Cuff(p, DT)
        for k in range(4000 // half):
            tau = (1e12, -1e12, 1e12, 1e12)[k % 4]
            for _ in range(half // 10):
                cuff.step(tau, 10, enabled=k % 7 != 6)
                x, v = cuff.x, cuff.v
                f_t = p.tissue_k * x + p.tissue_k3 * x**3 + p.tissue_c * v if x > 0 else 0.0
                assert -1e-9 <= max(f_t, 0.0) == pytest.approx(cuff.force, abs=1e-12)
                worst = max(worst, f_t)
                assert abs(cuff.current) <= p.current_limit + 1e-12
    assert 0.0 < worst <= p.f_max + 1e-9


@pytest.mark.parametrize("tau", [1e3, 1e12, -1e12, float("inf"), float("-inf")])
def test_force_stays_in_0_14_newton(tau):
    p = CuffParams(a_cuff=1000.0)  # the defaults, with the largest gain
    cuff = Cuff(p, DT)
    forces = []
    for k in range(4000):
        sign = 1.0 if (k // 200) % 2 == 0 else -1.0  # bang-bang: worst case for overshoot
        tau_k = min(max(sign * tau, -1e300), 1e300)
        forces.append(cuff.step(tau_k, 1))
        assert abs(cuff.current) <= p.current_limit + 1e-12
    assert 0.0 <= min(forces) and max(forces) <= 14.0
    if tau > 0:
        # it does approach the top, F_max k_t / (k_t + K_el) = 13.3 N (100 ms half-periods)
        assert max(forces) > 0.9 * p.f_max * p.steady_state_ratio


def test_force_per_newton_metre_of_interaction_torque():
    """Calibration: the steady belt force per Nm of tau_int is a_cuff k_t / (k_t + K_el)
    = 7 x 4000 / 4200 = 6.67 N/Nm with the defaults (001 eq 12 with the tissue in series),
    linear up to F_max / a_cuff = 2 Nm."""
    p = CuffParams()
    assert p.a_cuff * p.steady_state_ratio == pytest.approx(6.667, abs=1e-3)
    for tau in (0.25, 0.5, 1.0, 1.9):
        cuff = Cuff(p, DT)
        cuff.step(tau, 4000)  # 2 s: settled (74 ms rise)
        assert cuff.force / tau == pytest.approx(6.667, rel=0.005)
    cuff = Cuff(p, DT)
    cuff.step(3.0, 4000)  # beyond 2 Nm: F_des clamped at 14 N
    assert cuff.force == pytest.approx(14.0 * p.steady_state_ratio, rel=0.005)


def test_negative_torque_gives_no_force():
    cuff = Cuff(CuffParams(), DT)
    assert cuff.step(-5.0, 2000) == 0.0


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("f_max", 20.0, "[0.0, 14.0] N"),
        ("zeta", 0.5, "cuff.zeta"),  # < 1 overshoots: not allowed
        ("tissue_k3", 1e10, "cuff.tissue_k3"),
        ("tissue_c", 100.0, "overshoot"),  # c_t wn = 4500 N/m > k_t
        ("k_el", float("nan"), "cuff.k_el"),
        ("a_cuff", -1.0, "cuff.a_cuff"),
        ("pad_area", 0.0, "m^2"),
    ],
)
def test_bad_parameters(field, value, fragment):
    with pytest.raises(ParameterError, match=None) as err:
        Cuff(CuffParams(**{field: value}), DT)
    assert fragment in str(err.value)
