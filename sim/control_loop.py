"""The one closed-loop step: sensors -> control frame -> controller -> clip -> motors.

Every host of a hand controller runs exactly this per control tick — the session behind the
real-time engine and ``teleimpedance run`` (``server/session.py``) and the experiments
(``server/experiments/observer.py``, ``sim/experiments/identification.py``) — and then steps
the physics itself (``plant.step(plant.substeps)``), possibly with object disturbances in
between. Each motor's command is clipped to its own current limit; a non-finite command is
replaced by 0 A for that motor and reported as a fault (never applied).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controllers.interfaces import ControlFrame, HandController, Intent
from sim.adapters import control_frame
from sim.plant import Plant


@dataclass(frozen=True)
class StepResult:
    """What one closed-loop step read and applied.

    Attributes:
        frame: The controller's input.
        command: The controller's current set-points (n_motors,) [A], as returned.
        applied: The currents sent to the motors after clipping (n_motors,) [A].
        fault: Why a command was not applied (e.g. ``"non-finite current command"``), or None.
    """

    frame: ControlFrame
    command: np.ndarray
    applied: np.ndarray
    fault: str | None = None


def apply_currents(plant: Plant, currents: np.ndarray) -> tuple[np.ndarray, str | None]:
    """Send `currents` (n_motors,) [A], each clipped to its motor's limit; returns the applied
    currents and a fault (non-finite entries or a wrong count send 0 A)."""
    n = len(plant.motors)
    cmd = np.asarray(currents, dtype=float).ravel()
    fault = None
    if cmd.shape != (n,):
        fault = f"controller returned {cmd.size} currents for {n} motors"
        cmd = np.zeros(n)
    applied = np.empty(n)
    for m in range(n):
        amps = float(cmd[m])
        if not math.isfinite(amps):
            amps = 0.0
            fault = "non-finite current command"
        applied[m] = plant.set_motor_current(amps, m)
    return applied, fault


def control_step(
    plant: Plant,
    controller: HandController,
    emg: Mapping[str, float] | None = None,
    intent: Intent | None = None,
) -> StepResult:
    """Read the sensors, tick `controller` with the operator's `emg` activations (by channel,
    each [0, 1]) and `intent`, and apply its command (clipped). Does not step the physics."""
    frame = control_frame(plant, plant.read_sensors(), emg, intent)
    cmd = controller.tick(frame)
    applied, fault = apply_currents(plant, cmd.motor_current)
    return StepResult(frame, cmd.motor_current, applied, fault)
