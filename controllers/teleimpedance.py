"""The synergy-driven teleimpedance hand controller (001 §6, Fig. 6).

Per 1 kHz tick::

    EMG (fds, edc) --eq 3-5--> q_s (normalised closure), K (paper "Nm/rad", [5, 50])
    mode            --------> K target (stiff 40, compliant 10, teleimpedance K, open/hold 5)
                               q_ref target (synergy, override, open, held angle)
    rate limits     --------> bumpless K and q_ref
    impedance loop  --------> I_ref = sat(k (q_ref - q) - d qd + tau_model(q, qd_ref)) / (N K_t)
    observer        --------> tau_int_hat (eq 11)

The postural synergy runs in every mode (001 §7.1: "postural synergy commands ... were consistent
among all experiments"); the modes differ in the stiffness, and the safety states ``open`` and
``hold`` ramp K to k_min and the reference to the open / held angle within ``safe_time``.

Units: q, q_ref [rad] encoder (output) angle; K in the paper's "Nm/rad" (motor-side mNm per rad,
docs/model.md; output stiffness 0.084 K Nm/rad); currents [A]; tau_int [Nm] at the output shaft.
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
from controllers.interfaces import (
    ActuatorCommand,
    ActuatorLimits,
    ControlFrame,
    Telemetry,
    fds_edc,
    motor0_reading,
)
from controllers.observer import InteractionObserver, ObserverParams
from controllers.synergy import SynergyParams, SynergyReference

#: Operating modes: fixed stiffness, EMG-driven, and the two safety states.
MODES: tuple[str, ...] = ("stiff", "compliant", "teleimpedance", "open", "hold")
SAFE_STATES: tuple[str, ...] = ("open", "hold")


@dataclass(frozen=True)
class TeleimpedanceParams:
    """Parameters of the controller (flat names are accepted by ``set_params``).

    Attributes:
        k_stiff: Stiffness of mode ``stiff`` in the paper's [Nm/rad] (001 Fig. 8: 40).
        k_compliant: Stiffness of mode ``compliant`` in [Nm/rad] (001 Fig. 8: 10).
        q_open: Motor angle of the open hand (synergy q_s = 0) in [rad].
        q_closed: Motor angle of the free full closure (q_s = 1) in [rad] (docs/model.md:
            ~4.5 rad).
        k_rate: Largest stiffness change in [Nm/rad per s] (bumpless switching; 50 -> 5 in
            0.09 s).
        ref_rate: Largest reference speed in [rad/s] (bumpless switching; our choice, a full
            closure in 0.3 s).
        safe_time: Time in which ``set_safe`` reaches k_min and its reference in [s].
        impedance: Impedance-loop gains (inertia, damping ratio, velocity filter, feed-forward).
        synergy: EMG synergy mappings and reference dynamics (001 eq 3-5, Fig. 8).
        observer_cutoff: Observer cut-off lambda in [rad/s] (> 0).
        ff_velocity_cutoff: Cut-off in [Hz] of the low-pass on the reference velocity that
            drives the feed-forward model (the rate-limited reference has velocity steps; the
            filter keeps the feed-forward current continuous).
    """

    k_stiff: float = 40.0
    k_compliant: float = 10.0
    q_open: float = 0.0
    q_closed: float = 4.5
    k_rate: float = 500.0
    ref_rate: float = 15.0
    safe_time: float = 0.1
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    synergy: SynergyParams = field(default_factory=SynergyParams)
    observer_cutoff: float = 20.0
    ff_velocity_cutoff: float = 10.0

    def validate(self) -> None:
        s = self.synergy
        s.validate()
        self.impedance.validate()
        _check("k_stiff", self.k_stiff, s.k_min, s.k_max)
        _check("k_compliant", self.k_compliant, s.k_min, s.k_max)
        _check("q_open", self.q_open, -10.0, 10.0)
        _check("q_closed", self.q_closed, self.q_open + 1e-3, 10.0)
        _check("k_rate", self.k_rate, 1.0, 1e6)
        _check("ref_rate", self.ref_rate, 0.01, 1e6)
        _check("safe_time", self.safe_time, 1e-3, 1.0)
        _check("ff_velocity_cutoff", self.ff_velocity_cutoff, 0.1, 1000.0)
        ObserverParams(self.observer_cutoff, self.impedance.inertia).validate()


def _replace(params: TeleimpedanceParams, changes: dict[str, Any]) -> TeleimpedanceParams:
    """`params` with flat-named changes applied (top level, impedance.* or synergy.*)."""
    top = {f.name for f in dataclasses.fields(TeleimpedanceParams)}
    imp = {f.name for f in dataclasses.fields(ImpedanceParams)}
    syn = {f.name for f in dataclasses.fields(SynergyParams)}
    t: dict[str, Any] = {}
    i: dict[str, Any] = {}
    s: dict[str, Any] = {}
    for key, v in changes.items():
        if key in top:
            t[key] = v
        elif key in imp:
            i[key] = v
        elif key in syn:
            s[key] = v
        else:
            raise ParameterError(f"unknown parameter {key!r}; valid: {sorted(top | imp | syn)}")
    out = dataclasses.replace(params, **t)
    if i:
        out = dataclasses.replace(out, impedance=dataclasses.replace(out.impedance, **i))
    if s:
        out = dataclasses.replace(out, synergy=dataclasses.replace(out.synergy, **s))
    return out


class TeleimpedanceController:
    """HandController of 001 §6 for one motor (motor 0 of `limits`).

    Args:
        limits: Actuator limits of the plant (current limit, N K_t, angle range, and the
            motor's gear ratio and inertia when known).
        params: Controller parameters (validated); None: the defaults with motor 0's inertia
            and gear ratio taken from `limits`.
        disturbance: Identified hand disturbance model (001 eq 9); None = no model (no
            feed-forward, and tau_int then contains the hand's own elastic and friction torque).
        dt: Control period in [s] (the frames' dt must match).
    """

    name = "teleimpedance"

    def __init__(
        self,
        limits: ActuatorLimits,
        params: TeleimpedanceParams | None = None,
        disturbance: DisturbanceParams | None = None,
        dt: float = 0.001,
    ) -> None:
        if limits.n_motors < 1:
            raise ParameterError("limits must describe at least one motor")
        _check("dt", dt, 1e-5, 0.1)
        self.limits = limits
        self.dt = float(dt)
        self.i_max = float(limits.current_limit[0])
        self.kt = float(limits.torque_per_amp[0])
        self.q_min, self.q_max = (float(v) for v in limits.angle_range[0])
        self.params = params or self._params_for(limits)
        self.params.validate()
        self.disturbance = DisturbanceModel(disturbance)
        self._build()
        self.mode = "compliant"
        self.last_error: ParameterError | None = None
        self.rejected_inputs = 0
        self._override: float | None = None
        self._held = 0.0
        self._fds = 0.0
        self._edc = 0.0
        self._k = self.params.k_compliant
        self._q_ref = self.params.q_open
        self._qd_ref = 0.0
        self._k_rate = self.params.k_rate
        self._ref_rate = self.params.ref_rate
        self._i_cmd = 0.0
        self._q = 0.0
        self._tau_model = 0.0
        self._cmd = np.zeros(limits.n_motors)
        self._watchdog_saved: dict[str, float] | None = None
        self._watchdog_action: str | None = None

    @staticmethod
    def _params_for(limits: ActuatorLimits) -> TeleimpedanceParams:
        """Default parameters with motor 0's inertia and gear ratio from `limits` when it
        carries them (the hand's motor constants), else the dataclass defaults."""
        if limits.inertia is None or limits.gear_ratio is None:
            return TeleimpedanceParams()
        imp = ImpedanceParams(
            inertia=float(limits.inertia[0]), gear_ratio=float(limits.gear_ratio[0])
        )
        return TeleimpedanceParams(impedance=imp)

    def _build(self) -> None:
        p = self.params
        d = self.disturbance.params
        self.loop = ImpedanceLoop(
            p.impedance, self.i_max, self.kt, self.dt, min(d.d_close, d.d_open)
        )
        self.synergy = SynergyReference(p.synergy, self.dt)
        self.observer = InteractionObserver(
            ObserverParams(p.observer_cutoff, p.impedance.inertia), self.dt
        )
        self._ff_a = math.exp(-2.0 * math.pi * p.ff_velocity_cutoff * self.dt)

    # ------------------------------------------------------------------ configuration
    def set_params(self, params: TeleimpedanceParams | None = None, **changes: Any) -> None:
        """Swap the parameters: a whole `params`, or flat-named changes (e.g. ``k_stiff=45``,
        ``observer_cutoff=30``, ``damping_ratio=0.8``, ``b_k=0.6``). Validated first: on
        ParameterError nothing changes. Filter and synergy states are kept. While the
        watchdog holds its raised rates, ``k_rate``/``safe_time`` changes are kept for
        :meth:`watchdog_leave`."""
        saved = self._watchdog_saved
        if saved is not None and params is None:
            changes = dict(changes)
            pending = {k: changes.pop(k) for k in list(changes) if k in saved}
            if pending:
                _replace(self.params, pending).validate()
                saved.update(pending)
            if not changes:
                return
        self._set_params(params, changes)

    def _set_params(self, params: TeleimpedanceParams | None, changes: dict[str, Any]) -> None:
        new = _replace(params or self.params, changes)
        new.validate()
        self.params = new
        qd = self.loop.velocity.qd
        q_prev = self.loop.velocity.q_prev
        q_s = self.synergy.q_s
        z = self.observer.z
        self._build()
        self.loop.velocity.reset(q_prev, qd)
        self.synergy.reset(q_s)
        self.observer.z = z
        self._k_rate, self._ref_rate = new.k_rate, new.ref_rate

    def set_disturbance(self, disturbance: DisturbanceParams | None) -> None:
        """Swap the hand disturbance model (validated first)."""
        model = DisturbanceModel(disturbance)
        self.disturbance = model
        self.loop.viscous_model = min(model.params.d_close, model.params.d_open)

    def set_mode(self, name: str) -> None:
        """Switch mode live (bumpless through the K and reference rate limits)."""
        if name not in MODES:
            raise ParameterError(f"mode must be one of {MODES}, got {name!r}")
        if name == "hold" and self.mode != "hold":
            self._held = self._q
        self.mode = name
        self._k_rate, self._ref_rate = self.params.k_rate, self.params.ref_rate

    def set_safe(self, kind: str = "hold") -> None:
        """Watchdog entry: ramp to k_min and hold the current angle (``hold``) or open
        (``open``), both reached within ``safe_time``."""
        if kind not in SAFE_STATES:
            raise ParameterError(f"safe state must be one of {SAFE_STATES}, got {kind!r}")
        self.set_mode(kind)
        p = self.params
        target = self._held if kind == "hold" else p.q_open
        self._k_rate = max(p.k_rate, abs(self._k - p.synergy.k_min) / p.safe_time)
        self._ref_rate = max(p.ref_rate, abs(self._q_ref - target) / p.safe_time)

    def set_reference(self, q_ref: float | None, motor: int = 0) -> None:
        """Override the synergy reference with motor angle `q_ref` [rad] (within the angle
        range), or None to follow the EMG synergy again. Applies to the non-safety modes.
        `motor` must be 0 (the one synergy motor)."""
        if motor != 0:
            raise ParameterError(f"motor must be in [0, 0] (one synergy motor), got {motor!r}")
        if q_ref is not None:
            _check("q_ref", q_ref, self.q_min, self.q_max)
            q_ref = float(q_ref)
        self._override = q_ref

    # ------------------------------------------------------------------ watchdog
    def watchdog_enter(self, action: str, ramp: float) -> None:
        """Stale EMG: reach the safe state within `ramp` [s]. The stiffness rate limit and
        the safe time are raised for the ramp (restored by :meth:`watchdog_leave`).

        ``hold``/``open`` switch to that safety mode. ``min_stiffness`` switches a
        fixed-stiffness mode (``stiff``, ``compliant``) to ``teleimpedance``, whose stiffness
        follows the (now zero) activations down to k_min (001 eq 5 at FDS + EDC = 0); the
        posture keeps following the synergy as in every mode. The caller sets the operator's
        mode again on fresh data."""
        _check("ramp", ramp, 1e-3, 10.0, "s")
        p = self.params
        self._watchdog_saved = {"k_rate": p.k_rate, "safe_time": p.safe_time}
        span = p.synergy.k_max - p.synergy.k_min
        self._set_params(
            None, {"k_rate": max(p.k_rate, span / ramp), "safe_time": min(p.safe_time, ramp)}
        )
        self._watchdog_action = action
        if action in SAFE_STATES:
            self.set_safe(action)
        elif self.mode in ("stiff", "compliant"):
            self.set_mode("teleimpedance")

    def watchdog_leave(self) -> None:
        """Fresh EMG: restore the rates :meth:`watchdog_enter` raised (or the values set
        meanwhile). The caller then sets the operator's mode again."""
        saved, self._watchdog_saved = self._watchdog_saved, None
        self._watchdog_action = None
        if saved:
            self._set_params(None, saved)

    def watchdog_safe(self) -> dict[str, float] | None:
        """``{"stiffness": k_min}`` once the commanded stiffness is at k_min and, for the
        ``hold``/``open`` actions, the reference at its target (held angle or q_open), else
        None."""
        p = self.params
        k_min = p.synergy.k_min
        if self._k > k_min + 1e-6:
            return None
        if self._watchdog_action in SAFE_STATES:
            target = self._held if self._watchdog_action == "hold" else p.q_open
            target = min(max(target, self.q_min), self.q_max)
            if abs(self._q_ref - target) > 1e-9:
                return None
        return {"stiffness": k_min}

    # ------------------------------------------------------------------ control
    def reset(self, frame: ControlFrame) -> None:
        """Start from `frame`: the reference is placed so that the first command equals the
        measured current (bumpless), the synergy starts at the matching closure."""
        q, i_meas = motor0_reading(frame)
        p = self.params
        self._q = q
        self.loop.velocity.reset(q)
        self._k = self._k_target()
        k, _ = self.loop.gains(self._k)
        tau_ff = self.disturbance.torque(q, 0.0) if p.impedance.feedforward else 0.0
        q_ref = q + (i_meas * self.kt - tau_ff) / k
        self._q_ref = min(max(q_ref, self.q_min), self.q_max)
        self._held = self._q_ref
        self._qd_ref = 0.0
        self.synergy.reset((self._q_ref - p.q_open) / (p.q_closed - p.q_open))
        self._i_cmd = min(max(i_meas, -self.i_max), self.i_max)
        self.observer.reset(0.0, 0.0)
        self._cmd[:] = 0.0
        self._cmd[0] = self._i_cmd

    def _read_emg(self, frame: ControlFrame) -> None:
        try:
            self._fds, self._edc = fds_edc(frame.emg)
        except ParameterError as err:
            self.last_error = err
            self.rejected_inputs += 1

    def _k_target(self) -> float:
        m = self.mode
        p = self.params
        if m == "stiff":
            return p.k_stiff
        if m == "compliant":
            return p.k_compliant
        if m == "teleimpedance":
            return self.synergy.k
        return p.synergy.k_min

    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        """One period. Out-of-range EMG is rejected (last valid values kept, ``last_error``
        set); non-finite motor readings raise ParameterError before any state changes."""
        q, _ = motor0_reading(frame)
        self._read_emg(frame)
        p = self.params
        q_s = self.synergy.step(self._fds, self._edc)
        # targets of the mode
        m = self.mode
        if m == "open":
            ref_target = p.q_open
        elif m == "hold":
            ref_target = self._held
        elif self._override is not None:
            ref_target = self._override
        else:
            ref_target = p.q_open + q_s * (p.q_closed - p.q_open)
        ref_target = min(max(ref_target, self.q_min), self.q_max)
        # bumpless: rate-limited stiffness and reference
        dk = self._k_rate * self.dt
        k_t = self._k_target()
        self._k += min(max(k_t - self._k, -dk), dk)
        dq = self._ref_rate * self.dt
        step = min(max(ref_target - self._q_ref, -dq), dq)
        self._q_ref += step
        self._qd_ref = self._ff_a * self._qd_ref + (1.0 - self._ff_a) * (step / self.dt)
        # impedance loop with feed-forward at the reference velocity
        qd = self.loop.velocity.update(q)
        dist = self.disturbance
        tau_ff = dist.torque(q, self._qd_ref) if p.impedance.feedforward else 0.0
        i_prev = self._i_cmd
        self._i_cmd = self.loop.command(self._q_ref, self._k, q, qd, tau_ff)
        # observer (eq 11) on the current that acted during the last period
        self._tau_model = dist.torque(q, qd)
        self.observer.step(i_prev * self.kt, qd, self._tau_model)
        self._q = q
        self._cmd[0] = self._i_cmd
        return ActuatorCommand(self._cmd.copy())

    # ------------------------------------------------------------------ state
    @property
    def stiffness(self) -> float:
        """Commanded stiffness K in the paper's [Nm/rad] (after the rate limit)."""
        return self._k

    @property
    def reference(self) -> float:
        """Motor reference q_ref [rad] (after the rate limit)."""
        return self._q_ref

    @property
    def tau_int(self) -> float:
        """Observed interaction torque [Nm] at the output shaft."""
        return self.observer.tau_int

    def telemetry(self) -> Telemetry:
        """Published state. Keys and units:

        mode; stiffness: commanded K [paper Nm/rad]; stiffness_emg: K from the EMG synergy;
        synergy_ref: q_s normalised closure [0, 1]; motor_ref: q_ref [rad]; motor_q [rad];
        motor_qd [rad/s]; current_cmd [A]; saturated; tau_int: observer estimate [Nm] at the
        output shaft; tau_model: disturbance model [Nm]; delta: postural drive [-]; fds, edc:
        activations used [0, 1]; rejected_inputs: count of rejected EMG frames.
        """
        return {
            "mode": self.mode,
            "stiffness": self._k,
            "stiffness_emg": self.synergy.k,
            "synergy_ref": self.synergy.q_s,
            "motor_ref": self._q_ref,
            "motor_q": self._q,
            "motor_qd": self.loop.velocity.qd,
            "current_cmd": self._i_cmd,
            "saturated": self.loop.saturated,
            "tau_int": self.observer.tau_int,
            "tau_model": self._tau_model,
            "delta": self.synergy.delta,
            "fds": self._fds,
            "edc": self._edc,
            "rejected_inputs": self.rejected_inputs,
        }
