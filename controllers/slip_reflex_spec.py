"""Declaration of the 000 slip-prevention reflex controller (``controllers/slip_reflex.py``).

Parameters are ``controllers.slip_reflex_params.parameter_table()`` (name, default, range,
unit, doc; sources in docs/slip_reflex.md) plus the friction coefficients and the safety
margin of the slippage index (``controllers.slippage.SlippageParams``), which a Slide phase
estimate sets. Hosted by the engine, I_FF follows the operator's co-contraction
(``i_ff_source = "emg"``: I_FF = i_ff_emg_max clip(K_s, 0, 1), K_s of 001 eq 5), so the EMG
sliders or stream grasp and release the object; the reflex arms by itself once a sensed
fingertip touches and the grasp has settled (``auto_arm``, before or at lift-off). The
builder takes the inertia and gear ratio of motor 0 from the hand's motor constants.
"""

from __future__ import annotations

from typing import Any

from controllers.declaration import ControllerSpec, LawSpec, ParamSpec, SignalSpec
from controllers.errors import ParameterError
from controllers.grip_spec import GripSpec
from controllers.hand_impedance import ImpedanceParams
from controllers.interfaces import ActuatorLimits
from controllers.slip_reflex import MODES, SlipReflexController
from controllers.slip_reflex_params import SlipReflexParams, parameter_table
from controllers.slippage import SENSED_FINGERS, SlippageParams

K = "paper Nm/rad"
_S = SlippageParams()

#: Gains offered in the console's gain panel (the others are settable by command).
PANEL = ("i_ff_emg_max", "c_f", "c_p", "k_pose", "c_i", "c_i_bar", "k_impedance", "mu_t", "mu_r")
_UNITS = {"Nm/rad": K, "Nm/rad/N": K + "/N"}

PARAMS = tuple(
    ParamSpec(name, default, lo, hi, _UNITS.get(unit, unit), doc, panel=name in PANEL)
    for name, default, lo, hi, unit, doc in parameter_table()
) + (
    ParamSpec("mu_t", _S.mu_t, 0.01, 5.0, "-", "translational friction mu_T (000 eq 2)"),
    ParamSpec("mu_r", _S.mu_r, 1e-5, 0.1, "m", "rotational friction mu_R (000 eq 2)"),
    ParamSpec(
        "safety_margin", _S.safety_margin, 0.0, 2.0, "-", "margin m of S_i; 0 = eq 2", panel=False
    ),
    ParamSpec(
        "contact_force", _S.contact_force, 0.0, 50.0, "N", "S_i = 0 below this F_n", panel=False
    ),
)

#: Published values. Order matters to the console: it plots the first four scalars with a
#: unit on one axis (``web_ui/plots.py``), so those are S_w, S_thumb, S_middle [N] and I_FF [A].
TELEMETRY = (
    SignalSpec("mode", "", "active mode (a safety state while the watchdog holds)"),
    SignalSpec("reflex", "", "reflex mode (baseline, current, pose, impedance)"),
    SignalSpec("armed", "", "the reflex acts (armed at grasp settle or by arm())"),
    SignalSpec("s_w", "N", "worst-case slippage index S_w = max(S_1, S_3, 0) (000 eq 3)"),
    *(
        SignalSpec(f"s_{f}", "N", f"slippage index S_i of the {f} tip (000 eq 2)")
        for f in SENSED_FINGERS
    ),
    SignalSpec("i_ff", "A", "feed-forward grasp current I_FF"),
    SignalSpec("delta_i", "A", "Current reflex increment dI_d = c_F S_w (000 eq 4)"),
    SignalSpec("stiffness", K, "K of the impedance term; 0 when current controlled"),
    SignalSpec("delta_k", K, "Impedance reflex stiffness increment dK (000 eq 11)"),
    SignalSpec("delta_q", "rad", "reflex pose increment dq_d (000 eq 10, 11)"),
    SignalSpec("motor_ref", "rad", "q_d = q_0 + dq_d (the measured angle when current driven)"),
    SignalSpec("mu_t", "-", "translational friction coefficient in use"),
    SignalSpec("mu_r", "m", "rotational friction coefficient in use"),
    SignalSpec("s_reflex", "N", "S_w after slip_cutoff, the reflex input"),
    SignalSpec("current_carried", "A", "command step of a mode switch, ramping out"),
    SignalSpec("motor_q", "rad", "encoder angle"),
    SignalSpec("motor_qd", "rad/s", "filtered motor velocity"),
    SignalSpec("current_cmd", "A", "commanded current"),
    SignalSpec("current_impedance", "A", "current of the impedance term (pose, impedance)"),
    SignalSpec("tau_ff", "Nm", "disturbance-model feed-forward change since arming"),
    SignalSpec("saturated", "", "the current command hit the limit"),
    SignalSpec("fds", "-", "flexor activation used [0, 1]"),
    SignalSpec("edc", "-", "extensor activation used [0, 1]"),
    SignalSpec("rejected_inputs", "-", "count of rejected EMG frames"),
)


def build(limits: ActuatorLimits, disturbance: Any, dt: float) -> SlipReflexController:
    """The reflex on motor 0 of `limits` (that motor's inertia and gear ratio in the
    impedance term), with the hand's disturbance model as feed-forward and I_FF from the
    operator's EMG."""
    if limits.inertia is None or limits.gear_ratio is None:
        raise ParameterError("slip_reflex needs the motor's inertia and gear ratio in limits")
    imp = ImpedanceParams(inertia=float(limits.inertia[0]), gear_ratio=float(limits.gear_ratio[0]))
    params = SlipReflexParams(i_ff_source="emg", impedance=imp)
    return SlipReflexController(limits, params, disturbance, dt)


SPEC = ControllerSpec(
    name="slip_reflex",
    description="000 slip-prevention reflexes: feed-forward grasp current I_FF (from the "
    "co-contraction) plus a Current, Pose or Impedance reflex on the fingertip slippage index "
    "(one motor, thumb and middle F/T)",
    modes=MODES,
    default_mode="impedance",
    params=PARAMS,
    inputs=("emg:fds", "emg:edc"),
    sensors=("motor_angle", "motor_current", "tip_force", "tip_contact"),
    telemetry=TELEMETRY,
    safe_action="I_FF is frozen and the reflex keeps acting on the fingertip sensors "
    "(actions min_stiffness and hold: a stale operator never loosens the grasp); 'open' "
    "releases the reflex and ramps the current to 0 within the watchdog ramp",
    motors=(1, 1),
    build=build,
    uses_disturbance_model=True,
    laws=(
        LawSpec("current reflex", "ΔI_d = {c_f}·S_w", "delta_i", "A", "000 eq 4"),
        LawSpec("pose reflex", "Δq_d = {c_p}·S_w,  K = {k_pose}", "delta_q", "rad", "000 eq 10"),
        LawSpec(
            "impedance reflex",
            "Δq_d = {c_i}·S_w,  K = {k_impedance} + ΔK,  ΔK = {c_i_bar}·S_w",
            "delta_k",
            K,
            "000 eq 11",
        ),
    ),
    grip=GripSpec(
        close_emg=(("fds", 2.5), ("edc", 2.5)),
        open_emg=(),
        open_mode="open",
        doc="FDS = EDC = 2.5·g: I_FF = i_ff_emg_max·K_s(5·g) (001 eq 5), 1.05 A at g = 0.2 (the "
        "current teleimpedance holds a block with at FDS 0.2), 1.95 A from g = 0.4; opened by "
        "mode open (I_FF cannot be negative)",
    ),
)
