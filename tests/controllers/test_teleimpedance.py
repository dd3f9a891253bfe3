"""The teleimpedance controller: contract, modes, bumpless switching, safety, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.disturbance import DisturbanceParams
from controllers.errors import ParameterError
from controllers.hand_impedance import output_stiffness
from controllers.interfaces import ActuatorLimits, ControlFrame, HandController
from controllers.teleimpedance import MODES, TeleimpedanceController

#: The SoftHand's limits (docs/model.md): 2.165 A, N K_t = 0.924 Nm/A, travel 0..5.5 rad.
LIMITS = ActuatorLimits(np.array([2.0 / 0.924]), np.array([0.924]), np.array([[0.0, 5.5]]))
I_MAX = float(LIMITS.current_limit[0])
DIST = DisturbanceParams.eq9(k_te=0.1, q_o=0.5, n_s1=0.25, n_s2=0.35, d_1=0.04, d_2=0.03)


def frame(q: float, i: float = 0.0, t: float = 0.0, **emg: float) -> ControlFrame:
    return ControlFrame(t, 0.001, np.array([q]), np.array([i]), emg)


def started(q: float = 1.0, mode: str = "compliant", **kw) -> TeleimpedanceController:
    c = TeleimpedanceController(LIMITS, disturbance=DIST, **kw)
    c.set_mode(mode)
    c.reset(frame(q))
    return c


def test_implements_the_hand_controller_contract() -> None:
    c: HandController = started()
    assert c.name == "teleimpedance"
    cmd = c.tick(frame(1.0))
    assert cmd.motor_current.shape == (1,)
    tel = c.telemetry()
    for key in ("mode", "stiffness", "synergy_ref", "motor_q", "current_cmd", "tau_int"):
        assert key in tel
    assert all(isinstance(v, str | float | int | bool) for v in tel.values())


def test_reset_is_bumpless_from_the_measured_current() -> None:
    c = TeleimpedanceController(LIMITS, disturbance=DIST)
    c.set_mode("stiff")
    c.reset(frame(2.0, i=0.8))
    c.set_reference(c.reference)  # hold where reset placed the reference
    assert c.tick(frame(2.0, i=0.8)).motor_current[0] == pytest.approx(0.8, abs=0.005)


def test_fixed_modes_and_teleimpedance_stiffness() -> None:
    c = started()
    for mode, k in (("stiff", 40.0), ("compliant", 10.0), ("hold", 5.0), ("open", 5.0)):
        c.set_mode(mode)
        for _ in range(200):
            c.tick(frame(1.0))
        assert c.stiffness == pytest.approx(k), mode
    c.set_mode("teleimpedance")
    for _ in range(200):
        c.tick(frame(1.0, fds=0.85, edc=0.85))
    assert c.stiffness == pytest.approx(50 * 1.87 * math.tanh(0.579 * 1.7 / 2), rel=1e-9)
    for _ in range(200):
        c.tick(frame(1.0))  # missing EMG channels read as 0 -> k_min
    assert c.stiffness == 5.0


def test_mode_switches_are_rate_limited_and_within_the_current_limit() -> None:
    """Held 0.4 rad off the reference, a direct stiff <-> compliant switch would step the
    current by (40 - 10) 0.084 0.4 / 0.924 = 1.09 A; rate-limited, every per-tick change stays
    below 10 % of the limit and the current never exceeds it."""
    c = started(q=2.0, mode="compliant")
    c.set_reference(2.4)
    currents = []
    for mode in ("compliant", "stiff", "compliant", "teleimpedance", "stiff", "open", "stiff"):
        c.set_mode(mode)
        for _ in range(150):
            currents.append(c.tick(frame(2.0, fds=0.2, edc=0.9)).motor_current[0])
    di = np.abs(np.diff(currents))
    direct = output_stiffness(40.0 - 10.0) * 0.4 / 0.924
    assert direct > 1.0
    assert di.max() < 0.1 * I_MAX
    assert np.abs(currents).max() <= I_MAX


def test_current_never_exceeds_the_limit_for_large_errors() -> None:
    c = started(q=0.0, mode="stiff")
    c.set_reference(5.5)
    cmds = [c.tick(frame(0.0)).motor_current[0] for _ in range(500)]
    assert max(cmds) == pytest.approx(I_MAX)
    assert c.telemetry()["saturated"] is True


@pytest.mark.parametrize("kind", ["hold", "open"])
def test_safe_state_reaches_min_stiffness_within_100_ms(kind: str) -> None:
    c = started(q=2.0, mode="stiff")
    c.set_reference(3.5)
    for _ in range(300):
        c.tick(frame(2.0))
    c.set_safe(kind)
    for _ in range(100):  # 100 ms
        c.tick(frame(2.0))
    assert c.stiffness == 5.0
    assert c.reference == pytest.approx(2.0 if kind == "hold" else 0.0, abs=1e-9)
    assert c.mode == kind


def test_bad_mode_and_safe_state_name_the_choices() -> None:
    c = started()
    with pytest.raises(ParameterError, match=r"mode must be one of \('stiff', 'compliant'"):
        c.set_mode("floppy")
    with pytest.raises(ParameterError, match=r"safe state must be one of \('open', 'hold'\)"):
        c.set_safe("stiff")
    assert c.mode == "compliant" and set(MODES) >= {"stiff", "compliant", "teleimpedance"}


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"k_stiff": 60.0}, r"k_stiff must be finite and in \[5.0, 50.0\]"),
        ({"k_compliant": 2.0}, r"k_compliant must be finite and in \[5.0, 50.0\]"),
        ({"observer_cutoff": -1.0}, r"cutoff \(lambda\) must be in \(0, 5000\]"),
        ({"damping_ratio": math.nan}, "damping_ratio"),
        ({"b_q": -1.0}, "b_q"),
        ({"gain": 1.0}, "unknown parameter 'gain'"),
    ],
)
def test_bad_params_are_rejected_and_the_state_kept(changes: dict, match: str) -> None:
    c = started(mode="stiff")
    for _ in range(50):
        c.tick(frame(1.0))
    before = (c.params, c.stiffness, c.reference, c.telemetry()["current_cmd"])
    with pytest.raises(ParameterError, match=match):
        c.set_params(**changes)
    assert (c.params, c.stiffness, c.reference, c.telemetry()["current_cmd"]) == before


def test_set_params_retunes_live() -> None:
    c = started(mode="stiff")
    c.set_params(k_stiff=45.0, observer_cutoff=30.0, damping_ratio=0.9)
    for _ in range(100):
        c.tick(frame(1.0))
    assert c.stiffness == 45.0
    assert c.observer.params.cutoff == 30.0


@pytest.mark.parametrize(
    ("emg", "field"),
    [
        ({"fds": 1.3}, "fds"),
        ({"edc": -0.2}, "edc"),
        ({"fds": math.nan}, "fds"),
        ({"edc": math.inf}, "edc"),
    ],
)
def test_bad_emg_is_rejected_keeping_the_last_valid_activation(emg: dict, field: str) -> None:
    c = started(mode="teleimpedance")
    for _ in range(200):
        c.tick(frame(1.0, fds=0.6, edc=0.6))
    k = c.stiffness
    cmd = c.tick(frame(1.0, **{"fds": 0.6, "edc": 0.6, **emg}))
    assert abs(cmd.motor_current[0]) <= I_MAX
    assert isinstance(c.last_error, ParameterError)
    assert f"frame.emg['{field}'] must be finite and in [0, 1]" in str(c.last_error)
    assert (c.telemetry()["fds"], c.telemetry()["edc"]) == (0.6, 0.6)
    assert c.stiffness == k and c.rejected_inputs == 1


def test_non_finite_motor_reading_raises_before_any_state_change() -> None:
    c = started(mode="stiff")
    c.tick(frame(1.0))
    tel = dict(c.telemetry())
    with pytest.raises(ParameterError, match="motor_angle and frame.motor_current must be finite"):
        c.tick(frame(math.nan))
    assert dict(c.telemetry()) == tel


def test_reference_override_is_validated() -> None:
    c = started()
    with pytest.raises(ParameterError, match=r"q_ref must be finite and in \[0.0, 5.5\]"):
        c.set_reference(6.0)
