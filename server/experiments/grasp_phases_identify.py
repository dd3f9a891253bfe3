"""Identify the grasp-phases feed-forward tables f_p and f_f on the simulated KIT hand,
by the procedures of 004 §III-B.

* f_p (motor position -> PWM holding it): the free hand at home (palm down), one motor at a
  time, PWM ramped slowly from 0 to ``FP_MAX`` % over ``RAMP_S``; the table is the PWM at
  which the relative encoder first passes each position (the spring return's PWM; the slow
  ramp keeps back-EMF and inertia negligible), up to the free hand's closed end (every joint
  at its stop) and flat beyond it: past that end the ramp only stretches the tendon against
  the stops (the PWM there rose from 20 % to 60 % within 0.6 rad), which is no spring to
  compensate; with it in the table a finger that lost its contact in the load phase closed
  into a fist at ~75 % PWM (f_p(closed) + c_cl), the main share of the effort we measured.
* f_f (target pressure -> PWM): a flat fixed block (the scene's mocap ``blocker``) under the
  opened distal pad of the motor's finger (the middle finger for the mechanism's motor), PWM
  ramped 0 -> 100 % over ``RAMP_S``; the table is the PWM, minus f_p at the measured
  position, at which f_Bar first reaches each pressure. 004 identified f_f on the index
  finger only; we use the index's table for the thumb too (identified when the thumb swung
  into opposition as it closed, so an open-thumb press was not the same test) and identify
  the mechanism's motor on its middle finger.

Both run on the plant the engine builds for ``kit_soft``: its own finger sensors
(``HandEntry.sensors``, read through ``sim.adapters.control_frame`` into
``ControlFrame.extra`` as the controller reads them) and its PWM drive (``HandEntry.drive``,
through ``sim.control_loop.apply_duties``).

``python -m server.experiments.grasp_phases_identify`` prints both tables in the form of
``controllers/grasp_phases_params.py``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.kit_tactile import FINGERS, MOTOR_FINGERS, TactileFrame
from sim.adapters import control_frame
from sim.control_loop import apply_duties
from sim.hands import get_hand
from sim.kit_motor import PwmDrive
from sim.plant import Plant
from sim.scene import SceneConfig

RAMP_S, FP_MAX = 8.0, 80.0
#: Breakpoints of the tables: positions as fractions of each motor's travel, pressures [mbar].
FP_FRACTIONS = np.linspace(0.0, 1.0, 9)
FF_PRESSURES = np.array([0.0, 50.0, 150.0, 300.0, 600.0, 1000.0, 1500.0, 2000.0, 3000.0])

Table = tuple[tuple[float, ...], tuple[float, ...]]


def _plant(seed: int, blocker: tuple[float, float, float] | None = None) -> Plant:
    """The KIT hand's plant, with the hand's own sensors and PWM drive (``HandEntry``)."""
    spec = get_hand("kit_soft").spec
    return Plant(SceneConfig(object_name=None, hand=spec, seed=seed, blocker=blocker))


def _ramp(plant: Plant, motor: int, top: float) -> np.ndarray:
    """Ramp `motor`'s PWM 0 -> `top` % over RAMP_S through the plant's drive, reading the
    hand's own sensors as the controller does (``ControlFrame.extra``); (pwm minus the
    back-EMF share [%], position [rad], f_Bar [mbar]) per control tick, shape (n, 3)."""
    drive = plant.drive
    if not isinstance(drive, PwmDrive):
        raise TypeError(f"hand {plant.hand.name} has no PWM drive")
    n = int(RAMP_S / (plant.dt * plant.substeps))
    out = np.zeros((n, 3))
    duty = np.zeros(len(plant.motors))
    for k in range(n):
        duty[motor] = top * k / (n - 1)
        frame = control_frame(plant, plant.read_sensors())
        tac = TactileFrame.from_extra(frame.extra)
        fbar = float(tac.barometer[list(MOTOR_FINGERS[motor])].max())
        apply_duties(plant, duty / 100.0)
        plant.step(plant.substeps)
        w = float(plant.data.qvel[plant.motors[motor].dof])
        back_emf = 100.0 * drive.k_e_out * w / drive.voltage  # [%]
        out[k] = (duty[motor] - back_emf, frame.motor_angle[motor], fbar)
    return out


def free_travel(motor: int) -> float:
    """The motor angle [rad] at which the free hand is closed: every joint of the motor's
    tendon at its upper limit, sum(c_j q_j,max) / r (beyond it the motor only stretches the
    tendon against the joint stops)."""
    spec = get_hand("kit_soft").spec
    group = spec.actuation[motor]
    hi = {j.name: j.range[1] for j in spec.joints}
    return sum(c * hi[name] for name, c in group.coefficients.items()) / group.spool_radius


def identify_fp(seed: int = 0) -> tuple[Table, ...]:
    """f_p per motor: the ramp's PWM at each fraction of the free travel; flat from the free
    closed end (:func:`free_travel`) to the end of the motor's range."""
    plant = _plant(seed)
    tables = []
    for m, mo in enumerate(plant.motors):
        plant.reset()
        rec = _ramp(plant, m, FP_MAX)
        q = np.maximum.accumulate(rec[:, 1])
        reach = min(q[-1], free_travel(m))
        x = FP_FRACTIONS * reach
        y = np.interp(x, q + np.arange(len(q)) * 1e-9, rec[:, 0])
        x = np.append(x, mo.spec.range[1])
        y = np.append(y, y[-1])
        y = np.maximum(np.maximum.accumulate(y), 0.0)
        tables.append(
            (tuple(float(v) for v in np.round(x, 3)), tuple(float(v) for v in np.round(y, 2)))
        )
    return tuple(tables)


def identify_ff(fp: tuple[Table, ...], seed: int = 0) -> tuple[Table, ...]:
    spec = get_hand("kit_soft").spec
    tables = []
    for m in (1, 2):
        finger = FINGERS[MOTOR_FINGERS[m][0]]
        plant = _plant(seed, blocker=(0.0, 0.0, -1.0))
        plant.reset()
        d, mdl = plant.model, plant.data
        site = d.site(f"{finger}_pad").id
        mujoco.mj_forward(d, mdl)
        R = mdl.site_xmat[site].reshape(3, 3)
        r = spec.fingers[FINGERS.index(finger)].phalanges[-1].radius
        mdl.mocap_pos[0] = mdl.site_xpos[site] + R @ np.array([0.0, 0.0, r * 0.4 + 0.0085])
        rec = _ramp(plant, m, 100.0)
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
