"""The KIT soft hand (sim/hands/kit.py) on the real plant: registry entry, three motors each
moving only its own fingers, the mechanism's fingers adapting to each other, the progressive
spring return, the PWM drive's back-EMF, and the finger sensors (sim/kit_sensors.py)
responding to contact."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controllers.kit_tactile import ACCEL_WINDOW, FINGERS
from controllers.registry import get_controller
from sim.hands import get_hand, hand_names
from sim.hands.kit import (
    GEAR_RATIO,
    KIT_GRASP_FORCE,
    STALL_CURRENT,
    SUPPLY_VOLTAGE,
    TORQUE_CONSTANT,
    WINDING_RESISTANCE,
)
from sim.kit_motor import PwmDrive
from sim.kit_sensors import BARO_GAIN, KitSensors
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.statics import FreeHandStatics

THETA_CONTACT = 21.0  # [mbar] 004 Table I


@pytest.fixture(scope="module")
def free() -> Plant:
    return Plant(SceneConfig(object_name=None, hand=get_hand("kit_soft").spec))


@pytest.fixture(scope="module")
def blocked() -> Plant:
    """The hand with the scene's mocap block (placed by each test)."""
    spec = get_hand("kit_soft").spec
    return Plant(SceneConfig(object_name=None, hand=spec, blocker=(0.0, 0.0, -1.0)))


def _run(plant: Plant, duty: list[float], ticks: int, sensors: KitSensors | None = None):
    drive = PwmDrive(plant)
    tac = None
    for _ in range(ticks):
        frame = plant.read_sensors()
        if sensors is not None:
            tac = sensors.read(frame.accel)
        for m, amps in enumerate(drive.currents(np.asarray(duty))):
            plant.set_motor_current(float(amps), m)
        plant.step(plant.substeps)
    return tac


def _place_block(plant: Plant, finger: str, depth: float = 0.0) -> None:
    """The 16 mm block just under the open `finger`'s distal pad (`depth` [m] into it)."""
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    site = m.site(f"{finger}_pad").id
    R = d.site_xmat[site].reshape(3, 3)
    r = float(m.geom_size[m.geom(f"{finger}_tip_g").id][0])
    d.mocap_pos[0] = d.site_xpos[site] + R @ np.array([0.0, 0.0, r * 0.4 + 0.0085 - depth])


def test_registry_entry_three_motors_and_its_controllers() -> None:
    assert "kit_soft" in hand_names()
    h = get_hand("kit_soft")
    assert h.motor_names == ("thumb", "index", "mrl")
    assert h.spec.finger_names == FINGERS
    assert len(h.spec.joints) == 15
    assert h.default_controller == "grasp_phases"
    assert get_controller(h.default_controller).motors == (3, 3)
    assert h.as_dict()["sensors"]["accelerometer"] == list(FINGERS)
    (m,) = {(mo.gear_ratio, mo.torque_constant, mo.current_limit) for mo in h.motors}
    assert m == (GEAR_RATIO, TORQUE_CONSTANT, pytest.approx(SUPPLY_VOLTAGE / WINDING_RESISTANCE))


def test_each_motor_moves_only_its_own_fingers(free: Plant) -> None:
    """50 % PWM on one motor for 0.4 s against the same 0.4 s at 0 % (the fingers' sag): its
    fingers' joints flex by > 0.1 rad, every other finger's stays within 5 mrad."""
    h = get_hand("kit_soft")
    names = [j.name for j in h.spec.joints]
    free.reset()
    _run(free, [0.0, 0.0, 0.0], 400)
    rest = free.truth().hand_q.copy()
    for m, group in enumerate(h.spec.actuation):
        free.reset()
        duty = [0.0, 0.0, 0.0]
        duty[m] = 0.5
        _run(free, duty, 400)
        dq = dict(zip(names, np.abs(free.truth().hand_q - rest), strict=True))
        own = set(group.coefficients)
        fingers = {j.split("_")[0] for j in own}
        assert all(dq[j] > 0.1 for j in own if not j.endswith("dip")), (group.name, dq)
        other = {j: v for j, v in dq.items() if j.split("_")[0] not in fingers}
        assert max(other.values()) < 0.005, (group.name, other)


