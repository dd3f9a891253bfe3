"""Declaration of the 001 teleimpedance controller (``controllers/teleimpedance.py``).

Ranges are those ``TeleimpedanceParams.validate`` enforces (some narrowed to what an operator
may sensibly set live); defaults are the dataclass defaults, whose sources are cited there. The
builder takes the inertia and gear ratio of motor 0 from the hand's motor constants, so no
SoftHand number is a default of the hosted controller.
"""

from __future__ import annotations

from typing import Any

from controllers.declaration import ControllerSpec, LawSpec, ParamSpec, SignalSpec
from controllers.errors import ParameterError
from controllers.grip_spec import GripSpec
from controllers.hand_impedance import ImpedanceParams
from controllers.interfaces import ActuatorLimits
from controllers.synergy import SynergyParams
from controllers.teleimpedance import MODES, TeleimpedanceController, TeleimpedanceParams

_P = TeleimpedanceParams()
_I = ImpedanceParams()
_S = SynergyParams()
K = "paper Nm/rad"

PARAMS = (
    ParamSpec("k_stiff", _P.k_stiff, 5.0, 50.0, K, "stiffness of mode stiff (001 Fig. 8: 40)"),
    ParamSpec("k_compliant", _P.k_compliant, 5.0, 50.0, K, "stiffness of mode compliant (10)"),
    ParamSpec("k_rate", _P.k_rate, 1.0, 1e6, K + "/s", "largest stiffness change (bumpless)"),
    ParamSpec("ref_rate", _P.ref_rate, 0.01, 1e6, "rad/s", "largest reference speed", panel=False),
    ParamSpec(
        "safe_time", _P.safe_time, 1e-3, 1.0, "s", "time to reach a safety state", panel=False
    ),
    ParamSpec(
        "q_closed", _P.q_closed, 0.1, 10.0, "rad", "motor angle of the free closure", panel=False
    ),
    ParamSpec("damping_ratio", _I.damping_ratio, 0.0, 3.0, "-", "impedance damping ratio"),
    ParamSpec(
        "velocity_cutoff", _I.velocity_cutoff, 1.0, 1000.0, "Hz", "velocity filter", panel=False
    ),
    ParamSpec("observer_cutoff", _P.observer_cutoff, 0.1, 5000.0, "rad/s", "observer lambda"),
    ParamSpec(
        "ff_velocity_cutoff",
        _P.ff_velocity_cutoff,
        0.1,
        1000.0,
        "Hz",
        "ff velocity LP",
        panel=False,
    ),
    ParamSpec(
        "a_q", _S.a_q, 0.0, 10.0, "-", "postural drive gain a_q (001 Fig. 8: 1)", panel=False
    ),
    ParamSpec(
        "b_q", _S.b_q, 0.0, 100.0, "-", "postural drive slope b_q (001 Fig. 8: 5.03)", panel=False
    ),
    ParamSpec(
        "a_k", _S.a_k, 0.0, 10.0, "-", "stiffness synergy gain a_k (001 Fig. 8: 1.87)", panel=False
    ),
    ParamSpec(
        "b_k", _S.b_k, 0.0, 100.0, "-", "stiffness synergy slope b_k (001: 0.579)", panel=False
    ),
    ParamSpec("k_min", _S.k_min, 5.0, 50.0, K, "lowest stiffness (001: 5)", panel=False),
    ParamSpec("k_max", _S.k_max, 5.0, 50.0, K, "highest stiffness (001: 50)", panel=False),
    ParamSpec(
        "c", _S.c, 1e-3, 100.0, "s", "synergy damping time constant (001 eq 2-3)", panel=False
    ),
)

TELEMETRY = (
    SignalSpec("mode", "", "active mode (a safety state while the watchdog holds)"),
    SignalSpec("stiffness", K, "commanded stiffness K after the rate limit"),
    SignalSpec("stiffness_emg", K, "stiffness from the EMG synergy (001 eq 5)"),
    SignalSpec("synergy_ref", "-", "normalised closure q_s of the postural synergy [0, 1]"),
    SignalSpec("motor_ref", "rad", "motor reference q_ref after the rate limit"),
    SignalSpec("motor_q", "rad", "encoder angle"),
    SignalSpec("motor_qd", "rad/s", "filtered motor velocity"),
    SignalSpec("current_cmd", "A", "commanded current"),
    SignalSpec("saturated", "", "the current command hit the limit"),
    SignalSpec("tau_int", "Nm", "observed interaction torque at the output shaft (001 eq 11)"),
    SignalSpec("tau_model", "Nm", "disturbance-model torque (001 eq 9)"),
    SignalSpec("delta", "-", "postural drive of the synergy"),
    SignalSpec("fds", "-", "flexor activation used [0, 1]"),
    SignalSpec("edc", "-", "extensor activation used [0, 1]"),
    SignalSpec("rejected_inputs", "-", "count of rejected EMG frames"),
)


#: The synergy laws (controllers/synergy.py), as the console displays them.
LAWS = (
    LawSpec(
        "stiffness",
        "K = clamp({k_max}·{a_k}·tanh({b_k}·({emg.fds}+{emg.edc})/2), {k_min}, {k_max})",
        "stiffness_emg",
        K,
        "001 eq 5",
    ),
    LawSpec(
        "postural drive",
        "δ = {a_q}·tanh({b_q}·({emg.fds}−{emg.edc})/2)",
        "delta",
        "-",
        "001 eq 4",
    ),
)


def build(limits: ActuatorLimits, disturbance: Any, dt: float) -> TeleimpedanceController:
    """The controller on motor 0 of `limits`, with that motor's inertia and gear ratio."""
    if limits.inertia is None or limits.gear_ratio is None:
        raise ParameterError("teleimpedance needs the motor's inertia and gear ratio in limits")
    return TeleimpedanceController(limits, None, disturbance, dt)  # params from `limits`


SPEC = ControllerSpec(
    name="teleimpedance",
    description="001 EMG teleimpedance: postural synergy + stiffness from co-contraction, "
    "impedance loop with feed-forward, interaction-torque observer (one motor)",
    modes=MODES,
    default_mode="teleimpedance",
    params=PARAMS,
    inputs=("emg:fds", "emg:edc"),
    sensors=("motor_angle", "motor_current"),
    telemetry=TELEMETRY,
    safe_action="stiffness ramps to k_min within the watchdog ramp; 'hold' also holds the "
    "angle, 'open' opens the hand",
    motors=(1, 1),
    build=build,
    uses_disturbance_model=True,
    laws=LAWS,
    grip=GripSpec(doc="FDS activation g, EDC 0 (the postural synergy closes, 001 eq 4)"),
)
