"""Adapter between MuJoCo and the arm's Cartesian impedance controller.

Resolves names to ids once, computes the TCP Jacobian and the joint-space inertia, calls the
pure controller in `controllers.arm_impedance`, and writes clipped joint torques.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.arm_impedance import (
    ArmImpedanceParams,
    InertiaTerms,
    cartesian_impedance_torque,
    inertia_terms,
    rotation_error,
)
from sim.arm_mjcf import ARM_JOINTS


class ArmDriver:
    """Cartesian impedance of the ``hand_tcp`` site with the hand's weight compensated."""

    #: Recompute the inertia-dependent terms every this many control ticks (10 ms at 1 kHz).
    INERTIA_PERIOD = 10

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: ArmImpedanceParams):
        params.validate()
        self.m, self.d, self.params = model, data, params
        jids = [model.joint(n).id for n in ARM_JOINTS]
        self.dofs = np.array([model.jnt_dofadr[j] for j in jids])
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.act = np.array([model.actuator(n).id for n in ARM_JOINTS])
        self.tau_max = model.actuator_ctrlrange[self.act, 1].copy()
        self.site = model.site("hand_tcp").id
        self.hand_body = model.body("hand_base").id
        self.hand_mass = float(model.body_subtreemass[self.hand_body])
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._jcom = np.zeros((3, model.nv))
        self._M = np.zeros((model.nv, model.nv))
        self.q_null = np.zeros(len(jids))
        self.last_torque = np.zeros(len(jids))
        self._terms: InertiaTerms | None = None
        self._load = np.zeros(len(jids))
        self._ticks = 0

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Current TCP position (3,) [m] and rotation (3, 3), world frame."""
        return self.d.site_xpos[self.site].copy(), self.d.site_xmat[self.site].reshape(3, 3).copy()

    def jacobian(self) -> np.ndarray:
        """TCP Jacobian (6, 7) with respect to the arm joints."""
        mujoco.mj_jacSite(self.m, self.d, self._jacp, self._jacr, self.site)
        return np.vstack([self._jacp[:, self.dofs], self._jacr[:, self.dofs]])

    def load_torque(self) -> np.ndarray:
        """Joint torques (7,) [Nm] that hold the hand's weight (tool-load compensation)."""
        mujoco.mj_jacSubtreeCom(self.m, self.d, self._jcom, self.hand_body)
        g = self.m.opt.gravity
        return -(self._jcom[:, self.dofs].T @ (self.hand_mass * g))

    def control(self, p_d: np.ndarray, R_d: np.ndarray) -> np.ndarray:
        """Compute and apply the impedance torques; returns the applied torques (7,) [Nm]."""
        p, R = self.tcp_pose()
        J = self.jacobian()
        if self._terms is None or self._ticks % self.INERTIA_PERIOD == 0:
            mujoco.mj_fullM(self.m, self.d, self._M)
            self._terms = inertia_terms(self.params, J, self._M[np.ix_(self.dofs, self.dofs)])
            self._load = self.load_torque()  # the hand's COM Jacobian changes as slowly
        self._ticks += 1
        q = self.d.qpos[self.qadr]
        qd = self.d.qvel[self.dofs]
        tau = cartesian_impedance_torque(
            self.params, self._terms, p, R, p_d, R_d, J, qd, q, self.q_null
        )
        tau = np.clip(tau + self._load, -self.tau_max, self.tau_max)
        self.d.ctrl[self.act] = tau
        self.last_torque = tau
        return tau

    def solve_ik(
        self, p_d: np.ndarray, R_d: np.ndarray, q0: np.ndarray, iters: int = 200
    ) -> np.ndarray:
        """Damped least-squares IK of the TCP pose from q0 (7,) [rad]; writes qpos, returns q."""
        q = np.array(q0, dtype=float)
        lo = self.m.jnt_range[[self.m.joint(n).id for n in ARM_JOINTS], 0]
        hi = self.m.jnt_range[[self.m.joint(n).id for n in ARM_JOINTS], 1]
        for _ in range(iters):
            self.d.qpos[self.qadr] = q
            mujoco.mj_kinematics(self.m, self.d)
            mujoco.mj_comPos(self.m, self.d)
            p, R = self.tcp_pose()
            e = np.concatenate([p_d - p, rotation_error(R_d, R)])
            if np.linalg.norm(e) < 1e-7:
                break
            J = self.jacobian()
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), e)
            dq += 0.05 * (np.eye(7) - np.linalg.pinv(J) @ J) @ (q0 - q)
            q = np.clip(q + dq, lo * 0.98, hi * 0.98)
        self.d.qpos[self.qadr] = q
        self._terms = None
        return q