def test_mechanism_fingers_adapt_when_one_is_blocked(free: Plant, blocked: Plant) -> None:
    """The middle finger stopped by the block: the ring and little fingers still close as
    far as without the block (within 0.1 rad at MCP), the middle's MCP much less."""
    free.reset()
    _run(free, [0.0, 0.0, 0.6], 500)
    q_free = dict(zip([j.name for j in free.hand.joints], free.truth().hand_q, strict=True))
    blocked.reset()
    _place_block(blocked, "middle", depth=-0.002)
    _run(blocked, [0.0, 0.0, 0.6], 500)
    q = dict(zip([j.name for j in blocked.hand.joints], blocked.truth().hand_q, strict=True))
    assert q["middle_mcp"] < q_free["middle_mcp"] - 0.4
    for f in ("ring", "little"):
        assert q[f"{f}_mcp"] == pytest.approx(q_free[f"{f}_mcp"], abs=0.1)


def test_spring_return_is_progressive_and_reopens_the_hand(free: Plant) -> None:
    """Free-hand tension vs motor angle (sim.statics) is piece-wise linear with a slope that
    grows at each joint stop; at 0 % PWM the closed hand opens again, slowly: 0 % shorts
    the winding, whose back-EMF current brakes the motor (sim.kit_motor)."""
    h = get_hand("kit_soft")
    for g in h.spec.actuation:
        s = FreeHandStatics(h.spec, g)
        live = s.motor_angle > s.slack_angle + 1e-6
        slope = np.diff(s.tension[live]) / np.diff(s.motor_angle[live])
        assert np.all(np.diff(slope) > -1e-6 * slope.max()), g.name  # never softens
        assert slope[-1] > 3.0 * slope[0], g.name  # stiffens after the joint stops
    free.reset()
    _run(free, [0.8, 0.8, 0.8], 400)
    closed = free.truth().motor_angle.copy()
    _run(free, [0.0, 0.0, 0.0], 300)
    assert np.all(closed > 3.0)
    assert np.all(free.truth().motor_velocity < -0.3)  # opening
    _run(free, [0.0, 0.0, 0.0], 2700)
    assert np.all(free.truth().motor_angle < 0.5 * closed)


def test_pwm_drive_stall_current_and_back_emf(free: Plant) -> None:
    free.reset()
    drive = PwmDrive(free)
    np.testing.assert_allclose(drive.currents(np.ones(3)), STALL_CURRENT)  # at rest
    _run(free, [1.0, 1.0, 1.0], 60)  # closing at full PWM
    w = free.truth().motor_velocity
    no_load = SUPPLY_VOLTAGE / (TORQUE_CONSTANT * GEAR_RATIO)  # [rad/s] at the output
    assert np.all(w > 0.2 * no_load) and np.all(w < no_load)
    i = drive.currents(np.ones(3))
    np.testing.assert_allclose(
        i, (SUPPLY_VOLTAGE - TORQUE_CONSTANT * GEAR_RATIO * w) / WINDING_RESISTANCE
    )


def test_sensors_at_rest_read_no_contact(free: Plant) -> None:
    free.reset()
    ks = KitSensors(free, seed=1)
    tac = _run(free, [0.0, 0.0, 0.0], 600, ks)  # the fingers settled in their sag
    assert tac is not None
    assert tac.barometer.shape == (5, 4) and tac.barometer.max() < THETA_CONTACT / 5
    assert np.all(np.abs(tac.hall) < 0.15)  # 5 sigma of 0.03 N
    np.testing.assert_allclose(tac.proximity, 1.0, atol=0.03)
    assert tac.accel_window.shape == (5, ACCEL_WINDOW, 3)
    g = np.linalg.norm(tac.accel_window.mean(axis=1), axis=1)
    np.testing.assert_allclose(g, 1000.0, rtol=0.05)  # 1 g = 1000 LSB, at rest
    assert tac.joint_angle.shape == (15,)


def test_index_pressing_the_block_reads_on_its_own_sensors(blocked: Plant) -> None:
    """Index at 30 % PWM on the block under its pad: its distal barometers exceed
    theta_contact and match BARO_GAIN x the pad's normal force (footprint <= 1), its Hall
    sensor reads the normal force and a shear inside the friction cone, its proximity drops; the other fingers read nothing."""
    blocked.reset()
    _place_block(blocked, "index", depth=-0.003)
    ks = KitSensors(blocked, seed=2)
    before = _run(blocked, [0.0, 0.0, 0.0], 20, ks)
    assert before is not None and before.proximity[1] < 0.5  # the block 3 mm away
    tac = _run(blocked, [0.0, 0.3, 0.0], 400, ks)
    assert tac is not None
    i = FINGERS.index("index")
    fn = blocked.truth().tip_normal_force["index"]
    assert fn > 0.5
    dist = tac.barometer[i, 2:].max()
    assert THETA_CONTACT < dist <= BARO_GAIN * fn * 1.05 + 1.0
    # Hall: the contact's own normal force under its footprint (<= 1, the contact is near the
    # tip), and a shear within the friction cone of the contact (block and pad: mu = 1)
    assert 0.3 * fn < tac.hall[i, 2] <= 1.05 * fn + 0.1
    assert math.hypot(tac.hall[i, 0], tac.hall[i, 1]) <= 1.0 * tac.hall[i, 2] + 0.1
    others = [k for k in range(5) if k != i]
    assert tac.barometer[others].max() < THETA_CONTACT / 5
    assert tac.proximity[i] < 0.2


def test_kit_grasps_lower_the_side_grasps_of_medium_objects_and_the_approach_uses_them() -> None:
    """``HandEntry.grasps``: side grasps of objects 10-15 cm tall 2 cm lower than their own
    (the thumb's sweep then lands on the back face, not the top edge); others keep theirs."""
    from sim.hands.kit import KIT_SIDE_DZ, KIT_SIDE_REST
    from sim.objects import get_object
    from sim.objects_kit import KIT_OBJECTS
    from sim.segments import plan_segment

    hand = get_hand("kit_soft")
    lo, hi = KIT_SIDE_REST
    for name in ("mug", *KIT_OBJECTS):
        own = get_object(name)
        medium = own.grasp.kind == "side" and lo <= own.rest_height <= hi
        assert (name in hand.grasps) == medium, name
        if medium:
            g = hand.grasps[name]
            assert (g.kind, g.dx) == (own.grasp.kind, own.grasp.dx)
            assert g.dz == pytest.approx(own.grasp.dz + KIT_SIDE_DZ)
    assert {"can_333_empty", "mug"} <= set(hand.grasps) and "pet_bottle_open" not in hand.grasps
    plant = Plant(SceneConfig(object_name="can_333_empty", hand=hand.spec, grasps=hand.grasps))
    goal = plan_segment("approach", plant.target, plant.monitor, {})[-1].goal
    dz = goal.p[2] - plant.monitor.object_position[2]
    assert dz == pytest.approx(KIT_SIDE_DZ, abs=1e-9)


def test_opposed_thumb_closes_its_sensed_pad_against_the_fingers() -> None:
    """The thumb is mounted opposed (``sim.hands.kit.THUMB_OPEN``) and flexes towards the
    fingers: on the empty can, after reach & close and 0.5 s of load on the table, its largest
    contact force is on the distal pad, its barometers read the contact (>= theta_contact)
    and it pushes against the index and middle (their contact normals into the can point
    apart: cosine < 0). The former swinging thumb met it with its intermediate phalanx at
    ~13 mbar (docs/kit_hand.md, "The thumb's opposition")."""
    from server.experiments.grasp_phases_thumb import census

    r = census("can_333_empty")
    assert r.reached_load
    prox, mid, tip = r.segment_n
    assert tip > 0.5 and tip > max(prox, mid), r
    assert r.f_bar >= THETA_CONTACT and r.sensed, r
    assert r.oppose < 0.0, r


def test_full_grip_is_the_published_kit_hands_grasp_force() -> None:
    """The max-force baseline's 100 % PWM on the rigid cola glass squeezes it with [28]'s
    grasp force, 31.8 N (``sim.hands.kit.FORCE_SCALE``; half the total normal force: one
    side of the two-sided grasp), within 15 %; the thumb, the fingers and the palm all
    carry part of it (docs/kit_hand.md, "The hand's force")."""
    from server.experiments.grasp_phases_force import full_grip

    g = full_grip("cola_glass")
    assert g.squeeze == pytest.approx(KIT_GRASP_FORCE, rel=0.15), g
    assert min(g.thumb, g.fingers, g.palm) > 0.1 * g.total, g
