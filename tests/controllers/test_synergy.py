"""Synergy mappings (001 eq 3-5) against an independent recomputation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.synergy import (
    SynergyParams,
    SynergyReference,
    postural_drive,
    stiffness_command,
    stiffness_synergy,
)

P = SynergyParams()
GRID = [(f, e) for f in np.linspace(0, 1, 11) for e in np.linspace(0, 1, 11)]


def eq4(fds: float, edc: float) -> float:
    """001 eq 4 as printed: a_q (1 - e^(-b_q x)) / (1 + e^(-b_q x)), x = FDS - EDC."""
    x = fds - edc
    return 1.0 * (1 - math.exp(-5.03 * x)) / (1 + math.exp(-5.03 * x))


def eq5(fds: float, edc: float) -> float:
    """001 eq 5 as printed with a_k = 1.87, b_k = 0.579 (Fig. 8)."""
    y = fds + edc
    return 1.87 * (1 - math.exp(-0.579 * y)) / (1 + math.exp(-0.579 * y))


def test_paper_parameters_are_the_defaults() -> None:
    assert (P.a_q, P.b_q, P.a_k, P.b_k, P.k_min, P.k_max) == (1.0, 5.03, 1.87, 0.579, 5.0, 50.0)


@pytest.mark.parametrize(("fds", "edc"), GRID)
def test_maps_match_eq4_eq5(fds: float, edc: float) -> None:
    assert postural_drive(fds, edc, P) == pytest.approx(eq4(fds, edc), abs=1e-12)
    assert stiffness_synergy(fds, edc, P) == pytest.approx(eq5(fds, edc), abs=1e-12)
    expected_k = min(max(50.0 * eq5(fds, edc), 5.0), 50.0)
    assert stiffness_command(fds, edc, P) == pytest.approx(expected_k, abs=1e-10)


def test_reference_b_example_values() -> None:
    """REFERENCE B: K ~ 8 at FDS+EDC = 0.3, ~24 at 0.9, ~43 at 1.7; floor 5 at rest."""
    assert stiffness_command(0.15, 0.15, P) == pytest.approx(8, abs=0.5)
    assert stiffness_command(0.45, 0.45, P) == pytest.approx(24, abs=0.5)
    assert stiffness_command(0.85, 0.85, P) == pytest.approx(43, abs=0.5)
    assert stiffness_command(0.0, 0.0, P) == 5.0
    assert stiffness_command(1.0, 1.0, P) <= 50.0


def test_eq3_recursion_matches_an_independent_loop_and_its_steady_state() -> None:
    T = 0.001
    ref = SynergyReference(P, T)
    fds, edc = 0.7, 0.3
    delta = eq4(fds, edc)
    kn = min(max(50 * eq5(fds, edc), 5), 50) / 50
    q = 0.0
    for _ in range(3000):
        q = (1 - kn * T / P.c) * q + (T * P.a_tau / P.c) * delta + (kn * T / P.c) * P.q_0
        q = min(max(q, 0.0), 1.0)
        got = ref.step(fds, edc)
    assert got == pytest.approx(q, abs=1e-12)
    # steady state q_0 + a_tau delta / K_n, reached with time constant c / K_n
    for _ in range(int(10 * P.c / kn / T)):
        got = ref.step(fds, edc)
    assert got == pytest.approx(min(P.q_0 + P.a_tau * delta / kn, 1.0), abs=1e-4)


def test_flexion_closes_extension_opens() -> None:
    ref = SynergyReference(P, 0.001)
    for _ in range(1000):
        ref.step(0.8, 0.1)
    assert ref.q_s > 0.9
    for _ in range(1000):
        ref.step(0.05, 0.6)
    assert ref.q_s == 0.0


@pytest.mark.parametrize(
    ("fds", "edc", "field"), [(1.5, 0.0, "fds"), (0.2, -0.01, "edc"), (math.nan, 0.1, "fds")]
)
def test_bad_activation_raises_and_keeps_state(fds: float, edc: float, field: str) -> None:
    ref = SynergyReference(P, 0.001)
    for _ in range(100):
        ref.step(0.6, 0.2)
    before = (ref.q_s, ref.k, ref.delta)
    with pytest.raises(ParameterError, match=rf"{field} must be finite and in \[0.0, 1.0\]"):
        ref.step(fds, edc)
    assert (ref.q_s, ref.k, ref.delta) == before


@pytest.mark.parametrize(
    ("field", "value", "range_text"),
    [("k_min", 2.0, r"\[5.0, 50.0\]"), ("k_max", 60.0, r"\[5.0, 50.0\]"), ("c", 0.0, "c must")],
)
def test_bad_params_name_field_and_range(field: str, value: float, range_text: str) -> None:
    bad = SynergyParams(**{field: value})
    with pytest.raises(ParameterError, match=range_text):
        bad.validate()
    with pytest.raises(ParameterError, match=field):
        SynergyReference(bad)
