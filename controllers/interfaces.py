"""The contract between the engine and any hand controller.

The engine adapts the plant's sensor frame into a :class:`ControlFrame` once per control tick
(``sim/adapters.py``), calls :meth:`HandController.tick`, and applies the returned
:class:`ActuatorCommand` after clipping it to the plant's limits. A controller therefore never
sees MuJoCo: the same class runs on the simulated SoftHand, a variant hand described by another
``HandSpec`` (IH2, KIT, a dexterous hand), or, later, on a real device.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

Telemetry = Mapping[str, float | str | bool | list[float]]


@dataclass(frozen=True)
class ControlFrame:
    """What a hand controller may read at one control tick.

    Attributes:
        t: Time [s].
        dt: Control period [s].
        motor_angle: Encoder angle of each motor's output shaft (n_motors,) [rad].
        motor_current: Measured current of each motor (n_motors,) [A].
        emg: Processed operator activations by channel name (e.g. ``fds``, ``edc``), each in
            [0, 1]; empty when no operator input is configured.
        tip_force: Fingertip force by finger (3,) [N], fingertip frame (x along the phalanx,
            z out of the pad), for fingers with an F/T sensor.
        fsr: FSR normal force by finger [N].
        accel: Tip accelerometer samples since the previous tick (n_acc, n_substeps, 3)
            [m/s^2], sensor frames, gravity included.
        accel_fingers: Finger names of the rows of ``accel``.
    """

    t: float
    dt: float
    motor_angle: np.ndarray
    motor_current: np.ndarray
    emg: Mapping[str, float] = field(default_factory=dict)
    tip_force: Mapping[str, np.ndarray] = field(default_factory=dict)
    fsr: Mapping[str, float] = field(default_factory=dict)
    accel: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    accel_fingers: tuple[str, ...] = ()


@dataclass(frozen=True)
class ActuatorLimits:
    """Safe command range of each motor.

    Attributes:
        current_limit: Largest current magnitude per motor (n_motors,) [A].
        torque_per_amp: Output-shaft torque per ampere, N*K_t (n_motors,) [Nm/A].
        angle_range: (min, max) output-shaft angle per motor (n_motors, 2) [rad].
    """

    current_limit: np.ndarray
    torque_per_amp: np.ndarray
    angle_range: np.ndarray

    @property
    def n_motors(self) -> int:
        return int(len(self.current_limit))


@dataclass(frozen=True)
class ActuatorCommand:
    """Motor current set-points (n_motors,) [A]; the engine clips them to the limits."""

    motor_current: np.ndarray


class HandController(Protocol):
    """Anything that maps control frames to actuator commands at the control rate."""

    name: str

    def reset(self, frame: ControlFrame) -> None:
        """Start from the state in `frame` (bumpless: no step in the command)."""
        ...

    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        """One control period. Must not raise on finite input; never allocates large arrays."""
        ...

    def telemetry(self) -> Telemetry:
        """Flat, JSON-ready values for the published state (units in the key's docs)."""
        ...
