"""003's dexterous prosthetic hand (``sim/hands/hit.py``) on the real MuJoCo plant: its six
motors and their travel, the blocked fingertip's 12 N, the free joints' 80 deg/s, the
three-axis tactile reading of every fingertip, and the mug lifted and held by the real
``sensorimotor`` controller through the session's ``lift_and_hold`` (docs/hit_hand.md)."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pytest

from controllers.registry import get_controller
from controllers.sensorimotor import is_abduction, motor_fingers
from controllers.sensorimotor_params import SensorimotorParams
from server.session import Session
from sim.adapters import actuator_limits, control_frame
from sim.hands import get_hand, hand_names
from sim.hands.hit import (
    FE_CLOSE_DELAY,
    JOINT_ROWS,
    JOINT_SPEED,
    MCP_HI,
    PIP_HI,
    R_MCP,
    R_PIP,
    SPOOL_RADIUS,
    STALL_TORQUE,
    TIP_FORCE_MAX,
    JointSensors,
)
from sim.plant import Plant
from sim.scene import SceneConfig
from wire.commands import parse_command

HAND = "hit_dexterous"
FINGERS = ("thumb", "index", "middle", "ring", "little")
#: Each finger's flexion motor (actuation order: thumb_fe, thumb_aa, index_fe, ...).
MOTOR_OF = {"thumb": 0, "index": 2, "middle": 3, "ring": 4, "little": 5}
#: Tolerance of the blocked tip force [N]: what 003's own tactile sensor resolves of a 12 N
#: force, its Table I nonlinearity 3.9 % + hysteresis 2.4 % + repeatability 1.5 % (7.8 %);
#: the calibration (STALL_TORQUE) cannot be truer than the 12 N it was measured with.
TIP_FORCE_TOL = TIP_FORCE_MAX * (0.039 + 0.024 + 0.015)
#: Settling of a blocked finger at its stall current [s]: its force rises with the time
#: constant of the back-EMF loss against the cable and contact compliance (~0.5 s, measured),
#: within 1 % of its final value by 3 s.
BLOCK_S = 3.0
#: The block (16 mm mocap box) sits this far in front of the settled open fingertip's pad [m],
#: halfway along the distal shell (where 003's tactile units cover the fingertip).
BLOCK_GAP, BLOCK_AT = 0.002, 0.5
#: Joint speed tolerance [-]: the loaded speed is the no-load speed less the extension springs'
#: share of the stall torque, up to 27 % at the end of the thumb's travel (spool r T_PIP over
#: its 0.21 Nm), and the cable's pull is split unevenly between the two joints.
SPEED_TOL = 0.25
#: A finger's stall force at the tip in a grasp posture over the blocked tip's (12 N) [-]:
#: the tip force is the PIP's cable torque over the contact's distance from the PIP (the MCP
#: pressed to its stop, measured), which the object sets: 20 % of the distal shell.
STALL_SPREAD = 0.2
#: How far the thumb A/A motor may give back over the hold [rad] (its 12-bit encoder and the
#: PD's settling: 0.02 rad; measured 1.99 -> 1.96 rad on the mug over 6 s).
AA_DRIFT = 0.1
#: The mug must still be lifted this long after ``lift_and_hold`` ends [s].
HOLD_AFTER_S = 2.0


def test_the_hand_is_registered_with_its_six_motors_and_their_travel() -> None:
    assert HAND in hand_names()
    entry = get_hand(HAND)
    assert "003" in entry.description and entry.default_controller == "sensorimotor"
    assert entry.motor_names == (
        "thumb_fe",
        "thumb_aa",
        "index_fe",
        "middle_fe",
        "ring_fe",
        "little_fe",
    )
    spec = entry.spec
    assert spec.finger_names == FINGERS and len(spec.joints) == 11
    assert spec.sensors.ft == FINGERS  # a three-axis tactile unit on every tip
    for g in spec.actuation:
        assert g.motor.holding_torque == pytest.approx(STALL_TORQUE[g.name])
        # each motor's travel covers its cable's excursion over the joints' ranges
        excursion = sum(c * spec_joint_hi(spec, j) for j, c in g.coefficients.items())
        assert g.motor.range[0] == 0.0 and g.motor.range[1] > excursion / SPOOL_RADIUS
        assert g.close_delay == (0.0 if g.name == "thumb_aa" else FE_CLOSE_DELAY)
    for n in ("index", "middle", "ring", "little"):  # two joints, one cable (003 §II)
        g = spec.actuation[MOTOR_OF[n]]
        assert g.coefficients == {f"{n}_mcp": R_MCP, f"{n}_pip": R_PIP}
        assert g.motor.range[1] == pytest.approx((R_MCP * MCP_HI + R_PIP * PIP_HI) / 0.004 + 1.5)
    # what the sensorimotor controller reads of the names
    assert motor_fingers(entry.motor_names) == (
        ("thumb",),
        (),
        ("index",),
        ("middle",),
        ("ring",),
        ("little",),
    )
    assert [is_abduction(m) for m in entry.motor_names] == [False, True, False, False, False, False]


def spec_joint_hi(spec: Any, name: str) -> float:
    return next(j.range[1] for j in spec.joints if j.name == name)


def test_only_003s_hand_hosts_the_sensorimotor_controller() -> None:
    spec = get_controller("sensorimotor")
    spec.check_motors(len(get_hand(HAND).spec.actuation))
    for other in ("softhand", "ih2", "kit_soft"):
        with pytest.raises(ValueError, match="drives"):
            spec.check_motors(len(get_hand(other).spec.actuation))


@pytest.fixture(scope="module")
def blocked() -> dict[str, dict[str, Any]]:
    """Each finger in turn closes at its stall current onto a fixed block in front of its
    pad (the others unpowered); the control frame's tactile readings of every tip at the end."""
    spec = get_hand(HAND).spec
    plant = Plant(SceneConfig(object_name=None, hand=spec, blocker=(0.0, 0.0, -1.0)))
    m, d = plant.model, plant.data
    mocap = int(m.body_mocapid[m.body("blocker").id])
    dt = plant.substeps * plant.dt
    out: dict[str, dict[str, Any]] = {}
    for f in FINGERS:
        plant.reset()
        plant.step(int(0.3 / plant.dt))  # the open hand settles under gravity
        b, g = m.body(f"{f}_tip").id, m.geom(f"{f}_tip_g").id
        r, seg = float(m.geom_size[g][0]), 2.0 * float(m.geom_size[g][1])
        pad = np.array([seg * BLOCK_AT, 0.0, r + 0.008 + BLOCK_GAP])  # +z: the pad side
        d.mocap_pos[mocap] = d.xpos[b] + d.xmat[b].reshape(3, 3) @ pad
        d.mocap_quat[mocap] = d.xquat[b]
        mujoco.mj_forward(m, d)
        touching_before = d.ncon
        i = MOTOR_OF[f]
        plant.set_motor_current(plant.motors[i].current_limit, i)
        plant.step(round(BLOCK_S / dt) * plant.substeps)
        frame = control_frame(plant, plant.read_sensors())
        out[f] = {
            "before": touching_before,
            "contact": {k: (c.fn, c.ft) for k, c in frame.tip_contact.items()},
            "truth": plant.truth().tip_normal_force[f],
        }
    return out


@pytest.mark.parametrize("finger", FINGERS)
def test_a_blocked_fingertip_presses_12_n(blocked: dict, finger: str) -> None:
    """003 §II: "the maximum fingertip grasping force ... 12 N", at each finger motor's stall
    torque; the tip's tactile normal force is the contact's."""
    r = blocked[finger]
    assert r["before"] == 0, "the block must not touch the open hand"
    fn, _ = r["contact"][finger]
    assert abs(fn - TIP_FORCE_MAX) <= TIP_FORCE_TOL, (finger, fn)
    assert fn == pytest.approx(r["truth"], rel=0.02)


@pytest.mark.parametrize("finger", FINGERS)
def test_every_tip_reports_its_normal_and_shear_force(blocked: dict, finger: str) -> None:
    """``ControlFrame.tip_contact`` of the pressed tip carries its normal and shear force (the
    controller's effective tactile unit); the other, free tips read nothing."""
    contact = blocked[finger]["contact"]
    assert set(contact) == set(FINGERS)
    fn, ft = contact[finger]
    assert fn > 1.0 and 0.0 < ft < fn  # within the block's friction cone
    for other in FINGERS:
        if other != finger:
            assert contact[other] == (0.0, 0.0), other


def test_the_free_joints_close_at_80_deg_per_s() -> None:
    """Every flexion motor at its stall current, no object: each finger joint covers 10 % ->
    90 % of its closing at 003 §II's 80 deg/s within SPEED_TOL (the back-EMF loss,
    ``sim.hands.hit.no_load_speed``)."""
    spec = get_hand(HAND).spec
    plant = Plant(SceneConfig(object_name=None, hand=spec))
    dt = plant.substeps * plant.dt
    for i in MOTOR_OF.values():
        plant.set_motor_current(plant.motors[i].current_limit, i)
    rows = []
    for _ in range(round(1.5 / dt)):
        plant.step(plant.substeps)
        rows.append(plant.truth().hand_q.copy())
    q = np.array(rows)
    names = [j.name for j in spec.joints]
    for n in names:
        if n == "thumb_tm":
            continue  # the A/A motor is off
        qj = q[:, names.index(n)]
        hi = float(qj.max())
        t10 = int(np.argmax(qj > 0.1 * hi)) * dt
        t90 = int(np.argmax(qj > 0.9 * hi)) * dt
        speed = 0.8 * hi / (t90 - t10)
        assert abs(speed / JOINT_SPEED - 1.0) <= SPEED_TOL, (n, math.degrees(speed))


