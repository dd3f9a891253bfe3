"""The grasp-phases controller of the KIT soft hand (004 §III, Fig. 3), one sub-controller
per motor (thumb; index; middle + ring + little) with synchronised phase transitions.

Phases (all motors move to the next phase together, when every motor is ready)::

    idle --start--> reach_close --all in contact/closed--> load (load-lift-hold-replace)
         --"about to place" and table contact--> unload --all fingers free--> retreat --> open

* reach & close: PWM = max(r c_max, c_min) (r: the smallest proximity of the motor's
  fingers, 1 = nothing in range); contact when f_Bar = max of the motor's barometers
  (eq 1) >= theta_contact, or the encoder stalls (speed < stall_speed for stall_time), or
  the motor reaches its closed end; then it holds that position (PWM = f_p(p_hold) +
  kp_hold (p_hold - p)) until all three are holding.
* load-lift-hold-replace (eq 2-5): PWM = clamp(kp_n e + kd_n de/dt, +-c_cl) + f_f(f^) +
  f_p(p), e = f^ - f_Bar, with the target f^ = (f_min + f_mu) c_FS, f_mu = kp_s (1 - mu n/s)
  (n, s: mean normal and shear force over the active Hall sensors of all fingers; a sensor is
  active when a distal barometer of its finger is in contact). f_mu is floored at 0 (our
  reading: eq 3 alone goes to -inf as s -> 0, the target never drops below f_min) and
  low-pass filtered (target_cutoff, ours). c_FS = 1 for the thumb, 1/3 for the others.
* unload: after "about to place" (intent ``release``), when >= 3 fingertip accelerometers
  have a 400-800 Hz FFT energy over their last 32 samples above theta_re. Each motor ramps
  its target from its f_Bar at the start to 0 within unload_time and corrects the rate:
  PWM = f_f(f*(t)) + f_p(p) + clamp(kp_u (df_Bar/dt - df*/dt), +-c_cl) (rates in mbar/ms;
  our reading of "P-control of df_Bar/dt setting a PWM target"). A motor whose fingers all
  read f_Bar < theta_contact holds its position until every motor is done.
* open & retreat: PWM = -c_max (ramped from 0 over open_ramp) until each motor is within
  open_margin of 0, then 0.

Inputs: the motor encoders (``ControlFrame.motor_angle``) and the finger sensors
(:class:`~controllers.kit_tactile.TactileFrame`, from ``ControlFrame.extra``: the KIT hand
module registers them with the plant); signals: :meth:`start` / intent ``close``,
:meth:`about_to_place` / intent ``release``, intent ``open`` (retreat now). Output: PWM
duties [%] (:meth:`step`); :meth:`tick` returns them as ``ActuatorCommand.duty`` [-1, 1],
which the KIT hand's PWM drive applies with the back-EMF (``sim/kit_motor.py``), and as
currents duty x stall current for a current-driven host.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from controllers.declaration import ControllerSpec, IntentSpec, LawSpec, SignalSpec
from controllers.errors import ParameterError
from controllers.grasp_phases_params import PARAM_NAMES, PARAMS, GraspPhasesParams
from controllers.grip_spec import GripSpec
from controllers.interfaces import ActuatorCommand, ActuatorLimits, ControlFrame, Telemetry
from controllers.kit_tactile import (
    ACCEL_RATE,
    ACCEL_WINDOW,
    BAROMETERS,
    MOTOR_FINGERS,
    TactileFrame,
)

PHASES: tuple[str, ...] = ("idle", "reach_close", "load", "unload", "retreat", "open")
MODES: tuple[str, ...] = ("grasp_phases",)
#: eq 5: target scale per motor (thumb 1, index and the mechanism's fingers 1/3).
C_FS = (1.0, 1.0 / 3.0, 1.0 / 3.0)
#: FFT bins of 400-800 Hz in a 32-sample window at 1.6 kHz (50 Hz per bin).
_BAND = slice(int(400 * ACCEL_WINDOW / ACCEL_RATE), int(800 * ACCEL_WINDOW / ACCEL_RATE) + 1)
#: Grace period after the start before a stall may be declared [s] (the motor spins up).
_STALL_GRACE = 0.1
#: Smallest stall band [rad]: a few encoder steps (12 bits: 1.5 mrad), so quantisation and
#: noise never hide a stall.
_STALL_BAND = 0.01


def _interp(x: float, table: tuple[list[float], list[float]]) -> float:
    """Piece-wise linear table lookup, clamped at the ends (np.interp semantics)."""
    xs, ys = table
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    k = bisect.bisect_right(xs, x)
    x0, x1 = xs[k - 1], xs[k]
    return ys[k - 1] + (ys[k] - ys[k - 1]) * (x - x0) / (x1 - x0)


class _Table:
    """A piece-wise linear table (:func:`_interp`, the same bits) that keeps the segment of
    its last lookup: the next x inside it skips the search (the motors and targets move a
    little per tick)."""

    __slots__ = ("table", "x0", "x1", "y0", "dy", "dx")

    def __init__(self, table: tuple[list[float], list[float]]) -> None:
        self.table = table
        self.x0 = self.x1 = math.nan  # no segment yet
        self.y0 = self.dy = self.dx = 0.0

    def at(self, x: float) -> float:
        """The table at `x` (clamped at the ends)."""
        if self.x0 < x < self.x1:  # inside the last segment (its ends: the full search)
            return self.y0 + self.dy * (x - self.x0) / self.dx
        xs, ys = self.table
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        k = bisect.bisect_right(xs, x)
        if k == len(xs):  # NaN
            return _interp(x, self.table)
        x0, x1 = xs[k - 1], xs[k]
        self.x0, self.x1, self.y0 = x0, x1, ys[k - 1]
        self.dy, self.dx = ys[k] - ys[k - 1], x1 - x0
        return self.y0 + self.dy * (x - x0) / self.dx


_F64 = np.dtype(np.float64)


def _finger_maxima(baro: np.ndarray) -> tuple[list[float], list[float]]:
    """Each finger's largest barometer and largest distal one (B_DistJ, B_DistT) (5,) [mbar]
    of `baro` (5, 4) [mbar]: numpy's ``max(axis=1)`` bit for bit (a NaN propagates; of equal
    values the last, which decides the sign of a zero), in plain floats for a float64 (5, 4)
    array (cheaper than two numpy reductions on 20 numbers), else by numpy."""
    if type(baro) is not np.ndarray or baro.shape != (5, 4) or baro.dtype != _F64:
        return baro.max(axis=1).tolist(), baro[:, 2:].max(axis=1).tolist()
    full, dist = [0.0] * 5, [0.0] * 5
    for i, (a, b, c, d) in enumerate(baro.tolist()):
        m = b if (b >= a or b != b) else a
        m = c if (c >= m or c != c) else m
        full[i] = d if (d >= m or d != d) else m
        dist[i] = d if (d >= c or d != d) else c
    return full, dist


#: Real DFT rows of the band's bins: cos and sin (2 n_bins, 32); DC is not in the band, so the
#: window's mean (gravity) drops out without removing it.
_K = np.arange(_BAND.start, _BAND.stop)
_N = np.arange(ACCEL_WINDOW)
_DFT = np.vstack(
    [
        np.cos(2 * np.pi * np.outer(_K, _N) / ACCEL_WINDOW),
        np.sin(2 * np.pi * np.outer(_K, _N) / ACCEL_WINDOW),
    ]
)


def band_energy(window: np.ndarray) -> np.ndarray:
    """400-800 Hz energy of each finger's window (n, 32, 3) [LSB] -> (n,) [LSB^2]: the sum
    over the band's FFT bins (8..16 of a 32-sample window at 1.6 kHz) and the 3 axes of
    |X_k|^2 / 32."""
    n = window.shape[0]
    y = _DFT @ window.transpose(1, 0, 2).reshape(ACCEL_WINDOW, -1)
    return np.square(y).reshape(-1, n, 3).sum(axis=(0, 2)) / ACCEL_WINDOW


def _kit_arrays(
    extra: Mapping[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """The barometer, Hall, proximity and accelerometer-window arrays of `extra` as they are,
    when each is an ndarray of its :class:`TactileFrame` shape; else None (the caller reads
    `extra` through ``TactileFrame.from_extra``, whose errors name the channel). What
    ``from_extra`` returns for them, without building the frame each tick."""
    get = extra.get
    b, h, pr, w = get("barometer"), get("hall"), get("proximity"), get("accel_window")
    if (
        type(b) is np.ndarray
        and type(h) is np.ndarray
        and type(pr) is np.ndarray
        and type(w) is np.ndarray
        and b.shape == (5, len(BAROMETERS))
        and h.shape == (5, 3)
        and pr.shape == (5,)
        and w.shape == (5, ACCEL_WINDOW, 3)
    ):
        return b, h, pr, w
    return None


class GraspPhasesController:
    """004's grasp-phases controller for a 3-motor hand.

    Args:
        params: Table I values and the feed-forward tables (validated).
        angle_range: (min, max) travel of each motor (3, 2) [rad].
        stall_current: Current of 100 % PWM on a stalled motor, per motor (3,) [A] (for
            :meth:`tick`).
        dt: Control period [s].
    """

    name = "grasp_phases"

    def __init__(
        self,
        params: GraspPhasesParams | None = None,
        angle_range: np.ndarray | None = None,
        stall_current: np.ndarray | None = None,
        dt: float = 0.001,
    ) -> None:
        if not (math.isfinite(dt) and 1e-5 <= dt <= 0.1):
            raise ParameterError(f"dt: must be in [1e-05, 0.1] s, got {dt}")
        self.dt = float(dt)
        self._ms = self.dt * 1000.0  # the period [ms] (rates in mbar/ms)
        rng = np.asarray(angle_range if angle_range is not None else [[0.0, 6.0]] * 3, float)
        if rng.shape != (3, 2):
            raise ParameterError(f"angle_range: need (3, 2) [rad] for 3 motors, got {rng.shape}")
        self.q_hi = [float(v) for v in rng[:, 1]]
        self.i_stall = np.asarray(stall_current if stall_current is not None else [1.0] * 3)
        self.mode = "grasp_phases"
        self.set_params(params or GraspPhasesParams())
        self._reset_state()

    # ------------------------------------------------------------------ configuration
    def set_params(self, params: GraspPhasesParams | None = None, **changes: Any) -> None:
        """Swap the parameters (a whole object or flat names); validated, else unchanged."""
        for k in changes:
            if k not in PARAM_NAMES:
                SPEC.param(k)  # raises naming the field and the valid names
        new = replace(params or getattr(self, "params", GraspPhasesParams()), **changes)
        new.validate()
        self.params = new
        self._fp = [([float(v) for v in x], [float(v) for v in y]) for x, y in new.f_p]
        self._ff = [([float(v) for v in x], [float(v) for v in y]) for x, y in new.f_f]
        self._fp_t = [_Table(t) for t in self._fp]
        self._ff_t = [_Table(t) for t in self._ff]
        self._a_target = math.exp(-2.0 * math.pi * new.target_cutoff * self.dt)

    def set_mode(self, name: str) -> None:
        SPEC.check_mode(name)

    def set_reference(self, q_ref: float | None, motor: int = 0) -> None:
        raise ParameterError("grasp_phases takes no motor references (it runs on its sensors)")

    def watchdog_enter(self, action: str, ramp: float) -> None:
        """Operator input does not drive this controller (it runs on two signals)."""

    def watchdog_leave(self) -> None:
        pass

    def watchdog_safe(self) -> dict[str, float] | None:
        return None

    def _reset_state(self) -> None:
        self.phase = "idle"
        self.motor_state = ["idle"] * 3
        self._t = 0.0
        self._t_phase = 0.0
        self._place = False
        self._still_q = [0.0] * 3
        self._still_t = [0.0] * 3
        self._hold = [0.0] * 3
        self._target = [0.0] * 3
        self._e_prev = [0.0] * 3
        self._f_prev = [0.0] * 3
        self._unload_f0 = [0.0] * 3
        self._pwm = [0.0] * 3
        self._fbar = [0.0] * 3
        self._energy = np.zeros(5)
        self._intent_t: float | None = None
        self.events: list[tuple[float, str]] = []

    def reset(self, frame: ControlFrame | None = None) -> None:
        """Back to idle (hand open, waiting for the start signal)."""
        self._reset_state()
        if frame is not None and frame.intent is not None:
            self._intent_t = frame.intent.t

    # ------------------------------------------------------------------ signals
    def start(self) -> None:
        """The grasp trigger (004 §III: the first of two external signals)."""
        if self.phase in ("idle", "open"):
            self._enter("reach_close")
            self.motor_state = ["closing"] * 3
            self._still_q = [-1e9] * 3

    def about_to_place(self) -> None:
        """The "object will soon be replaced" signal (the second external signal)."""
        self._place = True

    def retreat(self) -> None:
        """Open now (intent ``open``); nothing to do for a hand that is open or opening."""
        if self.phase not in ("idle", "retreat", "open"):
            self._enter("retreat")

    def _enter(self, phase: str) -> None:
        self.phase = phase
        self._t_phase = self._t
        self.events.append((self._t, phase))
        self.motor_state = [phase] * 3

    # ------------------------------------------------------------------ control
    def step(self, t: float, motor_angle: np.ndarray, tactile: TactileFrame) -> np.ndarray:
        """One control period at time `t` [s]: PWM duty per motor (3,) [%]."""
        return np.array(
            self._step(
                t,
                motor_angle,
                tactile.barometer,
                tactile.hall,
                tactile.proximity,
                tactile.accel_window,
            )
        )

    def _step(
        self,
        t: float,
        motor_angle: np.ndarray,
        baro: np.ndarray,
        hall: np.ndarray,
        proximity: np.ndarray,
        accel_window: np.ndarray,
    ) -> list[float]:
        """:meth:`step` on the TactileFrame's arrays; the PWM [%] as a list (3,)."""
        p = self.params
        self._t = t
        if type(motor_angle) is np.ndarray and motor_angle.dtype == _F64 and motor_angle.ndim == 1:
            q = motor_angle.tolist()
        else:
            q = [float(v) for v in motor_angle]
        fmax, dist = _finger_maxima(baro)
        fbar = [fmax[0], fmax[1], max(fmax[2], fmax[3], fmax[4])]  # MOTOR_FINGERS
        self._fbar = fbar
        pwm = [0.0] * 3
        phase = self.phase
        if phase == "reach_close":
            self._reach(t, q, fbar, proximity.tolist(), pwm)
        elif phase == "load":
            self._load(q, fbar, self._friction(dist, hall.tolist()), pwm)
            if self._place:
                self._energy = band_energy(accel_window)
                if int(np.count_nonzero(self._energy > p.theta_re)) >= 3:
                    self._enter("unload")
                    self._unload_f0 = fbar[:]
                    self._f_prev = fbar[:]
                    self.motor_state = ["unloading"] * 3
        elif phase == "unload":
            self._unload(t, q, fbar, pwm)
        elif phase == "retreat":
            done = True
            tau = t - self._t_phase
            c_open = p.c_max * (min(tau / p.open_ramp, 1.0) if p.open_ramp > 0.0 else 1.0)
            for m in range(3):
                if q[m] > p.open_margin:
                    pwm[m] = -c_open
                    done = False
                else:
                    pwm[m] = 0.0
            if done:
                self._enter("open")
        # idle, open: 0
        # np.clip's float rule, bit for bit (a NaN stays; the bound unless strictly inside)
        lo, hi = -p.c_max, p.c_max
        for m in range(3):
            v = pwm[m]
            v = v if (v != v or v > lo) else lo
            pwm[m] = v if (v != v or v < hi) else hi
        self._pwm = pwm
        return pwm

    def _hold_pwm(self, m: int, q: float) -> float:
        return self._fp_t[m].at(self._hold[m]) + self.params.kp_hold * (self._hold[m] - q)

    def _reach(
        self, t: float, q: list[float], fbar: list[float], prox: list[float], pwm: list[float]
    ) -> None:
        p = self.params
        for m, fingers in enumerate(MOTOR_FINGERS):
            if self.motor_state[m] == "closing":
                r = min(prox[i] for i in fingers)
                contact = fbar[m] >= p.theta_contact
                closed = q[m] >= self.q_hi[m] - p.closed_margin
                # stall: the encoder stayed within a band of its position for stall_time
                band = max(p.stall_speed * p.stall_time, _STALL_BAND)
                if abs(q[m] - self._still_q[m]) > band or t - self._t_phase < _STALL_GRACE:
                    self._still_q[m], self._still_t[m] = q[m], t
                stalled = t - self._still_t[m] >= p.stall_time
                if contact or closed or stalled:
                    self.motor_state[m] = "contact" if contact else "stalled"
                    self._hold[m] = q[m]
                    self.events.append((t, f"motor{m}:{self.motor_state[m]}"))
                else:
                    pwm[m] = max(r * p.c_max, p.c_min)
                    continue
            pwm[m] = self._hold_pwm(m, q[m])
        if all(s != "closing" for s in self.motor_state):
            self._enter("load")
            self._target = [p.f_min * C_FS[m] for m in range(3)]
            self._e_prev = [self._target[m] - fbar[m] for m in range(3)]

    def friction_target(self, tactile: TactileFrame) -> float:
        """f_mu of eq 3 [mbar] from the active Hall sensors (floored at 0)."""
        return self._friction(_finger_maxima(tactile.barometer)[1], tactile.hall.tolist())

    def _friction(self, dist: list[float], hall: list[list[float]]) -> float:
        """:meth:`friction_target` on each finger's largest distal barometer (5,) [mbar] and
        the Hall forces (5, 3) [N]."""
        p = self.params
        theta = p.theta_contact
        n_sum = s_sum = 0.0
        k = 0
        for i in range(5):
            if dist[i] >= theta:
                h = hall[i]
                hn = h[2]
                n_sum += 0.0 if hn < 0.0 else hn  # max(hn, 0.0), in one comparison
                s_sum += math.hypot(h[0], h[1])
                k += 1
        if k == 0 or s_sum <= 1e-9:
            return 0.0
        return max(p.kp_s * (1.0 - p.mu * n_sum / s_sum), 0.0)

    def _load(self, q: list[float], fbar: list[float], f_mu: float, pwm: list[float]) -> None:
        p = self.params
        a = self._a_target
        b = 1.0 - a
        ms = self._ms
        f = p.f_min + f_mu
        kp, kd, c_cl = p.kp_n, p.kd_n, p.c_cl
        target, e_prev, ff, fp = self._target, self._e_prev, self._ff_t, self._fp_t
        for m in range(3):
            tm = a * target[m] + b * (f * C_FS[m])
            target[m] = tm
            e = tm - fbar[m]
            pd = kp * e + kd * (e - e_prev[m]) / ms
            e_prev[m] = e
            pd = -c_cl if -c_cl > pd else pd  # min(max(pd, -c_cl), c_cl), same bits
            pd = c_cl if c_cl < pd else pd
            pwm[m] = pd + ff[m].at(tm) + fp[m].at(q[m])

    def _unload(self, t: float, q: list[float], fbar: list[float], pwm: list[float]) -> None:
        p = self.params
        tau = t - self._t_phase
        ms = self._ms
        for m in range(3):
            if self.motor_state[m] == "unloading":
                if fbar[m] < p.theta_contact or q[m] <= p.open_margin:
                    self.motor_state[m] = "unloaded"
                    self._hold[m] = q[m]
                else:
                    rate_goal = -self._unload_f0[m] / (p.unload_time * 1000.0)  # mbar/ms
                    goal = max(self._unload_f0[m] * (1.0 - tau / p.unload_time), 0.0)
                    rate = (fbar[m] - self._f_prev[m]) / ms
                    corr = min(max(p.kp_u * (rate - rate_goal), -p.c_cl), p.c_cl)
                    pwm[m] = self._ff_t[m].at(goal) + self._fp_t[m].at(q[m]) + corr
                    self._f_prev[m] = fbar[m]
                    continue
            pwm[m] = self._hold_pwm(m, q[m])
        if all(s == "unloaded" for s in self.motor_state):
            self._enter("retreat")

    def tick(self, frame: ControlFrame, tactile: TactileFrame | None = None) -> ActuatorCommand:
        """HandController step on the finger sensors of ``frame.extra`` (or `tactile`; none:
        idle sensors): intents ``close`` (start), ``release`` (about to place), ``open``
        (retreat); duty = PWM / 100, currents = duty x stall current [A]."""
        it = frame.intent
        if it is not None and it.t != self._intent_t:
            self._intent_t = it.t
            if it.action == "close":
                self.start()
            elif it.action == "release":
                self.about_to_place()
            elif it.action == "open":
                self.retreat()
        arrays = _kit_arrays(frame.extra) if tactile is None else None
        if arrays is None:
            tf = tactile if tactile is not None else TactileFrame.from_extra(frame.extra)
            arrays = (tf.barometer, tf.hall, tf.proximity, tf.accel_window)
        duty = np.array(self._step(frame.t, frame.motor_angle, *arrays)) / 100.0
        return ActuatorCommand(duty * self.i_stall, duty=duty)

    def telemetry(self) -> Telemetry:
        """phase; per motor: pwm [%], f_bar and target [mbar]; the largest 400-800 Hz
        accelerometer energy [LSB^2] and how many fingertips exceed theta_re; place: the
        "about to place" signal."""
        return {
            "mode": self.mode,
            "phase": self.phase,
            "pwm": [float(v) for v in self._pwm],
            "f_bar": [float(v) for v in self._fbar],
            "target": [float(v) for v in self._target],
            "band_energy_max": float(self._energy.max()),
            "table_contacts": int(np.count_nonzero(self._energy > self.params.theta_re)),
            "place": self._place,
        }


def build(limits: ActuatorLimits, disturbance: Any, dt: float) -> GraspPhasesController:
    """The controller for a 3-motor hand; stall current = each motor's current limit."""
    limits_ok = limits.n_motors == 3
    if not limits_ok:
        raise ParameterError(f"grasp_phases drives 3 motors, the hand has {limits.n_motors}")
    return GraspPhasesController(
        angle_range=np.asarray(limits.angle_range, float),
        stall_current=np.asarray(limits.current_limit, float),
        dt=dt,
    )


SPEC = ControllerSpec(
    name="grasp_phases",
    description="004 grasp-phases control of the KIT soft hand: reach & close, load-lift-"
    "hold-replace force control on barometers, unload on table contact, open & retreat",
    modes=MODES,
    default_mode="grasp_phases",
    params=PARAMS,
    inputs=("intent",),
    sensors=("motor_angle", "accel", "extra"),
    telemetry=(
        SignalSpec("mode", "", "active mode"),
        SignalSpec("phase", "", "grasp phase (synchronised across motors)"),
        SignalSpec("pwm", "%", "PWM duty of each motor", motors=True),
        SignalSpec("f_bar", "mbar", "largest barometer of each motor's fingers", motors=True),
        SignalSpec("target", "mbar", "force target of each motor (eq 4)", motors=True),
        SignalSpec("band_energy_max", "LSB^2", "largest 400-800 Hz fingertip energy"),
        SignalSpec("table_contacts", "-", "fingertips above theta_re"),
        SignalSpec("place", "", "the about-to-place signal was received"),
    ),
    safe_action="none needed: the controller runs on its own sensors and two discrete signals",
    motors=(3, 3),
    build=build,
    intents=(
        IntentSpec("close", "start", "the start signal: reach & close (004 §III-A)"),
        IntentSpec(
            "release", "about to place", "unload once the fingertips feel the table (004 §III-C)"
        ),
        IntentSpec("open", "open & retreat", "open the hand now (004 §III-D)"),
    ),
    laws=(
        LawSpec(
            "force target",
            "f^ = ({f_min} + max({kp_s}·(1 − {mu}·n/s), 0))·c_FS",
            "target",
            "mbar",
            "004 eq 3-4",
        ),
        LawSpec(
            "load-lift-hold",
            "PWM = clamp({kp_n}·e + {kd_n}·de/dt, ±{c_cl}) + f_f(f^) + f_p(p),  e = f^ − f_Bar",
            "pwm",
            "%",
            "004 eq 2, 5",
        ),
    ),
    grip=GripSpec(
        (),
        (),
        "close",
        None,
        "open",
        doc="the start signal: reach & close to the force targets (g not used)",
    ),
)
