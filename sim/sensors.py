"""Sensor frames, ground truth and the device models that turn MuJoCo readings into them.

What a controller may read is a :class:`SensorFrame` (quantised, noisy, saturated like the
devices of the papers). What only plots and tests may read is :class:`GroundTruth`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from controllers.errors import check_range


@dataclass(frozen=True)
class FTReading:
    """A ThimbleSense-like fingertip reading, in the fingertip frame (x along the phalanx,
    z out of the finger pad).

    The contact quantities (``fn``, ``ft``, ``tau``, ``centroid``) come from intrinsic contact
    sensing on the fingertip capsule and are computed on first access: a controller that
    reads only the wrench does not pay for them.

    Attributes:
        force: Force the object exerts on the fingertip (3,) [N].
        torque: Torque about the sensor origin (3,) [Nm].
        capsule: The fingertip surface in the sensor frame: segment ends a, b (3,) [m] and
            radius [m].
    """

    force: np.ndarray
    torque: np.ndarray
    capsule: tuple[np.ndarray, np.ndarray, float]

    @cached_property
    def _contact(self) -> tuple[float, float, float, np.ndarray]:
        a, b, radius = self.capsule
        f, t = self.force, self.torque
        cen = contact_centroid_capsule(f, t, a, b, radius)
        if not np.isfinite(cen[0]):
            return 0.0, 0.0, 0.0, cen
        ab = b - a
        s0 = min(max(float((cen - a) @ ab) / float(ab @ ab), 0.0), 1.0)
        nrm = cen - (a + s0 * ab)
        nrm /= max(math.sqrt(float(nrm @ nrm)), 1e-12)
        fn = float(-(f @ nrm))
        ft_vec = f + fn * nrm
        m_c = np.array(  # torque about the centroid = t - cen x f
            [
                t[0] - (cen[1] * f[2] - cen[2] * f[1]),
                t[1] - (cen[2] * f[0] - cen[0] * f[2]),
                t[2] - (cen[0] * f[1] - cen[1] * f[0]),
            ]
        )
        return max(fn, 0.0), math.sqrt(float(ft_vec @ ft_vec)), float(m_c @ nrm), cen

    @property
    def fn(self) -> float:
        """Normal force magnitude [N] (component along the contact normal)."""
        return self._contact[0]

    @property
    def ft(self) -> float:
        """Tangential force magnitude [N]."""
        return self._contact[1]

    @property
    def tau(self) -> float:
        """Torsional torque about the contact normal [Nm]."""
        return self._contact[2]

    @property
    def centroid(self) -> np.ndarray:
        """Contact centroid (3,) [m] (intrinsic contact sensing); NaN without contact."""
        return self._contact[3]


@dataclass(frozen=True)
class SensorFrame:
    """Everything the hand's and arm's sensors report at one control tick.

    Attributes:
        t: Simulation time [s].
        motor_angle: Encoder angle of each motor's output shaft (n_motors,) [rad], quantised.
        motor_current: Measured motor current (n_motors,) [A] (Hall sensor, with noise).
        ft: F/T readings by finger name.
        fsr: FSR normal force by finger name [N] (0 below threshold, saturated, quantised).
        accel: Accelerometer samples since the previous frame, (n_acc, n_substeps, 3) [m/s^2],
            in each sensor's frame (x along the distal phalanx), gravity included.
        accel_fingers: Finger names of the rows of `accel`.
        arm_q: Arm joint angles (7,) [rad].
        arm_qd: Arm joint velocities (7,) [rad/s].
        tcp_pos: TCP position (3,) [m], world.
        tcp_rot: TCP rotation (3, 3), world.
    """

    t: float
    motor_angle: np.ndarray
    motor_current: np.ndarray
    ft: dict[str, FTReading]
    fsr: dict[str, float]
    accel: np.ndarray
    accel_fingers: tuple[str, ...]
    arm_q: np.ndarray
    arm_qd: np.ndarray
    tcp_pos: np.ndarray
    tcp_rot: np.ndarray


@dataclass(frozen=True)
class GroundTruth:
    """Simulator truth, for plots and tests only.

    Attributes:
        t: Simulation time [s].
        motor_angle: True output-shaft angle (n_motors,) [rad].
        motor_velocity: True output-shaft velocity (n_motors,) [rad/s].
        motor_current: Actual current after the current-loop lag (n_motors,) [A].
        motor_torque: Motor torque at the output shaft, N K_t I (n_motors,) [Nm].
        friction_torque: Transmission friction torque at the output shaft (n_motors,) [Nm].
        tendon_tension: Tension of each actuation tendon (n_motors,) [N].
        interaction_torque: Output-shaft torque of each motor spent on contacts,
            r (T - T_free(q_m)) (n_motors,) [Nm] (`sim.statics`); ~0 for a free hand.
        hand_q: Hand joint angles (n_joints,) [rad], in `HandSpec.joints` order.
        tip_normal_force: True normal contact force on each fingertip shell by finger [N].
        object_grip_force: Sum of the normal forces the hand presses on the object [N].
        object_load: Vertical force the hand carries for the object(s), i.e. weight minus
            table and string support [N].
    """

    t: float
    motor_angle: np.ndarray
    motor_velocity: np.ndarray
    motor_current: np.ndarray
    motor_torque: np.ndarray
    friction_torque: np.ndarray
    tendon_tension: np.ndarray
    interaction_torque: np.ndarray
    hand_q: np.ndarray
    tip_normal_force: dict[str, float]
    object_grip_force: float
    object_load: float


@dataclass(frozen=True)
class ObjectStatus:
    """Grasp outcome flags of the object on the table (sticky until reset, except `lifted`).

    Attributes:
        name: Object name.
        height: Height of the object above its rest height [m].
        lifted: Above its rest height by more than 2 cm while the hand touches it.
        dropped: Was lifted, then lost every hand contact while off the table.
        damaged: The hand's total normal force exceeded the object's fragility.
        peak_grip_force: Largest total normal force seen so far [N].
    """

    name: str
    height: float
    lifted: bool
    dropped: bool
    damaged: bool
    peak_grip_force: float


def sensor_adr(model: Any, name: str) -> int:
    """Index of sensor `name`'s first value in ``MjData.sensordata`` (`model`: an ``MjModel``)."""
    return int(model.sensor_adr[model.sensor(name).id])


def quantise(x: float, step: float) -> float:
    """Round `x` to the nearest multiple of `step` (halves to even, as np.round)."""
    return round(x / step) * step


def fsr_model(force: float, full_scale: float, threshold: float, resolution: float) -> float:
    """FSR reading [N]: 0 below `threshold`, saturated at `full_scale`, quantised."""
    if not math.isfinite(force) or force < threshold:
        return 0.0
    return min(quantise(force, resolution), full_scale)


def contact_centroid_capsule(
    force: np.ndarray, torque: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float
) -> np.ndarray:
    """Intrinsic contact sensing (Bicchi's hard-finger solution) on a capsule surface.

    The contact point p lies on the line of action {p : (p x f) = m} and on the capsule of
    segment [a, b] and `radius`, where the force enters the surface (the first intersection
    along the force direction). All vectors are in the sensor frame (origin at the torque
    reference point). Closed form: the line against the cylinder and both end spheres.
    Returns NaN (3,) if |f| is tiny; the nearest surface point if the line misses.
    """
    fx, fy, fz = float(force[0]), float(force[1]), float(force[2])
    fn2 = fx * fx + fy * fy + fz * fz
    if fn2 < 1e-8:
        return np.full(3, np.nan)
    mx, my, mz = float(torque[0]), float(torque[1]), float(torque[2])
    # closest point of the line of action to the origin, and its unit direction
    p = ((fy * mz - fz * my) / fn2, (fz * mx - fx * mz) / fn2, (fx * my - fy * mx) / fn2)
    inv = 1.0 / math.sqrt(fn2)
    u = (fx * inv, fy * inv, fz * inv)
    ax, ay, az = float(a[0]), float(a[1]), float(a[2])
    ab = (float(b[0]) - ax, float(b[1]) - ay, float(b[2]) - az)
    ab2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2]
    w = (p[0] - ax, p[1] - ay, p[2] - az)
    r2 = radius * radius
    best = math.inf

    def axial(lam: float) -> float:
        return (
            (w[0] + lam * u[0]) * ab[0] + (w[1] + lam * u[1]) * ab[1] + (w[2] + lam * u[2]) * ab[2]
        ) / ab2

    # cylinder: |e + lam d|^2 = r^2 with e, d the parts of w, u normal to the axis
    ku = (u[0] * ab[0] + u[1] * ab[1] + u[2] * ab[2]) / ab2
    kw = (w[0] * ab[0] + w[1] * ab[1] + w[2] * ab[2]) / ab2
    d = (u[0] - ku * ab[0], u[1] - ku * ab[1], u[2] - ku * ab[2])
    e = (w[0] - kw * ab[0], w[1] - kw * ab[1], w[2] - kw * ab[2])
    A = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if A > 1e-12:
        B = e[0] * d[0] + e[1] * d[1] + e[2] * d[2]
        C = e[0] * e[0] + e[1] * e[1] + e[2] * e[2] - r2
        disc = B * B - A * C
        if disc >= 0.0:
            for lam in ((-B - math.sqrt(disc)) / A, (-B + math.sqrt(disc)) / A):
                if 0.0 <= axial(lam) <= 1.0 and lam < best:
                    best = lam
    # end spheres: |w - c + lam u|^2 = r^2, valid beyond their end of the axis
    for c, beyond in (((0.0, 0.0, 0.0), -1.0), (ab, 1.0)):
        q = (w[0] - c[0], w[1] - c[1], w[2] - c[2])
        B = q[0] * u[0] + q[1] * u[1] + q[2] * u[2]
        C = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - r2
        disc = B * B - C
        if disc >= 0.0:
            for lam in (-B - math.sqrt(disc), -B + math.sqrt(disc)):
                s_ax = axial(lam)
                ok = s_ax <= 0.0 if beyond < 0 else s_ax >= 1.0
                if ok and lam < best:
                    best = lam
    if best < math.inf:
        return np.array([p[0] + best * u[0], p[1] + best * u[1], p[2] + best * u[2]])
    # the line misses the capsule: report the surface point nearest to it
    p0, uv, av, abv = np.array(p), np.array(u), np.asarray(a, float), np.array(ab)
    s0 = float(np.clip((p0 - av) @ abv / ab2, 0.0, 1.0))
    c0 = av + s0 * abv
    x = p0 + float((c0 - p0) @ uv) * uv
    n = x - c0
    return c0 + radius * n / max(float(np.linalg.norm(n)), 1e-12)


