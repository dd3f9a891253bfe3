"""What a hand module may add to the plant: its own sensors and its own motor drive.

A hand registers these in its :class:`~sim.hands.entry.HandEntry` (``sensors=``, ``drive=``,
each a factory called with the built plant); :class:`~sim.plant.Plant` builds them for the
hand registered under its ``HandSpec.name``. The engine, the session and the experiments then
use them through ``sim.adapters.control_frame`` (the sensors fill ``ControlFrame.extra``) and
``sim.control_loop.apply_command`` (a PWM command goes through the drive) with no code of
their own for any hand.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # the plant builds these; a hand module need not import it at run time
    from sim.plant import Plant
    from sim.sensors import SensorFrame

#: Drive kinds: the motor driver takes current set-points, or PWM duties.
DRIVE_KINDS: tuple[str, ...] = ("current", "pwm")


class HandSensors(Protocol):
    """A hand's own sensors (e.g. the KIT hand's barometers, Hall and proximity sensors),
    read once per control tick into named arrays (``ControlFrame.extra``)."""

    @property
    def channels(self) -> Mapping[str, str]:
        """Unit of every channel :meth:`read_extra` returns, by channel name, in its order
        (``info.hand.extra``/``extra_units``; ``"-"`` for a dimensionless one)."""
        ...

    def reset(self) -> None:
        """Clear the sensor state (the plant was reset)."""
        ...

    def read_extra(self, frame: SensorFrame) -> Mapping[str, np.ndarray]:
        """The sensors now, by channel name; `frame` is the platform's sensor frame of the
        same tick (its accelerometer block, its time)."""
        ...


@runtime_checkable
class PadFsr(Protocol):
    """A hand's own model of its FSR pads (e.g. the IH2's sliding-sensitive FSRs,
    ``sim.hands.ih2.PadSensors``): a :class:`HandSensors` that also has this method replaces
    the platform's static FSR model (``sim.sensors.fsr_model`` of the pad's ``touch`` force)
    in ``SensorFrame.fsr``."""

    def read_fsr(self, touch: Mapping[str, float]) -> dict[str, float]:
        """The FSR readings [N] by finger for the pads' summed normal forces `touch` [N] now
        (called once per :meth:`~sim.plant.Plant.read_sensors`; a second call in the same
        physics step must return the same readings)."""
        ...


class MotorDrive(Protocol):
    """A motor driver in front of the plant's current loop (e.g. a PWM H-bridge with the
    winding's back-EMF, ``sim.kit_motor.PwmDrive``).

    Attributes:
        kind: One of :data:`DRIVE_KINDS` (``"pwm"``: :meth:`currents` takes duties).
    """

    kind: str

    def currents(self, command: np.ndarray) -> np.ndarray:
        """The winding currents (n_motors,) [A] that `command` (n_motors,) drives now (for
        ``pwm``: duties in [-1, 1], -1 full reverse ... 1 full forward)."""
        ...


#: Factories a hand module registers (called with the built plant).
SensorsFactory = Callable[["Plant"], HandSensors]
DriveFactory = Callable[["Plant"], MotorDrive]
