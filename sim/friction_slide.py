"""The Slide phase of 000 §III on the plant: drag a ThimbleSense fingertip over an object's
surface and estimate its friction (``controllers.friction_estimation``).

Set-up as in the texture experiment (``sim/experiments/texture.py``): the object is fixed to
the table (the measurement is of the fingertip-surface contact, not of the object sliding on
the table), the hand is pitched fingers-down with the motor unpowered so that only the middle
tip touches the object's top face, and the arm's ``slide`` segment presses with 5 N (its
normal-force loop on the F/T reading) and then drags at 5 cm/s towards the fingertips. The
estimator starts when the drag starts; its 600 ms window opens at the first sample with at
least 1 N of normal force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controllers.friction_estimation import (
    FrictionEstimate,
    FrictionEstimationParams,
    FrictionEstimator,
)
from controllers.rotations import rotation_from_axis_angle
from sim.errors import ConfigError
from sim.plant import Plant
from sim.scene import TABLE_TOP, SceneConfig
from sim.segments import R_PALM_DOWN
from sim.slip_adapter import tip_contacts, true_friction

#: The three blocks of 000 §IV that differ only in their surface (sim/objects.py).
SURFACE_BLOCKS: dict[str, str] = {
    "tape": "block_tape",
    "wood": "block_wood",
    "sandpaper": "block_sandpaper",
}
FINGER = "middle"  # the dragged ThimbleSense digit (the longest)
OBJECT_X = 0.78  # [m] object centre on the table


@dataclass(frozen=True)
class SlideConfig:
    """One slide.

    Attributes:
        speed: Drag speed [m/s] (001 §5.3 dragged at 5 cm/s).
        distance: Drag length [m] (the blocks' top is 5 cm long; 4 cm = 0.8 s at 5 cm/s,
            more than the 600 ms window).
        normal_force: Target fingertip normal force [N] (the slide segment's default).
        pitch_deg: Fingers-down pitch of the hand [deg] (as the texture experiment).
        press_time: Press phase before the drag [s] (the force loop takes up the finger's
            slack).
        seed: Plant noise seed.
        estimation: Window, gate and smoothing of the estimate.
    """

    speed: float = 0.05
    distance: float = 0.04
    normal_force: float = 5.0
    pitch_deg: float = 20.0
    press_time: float = 0.8
    seed: int = 0
    estimation: FrictionEstimationParams = field(
        default_factory=lambda: FrictionEstimationParams(fingers=(FINGER,))
    )


@dataclass(frozen=True)
class SlideResult:
    """Estimate against the model's truth, and the recorded drag (1 kHz).

    Attributes:
        object_name: Library object slid on.
        true_mu_t: The model's sliding friction coefficient [-].
        true_mu_r: The model's torsional friction coefficient [m].
        estimate: The estimator's result for the dragged finger.
        t: Time since the drag started [s] (n,).
        fn, ft, tau: Dragged tip ||F_n|| [N], ||F_t|| [N], torsion [Nm] (n,).
    """

    object_name: str
    true_mu_t: float
    true_mu_r: float
    estimate: FrictionEstimate
    t: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    tau: np.ndarray

    @property
    def error_mu_t(self) -> float:
        """Estimated minus true mu_T [-]."""
        return self.estimate.mu_t - self.true_mu_t


def slide_trial(object_name: str, cfg: SlideConfig | None = None) -> SlideResult:
    """Drag the middle fingertip over the top of `object_name` and estimate mu_T, mu_R."""
    cfg = cfg or SlideConfig()
    plant = Plant(
        SceneConfig(
            object_name=object_name,
            object_xy=(OBJECT_X, 0.0),
            object_fixed=True,
            seed=cfg.seed,
        )
    )
    m, d = plant.model, plant.data
    n = plant.substeps
    period = plant.config.control_period
    tip = m.geom(f"{FINGER}_tip_g").id
    radius = float(m.geom_size[tip][0])
    spec = plant.monitor.spec
    if spec is None:
        raise ConfigError("slide_trial: object_name must name a library object")
    top = TABLE_TOP + 2.0 * spec.rest_height  # the blocks rest on their centre's height

    def run(seconds: float) -> None:
        for _ in range(round(seconds / period)):
            plant.step(n)

    plant.set_motor_current(0.0)
    R = rotation_from_axis_angle(np.array([0.0, math.radians(cfg.pitch_deg), 0.0])) @ R_PALM_DOWN
    plant.move_to(np.array([0.62, 0.0, TABLE_TOP + 0.25]), R, 1.5)
    run(2.0)
    # tip 1 cm above the top face, at its -x end (drag runs +x), then down to touch
    x0 = OBJECT_X - cfg.distance / 2.0 - 0.003
    goal = np.array([x0, 0.0, top + radius + 0.01])
    plant.move_to(plant.target.p + (goal - d.geom_xpos[tip]), R, 1.0)
    run(1.3)
    gap = float(d.geom_xpos[tip][2]) - radius - top
    plant.start_segment("place", height=max(gap, 0.0), duration=0.5)
    run(0.7)
    plant.start_segment(
        "slide",
        speed=cfg.speed,
        distance=cfg.distance,
        normal_force=cfg.normal_force,
        press_time=cfg.press_time,
    )
    run(cfg.press_time)
    est = FrictionEstimator(cfg.estimation)
    est.start()
    rows: list[tuple[float, float, float, float]] = []
    t0 = plant.time
    for _ in range(round(cfg.distance / cfg.speed / period)):
        plant.step(n)
        contacts = tip_contacts(plant.read_sensors())
        est.update(contacts, period)
        c = contacts[FINGER]
        rows.append((plant.time - t0, c.fn, c.ft, c.tau))
    mu_t, mu_r = true_friction(plant)
    arr = np.array(rows)
    return SlideResult(
        object_name=object_name,
        true_mu_t=mu_t,
        true_mu_r=mu_r,
        estimate=est.estimate(FINGER),
        t=arr[:, 0],
        fn=arr[:, 1],
        ft=arr[:, 2],
        tau=arr[:, 3],
    )
