"""Sensor frames, ground truth and the device models that turn MuJoCo readings into them.

What a controller may read is a :class:`SensorFrame` (quantised, noisy, saturated like the
devices of the papers). What only plots and tests may read is :class:`GroundTruth`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FTReading:
    """A ThimbleSense-like fingertip reading, in the fingertip frame (x along the phalanx,
    z out of the finger pad).

    Attributes:
        force: Force the object exerts on the fingertip (3,) [N].
        torque: Torque about the sensor origin (3,) [Nm].
        fn: Normal force magnitude [N] (component along the contact normal).
        ft: Tangential force magnitude [N].
        tau: Torsional torque about the contact normal [Nm].
        centroid: Contact centroid (3,) [m] (intrinsic contact sensing); NaN without contact.
    """

    force: np.ndarray
    torque: np.ndarray
    fn: float
    ft: float
    tau: float
    centroid: np.ndarray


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


def quantise(x: np.ndarray | float, step: float) -> np.ndarray:
    """Round to the nearest multiple of `step`."""
    return np.round(np.asarray(x) / step) * step


def fsr_model(force: float, full_scale: float, threshold: float, resolution: float) -> float:
    """FSR reading [N]: 0 below `threshold`, saturated at `full_scale`, quantised."""
    if not np.isfinite(force) or force < threshold:
        return 0.0
    return min(float(quantise(force, resolution)), full_scale)


def contact_centroid_capsule(
    force: np.ndarray, torque: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float
) -> np.ndarray:
    """Intrinsic contact sensing (Bicchi's hard-finger solution) on a capsule surface.

    The contact point p lies on the line of action {p : (p x f) = m} and on the capsule of
    segment [a, b] and `radius`, where the force enters the surface. All vectors are in the
    sensor frame (origin at the torque reference point). Returns NaN (3,) if |f| is tiny.
    """
    fn2 = float(force @ force)
    if fn2 < 1e-8:
        return np.full(3, np.nan)
    p0 = np.cross(force, torque) / fn2  # closest point of the line of action to the origin
    u = force / np.sqrt(fn2)
    ab = b - a
    ab2 = float(ab @ ab)

    def dist(lam: float) -> float:
        x = p0 + lam * u
        s = np.clip((x - a) @ ab / ab2, 0.0, 1.0)
        return float(np.linalg.norm(x - (a + s * ab))) - radius

    # The force pushes into the surface: walk backwards along u from inside to outside.
    s0 = np.clip((p0 - a) @ ab / ab2, 0.0, 1.0)
    c = a + s0 * ab
    lam_in = float((c - p0) @ u)  # point of the line nearest the segment
    if dist(lam_in) > 0.0:  # line misses the capsule: report nearest surface point
        x = p0 + lam_in * u
        n = x - c
        return c + radius * n / max(np.linalg.norm(n), 1e-12)
    lo, hi = lam_in - 4.0 * radius - np.sqrt(ab2), lam_in  # dist(lo) > 0 >= dist(hi)
    for _ in range(24):  # bracket width / 2^24: sub-micrometre
        mid = 0.5 * (lo + hi)
        if dist(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return p0 + 0.5 * (lo + hi) * u