#: The mug only: the soft ball's pick is the sensorimotor-grasping quick run's (tests/
#: experiments/test_sensorimotor_grasping.py, lifted under both modes).
@pytest.fixture(scope="module", params=["mug"])
def mug_pick(request: pytest.FixtureRequest) -> dict[str, Any]:
    """The console's pick of the mug (from the side) and the soft ball (from above; the
    IH2's poses, ``HandEntry.grasps``) on a real Session: ``lift_and_hold``, the controller's declared close
    (``ControllerSpec.grip``: intent ``close``, grasp ``power``) as its hold starts; the
    session then runs on HOLD_AFTER_S past the protocol's end."""
    grip = get_controller("sensorimotor").grip_spec
    s = Session(request.param, hand=HAND)
    assert s.controller_spec.name == "sensorimotor"
    s.apply(parse_command("scenario", {"protocol": "lift_and_hold"}))
    segments: list[str | None] = []
    events: list[dict[str, Any]] = []
    t_end = None
    states = set()
    forces: list[list[float]] = []
    aa_end = math.nan
    while s.time < 20.0 and (t_end is None or s.time < t_end + HOLD_AFTER_S):
        s.tick()
        for e in s.pop_events():
            events.append(e)
            if e["type"] == "phase":
                segments.append(e["segment"])
                if e["segment"] == "hold":
                    s.apply(
                        parse_command("intent", {"action": grip.close_intent, "grasp": grip.grasp})
                    )
                if e["segment"] is None:
                    t_end = s.time
                    aa_end = float(s.plant.read_sensors().motor_angle[1])
        if t_end is not None:
            states.add(tuple(s._telemetry["finger_state"]))  # type: ignore[arg-type]
            forces.append(list(s._telemetry["f_normal"]))  # type: ignore[arg-type]
    return {
        "session": s,
        "segments": segments,
        "events": events,
        "end": t_end,
        "states": states,
        "f_normal": np.array(forces),
        "aa": (aa_end, float(s.plant.read_sensors().motor_angle[1])),
    }


def test_the_object_is_lifted_and_held_2_s_after_lift_and_hold(mug_pick: dict) -> None:
    s: Session = mug_pick["session"]
    assert mug_pick["segments"] == ["approach", "hold", "lift", None]
    assert s.time >= mug_pick["end"] + HOLD_AFTER_S
    st = s.plant.object_status()
    assert st.lifted and not st.dropped and st.height > 0.1, st
    # the thumb stays in opposition: the squeeze does not back-drive its A/A (at 0.15 Nm it
    # swung the thumb from 1.5 to 0.2 rad on the mug; docs/hit_hand.md, "The mug")
    aa_end, aa_last = mug_pick["aa"]
    assert aa_end > 1.0 and aa_last > aa_end - AA_DRIFT, mug_pick["aa"]
    kinds = {e["type"] for e in mug_pick["events"]}
    assert "object_lifted" in kinds and "controller_fault" not in kinds


