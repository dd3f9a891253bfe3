"""Adapter between MuJoCo and the arm's Cartesian impedance controller.

Resolves names to ids once, computes the TCP Jacobian and the joint-space inertia, calls the
pure controller in `controllers.arm_impedance`, and writes clipped joint torques.

:meth:`ArmDriver.control` runs every 1 ms control tick, so it allocates little: the arm's
joints are one serial chain, so their dofs, qpos addresses and actuators are contiguous ranges
and the arm's columns of the Jacobians are views of preallocated buffers; the arm's block of
the joint-space inertia is gathered straight from MuJoCo's sparse ``d.M`` with a precomputed
index, and the torque law writes into reused buffers. The inertia-dependent terms (damping,
null-space projector) are refreshed from a snapshot of J and M in ``INERTIA_STAGES`` slices on
consecutive ticks, so that no tick carries the whole refresh.
"""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np

from controllers.arm_impedance import (
    INERTIA_STAGES,
    ArmImpedanceParams,
    ImpedanceWork,
    InertiaTerms,
    cartesian_impedance_torque,
    inertia_term_stages,
    inertia_terms,
    rotation_error,
)
from sim.arm_mjcf import ARM_JOINTS


def contiguous_range(idx: np.ndarray, what: str) -> slice:
    """The slice equal to the index array `idx`, which must be a contiguous ascending range.

    Raises:
        ValueError: `idx` is empty or not contiguous (the message names `what`).
    """
    if idx.size == 0 or not np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        raise ValueError(f"arm {what} must be a contiguous range, got {idx.tolist()}")
    return slice(int(idx[0]), int(idx[0]) + idx.size)


def sparse_block_index(model: mujoco.MjModel, dofs: np.ndarray) -> np.ndarray:
    """Flat indices (n, n) into ``MjData.M`` of the inertia block M[dofs][:, dofs].

    ``MjData.M`` holds the lower triangle of the joint-space inertia in CSR form (rows
    ``M_rowadr``/``M_rownnz``, columns ``M_colind``); M is symmetric, so entry (i, j) is read
    from row max(i, j). Every pair must be stored, as it is for dofs on one kinematic chain.

    Raises:
        ValueError: some pair of `dofs` has no stored entry (not on one chain).
    """
    n = len(dofs)
    idx = np.zeros((n, n), dtype=np.intp)
    for a, i in enumerate(dofs):
        for b, j in enumerate(dofs):
            row, col = max(int(i), int(j)), min(int(i), int(j))
            adr = int(model.M_rowadr[row])
            cols = model.M_colind[adr : adr + int(model.M_rownnz[row])]
            hit = np.flatnonzero(cols == col)
            if hit.size != 1:
                raise ValueError(f"dofs {row} and {col} share no inertia entry (not one chain)")
            idx[a, b] = adr + int(hit[0])
    return idx


