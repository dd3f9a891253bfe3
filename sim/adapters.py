"""Adapters between the plant (`sim.plant.Plant`, `sim.sensors.SensorFrame`) and the pure hand
controllers (`controllers.interfaces`): the only place where both sides meet."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from controllers.interfaces import ActuatorCommand, ActuatorLimits, ControlFrame, Intent
from sim.plant import Plant
from sim.sensors import SensorFrame


def actuator_limits(plant: Plant) -> ActuatorLimits:
    """Current limit [A], output torque per ampere N K_t [Nm/A], travel [rad], gear ratio [-]
    and output-side inertia N^2 J_m [kg m^2] per motor, with the motor names."""
    return ActuatorLimits(
        current_limit=np.array([mo.current_limit for mo in plant.motors], dtype=float),
        torque_per_amp=np.array([mo.torque_per_amp for mo in plant.motors], dtype=float),
        angle_range=np.array([mo.spec.range for mo in plant.motors], dtype=float),
        gear_ratio=np.array([mo.spec.gear_ratio for mo in plant.motors], dtype=float),
        inertia=np.array([mo.spec.reflected_inertia for mo in plant.motors], dtype=float),
        names=tuple(mo.group.name for mo in plant.motors),
    )


def motor_inertia(plant: Plant, motor: int = 0) -> float:
    """Inertia J_n at the output shaft [kg m^2] (reflected rotor, N^2 J_m; 001 eq 6)."""
    return float(plant.motors[motor].spec.reflected_inertia)


def control_period(plant: Plant) -> float:
    """Control period of the plant [s]."""
    return float(plant.substeps * plant.dt)


def control_frame(
    plant: Plant,
    frame: SensorFrame,
    emg: Mapping[str, float] | None = None,
    intent: Intent | None = None,
) -> ControlFrame:
    """The controller's view of one sensor frame, with the operator's processed EMG and
    newest discrete intent."""
    return ControlFrame(
        t=frame.t,
        dt=control_period(plant),
        motor_angle=frame.motor_angle,
        motor_current=frame.motor_current,
        emg=dict(emg or {}),
        tip_force={f: r.force for f, r in frame.ft.items()},
        fsr=dict(frame.fsr),
        accel=frame.accel,
        accel_fingers=frame.accel_fingers,
        intent=intent,
    )


def apply_command(plant: Plant, command: ActuatorCommand) -> np.ndarray:
    """Send the motor currents [A] to the plant; returns the values applied after clipping."""
    return np.array(
        [plant.set_motor_current(float(i), m) for m, i in enumerate(command.motor_current)]
    )
