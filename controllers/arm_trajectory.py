"""Minimum-jerk Cartesian trajectory segments for the arm's impedance set-point.

A segment moves the set-point from a start pose to a goal pose in `duration` seconds with the
minimum-jerk time law s(t) = 10 u^3 - 15 u^4 + 6 u^5, u = t / duration; orientation is
interpolated along the geodesic (axis-angle) between the two rotations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from controllers.errors import ParameterError
from controllers.rotations import axis_angle, rotation_from_axis_angle


@dataclass(frozen=True)
class Pose:
    """A rigid pose: position (3,) [m] and rotation matrix (3, 3), world frame."""

    p: np.ndarray
    R: np.ndarray


def min_jerk(u: float) -> float:
    """Minimum-jerk phase in [0, 1] for normalised time u (clipped to [0, 1])."""
    u = min(max(u, 0.0), 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)


@dataclass(frozen=True)
class Segment:
    """A named minimum-jerk move between two poses.

    Attributes:
        name: Segment name (``approach``, ``lift``, ...).
        start: Pose at t = 0.
        goal: Pose at t = duration.
        duration: Duration in [s] (> 0).
    """

    name: str
    start: Pose
    goal: Pose
    duration: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.duration) and self.duration > 0.0):
            raise ParameterError(f"{self.name}: duration must be > 0 s, got {self.duration}")

    def sample(self, t: float) -> Pose:
        """Set-point at time t [s] since the segment started."""
        s = min_jerk(t / self.duration)
        p = self.start.p + s * self._dp
        return Pose(p, rotation_from_axis_angle(s * self._rotvec) @ self.start.R)

    @cached_property
    def _dp(self) -> np.ndarray:
        """Goal minus start position (3,) [m]."""
        return self.goal.p - self.start.p

    @cached_property
    def _rotvec(self) -> np.ndarray:
        """Axis-angle (3,) [rad] from the start to the goal rotation, world frame."""
        return axis_angle(self.goal.R @ self.start.R.T)

    def done(self, t: float) -> bool:
        return t >= self.duration
