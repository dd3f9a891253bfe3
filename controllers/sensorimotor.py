"""Sensorimotor-inspired grasping of a dexterous prosthetic hand (003 §III; REFERENCE §H).

The laws are pure functions in ``controllers/sensorimotor_laws.py``; this module runs them
(docs/sensorimotor.md: equation -> code, parameters).

One motor per finger (003 §II: five two-link fingers, both joints of a finger on one motor,
plus a thumb abduction motor). Per control tick, for each finger motor i with a fingertip
tactile sensor (``ControlFrame.tip_contact``: the effective tactile unit's normal and shear
force, "the tactile unit with the maximum normal force", §III-C1)::

    posture     theta_0,i = lo_i + c_i (hi_i - lo_i), c_i -> w_i (close) or 0 (open) at
                closure_rate (the EMG classifier's grasp posture, §III-A; w_i = 1 for the
                posture's fingers); under the reflex capped at theta_c,i + contact_margin
                from the tip's first contact at the motor angle theta_c,i (reach-to-grasp)
    ratio       mu_i = f_shear,i / f_normal,i                                   (eq 7)
                eq 6 reads mu_load,i = (f_shear,i - f_shear0,i)+ / f_normal,i, f_shear0 the
                shear when the grip settled (settle_time after the probe)
    target      mu* = mu_s zeta_p                                               (eq 3)
    admittance  theta_adj,i = theta_0,i - f_normal,i / (K_i + s D)              (eq 4)
                discretised exactly for a force held over the period T (zero-order hold):
                y[k] = a y[k-1] + (1 - a) f[k] / K,  a = exp(-K T / D),  theta_adj = theta_0 - y
    stiffness   dK_i = T K_P (K_s e_i + K_sD de_i/dt),  e_i = mu_eff,i - mu*       (eq 6)
    coordinate  dK = max_i dK_i over the gripping fingers; K_i[T+1] = K_i[T] + dK  (eq 5, 13)
    contact     object stiffness K_o = (F - F_0) / (x - x_0), F, x the means of the n samples
                after the contact, F_0, x_0 at the contact (eq 8-10); soft (< 2 N/mm),
                medium (2-15), hard (> 15) -> initial grasping force f_init (0.1-1.5, 1.5-2.5,
                > 2.5 N)
    slip        q_i = 1 when the Haar detail energy d_j^2 of the raw ratio >= d_s (eq 11-12);
                on a slip zeta_p -= 0.1, down to 0.6 (§III-C3)
    tracking    I_i = clip((k_t (theta_adj,i - theta_i) - d_t dtheta_i/dt) / (N K_t)_i, +-I_max)

What 003 leaves open and what we chose (the paper's words quoted):

* eq 6 as printed, dK = K_P (K_s mu + K_sD dmu/dt), is positive for any ratio: the grip would
  tighten without end. We read mu there as the ratio's deviation from eq 3's goal, "real-time
  adjusting of the grasping force to make the measured ratio of the shear-to-normal forces
  meet" mu_s zeta_p: e = mu - mu*. K then rises while the ratio exceeds the target and falls
  while it is below, and holds the ratio at the target (its integral action).
* The initial force: "the prosthetic hand grasped the object with a small contact force based
  on the estimated stiffness". We make f_init a floor of the normal force inside eq 6: the
  ratio it reads is mu_eff = max(mu, mu* f_init / f_normal) (clipped to :data:`RATIO_MAX`), so
  a finger below f_init raises K until it presses f_init, and the shear raises it beyond
  (f_normal -> max(f_init, f_shear / mu*)). Until the object is classified, f_init is 0 and K
  stays at ``k_init``.
* eq 8's x is "the angle"; the classes are in N/mm: x is read as the fingertip travel, the
  finger's summed joint angles times ``joint_radius`` [mm/rad] when the hand publishes them
  (``ControlFrame.extra["joint_angle"]``, (5, 2) [rad], rows :data:`FINGERS`), else the motor
  angle times ``tip_radius`` [mm/rad] (which reads the cable's compliance too).
* How theta_0 evolves after contact 003 does not say: read as its reach-to-grasp, the
  posture closes until the tip touches, then (under the reflex) stops ``contact_margin`` past
  the motor angle of that contact, and eq 4's f/K sets the force; the cap is lifted when the
  finger is free again. Under ``open_loop`` (M1, no tactile feedback) the posture runs on.
* The shear eq 6 reads as load is the shear gained since the grip settled: a finger
  curling onto an object slides its tip along it and reads a shear of the closing (the
  fingers' kinematics, ratio ~0.5 on 003's hand), which is no load. The reference f_shear0
  follows the reading for ``settle_time`` after the probe, then is kept.
* eq 11-12: the detail coefficient is computed at every tick over the last 2^j ratio samples
  (an undecimated Haar transform, j = ``haar_level``), orthonormal scaling
  d_j = 2^(-j/2) (sum of the older half - sum of the newer half). 003 also feeds d^2 to "an
  SVM-based one-class classification"; we keep the threshold of eq 12 alone (the threshold
  0.1 of Fig. 7). A slip is counted on the rising edge of q and lowers zeta_p once per
  ``slip_refractory``; zeta_p returns to its initial value when the hand lets go of the object.
* ``f_max`` (12 N, §II) is a ceiling of the normal force inside eq 6, as f_init is its floor:
  mu_eff = min(max(mu, mu* f_init / f_normal), mu* f_max / f_normal), so a finger pressing
  more than f_max lowers its K (its own eq 6, not eq 13's max of the others) until it presses
  f_max: f_normal -> clip(f_shear / mu*, f_init, f_max). On 003's hand (sim/hands/hit.py) the
  mug's wrap put the tips at their friction cone (ratio ~0.6 whatever the force: the fingers'
  kinematics, not the load) and K only stopped growing: the tips pressed 14-15 N, above 003's
  12 N. K stays in [``k_min``, ``k_max``].
* The inner "trajectory-tracking controller" is a PD on each motor's output angle.

Modes: ``sensorimotor`` (the reflex, 003's M3), ``open_loop`` (003's M1: "controlled by the EMG
pattern recognition classifier with position control", no reflex: theta_ref = theta_0; the
ratio, the stiffness estimate and the slip flags are still computed for the telemetry),
``hold`` (the posture frozen; the reflex keeps acting if it did) and ``open`` (the posture to
open, the reflex released). The classifier's output reaches the controller as intents
(``controllers.emg_pattern.INTENT_OF_CLASS``): ``close`` with grasp ``power``, ``tip``
(``pinch``) or ``tripod``; ``open``/``release``; ``hold``.

Motors and fingers: a motor drives the fingers named in its name (``thumb``, ``index``,
``middle``, ``ring``, ``little``, e.g. ``ring_little_fe``); a name ending in ``_aa`` or
``_abd`` (or containing ``abduction``) is an abduction motor: position only, closed in every
grasp. A motor without a finger name or without a tactile reading is position controlled.
The hand's closing order (``ActuatorLimits.close_delay``) delays each motor's posture on a
close (003's hand: the thumb A/A first, sim/hands/hit.py); every posture opens at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from controllers.declaration import ControllerSpec, IntentSpec, LawSpec, SignalSpec
from controllers.errors import ParameterError
from controllers.errors import check_range as _check
from controllers.grip_spec import GripSpec
from controllers.interfaces import (
    ActuatorCommand,
    ActuatorLimits,
    ControlFrame,
    Intent,
    Telemetry,
    TipContact,
    motor_angles,
)
from controllers.position import MAX_CLOSE_DELAY
from controllers.sensorimotor_laws import (
    RATIO_MAX,
    HaarSlipDetector,
    admittance_yield,
    coordinated_increment,
    lowered_margin,
    object_stiffness,
    ratio_target,
    shear_normal_ratio,
    stiffness_class,
    stiffness_increment,
)
from controllers.sensorimotor_params import PARAM_NAMES, PARAMS, SensorimotorParams

MODES: tuple[str, ...] = ("sensorimotor", "open_loop", "hold", "open")
#: Finger names a motor name may contain (003 §II: five fingers).
FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
#: Fingers closed by each grasp posture of 003's classifier (None: every finger); ``pinch``
#: is the platform's name of the tip grasp.
POSTURES: dict[str, tuple[str, ...] | None] = {
    "power": None,
    "tip": ("thumb", "index"),
    "pinch": ("thumb", "index"),
    "tripod": ("thumb", "index", "middle"),
}
#: Largest tactile force accepted [N] (003 Table I: 20 N range; beyond 1 kN a reading is bad).
FORCE_MAX = 1000.0
#: Finger states (telemetry ``finger_state``): no contact, probing eq 8-10, gripping.
FREE, PROBE, GRIP = 0, 1, 2
#: Object classes (telemetry ``stiffness_class``): not classified, soft, medium, hard.
CLASSES: tuple[str, ...] = ("none", "soft", "medium", "hard")


# --------------------------------------------------------------------------- motors
def motor_fingers(names: Sequence[str]) -> tuple[tuple[str, ...], ...]:
    """The fingers each motor drives (the :data:`FINGERS` in its name); () for an abduction
    motor (:func:`is_abduction`) or a name with no finger."""
    return tuple(
        () if is_abduction(n) else tuple(f for f in FINGERS if f in n.split("_")) for n in names
    )


def is_abduction(name: str) -> bool:
    """A thumb (or finger) abduction motor: name ending in ``_aa``/``_abd`` or containing
    ``abduction``."""
    return name.endswith(("_aa", "_abd")) or "abduction" in name


class SensorimotorController:
    """003's sensorimotor-inspired grasping controller on n finger motors.

    Args:
        limits: Actuator limits (n motors, each with its name: :func:`motor_fingers`).
        params: Parameters (validated).
        dt: Control period T [s].
    """

    name = "sensorimotor"

    def __init__(
        self,
        limits: ActuatorLimits,
        params: SensorimotorParams | None = None,
        dt: float = 0.001,
    ) -> None:
        _check("dt", dt, 1e-5, 0.1, "s")
        n = limits.n_motors
        if not 1 <= n <= 16:
            raise ParameterError(f"limits: need 1 to 16 motors, got {n}")
        i_max = np.asarray(limits.current_limit, dtype=float)
        kt = np.asarray(limits.torque_per_amp, dtype=float)
        rng = np.asarray(limits.angle_range, dtype=float)
        if i_max.shape != (n,) or kt.shape != (n,) or rng.shape != (n, 2):
            raise ParameterError(f"limits: need ({n},) currents, ({n},) N K_t, ({n}, 2) ranges")
        for i in range(n):
            _check(f"limits.current_limit[{i}]", float(i_max[i]), 0.0, 1e3, "A")
            _check(f"limits.torque_per_amp[{i}]", float(kt[i]), 1e-9, 1e6, "Nm/A")
            lo, hi = float(rng[i, 0]), float(rng[i, 1])
            _check(f"limits.angle_range[{i}][0]", lo, -1e3, 1e3, "rad")
            _check(f"limits.angle_range[{i}][1]", hi, lo + 1e-6, 1e3, "rad")
        self.n = n
        self.dt = float(dt)
        self.names = tuple(limits.names) or tuple(f"m{i}" for i in range(n))
        if len(self.names) != n:
            raise ParameterError(f"limits.names: need {n} names, got {self.names}")
        self.fingers = motor_fingers(self.names)
        self.abduction = tuple(is_abduction(m) for m in self.names)
        delay = np.zeros(n) if limits.close_delay is None else limits.close_delay
        delay = np.asarray(delay, dtype=float)
        if delay.shape != (n,):
            raise ParameterError(
                f"limits.close_delay must be {n} numbers [s], got {delay.tolist()}"
            )
        for i in range(n):
            name = f"limits.close_delay[{i}] ({self.names[i]})"
            _check(name, float(delay[i]), 0.0, MAX_CLOSE_DELAY, "s")
        #: The hand's closing order: motor i's posture starts closing this long after the
        #: close intent [s] (``ActuatorLimits.close_delay``); it opens at once.
        self.close_delay = [float(v) for v in delay]
        self._close_t = -math.inf  # time of the last close intent [s]
        self._i_max = [float(v) for v in i_max]
        self._kt = [float(v) for v in kt]
        self._lo = [float(v) for v in rng[:, 0]]
        self._span = [float(v) for v in rng[:, 1] - rng[:, 0]]
        self.mode = "sensorimotor"
        self._base = "sensorimotor"  # the mode hold / open came from (reflex on or off)
        self.grasp = "power"
        self._watchdog: str | None = None
        self._before_watchdog = self.mode
        self._override: list[float | None] = [None] * n
        self._intent_t: float | None = None
        self._intent_target: float | None = None
        self._weights = [1.0] * n
        self._c = [0.0] * n
        self._q = [0.0] * n
        self._qd = [0.0] * n
        self._ref = list(self._lo)
        self._cmd = [0.0] * n
        self.rejected_inputs = 0
        self.slip_events = 0
        self.set_params(params or SensorimotorParams())
        self._reset_fingers()

    # ------------------------------------------------------------------ configuration
    def set_params(self, params: SensorimotorParams | None = None, **changes: Any) -> None:
        """Swap the parameters (a whole object or flat names); validated first, nothing
        changes on error. A new ``zeta_p`` becomes the margin in use too."""
        for k in changes:
            if k not in PARAM_NAMES:
                SPEC.param(k)  # raises naming the field and the valid names
        base = params or getattr(self, "params", None) or SensorimotorParams()
        new = replace(base, **{k: SPEC.param(k).check(v) for k, v in changes.items()})
        new.validate()
        old = getattr(self, "params", None)
        self.params = new
        self._a_v = math.exp(-2.0 * math.pi * new.velocity_cutoff * self.dt)
        self._a_mu = math.exp(-2.0 * math.pi * new.ratio_cutoff * self.dt)
        if old is None or old.zeta_p != new.zeta_p or not hasattr(self, "zeta"):
            self.zeta = new.zeta_p
        self.zeta = min(max(self.zeta, new.zeta_min), new.zeta_p)
        if old is None or (old.haar_level, old.slip_threshold) != (
            new.haar_level,
            new.slip_threshold,
        ):
            self._detectors = [
                HaarSlipDetector(int(new.haar_level), new.slip_threshold) for _ in range(self.n)
            ]

    def set_mode(self, name: str) -> None:
        """``sensorimotor`` (the reflex), ``open_loop`` (position control, 003's M1),
        ``hold`` (freeze the posture), ``open`` (open, the reflex released)."""
        SPEC.check_mode(name)
        if name in ("sensorimotor", "open_loop"):
            self._base = name
        if name == "open":
            self._intent_target = 0.0
            self._reset_fingers()  # the reflex released: every finger free, zeta_p initial
        self.mode = name

    def set_reference(self, q_ref: float | None, motor: int = 0) -> None:
        """Override motor `motor`'s posture angle theta_0 with `q_ref` [rad] (in its range);
        None: back to the operator's posture."""
        if not (isinstance(motor, int) and not isinstance(motor, bool) and 0 <= motor < self.n):
            raise ParameterError(
                f"motor must be in [0, {self.n - 1}] ({self.n} motors), got {motor!r}"
            )
        if q_ref is not None:
            lo, hi = self._lo[motor], self._lo[motor] + self._span[motor]
            _check(f"q_ref of motor {motor}", q_ref, lo, hi, "rad")
            q_ref = float(q_ref)
        self._override[motor] = q_ref

    def watchdog_enter(self, action: str, ramp: float) -> None:
        """Stale operator input: ``open`` opens the hand at closure_rate; ``hold`` and
        ``min_stiffness`` freeze the posture (the reflex keeps the grasp on its own sensors:
        a stale operator link must not drop the object)."""
        if self._watchdog is None:
            self._before_watchdog = self.mode
        self._watchdog = "open" if action == "open" else "hold"
        self.set_mode(self._watchdog)

    def watchdog_leave(self) -> None:
        """Fresh operator input: back to the mode before the watchdog (after ``open`` the
        posture stays open until the operator's next ``close``)."""
        if self._watchdog is not None:
            self._watchdog = None
            self.set_mode(self._before_watchdog)

    def watchdog_safe(self) -> dict[str, float] | None:
        """None until safe (hold: at once; open: every motor's posture at 0), then the largest
        closure [0-1] and the margin zeta_p [-]."""
        if self._watchdog is None:
            return None
        c = max(self._c)
        if self._watchdog == "open" and c > 1e-6:
            return None
        return {"closure": c, "zeta_p": self.zeta}

    # ------------------------------------------------------------------ state
    def _reset_fingers(self) -> None:
        n = self.n
        p = self.params
        self.zeta = p.zeta_p
        self._state = [FREE] * n
        self._k = [p.k_init] * n
        self._y = [0.0] * n  # admittance yield theta_0 - theta_adj [rad]
        self._fn = [0.0] * n
        self._ft = [0.0] * n
        self._mu = [0.0] * n  # raw ratio (eq 7)
        self._mu_f = [0.0] * n  # filtered effective ratio (eq 6's input)
        self._f_init = [0.0] * n
        self._k_obj = [0.0] * n
        self._cls = [0] * n
        self._slip = [False] * n  # q of eq 12
        self._slip_edge = [False] * n  # q rose this tick
        self._probe: list[list[float]] = [[0.0, 0.0, 0.0, 0.0, 0.0] for _ in range(n)]
        self._lost = [0.0] * n  # time without contact while gripping [s]
        #: posture cap theta_c + contact_margin from the tip's first contact [rad] (None: none)
        self._cap: list[float | None] = [None] * n
        self._ft_ref = [0.0] * n  # shear reference: the shear at the grip's settling [N]
        self._t_grip = [0.0] * n  # time in grip [s]
        self._eff = [0] * n  # the effective tactile unit's row in FINGERS
        self._dk = 0.0
        self._dk_i = [0.0] * n
        self._t_slip = -math.inf
        for d in self._detectors:
            d.clear()

    def reset(self, frame: ControlFrame) -> None:
        """Start from the measured angles (posture = where each motor is: bumpless), every
        finger free, zeta_p at its initial value."""
        q = motor_angles(frame, self.n)
        for i in range(self.n):
            qi = float(q[i])
            self._c[i] = min(max((qi - self._lo[i]) / self._span[i], 0.0), 1.0)
            self._q[i] = qi
            self._ref[i] = qi
        self._qd = [0.0] * self.n
        self._cmd = [0.0] * self.n
        self._intent_target = None
        self._intent_t = frame.intent.t if frame.intent is not None else None
        self._reset_fingers()

    def _take_intent(self, it: Intent | None) -> None:
        if it is None or it.t == self._intent_t:
            return
        self._intent_t = it.t
        if it.action == "close":
            self._close_t = it.t
            grasp = it.grasp if it.grasp in POSTURES else "power"
            self.grasp = grasp
            words = POSTURES[grasp]
            self._weights = [
                1.0 if (words is None or not fs or any(f in words for f in fs)) else 0.0
                for fs in self.fingers
            ]
            self._intent_target = 1.0
            if self.mode == "open":
                self.mode = self._base
        elif it.action in ("open", "release"):
            self._intent_target = 0.0
        else:  # hold
            self._intent_target = None

    def _reading(self, i: int, contacts: Any) -> tuple[float, float]:
        """(f_normal, f_shear) [N] of motor i's effective tactile unit: the largest normal
        force among its fingers' readings; a reading that is not finite or not in
        [0, FORCE_MAX] N is rejected (the last valid one kept, ``rejected_inputs`` counts)."""
        best: TipContact | None = None
        for f in self.fingers[i]:
            c = contacts.get(f)
            if c is None:
                continue
            try:
                fn, ft = float(c.fn), float(c.ft)
            except (AttributeError, TypeError, ValueError):
                fn = ft = math.nan
            if not (0.0 <= fn <= FORCE_MAX and 0.0 <= ft <= FORCE_MAX):  # NaN fails too
                self.rejected_inputs += 1
                return self._fn[i], self._ft[i]
            if best is None or fn > best.fn:
                best = TipContact(fn, ft)
                self._eff[i] = FINGERS.index(f)
        if best is None:
            return 0.0, 0.0
        return best.fn, best.ft

    # ------------------------------------------------------------------ control
    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        """One period: posture, sensing, the reflex (eq 3-13), the tracking loop. Raises only
        on non-finite motor angles (``motor_angles``); bad tactile readings are rejected."""
        q = motor_angles(frame, self.n)
        p, dt, n = self.params, self.dt, self.n
        if self._watchdog is None:
            self._take_intent(frame.intent)
        mode = self.mode
        reflex = self._base == "sensorimotor" and mode != "open"
        rate = p.closure_rate * dt
        target = 0.0 if mode == "open" else (None if mode == "hold" else self._intent_target)
        contacts = frame.tip_contact
        joints = self._joints(frame.extra)
        a_v, a_mu = self._a_v, self._a_mu
        mu_star = ratio_target(p.mu_s, self.zeta)
        grip: list[int] = []
        for i in range(n):
            if target is not None:
                c_goal = target * self._weights[i]
                if c_goal > self._c[i] and frame.t - self._close_t < self.close_delay[i]:
                    c_goal = self._c[i]  # the closing order: this motor closes later
                self._c[i] += min(max(c_goal - self._c[i], -rate), rate)
            qi = float(q[i])
            self._qd[i] = a_v * self._qd[i] + (1.0 - a_v) * (qi - self._q[i]) / dt
            self._q[i] = qi
            if not self.fingers[i]:
                continue
            fn, ft = self._reading(i, contacts)
            self._fn[i], self._ft[i] = fn, ft
            mu = shear_normal_ratio(fn, ft, p.f_contact)
            self._mu[i] = mu
            if mode == "open":
                continue
            self._sense(i, qi, self._travel(i, qi, joints), fn, ft, mu)
            if self._state[i] == GRIP and fn >= p.f_contact:
                grip.append(i)
                f_init = self._f_init[i]
                # eq 6 reads the shear gained since the grip settled (the kinematic shear of
                # the closing is no load), with the f_init floor and the f_max ceiling (docs)
                mu_load = max(ft - self._ft_ref[i], 0.0) / fn
                mu_eff = min(max(mu_load, mu_star * f_init / fn), mu_star * p.f_max / fn, RATIO_MAX)
                mu_f_old = self._mu_f[i]
                mu_f = a_mu * mu_f_old + (1.0 - a_mu) * mu_eff
                self._mu_f[i] = mu_f
                e_dot = (mu_f - mu_f_old) / dt
                self._dk_i[i] = stiffness_increment(mu_f - mu_star, e_dot, p.k_p, p.k_s, p.k_sd, dt)
            else:
                self._dk_i[i] = 0.0
        # eq 13: one dK for every gripping finger; eq 5: K[T+1] = K[T] + dK
        self._dk = dk = coordinated_increment(self._dk_i[i] for i in grip)
        if reflex:
            for i in grip:
                # above f_max a finger follows its own eq 6 (negative under the ceiling),
                # never the others' increase
                step = min(self._dk_i[i], 0.0) if self._fn[i] >= p.f_max else dk
                self._k[i] = min(max(self._k[i] + step, p.k_min), p.k_max)
            if any(self._slip_edge[i] for i in grip) and self._t_slip_ok(frame.t):
                self.zeta = lowered_margin(self.zeta, p.zeta_step, p.zeta_min)
        if not any(s != FREE for s in self._state):
            self.zeta = p.zeta_p  # the hand let go: a new grasp starts at the initial margin
        return self._track(reflex)

    def _t_slip_ok(self, t: float) -> bool:
        """A slip lowers the margin at most once per ``slip_refractory`` [s]."""
        if t - self._t_slip < self.params.slip_refractory:
            return False
        self._t_slip = t
        self.slip_events += 1
        return True

    def _joints(self, extra: Any) -> np.ndarray | None:
        """The hand's joint angles (5, 2) [rad] from ``extra["joint_angle"]`` (rows
        :data:`FINGERS`), or None when the hand publishes none or they are not finite
        (``rejected_inputs`` counts a bad one; eq 8 then reads the motor angle)."""
        a = extra.get("joint_angle") if hasattr(extra, "get") else None
        if a is None:
            return None
        try:
            arr = np.asarray(a, dtype=float).reshape(len(FINGERS), -1)
        except (TypeError, ValueError):
            arr = None
        if arr is None or not np.all(np.isfinite(arr)):
            self.rejected_inputs += 1
            return None
        return arr

    def _travel(self, i: int, qi: float, joints: np.ndarray | None) -> float:
        """eq 8's x of motor i [mm]: its effective finger's summed joint angles times
        ``joint_radius`` when the hand publishes them, else the motor angle times
        ``tip_radius`` (through the cable's compliance)."""
        if joints is None:
            return qi * self.params.tip_radius
        return float(joints[self._eff[i]].sum()) * self.params.joint_radius

    def _sense(self, i: int, qi: float, x: float, fn: float, ft: float, mu: float) -> None:
        """Finger i's contact state: free -> probe at contact (the posture capped
        ``contact_margin`` past the motor angle `qi` [rad] there); the probe's n samples of
        force and travel `x` [mm] -> eq 8-10 and the class -> grip; the shear reference
        follows the shear `ft` [N] for ``settle_time``; a grip without contact for
        ``release_time`` -> free. The Haar detector (eq 11-12) runs while gripping in
        contact."""
        p = self.params
        state = self._state[i]
        contact = fn >= p.f_contact
        was_slip = self._slip[i]
        self._slip[i] = self._slip_edge[i] = False
        if state == FREE:
            if contact:
                self._state[i] = PROBE
                self._probe[i] = [fn, x, 0.0, 0.0, 0.0]
                self._k[i] = p.k_init
                if self._cap[i] is None:
                    self._cap[i] = qi + p.contact_margin
        elif state == PROBE:
            if not contact:
                self._state[i] = FREE
                self._cap[i] = None  # a bounce: the next contact sets the cap
                return
            pr = self._probe[i]
            pr[2] += fn
            pr[3] += x
            pr[4] += 1.0
            f_mean, x_mean = pr[2] / pr[4], pr[3] / pr[4]
            if pr[4] >= p.n_samples or f_mean - pr[0] >= p.probe_force:
                k_obj = object_stiffness(pr[0], pr[1], f_mean, x_mean)
                cls = stiffness_class(k_obj, p.soft_max, p.hard_min)
                self._k_obj[i] = k_obj
                self._cls[i] = cls
                self._f_init[i] = (p.f_init_soft, p.f_init_medium, p.f_init_hard)[cls - 1]
                self._state[i] = GRIP
                self._lost[i] = 0.0
                self._t_grip[i] = 0.0
                self._ft_ref[i] = ft
                mu_star = ratio_target(p.mu_s, self.zeta)
                self._mu_f[i] = min(max(0.0, mu_star * self._f_init[i] / fn), RATIO_MAX)
                self._detectors[i].clear()
        elif contact:
            self._lost[i] = 0.0
            if self._t_grip[i] < p.settle_time:
                self._ft_ref[i] = ft  # the grip settles: its shear is the closing's
            self._t_grip[i] += self.dt
            slip = self._detectors[i].push(mu)
            self._slip[i] = slip
            self._slip_edge[i] = slip and not was_slip  # the rising edge of q
        else:
            self._detectors[i].clear()
            self._lost[i] += self.dt
            if self._lost[i] >= p.release_time:
                self._state[i] = FREE
                self._cap[i] = None  # the object is gone: the posture closes on
                self._ft_ref[i] = 0.0
                self._k[i] = p.k_init
                self._cls[i] = 0
                self._f_init[i] = 0.0

    def _track(self, reflex: bool) -> ActuatorCommand:
        """eq 4 on each sensed finger (reflex on), then the inner PD to theta_adj."""
        p, dt = self.params, self.dt
        kp, kd = p.track_stiffness, p.track_damping
        for i in range(self.n):
            lo, span = self._lo[i], self._span[i]
            o = self._override[i]
            theta0 = o if o is not None and self.mode != "open" else lo + self._c[i] * span
            cap = self._cap[i]
            if reflex and cap is not None and o is None:
                theta0 = min(theta0, cap)  # reach-to-grasp: held near the contact angle
            if reflex and self.fingers[i]:
                fn = self._fn[i] if self._state[i] != FREE else 0.0
                self._y[i] = admittance_yield(self._y[i], fn, self._k[i], p.damping, dt)
            else:
                self._y[i] = 0.0
            ref = min(max(theta0 - self._y[i], lo), lo + span)
            self._ref[i] = ref
            tau = kp * (ref - self._q[i]) - kd * self._qd[i]
            i_max = self._i_max[i]
            self._cmd[i] = min(max(tau / self._kt[i], -i_max), i_max)
        return ActuatorCommand(np.array(self._cmd))

    def telemetry(self) -> Telemetry:
        """mode; grasp; zeta_p and ratio_target [-]; delta_k (eq 13) [N/rad]; slip_events;
        per motor: ratio [-], k_virtual [N/rad], slip [0/1], slip_energy d^2 [-],
        f_normal, f_shear, f_init, shear_ref [N], object_stiffness [N/mm] (1e9: the finger did
        not move), stiffness_class (0 none, 1 soft, 2 medium, 3 hard), finger_state (0 free,
        1 probe, 2 grip), motor_ref, motor_q [rad], current_cmd [A]."""
        return {
            "mode": self.mode,
            "grasp": self.grasp,
            "zeta_p": self.zeta,
            "ratio_target": ratio_target(self.params.mu_s, self.zeta),
            "delta_k": self._dk,
            "slip_events": float(self.slip_events),
            "ratio": list(self._mu),
            "k_virtual": list(self._k),
            "slip": [1.0 if s else 0.0 for s in self._slip],
            "slip_energy": [d.energy for d in self._detectors],
            "f_normal": list(self._fn),
            "f_shear": list(self._ft),
            "f_init": list(self._f_init),
            "shear_ref": list(self._ft_ref),
            "object_stiffness": [min(k, 1e9) for k in self._k_obj],
            "stiffness_class": [float(c) for c in self._cls],
            "finger_state": [float(s) for s in self._state],
            "motor_ref": list(self._ref),
            "motor_q": list(self._q),
            "current_cmd": list(self._cmd),
        }


def build(limits: ActuatorLimits, disturbance: Any, dt: float) -> SensorimotorController:
    """The controller for the hand of `limits` (no disturbance model)."""
    return SensorimotorController(limits, dt=dt)


def _per_motor(name: str, unit: str, doc: str) -> SignalSpec:
    return SignalSpec(name, unit, doc, motors=True)


SPEC = ControllerSpec(
    name="sensorimotor",
    description="003 sensorimotor-inspired grasping: per-finger admittance whose virtual "
    "stiffness holds the shear/normal ratio at mu_s zeta_p, object stiffness classes at "
    "contact, Haar-wavelet slip detection lowering zeta_p, eq 13 coordination",
    modes=MODES,
    default_mode="sensorimotor",
    params=PARAMS,
    inputs=("intent",),
    sensors=("motor_angle", "tip_contact"),
    telemetry=(
        SignalSpec("mode", "", "active mode"),
        SignalSpec("grasp", "", "grasp posture (power, tip, tripod)"),
        SignalSpec("zeta_p", "-", "grasping safety margin in use (eq 3)"),
        SignalSpec("ratio_target", "-", "target shear/normal ratio mu_s zeta_p (eq 3)"),
        SignalSpec("delta_k", "N/rad", "coordinated stiffness step max_i dK_i (eq 13)"),
        SignalSpec("slip_events", "-", "slips acted on (one per slip_refractory)"),
        _per_motor("ratio", "-", "shear/normal ratio of each finger (eq 7)"),
        _per_motor("k_virtual", "N/rad", "virtual stiffness K of each finger (eq 4-5)"),
        _per_motor("slip", "-", "slip detected this tick (eq 12)"),
        _per_motor("slip_energy", "-", "Haar detail energy d^2 (eq 12)"),
        _per_motor("f_normal", "N", "normal force of the effective tactile unit"),
        _per_motor("f_shear", "N", "shear force of the effective tactile unit"),
        _per_motor("f_init", "N", "initial grasping force of the object's class"),
        _per_motor("shear_ref", "N", "shear at the grip's settling, not read as load (eq 6)"),
        _per_motor("object_stiffness", "N/mm", "object stiffness at contact (eq 8)"),
        _per_motor("stiffness_class", "-", "0 none, 1 soft, 2 medium, 3 hard"),
        _per_motor("finger_state", "-", "0 free, 1 probing, 2 gripping"),
        _per_motor("motor_ref", "rad", "reference angle theta_adj of each motor"),
        _per_motor("motor_q", "rad", "encoder angle of each motor"),
        _per_motor("current_cmd", "A", "commanded current of each motor"),
    ),
    safe_action="the posture is frozen and the reflex keeps the grasp (min_stiffness, hold) "
    "or the hand opens at closure_rate (open)",
    # 003's hand: five finger motors and the thumb's abduction (§II). A hand with fewer motors
    # has no motor per finger (the SoftHand's one synergy, the IH2's ring + little, the KIT's
    # three), and its tips carry no shear/normal sensing but the SoftHand's: the reflex would
    # not act (docs/hit_hand.md, "Platform gaps": the session checks only the motor count)
    motors=(6, 16),
    build=build,
    intents=(
        IntentSpec("close", "grasp", "close to the posture {power, tip, tripod} (003 §III-B)"),
        IntentSpec("hold", "hold", "freeze the posture; the reflex keeps acting"),
        IntentSpec("release", "release", "open the hand"),
        IntentSpec("open", "open", "open the hand"),
    ),
    laws=(
        LawSpec(
            "admittance",
            "θ_adj = θ_0 − f_n/(K + s·{damping}),  K[T+1] = K[T] + max_i ΔK_i",
            "motor_ref",
            "rad",
            "003 eq 4-5, 13",
        ),
        LawSpec(
            "stiffness",
            "ΔK_i = T·{k_p}·({k_s}·(μ_i − {mu_s}·ζ_p) + {k_sd}·dμ_i/dt),  "
            "μ_i = min(max((f_t − f_t0)/f_n, {mu_s}·ζ_p·f_init/f_n), {mu_s}·ζ_p·{f_max}/f_n)",
            "delta_k",
            "N/rad",
            "003 eq 3, 6-7",
        ),
        LawSpec(
            "slip",
            "ζ_p −= {zeta_step} (≥ {zeta_min}) when d_j² ≥ {slip_threshold}",
            "zeta_p",
            "-",
            "003 eq 11-12, Fig. 7",
        ),
    ),
    grip=GripSpec((), (), "close", "power", "open", doc="close to the power posture (g not used)"),
)
