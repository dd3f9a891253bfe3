"""Electrotactile channel (003 §III-B): 0-100 Hz rising with grasp force, 8 grades."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.haptics.electrotactile import Electrotactile, ElectrotactileParams


def sweep(p: ElectrotactileParams, f_hi: float) -> tuple[np.ndarray, np.ndarray]:
    e = Electrotactile(p)
    forces = np.linspace(0.0, f_hi, 4001)
    freq = np.array([e.update(f) for f in forces])
    grades = np.array([e.grade_of(f) for f in forces])
    return freq, grades


def test_frequency_monotonic_with_eight_grades():
    p = ElectrotactileParams()
    freq, grades = sweep(p, 30.0)
    assert np.all(np.diff(freq) >= 0.0)
    assert sorted(set(grades.tolist())) == list(range(9))  # off + 8 grades
    assert freq[0] == 0.0 and freq[-1] == 100.0
    assert np.allclose(freq, grades * 12.5)


def test_configurable_force_range():
    p = ElectrotactileParams(force_min=1.0, force_max=5.0)
    e = Electrotactile(p)
    assert e.update(1.0) == 0.0
    assert e.update(1.01) == 12.5
    assert e.update(3.0) == pytest.approx(50.0)  # half the range -> grade 4
    assert e.update(5.0) == 100.0 and e.update(500.0) == 100.0
    assert e.update(5.0, enabled=False) == 0.0 and e.grade == 0


@pytest.mark.parametrize(
    ("kw", "fragment"),
    [
        ({"force_max": 0.1}, "force_max"),
        ({"freq_max": 150.0}, "[0.0, 100.0] Hz"),
        ({"n_grades": 0}, "[1, 64]"),
        ({"force_min": float("nan")}, "force_min"),
    ],
)
def test_bad_parameters(kw, fragment):
    with pytest.raises(ParameterError) as err:
        Electrotactile(ElectrotactileParams(**kw))
    assert fragment in str(err.value)
