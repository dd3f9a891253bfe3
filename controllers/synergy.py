"""EMG -> postural and stiffness synergy references (001 §3, eq 2-5; REFERENCE B).

Inputs are the processed, normalised envelopes FDS and EDC in [0, 1] (:mod:`controllers.emg`).

* Postural drive, 001 eq 4: ``delta = a_q (1 - e^(-b_q x)) / (1 + e^(-b_q x))``, i.e.
  ``a_q tanh(b_q x / 2)``,
  with ``x = FDS - EDC``; with a_q,norm = 1 it is the normalised closure drive in [-1, 1].
* Stiffness synergy, 001 eq 5: ``K_s = a_k tanh(b_k y / 2)`` with ``y = FDS + EDC``,
  normalised to the maximum stiffness k_max = 50 (001 Fig. 8), so the stiffness command is
  ``K = clamp(k_max K_s, k_min, k_max)`` in the paper's "Nm/rad" (REFERENCE B, "Interpretation
  this project uses"; for the physical meaning of that unit see ``docs/model.md``).
* Synergy reference dynamics, 001 eq 3 (eq 2 discretised, inertia and external torque
  neglected)::

      q_s[k+1] = (1 - K_n T / c) q_s[k] + (T a_tau / c) delta + (K_n T / c) q_0

  Here q_s is the *normalised* closure along the first synergy (0 open, 1 closed), q_0 the
  rest closure, K_n = K / k_max in [0.1, 1] the bounded, normalised stiffness synergy, c the
  synergy damping as a time constant [s] and a_tau the torque-synergy gain [-]. The steady
  state is q_0 + (a_tau / K_n) delta, clipped to [0, 1]: flexion closes the hand, extension
  opens it, and co-contraction stiffens the virtual hand so that it moves less per unit drive
  (001 eq 1). a_tau and c are not reported in 001; our defaults give a full closure in ~0.5 s
  for a strong flexion
  (rate a_tau delta / c ~ 3 /s) and a relaxation time c / K_n of 0.3-3 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.errors import ParameterError
from controllers.errors import check_range as _check


@dataclass(frozen=True)
class SynergyParams:
    """Synergy mappings and reference dynamics.

    Attributes:
        a_q: Postural drive gain a_q,norm [-] (001 Fig. 8: 1).
        b_q: Postural drive slope b_q [-] per unit normalised activation (001 Fig. 8: 5.03).
        a_k: Stiffness synergy gain a_k [-] (001 Fig. 8: 1.87).
        b_k: Stiffness synergy slope b_k [-] per unit normalised activation (001 Fig. 8: 0.579).
        k_min: Lower stiffness bound in the paper's [Nm/rad] (001 §6: 5).
        k_max: Upper stiffness bound and normalisation of K_s in [Nm/rad] (001 §6, Fig. 8: 50).
        a_tau: Torque-synergy gain a_tau of eq 1-3 [-] (normalised closure per unit K_n at
            delta = 1; our choice).
        c: Synergy damping of eq 2-3 as a time constant in [s] (our choice).
        q_0: Rest closure of the synergy, normalised [-] (0 = open).
    """

    a_q: float = 1.0
    b_q: float = 5.03
    a_k: float = 1.87
    b_k: float = 0.579
    k_min: float = 5.0
    k_max: float = 50.0
    a_tau: float = 1.0
    c: float = 0.3
    q_0: float = 0.0

    def validate(self) -> None:
        _check("a_q", self.a_q, 0.0, 10.0)
        _check("b_q", self.b_q, 0.0, 100.0)
        _check("a_k", self.a_k, 0.0, 10.0)
        _check("b_k", self.b_k, 0.0, 100.0)
        _check("k_min", self.k_min, 5.0, 50.0)
        _check("k_max", self.k_max, self.k_min, 50.0)
        _check("a_tau", self.a_tau, 0.0, 10.0)
        _check("c", self.c, 1e-3, 100.0)
        _check("q_0", self.q_0, 0.0, 1.0)


def _check_activation(fds: float, edc: float) -> None:
    _check("fds", fds, 0.0, 1.0)
    _check("edc", edc, 0.0, 1.0)


def postural_drive(fds: float, edc: float, params: SynergyParams) -> float:
    """Postural drive delta of 001 eq 4, in [-a_q, a_q] [-]."""
    _check_activation(fds, edc)
    return params.a_q * math.tanh(0.5 * params.b_q * (fds - edc))


def stiffness_synergy(fds: float, edc: float, params: SynergyParams) -> float:
    """Stiffness synergy K_s of 001 eq 5 [-] (unbounded, before the k_max scaling)."""
    _check_activation(fds, edc)
    return params.a_k * math.tanh(0.5 * params.b_k * (fds + edc))


def stiffness_command(fds: float, edc: float, params: SynergyParams) -> float:
    """Commanded stiffness K = clamp(k_max K_s, k_min, k_max) in the paper's [Nm/rad]."""
    k = params.k_max * stiffness_synergy(fds, edc, params)
    return min(max(k, params.k_min), params.k_max)


class SynergyReference:
    """State of the discrete synergy reference dynamics (001 eq 3).

    Args:
        params: Mappings and dynamics (validated).
        dt: Update period T in [s]; must satisfy T < c (stability of eq 3 for K_n <= 1).
    """

    def __init__(self, params: SynergyParams | None = None, dt: float = 0.001) -> None:
        self.params = params or SynergyParams()
        self.params.validate()
        _check("dt", dt, 1e-5, 0.5 * self.params.c)
        self.dt = float(dt)
        self.q_s = self.params.q_0
        self.delta = 0.0
        self.k = self.params.k_min

    def reset(self, q_s: float) -> None:
        """Start from normalised closure `q_s` (clipped to [0, 1])."""
        if not math.isfinite(q_s):
            raise ParameterError(f"q_s must be finite and in [0, 1], got {q_s}")
        self.q_s = min(max(float(q_s), 0.0), 1.0)

    def set_params(self, params: SynergyParams) -> None:
        """Swap the parameters (validated first; the state is kept)."""
        params.validate()
        _check("dt", self.dt, 1e-5, 0.5 * params.c)
        self.params = params

    def step(self, fds: float, edc: float) -> float:
        """Advance one period with activations in [0, 1]; returns q_s [-] (0 open, 1 closed).

        Raises ParameterError (state unchanged) for activations outside [0, 1] or non-finite.
        """
        p = self.params
        _check_activation(fds, edc)
        delta = p.a_q * math.tanh(0.5 * p.b_q * (fds - edc))
        k = p.k_max * p.a_k * math.tanh(0.5 * p.b_k * (fds + edc))
        k = min(max(k, p.k_min), p.k_max)
        kn_t = (k / p.k_max) * self.dt / p.c
        q = (1.0 - kn_t) * self.q_s + (self.dt * p.a_tau / p.c) * delta + kn_t * p.q_0
        self.q_s = 0.0 if q < 0.0 else (1.0 if q > 1.0 else q)
        self.delta = delta
        self.k = k
        return self.q_s
