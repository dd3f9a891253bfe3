"""The hand on the real MuJoCo model: synergy statics, adaptation, motor, sensors."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from sim_helpers import settle

from sim.plant import Plant
from sim.scene import SceneConfig
from sim.softhand import SOFTHAND_MOTOR, softhand_spec

SPEC = softhand_spec()
GROUP = SPEC.actuation[0]


def test_model_has_19_hand_joints_one_motor_one_tendon(free_plant: Plant) -> None:
    m = free_plant.model
    assert len(SPEC.joints) == 19
    hand_joints = [j.name for j in SPEC.joints]
    assert all(m.joint(n).type == mujoco.mjtJoint.mjJNT_HINGE for n in hand_joints)
    assert m.ntendon == 1 and m.tendon(0).name == "synergy"
    # tendon couples the motor and every hand joint that has a moment arm
    assert int(m.tendon_num[0]) == 1 + sum(1 for c in GROUP.coefficients.values() if c)
    assert abs(SPEC.mass - 0.5) < 0.05  # ~0.5 kg, the SoftHand's weight class
    settle(free_plant, 0.05)
    assert np.all(np.isfinite(free_plant.data.qpos))


def test_motor_holding_torque_is_2_Nm() -> None:
    assert SOFTHAND_MOTOR.holding_torque == pytest.approx(2.0, rel=1e-9)  # 001 §2


def test_free_closure_follows_synergy_equilibrium() -> None:
    """Without gravity a free joint settles where c_i T = K_i (q_i - q0_i); the closing spool
    stops inside the transmission's friction band: r T <= N K_t I <= (1 + n_close) r T + c0."""
    plant = Plant(SceneConfig(object_name=None))
    plant.model.opt.gravity[:] = 0.0
    plant.set_motor_current(0.25)
    settle(plant, 2.0)
    truth = plant.truth()
    T = truth.tendon_tension[0]
    assert 4.0 < T < 9.0  # below every joint's limit tension (10 N)
    for j, q in zip(SPEC.joints, truth.hand_q, strict=True):
        c = GROUP.coefficients.get(j.name, 0.0)
        predicted = float(np.clip(j.springref + c * T / j.stiffness, *j.range))
        assert q == pytest.approx(predicted, rel=0.02, abs=0.005), j.name
    torque = truth.motor_torque[0]
    rt = GROUP.spool_radius * T
    assert rt <= torque <= (1 + GROUP.friction.n_close) * rt + GROUP.friction.coulomb
    assert torque == pytest.approx(
        0.25 * SOFTHAND_MOTOR.gear_ratio * SOFTHAND_MOTOR.torque_constant, rel=1e-3
    )


def _point_at_home(kind: str, name: str, offset: tuple[float, float, float]) -> tuple[float, ...]:
    """World position of `offset` [m] in the frame of body/geom `name` with the arm at home."""
    p = Plant(SceneConfig(object_name=None))
    if kind == "body":
        i = p.model.body(name).id
        pos, R = p.data.xpos[i], p.data.xmat[i].reshape(3, 3)
    else:
        i = p.model.geom(name).id
        pos, R = p.data.geom_xpos[i], p.data.geom_xmat[i].reshape(3, 3)
    return tuple(float(v) for v in pos + R @ np.array(offset))


def hold_motor_angle(plant: Plant, q_ref: float, seconds: float, kp: float = 3.0) -> None:
    """Test-side PD position loop on the encoder at 1 kHz (current command in [A])."""
    prev = plant.read_sensors().motor_angle[0]
    period = plant.substeps * plant.dt
    for _ in range(int(seconds / period)):
        q = plant.read_sensors().motor_angle[0]
        plant.set_motor_current(kp * (q_ref - q) - 0.05 * (q - prev) / period)
        prev = q
        plant.step(plant.substeps)


