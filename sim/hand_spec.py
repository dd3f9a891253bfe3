"""Data description of an underactuated hand: links, joints, actuation groups, sensors.

A hand variant (SoftHand, IH2 Azzurra, KIT soft hand, a dexterous hand) is an instance of
:class:`HandSpec`, not a fork of the model builder: `sim.hand_mjcf` turns any spec into MJCF.

Hand frame convention (the ``hand_base`` body, origin at the wrist):

* ``+x`` from the wrist towards the finger tips (distal),
* ``+y`` lateral, towards the thumb (radial side of a right hand),
* ``+z`` the palm normal, pointing out of the palm (volar side).

Finger flexion rotates a phalanx towards ``+z`` (joint axis ``-y`` in the phalanx frame);
ab/adduction rotates about ``+z``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.errors import ConfigError


@dataclass(frozen=True)
class JointSpec:
    """One elastic hinge of a finger.

    Attributes:
        name: Unique joint name, e.g. ``"index_mcp"``.
        kind: ``"flex"`` (axis ``-y``, closes towards the palm) or ``"abd"`` (axis ``+z``).
        range: Joint limits ``(lo, hi)`` in [rad].
        stiffness: Elastic ligament stiffness in [Nm/rad] (hand side).
        springref: Rest angle of the ligament spring in [rad].
        damping: Viscous damping in [Nm s/rad].
        armature: Rotor-like inertia added to the joint in [kg m^2] (numerical stability).
        axis: Hinge axis in the phalanx frame, overriding the kind's default (e.g. a thumb's
            opposition joint that swings it out of the palm plane); None: by kind.
    """

    name: str
    kind: str
    range: tuple[float, float]
    stiffness: float
    springref: float = 0.0
    damping: float = 0.002
    armature: float = 2e-5
    axis: tuple[float, float, float] | None = None

    @property
    def hinge_axis(self) -> tuple[float, float, float]:
        """Unit hinge axis in the phalanx frame."""
        if self.axis is None:
            return (0.0, -1.0, 0.0) if self.kind == "flex" else (0.0, 0.0, 1.0)
        a = np.asarray(self.axis, dtype=float)
        return tuple(float(v) for v in a / np.linalg.norm(a))  # type: ignore[return-value]

    def validate(self) -> None:
        if self.axis is not None:
            a = np.asarray(self.axis, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-6:
                raise ConfigError(
                    f"joint {self.name}: axis must be 3 finite numbers, not all zero, got "
                    f"{self.axis}"
                )
        if self.kind not in ("flex", "abd"):
            raise ConfigError(
                f"joint {self.name}: kind must be one of ('flex', 'abd'), got {self.kind!r}"
            )
        lo, hi = self.range
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ConfigError(
                f"joint {self.name}: range must be finite with lo < hi, got {self.range}"
            )
        if not (lo <= self.springref <= hi):
            raise ConfigError(
                f"joint {self.name}: springref {self.springref} outside range {self.range}"
            )
        for fname in ("stiffness", "damping", "armature"):
            v = getattr(self, fname)
            if not (np.isfinite(v) and v >= 0.0):
                raise ConfigError(f"joint {self.name}: {fname} must be finite and >= 0, got {v}")


@dataclass(frozen=True)
class PhalanxSpec:
    """A rigid finger segment drawn and collided as a capsule along its local ``+x``.

    Attributes:
        length: Joint-to-joint (or joint-to-tip) length in [m].
        radius: Capsule radius in [m].
        mass: Segment mass in [kg].
        joints: Joints at the proximal end of this segment (0, 1 or 2 of them).
    """

    length: float
    radius: float
    mass: float
    joints: tuple[JointSpec, ...]


@dataclass(frozen=True)
class FingerSpec:
    """A serial chain of phalanges attached to the palm.

    Attributes:
        name: ``"thumb"``, ``"index"``, ``"middle"``, ``"ring"``, ``"little"`` or any name.
        base_pos: Position of the first joint in the hand frame in [m], shape (3,).
        base_xyaxes: Orientation of the finger base frame in the hand frame, given as its x and y
            axes (6 numbers, MJCF ``xyaxes``). The finger extends along its local ``+x``.
        phalanges: Proximal to distal segments.
    """

    name: str
    base_pos: tuple[float, float, float]
    base_xyaxes: tuple[float, float, float, float, float, float]
    phalanges: tuple[PhalanxSpec, ...]

    @property
    def joints(self) -> tuple[JointSpec, ...]:
        return tuple(j for p in self.phalanges for j in p.joints)


@dataclass(frozen=True)
class MotorSpec:
    """A DC motor with gearbox and a current-controlled driver.

    The simulated shaft is the gearbox *output* (the spool). Motor-side quantities relate to it
    through the gear ratio ``N``: torque_out = N * K_t * I.

    Attributes:
        gear_ratio: Gearbox reduction N [-].
        torque_constant: K_t in [Nm/A] (motor side).
        current_limit: Driver current saturation in [A]; sets the holding torque.
        rotor_inertia: Rotor inertia in [kg m^2] (motor side); reflected as N^2 * J_m.
        current_bandwidth: Bandwidth of the inner current loop, modelled as a first-order lag,
            in [Hz].
        encoder_bits: Encoder resolution per output revolution [bits].
        current_noise: Standard deviation of the current measurement noise in [A].
        range: Travel limits of the output shaft in [rad].
    """

    gear_ratio: float
    torque_constant: float
    current_limit: float
    rotor_inertia: float
    current_bandwidth: float
    encoder_bits: int
    current_noise: float
    range: tuple[float, float]

    @property
    def holding_torque(self) -> float:
        """Output-side torque at the current limit in [Nm]."""
        return self.gear_ratio * self.torque_constant * self.current_limit

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the output shaft, N^2 J_m, in [kg m^2]."""
        return self.gear_ratio**2 * self.rotor_inertia