def test_the_sensorimotor_reflex_grips_with_the_long_fingers(mug_pick: dict) -> None:
    """Through the hold after the protocol the four long fingers' tips are in eq 8-13's grip
    state (2) on the object (the thumb A/A is position controlled: no tactile unit). The
    350 g mug's load (eq 6 reads the shear gained since the grip settled, docs/sensorimotor.md)
    asks for more than f_max and the grip is the hand's force capacity: each tip's
    mean over the hold within STALL_SPREAD of the blocked tip's 12 N (measured 10.7-14.1 N),
    never the runaway of K only frozen above f_max (docs/hit_hand.md, "The mug")."""
    states = mug_pick["states"]
    assert states
    for st in states:
        assert st[1] == 0.0  # thumb_aa: free, not sensed
        assert all(st[k] == 2.0 for k in (2, 3, 4, 5)), st
    f = mug_pick["f_normal"][:, 2:].mean(axis=0)  # the long fingers over the HOLD_AFTER_S
    assert np.all(np.abs(f / TIP_FORCE_MAX - 1.0) <= STALL_SPREAD), f
    tel = mug_pick["session"]._telemetry
    assert tel["mode"] == "sensorimotor" and tel["grasp"] == "power"
    limits = actuator_limits(mug_pick["session"].plant)
    assert np.all(np.abs(tel["current_cmd"]) <= limits.current_limit + 1e-12)


def test_the_hand_sets_the_controllers_tip_travel(mug_pick: dict) -> None:
    """``HandEntry.controller_params``: the session builds ``sensorimotor`` on this hand with
    the hand's tip travel per motor radian (eq 8's x), not the controller's generic one."""
    s: Session = mug_pick["session"]
    want = get_hand(HAND).controller_params["sensorimotor"]["tip_radius"]
    assert s.controller.params.tip_radius == want != SensorimotorParams().tip_radius


def test_mass_added_to_the_object_keeps_the_scene_where_it_is() -> None:
    """``Plant.add_object_mass`` (003 Fig. 6's rice, Fig. 7's weights, poured into a held cup)
    changes the object's mass and nothing of the running state: ``mj_setConst`` evaluates the
    model at qpos0 in the plant's data, which put the whole scene (hand, arm, object) back at
    its initial pose mid-grasp (found by the sensorimotor-grasping experiment: every object
    "fell" when its water was added)."""
    plant = Plant(SceneConfig(object_name="soft_ball", hand=get_hand(HAND).spec))
    plant.reset()
    plant.step(200)
    d = plant.data
    q, v, t = d.qpos.copy(), d.qvel.copy(), d.time
    b = plant.monitor.object_bodies[0]
    m0 = float(plant.model.body_mass[b])
    plant.add_object_mass(0.05)
    assert plant.model.body_mass[b] == pytest.approx(m0 + 0.05)
    np.testing.assert_array_equal(d.qpos, q)
    np.testing.assert_array_equal(d.qvel, v)
    assert d.time == t


def test_the_hand_publishes_its_joint_angles_for_eq_8() -> None:
    """The hand's sensors hook fills ``ControlFrame.extra["joint_angle"]`` (5, 2) [rad]: rows
    thumb ... little, columns proximal, distal flexion (``sim.hands.hit.JOINT_ROWS``), each
    the joint's angle within its 12-bit step, and ``info`` names the channel and its unit."""
    entry = get_hand(HAND)
    plant = Plant(SceneConfig(object_name="soft_ball", hand=entry.spec))
    plant.reset()
    plant.step(300)  # the fingers sag off their stops under gravity
    frame = control_frame(plant, plant.read_sensors())
    a = frame.extra["joint_angle"]
    assert a.shape == (5, 2)
    m = plant.model
    want = np.array(
        [[plant.data.qpos[m.jnt_qposadr[m.joint(j).id]] for j in r] for r in JOINT_ROWS]
    )
    np.testing.assert_allclose(a, want, atol=JointSensors.STEP / 2 + 1e-12)
    assert np.any(np.abs(want) > JointSensors.STEP)  # not all at zero: the test can fail
    assert plant.hand_sensors is not None and dict(plant.hand_sensors.channels) == {
        "joint_angle": "rad"
    }
    assert "extra" in entry.provides
