"""The hand roll of a top grasp (``Grasp.roll``): declared, range-checked, and applied by the
approach segment (sim/segments.py) on the real plant: the hand turned about the vertical and
the grasp's own (dx, dy) turned with it; a grasp without a roll plans as before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.rotations import rotation_from_axis_angle
from sim.errors import ConfigError
from sim.hands import get_hand
from sim.objects import ROLL_LIMIT, Grasp, get_object
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.segments import R_PALM_DOWN, plan_segment


def _final_approach(obj: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(TCP goal [m] (3,), its rotation (3, 3), the object's position [m] (3,)) of the
    approach planned on a KIT-hand plant."""
    hand = get_hand("kit_soft")
    plant = Plant(SceneConfig(object_name=obj, hand=hand.spec, grasps=hand.grasps))
    plant.reset()
    segs = plan_segment("approach", plant.target, plant.monitor, {})
    goal = segs[-1].goal
    return goal.p, goal.R, plant.monitor.object_position.copy()


def test_roll_turns_the_hand_and_its_offset_about_the_vertical() -> None:
    spec = get_object("peppermint_tea")
    g = spec.grasp
    assert g.kind == "top" and g.roll == pytest.approx(math.pi / 2)
    p, R, obj = _final_approach("peppermint_tea")
    turn = rotation_from_axis_angle(np.array([0.0, 0.0, g.roll]))
    np.testing.assert_allclose(R, turn @ R_PALM_DOWN, atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [0.0, 1.0, 0.0], atol=1e-12)  # fingers along +y
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-12)  # palm still down
    # (dx, dy) along the fingers and across the palm: turned with the hand
    expected = obj + turn @ np.array([g.dx, g.dy, 0.0])
    np.testing.assert_allclose(p[:2], expected[:2], atol=1e-9)
    assert p[2] == pytest.approx(obj[2] + spec.rest_height + 0.005 + g.dz)


def test_a_top_grasp_without_roll_plans_palm_down_as_before() -> None:
    spec = get_object("soft_ball")  # (the bananas' top grasp is pitched now: Grasp.pitch)
    g = spec.grasp
    assert g.kind == "top" and g.roll == 0.0 and g.pitch == 0.0
    p, R, obj = _final_approach("soft_ball")
    np.testing.assert_allclose(R, R_PALM_DOWN, atol=1e-12)
    np.testing.assert_allclose(p[:2], obj[:2] + [g.dx, g.dy], atol=1e-9)


@pytest.mark.parametrize("bad", [ROLL_LIMIT + 0.01, -4.0, math.nan, math.inf])
def test_roll_out_of_range_is_rejected_naming_it(bad: float) -> None:
    with pytest.raises(ConfigError, match=r"grasp: roll must be in \[-3\.142, 3\.142\] rad"):
        Grasp("top", roll=bad)


def test_roll_is_for_top_grasps_only() -> None:
    with pytest.raises(ConfigError, match="roll is for top grasps only"):
        Grasp("side", dx=-0.03, roll=0.5)
    assert Grasp("side", dx=-0.03).roll == 0.0
