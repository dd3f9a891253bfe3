"""Surface texture model: the vibration a sliding fingertip's accelerometer picks up.

Texture-induced vibration has micrometre amplitude, so it enters the *sensor* signal, not
the contact dynamics. Per finger, while its tip slides on a textured geom:

    f(t)   = v_slip / (lambda (1 + irregularity * xi(t)))        [Hz]
    a(t)   = sqrt(2) * roughness * sqrt(F_n / 5 N) * sqrt(v_slip / 0.05 m/s) * g(v) * sin(phi)
    phi'   = 2 pi f(t)

with xi a unit-variance low-pass (50 Hz) noise and g(v) a smooth gate that is 0 below
2 mm/s (stiction: no vibration without sliding) and 1 above 10 mm/s. At the reference
condition (5 cm/s, 5 N) the RMS is `Surface.roughness` and the frequency speed/wavelength:
sandpaper no. 40 (0.43 mm grains) gives ~116 Hz, matching 001 §5.3's 120 Hz.
"""

from __future__ import annotations

import numpy as np

F_REF = 5.0  # [N]
V_REF = 0.05  # [m/s]
V_GATE = (0.002, 0.010)  # [m/s]
JITTER_CUTOFF = 50.0  # [Hz]


class TextureVibration:
    """Phase oscillators, one per sensed finger; advanced a block of physics steps at a time
    with the contact state held (:meth:`block`)."""

    def __init__(self, n_fingers: int, dt: float, rng: np.random.Generator):
        self.dt = dt
        self.rng = rng
        self.phase = np.zeros(n_fingers)
        self.jitter = np.zeros(n_fingers)
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * JITTER_CUTOFF * dt)
        self._jit_gain = np.sqrt((2.0 - self._alpha) / self._alpha)  # unit variance after LP

    def reset(self) -> None:
        self.phase[:] = 0.0
        self.jitter[:] = 0.0

    def block(
        self,
        n: int,
        slip_speed: np.ndarray,
        normal_force: np.ndarray,
        wavelength: np.ndarray,
        roughness: np.ndarray,
        irregularity: np.ndarray,
    ) -> np.ndarray:
        """Vibration (n_fingers, n) [m/s^2] of the next `n` physics steps with the contact
        state held; the jitter is drawn once per block (its 50 Hz band is far below a 1 kHz
        block rate).

        Args:
            n: Number of physics steps.
            slip_speed: Tangential sliding speed of each tip on its surface (n_fingers,) [m/s].
            normal_force: Normal contact force of each tip (n_fingers,) [N]; 0 when not touching.
            wavelength, roughness, irregularity: The touched surface's texture (n_fingers,)
                (see `sim.objects.Surface`); wavelength must be > 0.
        """
        w = self.rng.standard_normal(self.phase.shape) * self._jit_gain
        a = 1.0 - (1.0 - self._alpha) ** n
        self.jitter += a * (w - self.jitter)
        lo, hi = V_GATE
        u = np.minimum(np.maximum((slip_speed - lo) / (hi - lo), 0.0), 1.0)
        # np.minimum/np.maximum: np.clip's values without its ~4 us wrapper
        lam = wavelength * np.minimum(np.maximum(1.0 + irregularity * self.jitter, 0.3), 3.0)
        freq = np.minimum(slip_speed / lam, 1000.0)
        if not u.any():
            # every tip below the stiction gate (a static grasp): silence; the oscillators
            # advance exactly as below
            step = 2.0 * np.pi * (freq * self.dt) * float(n)
            self.phase = np.mod(self.phase + step, 2.0 * np.pi)
            return np.zeros((self.phase.size, n))
        k = np.arange(1.0, n + 1.0)
        phases = self.phase[:, None] + 2.0 * np.pi * (freq * self.dt)[:, None] * k
        self.phase = np.mod(phases[:, -1], 2.0 * np.pi)
        gate = u * u * (3.0 - 2.0 * u)
        amp = (
            np.sqrt(2.0)
            * roughness
            * np.sqrt(np.maximum(normal_force, 0.0) / F_REF)
            * np.sqrt(np.maximum(slip_speed, 0.0) / V_REF)
            * gate
        )
        return amp[:, None] * np.sin(phases)
