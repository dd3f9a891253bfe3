"""Vectorised unit-quaternion helpers (numpy only, MuJoCo/viser ``wxyz`` order).

All functions broadcast over leading dimensions and never loop in Python, so
they are cheap enough to run on every rendered frame for all instances at once.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.floating]


def quat_mul(q1: FloatArray, q2: FloatArray) -> npt.NDArray[np.float64]:
    """Hamilton product ``q1 ⊗ q2`` (apply ``q2`` first, then ``q1``).

    Args:
        q1: Quaternions, shape (..., 4), ``wxyz``.
        q2: Quaternions, shape (..., 4), ``wxyz``; broadcast against ``q1``.

    Returns:
        The products, shape (..., 4), ``wxyz``, float64.
    """
    q1 = np.asarray(q1, dtype=np.float64)
    q2 = np.asarray(q2, dtype=np.float64)
    w1, x1, y1, z1 = np.moveaxis(q1, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q2, -1, 0)
    return np.stack(
        (
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ),
        axis=-1,
    )


def quat_rotate(q: FloatArray, v: FloatArray) -> npt.NDArray[np.float64]:
    """Rotate vectors ``v`` by unit quaternions ``q`` (``R(q) @ v``).

    Uses ``v' = v + 2w (u × v) + 2 u × (u × v)`` with ``q = (w, u)``.

    Args:
        q: Unit quaternions, shape (..., 4), ``wxyz``.
        v: Vectors, shape (..., 3); broadcast against ``q[..., 1:]``.

    Returns:
        Rotated vectors, shape (..., 3), float64, same units as ``v``.
    """
    qa = np.asarray(q, dtype=np.float64)
    va = np.asarray(v, dtype=np.float64)
    w = qa[..., :1]
    u = qa[..., 1:]
    t = 2.0 * _cross(u, va)
    out: npt.NDArray[np.float64] = va + w * t + _cross(u, t)
    return out


def _cross(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``a × b`` over the last axis (several times faster than ``np.cross`` for small N)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def quat_to_mat(q: FloatArray) -> npt.NDArray[np.float64]:
    """Rotation matrices of unit quaternions.

    Args:
        q: Unit quaternions, shape (..., 4), ``wxyz``.

    Returns:
        Rotation matrices, shape (..., 3, 3), float64 (columns are the rotated axes).
    """
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        (
            np.stack((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)), -1),
            np.stack((2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)), -1),
            np.stack((2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)), -1),
        ),
        axis=-2,
    )
