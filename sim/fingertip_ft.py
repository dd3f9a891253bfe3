"""The fingertip force/torque sensors: the wrench the object applies to each tip shell.

MuJoCo's force/torque sensors at site ``<finger>_ft`` give the wrench the tip shell exerts on
the phalanx (the child on the parent side), its own weight included. :meth:`FingertipFT.read`
turns that into the reading of a real F/T sensor under the shell: the external wrench, with
the shell's weight subtracted so an untouched fingertip reads ~0, and the shell's capsule (in
the sensor frame) for the contact-point estimate of 000 eq. 4.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.sensors import FTReading, sensor_adr


def _skew(a: np.ndarray) -> np.ndarray:
    """Matrix (3, 3) of the cross product with `a`: ``_skew(a) @ b == a x b``."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class FingertipFT:
    """The F/T sensors of `fingers` (sensors ``<finger>_force``/``_torque``).

    Args:
        model: The scene's model.
        data: The plant's data.
        fingers: F/T fingers (``FingerSensors.ft``).
        tip_geom: Tip shell geom id of every finger.
        tip_site: F/T site id of every finger.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        fingers: tuple[str, ...],
        tip_geom: dict[str, int],
        tip_site: dict[str, int],
    ) -> None:
        self.model = model
        self.data = data
        self.fingers = tuple(fingers)
        self._tip_geom = tip_geom
        self._tip_site = tip_site
        adr = {
            f: (sensor_adr(self.model, f"{f}_force"), sensor_adr(self.model, f"{f}_torque"))
            for f in self.fingers
        }
        self._force_adr = {f: a for f, (a, _) in adr.items()}
        # per F/T finger: (force slice, torque slice, site, shell mass, skew(shell COM),
        # capsule (a, b, radius)), all in the sensor frame
        self._fast = {}
        for f, (fa, ta) in adr.items():
            mass, com, a, b, radius = self.geometry(f)
            self._fast[f] = (
                slice(fa, fa + 3),
                slice(ta, ta + 3),
                tip_site[f],
                mass,
                _skew(com),
                (a, b, radius),
            )

    def geometry(self, finger: str) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float]:
        """(shell mass [kg], its COM, capsule ends a, b [m], radius [m]) in the sensor frame."""
        m = self.model
        site = self._tip_site[finger]
        body = m.site_bodyid[site]
        geom = self._tip_geom[finger]
        half = float(m.geom_size[geom][1])
        gpos = m.geom_pos[geom] - m.site_pos[site]
        a, b = gpos - np.array([half, 0, 0]), gpos + np.array([half, 0, 0])
        com = m.body_ipos[body] - m.site_pos[site]
        return float(m.body_mass[body]), com, a, b, float(m.geom_size[geom][0])

    def read(self, finger: str) -> FTReading:
        """F/T of `finger`'s tip shell, expressed as the wrench the object applies (sensor
        frame)."""
        d = self.data
        f_sl, t_sl, site, mass, com_x, capsule = self._fast[finger]
        # MuJoCo's force/torque sensors give the wrench the child exerts... on the parent side;
        # subtract the shell's own weight (R^T g, in the sensor frame) so an untouched
        # fingertip reads ~0.
        w = mass * (self.model.opt.gravity @ d.site_xmat[site].reshape(3, 3))
        sd = d.sensordata
        f_ext = -(sd[f_sl] + w)
        t_ext = -(sd[t_sl] + com_x @ w)
        return FTReading(f_ext, t_ext, capsule)

    def max_vertical_force(self) -> float:
        """Largest vertical force [N] among the fingertip F/T sensors (raw, shell included):
        the normal force on the horizontal surfaces that ``slide`` drags along."""
        d = self.data
        best = 0.0
        for finger, adr in self._force_adr.items():
            R = d.site_xmat[self._tip_site[finger]].reshape(3, 3)
            best = max(best, abs(float(R[2] @ d.sensordata[adr : adr + 3])))
        return best
