"""Slip-prevention reflexes of the SoftHand (000 §III-B2, eq 4, 10, 11; REFERENCE §F, §C).

All modes start from the feed-forward grasp current I_FF (000: "the grasping action ... is
achieved by applying a feedforward term I_FF to the current controller"), a parameter or the
operator's EMG co-contraction through the stiffness synergy of 001 eq 5. Once the grasp has
settled (or :meth:`SlipReflexController.arm` is called, e.g. at lift-off) the reflex of the
mode acts on the worst-case slippage index S_w [N] (:mod:`controllers.slippage`)::

    baseline    I = I_FF                                       (no reflex)
    current     I = I_FF + dI_d,   d(dI_d)/dt = c_F S_w                          (000 eq 4)
    pose        I = I_FF + sat(k (q_d - q) - d qd + tau_ff) / (N K_t),  K = K_pose
                q_d = q_0 + dq_d,  d(dq_d)/dt = c_P S_w                         (000 eq 10)
    impedance   as pose with  d(dq_d)/dt = c_I S_w,  K = K_0 + dK,  d(dK)/dt = cbar_I S_w
                                                                                (000 eq 11)

q_0 is the motor angle when the reflex arms, so the impedance term starts at zero error and
the grip force grows as (K + dK) dq_d, the picture of 000 footnote 8. k, d are the output-side
gains of :class:`controllers.hand_impedance.ImpedanceLoop` (k = 0.084 K Nm/rad, damping from
the inertia). The identified disturbance model is the feed-forward of the impedance term
(000 Fig. 5b): ``tau_ff = tau_DM(q, qd_ref) - tau_DM(q_0, 0)``, the change of the hand's own
elastic and friction torque since arming (I_FF already balances it at q_0), at the filtered
reference velocity.

**Reading of "Delta".** 000 calls eq 4, 10, 11 update laws whose coefficients set "the desired
reflex speed" (footnote 6): the increments are integrated, dX/dt = c S_w, so a reflex ratchets
the grip up while the contact slips and keeps it once the slip stops (S_w = 0); the
coefficients are rates, e.g. c_F in [A/(N s)]. ``release_time`` > 0 lets the increments decay
back towards I_FF (a slow relaxation; 0 = hold them, the default).

Bounds: |I| <= the motor's current limit; 0 <= dq_d <= ``dq_max`` and q_d within the motor's
angle range; K within [``k_min``, ``k_max``] (001 §6: 5-50). While the command sits at
the current limit the increments stop integrating (no windup). Units: currents [A]; angles [rad]
encoder (output) side; K in the paper's "Nm/rad" (motor-side mNm/rad, docs/model.md);
S [N].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.disturbance import DisturbanceModel, DisturbanceParams
from controllers.errors import ParameterError
from controllers.errors import check_range as _check
from controllers.hand_impedance import ImpedanceLoop, ImpedanceParams
from controllers.interfaces import ActuatorCommand, ActuatorLimits, ControlFrame, Telemetry
from controllers.slippage import (
    SENSED_FINGERS,
    SlippageMonitor,
    SlippageParams,
    TipContact,
    contact_from_force,
)
from controllers.synergy import SynergyParams

#: Reflex modes (000 §III-B2) and the no-reflex baseline.
REFLEX_MODES: tuple[str, ...] = ("baseline", "current", "pose", "impedance")
#: Safety states of the engine's watchdog (as in controllers/teleimpedance.py).
SAFE_STATES: tuple[str, ...] = ("open", "hold")
MODES: tuple[str, ...] = REFLEX_MODES + SAFE_STATES
#: Sources of I_FF.
FF_SOURCES: tuple[str, ...] = ("param", "emg")


@dataclass(frozen=True)
class SlipFrame(ControlFrame):
    """A :class:`ControlFrame` that also carries the fingertip contact quantities from
    intrinsic contact sensing (``sim/slip_adapter.py``). Without it the controller falls back
    to :func:`controllers.slippage.contact_from_force` on ``tip_force`` (no torsion).

    Attributes:
        tip_contact: ||F_n|| [N], ||F_t|| [N], tau [Nm] by sensed finger.
    """

    tip_contact: dict[str, TipContact] = field(default_factory=dict)


#: Numeric parameters: name -> (lo, hi, unit, one-line doc). Defaults are the dataclass's.
PARAMETERS: dict[str, tuple[float, float, str, str]] = {
    "i_ff": (0.0, 5.0, "A", "feed-forward grasp current I_FF (source param)"),
    "i_ff_emg_max": (0.0, 5.0, "A", "I_FF at a stiffness synergy K_s = 1 (source emg)"),
    "i_ff_rate": (0.1, 1000.0, "A/s", "largest I_FF change per second"),
    "c_f": (0.0, 100.0, "A/(N s)", "Current reflex rate c_F (000 eq 4)"),
    "c_p": (0.0, 50.0, "rad/(N s)", "Pose reflex rate c_P (000 eq 10)"),
    "k_pose": (5.0, 50.0, "Nm/rad", "constant stiffness K of the Pose reflex"),
    "c_i": (0.0, 50.0, "rad/(N s)", "Impedance reflex pose rate c_I (000 eq 11)"),
    "c_i_bar": (0.0, 2000.0, "Nm/rad/(N s)", "Impedance reflex stiffness rate cbar_I (eq 11)"),
    "k_impedance": (5.0, 50.0, "Nm/rad", "stiffness K_0 of the Impedance reflex at arming"),
    "k_min": (5.0, 50.0, "Nm/rad", "lower stiffness bound (001 §6)"),
    "k_max": (5.0, 50.0, "Nm/rad", "upper stiffness bound (001 §6)"),
    "dq_max": (0.0, 5.0, "rad", "largest reflex reference excursion dq_d"),
    "release_time": (0.0, 600.0, "s", "decay time of the increments; 0 = hold them"),
    "settle_speed": (0.0, 10.0, "rad/s", "auto-arm: motor speed below this ..."),
    "settle_time": (0.0, 10.0, "s", "... for this long, with a sensed finger in contact"),
    "safe_time": (1e-3, 5.0, "s", "time to release the reflex (open, baseline)"),
    "ff_velocity_cutoff": (0.1, 1000.0, "Hz", "low-pass of the reference velocity (tau_ff)"),
}


@dataclass(frozen=True)
class SlipReflexParams:
    """Gains of the reflex controller (flat names are accepted by ``set_params``).

    Defaults (000 gives no numbers: "experimentally identified based on the desired reflex
    speed", footnote 6) are derived in docs/slip_reflex.md from this plant's units: the
    current limit 2.165 A (2 Nm at the output), N K_t = 0.924 Nm/A, the output stiffness
    0.084 K Nm/rad, and a reflex that adds ~0.5 A for a slip of S_w = 1 N within 0.1 s.

    Attributes:
        i_ff: I_FF when ``i_ff_source`` is ``param`` [A] (our choice 0.8: between the
            paper cup's 0.4 A and the mug's 1.5 A of docs/model.md; set per object, 000 §IV
            set it "just enough" for the sandpaper block).
        i_ff_source: ``param`` or ``emg``: I_FF = i_ff_emg_max clip(K_s, 0, 1) with K_s the
            stiffness synergy of the co-contraction FDS + EDC (001 eq 5).
        i_ff_emg_max: I_FF at K_s = 1 [A] (our choice 2.0, below the 2.165 A limit;
            co-contraction 1 gives K_s 0.53, 1.06 A).
        i_ff_rate: Rate limit of I_FF [A/s] (our choice 10: 0 -> 2 A in 0.2 s, bumpless).
        c_f: Current reflex rate c_F [A/(N s)] (our choice 5: +0.5 A in 0.1 s at S_w = 1 N).
        c_p: Pose reflex rate c_P [rad/(N s)] (our choice 2.5: at K_pose = 20, k = 1.68
            Nm/rad, it gives 4.5 A/(N s), the same reflex speed as c_F when blocked).
        k_pose: Constant K of the Pose reflex [paper Nm/rad] (our choice 20; 000 footnote 8
            compares Pose at the stiffness Impedance reaches, K_0 + dK).
        c_i: Impedance reflex pose rate c_I [rad/(N s)] (our choice = c_p).
        c_i_bar: Impedance reflex stiffness rate cbar_I [paper Nm/rad per N s] (our choice
            50: +10 in 0.2 N s of slip, from K_0 = 10 to K_pose = 20).
        k_impedance: K_0 of the Impedance reflex [paper Nm/rad] (001 Fig. 8: compliant 10).
        k_min: Lower K bound [paper Nm/rad] (001 §6: 5).
        k_max: Upper K bound [paper Nm/rad] (001 §6: 50).
        dq_max: Largest dq_d [rad] (our choice 1.5: at K = 50, 6.3 Nm, beyond the limit).
        release_time: Exponential decay time of dI_d, dq_d, dK [s] (0 = held; our default).
        auto_arm: Arm the reflex by itself once the grasp settles (else only :meth:`arm`).
        settle_speed: Auto-arm speed threshold [rad/s] (our choice 0.2: ~5 % of the free
            closing speed).
        settle_time: Auto-arm dwell [s] (our choice 0.1).
        safe_time: Time to ramp the reflex (and, for ``open``, I_FF) to zero [s].
        ff_velocity_cutoff: Low-pass of the reference velocity fed to tau_ff [Hz] (as
            controllers/teleimpedance.py: 10).
        impedance: Impedance-loop gains (inertia, damping ratio, gear ratio, feed-forward).
        slippage: Friction coefficients and gates of S_i (000 eq 2).
        synergy: Stiffness synergy a_k, b_k of 001 eq 5 (source ``emg``).
    """

    i_ff: float = 0.8
    i_ff_source: str = "param"
    i_ff_emg_max: float = 2.0
    i_ff_rate: float = 10.0
    c_f: float = 5.0
    c_p: float = 2.5
    k_pose: float = 20.0
    c_i: float = 2.5
    c_i_bar: float = 50.0
    k_impedance: float = 10.0
    k_min: float = 5.0
    k_max: float = 50.0
    dq_max: float = 1.5
    release_time: float = 0.0
    auto_arm: bool = True
    settle_speed: float = 0.2
    settle_time: float = 0.1
    safe_time: float = 0.1
    ff_velocity_cutoff: float = 10.0
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    slippage: SlippageParams = field(default_factory=SlippageParams)
    synergy: SynergyParams = field(default_factory=SynergyParams)

    def validate(self) -> None:
        for name, (lo, hi, unit, _) in PARAMETERS.items():
            _check(name, getattr(self, name), lo, hi, unit)
        _check("k_max", self.k_max, self.k_min, 50.0, "Nm/rad")
        _check("k_pose", self.k_pose, self.k_min, self.k_max, "Nm/rad")
        _check("k_impedance", self.k_impedance, self.k_min, self.k_max, "Nm/rad")
        if self.i_ff_source not in FF_SOURCES:
            raise ParameterError(
                f"i_ff_source must be one of {FF_SOURCES}, got {self.i_ff_source!r}"
            )
        if not isinstance(self.auto_arm, bool):
            raise ParameterError(f"auto_arm must be True or False, got {self.auto_arm!r}")
        self.impedance.validate()
        self.slippage.validate()
        self.synergy.validate()


def parameter_table() -> list[tuple[str, float, float, float, str, str]]:
    """(name, default, lo, hi, unit, doc) of every numeric parameter, for a registry or a
    gain panel."""
    d = SlipReflexParams()
    return [(n, float(getattr(d, n)), lo, hi, u, doc) for n, (lo, hi, u, doc) in PARAMETERS.items()]


def _replace(params: SlipReflexParams, changes: dict[str, Any]) -> SlipReflexParams:
    """`params` with flat-named changes applied (top level, impedance.*, slippage.*,
    synergy.*)."""
    groups = {
        "impedance": {f.name for f in dataclasses.fields(ImpedanceParams)},
        "slippage": {f.name for f in dataclasses.fields(SlippageParams)},
        "synergy": {f.name for f in dataclasses.fields(SynergyParams)},
    }
    top = {f.name for f in dataclasses.fields(SlipReflexParams)} - set(groups)
    out: dict[str, dict[str, Any]] = {"": {}, **{g: {} for g in groups}}
    for key, v in changes.items():
        if key in top:
            out[""][key] = v
            continue
        for g, names in groups.items():
            if key in names:
                out[g][key] = v
                break
        else:
            valid = sorted(top.union(*groups.values()))
            raise ParameterError(f"unknown parameter {key!r}; valid: {valid}")
    new = dataclasses.replace(params, **out[""])
    for g in groups:
        if out[g]:
            new = dataclasses.replace(new, **{g: dataclasses.replace(getattr(new, g), **out[g])})
    return new


class SlipReflexController:
    """HandController of 000 §III-B2 for one motor (motor 0 of `limits`).

    Args:
        limits: Actuator limits of the plant (current limit, N K_t, angle range).
        params: Reflex parameters (validated).
        disturbance: Identified hand disturbance model (001 eq 9 / 000 eq 8), the
            feed-forward of Pose and Impedance; None = no model.
        dt: Control period [s].
        fingers: Sensed fingers of the slippage index (000: thumb, middle).
    """

    name = "slip_reflex"

    def __init__(
        self,
        limits: ActuatorLimits,
        params: SlipReflexParams | None = None,
        disturbance: DisturbanceParams | None = None,
        dt: float = 0.001,
        fingers: tuple[str, ...] = SENSED_FINGERS,
    ) -> None:
        if limits.n_motors < 1:
            raise ParameterError("limits must describe at least one motor")
        _check("dt", dt, 1e-5, 0.1, "s")
        self.limits = limits
        self.dt = float(dt)
        self.i_max = float(limits.current_limit[0])
        self.kt = float(limits.torque_per_amp[0])
        self.q_min, self.q_max = (float(v) for v in limits.angle_range[0])
        self.params = params or SlipReflexParams()
        self.params.validate()
        self.disturbance = DisturbanceModel(disturbance)
        self.slip = SlippageMonitor(self.params.slippage, fingers)
        self._contacts: dict[str, TipContact] = {}
        self._build()
        self.reflex = "baseline"
        self.safe: str | None = None
        self.last_error: ParameterError | None = None
        self.rejected_inputs = 0
        self._fds = self._edc = 0.0
        self._cmd = np.zeros(limits.n_motors)
        self._clear(0.0, 0.0)

    def _build(self) -> None:
        p = self.params
        d = self.disturbance.params
        self.loop = ImpedanceLoop(
            p.impedance, self.i_max, self.kt, self.dt, min(d.d_close, d.d_open)
        )
        self._ff_a = math.exp(-2.0 * math.pi * p.ff_velocity_cutoff * self.dt)
        self._decay = math.exp(-self.dt / p.release_time) if p.release_time > 0.0 else 1.0

    def _clear(self, q: float, i_ff: float) -> None:
        """Disarmed state at angle `q` [rad] with I_FF state `i_ff` [A]."""
        self.armed = False
        self._settled = 0.0
        self._q = self._q0 = q
        self._tau_hold = 0.0
        self._di = 0.0  # reflex current dI_d (current mode; carried offset otherwise) [A]
        self._dq = 0.0  # dq_d [rad]
        self._dk = 0.0  # dK [paper Nm/rad]
        self._qd_ref = 0.0
        self._i_ff = i_ff
        self._i_imp = 0.0
        self._tau_ff = 0.0
        self._i_cmd = i_ff
        self._k = 0.0
        self._saturated = False

    # ------------------------------------------------------------------ configuration
    def set_params(self, params: SlipReflexParams | None = None, **changes: Any) -> None:
        """Swap the parameters: a whole `params` or flat-named changes (``c_f=8``,
        ``mu_t=0.4``, ``damping_ratio=0.8``, ``b_k=0.6``). Validated first: on
        ParameterError nothing changes. The reflex state is kept."""
        new = _replace(params or self.params, changes)
        new.validate()
        self.params = new
        v = self.loop.velocity
        q_prev, qd = v.q_prev, v.qd
        self.slip.set_params(new.slippage)
        self._build()
        self.loop.velocity.reset(q_prev, qd)

    def set_friction(self, mu_t: float, mu_r: float | None = None) -> None:
        """Use friction coefficients estimated in the Slide phase (mu_T [-], mu_R [m]; None
        keeps mu_R: pass it only from a slide that twisted the contact,
        ``FrictionEstimate.rotational``)."""
        changes: dict[str, float] = {"mu_t": mu_t}
        if mu_r is not None:
            changes["mu_r"] = mu_r
        self.set_params(None, **changes)

    def set_disturbance(self, disturbance: DisturbanceParams | None) -> None:
        """Swap the hand disturbance model (validated first)."""
        model = DisturbanceModel(disturbance)
        self.disturbance = model
        self.loop.viscous_model = min(model.params.d_close, model.params.d_open)

    @property
    def mode(self) -> str:
        """The safety state while one is active, else the reflex mode."""
        return self.safe or self.reflex

    def set_mode(self, name: str) -> None:
        """Switch live. A reflex mode leaves any safety state; switching between reflexes
        while armed carries the reflex current over as an offset (no step) and re-latches
        q_0; ``baseline`` ramps the reflex out within ``safe_time``."""
        if name not in MODES:
            raise ParameterError(f"mode must be one of {MODES}, got {name!r}")
        if name in SAFE_STATES:
            self.set_safe(name)
            return
        self.safe = None
        if name == self.reflex:
            return
        if self.armed:
            self._di = self._i_cmd - self._i_ff  # present reflex current, carried
            self._relatch()
        self.reflex = name

    def set_safe(self, kind: str = "hold") -> None:
        """Watchdog entry. ``hold``: I_FF frozen at its present value (the operator input is
        stale), the reflex keeps acting (it reads only the hand's sensors). ``open``: the
        reflex is released and I_FF ramps to 0 within ``safe_time``; the hand's springs open
        it. Leave with ``set_mode(<reflex mode>)``."""
        if kind not in SAFE_STATES:
            raise ParameterError(f"safe state must be one of {SAFE_STATES}, got {kind!r}")
        self.safe = kind
        if kind == "open" and self.armed:
            self._di = self._i_cmd - self._i_ff  # ramped out within safe_time
            self._relatch()
            self.armed = False
            self._settled = 0.0

    def arm(self) -> None:
        """Arm the reflex now (e.g. at lift-off): q_0 = the present angle."""
        if not self.armed:
            self.armed = True
            self._relatch()

    def disarm(self) -> None:
        """Drop the reflex at once (the increments are cleared; I_FF stays)."""
        self.armed = False
        self._di = self._dq = self._dk = self._i_imp = self._tau_ff = 0.0
        self._settled = 0.0

    def _relatch(self) -> None:
        """q_0 = present angle, pose/stiffness increments cleared (their current moved into
        the carried offset by the caller)."""
        self._q0 = self._q
        self._tau_hold = self.disturbance.torque(self._q, 0.0)
        self._dq = self._dk = self._qd_ref = 0.0
        self._i_imp = self._tau_ff = 0.0

    # ------------------------------------------------------------------ control
    def reset(self, frame: ControlFrame) -> None:
        """Start from `frame`, disarmed; I_FF starts at the measured current (bumpless) and
        ramps to its target at ``i_ff_rate``."""
        q, i = self._read(frame)
        self.loop.velocity.reset(q)
        self.slip.reset()
        self._clear(q, min(max(i, 0.0), self.i_max))
        self._cmd[:] = 0.0
        self._cmd[0] = self._i_cmd

    def _read(self, frame: ControlFrame) -> tuple[float, float]:
        q = float(frame.motor_angle[0])
        i = float(frame.motor_current[0])
        if not (math.isfinite(q) and math.isfinite(i)):
            raise ParameterError(
                f"frame.motor_angle and frame.motor_current must be finite, got {q}, {i}"
            )
        return q, i

    def _read_contacts(self, frame: ControlFrame) -> dict[str, TipContact]:
        given = getattr(frame, "tip_contact", None)
        if given:
            return given
        out = self._contacts
        out.clear()
        for f in self.slip.fingers:
            force = frame.tip_force.get(f)
            if force is not None:
                out[f] = contact_from_force(force)
        return out

    def _i_ff_target(self, frame: ControlFrame) -> float:
        p = self.params
        if self.safe == "open":
            return 0.0
        if self.safe == "hold":
            return self._i_ff
        if p.i_ff_source == "param":
            return p.i_ff
        emg = frame.emg
        fds = emg.get("fds", 0.0)
        edc = emg.get("edc", 0.0)
        for name, v in (("fds", fds), ("edc", edc)):
            if not (isinstance(v, int | float) and math.isfinite(v) and 0.0 <= v <= 1.0):
                self.last_error = ParameterError(
                    f"frame.emg[{name!r}] must be finite and in [0, 1], got {v!r}; "
                    f"keeping the last valid activations"
                )
                self.rejected_inputs += 1
                break
        else:
            self._fds, self._edc = float(fds), float(edc)
        s = p.synergy
        k_s = s.a_k * math.tanh(0.5 * s.b_k * (self._fds + self._edc))  # 001 eq 5
        return p.i_ff_emg_max * min(max(k_s, 0.0), 1.0)

    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        """One period. Out-of-range EMG is rejected (last valid values kept, ``last_error``
        set); non-finite motor readings raise ParameterError before any state changes."""
        q, _ = self._read(frame)
        p = self.params
        dt = self.dt
        s_w = self.slip.update(self._read_contacts(frame))
        # feed-forward grasp current, rate limited (bumpless)
        target = self._i_ff_target(frame)
        step = p.i_ff_rate * dt
        if self.safe == "open":
            step = max(step, self.i_max * dt / p.safe_time)
        self._i_ff += min(max(target - self._i_ff, -step), step)
        qd = self.loop.velocity.update(q)
        self._q = q
        # arming: grasp settled with a sensed finger in contact
        if not self.armed and self.safe != "open" and self.reflex != "baseline":
            if p.auto_arm and self.slip.in_contact and abs(qd) < p.settle_speed:
                self._settled += dt
                if self._settled >= p.settle_time:
                    self.arm()
            else:
                self._settled = 0.0
        release = not self.armed or self.reflex == "baseline" or self.safe == "open"
        reflex = "baseline" if release else self.reflex
        # increments: integrated update laws (000 eq 4, 10, 11), decayed if release_time
        decay = self._decay
        if self._saturated and self._i_cmd > 0.0:
            s_w = 0.0  # conditional integration: no windup against the current limit
        if release:  # ramp any carried reflex current out within safe_time
            r = self.i_max * dt / p.safe_time
            di = self._di
            self._di = di - r if di > r else (di + r if di < -r else 0.0)
        elif reflex == "current":
            self._di = min(max(decay * self._di + p.c_f * s_w * dt, -self.i_max), self.i_max)
        else:
            self._di *= decay
        dq_prev = self._dq
        dq_cap = min(p.dq_max, max(self.q_max - self._q0, 0.0))
        if reflex == "pose":
            self._dq = min(decay * self._dq + p.c_p * s_w * dt, dq_cap)
            self._dk = 0.0
            k = p.k_pose
        elif reflex == "impedance":
            self._dq = min(decay * self._dq + p.c_i * s_w * dt, dq_cap)
            self._dk = min(decay * self._dk + p.c_i_bar * s_w * dt, p.k_max - p.k_impedance)
            k = min(max(p.k_impedance + self._dk, p.k_min), p.k_max)
        else:
            self._dq = self._dk = 0.0
            k = 0.0
        # impedance term about q_0 (pose, impedance), feed-forward of the model's change
        if k > 0.0:
            self._qd_ref = self._ff_a * self._qd_ref + (1.0 - self._ff_a) * (
                (self._dq - dq_prev) / dt
            )
            tau_ff = 0.0
            if p.impedance.feedforward:
                tau_ff = self.disturbance.torque(q, self._qd_ref) - self._tau_hold
            self._tau_ff = tau_ff
            self._i_imp = self.loop.command(self._q0 + self._dq, k, q, qd, tau_ff)
            imp_saturated = self.loop.saturated
        else:
            self._qd_ref = self._tau_ff = self._i_imp = 0.0
            imp_saturated = False
        self._k = k
        i = self._i_ff + self._di + self._i_imp
        self._saturated = abs(i) > self.i_max or imp_saturated
        self._i_cmd = self.i_max if i > self.i_max else (-self.i_max if i < -self.i_max else i)
        self._cmd[0] = self._i_cmd
        return ActuatorCommand(self._cmd.copy())

    # ------------------------------------------------------------------ state
    @property
    def s_w(self) -> float:
        """Worst-case slippage index S_w [N] of the last tick (000 eq 3)."""
        return self.slip.s_w

    @property
    def stiffness(self) -> float:
        """K of the impedance term [paper Nm/rad]; 0 in the current-controlled modes."""
        return self._k

    @property
    def reference(self) -> float:
        """q_d = q_0 + dq_d [rad] while an impedance reflex acts, else the measured angle."""
        return self._q0 + self._dq if self._k > 0.0 else self._q

    def telemetry(self) -> Telemetry:
        """Published state. Keys and units:

        mode; reflex: reflex mode; armed; s_w: worst slippage index [N]; s_<finger>: S_i [N];
        mu_t [-], mu_r [m]: friction coefficients in use; i_ff: feed-forward current [A];
        delta_i: reflex current dI_d (carried offset outside ``current``) [A]; delta_q:
        dq_d [rad]; delta_k: dK [paper Nm/rad]; stiffness: K [paper Nm/rad] (0 when current
        controlled); motor_ref: q_d [rad]; motor_q [rad]; motor_qd [rad/s]; current_cmd [A];
        current_impedance: impedance-term current [A]; tau_ff: feed-forward torque change
        [Nm, output side]; saturated; fds, edc [0, 1]; rejected_inputs.
        """
        out: dict[str, float | str | bool | list[float]] = {
            "mode": self.mode,
            "reflex": self.reflex,
            "armed": self.armed,
            "s_w": self.slip.s_w,
        }
        for f, s in self.slip.indices.items():
            out[f"s_{f}"] = s
        sp = self.params.slippage
        out.update(
            {
                "mu_t": sp.mu_t,
                "mu_r": sp.mu_r,
                "i_ff": self._i_ff,
                "delta_i": self._di,
                "delta_q": self._dq,
                "delta_k": self._dk,
                "stiffness": self._k,
                "motor_ref": self.reference,
                "motor_q": self._q,
                "motor_qd": self.loop.velocity.qd,
                "current_cmd": self._i_cmd,
                "current_impedance": self._i_imp,
                "tau_ff": self._tau_ff,
                "saturated": self._saturated,
                "fds": self._fds,
                "edc": self._edc,
                "rejected_inputs": self.rejected_inputs,
            }
        )
        return out
