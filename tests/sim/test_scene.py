"""Scene, object library, arm and bad input, on the real MuJoCo model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import settle

from controllers.arm_impedance import ArmImpedanceParams
from sim.errors import ConfigError
from sim.hand_spec import JointSpec
from sim.objects import OBJECTS, SURFACES, object_names
from sim.plant import Plant
from sim.scene import SceneConfig, build_model
from sim.segments import HOME_POSITION


def test_library_has_at_least_15_documented_objects() -> None:
    assert len(object_names()) >= 15
    for o in OBJECTS.values():
        assert o.mass > 0 and o.description and o.surface in SURFACES
        assert o.fragility > 0 and 0.002 <= o.contact_timeconst <= 0.05
    assert OBJECTS["paper_cup"].mass == pytest.approx(0.0048)
    assert OBJECTS["bottle"].mass == pytest.approx(1.1338)
    assert OBJECTS["glass"].geoms[0].size[0] * 2 == pytest.approx(0.078)
    assert OBJECTS["tied_blocks"].chain == 3
    assert math.isfinite(OBJECTS["egg"].fragility)
    # three blocks alike in shape and mass, different surfaces (000 §IV)
    blocks = [OBJECTS[n] for n in ("block_tape", "block_wood", "block_sandpaper")]
    assert len({(b.mass, b.geoms) for b in blocks}) == 1
    assert len({b.surface for b in blocks}) == 3


@pytest.mark.parametrize("name", object_names())
def test_every_object_compiles_and_rests_on_the_table(name: str) -> None:
    plant = Plant(SceneConfig(object_name=name))
    p0 = plant.monitor.object_position
    settle(plant, 0.3)
    p1 = plant.monitor.object_position
    assert np.all(np.isfinite(plant.data.qpos))
    assert abs(p1[2] - p0[2]) < 0.005, "object sinks or jumps"
    assert np.linalg.norm(p1[:2] - p0[:2]) < 0.01, "object slides or rolls away"
    status = plant.object_status()
    assert status.name == name and not (status.lifted or status.dropped or status.damaged)


def test_arm_holds_home_and_follows_a_lift_segment() -> None:
    plant = Plant(SceneConfig(object_name=None))
    settle(plant, 0.5)
    p, _ = plant.arm.tcp_pose()
    # the hand's weight is compensated: the static error is far below m g / k = 3.3 mm
    assert np.linalg.norm(p - HOME_POSITION) < 1e-3
    plant.start_segment("lift", height=0.10, duration=1.0)
    settle(plant, 2.0)
    p, R = plant.arm.tcp_pose()
    np.testing.assert_allclose(p, HOME_POSITION + [0, 0, 0.10], atol=2e-3)
    assert plant.segment_active is None


def test_cartesian_stiffness_is_1500_N_per_m() -> None:
    """A 15 N push on the TCP displaces it by F / k = 10 mm (static, gravity compensated)."""
    plant = Plant(SceneConfig(object_name=None))
    settle(plant, 0.3)
    p0, _ = plant.arm.tcp_pose()
    body = plant.model.body("hand_palm").id
    plant.data.xfrc_applied[body, :3] = [0.0, 15.0, 0.0]
    settle(plant, 1.5)
    p1, _ = plant.arm.tcp_pose()
    k = ArmImpedanceParams().k_trans
    # the force acts at the palm's centre of mass, 2 cm from the TCP: small torque, so the
    # translation is F / k within the rotational compliance's contribution (~10 %)
    assert p1[1] - p0[1] == pytest.approx(15.0 / k, rel=0.15)


def test_rotate_segment_turns_the_wrist_by_45_degrees() -> None:
    plant = Plant(SceneConfig(object_name=None))
    _, R0 = plant.arm.tcp_pose()
    plant.start_segment("rotate", duration=0.5)
    settle(plant, 1.5)
    _, R1 = plant.arm.tcp_pose()
    angle = math.degrees(math.acos(np.clip((np.trace(R1 @ R0.T) - 1) / 2, -1, 1)))
    assert angle == pytest.approx(45.0, abs=1.5)


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"object_name": "teapot"}, "choose one of"),
        ({"object_xy": (2.0, 0.0)}, "off the table"),
        ({"object_xy": (float("nan"), 0.0)}, "object_xy must be finite"),
        ({"timestep": 0.0004}, "integer multiple"),
        ({"timestep": 1.0}, "timestep must be in"),
        ({"impratio": 0.0}, "impratio must be in [1, 100]"),
        ({"blocker": (0.0, float("inf"), 0.0)}, "blocker"),
    ],
)
def test_bad_scene_config_names_the_field(kwargs: dict, fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        build_model(SceneConfig(**kwargs))
    assert fragment in str(err.value)


def test_bad_joint_spec_names_the_joint() -> None:
    with pytest.raises(ConfigError, match="index_pip: range"):
        JointSpec("index_pip", "flex", (1.0, 0.0), 0.1).validate()
    with pytest.raises(ConfigError, match="kind must be one of"):
        JointSpec("x", "slide", (0.0, 1.0), 0.1).validate()


def test_bad_commands_are_rejected_and_nothing_changes(free_plant: Plant) -> None:
    free_plant.set_motor_current(0.2)
    with pytest.raises(ConfigError, match="finite"):
        free_plant.set_motor_current(float("nan"))
    assert free_plant.data.ctrl[free_plant.motor.act] == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="choose one of"):
        free_plant.start_segment("moonwalk")
    with pytest.raises(ConfigError, match=r"height must be in \[0.0, 0.4\] m"):
        free_plant.start_segment("lift", height=3.0)
    with pytest.raises(ConfigError, match="unknown parameters"):
        free_plant.start_segment("lift", speed=1.0)
    with pytest.raises(ConfigError, match="no object"):
        free_plant.start_segment("approach")
    assert free_plant.segment_active is None
