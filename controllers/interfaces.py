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
        intent: The operator's newest discrete intent (open/close/hold/release, grasp type),
            or None when none was given since the start.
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
    intent: Intent | None = None


#: Discrete intent actions (a classifier, a button or a script).
INTENT_ACTIONS: tuple[str, ...] = ("open", "close", "hold", "release")


@dataclass(frozen=True)
class Intent:
    """A discrete operator intent.

    Attributes:
        action: One of :data:`INTENT_ACTIONS`: ``close`` the hand, ``open`` it, ``hold`` the
            current posture, ``release`` (open and let go).
        grasp: Grasp type requested with ``close`` (e.g. ``power``, ``pinch``), or None.
        t: Time the intent was received [s] (simulation time).
    """

    action: str
    grasp: str | None = None
    t: float = 0.0


@dataclass(frozen=True)
class ActuatorLimits:
    """Safe command range of each motor.

    Attributes:
        current_limit: Largest current magnitude per motor (n_motors,) [A].
        torque_per_amp: Output-shaft torque per ampere, N*K_t (n_motors,) [Nm/A].
        angle_range: (min, max) output-shaft angle per motor (n_motors, 2) [rad].
        gear_ratio: Gearbox reduction N per motor (n_motors,) [-]; None: unknown.
        inertia: Inertia at the output shaft per motor, N^2 J_m (n_motors,) [kg m^2]; None:
            unknown.
        names: Motor names (n_motors,), e.g. ``("synergy",)``; empty: unnamed.
    """

    current_limit: np.ndarray
    torque_per_amp: np.ndarray
    angle_range: np.ndarray
    gear_ratio: np.ndarray | None = None
    inertia: np.ndarray | None = None
    names: tuple[str, ...] = ()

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


class ConfigurableController(HandController, Protocol):
    """A hand controller the engine hosts: live mode and parameter changes, motor references
    and the watchdog's safe state (its declaration: ``controllers/declaration.py``)."""

    mode: str

    def set_mode(self, name: str) -> None:
        """Switch mode live (bumpless); ParameterError on an undeclared mode."""
        ...

    def set_params(self, params: object = None, **changes: float) -> None:
        """Swap parameters by flat name (validated first: on error nothing changes)."""
        ...

    def set_reference(self, q_ref: float | None, motor: int = 0) -> None:
        """Override motor `motor`'s reference angle [rad] (None: back to the operator)."""
        ...

    def watchdog_enter(self, action: str, ramp: float) -> None:
        """Stale operator input: reach the safe state of `action` (``min_stiffness``,
        ``hold`` or ``open``) within `ramp` [s]."""
        ...

    def watchdog_leave(self) -> None:
        """Fresh operator input again: restore what :meth:`watchdog_enter` changed."""
        ...

    def watchdog_safe(self) -> dict[str, float] | None:
        """None until the safe state is reached, then the values that show it (JSON-ready,
        e.g. ``{"stiffness": 5.0}``) for the ``emg_safe`` event."""
        ...
