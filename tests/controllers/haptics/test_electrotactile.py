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


def test_current_limit_is_10_ma_for_any_voltage_and_electrode():
    """003 §III-B: <= 10 mA. A 20 V source into 1 kOhm would drive 20 mA: limited to 10 mA;
    into 100 kOhm it drives V / Z = 0.2 mA; no current while not stimulating."""
    e = Electrotactile(ElectrotactileParams())
    assert e.update(0.0) == 0.0 and e.current == 0.0
    e.update(10.0)
    assert e.grade > 0 and e.current == pytest.approx(0.010)
    e.update(10.0, enabled=False)
    assert e.current == 0.0
    for v in (0.0, 5.0, 20.0):
        for z in (100.0, 1e3, 1e5, 1e6):
            e = Electrotactile(ElectrotactileParams(voltage=v, impedance=z))
            e.update(10.0)
            assert 0.0 <= e.current <= 0.010 + 1e-15
            assert e.current == pytest.approx(min(v / z, 0.010))
    with pytest.raises(ParameterError, match="current_limit"):
        ElectrotactileParams(current_limit=0.02).validate()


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
        ({"force_max": 0.4}, "force_max"),
        ({"freq_max": 150.0}, "[0.0, 100.0] Hz"),
        ({"n_grades": 0}, "[1, 64]"),
        ({"force_min": float("nan")}, "force_min"),
    ],
)
def test_bad_parameters(kw, fragment):
    with pytest.raises(ParameterError) as err:
        Electrotactile(ElectrotactileParams(**kw))
    assert fragment in str(err.value)