@dataclass(frozen=True)
class SlidingFsrParams:
    """What an FSR under a silicone pad reads while the object slides over the pad (the
    IH2's thumb and index FSRs, 002 §II-B; coefficients and their sources in docs/ih2.md).

    The pad sticks to the sliding object, shears, and lets go once per `slip_length` of
    sliding (stick-slip); the shear moves part of the pressure across the FSR's active area,
    so the reading ripples around the normal force as a sawtooth of `ripple` x F_n
    peak-to-peak that drops at every micro-slip. When the contact stops sliding, the pad
    relaxes to neutral with `relax_time` and the reading is the normal force again.

    Attributes:
        slip_length: Sliding distance per stick-slip cycle [m].
        ripple: Peak-to-peak amplitude of the sawtooth as a fraction of the normal force [-].
        relax_time: Time constant of the pad's return to neutral once sliding stops [s].
        stick_speed: Slip speed below which the contact counts as stuck [m/s].
        noise: White noise of the bridge and amplifier, referred to force [N RMS].
    """

    slip_length: float = 0.5e-3
    ripple: float = 0.5
    relax_time: float = 0.02
    stick_speed: float = 2.0e-3
    noise: float = 0.01

    def validate(self) -> None:
        """Raise ``ParameterError`` (a ValueError) naming the field, its range and unit if a
        coefficient is not finite or out of it."""
        for name, (lo, hi, unit) in _SLIDING_FSR_RANGES.items():
            check_range(f"SlidingFsrParams.{name}", getattr(self, name), lo, hi, unit)


#: Allowed range [lo, hi] and unit of each :class:`SlidingFsrParams` field.
_SLIDING_FSR_RANGES: dict[str, tuple[float, float, str]] = {
    "slip_length": (1e-6, 0.01, "m"),
    "ripple": (0.0, 1.0, "-"),
    "relax_time": (1e-4, 1.0, "s"),
    "stick_speed": (0.0, 1.0, "m/s"),
    "noise": (0.0, 1.0, "N"),
}


class SlidingFsr:
    """One pad's FSR with the stick-slip ripple of :class:`SlidingFsrParams`, then the
    device's threshold, saturation and quantisation (:func:`fsr_model`).

    Args:
        params: The pad's coefficients (validated here).
        full_scale: Saturation [N].
        threshold: Reading 0 below this [N].
        resolution: Quantisation step [N].
        rng: Noise generator (the pad's own: the plant's stream stays untouched).
    """

    def __init__(
        self,
        params: SlidingFsrParams,
        full_scale: float,
        threshold: float,
        resolution: float,
        rng: np.random.Generator,
    ) -> None:
        params.validate()
        self.params = params
        self.full_scale, self.threshold, self.resolution = full_scale, threshold, resolution
        self.rng = rng
        self.phase = 0.0
        """Pad shear state in [-1/2, 1/2): 0 neutral, +1/2 just before a micro-slip [-]."""

    def reset(self) -> None:
        """Pad at neutral (no stored shear)."""
        self.phase = 0.0

    def read(self, normal: float, slip_speed: float, dt: float) -> float:
        """The reading [N] for the pad's normal force `normal` [N] and the contact's slip
        speed `slip_speed` [m/s] over the last `dt` [s]; advances the pad state by `dt`.
        A non-finite input reads 0 and leaves the pad state unchanged."""
        p = self.params
        noise = p.noise * float(self.rng.standard_normal())
        if not (math.isfinite(normal) and math.isfinite(slip_speed) and math.isfinite(dt)):
            return 0.0
        if normal > 0.0 and slip_speed > p.stick_speed:
            s = self.phase + slip_speed * dt / p.slip_length
            self.phase = (s + 0.5) % 1.0 - 0.5  # each wrap is one micro-slip
        else:
            self.phase *= math.exp(-max(dt, 0.0) / p.relax_time)
        raw = normal * (1.0 + p.ripple * self.phase) + noise if normal > 0.0 else noise
        return fsr_model(raw, self.full_scale, self.threshold, self.resolution)
