"""Force/slip control of the IH2 Azzurra with the virtual finger (002 §II, eq 1-6; REFERENCE G).

Per control tick (one tick = one sample of 002's loop, read as 1 ms: see *Units*)::

    slip      s_k = sqrt(F_k);  alpha = 1 if max_k |s_k[n] - s_k[n-1]| > threshold else 0
    PI force  x_d,k = K_p1 sum(F_d,k - F_k) + K_p2 (F_d,k - F_k)           (002 eq 1)
    slip term e_s = K_p3 sum(alpha)                                       (002 eq 3)
    PD        u_k = r [-K_D xdot_k + K_P (x_d,k + e_s - x_k) + T_el(x_k)]   (002 eq 2, 4)
    balance   f_t = F_t n_t, f_i = F_i n_i (wrist frame, 002 eq 5);
              f_new = (f_t - f_i) / 2;  tau_new = J_aa^T f_new               (002 eq 6)
    thumb A/A u_aa = r [-K_D xdot + K_P (x_pre - x) + T_el(x)]
                     + (r / c_tm) (K_p9 e_tau + K_I int e_tau dt),
              e_tau = tau_new - tau_m,  tau_m = J_aa^T f_t (the thumb's actual A/A torque)

k runs over the two force-controlled digits: the thumb (F/E motor ``thumb_fe``) and the
*virtual finger* (002 §II-A: the long fingers as one finger opposing the thumb), whose force is
the sum of its members' FSRs (only the index carries one) and whose slider command drives every
member motor alike. A ``pinch`` (002 §IV) makes the index the only member; a ``close`` intent
with another grasp type takes index, middle and ring+little.

Units. 002 gives its gains without units, its slider in encoder counts (0 open ... 255 closed)
and its forces in N. We keep its numbers and read every integral and derivative per sample of
its loop, taken as 1 ms (our control tick): K_p1 [count/(N ms)], K_p3 [count/ms], the slip
threshold [sqrt(N)/ms] (= |d sqrt(F)/dt| > 0.15 per millisecond sample; at 1 kHz one 0.2 N FSR
step at F >= 0.4 N stays below it). K_P = K_p4 is read as mN of cable tension per count and
K_D as N s per count (with those, the slider loop is a soft spring the force integral moves:
docs/ih2.md). Our slider axis closes with +x, so the slip term enters with the sign that closes
(002 eq 2 writes ``- e_s`` on its own axis); the paper says the term makes "a smooth increment
of the applied grasping force in presence of slippage".

Slider x_k [count] = 255 (q_k - q_lo) / (q_hi - q_lo) from each motor's travel; the cable it
pulls is r_s (q - q_lo) [m]. T_el(x) [N] is the free finger's cable tension at x (torsion
springs and tendon, 002 eq 7-8 statics): the feed-forward that holds the springs. Finger
kinematics (pad positions and normals in the wrist frame) use joint angles estimated from the
slider by the same statics (the real hand measures only the sliders). The IH2 geometry below
mirrors ``sim/hands/ih2.py`` (a test checks it against the MuJoCo model).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from controllers.declaration import (
    ControllerSpec,
    IntentSpec,
    LawSpec,
    ParamSpec,
    SignalSpec,
    check_all,
)
from controllers.errors import ParameterError
from controllers.errors import check_range as _check
from controllers.grip_spec import GripSpec
from controllers.interfaces import (
    ActuatorCommand,
    ActuatorLimits,
    ControlFrame,
    Telemetry,
    motor_angles,
)

MODES: tuple[str, ...] = ("force_slip", "preshape", "hold", "open")
#: Encoder counts of the slider's travel (002 §III-A: 0 open ... 255 closed).
COUNTS = 255.0
#: One sample of 002's loop [s] (our reading: the 1 ms control tick).
SAMPLE = 1e-3
#: 002 Table II reference forces (index, thumb) [N] by object.
TABLE_II: dict[str, tuple[float, float]] = {
    "ball_60": (0.70, 0.71),
    "ball_35": (0.63, 0.62),
    "glass": (0.59, 0.57),
}


@dataclass(frozen=True)
class Chain:
    """A finger's kinematics at zero joint angles, wrist (hand-base) frame.

    Attributes:
        anchors: Joint points (n, 3) [m].
        axes: Unit joint axes (n, 3).
        pad: FSR pad centre (3,) [m].
        normal: Unit pad normal (3,), out of the pad.
        cable: Cable moment arm c_i of each joint (n,) [m] (0: not on this motor's cable).
        stiffness: Torsion spring K_i of each joint (n,) [Nm/rad].
        q_max: Upper joint limit (n,) [rad].
    """

    anchors: np.ndarray
    axes: np.ndarray
    pad: np.ndarray
    normal: np.ndarray
    cable: np.ndarray
    stiffness: np.ndarray
    q_max: np.ndarray


def _k(c: float, t: float, q: float) -> float:
    """Spring K = c T / q_max [Nm/rad] (the hand module's `_flex`)."""
    return c * t / q


#: TM (A/A) joint range [rad] of the IH2 model: the angle between the thumb's rest and
#: opposed directions (``sim/softhand._thumb_frame``).
TM_MAX = 1.462109
#: Pulley radii r_mcp, r_pip [m] and slider drive radius [m] (``sim/hands/ih2.py``).
R_MCP, R_PIP, R_SLIDER = 0.008, 0.006, 0.01
#: Thumb A/A cable moment arm [m] and tendon stiffness [N/m] (``sim/hands/ih2.py``).
C_TM, K_TENDON = 0.006, 4000.0

#: The thumb's chain (``sim/hands/ih2.py``: its base ``THUMB_BASE`` (0.055, 0.035, 0.01), the
#: SoftHand's thumb moved by (0.03, 0, -0.01) m).
THUMB = Chain(
    anchors=np.array(
        [[0.055, 0.035, 0.01], [0.075614, 0.073937, 0.019162], [0.091647, 0.104222, 0.026288]]
    ),  # fmt: skip
    axes=np.array(
        [
            [0.85245, -0.362701, -0.376533],
            [-0.541495, 0.453273, -0.708045],
            [-0.541495, 0.453273, -0.708045],
        ]
    ),  # fmt: skip
    pad=np.array([0.100361, 0.111871, 0.02452]),
    normal=np.array([0.704939, -0.214101, -0.676182]),
    cable=np.array([C_TM, R_MCP, R_PIP]),
    stiffness=np.array([_k(C_TM, 6.0, TM_MAX), _k(R_MCP, 8.0, 1.0), _k(R_PIP, 14.0, 1.2)]),
    q_max=np.array([TM_MAX, 1.0, 1.2]),
)
INDEX = Chain(
    anchors=np.array([[0.113, 0.0315, 0.0], [0.160846, 0.035336, 0.0]]),
    axes=np.array([[0.079915, -0.996802, 0.0], [0.079915, -0.996802, 0.0]]),
    pad=np.array([0.181505, 0.036992, 0.00513]),
    normal=np.array([0.0, 0.0, 1.0]),
    cable=np.array([R_MCP, R_PIP]),
    stiffness=np.array([_k(R_MCP, 8.0, 1.45), _k(R_PIP, 14.0, 1.6)]),
    q_max=np.array([1.45, 1.6]),
)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about unit `axis` by `angle` [rad] (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


def forward(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pad position (3,) [m], pad normal (3,), joint points (n, 3) [m] and axes (n, 3) at joint
    angles `q` (n,) [rad], wrist frame (product of exponentials of the zero-angle chain)."""
    R = np.eye(3)
    p = np.zeros(3)  # the chain's transform so far: x -> R x + p
    anchors = np.empty_like(chain.anchors)
    axes = np.empty_like(chain.axes)
    for j in range(len(q)):
        a = R @ chain.anchors[j] + p
        w = R @ chain.axes[j]
        anchors[j], axes[j] = a, w
        Rj = _rot(w, float(q[j]))
        R, p = Rj @ R, Rj @ (p - a) + a
    return R @ chain.pad + p, R @ chain.normal, anchors, axes


def tension_table(
    cable: np.ndarray, stiffness: np.ndarray, q_max: np.ndarray, k_t: float
) -> tuple[np.ndarray, np.ndarray]:
    """(pulled cable [m], tension [N]) knots of a free finger's statics: each joint settles at
    q_i = min(c_i T / K_i, q_max_i) and the tendon stretches T / k_t, so the pulled cable is
    L(T) = sum c_i q_i(T) + T / k_t, piecewise linear between the joints' limit tensions."""
    on = cable > 0.0
    c, k, qm = cable[on], stiffness[on], q_max[on]
    knots = np.unique(np.concatenate([[0.0], k * qm / c, [k.max() * qm.max() / c.min() + 1e3]]))
    length = np.array([float(np.sum(c * np.minimum(c * t / k, qm)) + t / k_t) for t in knots])
    return length, knots


def joint_angles(chain: Chain, tension: float) -> np.ndarray:
    """Free-finger joint angles (n,) [rad] at cable `tension` [N]: min(c T / K, q_max)."""
    return np.minimum(chain.cable * tension / chain.stiffness, chain.q_max)


@dataclass(frozen=True)
class ForceSlipParams:
    """Attributes (002 §IV gains; units as read in the module docstring):
    f_ref_index: Reference normal force of the virtual finger (index FSR) [N] (002 Table II,
        60 mm ball).
    f_ref_thumb: Reference normal force of the thumb [N] (002 Table II, 60 mm ball).
    f_ref_power: Reference normal force of both digits in a power grasp (a ``close`` intent
        with a grasp other than ``pinch``) [N] (our choice: 002 gives references for the
        pinch only. In a power grasp the object rests on the phalanges and the palm, the
        FSRs at the tips carry a part of the grip: the console's one-click pick of the
        0.35 kg mug, docs/ih2.md, measured lifted at 5 N and dropped in the lift at 3 N).
    kp1: Integral gain of the force loop K_p1 = K_p5 [count/(N ms)] (002 §IV: 0.1).
    kp2: Proportional gain of the force loop K_p2 = K_p6 [count/N] (002 §IV: 1).
    kp3: Slip-term gain K_p3 = K_p7 [count/ms] (002 §IV: 4; 0 disables the slip loop).
    kp4: Slider stiffness K_P = K_p4 = K_p8 [mN/count] (002 §IV: 80).
    kd: Slider damping K_D = K_d1 = K_d2 [N s/count] (002 §IV: 0.004).
    kp9: Proportional gain of the thumb A/A torque loop K_p9 [-] (002 §IV: 1).
    ki: Integral gain of the thumb A/A torque loop K_I [1/s] (002 §IV: 10).
    slip_threshold: Slip threshold on |d sqrt(F)/dt| [sqrt(N)/ms] (002 §IV: 0.15).
    aa_preset: Thumb A/A angle of the pinch [deg] (002 §IV: 86; clipped to the model's TM
        range, 83.8 deg = fully opposed).
    velocity_cutoff: Cut-off of the slider velocity filter [Hz] (our choice: the 8-bit
        encoder's 2.3-count steps stay below 1 N of damping force).
    slip_min_force: Slip is detected only while both digits read at least this force [N], in
        the previous and the current sample: the object is pinched (our choice; 002 does not
        say how it ignores contact onset). It keeps out (docs/ih2.md, *Grasp chatter*): the
        first FSR steps of one digit touching alone (0 -> 0.2 -> 0.4 N, and the bounce of a
        digit landing on the object, 0.4 -> 0.8 -> 0.4 N, exceed the threshold); a digit
        losing the contact (a drop or a bounce, not a slip of a pinched object); and the
        quantisation toggle of a grip resting near 0.3 N (0.2 <-> 0.4 N: sqrt(0.4) -
        sqrt(0.2) = 0.18). On the 0.2 N grid both readings are then >= 0.4 N, where one
        0.2 N step stays under the 0.15 threshold (sqrt(0.6) - sqrt(0.4) = 0.14).
    pinch_latch: > 0 (the default, 50 ms): the pinch is *latched* once both digits have
        read >= ``slip_min_force`` for this long [ms], and released once they have not for
        this long; while latched every sample over the threshold is a slip, a pad bouncing
        off the object (reading 0) included: 002's plain threshold on a held grasp, the
        contact onset kept out (our choice; docs/ih2.md, *Why the slip term changed no
        outcome, and the friction*: a pushed ball sliding out of the pinch rattles between
        the pads, and the per-sample rule rejected 56-71 of its first 100 samples over the
        threshold). 0: the per-sample rule above (both digits loaded in the previous and
        the current sample).
    """

    f_ref_index: float = 0.70
    f_ref_thumb: float = 0.71
    f_ref_power: float = 5.0
    kp1: float = 0.1
    kp2: float = 1.0
    kp3: float = 4.0
    kp4: float = 80.0
    kd: float = 0.004
    kp9: float = 1.0
    ki: float = 10.0
    slip_threshold: float = 0.15
    aa_preset: float = 86.0
    velocity_cutoff: float = 20.0
    slip_min_force: float = 0.3
    pinch_latch: float = 50.0

    def validate(self) -> None:
        check_all(self, PARAMS)


_D = ForceSlipParams()
PARAMS = (
    ParamSpec("f_ref_index", _D.f_ref_index, 0.0, 20.0, "N", "virtual-finger force reference"),
    ParamSpec("f_ref_thumb", _D.f_ref_thumb, 0.0, 20.0, "N", "thumb force reference"),
    ParamSpec("f_ref_power", _D.f_ref_power, 0.0, 20.0, "N", "force reference, power grasp"),
    ParamSpec("kp1", _D.kp1, 0.0, 10.0, "count/(N ms)", "force-loop integral gain K_p1"),
    ParamSpec("kp2", _D.kp2, 0.0, 100.0, "count/N", "force-loop proportional gain K_p2"),
    ParamSpec("kp3", _D.kp3, 0.0, 100.0, "count/ms", "slip-term gain K_p3 (0: off)"),
    ParamSpec("kp4", _D.kp4, 0.0, 2000.0, "mN/count", "slider stiffness K_P"),
    ParamSpec("kd", _D.kd, 0.0, 0.1, "N s/count", "slider damping K_D"),
    ParamSpec("kp9", _D.kp9, 0.0, 10.0, "-", "thumb A/A torque-loop gain K_p9"),
    ParamSpec("ki", _D.ki, 0.0, 100.0, "1/s", "thumb A/A torque-loop integral gain K_I"),
    ParamSpec("slip_threshold", _D.slip_threshold, 0.01, 5.0, "sqrt(N)/ms", "slip threshold"),
    ParamSpec("aa_preset", _D.aa_preset, 0.0, 90.0, "deg", "thumb A/A preset of the pinch"),
    ParamSpec("velocity_cutoff", _D.velocity_cutoff, 1.0, 500.0, "Hz", "slider velocity filter"),
    ParamSpec(
        "slip_min_force",
        _D.slip_min_force,
        0.0,
        20.0,
        "N",
        "slip detected while both digits read this",
    ),
    ParamSpec("pinch_latch", _D.pinch_latch, 0.0, 1000.0, "ms", "pinch latch (0: off)"),
)
#: Motor names of the IH2 (``sim/hands/ih2.py``), in actuation order.
MOTORS = ("thumb_fe", "index_fe", "middle_fe", "ring_little_fe", "thumb_aa")
#: Virtual-finger members by grasp type.
VIRTUAL_FINGER = {"pinch": ("index_fe",), "power": ("index_fe", "middle_fe", "ring_little_fe")}


class ForceSlipController:
    """002's force/slip controller on the five IH2 motors.

    Args:
        limits: Actuator limits of the IH2 (motor names must be :data:`MOTORS`).
        params: Gains and references (validated).
        dt: Control period [s] (1 ms: one sample of 002's loop).
    """

    name = "ih2_force_slip"

    def __init__(
        self, limits: ActuatorLimits, params: ForceSlipParams | None = None, dt: float = 0.001
    ) -> None:
        _check("dt", dt, 1e-4, 0.02, "s")
        if tuple(limits.names) != MOTORS:
            raise ParameterError(f"limits.names must be {MOTORS}, got {limits.names}")
        self.dt = float(dt)
        self.n = 5
        self.i_max = np.asarray(limits.current_limit, dtype=float)
        self.kt = np.asarray(limits.torque_per_amp, dtype=float)
        rng = np.asarray(limits.angle_range, dtype=float)
        self.q_lo, self.span = rng[:, 0].copy(), rng[:, 1] - rng[:, 0]
        #: Cable per count of each slider [m/count].
        self.m_per_count = R_SLIDER * self.span / COUNTS
        fe_t = (THUMB.cable[1:], THUMB.stiffness[1:], THUMB.q_max[1:])
        fe_i = (INDEX.cable, INDEX.stiffness, INDEX.q_max)
        ring = (  # ring + little on one cable
            np.concatenate([INDEX.cable, INDEX.cable]),
            np.concatenate([INDEX.stiffness, INDEX.stiffness]),
            np.concatenate([INDEX.q_max, INDEX.q_max]),
        )
        aa = (THUMB.cable[:1], THUMB.stiffness[:1], THUMB.q_max[:1])
        tables = [tension_table(c, k, qm, K_TENDON) for c, k, qm in (fe_t, fe_i, fe_i, ring, aa)]
        # knots in counts, as lists for a cheap scalar lookup in the tick
        self._tables = [
            ([float(v) for v in ln / self.m_per_count[m]], [float(v) for v in t])
            for m, (ln, t) in enumerate(tables)
        ]
        self._kin: dict[tuple[float, float, float], tuple[float, ...]] = {}
        self.params = params or ForceSlipParams()
        self.params.validate()
        self.mode = "open"
        self.grasp = "pinch"
        self._hold_x: list[float] = [0.0] * self.n
        self._watchdog = False
        self._intent_t: float | None = None
        self._x = [0.0] * self.n
        self._i_max = [float(v) for v in self.i_max]
        self._kt = [float(v) for v in self.kt]
        self._tau_lim = self._kt[4] * self._i_max[4] * C_TM / R_SLIDER
        self._members = {g: [MOTORS.index(m) for m in ms] for g, ms in VIRTUAL_FINGER.items()}
        self._reset_state()
        self._gains()

    def _gains(self) -> None:
        self._a = math.exp(-2.0 * math.pi * self.params.velocity_cutoff * self.dt)

    def _reset_state(self) -> None:
        self._f_int = [0.0, 0.0]  # sum of force errors (thumb, virtual finger) [N ms]
        self._s_prev: list[float] | None = None
        self._pinched_ms = 0.0  # time both digits have read >= slip_min_force [ms]
        self._loose_ms = 0.0  # time they have not [ms]
        self._latched = False  # the pinch is latched (``pinch_latch`` > 0)
        self._rate = [0.0, 0.0]  # |d sqrt(F)/dt| [sqrt(N)/ms]
        self.alpha = 0
        self._slip_sum = 0.0  # sum of alpha [ms]
        self._tau_int = 0.0  # A/A torque-error integral [Nm s]
        self._xd = [0.0] * self.n
        self._xdot = [0.0] * self.n
        self._f = [0.0, 0.0]
        self._tau_new = 0.0
        self._i = [0.0] * self.n

    # ------------------------------------------------------------------ configuration
    def set_params(self, params: ForceSlipParams | None = None, **changes: Any) -> None:
        """Swap gains (whole `params` or flat names); validated first, nothing changes on error."""
        checked = SPEC.check_params(changes)
        new = replace(params or self.params, **checked)
        new.validate()
        self.params = new
        self._gains()

    def reset_slip_term(self) -> None:
        """Clear the slip integral (e_s = K_p3 sum(alpha) back to 0); the force loop, the
        detector's history and the pinch latch are kept (the experiment's pushes start each
        variant from the same grasp, ``server/experiments/ih2_slip.py``)."""
        self._slip_sum = 0.0

    def set_mode(self, name: str) -> None:
        """``force_slip`` grasps, ``preshape`` opposes the thumb (A/A at its preset, the other
        sliders open), ``hold`` freezes the sliders, ``open`` opens (and clears the force and
        slip integrals)."""
        SPEC.check_mode(name)
        if name == "hold":
            self._hold_x = list(self._x)
        if name == "open":
            self._reset_state()
        self.mode = name

    def set_reference(self, q_ref: float | None, motor: int = 0) -> None:
        """Not used: the references are forces (``f_ref_*``); rejects any call by design."""
        raise ParameterError("ih2_force_slip takes force references: set params f_ref_index/thumb")

    def watchdog_enter(self, action: str, ramp: float) -> None:
        """Stale operator input: ``open`` opens the hand; any other action keeps the grasp
        (the force loop holds the object)."""
        self._watchdog = True
        if action == "open":
            self.set_mode("open")

    def watchdog_leave(self) -> None:
        self._watchdog = False

    def watchdog_safe(self) -> dict[str, float] | None:
        if not self._watchdog:
            return None
        return {"thumb_force": float(self._f[0]), "finger_force": float(self._f[1])}

    # ------------------------------------------------------------------ helpers
    def slider(self, q: np.ndarray) -> np.ndarray:
        """Slider positions (5,) [count] (0 open ... 255 closed) from motor angles [rad]."""
        return COUNTS * (q - self.q_lo) / self.span

    def elastic_tension(self, motor: int, x: float) -> float:
        """T_el [N]: the free finger's cable tension at slider `x` [count] (linear between
        the statics' knots, :func:`tension_table`)."""
        xs, ts = self._tables[motor]
        if x <= 0.0:
            return 0.0
        j = min(bisect.bisect_right(xs, x), len(xs) - 1)
        x0, x1 = xs[j - 1], xs[j]
        return ts[j - 1] + (ts[j] - ts[j - 1]) * (x - x0) / (x1 - x0)

    def references(self) -> tuple[float, float]:
        """Force references (thumb, virtual finger) [N] of the grasp in use: Table II's
        ``f_ref_thumb``, ``f_ref_index`` for a pinch, ``f_ref_power`` for both otherwise."""
        p = self.params
        if self.grasp == "pinch":
            return p.f_ref_thumb, p.f_ref_index
        return p.f_ref_power, p.f_ref_power

    def aa_preset_counts(self) -> float:
        """Slider position [count] of the thumb A/A preset (its free statics)."""
        q = min(math.radians(self.params.aa_preset), TM_MAX)
        t = THUMB.stiffness[0] * q / C_TM
        return (C_TM * q + t / K_TENDON) / self.m_per_count[4]

    def _kinematics(self, x0: float, x1: float, x4: float) -> tuple[float, ...]:
        """(J_aa (3,) [m/rad], n_t (3,), n_i (3,)) at sliders thumb F/E `x0`, index `x1` and
        thumb A/A `x4` [count], wrist frame; cached (the sliders take encoder-step values)."""
        key = (x0, x1, x4)
        hit = self._kin.get(key)
        if hit is not None:
            return hit
        t_fe, t_aa = self.elastic_tension(0, x0), self.elastic_tension(4, x4)
        qt = np.concatenate([joint_angles(THUMB, t_aa)[:1], joint_angles(THUMB, t_fe)[1:]])
        qi = joint_angles(INDEX, self.elastic_tension(1, x1))
        p_t, n_t, anchors, axes = forward(THUMB, qt)
        _, n_i, _, _ = forward(INDEX, qi)
        j_aa = np.cross(axes[0], p_t - anchors[0])  # thumb pad velocity per TM rate [m/rad]
        out = tuple(float(v) for v in (*j_aa, *n_t, *n_i))
        if len(self._kin) > 4096:
            self._kin.clear()
        self._kin[key] = out
        return out

    def aa_torques(self, x, f_thumb: float, f_index: float) -> tuple[float, float]:
        """(tau_new, tau_m) [Nm] at the TM joint (002 eq 5-6): the FSR forces [N] along their
        pad normals in the wrist frame, f_t = F_t n_t and f_i = F_i n_i, at the joint angles
        the sliders `x` (5,) [count] give by the free statics; the balanced thumb force
        f_new = (f_t - f_i) / 2 (equal and opposite to the virtual finger's);
        tau_new = J_aa^T f_new and the thumb's actual A/A torque tau_m = J_aa^T f_t."""
        k = self._kinematics(float(x[0]), float(x[1]), float(x[4]))
        jn_t = k[0] * k[3] + k[1] * k[4] + k[2] * k[5]
        jn_i = k[0] * k[6] + k[1] * k[7] + k[2] * k[8]
        tau_m = f_thumb * jn_t
        return 0.5 * (tau_m - f_index * jn_i), tau_m

    # ------------------------------------------------------------------ control
    def reset(self, frame: ControlFrame) -> None:
        """Start from the measured sliders, integrals cleared."""
        self._x = [float(v) for v in self.slider(motor_angles(frame, self.n))]
        self._reset_state()
        self._hold_x = list(self._x)
        self._intent_t = frame.intent.t if frame.intent is not None else None

    def _take_intent(self, frame: ControlFrame) -> None:
        it = frame.intent
        if it is None or it.t == self._intent_t:
            return
        self._intent_t = it.t
        if it.action == "close":
            self.grasp = "pinch" if (it.grasp or "pinch") == "pinch" else "power"
            self.set_mode("force_slip")
        elif it.action in ("open", "release"):
            self.set_mode("open")
        else:
            self.set_mode("hold")

    def _detect(self, f: list[float]) -> int:
        """alpha (0/1): |d sqrt(F)/dt| per 1 ms sample of either digit over the threshold,
        while both digits are loaded (``slip_min_force``) in both samples, or, with
        ``pinch_latch`` > 0, while the pinch is latched (:class:`ForceSlipParams`)."""
        p = self.params
        s = [math.sqrt(max(v, 0.0)) for v in f]
        prev = self._s_prev if self._s_prev is not None else s
        scale = SAMPLE / self.dt
        rate = [abs(a - b) * scale for a, b in zip(s, prev, strict=True)]
        self._rate = rate
        self._s_prev = s
        pinched_now = min(s) ** 2 >= p.slip_min_force
        over = int(rate[0] > p.slip_threshold or rate[1] > p.slip_threshold)
        if p.pinch_latch <= 0.0:
            return over if pinched_now and min(prev) ** 2 >= p.slip_min_force else 0
        n_ms = self.dt / SAMPLE
        if pinched_now:
            self._pinched_ms += n_ms
            self._loose_ms = 0.0
        else:
            self._pinched_ms = 0.0
            self._loose_ms += n_ms
        if self._latched and self._loose_ms >= p.pinch_latch:
            self._latched = False
        was = self._latched
        if self._pinched_ms >= p.pinch_latch:
            self._latched = True
        return over if was else 0

    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        q = motor_angles(frame, self.n)
        p = self.params
        if not self._watchdog:
            self._take_intent(frame)
        n, dt = self.n, self.dt
        x = [COUNTS * (q[m] - self.q_lo[m]) / self.span[m] for m in range(n)]
        a = self._a
        xdot = [
            a * v + (1.0 - a) * (xn - xo) / dt
            for v, xn, xo in zip(self._xdot, x, self._x, strict=True)
        ]
        self._xdot, self._x = xdot, x
        f_t = float(frame.fsr.get("thumb", 0.0))
        f_i = float(frame.fsr.get("index", 0.0))
        f_t = f_t if math.isfinite(f_t) else 0.0
        f_i = f_i if math.isfinite(f_i) else 0.0
        self._f = [f_t, f_i]
        self.alpha = self._detect(self._f)
        n_ms = dt / SAMPLE  # samples of 002's loop in this tick
        xd = [0.0] * n
        if self.mode == "force_slip":
            r_t, r_i = self.references()
            e_t, e_i = r_t - f_t, r_i - f_i
            # anti-windup: the references stay within the slider's reach (+ squeeze margin)
            lo, hi = -COUNTS / max(p.kp1, 1e-9), 4.0 * COUNTS / max(p.kp1, 1e-9)
            fi = self._f_int
            fi[0] = min(max(fi[0] + e_t * n_ms, lo), hi)
            fi[1] = min(max(fi[1] + e_i * n_ms, lo), hi)
            self._slip_sum += self.alpha * n_ms
            e_s = p.kp3 * self._slip_sum
            xd[0] = p.kp1 * fi[0] + p.kp2 * e_t + e_s  # thumb [count]
            ref_vf = p.kp1 * fi[1] + p.kp2 * e_i + e_s  # virtual finger [count]
            for m in self._members[self.grasp]:
                xd[m] = ref_vf
            xd[4] = self.aa_preset_counts()
        elif self.mode == "preshape":
            xd[4] = self.aa_preset_counts()
        elif self.mode == "hold":
            xd = [float(v) for v in self._hold_x]
        self._xd = xd
        k_p, k_d = p.kp4 * 1e-3, p.kd
        torque = [
            R_SLIDER * (-k_d * xdot[m] + k_p * (xd[m] - x[m]) + self.elastic_tension(m, x[m]))
            for m in range(n)
        ]
        if self.mode == "force_slip":
            self._tau_new, tau_m = self.aa_torques(x, f_t, f_i)
            # the balance needs both digits on the object; otherwise the preset alone
            e_tau = self._tau_new - tau_m if min(f_t, f_i) > 0.0 else 0.0
            lim = self._tau_lim
            self._tau_int = min(max(self._tau_int + e_tau * dt, -lim), lim)
            torque[4] += (R_SLIDER / C_TM) * (p.kp9 * e_tau + p.ki * self._tau_int)
        i_max, kt = self._i_max, self._kt
        cmd = [min(max(torque[m] / kt[m], -i_max[m]), i_max[m]) for m in range(n)]
        self._i = cmd
        return ActuatorCommand(np.array(cmd))

    def telemetry(self) -> Telemetry:
        """mode; grasp; fsr_thumb, fsr_index [N]; f_ref_thumb, f_ref_index [N] (the grasp's
        references, :meth:`references`); slip_rate
        [sqrt(N)/ms] (largest of both digits); alpha [0/1]; slip_term e_s [count]; tau_aa
        (tau_new) [Nm]; slider, slider_ref [count] and current_cmd [A] per motor."""
        p = self.params
        r_t, r_i = self.references()
        return {
            "mode": self.mode,
            "grasp": self.grasp,
            "fsr_thumb": float(self._f[0]),
            "fsr_index": float(self._f[1]),
            "f_ref_thumb": r_t,
            "f_ref_index": r_i,
            "slip_rate": max(self._rate),
            "alpha": float(self.alpha),
            "slip_term": p.kp3 * self._slip_sum,
            "tau_aa": self._tau_new,
            "slider": [float(v) for v in self._x],
            "slider_ref": [float(v) for v in self._xd],
            "current_cmd": [float(v) for v in self._i],
        }


def build(limits: ActuatorLimits, disturbance: Any, dt: float) -> ForceSlipController:
    """The controller for the IH2 of `limits` (no disturbance model)."""
    return ForceSlipController(limits, dt=dt)


SPEC = ControllerSpec(
    name="ih2_force_slip",
    description="002 force/slip control of the IH2 Azzurra: PI force loops on the thumb and "
    "virtual-finger FSRs to slider references, slip term from |d sqrt(F)/dt|, PD in slider "
    "space with the elastic tension, thumb A/A balanced by tau = J^T F",
    modes=MODES,
    default_mode="open",
    params=PARAMS,
    inputs=("intent",),
    sensors=("motor_angle", "motor_current", "fsr"),
    telemetry=(
        SignalSpec("mode", "", "active mode"),
        SignalSpec("grasp", "", "grasp type (virtual-finger members)"),
        SignalSpec("fsr_thumb", "N", "thumb FSR force"),
        SignalSpec("fsr_index", "N", "index FSR force (virtual finger)"),
        SignalSpec("f_ref_thumb", "N", "thumb force reference of the grasp"),
        SignalSpec("f_ref_index", "N", "virtual-finger force reference of the grasp"),
        SignalSpec("slip_rate", "sqrt(N)/ms", "|d sqrt(F)/dt|, larger digit"),
        SignalSpec("alpha", "-", "slip detected (0/1)"),
        SignalSpec("slip_term", "count", "e_s = K_p3 sum(alpha)"),
        SignalSpec("tau_aa", "Nm", "balanced thumb A/A torque tau_new = J^T F"),
        SignalSpec("slider", "count", "slider position of each motor", motors=True),
        SignalSpec("slider_ref", "count", "slider reference of each motor", motors=True),
        SignalSpec("current_cmd", "A", "commanded current of each motor", motors=True),
    ),
    safe_action="the grasp is kept under force control (min_stiffness, hold) or the hand "
    "opens (open)",
    motors=(5, 5),
    build=build,
    intents=(
        IntentSpec("close", "grasp", "pinch (or grasp {power}) under force/slip control (002)"),
        IntentSpec("hold", "hold", "hold the sliders where they are"),
        IntentSpec("release", "release", "open the hand"),
        IntentSpec("open", "open", "open the hand"),
    ),
    laws=(
        LawSpec(
            "force loop",
            "x_d = {kp1}·Σ(F_d − F) + {kp2}·(F_d − F),  F_d = {f_ref_thumb} N (thumb), "
            "{f_ref_index} N (virtual finger) in a pinch, {f_ref_power} N in a power grasp",
            "slider_ref",
            "count",
            "002 eq 1",
        ),
        LawSpec(
            "slip term",
            "e_s = {kp3}·Σα,  α = 1 when |d√F/dt| > {slip_threshold}",
            "slip_term",
            "count",
            "002 eq 3",
        ),
    ),
    grip=GripSpec(
        (),
        (),
        "close",
        "power",
        "open",
        doc="the force/slip grip on close (power grasp at f_ref_power; g not used)",
    ),
)
