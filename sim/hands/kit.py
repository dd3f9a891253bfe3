"""The KIT soft humanoid hand (004 §II) as data: 14 joints, 3 PWM-driven motors.

Motors (actuation groups, in this order): ``thumb`` (TM, MCP, IP flexion; the thumb is
mounted opposed to the index and middle, :data:`THUMB_OPEN`), ``index``
(MCP, PIP, DIP) and ``mrl``: middle, ring and little through one underactuation mechanism
(004 §II: "the remaining fingers are actuated by the third motor via an underactuation
mechanism"). The mechanism is a whiffletree: its output bar moves by the *mean* of the three
fingers' tendon excursions and each finger gets a third of the motor's pull, i.e. our
tension-only tendon ``L = r q_m - sum c_i q_i`` with every coefficient of the three fingers
divided by 3. A blocked finger lets the other two keep closing (they adapt to each other).

Soft fingers: 3D-printed bones joined by a 90 um steel leaf spring, in silicone (004 §II-A).
The leaf spring is the spring return; it is *progressive* at the motor: each joint's spring
balances the tendon up to its limit at a growing tension (MCP at 15 N, PIP at 30 N, DIP at
50 N of finger tendon tension, our choice; 3x that for the mechanism's fingers), so the
free-hand spring torque at the motor is piece-wise linear in the motor angle with a slope
that grows each time a joint reaches its stop (``sim.statics.FreeHandStatics``; the paper's
f_p is such a piece-wise linear map, §III-B). The silicone's contact softness is not a
``HandSpec`` field: a hand-object contact takes the object's soft contact (its ``solref``
has priority, ``sim.scene``), which is where our objects carry their softness.

Motors: PWM-driven DC motors (004: "PWM targets"), modelled by ``sim.kit_motor`` as a
voltage source with back-EMF in front of the plant's current loop. Constants (not published
in 004; a 17 mm 12 V coreless motor class, our choice): K_t = K_e = 6.6 mNm/A, 12 V supply,
gear 100:1, 6 mm spool, and the winding resistance R = 8.7 Ohm / :data:`FORCE_SCALE`.
Encoders are relative (zero at power-on, the hand open), 12 bits per output turn.

Force calibration (issue 17): 004 publishes no force, but its hand "is based on our previous
design presented in [28]" with the same three motors and block and tackle, and [28]
(Hundhausen, Starke, Asfour, "A Soft Humanoid Hand with In-Finger Visual Perception", IROS
2020, abstract) measured "a grasp force of 31.8 +- 1.2 N" (:data:`KIT_GRASP_FORCE`). With
R = 8.7 Ohm (0.91 Nm, 152 N tendon pull at stall) our hand closed at 100 % PWM on a rigid
70 mm cylinder (the cola glass) with 150 N of total normal force, i.e. a two-sided squeeze of
75 N: 2.4x [28]. :data:`FORCE_SCALE` scales the stall torque (through R: the no-load speed
V / (K_e N) is unchanged) *and* the leaf springs (the tensions at which the joints reach their
stops) by the same factor, so the PWM that holds a free-hand position (004's f_p) and the
closing motion are those of before, and the grip at a given PWM is FORCE_SCALE of it
(docs/kit_hand.md, "The hand's force").

Sensors (per finger; models and noise in ``sim.kit_sensors``): barometers B_ProxL, B_ProxR,
B_DistJ, B_DistT [mbar], a Hall 3-D shear/normal force sensor [N], a proximity sensor 0..1,
a fingertip accelerometer (1.6 kHz) and joint angles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import sim.objects_kit  # noqa: F401  (the hand's object pack: 004 Fig. 4, registers itself)
from sim.hand_spec import (
    ActuationGroupSpec,
    FingerSensors,
    FingerSpec,
    HandSpec,
    JointSpec,
    MotorSpec,
    PhalanxSpec,
    TransmissionFriction,
)
from sim.hands.entry import HandEntry
from sim.objects import Grasp, get_object, object_names
from sim.softhand import _unit, _yaw_axes

if TYPE_CHECKING:
    from sim.kit_motor import PwmDrive
    from sim.kit_sensors import KitSensors
    from sim.plant import Plant

#: Spool radius at the gearbox output [m] (our choice).
SPOOL_RADIUS = 0.006
#: Tendon moment arms at MCP, PIP, DIP [m] (our choice, a human-sized finger).
C_MCP, C_PIP, C_DIP = 0.009, 0.007, 0.005
#: The KIT soft hand's grasp force [N]: [28] of 004 (Hundhausen et al. 2020, abstract:
#: 31.8 +- 1.2 N), the design 004's hand is based on (same motors and mechanism, §II-C).
KIT_GRASP_FORCE = 31.8
#: Scale of the motors' stall torque and the springs' tensions against our first choice
#: (152 N stall pull; MCP / PIP / DIP stops at 15 / 30 / 50 N) [-]: that hand squeezed a
#: rigid 70 mm cylinder at 100 % PWM with 150 N of total normal force (75 N a side), 2.4x
#: :data:`KIT_GRASP_FORCE`; 31.8 / 75 = 0.42 (docs/kit_hand.md, "The hand's force").
FORCE_SCALE = 0.42
#: Finger tendon tension at which MCP / PIP / DIP reach their limit [N] (progressive spring;
#: our first choice 15 / 30 / 50 N, scaled with the motors by FORCE_SCALE).
T_MCP, T_PIP, T_DIP = 15.0 * FORCE_SCALE, 30.0 * FORCE_SCALE, 50.0 * FORCE_SCALE
#: Joint upper limits MCP, PIP, DIP [rad].
HI_MCP, HI_PIP, HI_DIP = 1.4, 1.5, 1.1
#: The underactuation mechanism's force and excursion share per finger (3 fingers) [-].
MRL_SHARE = 1.0 / 3.0

#: Sliding friction of the fingers' silicone against the objects [-] (``HandSpec.skin_friction``;
#: a contact takes the larger of this and the object surface's). 004 §II-A: the bones "are
#: encased in soft silicone"; dry silicone on smooth glass, metal or paper is reported at
#: ~0.6-2, the human finger pad on glass at ~0.5-1.5. We take the low end, 0.6 (1.5x Table I's
#: mu 0.4): it holds the full metal bottle, and higher values raise eq 3's target on sliding
#: contacts, kp_s (1 - mu / mu_c), and with it the grip (measured 0.6 / 0.75 / 0.9:
#: docs/kit_hand.md, "The silicone skin's friction").
SKIN_FRICTION = 0.6

#: PWM driver constants (``sim.kit_motor``): supply [V], winding resistance [Ohm] (8.7 Ohm
#: our first choice, raised by 1 / FORCE_SCALE: a higher-resistance winding of the same motor,
#: the stall torque FORCE_SCALE x 0.91 Nm = 0.38 Nm, 64 N of tendon pull).
SUPPLY_VOLTAGE = 12.0
WINDING_RESISTANCE = 8.7 / FORCE_SCALE
TORQUE_CONSTANT = 0.0066
GEAR_RATIO = 100.0
STALL_CURRENT = SUPPLY_VOLTAGE / WINDING_RESISTANCE


def _motor(travel: float) -> MotorSpec:
    return MotorSpec(
        gear_ratio=GEAR_RATIO,
        torque_constant=TORQUE_CONSTANT,
        current_limit=STALL_CURRENT,
        rotor_inertia=1.0e-8,
        current_bandwidth=500.0,  # electrical time constant L/R ~ 0.3 ms
        encoder_bits=12,
        current_noise=0.005,
        range=(0.0, travel),
    )


def _flex(name: str, hi: float, c: float, t_limit: float) -> JointSpec:
    """Leaf-spring hinge: the free equilibrium c T / K reaches `hi` at T = `t_limit` [N]."""
    return JointSpec(
        name=name, kind="flex", range=(0.0, hi), stiffness=c * t_limit / hi, damping=0.004
    )


# (name, base position [m], yaw [rad], phalanx lengths [m], radius [m])
_FINGERS = (
    ("index", (0.105, 0.030, 0.0), 0.06, (0.044, 0.026, 0.024), 0.0095),
    ("middle", (0.108, 0.010, 0.0), 0.0, (0.048, 0.029, 0.025), 0.0095),
    ("ring", (0.105, -0.010, 0.0), -0.05, (0.045, 0.027, 0.024), 0.009),
    ("little", (0.098, -0.029, 0.0), -0.1, (0.036, 0.021, 0.021), 0.0085),
)
_JOINTS = (
    ("mcp", HI_MCP, C_MCP, T_MCP),
    ("pip", HI_PIP, C_PIP, T_PIP),
    ("dip", HI_DIP, C_DIP, T_DIP),
)


#: The thumb (hand frame): its base on the palm [m], the direction of the open thumb (already
#: opposed to the index and middle: out of the palm, leaning towards the fingers' side) and the
#: direction its pad faces, in which all three hinges (TM, MCP, IP) flex it [-]. 004 §II: one
#: motor drives the thumb, with no opposition degree of freedom named; eq 5 balances the thumb
#: against "the four opposing fingers". So the opposition is built into the thumb's mount and
#: the motor only flexes it towards the fingers (docs/kit_hand.md, "The thumb's opposition").
THUMB_BASE = (0.0, 0.03, 0.02)
THUMB_OPEN = (0.25, -0.2, 1.0)
THUMB_PAD = (1.0, 0.0, 0.0)
#: TM flexion range [rad] (the former opposition swing's range: the thumb's tendon statics,
#: hence the identified f_p, are unchanged).
THUMB_TM_RANGE = 1.462


def _thumb_axes() -> tuple[float, float, float, float, float, float]:
    """The thumb base frame's x (along the open thumb) and y axes in the hand frame (MJCF
    ``xyaxes``); its z (the pad) is :data:`THUMB_PAD` made orthogonal to x."""
    x = _unit(THUMB_OPEN)
    z = _unit(np.asarray(THUMB_PAD, dtype=float) - x * (x @ _unit(THUMB_PAD)))
    y = np.cross(z, x)
    return (float(x[0]), float(x[1]), float(x[2]), float(y[0]), float(y[1]), float(y[2]))


def _finger_coefficients(name: str, share: float = 1.0) -> dict[str, float]:
    return {f"{name}_{j}": c * share for j, _, c, _ in _JOINTS}


def kit_spec() -> HandSpec:
    """The KIT soft humanoid hand (right hand), validated."""
    fingers = []
    for name, pos, yaw, lengths, r in _FINGERS:
        joints = [_flex(f"{name}_{j}", hi, c, t) for j, hi, c, t in _JOINTS]
        masses = (0.012, 0.008, 0.008)
        phalanges = tuple(
            PhalanxSpec(length, r * (1.0 - 0.04 * i), m, (jt,))
            for i, (length, m, jt) in enumerate(zip(lengths, masses, joints, strict=True))
        )
        fingers.append(FingerSpec(name, pos, _yaw_axes(yaw), phalanges))
    tm_angle = THUMB_TM_RANGE
    tm = _flex("thumb_tm", tm_angle, 0.006, T_MCP)
    t_mcp = _flex("thumb_mcp", 1.0, C_MCP, T_MCP)
    t_ip = _flex("thumb_ip", 1.2, C_PIP, T_PIP)
    thumb = FingerSpec(
        "thumb",
        THUMB_BASE,
        _thumb_axes(),
        (
            PhalanxSpec(0.045, 0.011, 0.025, (tm,)),
            PhalanxSpec(0.035, 0.0105, 0.012, (t_mcp,)),
            PhalanxSpec(0.030, 0.010, 0.010, (t_ip,)),
        ),
    )
    thumb_c = {"thumb_tm": 0.006, "thumb_mcp": C_MCP, "thumb_ip": C_PIP}
    finger_travel = (C_MCP * HI_MCP + C_PIP * HI_PIP + C_DIP * HI_DIP) / SPOOL_RADIUS
    thumb_travel = (0.006 * tm_angle + C_MCP * 1.0 + C_PIP * 1.2) / SPOOL_RADIUS

    def group(name: str, coefficients: dict[str, float], travel: float) -> ActuationGroupSpec:
        return ActuationGroupSpec(
            name=name,
            motor=_motor(travel + 1.5),  # + tendon stretch at stall and a margin
            spool_radius=SPOOL_RADIUS,
            coefficients=coefficients,
            tendon_stiffness=20000.0,
            tendon_damping=0.0,
            friction=TransmissionFriction(
                n_close=0.05, n_open=0.05, coulomb=0.002, viscous_close=0.002, viscous_open=0.002
            ),
        )

    mrl: dict[str, float] = {}
    for f in ("middle", "ring", "little"):
        mrl.update(_finger_coefficients(f, MRL_SHARE))
    actuation = (
        group("thumb", thumb_c, thumb_travel),
        group("index", _finger_coefficients("index"), finger_travel),
        group("mrl", mrl, finger_travel),
    )
    all_fingers = ("thumb", "index", "middle", "ring", "little")
    spec = HandSpec(
        name="kit_soft",
        palm_half_size=(0.0525, 0.045, 0.02),
        palm_center=(0.0525, 0.0, 0.0),
        palm_mass=0.35,
        fingers=(thumb, *fingers),
        actuation=actuation,
        sensors=FingerSensors(ft=(), fsr=(), accelerometer=all_fingers, accel_range=8 * 9.81),
        friction=1.0,
        skin_friction=SKIN_FRICTION,
    )
    spec.validate()
    return spec


def kit_sensors(plant: Plant) -> KitSensors:
    """The KIT finger sensors of `plant` (noise seeded by the scene's seed)."""
    from sim.kit_sensors import KitSensors  # lazy: sim.kit_sensors imports the plant

    return KitSensors(plant, plant.config.seed)


def pwm_drive(plant: Plant) -> PwmDrive:
    """The PWM H-bridge with back-EMF in front of `plant`'s current loop."""
    from sim.kit_motor import PwmDrive  # lazy: sim.kit_motor imports this module

    return PwmDrive(plant)


#: The KIT hand's side grasps are taken this far below the object's centre [m] ...
KIT_SIDE_DZ = -0.02
#: ... for side-grasped objects whose rest height (half their height) is in this range [m].
#: Measured with the former thumb, whose opposition swung with its flexion and so came down
#: on the top edge of objects shorter than ~15 cm at their own pose (empty can: thumb
#: proximal phalanx 5.7 N, can on the table 6.2 N for a 13 g can, dropped in the lift); 2 cm
#: lower it met the back face. Kept with the opposed thumb (:data:`THUMB_OPEN`): its pad then
#: presses below the object's centre of mass (docs/kit_hand.md, "Grasp poses").
KIT_SIDE_REST = (0.05, 0.075)


def kit_grasps() -> dict[str, Grasp]:
    """The KIT hand's own grasp poses (``HandEntry.grasps``): the side grasps of objects of
    medium height (:data:`KIT_SIDE_REST`) lowered by :data:`KIT_SIDE_DZ`; measured on the
    empty can and the mug (docs/kit_hand.md)."""
    lo, hi = KIT_SIDE_REST
    out = {}
    for name in object_names():
        spec = get_object(name)
        g = spec.grasp
        if g.kind == "side" and spec.chain == 1 and lo <= spec.rest_height <= hi:
            out[name] = Grasp("side", dx=g.dx, dz=g.dz + KIT_SIDE_DZ)
    return out


HAND = HandEntry(
    name="kit_soft",
    description="KIT soft humanoid hand: 14 joints, 3 PWM motors (thumb, index, middle+ring+"
    "little through an underactuation mechanism), barometer/Hall/proximity/accelerometer "
    "fingers (004)",
    build_spec=kit_spec,
    default_controller="grasp_phases",
    grasps=kit_grasps(),
    sensors=kit_sensors,
    drive=pwm_drive,
)
