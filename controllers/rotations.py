"""Rotation maps shared by the arm controllers: exp (Rodrigues) and log (axis-angle)."""

from __future__ import annotations

import math

import numpy as np


def axis_angle(R: np.ndarray) -> np.ndarray:
    """Log map: axis-angle vector (3,) [rad] of the rotation matrix R (3, 3)."""
    cos = min(max((float(R[0, 0] + R[1, 1] + R[2, 2]) - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sin(angle)
    if s < 1e-6:
        if cos > 0:  # small angle: log(R) ~ vee(R - R^T) / 2
            return 0.5 * v
        # angle ~ pi: axis from the symmetric part
        axis = np.sqrt(np.clip((np.diag(R) + 1.0) / 2.0, 0.0, None))
        axis *= np.sign(v + (v == 0))
        return angle * axis / max(float(np.linalg.norm(axis)), 1e-12)
    return angle / (2.0 * s) * v


def rotation_from_axis_angle(w: np.ndarray) -> np.ndarray:
    """Exp map (Rodrigues): rotation matrix (3, 3) of the axis-angle vector w (3,) [rad]."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx
