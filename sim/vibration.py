"""The fingertip accelerometers and the texture vibration they pick up.

Per physics step :meth:`Accelerometers.sample` stores MuJoCo's accelerometer reading of every
accelerometer finger plus the texture vibration of its tip contact (``sim.texture``); once
per control period :meth:`Accelerometers.scan` finds each finger's most loaded textured
contact (slip speed, normal force, surface) and synthesises the period's vibration block.
:meth:`Accelerometers.samples` returns the last control period's samples with ADXL327-like
noise and saturation (the ``SensorFrame.accel`` block).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.objects import Surface
from sim.sensors import sensor_adr
from sim.texture import TextureVibration

#: Accelerometer noise, ADXL327 (250 ug/sqrt(Hz) over ~1 kHz) [m/s^2 RMS].
ACCEL_NOISE = 0.08


class Accelerometers:
    """The accelerometers of `fingers` (one per fingertip, site ``<finger>_imu``).

    Args:
        model: The scene's model (sensors ``<finger>_acc``).
        data: The plant's data.
        fingers: Accelerometer fingers, in frame order.
        tip_geom: Tip geom id of every finger (the shells whose contacts vibrate).
        surfaces: Texture of every geom (None: untextured), ``ObjectMonitor.surface_table``.
        substeps: Physics steps per control period.
        dt: Physics time step [s].
        rng: The plant's noise generator (shared: one stream for every sensor).
        accel_range: Saturation of the accelerometers [m/s^2] (+-).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        fingers: tuple[str, ...],
        tip_geom: dict[str, int],
        surfaces: list[Surface | None],
        substeps: int,
        dt: float,
        rng: np.random.Generator,
        accel_range: float,
    ) -> None:
        self.data = data
        self.fingers = fingers
        self.substeps = substeps
        self.accel_range = accel_range
        adr = np.array([sensor_adr(model, f"{f}_acc") for f in fingers])
        # geom -> index of accelerometer finger whose tip shell it is (-1 otherwise)
        self._finger_of_geom = [-1] * model.ngeom
        for i, f in enumerate(fingers):
            self._finger_of_geom[tip_geom[f]] = i
        self._textured_geom = [t is not None for t in surfaces]
        self._geom_texture = np.array(
            [
                (t.wavelength, t.roughness, t.irregularity) if t else (1.0, 0.0, 0.0)
                for t in surfaces
            ]
        )
        self.texture = TextureVibration(len(fingers), dt, rng)
        self._idx = adr[:, None] + np.arange(3)  # (n_acc, 3) into sensordata
        self._raw = np.zeros((substeps, len(fingers), 3))
        # row order oldest-first after k samples of the current period
        self._order = [np.roll(np.arange(substeps), -k) for k in range(substeps)]
        # texture contact state per accelerometer finger: speed, force, wavelength,
        # roughness, irregularity (see scan)
        self._tex = np.zeros((5, len(fingers)))
        self._tex[2][:] = 1.0
        self._tex_active = False
        self._i = 0
        self._block = np.zeros((len(fingers), substeps))

    @property
    def size(self) -> int:
        """Number of values in one control period's block (n_acc * substeps * 3)."""
        return int(self._raw.size)

    def reset(self) -> None:
        """No samples, no texture contact."""
        self._i = 0
        self._raw[:] = 0.0
        self.texture.reset()
        self._tex[1][:] = 0.0
        self._tex_active = False
        self._block = np.zeros((len(self.fingers), self.substeps))

    def sample(self, step: int) -> None:
        """Store physics step `step`'s raw accelerometer sample plus texture vibration
        (noise and saturation are applied when the frame is read)."""
        row = self._raw[self._i % self.substeps]
        row[:] = self.data.sensordata[self._idx]
        if self._tex_active:  # texture vibration (n_acc,) [m/s^2] of this step
            vib = self._block[:, step % self.substeps]
            row[:, 0] += vib
            row[:, 2] += 0.3 * vib
        self._i += 1

    def scan(self) -> None:
        """Slip speed, normal force and surface of each accelerometer finger's tip contact
        (the most loaded textured one), refreshed once per control period: the texture
        frequency (~100 Hz) changes slowly against it, while the vibration itself is
        synthesised for every physics step (:meth:`sample`). Forces and slip velocities
        come from the solver's contact rows (elliptic cones: normal, then the two tangential
        directions), without per-contact calls."""
        d = self.data
        tex = self._tex
        tex[1] = 0.0  # normal force: 0 = not touching a texture
        self._tex_active = False
        n = d.ncon
        if not n:
            return
        # Plain Python over the contact list (see ObjectMonitor.update): the most loaded
        # textured contact of each accelerometer finger; a later contact wins a tie.
        pairs = d.contact.geom[:n].tolist()
        adrs = d.contact.efc_address[:n].tolist()
        acc, textured = self._finger_of_geom, self._textured_geom
        efc = d.efc_force
        best: dict[int, tuple[float, int, int]] = {}  # finger -> (force, efc row, surface geom)
        for j in range(n):
            g1, g2 = pairs[j]
            i = acc[g1]
            if i >= 0:
                other = g2
            else:
                i = acc[g2]
                if i < 0:
                    continue
                other = g1
            a = adrs[j]
            if a < 0 or not textured[other]:
                continue
            fn = abs(float(efc[a]))
            cur = best.get(i)
            if cur is None or fn >= cur[0]:
                best[i] = (fn, a, other)
        if not best:
            return
        vel = d.efc_vel
        for i, (fn, a, other) in best.items():
            tex[0, i] = math.hypot(vel[a + 1], vel[a + 2])
            tex[1, i] = fn
            tex[2:, i] = self._geom_texture[other]
        self._tex_active = bool(np.any(tex[1] > 0.0))
        if self._tex_active:
            self._block = self.texture.block(self.substeps, *tex)

    def samples(self, noise: np.ndarray) -> np.ndarray:
        """Samples of the last control period (n_acc, substeps, 3) [m/s^2], oldest first,
        with ADXL327-like noise (`noise`: :attr:`size` standard normal draws, one per value)
        and saturation at +-`accel_range`."""
        k = self._i % self.substeps
        raw = self._raw[self._order[k]].transpose(1, 0, 2)
        out = raw + ACCEL_NOISE * noise.reshape(raw.shape)
        lim = self.accel_range
        np.minimum(out, lim, out=out)
        return np.maximum(out, -lim, out=out)
