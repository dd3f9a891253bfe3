"""Electrotactile grasp-force channel (003 §III-B): one stimulator on the upper arm whose pulse
frequency rises from 0 to 100 Hz with the grasp force, in 8 grades.

    grade = 0                                         if F <= F_min
          = min(ceil(n (F - F_min) / (F_max - F_min)), n)   otherwise       [-]
    f     = f_max * grade / n                                                 [Hz]
    I     = min(V / Z, I_max) while stimulating (grade > 0), else 0          [A]

003 states a +-20 V, <= 10 mA sinusoidal stimulator with eight intensity grades whose pulse
frequency increases 0-100 Hz with the grasping force; the stimulus voltage is kept constant.
Here the eight grades quantise the force range, so the frequency steps by f_max / 8 = 12.5 Hz.
The force is what the hand's sensors measure (the session passes the fingertip F/T force, as a
real device would have; not the simulator's ground truth), and its range is fitted to the
forces this hand produces (docs/haptics.md). The stimulator is a voltage source with a 10 mA
current limit into the skin-electrode impedance Z: with the defaults (20 V into 1 kOhm) it runs
current-limited at 10 mA (10 V across the electrodes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.errors import ParameterError, check_range


@dataclass(frozen=True)
class ElectrotactileParams:
    """Attributes:
    force_min: Sensed grasp force at which stimulation starts (grade 1 just above it) [N]
        (our choice 0.5 N: a light touch on the two fingertip F/T sensors).
    force_max: Sensed grasp force that reaches the top grade [N] (our choice 30 N: the
        SoftHand's firmest grasps give 16-27 N on its thumb + middle F/T sensors, light ones
        1-8 N; docs/haptics.md).
    freq_max: Pulse frequency at the top grade [Hz] (003 §III-B: 100 Hz).
    n_grades: Number of intensity grades [-] (003 §III-B: 8).
    voltage: Stimulus amplitude [V] (003 §III-B: +-20 V, kept constant).
    current_limit: Stimulator current limit [A] (003 §III-B: <= 10 mA).
    impedance: Skin-electrode impedance [Ohm] (our choice 1 kOhm, surface electrodes).
    """

    force_min: float = 0.5
    force_max: float = 30.0
    freq_max: float = 100.0  # 003 §III-B
    n_grades: int = 8  # 003 §III-B
    voltage: float = 20.0  # 003 §III-B
    current_limit: float = 0.010  # 003 §III-B
    impedance: float = 1000.0

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field and its range."""
        for name, v, lo, hi, unit in (
            ("electro.force_min", self.force_min, 0.0, 1000.0, "N"),
            ("electro.force_max", self.force_max, 0.0, 1000.0, "N"),
            ("electro.freq_max", self.freq_max, 0.0, 100.0, "Hz"),
            ("electro.voltage", self.voltage, 0.0, 20.0, "V"),
            ("electro.current_limit", self.current_limit, 0.0, 0.010, "A"),
            ("electro.impedance", self.impedance, 100.0, 1e6, "Ohm"),
        ):
            check_range(name, v, lo, hi, unit)
        if not self.force_min < self.force_max:
            raise ParameterError(
                f"electro.force_max must be > force_min ({self.force_min} N), got {self.force_max}"
            )
        if not (isinstance(self.n_grades, int) and 1 <= self.n_grades <= 64):
            raise ParameterError(
                f"electro.n_grades must be an integer in [1, 64], got {self.n_grades!r}"
            )


class Electrotactile:
    """Maps grasp force to (pulse frequency [Hz], grade [-], current [A]); stateless apart
    from outputs."""

    def __init__(self, params: ElectrotactileParams):
        params.validate()
        self.params = params
        self._scale = params.n_grades / (params.force_max - params.force_min)
        self._f_per_grade = params.freq_max / params.n_grades
        self._amps = min(params.voltage / params.impedance, params.current_limit)
        self.grade = 0
        self.frequency = 0.0
        self.current = 0.0  # stimulus current amplitude [A], <= current_limit

    def reset(self) -> None:
        self.grade = 0
        self.frequency = 0.0
        self.current = 0.0

    def grade_of(self, force: float) -> int:
        """Grade (0 = off ... n_grades) for a grasp force [N] (finite)."""
        p = self.params
        if force <= p.force_min:
            return 0
        grade = math.ceil((force - p.force_min) * self._scale)
        return grade if grade < p.n_grades else p.n_grades  # not min(): called every tick

    def update(self, force: float, enabled: bool = True) -> float:
        """Set the outputs for grasp force [N]; returns the pulse frequency [Hz]."""
        self.grade = self.grade_of(force) if enabled else 0
        self.frequency = self.grade * self._f_per_grade
        self.current = self._amps if self.grade else 0.0
        return self.frequency