def test_blocked_finger_stops_while_the_others_close_further() -> None:
    """Motor held at one angle (as in the prototype): blocking the index MCP stretches the
    tendon more, so the tension rises and the free joints take up the travel."""
    free = Plant(SceneConfig(object_name=None))
    blocked = Plant(
        SceneConfig(
            object_name=None, blocker=_point_at_home("body", "index_p1", (0.03, 0.0, 0.022))
        )
    )
    for p in (free, blocked):
        hold_motor_angle(p, 1.8, 1.5)
    names = [j.name for j in SPEC.joints]
    qf, qb = free.truth().hand_q, blocked.truth().hand_q
    i_mcp, m_mcp, t_mcp = (names.index(n) for n in ("index_mcp", "middle_mcp", "thumb_mcp"))
    assert qb[i_mcp] < 0.5 * qf[i_mcp]  # the blocked MCP stops early
    assert qb[m_mcp] > qf[m_mcp] + 0.02  # the free fingers close further
    assert qb[t_mcp] > qf[t_mcp] + 0.02
    assert blocked.truth().tendon_tension[0] > free.truth().tendon_tension[0] * 1.05


def test_current_loop_is_a_first_order_lag_and_saturates() -> None:
    plant = Plant(SceneConfig(object_name=None))
    applied = plant.set_motor_current(100.0)
    assert applied == pytest.approx(SOFTHAND_MOTOR.current_limit)
    tau = 1.0 / (2 * math.pi * SOFTHAND_MOTOR.current_bandwidth)
    plant.step(4)  # 2 ms
    expected = applied * (1 - math.exp(-4 * plant.dt / tau))
    assert plant.truth().motor_current[0] == pytest.approx(expected, rel=1e-3)
    settle(plant, 1.5)
    truth = plant.truth()
    # closed against the joint limits the spool stalls where r T = holding torque
    assert truth.motor_torque[0] == pytest.approx(2.0, rel=1e-3)
    assert GROUP.spool_radius * truth.tendon_tension[0] == pytest.approx(2.0, rel=0.03)


def test_encoder_is_12_bit_and_current_is_noisy(free_plant: Plant) -> None:
    free_plant.set_motor_current(0.3)
    settle(free_plant, 0.2)
    step = 2 * math.pi / 4096
    frames = [free_plant.read_sensors() for _ in range(50)]
    angle = frames[0].motor_angle[0]
    assert angle / step == pytest.approx(round(angle / step), abs=1e-9)
    assert abs(angle - free_plant.truth().motor_angle[0]) <= step / 2 + 1e-12
    currents = np.array([f.motor_current[0] for f in frames])
    assert 0.003 < currents.std() < 0.03  # 10 mA noise
    assert currents.mean() == pytest.approx(free_plant.truth().motor_current[0], abs=0.01)


def test_accelerometers_sample_every_physics_step_with_gravity() -> None:
    plant = Plant(SceneConfig(object_name=None))
    settle(plant, 1.5)  # finger swing after reset decays with ~0.1 s
    frame = plant.read_sensors()
    assert frame.accel.shape == (5, plant.substeps, 3)
    assert plant.substeps == 2  # 2 kHz physics, 1 kHz control
    # proper acceleration of a hand at rest is gravity: |a| = g within the 0.08 m/s^2 noise
    norms = np.linalg.norm(frame.accel, axis=2)
    assert np.all(np.abs(norms - 9.81) < 0.4)
    assert np.all(np.abs(frame.accel) <= SPEC.sensors.accel_range)
    assert not np.array_equal(frame.accel[:, 0], frame.accel[:, 1])  # two distinct samples


