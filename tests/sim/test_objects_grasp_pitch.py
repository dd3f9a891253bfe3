"""The hand pitch of a top grasp (``Grasp.pitch``): declared, range-checked, and applied by
the approach segment (sim/segments.py) on the real plant: the palm-down hand tilted about the
world y axis (fingertips down for a positive pitch) before the roll, the TCP where it was."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.rotations import rotation_from_axis_angle
from sim.errors import ConfigError
from sim.hands import get_hand
from sim.objects import PITCH_LIMIT, Grasp
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.segments import R_PALM_DOWN, plan_segment


def _final_approach(obj: str, grasp: Grasp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(TCP goal [m] (3,), its rotation (3, 3), the object's position [m] (3,)) of the
    approach planned on a KIT-hand plant with `grasp` as the hand's grasp of `obj`."""
    hand = get_hand("kit_soft")
    grasps = {**hand.grasps, obj: grasp}
    plant = Plant(SceneConfig(object_name=obj, hand=hand.spec, grasps=grasps))
    plant.reset()
    segs = plan_segment("approach", plant.target, plant.monitor, {})
    goal = segs[-1].goal
    return goal.p, goal.R, plant.monitor.object_position.copy()


def test_pitch_tilts_the_fingers_down_about_the_tcp() -> None:
    pitch = 0.6
    plain = Grasp("top", dx=-0.04, dz=0.01)
    p0, R0, _ = _final_approach("peppermint_tea", plain)
    p, R, _ = _final_approach("peppermint_tea", Grasp("top", dx=-0.04, dz=0.01, pitch=pitch))
    np.testing.assert_allclose(R0, R_PALM_DOWN, atol=1e-12)
    np.testing.assert_allclose(p, p0, atol=1e-12)  # the TCP's position is unchanged
    # fingers (hand x) along +x, tilted down by the pitch; the palm normal (hand z) follows
    np.testing.assert_allclose(R[:, 0], [math.cos(pitch), 0.0, -math.sin(pitch)], atol=1e-12)
    np.testing.assert_allclose(R[:, 2], [-math.sin(pitch), 0.0, -math.cos(pitch)], atol=1e-12)


def test_pitch_comes_before_the_roll() -> None:
    roll, pitch = math.pi / 2, -0.4
    _, R, _ = _final_approach("peppermint_tea", Grasp("top", roll=roll, pitch=pitch))
    turn = rotation_from_axis_angle(np.array([0.0, 0.0, roll]))
    tilt = rotation_from_axis_angle(np.array([0.0, pitch, 0.0]))
    np.testing.assert_allclose(R, turn @ tilt @ R_PALM_DOWN, atol=1e-12)
    # fingers along +y (the roll), tilted up by 0.4 rad (a negative pitch)
    np.testing.assert_allclose(R[:, 0], [0.0, math.cos(pitch), -math.sin(pitch)], atol=1e-12)


@pytest.mark.parametrize("bad", [PITCH_LIMIT + 0.01, -2.0, math.nan, -math.inf])
def test_pitch_out_of_range_is_rejected_naming_it(bad: float) -> None:
    with pytest.raises(ConfigError, match=r"grasp: pitch must be in \[-1\.571, 1\.571\] rad"):
        Grasp("top", pitch=bad)


def test_pitch_is_for_top_grasps_only() -> None:
    with pytest.raises(ConfigError, match="pitch is for top grasps only"):
        Grasp("side", dx=-0.03, pitch=0.3)
    assert Grasp("side", dx=-0.03).pitch == 0.0
    assert Grasp("top").pitch == 0.0
