"""Impedance control of the hand motor (001 §6, Fig. 6): outer impedance loop with a
time-varying stiffness on the motor position, inner current loop, feed-forward disturbance
current, saturation.

Law at the output shaft (units convention of ``docs/model.md``)::

    k   = N 1e-3 K                          [Nm/rad]  (K in the paper's "Nm/rad", [5, 50])
    d   = max(2 zeta sqrt(k J_n) - D_hat, 0) [Nm s/rad]
    tau = k (q_ref - q) - d qd_hat + tau_ff(q, qd_ref)
    I   = clip(tau / (N K_t), -I_max, I_max)

The damping is derived from the stiffness and the motor inertia (``D = 2 zeta sqrt(K J)``)
so that every K gets the same damping ratio; the viscous friction the disturbance model
predicts (D_hat, the smaller of D_1 and D_2) already damps the motor and is subtracted. The
feed-forward uses the *reference* velocity (direction and viscous term) so that it never
feeds measurement noise back. ``qd_hat`` is a first-order filtered difference of the encoder.

The inner high-bandwidth current regulator of Fig. 6 is the motor driver: this module outputs
its current reference I [A]; the plant models the regulator as a 200 Hz first-order lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.errors import check_range

#: Default gear ratio N of the SoftHand (001 §2).
GEAR_RATIO = 84.0


def output_stiffness(k_paper: float, gear_ratio: float = GEAR_RATIO) -> float:
    """Output-shaft stiffness [Nm/rad] for the paper's K ("Nm/rad" read as motor-side mNm per
    rad of encoder angle, docs/model.md): ``N * 1e-3 * K``; K = 5..50 -> 0.42..4.2 Nm/rad."""
    return gear_ratio * 1e-3 * k_paper


@dataclass(frozen=True)
class ImpedanceParams:
    """Gains of the hand impedance loop.

    Attributes:
        inertia: J_n at the output shaft in [kg m^2] (docs/model.md: N^2 J_m = 7.1e-4).
        damping_ratio: Closed-loop damping ratio zeta [-] (our choice 0.7).
        gear_ratio: N [-] of the stiffness conversion (001 §2: 84).
        velocity_cutoff: Cut-off of the velocity estimate in [Hz] (our choice).
        feedforward: Add the disturbance-model current I_dist (001 Fig. 6).
    """

    inertia: float = 84.0**2 * 1.0e-7
    damping_ratio: float = 0.7
    gear_ratio: float = GEAR_RATIO
    velocity_cutoff: float = 50.0
    feedforward: bool = True

    def validate(self) -> None:
        for name, lo, hi in (
            ("inertia", 1e-9, 1.0),
            ("damping_ratio", 0.0, 3.0),
            ("gear_ratio", 1.0, 1000.0),
            ("velocity_cutoff", 1.0, 1000.0),
        ):
            check_range(name, getattr(self, name), lo, hi)


class VelocityEstimator:
    """First-order low-pass filtered backward difference of an angle [rad] -> [rad/s]."""

    def __init__(self, cutoff_hz: float, dt: float) -> None:
        self.dt = dt
        self.a = math.exp(-2.0 * math.pi * cutoff_hz * dt)
        self.q_prev = 0.0
        self.qd = 0.0

    def reset(self, q: float, qd: float = 0.0) -> None:
        self.q_prev = q
        self.qd = qd

    def update(self, q: float) -> float:
        raw = (q - self.q_prev) / self.dt
        self.q_prev = q
        self.qd = self.a * self.qd + (1.0 - self.a) * raw
        return self.qd


class ImpedanceLoop:
    """Outer impedance + current saturation for one motor.

    Args:
        params: Gains (validated).
        current_limit: Largest current magnitude [A].
        torque_per_amp: N K_t [Nm/A] at the output shaft.
        dt: Control period [s].
        viscous_model: D_hat [Nm s/rad] the disturbance model already accounts for.
    """

    def __init__(
        self,
        params: ImpedanceParams,
        current_limit: float,
        torque_per_amp: float,
        dt: float,
        viscous_model: float = 0.0,
    ) -> None:
        params.validate()
        for name, v, lo, hi in (
            ("current_limit", current_limit, 1e-6, 1e3),
            ("torque_per_amp", torque_per_amp, 1e-6, 1e3),
            ("dt", dt, 1e-5, 0.1),
            ("viscous_model", viscous_model, 0.0, 10.0),
        ):
            check_range(name, v, lo, hi)
        self.params = params
        self.i_max = float(current_limit)
        self.kt = float(torque_per_amp)
        self.dt = float(dt)
        self.viscous_model = float(viscous_model)
        self.velocity = VelocityEstimator(params.velocity_cutoff, dt)
        self.k = 0.0
        self.d = 0.0
        self.tau = 0.0
        self.saturated = False

    def gains(self, k_paper: float) -> tuple[float, float]:
        """(k [Nm/rad], d [Nm s/rad]) at the output shaft for the paper's K."""
        p = self.params
        k = output_stiffness(k_paper, p.gear_ratio)
        d = 2.0 * p.damping_ratio * math.sqrt(k * p.inertia) - self.viscous_model
        return k, (d if d > 0.0 else 0.0)

    def command(self, q_ref: float, k_paper: float, q: float, qd: float, tau_ff: float) -> float:
        """Current reference [A] within +-current_limit for reference `q_ref` [rad], stiffness
        K (paper units), measured angle `q` [rad], velocity `qd` [rad/s] and feed-forward
        torque `tau_ff` [Nm]."""
        k, d = self.gains(k_paper)
        self.k, self.d = k, d
        tau = k * (q_ref - q) - d * qd + (tau_ff if self.params.feedforward else 0.0)
        self.tau = tau
        i = tau / self.kt
        self.saturated = abs(i) > self.i_max
        return self.i_max if i > self.i_max else (-self.i_max if i < -self.i_max else i)
