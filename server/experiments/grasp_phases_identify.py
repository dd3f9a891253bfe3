"""Identify the grasp-phases feed-forward tables f_p and f_f on the simulated KIT hand,
by the procedures of 004 §III-B.

* f_p (motor position -> PWM holding it): the free hand at home (palm down), one motor at a
  time, PWM ramped slowly from 0 to ``FP_MAX`` % over ``RAMP_S``; the table is the PWM at
  which the relative encoder first passes each position (the spring return's PWM; the slow
  ramp keeps back-EMF and inertia negligible).
* f_f (target pressure -> PWM): a flat fixed block (the scene's mocap ``blocker``) under the
  opened distal pad of the motor's finger (the middle finger for the mechanism's motor), PWM
  ramped 0 -> 100 % over ``RAMP_S``; the table is the PWM, minus f_p at the measured
  position, at which f_Bar first reaches each pressure. 004 identified f_f on the index
  finger only; we use the index's table for the thumb too (the thumb swings into opposition
  as it closes, so an open-thumb press is not the same test) and identify the mechanism's
  motor on its middle finger.

``python -m server.experiments.grasp_phases_identify`` prints both tables in the form of
``controllers/grasp_phases_params.py``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.kit_tactile import FINGERS, MOTOR_FINGERS
from sim.hands.kit import kit_spec
from sim.kit_motor import PwmDrive
from sim.kit_sensors import KitSensors
from sim.plant import Plant
from sim.scene import SceneConfig

RAMP_S, FP_MAX = 8.0, 60.0
#: Breakpoints of the tables: positions as fractions of each motor's travel, pressures [mbar].
FP_FRACTIONS = np.linspace(0.0, 1.0, 9)
FF_PRESSURES = np.array([0.0, 50.0, 150.0, 300.0, 600.0, 1000.0, 1500.0, 2000.0, 3000.0])

Table = tuple[tuple[float, ...], tuple[float, ...]]


def _ramp(plant: Plant, motor: int, top: float, sensors: KitSensors | None = None):
    """Ramp `motor`'s PWM 0 -> `top` % over RAMP_S; (pwm, position, f_Bar) per tick."""
    drive = PwmDrive(plant)
    n = int(RAMP_S / (plant.dt * plant.substeps))
    out = np.zeros((n, 3))
    duty = np.zeros(len(plant.motors))
    for k in range(n):
        duty[motor] = top * k / (n - 1)
        frame = plant.read_sensors()
        fbar = 0.0
        if sensors is not None:
            tac = sensors.read(frame.accel)
            fbar = float(tac.barometer[list(MOTOR_FINGERS[motor])].max())
        for m, amps in enumerate(drive.currents(duty / 100.0)):
            plant.set_motor_current(float(amps), m)
        plant.step(plant.substeps)
        w = float(plant.data.qvel[plant.motors[motor].dof])
        back_emf = 100.0 * drive.k_e_out * w / drive.voltage  # [%]
        out[k] = (duty[motor] - back_emf, frame.motor_angle[motor], fbar)
    return out


def identify_fp(seed: int = 0) -> tuple[Table, ...]:
    plant = Plant(SceneConfig(object_name=None, hand=kit_spec(), seed=seed))
    tables = []
    for m, mo in enumerate(plant.motors):
        plant.reset()
        rec = _ramp(plant, m, FP_MAX)
        q = np.maximum.accumulate(rec[:, 1])
        reach = q[-1]
        x = FP_FRACTIONS * reach
        y = np.interp(x, q + np.arange(len(q)) * 1e-9, rec[:, 0])
        x = np.append(x, mo.spec.range[1])
        y = np.append(y, FP_MAX)
        y = np.maximum(np.maximum.accumulate(y), 0.0)
        tables.append(
            (tuple(float(v) for v in np.round(x, 3)), tuple(float(v) for v in np.round(y, 2)))
        )
    return tuple(tables)


def identify_ff(fp: tuple[Table, ...], seed: int = 0) -> tuple[Table, ...]:
    spec = kit_spec()
    tables = []
    for m in (1, 2):
        finger = FINGERS[MOTOR_FINGERS[m][0]]
        plant = Plant(SceneConfig(object_name=None, hand=spec, seed=seed, blocker=(0, 0, -1)))
        plant.reset()
        d, mdl = plant.model, plant.data
        site = d.site(f"{finger}_pad").id
        mujoco.mj_forward(d, mdl)
        R = mdl.site_xmat[site].reshape(3, 3)
        r = spec.fingers[FINGERS.index(finger)].phalanges[-1].radius
        mdl.mocap_pos[0] = mdl.site_xpos[site] + R @ np.array([0.0, 0.0, r * 0.4 + 0.0085])
        sensors = KitSensors(plant, seed)
        rec = _ramp(plant, m, 100.0, sensors)
        f = np.maximum.accumulate(rec[:, 2])
        pwm = rec[:, 0] - np.interp(rec[:, 1], fp[m][0], fp[m][1])
        top = min(f[-1], FF_PRESSURES[-1])
        x = FF_PRESSURES[FF_PRESSURES < top]
        y = np.interp(x, f + np.arange(len(f)) * 1e-9, pwm)
        y[0] = 0.0
        x = np.append(x, top)
        y = np.append(y, pwm[-1])
        y = np.maximum(np.maximum.accumulate(y), 0.0)
        tables.append(
            (tuple(float(v) for v in np.round(x, 1)), tuple(float(v) for v in np.round(y, 2)))
        )
    return (tables[0], tables[0], tables[1])


if __name__ == "__main__":
    fp = identify_fp()
    print("F_P_DEFAULT =", fp)
    print("F_F_DEFAULT =", identify_ff(fp))
