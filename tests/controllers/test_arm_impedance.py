"""Cartesian impedance law of the arm and its rotation log map, against direct numpy oracles
(solve / inv / eigh, written as in the law's docstring)."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
from controllers.rotations import axis_angle, rotation_from_axis_angle

PARAMS = ArmImpedanceParams()


def oracle_axis_angle(R: np.ndarray) -> np.ndarray:
    """The log map as vector numpy code (the implementation before the scalar rewrite)."""
    cos = min(max((float(R[0, 0] + R[1, 1] + R[2, 2]) - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sin(angle)
    if s < 1e-6:
        if cos > 0:
            return 0.5 * v
        axis = np.sqrt(np.clip((np.diag(R) + 1.0) / 2.0, 0.0, None))
        axis *= np.sign(v + (v == 0))
        return angle * axis / max(float(np.linalg.norm(axis)), 1e-12)
    return angle / (2.0 * s) * v


def oracle_terms(params: ArmImpedanceParams, J: np.ndarray, M: np.ndarray) -> InertiaTerms:
    """D = 2 zeta Lambda^(1/2) K^(1/2) (symmetrised), N = I - J^T Jbar^T, directly."""
    Minv_JT = np.linalg.solve(M, J.T)
    Lam = np.linalg.inv(J @ Minv_JT + 1e-9 * np.eye(6))
    w, V = np.linalg.eigh(0.5 * (Lam + Lam.T))
    Ls = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T
    Ks = np.sqrt(np.diag([params.k_trans] * 3 + [params.k_rot] * 3))
    D = params.zeta * (Ls @ Ks + Ks @ Ls)
    N = np.eye(J.shape[1]) - J.T @ (Minv_JT @ Lam).T
    d_null = 2.0 * params.zeta_null * np.sqrt(params.k_null * np.diag(M))
    k = np.array([params.k_trans] * 3 + [params.k_rot] * 3)
    return InertiaTerms(D, N, d_null, k)


def random_arm(rng: np.random.Generator, n: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """A well-conditioned Jacobian (6, n) and SPD inertia (n, n) [kg m^2]."""
    J = rng.normal(size=(6, n))
    A = rng.normal(size=(n, n))
    M = A @ A.T * 0.2 + np.diag(rng.uniform(0.05, 0.5, n))
    return J, M


def assert_rel(a: np.ndarray, b: np.ndarray, rel: float) -> None:
    assert np.abs(a - b).max() <= rel * np.abs(b).max()


def random_rotation(rng: np.random.Generator, angle: float) -> np.ndarray:
    axis = rng.normal(size=3)
    return rotation_from_axis_angle(axis / np.linalg.norm(axis) * angle)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.3, 2.0, math.pi - 1e-3, math.pi - 1e-8])
def test_axis_angle_matches_the_vector_oracle(angle: float) -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        R = random_rotation(rng, angle)
        np.testing.assert_allclose(axis_angle(R), oracle_axis_angle(R), rtol=0, atol=1e-12)
        assert np.linalg.norm(axis_angle(R)) == pytest.approx(angle, abs=1e-6)


@pytest.mark.parametrize(
    "R",
    [
        np.diag([1.0, -1.0, -1.0]),
        np.diag([-1.0, 1.0, -1.0]),
        np.diag([-1.0, -1.0, 1.0]),
        np.eye(3),
        rotation_from_axis_angle(np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0) * math.pi),
    ],
)
def test_axis_angle_at_exactly_0_and_pi(R: np.ndarray) -> None:
    np.testing.assert_allclose(axis_angle(R), oracle_axis_angle(R), rtol=0, atol=1e-12)


def test_axis_angle_and_rotation_error_write_into_out() -> None:
    rng = np.random.default_rng(2)
    R_d, R = random_rotation(rng, 0.7), random_rotation(rng, 0.4)
    out = np.zeros(6)
    assert axis_angle(R_d @ R.T, out=out[3:]) is not None
    np.testing.assert_array_equal(out[3:], axis_angle(R_d @ R.T))
    np.testing.assert_array_equal(out[:3], 0.0)
    buf = np.zeros(3)
    assert rotation_error(R_d, R, out=buf) is buf
    np.testing.assert_array_equal(buf, axis_angle(R_d @ R.T))


def test_inertia_terms_match_the_direct_oracle() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        J, M = random_arm(rng)
        got, want = inertia_terms(PARAMS, J, M), oracle_terms(PARAMS, J, M)
        assert_rel(got.D, want.D, 1e-10)
        assert_rel(got.N, want.N, 1e-10)
        np.testing.assert_allclose(got.d_null, want.d_null, rtol=1e-14)
        np.testing.assert_array_equal(got.k, want.k)


def test_staged_inertia_terms_come_out_at_the_last_stage_unchanged() -> None:
    J, M = random_arm(np.random.default_rng(4))
    out = list(inertia_term_stages(PARAMS, J, M))
    assert len(out) == INERTIA_STAGES
    assert all(o is None for o in out[:-1])
    last, full = out[-1], inertia_terms(PARAMS, J, M)
    assert isinstance(last, InertiaTerms)
    for name in ("D", "N", "d_null", "k"):
        np.testing.assert_array_equal(getattr(last, name), getattr(full, name))


def test_null_space_projector_removes_task_space_torques_at_a_singularity() -> None:
    """N J^T = 0 (task torques do not leak into the null space), also with a rank-deficient J;
    D stays symmetric and positive definite."""
    rng = np.random.default_rng(5)
    J, M = random_arm(rng)
    J[5] = J[4] * (1.0 + 1e-12)  # two equal rows: singular
    terms = inertia_terms(PARAMS, J, M)
    assert np.all(np.isfinite(terms.D)) and np.all(np.isfinite(terms.N))
    JT_ok = J[:4].T  # the well-conditioned directions
    assert np.abs(terms.N @ JT_ok).max() < 1e-9 * np.abs(JT_ok).max()
    np.testing.assert_allclose(terms.D, terms.D.T, rtol=0, atol=1e-12 * np.abs(terms.D).max())
    assert np.linalg.eigvalsh(terms.D).min() > 0.0


def test_non_positive_definite_inertia_is_rejected() -> None:
    J, M = random_arm(np.random.default_rng(6))
    M[3, 3] = -1.0
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        inertia_terms(PARAMS, J, M)


def oracle_torque(terms, p, R, p_d, R_d, J, qd, q, q_null, wrench_ff=None) -> np.ndarray:
    e = np.concatenate([p_d - p, oracle_axis_angle(R_d @ R.T)])
    F = terms.k * e - terms.D @ (J @ qd)
    if wrench_ff is not None:
        F = F + wrench_ff
    return J.T @ F + terms.N @ (PARAMS.k_null * (q_null - q) - terms.d_null * qd)


@pytest.mark.parametrize("with_ff", [False, True])
def test_torque_matches_the_law_and_reuses_its_buffers(with_ff: bool) -> None:
    rng = np.random.default_rng(7)
    work, out = ImpedanceWork(7), np.zeros(7)
    for _ in range(20):
        J, M = random_arm(rng)
        terms = inertia_terms(PARAMS, J, M)
        p, p_d = rng.normal(size=3), rng.normal(size=3)
        R, R_d = random_rotation(rng, 1.0), random_rotation(rng, 2.5)
        qd, q, q_null = rng.normal(size=7), rng.normal(size=7), rng.normal(size=7)
        ff = rng.normal(size=6) if with_ff else None
        want = oracle_torque(terms, p, R, p_d, R_d, J, qd, q, q_null, ff)
        args = (PARAMS, terms, p, R, p_d, R_d, J, qd, q, q_null, ff)
        fresh = cartesian_impedance_torque(*args)
        reused = cartesian_impedance_torque(*args, work=work, out=out)
        assert reused is out
        assert_rel(fresh, want, 1e-12)
        np.testing.assert_array_equal(reused, fresh)
