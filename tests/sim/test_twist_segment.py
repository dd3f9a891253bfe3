"""The ``twist`` segment (sim/segments.py; the last step of protocol ``friction``, mu_R):
a press that holds still, then a constant-speed yaw of the TCP set-point about the vertical
through the lowest F/T tip's lowest point, so the pressed contact turns in place. Pure
geometry on the planned segments (no MuJoCo); the estimate on the plant is
tests/server/test_session_friction.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.arm_trajectory import Pose
from controllers.rotations import rotation_from_axis_angle
from sim.errors import ConfigError
from sim.segments import (
    R_PALM_DOWN,
    SEGMENT_PARAMS,
    SlideSegment,
    SlideTwist,
    TipGeometry,
    plan_segment,
)

#: Two F/T tips in the TCP frame [m]: the middle one reaches lowest in the pose below.
TIPS = (
    TipGeometry("thumb", np.array([0.03, -0.04, 0.05]), np.array([0.05, -0.04, 0.06]), 0.008),
    TipGeometry("middle", np.array([0.10, 0.0, 0.06]), np.array([0.13, 0.0, 0.07]), 0.009),
)


def _lowest_world(pose: Pose) -> np.ndarray:
    """Lowest point of the lowest tip capsule with the TCP at `pose`, world [m]."""
    pts = []
    for t in TIPS:
        a, b = pose.p + pose.R @ t.a, pose.p + pose.R @ t.b
        pts.append((a if a[2] <= b[2] else b) - np.array([0.0, 0.0, t.radius]))
    return min(pts, key=lambda v: float(v[2]))


def test_the_twist_turns_the_hand_about_the_pressed_contact() -> None:
    R0 = rotation_from_axis_angle(np.array([0.0, math.radians(20.0), 0.0])) @ R_PALM_DOWN
    start = Pose(np.array([0.7, 0.05, 0.9]), R0)
    press, turn = plan_segment("twist", start, None, {"angle_deg": 30.0}, TIPS)
    assert isinstance(press, SlideSegment) and isinstance(turn, SlideTwist)
    P = {k: v[0] for k, v in SEGMENT_PARAMS["twist"].items()}
    assert press.duration == P["press_time"] and turn.duration == P["duration"]
    assert press.normal_force == turn.normal_force == P["normal_force"]
    assert press.sample(0.1).p.tolist() == start.p.tolist()  # the press holds still
    contact = _lowest_world(start)
    np.testing.assert_allclose(turn.pivot, contact, atol=1e-12)
    for u in (0.0, 0.3, 1.0, 1.5):  # past the end it stays at the full yaw
        pose = turn.sample(u * turn.duration)
        yaw = math.radians(30.0) * min(u, 1.0)
        np.testing.assert_allclose(pose.R, rotation_from_axis_angle(np.array([0, 0, yaw])) @ R0)
        # the pressed point of the tip does not move: it only turns
        pad = pose.p + pose.R @ (start.R.T @ (contact - start.p))
        np.testing.assert_allclose(pad, contact, atol=1e-12)
    mid = turn.sample(0.5 * turn.duration)  # constant speed: half the yaw at half the time
    R_mid = mid.R @ R0.T
    assert math.atan2(R_mid[1, 0], R_mid[0, 0]) == pytest.approx(math.radians(15.0))


def test_bad_twists_are_refused_naming_the_field() -> None:
    start = Pose(np.array([0.7, 0.0, 0.9]), R_PALM_DOWN)
    with pytest.raises(ConfigError, match=r"twist: angle_deg must be in \[-90.0, 90.0\] deg"):
        plan_segment("twist", start, None, {"angle_deg": 120.0}, TIPS)
    with pytest.raises(ConfigError, match=r"twist: duration must be in \[0.1, 20.0\] s, got nan"):
        plan_segment("twist", start, None, {"duration": float("nan")}, TIPS)
    with pytest.raises(ConfigError, match="segment twist: the hand has no F/T fingertip"):
        plan_segment("twist", start, None, {}, ())
