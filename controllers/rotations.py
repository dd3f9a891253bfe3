"""Rotation maps shared by the arm controllers: exp (Rodrigues) and log (axis-angle)."""

from __future__ import annotations

import math

import numpy as np


def axis_angle(R: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Log map: axis-angle vector (3,) [rad] of the rotation matrix R (3, 3).

    Scalar arithmetic on the nine entries (numpy calls on 3-vectors cost more than the math).
    Near 0 the vector is vee(R - R^T) / 2; near pi the axis comes from the diagonal, with each
    component's sign taken from vee(R - R^T) (+ where that is 0).

    Args:
        R: Rotation matrix (3, 3).
        out: Optional (3,) array to write the result into (returned).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.ravel().tolist()
    cos = min(max((r00 + r11 + r22 - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos)
    vx, vy, vz = r21 - r12, r02 - r20, r10 - r01
    s = math.sin(angle)
    if s < 1e-6:
        if cos > 0:  # small angle: log(R) ~ vee(R - R^T) / 2
            x, y, z = 0.5 * vx, 0.5 * vy, 0.5 * vz
        else:  # angle ~ pi: axis from the symmetric part
            ax = math.sqrt(max((r00 + 1.0) / 2.0, 0.0)) * (1.0 if vx >= 0.0 else -1.0)
            ay = math.sqrt(max((r11 + 1.0) / 2.0, 0.0)) * (1.0 if vy >= 0.0 else -1.0)
            az = math.sqrt(max((r22 + 1.0) / 2.0, 0.0)) * (1.0 if vz >= 0.0 else -1.0)
            n = max(math.sqrt(ax * ax + ay * ay + az * az), 1e-12)
            x, y, z = angle * ax / n, angle * ay / n, angle * az / n
    else:
        c = angle / (2.0 * s)
        x, y, z = c * vx, c * vy, c * vz
    if out is None:
        return np.array([x, y, z])
    out[0], out[1], out[2] = x, y, z
    return out


def rotation_from_axis_angle(w: np.ndarray) -> np.ndarray:
    """Exp map (Rodrigues): rotation matrix (3, 3) of the axis-angle vector w (3,) [rad]."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx
