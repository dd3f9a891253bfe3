"""Cartesian impedance control of a redundant arm (KUKA LWR/iiwa Cartesian impedance mode).

    tau = J^T [K_t e_p - D_t v ;  K_r e_r - D_r w]  +  N^T (K_n (q_n - q) - D_n qd)  +  tau_load

with e_p = p_d - p, e_r = log(R_d R^T) (world frame), damping from a damping ratio through
the task-space inertia Lambda = (J M^-1 J^T)^-1:  D = 2 zeta Lambda^(1/2) K^(1/2) (symmetrised),
and the dynamically consistent null-space projector N = I - J^T J#^T, J# = M^-1 J^T Lambda.
Arm gravity is compensated by the plant; ``tau_load`` compensates the tool (hand) weight.

Stiffness defaults: 1.5 kN/m translational and 100 Nm/rad rotational (REFERENCE A, 001 §8).

The law runs in the arm's 1 kHz loop, so it is written for small matrices: the inertia terms
call LAPACK / BLAS directly (numpy's linalg wrappers cost several us per 7x7 call) and can be
computed in slices over consecutive ticks (:func:`inertia_term_stages`); the torque can write
into preallocated buffers (:class:`ImpedanceWork`). The triangular solves use BLAS ``dtrsm``,
not LAPACK ``dtrtrs``: OpenBLAS's own ``dtrtrs`` hands even a 7x7 solve to its thread pool,
which stalled for milliseconds whenever the other core was busy.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import blas, lapack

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


def rotation_error(
    R_desired: np.ndarray, R: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Axis-angle vector (3,) [rad] of R_desired R^T, in the world frame (into `out` if given)."""
    return axis_angle(R_desired @ R.T, out)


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


@lru_cache(maxsize=16)
def _stiffness_terms(params: ArmImpedanceParams) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness diagonal k (6,) [N/m, Nm/rad] and the damping gain G (6, 6) of `params`.

    With K = diag(k) and Lambda^(1/2) = Ls, D = zeta (Ls K^(1/2) + K^(1/2) Ls) = Ls * G
    (element-wise), G_ij = zeta (sqrt(k_i) + sqrt(k_j)). Cached per parameter set (read-only).
    """
    k = np.array([params.k_trans] * 3 + [params.k_rot] * 3)
    ks = np.sqrt(k)
    G = params.zeta * (ks[:, None] + ks[None, :])
    k.flags.writeable = False
    G.flags.writeable = False
    return k, G


@lru_cache(maxsize=4)
def _identity(n: int) -> np.ndarray:
    """Read-only identity matrix (n, n)."""
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


#: Regularisation of the task-space inertia inverse: Lambda = (J M^-1 J^T + 1e-9 I)^-1.
LAMBDA_REG = 1e-9


#: Number of steps of :func:`inertia_term_stages` (calls of ``next`` until the terms come out).
INERTIA_STAGES = 4


def inertia_term_stages(
    params: ArmImpedanceParams, J: np.ndarray, M: np.ndarray
) -> Iterator[InertiaTerms | None]:
    """:func:`inertia_terms` in ``INERTIA_STAGES`` slices of similar cost, for a real-time loop
    that spreads the computation over consecutive ticks.

    Yields None after each slice but the last, then the terms. `J` and `M` are read until the
    last slice: pass arrays that stay unchanged until then (snapshots).

    Computed from the Cholesky factor M = L L^T and the SVD of the mass-weighted Jacobian
    B = J L^-T = U S W^T (U (6, 6), W (n, 6)), which avoids forming and inverting the
    ill-conditioned J M^-1 J^T near singularities (accurate to ~1e-11 there, where the direct
    solve / inv / eigh route loses ~1e-7). With c = 1e-9 (``LAMBDA_REG``):

        Lambda = (B B^T + c I)^-1 = U (S^2 + c)^-1 U^T,   Lambda^(1/2) = U (S^2 + c)^(-1/2) U^T
        N = I - J^T Jbar^T = I - L W S^2 (S^2 + c)^-1 W^T L^-1

    Args:
        J: TCP Jacobian (6, n), rows [linear; angular], world frame.
        M: Joint-space inertia (n, n) [kg m^2], symmetric positive definite.

    Raises:
        numpy.linalg.LinAlgError: M is not positive definite, or the SVD did not converge.
    """
    L, info = lapack.dpotrf(M, lower=1)  # M = L L^T
    if info != 0:
        raise np.linalg.LinAlgError(f"joint-space inertia is not positive definite ({info})")
    BT = blas.dtrsm(1.0, L, J.T, lower=1)  # B^T = L^-1 J^T (n, 6)
    yield None
    W, s, Ut, info = lapack.dgesdd(BT, full_matrices=0)  # B^T = W S U^T
    if info != 0:
        raise np.linalg.LinAlgError(f"SVD of the mass-weighted Jacobian failed ({info})")
    yield None
    s_sq = s * s
    s2 = s_sq + LAMBDA_REG  # eigenvalues of Lambda^-1
    k, G = _stiffness_terms(params)
    D = ((Ut.T * s2**-0.5) @ Ut) * G  # Lambda^(1/2) * G
    d_null = 2.0 * params.zeta_null * np.sqrt(params.k_null * M.diagonal())
    yield None
    LinvT_W = blas.dtrsm(1.0, L, W, lower=1, trans_a=1)  # L^-T W (n, 6)
    N = _identity(J.shape[1]) - ((L @ W) * (s_sq / s2)) @ LinvT_W.T
    yield InertiaTerms(D, N, d_null, k)


def inertia_terms(params: ArmImpedanceParams, J: np.ndarray, M: np.ndarray) -> InertiaTerms:
    """Damping from the damping ratio and the dynamically consistent null-space projector.

    All slices of :func:`inertia_term_stages` at once (see there for the method).

    Args:
        J: TCP Jacobian (6, n), rows [linear; angular], world frame.
        M: Joint-space inertia (n, n) [kg m^2], symmetric positive definite.

    Raises:
        numpy.linalg.LinAlgError: M is not positive definite, or the SVD did not converge.
    """
    *_, terms = inertia_term_stages(params, J, M)
    assert terms is not None
    return terms


class ImpedanceWork:
    """Preallocated buffers of :func:`cartesian_impedance_torque` for an n-joint arm.

    Args:
        n: Number of joints.
    """

    def __init__(self, n: int) -> None:
        self.e = np.zeros(6)  # pose error [m; rad]
        self.e_p, self.e_r = self.e[:3], self.e[3:]
        self.R_err = np.zeros((3, 3))
        self.twist = np.zeros(6)  # J qd [m/s; rad/s]
        self.F = np.zeros(6)  # TCP wrench [N; Nm]
        self.DJqd = np.zeros(6)
        self.tau_null = np.zeros(n)  # [Nm]
        self.tmp = np.zeros(n)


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
    *,
    work: ImpedanceWork | None = None,
    out: np.ndarray | None = None,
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
        work: Buffers to reuse (allocated per call if None); the 1 kHz loop passes its own.
        out: Optional (n,) array to write the torques into (returned).
    """
    w = work if work is not None else ImpedanceWork(J.shape[1])
    np.subtract(p_d, p, out=w.e_p)
    np.matmul(R_d, R.T, out=w.R_err)
    axis_angle(w.R_err, out=w.e_r)
    F = np.multiply(terms.k, w.e, out=w.F)
    np.matmul(J, qd, out=w.twist)
    F -= np.matmul(terms.D, w.twist, out=w.DJqd)
    if wrench_ff is not None:
        F += wrench_ff
    tau_null = np.subtract(q_null, q, out=w.tau_null)
    tau_null *= params.k_null
    tau_null -= np.multiply(terms.d_null, qd, out=w.tmp)
    tau = np.matmul(J.T, F, out=out)
    tau += np.matmul(terms.N, tau_null, out=w.tmp)
    return tau
