"""Mechanotactile cuff (001 §5.1, eq 12): step response against the closed-loop model,
force range, eq 12 reference, bad parameters.

Model (see controllers/haptics/cuff.py): m x'' + (D_el + c_t) x' + (K_el + k_t) x = K_el dx_load
with dx_load = F_des / K_el, so the tissue force settles at F_ss = F_des k_t / (k_t + K_el),
wn = sqrt((K_el + k_t) / m) and, for zeta = 1, x(t) = x_ss (1 - (1 + wn t) e^(-wn t)): its
10-90 % rise time is (3.8897 - 0.5318) / wn = 3.358 / wn; for zeta < 1 the overshoot is
exp(-pi zeta / sqrt(1 - zeta^2)).
"""

from __future__ import annotations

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


def test_underdamped_overshoot_matches_model():
    p = CuffParams(zeta=0.5)
    f = step_response(p, 8.0)
    f_ss = 8.0 * p.steady_state_ratio
    expected = math.exp(-math.pi * 0.5 / math.sqrt(1 - 0.25))  # 16.3 %
    assert np.max(f) / f_ss - 1.0 == pytest.approx(expected, abs=0.02)


def test_eq12_reference_and_pressure():
    p = CuffParams()
    cuff = Cuff(p, DT)
    cuff.step(1.0, 2000)
    assert cuff.dx_load == pytest.approx(p.a_cuff * 1.0 / p.k_el)  # 001 eq 12
    assert cuff.pressure_kpa == pytest.approx(cuff.force / p.pad_area / 1000.0)
    assert cuff.current == pytest.approx(cuff.force / p.force_per_amp, rel=0.01)


@pytest.mark.parametrize("tau", [1e3, 1e12, -1e12, float("inf"), float("-inf")])
def test_force_stays_in_0_14_newton(tau):
    p = CuffParams(a_cuff=1000.0, zeta=0.3)  # as aggressive as the parameters allow
    cuff = Cuff(p, DT)
    forces = []
    for k in range(4000):
        sign = 1.0 if (k // 200) % 2 == 0 else -1.0  # bang-bang: worst case for overshoot
        tau_k = min(max(sign * tau, -1e300), 1e300)
        forces.append(cuff.step(tau_k, 1))
        assert abs(cuff.current) <= p.current_limit + 1e-12
    assert 0.0 <= min(forces) and max(forces) <= 14.0
    if tau > 0:
        assert max(forces) > 13.0  # it does reach the top of the range


def test_negative_torque_gives_no_force():
    cuff = Cuff(CuffParams(), DT)
    assert cuff.step(-5.0, 2000) == 0.0


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("f_max", 20.0, "[0.0, 14.0] N"),
        ("k_el", float("nan"), "cuff.k_el"),
        ("a_cuff", -1.0, "cuff.a_cuff"),
        ("pad_area", 0.0, "m^2"),
    ],
)
def test_bad_parameters(field, value, fragment):
    with pytest.raises(ParameterError, match=None) as err:
        Cuff(CuffParams(**{field: value}), DT)
    assert fragment in str(err.value)
