"""Quasi-static free-hand model of an actuation group, for the ground-truth interaction torque.

With no contact and no gravity, every joint of a group sits where its ligament spring balances
the tendon: q_i = clip(q0_i + c_i T / K_i, lo_i, hi_i), and the tension-only tendon of
stiffness k stretches by T / k, so the motor angle that holds tension T is

    r q_m(T) = T / k + sum_i c_i q_i(T).

q_m(T) is non-decreasing, so T_free(q_m) is found by interpolation on a table. The interaction
torque is then the part of the tendon torque the free hand would not need at the same motor
angle: tau_int = r (T - T_free(q_m)) (001 §4 defines tau_int as the torque the grasp adds).
"""

from __future__ import annotations

import numpy as np

from sim.hand_spec import ActuationGroupSpec, HandSpec


class FreeHandStatics:
    """T_free(q_m) of one actuation group, tabulated on `n` tensions up to `t_max` [N]."""

    def __init__(
        self, hand: HandSpec, group: ActuationGroupSpec, t_max: float = 200.0, n: int = 2001
    ):
        joints = {j.name: j for j in hand.joints}
        names = list(group.coefficients)
        c = np.array([group.coefficients[n_] for n_ in names])
        stiff = np.array([joints[n_].stiffness for n_ in names])
        q0 = np.array([joints[n_].springref for n_ in names])
        lo = np.array([joints[n_].range[0] for n_ in names])
        hi = np.array([joints[n_].range[1] for n_ in names])
        self.tension = np.linspace(0.0, t_max, n)
        with np.errstate(divide="ignore"):
            dq = np.where(stiff > 0, np.outer(self.tension, c) / stiff, 0.0)
        q = np.clip(q0 + dq, lo, hi)
        self.motor_angle = (self.tension / group.tendon_stiffness + q @ c) / group.spool_radius
        self.slack_angle = float((np.clip(q0, lo, hi) @ c) / group.spool_radius)
        self.radius = group.spool_radius

    def free_tension(self, motor_angle: float) -> float:
        """Tension [N] the free hand needs to sit at `motor_angle` [rad]."""
        if motor_angle <= self.slack_angle:
            return 0.0
        return float(np.interp(motor_angle, self.motor_angle, self.tension))

    def interaction_torque(self, motor_angle: float, tension: float) -> float:
        """Output-shaft torque [Nm] spent on contacts: r (T - T_free(q_m))."""
        return self.radius * (tension - self.free_tension(motor_angle))