@dataclass(frozen=True)
class TransmissionFriction:
    """Load- and direction-dependent friction of the tendon/gear transmission (001 eq. 9).

    The friction torque at the output shaft opposes motion with magnitude
    ``n * |tau_te| + c0`` (Coulomb, load dependent) plus ``D * qd`` (viscous), where
    ``tau_te = r * T`` is the elastic tendon torque and ``n``/``D`` depend on the direction.

    Attributes:
        n_close: Load-dependent Coulomb coefficient while closing (001: n_s1) [-].
        n_open: Load-dependent Coulomb coefficient while opening (001: n_s2) [-].
        coulomb: Constant Coulomb torque in [Nm] (output side).
        viscous_close: Viscous coefficient while closing (001: D_1) in [Nm s/rad].
        viscous_open: Viscous coefficient while opening (001: D_2) in [Nm s/rad].
        smoothing: Velocity scale of the tanh sign regularisation in [rad/s].
    """

    n_close: float = 0.25
    n_open: float = 0.35
    coulomb: float = 0.01
    viscous_close: float = 0.04
    viscous_open: float = 0.03
    smoothing: float = 0.2


#: Longest closing delay of a motor (``ActuationGroupSpec.close_delay``) [s].
CLOSE_DELAY_MAX = 2.0


@dataclass(frozen=True)
class ActuationGroupSpec:
    """One motor pulling one fixed tendon through a set of joints (an adaptive synergy).

    The tendon length is ``L = r q_m - sum_i c_i q_i``; it is tension-only and elastic:
    ``T = k (L - slack)`` when positive, else 0.

    Attributes:
        name: Group name, e.g. ``"synergy"``.
        motor: Motor and driver.
        spool_radius: Effective radius r of the spool at the gearbox output in [m].
        coefficients: Tendon moment arm c_i per joint name in [m]; positive closes the joint.
        tendon_stiffness: Tendon elasticity k in [N/m].
        tendon_damping: Tendon damping in [N s/m].
        friction: Transmission friction model.
        close_delay: The hand's closing order: how long after the others this motor starts
            closing [s], in [0, ``CLOSE_DELAY_MAX``]; a controller that closes every motor at
            once (``controllers/position.py``, ``controllers/max_force.py``) closes this one
            that much later and opens it at once (e.g. a thumb ab/adduction that must not
            swing into the palm before the fingers wrap the object). 0: with the others.
    """

    name: str
    motor: MotorSpec
    spool_radius: float
    coefficients: dict[str, float]
    tendon_stiffness: float
    tendon_damping: float
    friction: TransmissionFriction = field(default_factory=TransmissionFriction)
    close_delay: float = 0.0


