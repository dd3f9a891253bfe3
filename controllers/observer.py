"""Interaction-torque disturbance observer (001 §4, eq 10-11; REFERENCE D).

Motor dynamics (001 eq 6) at the output shaft: ``J_n qdd = K_t N I - tau_dist`` with
``tau_dist = tau_model + tau_int``. Avoiding the acceleration, eq 11 estimates::

    tau_int_hat = lambda/(s + lambda) [K_t N I_ref + lambda J_n qd - tau_model] - lambda J_n qd

(the low-pass of ``K_t N I_ref - J_n s qd - tau_model`` rewritten with the velocity only).
Discretised with the exact zero-order-hold pole ``a = exp(-lambda T)``::

    z[k+1] = a z[k] + (1 - a) u[k],   u = tau_motor + lambda J_n qd - tau_model
    tau_int_hat[k] = z[k+1] - lambda J_n qd[k]

Units: torques in [Nm] at the gearbox output (the paper's motor-side values are these / N),
J_n in [kg m^2] at the output (N^2 J_m), qd in [rad/s], lambda in [rad/s]. A positive estimate
means the environment resists closing (a grasped object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.errors import ParameterError


@dataclass(frozen=True)
class ObserverParams:
    """Parameters of the observer.

    Attributes:
        cutoff: Filter cut-off lambda in [rad/s], > 0 (001 §4 gives no value; our choice 20
            rad/s ~ 3 Hz: robust against velocity noise, ~50 ms delay).
        inertia: J_n at the output shaft in [kg m^2] (docs/model.md: N^2 J_m = 7.1e-4).
    """

    cutoff: float = 20.0
    inertia: float = 84.0**2 * 1.0e-7

    def validate(self) -> None:
        if not (math.isfinite(self.cutoff) and 0.0 < self.cutoff <= 5000.0):
            raise ParameterError(f"cutoff (lambda) must be in (0, 5000] rad/s, got {self.cutoff}")
        if not (math.isfinite(self.inertia) and 0.0 < self.inertia <= 1.0):
            raise ParameterError(f"inertia must be in (0, 1] kg m^2, got {self.inertia}")


class InteractionObserver:
    """State of eq 11 for one motor.

    Args:
        params: Cut-off and inertia (validated).
        dt: Update period in [s].
    """

    def __init__(self, params: ObserverParams | None = None, dt: float = 0.001) -> None:
        if not (math.isfinite(dt) and 0.0 < dt <= 0.1):
            raise ParameterError(f"dt must be in (0, 0.1] s, got {dt}")
        self.dt = float(dt)
        self.set_params(params or ObserverParams())
        self.z = 0.0
        self.tau_int = 0.0

    def set_params(self, params: ObserverParams) -> None:
        """Swap parameters (validated first; the filter state is kept)."""
        params.validate()
        self.params = params
        self._a = math.exp(-params.cutoff * self.dt)
        self._lj = params.cutoff * params.inertia

    def reset(self, qd: float = 0.0, tau_int: float = 0.0) -> None:
        """Start at estimate `tau_int` [Nm] with the motor at velocity `qd` [rad/s]."""
        self.z = tau_int + self._lj * qd
        self.tau_int = tau_int

    def step(self, tau_motor: float, qd: float, tau_model: float) -> float:
        """One period: motor torque N K_t I_ref [Nm], velocity [rad/s], model torque [Nm];
        returns tau_int_hat [Nm] (output side)."""
        lj_qd = self._lj * qd
        self.z = self._a * self.z + (1.0 - self._a) * (tau_motor + lj_qd - tau_model)
        self.tau_int = self.z - lj_qd
        return self.tau_int
