"""The hand registry (sim/hands): entries, motor constants, the IH2's five motors each moving
only its own fingers on the real plant, and the layering of hand modules."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from server.experiments.identification_sweeps import DEFAULT_PARAMS_PATH
from sim.errors import ConfigError
from sim.hands import DEFAULT_HAND, get_hand, hand_names
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.softhand import SOFTHAND_MOTOR

ROOT = Path(__file__).resolve().parents[2]
#: What a hand module may import: the plant's data types and plain Python/numpy.
HAND_MODULE_ALLOWED = {
    "__future__", "collections", "dataclasses", "functools", "importlib", "math", "pathlib",
    "typing", "numpy", "sim",
}  # fmt: skip
#: The controller declaration/registry modules: pure Python/numpy and controllers/ only.
CONTROLLER_ALLOWED = {
    "__future__", "collections", "dataclasses", "importlib", "math", "re", "typing", "numpy",
    "scipy", "controllers",
}  # fmt: skip


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_registry_lists_the_hands_and_rejects_unknown_names() -> None:
    assert DEFAULT_HAND == "softhand"
    assert {"softhand", "ih2"} <= set(hand_names())
    with pytest.raises(ConfigError, match=r"hand must be one of \['softhand', 'ih2'"):
        get_hand("kit")


def test_softhand_entry_carries_its_motor_constants_and_model() -> None:
    h = get_hand("softhand")
    (m,) = h.motors
    assert m.gear_ratio == SOFTHAND_MOTOR.gear_ratio == 84.0
    assert m.torque_constant == SOFTHAND_MOTOR.torque_constant
    assert m.current_limit == SOFTHAND_MOTOR.current_limit
    assert m.inertia == pytest.approx(84.0**2 * 1.0e-7)
    assert m.holding_torque == pytest.approx(2.0)  # 001 §2
    assert h.default_controller == "teleimpedance"
    assert h.disturbance_model is not None and h.disturbance_model.is_file()
    assert h.disturbance_model == DEFAULT_PARAMS_PATH.resolve()  # what identify writes


def test_ih2_has_five_motors_with_their_own_travel() -> None:
    h = get_hand("ih2")
    assert h.motor_names == ("thumb_fe", "index_fe", "middle_fe", "ring_little_fe", "thumb_aa")
    assert len(h.spec.joints) == 11  # 002 §III-A: 11 DoFs, 5 active
    assert h.spec.mass == pytest.approx(0.64, abs=0.01)  # 640 g
    travel = {m.name: m.angle_range[1] for m in h.motors}
    # one slider drives ring and little: twice the cable travel of a single finger
    assert travel["ring_little_fe"] == pytest.approx(2 * travel["index_fe"])
    assert h.default_controller == "position" and h.disturbance_model is None
    assert h.as_dict()["sensors"]["fsr"] == ["thumb", "index"]  # 002: FSR thumb and index


def _hand_q_after(plant: Plant, motor: int | None, ticks: int = 400) -> np.ndarray:
    """Hand joint angles [rad] after `ticks` control periods from reset with half the
    current limit on `motor` (None: no current)."""
    plant.reset()
    for _ in range(ticks):
        if motor is not None:
            plant.set_motor_current(0.5 * plant.motors[motor].current_limit, motor)
        plant.step(plant.substeps)
    return plant.truth().hand_q.copy()


def test_each_ih2_motor_moves_only_its_own_fingers() -> None:
    """Half the current limit on one motor at a time, free hand palm down, 0.4 s, against
    the same 0.4 s without current (the fingers' own sag under gravity): the joints on its
    cable flex by > 0.15 rad, the other fingers' joints stay within 5 mrad."""
    h = get_hand("ih2")
    plant = Plant(SceneConfig(object_name=None, hand=h.spec))
    names = [j.name for j in h.spec.joints]
    rest = _hand_q_after(plant, None)
    for m, group in enumerate(h.spec.actuation):
        dq = dict(zip(names, np.abs(_hand_q_after(plant, m) - rest), strict=True))
        own = set(group.coefficients)
        assert all(dq[j] > 0.15 for j in own), (group.name, {j: dq[j] for j in own})
        fingers = {j.split("_")[0] for j in own}
        same = {
            j: round(v, 4) for j, v in dq.items() if j not in own and j.split("_")[0] in fingers
        }
        other = {j: round(v, 4) for j, v in dq.items() if j.split("_")[0] not in fingers}
        # other fingers: untouched; the same finger's uncabled joint (the thumb's TM under
        # its flexing phalanges) only feels the shifted weight and reaction
        assert max(other.values()) < 0.005, (group.name, other)
        assert not same or max(same.values()) < 0.05, (group.name, same)


def test_hand_modules_import_only_plant_data_and_numpy() -> None:
    files = sorted((ROOT / "sim" / "hands").glob("*.py"))
    assert len(files) >= 3
    bad = {f.name: sorted(_imports(f) - HAND_MODULE_ALLOWED) for f in files}
    assert not any(bad.values()), bad


def test_controller_declarations_stay_free_of_engine_and_console() -> None:
    names = ("declaration.py", "registry.py", "position.py", "teleimpedance_spec.py")
    bad = {n: sorted(_imports(ROOT / "controllers" / n) - CONTROLLER_ALLOWED) for n in names}
    assert not any(bad.values()), bad


def test_a_hands_grasp_pose_overrides_the_objects_own() -> None:
    from sim.objects import get_object

    h = get_hand("ih2")
    own = Plant(SceneConfig(object_name="soft_ball", hand=h.spec, grasps=h.grasps))
    assert own.monitor.spec.grasp == h.grasps["soft_ball"] != get_object("soft_ball").grasp
    assert h.grasps["mug"] != get_object("mug").grasp  # the moved thumb's (docs/ih2.md)
    assert "egg" not in h.grasps
    egg = Plant(SceneConfig(object_name="egg", hand=h.spec, grasps=h.grasps))
    assert egg.monitor.spec.grasp == get_object("egg").grasp  # not listed: the object's


@pytest.mark.parametrize(
    ("hand", "drive"), [("softhand", "current"), ("ih2", "current"), ("kit_soft", "pwm")]
)
def test_info_hand_reports_the_drive_and_the_extra_channels_the_sensors_give(
    hand: str, drive: str
) -> None:
    """``as_dict(plant)`` (``info.hand``): the plant's drive kind and the hand's declared
    extra channels, which are exactly those its sensors return in ``ControlFrame.extra``;
    the block validates against the typed ``HandInfo``."""
    from wire.messages import HandInfo

    entry = get_hand(hand)
    plant = Plant(SceneConfig(hand=entry.spec, object_name="mug", grasps=entry.grasps))
    assert plant.last_hand_sensors() == {}
    plant.step(plant.substeps)
    got = dict(plant.read_hand_sensors(plant.read_sensors()))
    info = entry.as_dict(plant)
    HandInfo.model_validate(info)
    assert info["drive"] == drive == plant.drive_kind
    assert info["extra"] == list(got) == list(info["extra_units"])
    assert all(isinstance(u, str) and u for u in info["extra_units"].values())
    if hand == "kit_soft":
        assert info["extra_units"]["barometer"] == "mbar" and got["barometer"].shape == (5, 4)
        # the state's copy is the tick's read: no second read, no extra noise draw
        assert plant.last_hand_sensors() is plant.read_hand_sensors(plant.read_sensors())
    else:
        assert got == {}
    assert "drive" not in entry.as_dict()  # without a plant: the registry's view only


def test_a_hand_provides_the_sensors_of_its_spec() -> None:
    """``HandEntry.provides``: what the session checks a controller's ``sensors`` against."""
    assert get_hand("softhand").provides == (
        "motor_angle",
        "motor_current",
        "tip_force",
        "tip_contact",
        "fsr",
        "accel",
    )
    assert "tip_contact" not in get_hand("ih2").provides  # FSRs, no F/T tips
    assert "extra" in get_hand("ih2").provides and "fsr" not in get_hand("kit_soft").provides


def test_a_controller_reading_sensors_a_hand_lacks_is_refused() -> None:
    from controllers.registry import get_controller

    ih2 = get_hand("ih2")
    with pytest.raises(ValueError, match=r"slip_reflex reads \['tip_force', 'tip_contact'\]"):
        get_controller("slip_reflex").check_sensors(ih2.provides, "ih2")
    with pytest.raises(ValueError, match=r"ih2_force_slip reads \['fsr'\], which hand kit_soft"):
        get_controller("ih2_force_slip").check_sensors(get_hand("kit_soft").provides, "kit_soft")
    get_controller("ih2_force_slip").check_sensors(ih2.provides, "ih2")  # its own hand


def test_every_hands_controller_params_are_declared_and_in_range() -> None:
    """``HandEntry.controller_params`` name declared parameters of registered controllers,
    inside their ranges (the session applies them with ``set_params``)."""
    from controllers.registry import get_controller

    for name in hand_names():
        for ctl, values in get_hand(name).controller_params.items():
            declared = {p.name: p for p in get_controller(ctl).params}
            for key, v in values.items():
                p = declared[key]
                assert p.min <= v <= p.max, (name, ctl, key, v)
