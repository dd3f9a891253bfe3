"""Mechanotactile upper-arm cuff: a belt pulled by a small geared DC motor through a pulley,
under impedance control, pressing a pad on the upper arm's soft tissue (001 §5.1, Fig. 4).

Command (001 eq 12), with the desired force clamped to the device range first:

    F_des    = clip(a_cuff * tau_int, 0, F_max)                [N]
    dx_load  = F_des / K_el  (= a_cuff tau_int / K_el)         [m]   belt take-up reference

Plant, in belt coordinates x [m] (take-up beyond the snug belt, x >= 0 presses the tissue):

    m_eff x'' = F_m - F_t
    F_m = clip(K_el (dx_load - x) - D_el x', -F_motor, F_motor)   impedance controller [N]
    F_t = k_t x + k3 x^3 + c_t x'  (x > 0; 0 when slack)           tissue [N]
    m_eff = (J_rotor N^2 + J_pulley) / r^2,   i_motor = F_m r / (K_t N)

Linear tissue (k3 = 0), no saturation: a second-order system with

    wn = sqrt((K_el + k_t) / m_eff),  zeta = (D_el + c_t) / (2 sqrt(m_eff (K_el + k_t)))
    F_ss = F_des * k_t / (k_t + K_el)

D_el is derived from the requested damping ratio ``zeta`` at the tissue's tangent stiffness
at F_max (k_t + 3 k3 x_max^2, = k_t for linear tissue), so stiffening tissue never lowers the
damping below ``zeta``. Eq 12 assumes a rigid load (001 footnote 2: "tendon stiffness very
high"); with tissue the steady force is k_t/(k_t+K_el) of F_des (95 % with the defaults). With
zeta = 1 the 10-90 % rise time is 3.358/wn: 70 ms with the defaults, typical of a cuff
tightened by a geared motor.

Device range (001 §5.1: 0-14 N) on the **physical** tissue force, not on a reported number:
the belt force is F_t itself (never clipped). It stays in [0, F_max] because F_des is clamped
to F_max and the closed loop cannot overshoot: zeta >= 1, and the tissue damping's zero lies
beyond the slow pole (c_t wn <= k_t), so the linear loop's impulse response from F_des to F_t
is non-negative (F_t <= F_ss <= F_des for any F_des(t) in [0, F_max] from rest). Parameter
ranges are those of a real upper-arm cuff (tissue 0.5-50 N/mm); a parameter set outside them
is rejected. ``tests/controllers/haptics/test_cuff.py`` drives the corners of the allowed
parameter box with steps and square waves and asserts F_t <= F_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.errors import ParameterError
from controllers.errors import check_range as _check


@dataclass(frozen=True)
class CuffParams:
    """Cuff device and controller parameters.

    Attributes:
        a_cuff: Interaction torque to desired belt force [N/Nm] (001 eq 12, "chosen
            experimentally"; our choice 7 N/Nm: 2 Nm, the hand's holding torque, -> 14 N).
        k_el: Outer position (stiffness) gain of the cuff's impedance controller [N/m]
            (001 eq 12 K_el; our choice 200 N/m, soft relative to the tissue, see module doc).
        zeta: Closed-loop damping ratio [-], in [1, 5] (no overshoot of the arm's force);
            D_el = 2 zeta sqrt(m_eff (k_el + k_tan)) - c_t with k_tan the tissue's tangent
            stiffness at f_max (our choice 1.0).
        f_max: Device force range upper limit [N] (001 §5.1: 14 N).
        tissue_k: Upper-arm tissue stiffness under the pad [N/m], in [500, 5e4] (our choice
            4000 N/m: 3.5 mm indentation at 14 N, within soft-tissue indentation data of a few
            N/mm).
        tissue_k3: Cubic stiffening of the tissue [N/m^3], in [0, 1e9] (0 = linear; e.g. 2e7
            doubles the stiffness at 8 mm).
        tissue_c: Tissue damping [N s/m], in [0, 100] and at most k_t / wn (our choice 5).
        pad_area: Contact area of the pad on the arm [m^2] (our choice: 40 mm belt x 50 mm
            pad = 2e-3 m^2; 14 N -> 7 kPa, well below discomfort pressures).
        pulley_radius: Belt pulley radius r [m] (our choice 10 mm).
        gear_ratio: Motor gearbox ratio N [-] (our choice 64).
        torque_constant: Motor torque constant K_t [Nm/A] (our choice 5 mNm/A, 13 mm coreless
            DC motor class).
        rotor_inertia: Rotor inertia [kg m^2] (our choice 5e-8 kg m^2 = 0.5 g cm^2).
        current_limit: Motor driver current limit [A] (our choice 1 A -> 32 N at the belt).
    """

    a_cuff: float = 7.0
    k_el: float = 200.0
    zeta: float = 1.0
    f_max: float = 14.0  # 001 §5.1
    tissue_k: float = 4000.0
    tissue_k3: float = 0.0
    tissue_c: float = 5.0
    pad_area: float = 2.0e-3
    pulley_radius: float = 0.010
    gear_ratio: float = 64.0
    torque_constant: float = 5.0e-3
    rotor_inertia: float = 5.0e-8
    current_limit: float = 1.0

    def validate(self) -> None:
        """Raise ParameterError naming the first bad field and its range."""
        _check("cuff.a_cuff", self.a_cuff, 0.0, 1000.0, "N/Nm")
        _check("cuff.k_el", self.k_el, 1.0, 1e5, "N/m")
        _check("cuff.zeta", self.zeta, 1.0, 5.0, "")
        _check("cuff.f_max", self.f_max, 0.0, 14.0, "N")
        _check("cuff.tissue_k", self.tissue_k, 500.0, 5e4, "N/m")
        _check("cuff.tissue_k3", self.tissue_k3, 0.0, 1e9, "N/m^3")
        _check("cuff.tissue_c", self.tissue_c, 0.0, 100.0, "N s/m")
        _check("cuff.pad_area", self.pad_area, 1e-5, 0.1, "m^2")
        _check("cuff.pulley_radius", self.pulley_radius, 1e-3, 0.1, "m")
        _check("cuff.gear_ratio", self.gear_ratio, 1.0, 1000.0, "")
        _check("cuff.torque_constant", self.torque_constant, 1e-4, 1.0, "Nm/A")
        _check("cuff.rotor_inertia", self.rotor_inertia, 1e-10, 1e-3, "kg m^2")
        _check("cuff.current_limit", self.current_limit, 0.0, 20.0, "A")
        if self.tissue_c * self.natural_frequency > self.tissue_k:
            raise ParameterError(
                f"cuff.tissue_c {self.tissue_c} N s/m is too large for tissue_k {self.tissue_k} "
                f"N/m at wn {self.natural_frequency:.3g} rad/s (the arm's force would overshoot "
                f"F_des); it must be <= tissue_k / wn = "
                f"{self.tissue_k / self.natural_frequency:.3g} N s/m"
            )
        if self.damping < 0.0:
            k = self.k_el + self.tangent_stiffness
            raise ParameterError(
                f"cuff.zeta {self.zeta} needs negative controller damping (tissue_c "
                f"{self.tissue_c} N s/m alone exceeds it); raise zeta to >= "
                f"{self.tissue_c / (2 * math.sqrt(self.mass * k)):.3g}"
            )

    @property
    def mass(self) -> float:
        """Reflected inertia at the belt, m_eff [kg]."""
        return self.rotor_inertia * self.gear_ratio**2 / self.pulley_radius**2

    @property
    def tangent_stiffness(self) -> float:
        """Tissue stiffness k_t + 3 k3 x^2 at the indentation x where it carries f_max [N/m]
        (the stiffest operating point; = tissue_k for linear tissue)."""
        k, k3, f = self.tissue_k, self.tissue_k3, self.f_max
        x = f / k
        for _ in range(50):  # Newton on k x + k3 x^3 = f (monotone, convex: converges)
            x -= (k * x + k3 * x**3 - f) / (k + 3.0 * k3 * x * x)
        return k + 3.0 * k3 * x * x

    @property
    def damping(self) -> float:
        """Controller damping D_el [N s/m] giving the closed-loop ratio ``zeta`` at the
        tissue's stiffest operating point (more damped below it)."""
        k = self.tangent_stiffness
        return 2.0 * self.zeta * math.sqrt(self.mass * (self.k_el + k)) - self.tissue_c

    @property
    def force_per_amp(self) -> float:
        """Belt force per motor current, K_t N / r [N/A]."""
        return self.torque_constant * self.gear_ratio / self.pulley_radius

    @property
    def natural_frequency(self) -> float:
        """Closed-loop wn [rad/s] (linear tissue)."""
        return math.sqrt((self.k_el + self.tissue_k) / self.mass)

    @property
    def steady_state_ratio(self) -> float:
        """F_ss / F_des [-] for linear tissue: k_t / (k_t + K_el)."""
        return self.tissue_k / (self.tissue_k + self.k_el)


class Cuff:
    """Cuff state (belt take-up x [m], speed v [m/s]) advanced at the physics rate.

    Args:
        params: Device parameters (validated).
        dt: Integration step [s] (the physics step, 0.5 ms); semi-implicit Euler.
    """

    def __init__(self, params: CuffParams, dt: float):
        params.validate()
        wn = math.sqrt((params.k_el + params.tangent_stiffness) / params.mass)
        if not 0.0 < 2.0 * params.zeta * wn * dt <= 1.0:
            raise ParameterError(
                f"cuff: the closed loop (wn {wn:.3g} rad/s, zeta {params.zeta}) is too fast for "
                f"the step dt {dt} s: 2 zeta wn dt must be <= 1 (raise the reflected mass "
                f"rotor_inertia N^2 / r^2 = {params.mass:.3g} kg or lower k_el)"
            )
        self.params = params
        self.dt = dt
        self._m_inv = 1.0 / params.mass
        self._d = params.damping
        self._f_motor = params.current_limit * params.force_per_amp
        self._amp_per_n = 1.0 / params.force_per_amp
        self.x = 0.0
        self.v = 0.0
        self.force = 0.0  # belt force on the arm [N]: the tissue force, in [0, f_max]
        self.current = 0.0  # motor current [A]
        self.dx_load = 0.0  # reference take-up [m] (001 eq 12)

    def reset(self) -> None:
        self.x = self.v = self.force = self.current = self.dx_load = 0.0

    @property
    def pressure_kpa(self) -> float:
        """Mean contact pressure under the pad [kPa]."""
        return self.force / self.params.pad_area * 1e-3

    def step(self, tau_int: float, n: int, enabled: bool = True) -> float:
        """Advance ``n`` physics steps with interaction torque ``tau_int`` [Nm]; returns the
        belt force [N]. With ``enabled`` False the motor is unpowered (the belt relaxes)."""
        # Clamps are conditional expressions, not min(max(...)): the builtins cost ~0.1 us a
        # call, a third of this method at one call per control tick. Same results, NaN too.
        p = self.params
        f_max = p.f_max
        if enabled:
            f_des = p.a_cuff * tau_int
            f_des = 0.0 if f_des < 0.0 else (f_max if f_des > f_max else f_des)
        else:
            f_des = 0.0
        xr = f_des / p.k_el  # 001 eq 12
        self.dx_load = xr
        k, k3, c, kel, d = p.tissue_k, p.tissue_k3, p.tissue_c, p.k_el, self._d
        fm_lim, dt, m_inv = self._f_motor, self.dt, self._m_inv
        x, v = self.x, self.v
        fm = ft = 0.0
        for _ in range(n):
            if enabled:
                fm = kel * (xr - x) - d * v
                fm = fm_lim if fm > fm_lim else (-fm_lim if fm < -fm_lim else fm)
            else:
                fm = 0.0
            ft = (k * x + k3 * x * x * x + c * v) if x > 0.0 else 0.0
            if x <= 0.0 and fm <= 0.0:  # slack belt: the motor cannot push
                v = 0.0
                x = 0.0
                continue
            v += (fm - ft) * m_inv * dt
            x += v * dt
            if x < 0.0:
                x = 0.0
                v = 0.0 if v < 0.0 else v
        self.x, self.v = x, v
        ft = (k * x + k3 * x * x * x + c * v) if x > 0.0 else 0.0
        self.force = 0.0 if ft < 0.0 else ft  # a belt only pushes; no upper clip (module doc)
        self.current = fm * self._amp_per_n
        return self.force
