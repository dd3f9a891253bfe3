"""The equations of 003's sensorimotor-inspired grasping (§III-C, eq 3-13), one pure function
each, and the Haar-wavelet slip detector; the controller that runs them is
``controllers/sensorimotor.py`` (its docstring: what 003 leaves open and what we chose).

Units: forces [N], ratios [-], angles [rad] at the finger motor's output shaft, virtual
stiffness K [N/rad] and damping D [N s/rad], object stiffness [N/mm], fingertip travel [mm],
times [s].
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from controllers.errors import ParameterError
from controllers.errors import check_range as _check

#: Largest ratio the laws read [-] (a shear five times the friction target: slipping anyway).
RATIO_MAX = 2.0


def ratio_target(mu_s: float, zeta_p: float) -> float:
    """eq 3: the target shear/normal ratio mu_s zeta_p [-]."""
    return mu_s * zeta_p


def shear_normal_ratio(f_normal: float, f_shear: float, f_contact: float) -> float:
    """eq 7: mu = f_shear / f_normal [-] for a normal force >= `f_contact` [N], else 0 (no
    contact); clipped to [0, :data:`RATIO_MAX`]."""
    if f_normal < f_contact:
        return 0.0
    return min(f_shear / f_normal, RATIO_MAX)


def admittance_yield(y: float, f_normal: float, k: float, d: float, dt: float) -> float:
    """eq 4 over one period `dt` [s]: the new yield y = theta_0 - theta_adj [rad] from the last
    `y` [rad], the normal force `f_normal` [N] held over the period, stiffness `k` [N/rad] and
    damping `d` [N s/rad]: the exact solution of D dy/dt + K y = f, y' = a y + (1 - a) f / K,
    a = exp(-K dt / D) (D = 0: y' = f / K)."""
    a = math.exp(-k * dt / d) if d > 0.0 else 0.0
    return a * y + (1.0 - a) * f_normal / k


def stiffness_increment(
    e: float, e_dot: float, k_p: float, k_s: float, k_sd: float, dt: float
) -> float:
    """eq 6 over one period: dK = dt K_P (K_s e + K_sD de/dt) [N/rad] for the ratio error `e`
    [-], its rate `e_dot` [1/s], K_P `k_p` [N/rad/s], K_s `k_s` [-], K_sD `k_sd` [s]."""
    return dt * k_p * (k_s * e + k_sd * e_dot)


def coordinated_increment(increments: Iterable[float]) -> float:
    """eq 13: the one dK every finger applies, max_i dK_i [N/rad]; 0 for no finger."""
    return max(increments, default=0.0)


def object_stiffness(f0: float, x0: float, f_mean: float, x_mean: float) -> float:
    """eq 8: K = (F - F_0) / (x - x_0) [N/mm] from the force [N] and fingertip travel [mm] at
    the contact (`f0`, `x0`) and their means over n samples (`f_mean`, `x_mean`, eq 9-10);
    +inf when the finger did not move (x - x_0 <= 1e-9 mm: nothing yields, a hard object)."""
    dx = x_mean - x0
    if dx <= 1e-9:
        return math.inf
    return (f_mean - f0) / dx


def stiffness_class(k_obj: float, soft_max: float, hard_min: float) -> int:
    """The object class of 003 §III-C2 for stiffness `k_obj` [N/mm]: 1 soft (< soft_max),
    2 medium, 3 hard (> hard_min) (:data:`CLASSES`)."""
    if k_obj < soft_max:
        return 1
    if k_obj > hard_min:
        return 3
    return 2


def haar_detail(samples: Sequence[float]) -> float:
    """eq 11: the Haar detail coefficient d_j of the last 2^j `samples` (oldest first),
    orthonormal: 2^(-j/2) (sum of the older half - sum of the newer half)."""
    n = len(samples)
    h = n // 2
    if n < 2 or n != 2 * h or n & (n - 1):
        raise ParameterError(f"samples: need a power of two >= 2 of them, got {n}")
    return (sum(samples[:h]) - sum(samples[h:])) / math.sqrt(n)


def lowered_margin(zeta: float, step: float, zeta_min: float) -> float:
    """§III-C3: the safety margin after a slip, zeta - step, not below `zeta_min` [-]."""
    return max(zeta - step, zeta_min)


class HaarSlipDetector:
    """eq 11-12 on one finger's ratio: q = 1 when d_j^2 >= d_s.

    Args:
        level: Scale j [-]: the detail over the last 2^j samples.
        threshold: d_s [-] (003 Fig. 7: 0.1).
    """

    def __init__(self, level: int = 1, threshold: float = 0.1) -> None:
        _check("level", level, 1, 6)
        _check("threshold", threshold, 1e-9, 1e9)
        self.n = 2 ** int(level)
        self.threshold = float(threshold)
        self.clear()

    def clear(self) -> None:
        """Forget the window (a new contact: the ratio's step at contact is not a slip)."""
        self._buf = [0.0] * self.n
        self._k = 0  # samples pushed since the clear
        self.energy = 0.0

    def push(self, mu: float) -> bool:
        """Add ratio sample `mu` [-]; q (eq 12) once the window is full, else False."""
        buf = self._buf
        buf[self._k % self.n] = mu
        self._k += 1
        if self._k < self.n:
            self.energy = 0.0
            return False
        n = self.n
        j = self._k % n  # the oldest sample's slot
        window = buf[j:] + buf[:j] if j else buf  # oldest first
        d = haar_detail(window)
        self.energy = d * d
        return self.energy >= self.threshold
