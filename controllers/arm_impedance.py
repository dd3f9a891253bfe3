"""Cartesian impedance control of a redundant arm (KUKA LWR/iiwa Cartesian impedance mode).

    tau = J^T [K_t e_p - D_t v ;  K_r e_r - D_r w]  +  N^T (K_n (q_n - q) - D_n qd)  +  tau_load

with e_p = p_d - p, e_r = log(R_d R^T) (world frame), damping from a damping ratio through
the task-space inertia Lambda = (J M^-1 J^T)^-1:  D = 2 zeta Lambda^(1/2) K^(1/2) (symmetrised),
and the dynamically consistent null-space projector N = I - J^T J#^T, J# = M^-1 J^T Lambda.
Arm gravity is compensated by the plant; ``tau_load`` compensates the tool (hand) weight.

Stiffness defaults: 1.5 kN/m translational and 100 Nm/rad rotational (REFERENCE A, 001 §8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.errors import check_range
from controllers.rotations import axis_angle


@dataclass(frozen=True)
class ArmImpedanceParams:
    """Gains of the Cartesian impedance.

    Attributes:
        k_trans: Translational stiffness in [N/m] (001: 1.5 kN/m).
        k_rot: Rotational stiffness in [Nm/rad] (001: 100 Nm/rad).
        zeta: Damping ratio of the Cartesian spring [-].
        k_null: Null-space joint stiffness in [Nm/rad].
        zeta_null: Null-space damping ratio [-] (against the joint inertia).
    """

    k_trans: float = 1500.0
    k_rot: float = 100.0
    zeta: float = 0.9
    k_null: float = 10.0
    zeta_null: float = 1.0

    def validate(self) -> None:
        for name, lo, hi in (
            ("k_trans", 0.0, 5000.0),
            ("k_rot", 0.0, 300.0),
            ("zeta", 0.0, 2.0),
            ("k_null", 0.0, 100.0),
            ("zeta_null", 0.0, 2.0),
        ):
            check_range(name, getattr(self, name), lo, hi)


def rotation_error(R_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (3,) [rad] of R_desired R^T, in the world frame."""
    return axis_angle(R_desired @ R.T)


def _sqrtm_psd(A: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


@dataclass(frozen=True)
class InertiaTerms:
    """Configuration-dependent terms of the law, cheap to reuse for a few milliseconds.

    Attributes:
        D: Cartesian damping matrix (6, 6) [N s/m, Nm s/rad].
        N: Null-space projector for torques (n, n).
        d_null: Null-space joint damping (n,) [Nm s/rad].
        k: Cartesian stiffness diagonal (6,) [N/m, Nm/rad].
    """

    D: np.ndarray
    N: np.ndarray
    d_null: np.ndarray
    k: np.ndarray


def inertia_terms(params: ArmImpedanceParams, J: np.ndarray, M: np.ndarray) -> InertiaTerms:
    """Damping from the damping ratio and the dynamically consistent null-space projector.

    Args:
        J: TCP Jacobian (6, n), rows [linear; angular], world frame.
        M: Joint-space inertia (n, n) [kg m^2].
    """
    Minv_JT = np.linalg.solve(M, J.T)  # (n, 6)
    Lam = np.linalg.inv(J @ Minv_JT + 1e-9 * np.eye(6))
    Ks = np.sqrt(np.diag([params.k_trans] * 3 + [params.k_rot] * 3))
    Ls = _sqrtm_psd(Lam)
    D = params.zeta * (Ls @ Ks + Ks @ Ls)
    Jbar = Minv_JT @ Lam  # dynamically consistent pseudo-inverse (n, 6)
    N = np.eye(J.shape[1]) - J.T @ Jbar.T
    d_null = 2.0 * params.zeta_null * np.sqrt(params.k_null * np.diag(M))
    k = np.array([params.k_trans] * 3 + [params.k_rot] * 3)
    return InertiaTerms(D, N, d_null, k)


def cartesian_impedance_torque(
    params: ArmImpedanceParams,
    terms: InertiaTerms,
    p: np.ndarray,
    R: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    J: np.ndarray,
    qd: np.ndarray,
    q: np.ndarray,
    q_null: np.ndarray,
    wrench_ff: np.ndarray | None = None,
) -> np.ndarray:
    """Joint torques (n,) [Nm] of the Cartesian impedance law.

    Args:
        terms: From :func:`inertia_terms` (may be a few ms old).
        p, R: Current TCP position (3,) [m] and orientation (3, 3), world frame.
        p_d, R_d: Desired TCP position (3,) [m] and orientation (3, 3).
        J: TCP Jacobian (6, n), rows [linear; angular], world frame.
        qd: Joint velocities (n,) [rad/s].
        q, q_null: Joint positions (n,) [rad] and the null-space rest posture (n,) [rad].
        wrench_ff: Optional feed-forward wrench (6,) [N, Nm] added at the TCP.
    """
    e = np.concatenate([p_d - p, rotation_error(R_d, R)])
    F = terms.k * e - terms.D @ (J @ qd)
    if wrench_ff is not None:
        F = F + wrench_ff
    tau_null = params.k_null * (q_null - q) - terms.d_null * qd
    return J.T @ F + terms.N @ tau_null