class ArmDriver:
    """Cartesian impedance of the ``hand_tcp`` site with the hand's weight compensated."""

    #: Start a refresh of the inertia-dependent terms every this many control ticks. A refresh
    #: snapshots J and M at its first tick and its terms take effect ``INERTIA_STAGES - 1``
    #: ticks later, so the terms in use are 3 to 10 ticks old (<= 10 ms at 1 kHz). The tool-load
    #: torque is recomputed at the first tick of each refresh (0 to 7 ticks old).
    INERTIA_PERIOD = 8

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: ArmImpedanceParams):
        params.validate()
        if self.INERTIA_PERIOD < INERTIA_STAGES:  # a refresh must end before the next starts
            raise ValueError(f"INERTIA_PERIOD must be >= {INERTIA_STAGES} ticks")
        self.m, self.d, self.params = model, data, params
        jids = [model.joint(n).id for n in ARM_JOINTS]
        nj = len(jids)
        self.dofs = np.array([model.jnt_dofadr[j] for j in jids])
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.act = np.array([model.actuator(n).id for n in ARM_JOINTS])
        self.tau_max = model.actuator_ctrlrange[self.act, 1].copy()
        self._neg_tau_max = -self.tau_max
        self.site = model.site("hand_tcp").id
        self.hand_body = model.body("hand_base").id
        self.hand_mass = float(model.body_subtreemass[self.hand_body])
        # slices into qpos / qvel (and Jacobian columns) / ctrl: views, no gathers
        self._qsel = contiguous_range(self.qadr, "qpos addresses")
        self._vsel = contiguous_range(self.dofs, "dofs")
        self._asel = contiguous_range(self.act, "actuators")
        # views of the TCP pose in MjData (its arrays live as long as `data`)
        self._p = data.site_xpos[self.site]
        self._R = data.site_xmat[self.site].reshape(3, 3)
        self._jac = np.zeros((6, model.nv))  # [linear; angular] TCP Jacobian, all dofs
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        self._J = self._jac[:, self._vsel]  # its arm columns (view)
        self._jcom = np.zeros((3, model.nv))  # hand COM Jacobian
        self._Jcom = self._jcom[:, self._vsel]
        self._M_idx = sparse_block_index(model, self.dofs)
        self._M_sparse = data.M  # view of MjData's sparse inertia
        # snapshots of J and M that a refresh in progress reads
        self._J_ref = np.zeros((6, nj))
        self._M = np.zeros((nj, nj))
        self._stages: Iterator[InertiaTerms | None] | None = None  # refresh in progress
        self._weight = np.zeros(3)  # hand weight [N]
        self._work = ImpedanceWork(nj)
        self._tau = np.zeros(nj)
        self.q_null = np.zeros(nj)
        self.last_torque = np.zeros(nj)
        self._terms: InertiaTerms | None = None
        self._load = np.zeros(nj)
        self._ticks = 0

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Current TCP position (3,) [m] and rotation (3, 3), world frame."""
        return self._p.copy(), self._R.copy()

    def _update_jacobian(self) -> np.ndarray:
        """Recompute the TCP Jacobian (6, 7) into the driver's buffer and return it (no copy)."""
        mujoco.mj_jacSite(self.m, self.d, self._jacp, self._jacr, self.site)
        return self._J

    def jacobian(self) -> np.ndarray:
        """TCP Jacobian (6, 7) with respect to the arm joints."""
        return self._update_jacobian().copy()

    def _update_load_torque(self, out: np.ndarray) -> np.ndarray:
        """Joint torques (7,) [Nm] that hold the hand's weight, written into `out`."""
        mujoco.mj_jacSubtreeCom(self.m, self.d, self._jcom, self.hand_body)
        np.multiply(self.m.opt.gravity, self.hand_mass, out=self._weight)
        np.matmul(self._weight, self._Jcom, out=out)
        return np.negative(out, out=out)

    def load_torque(self) -> np.ndarray:
        """Joint torques (7,) [Nm] that hold the hand's weight (tool-load compensation)."""
        return self._update_load_torque(np.zeros(len(self.dofs)))

    def _snapshot(self, J: np.ndarray) -> None:
        """Start a refresh: copy J and the arm's inertia block, recompute the tool load."""
        np.copyto(self._J_ref, J)
        self._M_sparse.take(self._M_idx, out=self._M)  # arm block of the inertia [kg m^2]
        self._update_load_torque(self._load)  # the hand's COM Jacobian changes as slowly

    def control(self, p_d: np.ndarray, R_d: np.ndarray) -> np.ndarray:
        """Compute and apply the impedance torques; returns the applied torques (7,) [Nm].

        Advances the staged refresh of the inertia terms by one slice (see
        ``INERTIA_PERIOD``); right after construction or :meth:`solve_ik` the terms are computed
        in full at once.
        """
        d = self.d
        J = self._update_jacobian()
        if self._terms is None:
            self._snapshot(J)
            self._terms = inertia_terms(self.params, self._J_ref, self._M)
            self._stages = None
        elif self._ticks % self.INERTIA_PERIOD == 0:
            self._snapshot(J)
            self._stages = inertia_term_stages(self.params, self._J_ref, self._M)
        if self._stages is not None:
            terms = next(self._stages)
            if terms is not None:
                self._terms, self._stages = terms, None
        self._ticks += 1
        tau = cartesian_impedance_torque(
            self.params,
            self._terms,
            self._p,
            self._R,
            p_d,
            R_d,
            J,
            d.qvel[self._vsel],
            d.qpos[self._qsel],
            self.q_null,
            work=self._work,
            out=self._tau,
        )
        tau += self._load
        np.minimum(tau, self.tau_max, out=tau)
        np.maximum(tau, self._neg_tau_max, out=tau)
        d.ctrl[self._asel] = tau
        self.last_torque = tau.copy()
        return self.last_torque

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
        self._terms, self._stages = None, None
        return q