def test_fingertip_ft_agrees_with_contact_forces() -> None:
    """The middle tip presses a fixed box; the F/T wrench equals the contact force on the shell
    (tolerance: the 2 g shell's weight is compensated, its inertia at rest is ~0).

    The 16 mm box sits 2 mm below the open tip on its palm side (the tip geom's local +x), in
    the path of the closing tip, and touches nothing at the start. (Before MuJoCo 4.1 it was
    placed 24 mm along the capsule axis, inside the middle phalanx: 4.0.1's capsule-box
    collider reported that overlap as 2 mm deep and the tip still reached the box; 4.1 reports
    the full 17 mm and pushes the finger away, docs/model.md "MuJoCo 4.1".)"""
    tip_radius, box_half, gap = 0.0085, 0.008, 0.002
    plant = Plant(
        SceneConfig(
            object_name=None,
            blocker=_point_at_home("geom", "middle_tip_g", (tip_radius + box_half + gap, 0.0, 0.0)),
        )
    )
    m, d = plant.model, plant.data
    tip = m.geom("middle_tip_g").id
    mujoco.mj_forward(m, d)
    assert d.ncon == 0, "the blocker must not overlap the open hand"
    for amps in (0.35, 0.45, 0.6, 0.8, 1.0):  # the current at which the tip reaches the box
        plant.set_motor_current(amps)  # depends on friction and gravity: close until it does
        settle(plant, 0.6)
        if plant.truth().tip_normal_force["middle"] > 1.0:
            break
    f6 = np.zeros(6)
    f_world = np.zeros(3)
    f_normal = 0.0  # normal contact force on the tip (contact frame, row 0)
    points = []
    for i in range(d.ncon):
        c = d.contact[i]
        if tip in (c.geom[0], c.geom[1]):
            mujoco.mj_contactForce(m, d, i, f6)
            f = c.frame.reshape(3, 3).T @ f6[:3]
            f_world += f if c.geom[1] == tip else -f  # force on the tip shell
            f_normal += f6[0]
            points.append(c.pos.copy())
    assert points, "middle tip does not touch the blocker"
    site = m.site("middle_ft").id
    R = d.site_xmat[site].reshape(3, 3)
    reading = plant.read_sensors().ft["middle"]
    f_sensor = R.T @ f_world
    assert np.linalg.norm(f_sensor) > 0.5
    np.testing.assert_allclose(reading.force, f_sensor, atol=0.03 + 0.02 * np.linalg.norm(f_sensor))
    # intrinsic contact sensing splits the wrench along the capsule normal at the centroid:
    # the solver's normal and tangential parts
    assert reading.fn == pytest.approx(f_normal, rel=0.05, abs=0.03)
    f_tangential = math.sqrt(max(float(f_sensor @ f_sensor) - f_normal**2, 0.0))
    assert reading.ft == pytest.approx(f_tangential, rel=0.1, abs=0.05)
    contact_local = R.T @ (np.mean(points, axis=0) - d.site_xpos[site])
    np.testing.assert_allclose(reading.centroid, contact_local, atol=2e-3)


def test_fsr_threshold_saturation_and_resolution() -> None:
    from sim.sensors import fsr_model

    assert fsr_model(0.15, 20.0, 0.2, 0.2) == 0.0
    assert fsr_model(5.07, 20.0, 0.2, 0.2) == pytest.approx(5.0)
    assert fsr_model(35.0, 20.0, 0.2, 0.2) == 20.0
    assert fsr_model(float("nan"), 20.0, 0.2, 0.2) == 0.0


def test_true_interaction_torque_is_zero_free_and_positive_on_an_object() -> None:
    """tau_int = r (T - T_free(q_m)) (sim/statics.py). Free closure: only finger weight and
    soft joint limits separate the hand from the static model, a few mNm; the tolerance
    0.03 Nm is 1.5 % of the 2 Nm holding torque. Grasping the mug, contacts take most of it."""
    free = Plant(SceneConfig(object_name=None))
    for amps in (0.3, 0.8, 2.0):
        free.set_motor_current(amps)
        settle(free, 0.8)
        assert abs(free.truth().interaction_torque[0]) < 0.03, amps
    grasp = Plant(SceneConfig(object_name="mug"))
    grasp.start_segment("approach")
    settle(grasp, 3.2)
    grasp.set_motor_current(1.5)
    settle(grasp, 1.0)
    t = grasp.truth()
    assert t.interaction_torque[0] > 0.5 * t.motor_torque[0]
