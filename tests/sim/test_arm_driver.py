"""The arm's MuJoCo adapter: inertia block, Jacobian and the staged refresh of the inertia terms."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.arm_impedance import (
    INERTIA_STAGES,
    cartesian_impedance_torque,
    inertia_terms,
)
from sim.arm_driver import ArmDriver, contiguous_range, sparse_block_index
from sim.plant import Plant
from sim.scene import SceneConfig


@pytest.fixture(scope="module")
def plant() -> Plant:
    """Arm with the hand and a mug (the hand and object dofs make nv >> 7)."""
    return Plant(SceneConfig(object_name="mug"))


def _pose_arm(plant: Plant, seed: int) -> None:
    m, d = plant.model, plant.data
    rng = np.random.default_rng(seed)
    lo, hi = m.jnt_range[plant.arm.dofs, 0], m.jnt_range[plant.arm.dofs, 1]
    d.qpos[plant.arm.qadr] = rng.uniform(lo, hi) * 0.9
    d.qvel[plant.arm.dofs] = rng.normal(0.0, 0.5, 7)
    mujoco.mj_forward(m, d)


def test_inertia_block_from_the_sparse_matrix_equals_mj_fullM(plant: Plant) -> None:
    m, d, arm = plant.model, plant.data, plant.arm
    idx = sparse_block_index(m, arm.dofs)
    full = np.zeros((m.nv, m.nv))
    for seed in range(3):
        _pose_arm(plant, seed)
        mujoco.mj_fullM(m, d, full)
        np.testing.assert_array_equal(d.M[idx], full[np.ix_(arm.dofs, arm.dofs)])
    plant.reset()


def test_dofs_on_different_branches_have_no_inertia_index(plant: Plant) -> None:
    m = plant.model
    leaves = [i for i in range(m.nv) if i not in set(m.dof_parentid)]
    with pytest.raises(ValueError, match="not one chain"):
        sparse_block_index(m, np.array(leaves[:2]))


def test_arm_indices_must_be_contiguous_ranges() -> None:
    assert contiguous_range(np.arange(3, 10), "dofs") == slice(3, 10)
    with pytest.raises(ValueError, match="arm dofs must be a contiguous range"):
        contiguous_range(np.array([0, 1, 3]), "dofs")


def test_jacobian_and_load_torque_match_mujoco(plant: Plant) -> None:
    m, d, arm = plant.model, plant.data, plant.arm
    _pose_arm(plant, 7)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, jacr, arm.site)
    np.testing.assert_array_equal(arm.jacobian(), np.vstack([jacp, jacr])[:, arm.dofs])
    jcom = np.zeros((3, m.nv))
    mujoco.mj_jacSubtreeCom(m, d, jcom, arm.hand_body)
    want = -(jcom[:, arm.dofs].T @ (arm.hand_mass * m.opt.gravity))
    np.testing.assert_allclose(arm.load_torque(), want, rtol=1e-14, atol=1e-15)
    plant.reset()


def test_staged_refresh_uses_terms_of_a_snapshot_at_most_10_ticks_old() -> None:
    """Each tick's torque is the law with the terms of J and M as they were at the start of the
    latest finished refresh, 3..10 ticks back, plus the tool load; clipped to the limits."""
    plant = Plant(SceneConfig(object_name=None))
    m, d, arm = plant.model, plant.data, plant.arm
    plant.start_segment("rotate", duration=0.3, angle_deg=20.0)
    snapshots: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    full = np.zeros((m.nv, m.nv))
    ages = []
    for tick in range(60):
        # the state the controller sees at this tick (control runs before the physics steps)
        mujoco.mj_fullM(m, d, full)
        snapshots[tick] = (
            arm.jacobian(),
            full[np.ix_(arm.dofs, arm.dofs)].copy(),
            arm.load_torque(),
        )
        p, R = arm.tcp_pose()
        qd, q = d.qvel[arm.dofs].copy(), d.qpos[arm.qadr].copy()
        plant.step(plant.substeps)  # runs arm.control once, first
        start = (tick // ArmDriver.INERTIA_PERIOD) * ArmDriver.INERTIA_PERIOD
        if tick - start < INERTIA_STAGES - 1:  # the refresh started at `start` is not done
            start -= ArmDriver.INERTIA_PERIOD
        start = max(start, 0)  # the first tick computes the terms at once
        ages.append(tick - start)
        J_s, M_s, _ = snapshots[start]
        load = snapshots[(tick // ArmDriver.INERTIA_PERIOD) * ArmDriver.INERTIA_PERIOD][2]
        terms = inertia_terms(arm.params, J_s, M_s)
        J = snapshots[tick][0]
        tau = cartesian_impedance_torque(
            arm.params, terms, p, R, plant.target.p, plant.target.R, J, qd, q, arm.q_null
        )
        tau = np.clip(tau + load, -arm.tau_max, arm.tau_max)
        np.testing.assert_allclose(arm.last_torque, tau, rtol=1e-10, atol=1e-12)
        np.testing.assert_array_equal(d.ctrl[arm.act], arm.last_torque)
    assert set(ages[11:]) == set(range(INERTIA_STAGES - 1, 11))  # 3..10 ticks old
