"""What a hand module registers: its spec, motor constants, disturbance model, grasps.

One module per hand under ``sim/hands/`` defines ``HAND = HandEntry(...)``; the registry
(``sim/hands/__init__.py``) maps names to those modules. The engine, the CLI and the console
read a hand only through its entry.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.errors import ConfigError
from sim.hand_extensions import DriveFactory, SensorsFactory
from sim.hand_spec import HandSpec
from sim.objects import Grasp, object_names

if TYPE_CHECKING:  # the plant imports the hand registry at run time
    from sim.plant import Plant


@dataclass(frozen=True)
class MotorConstants:
    """One motor's constants, as the hand's datasheet or paper gives them.

    Attributes:
        name: Actuation group (motor) name.
        gear_ratio: Gearbox reduction N [-].
        torque_constant: K_t [Nm/A] (motor side).
        current_limit: Driver current saturation [A].
        inertia: Inertia at the output shaft, N^2 J_m [kg m^2].
        angle_range: Output-shaft travel (min, max) [rad].
        holding_torque: Output torque at the current limit, N K_t I_max [Nm].
        close_delay: The hand's closing order: this motor closes this long after the others
            are told to [s] (``ActuationGroupSpec.close_delay``; 0: with them).
    """

    name: str
    gear_ratio: float
    torque_constant: float
    current_limit: float
    inertia: float
    angle_range: tuple[float, float]
    holding_torque: float
    close_delay: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "gear_ratio": self.gear_ratio,
            "torque_constant": self.torque_constant,
            "current_limit": self.current_limit,
            "inertia": self.inertia,
            "angle_range": list(self.angle_range),
            "holding_torque": self.holding_torque,
            "close_delay": self.close_delay,
        }


@dataclass(frozen=True)
class HandEntry:
    """A registered hand.

    Attributes:
        name: Registry name (``--hand NAME``).
        description: One line: what hand, which paper.
        build_spec: Returns the validated :class:`HandSpec`.
        default_controller: Controller registry name the session hosts by default.
        disturbance_model: JSON file of the hand's identified disturbance model (001 eq 9),
            or None when the hand has none.
        grasps: Per-object grasp poses overriding the object's own (``sim.objects.Grasp``);
            objects not listed use theirs.
        grasp_grips: Per-object recommended grip of the console's one-click pick, in the
            units of its "Pick grip" control (FDS activation [0-1] for EMG hands;
            ``info.hand.grasp_grips``); objects not listed use the console's default.
        sensors: Factory of the hand's own sensors (``sim.hand_extensions.HandSensors``),
            called with the built plant; they reach every controller as ``ControlFrame.extra``.
            None: the platform's sensors only.
        drive: Factory of the hand's motor driver (``sim.hand_extensions.MotorDrive``, e.g. a
            PWM H-bridge), called with the built plant; a controller's ``ActuatorCommand.duty``
            goes through it. None: current-driven motors.
        controller_params: Per controller registry name, parameter values (flat names of its
            declaration) that this hand's geometry sets, applied when the session builds that
            controller on this hand (e.g. 003's fingertip travel per motor radian); checked
            against the declaration's ranges then, like a user's change.
    """

    name: str
    description: str
    build_spec: Callable[[], HandSpec]
    default_controller: str
    disturbance_model: Path | None = None
    grasps: Mapping[str, Grasp] = field(default_factory=dict)
    grasp_grips: Mapping[str, float] = field(default_factory=dict)
    sensors: SensorsFactory | None = None
    drive: DriveFactory | None = None
    controller_params: Mapping[str, Mapping[str, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.grasps) - set(object_names()))
        if unknown:
            raise ConfigError(f"hand {self.name}: grasps for unknown objects {unknown}")
        unknown = sorted(set(self.grasp_grips) - set(object_names()))
        if unknown:
            raise ConfigError(f"hand {self.name}: grasp_grips for unknown objects {unknown}")
        for obj, g in self.grasp_grips.items():
            if not (isinstance(g, int | float) and math.isfinite(g) and 0.0 < g <= 1.0):
                raise ConfigError(
                    f"hand {self.name}: grasp_grips[{obj!r}] must be in (0, 1], got {g}"
                )

    @cached_property
    def spec(self) -> HandSpec:
        """The hand's spec (built once)."""
        spec = self.build_spec()
        spec.validate()
        return spec

    @property
    def provides(self) -> tuple[str, ...]:
        """The ``ControlFrame`` sensors this hand fills (names of
        ``controllers.declaration.SENSORS``): motor angle and current always; fingertip F/T
        (``tip_force``, ``tip_contact``), FSRs and accelerometers where the spec carries
        them; ``extra`` with a hand sensors factory."""
        s = self.spec.sensors
        have = ["motor_angle", "motor_current"]
        have += ["tip_force", "tip_contact"] if s.ft else []
        have += ["fsr"] if s.fsr else []
        have += ["accel"] if s.accelerometer else []
        have += ["extra"] if self.sensors is not None else []
        return tuple(have)

    @property
    def motor_names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.spec.actuation)

    @property
    def motors(self) -> tuple[MotorConstants, ...]:
        """Constants of each motor, in actuation order."""
        return tuple(
            MotorConstants(
                name=g.name,
                gear_ratio=g.motor.gear_ratio,
                torque_constant=g.motor.torque_constant,
                current_limit=g.motor.current_limit,
                inertia=g.motor.reflected_inertia,
                angle_range=g.motor.range,
                holding_torque=g.motor.holding_torque,
                close_delay=g.close_delay,
            )
            for g in self.spec.actuation
        )

    def as_dict(self, plant: Plant | None = None) -> dict[str, Any]:
        """JSON-ready description (the ``hand`` block of ``info``).

        With the `plant` built for this hand, also how its motors are driven and its own
        sensors: ``drive`` (``"current"`` | ``"pwm"``, ``Plant.drive_kind``), ``extra``
        (``ControlFrame.extra`` channel names, as the hand's sensors declare them) and
        ``extra_units`` ({channel: unit}); both empty for a hand with no sensors of its own.
        """
        s = self.spec
        io: dict[str, Any] = {}
        if plant is not None:
            units = dict(plant.hand_sensors.channels) if plant.hand_sensors is not None else {}
            io = {"drive": plant.drive_kind, "extra": list(units), "extra_units": units}
        return {
            "name": self.name,
            "description": self.description,
            "default_controller": self.default_controller,
            "fingers": list(s.finger_names),
            "joints": [j.name for j in s.joints],
            "motors": [m.as_dict() for m in self.motors],
            "sensors": {
                "ft": list(s.sensors.ft),
                "fsr": list(s.sensors.fsr),
                "accelerometer": list(s.sensors.accelerometer),
            },
            "mass": round(s.mass, 4),
            "disturbance_model": self.disturbance_model and self.disturbance_model.name,
            "grasp_grips": dict(self.grasp_grips),
            **io,
        }