@dataclass(frozen=True)
class FingerSensors:
    """Which fingertip sensors a hand carries (finger names).

    Attributes:
        ft: 6-axis F/T fingertips (ThimbleSense-like).
        fsr: Normal-force FSRs on the finger pads.
        accelerometer: 3-axis accelerometers on the dorsal distal phalanges.
        fsr_range: FSR saturation in [N].
        fsr_threshold: Smallest force an FSR reports, in [N]; below it reads 0.
        fsr_resolution: FSR quantisation step in [N].
        accel_range: Accelerometer full scale in [m/s^2] (ADXL327: +-2 g).
    """

    ft: tuple[str, ...]
    fsr: tuple[str, ...]
    accelerometer: tuple[str, ...]
    fsr_range: float = 20.0
    fsr_threshold: float = 0.2
    fsr_resolution: float = 0.2
    accel_range: float = 2.0 * 9.81


#: Allowed hand skin friction coefficients [-] (``HandSpec.skin_friction``): from a slippery
#: plastic skin to a tacky silicone on glass.
SKIN_FRICTION_RANGE = (0.1, 2.0)


@dataclass(frozen=True)
class HandSpec:
    """A complete hand.

    Attributes:
        name: Variant name.
        palm_half_size: Half extents of the palm box in the hand frame in [m], shape (3,).
        palm_center: Palm box centre in the hand frame in [m].
        palm_mass: Palm mass including the motor housing in [kg].
        fingers: Finger chains.
        actuation: Actuation groups (one per motor).
        sensors: Fingertip sensors.
        friction: Sliding friction coefficient of the finger/palm skin [-].
        skin_friction: Sliding friction of the hand's skin against the objects [-], in
            ``SKIN_FRICTION_RANGE``; None (the default, every hand but the KIT's and the
            IH2's): a hand-object contact takes the object's surface friction
            (``sim.objects.SURFACES``, "against the finger skin"; the object geoms' MuJoCo
            ``priority`` governs). A
            value: each hand-object contact is an explicit pair with the larger of this and
            the surface's friction and still the object's softness (``sim.scene``).
    """

    name: str
    palm_half_size: tuple[float, float, float]
    palm_center: tuple[float, float, float]
    palm_mass: float
    fingers: tuple[FingerSpec, ...]
    actuation: tuple[ActuationGroupSpec, ...]
    sensors: FingerSensors
    friction: float = 1.0
    skin_friction: float | None = None

    @property
    def joints(self) -> tuple[JointSpec, ...]:
        return tuple(j for f in self.fingers for j in f.joints)

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fingers)

    @property
    def mass(self) -> float:
        """Total hand mass in [kg]."""
        return self.palm_mass + sum(p.mass for f in self.fingers for p in f.phalanges)

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the offending field if the spec is inconsistent."""
        if self.skin_friction is not None:
            lo, hi = SKIN_FRICTION_RANGE
            v = self.skin_friction
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ConfigError(
                    f"hand {self.name}: skin_friction must be in [{lo}, {hi}] (or None: the "
                    f"objects' surface friction), got {v}"
                )
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ConfigError(f"hand {self.name}: duplicate joint names {dup}")
        for j in self.joints:
            j.validate()
        fingers = set(self.finger_names)
        for group in self.actuation:
            unknown = sorted(set(group.coefficients) - set(names))
            if unknown:
                raise ConfigError(
                    f"actuation {group.name}: unknown joints {unknown}; valid joints: {names}"
                )
            if group.spool_radius <= 0 or group.tendon_stiffness <= 0:
                raise ConfigError(f"actuation {group.name}: spool_radius and tendon_stiffness > 0")
            if group.motor.current_limit <= 0 or group.motor.gear_ratio <= 0:
                raise ConfigError(f"actuation {group.name}: current_limit and gear_ratio > 0")
            d = group.close_delay
            if not (isinstance(d, int | float) and np.isfinite(d) and 0 <= d <= CLOSE_DELAY_MAX):
                raise ConfigError(
                    f"actuation {group.name}: close_delay must be finite in "
                    f"[0, {CLOSE_DELAY_MAX:g}] s, got {d!r}"
                )
        for kind in ("ft", "fsr", "accelerometer"):
            unknown = sorted(set(getattr(self.sensors, kind)) - fingers)
            if unknown:
                raise ConfigError(
                    f"sensors.{kind}: unknown fingers {unknown}; valid: {sorted(fingers)}"
                )
