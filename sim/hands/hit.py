"""003's dexterous prosthetic hand (Zhang et al. 2023, §II; its ref [50]) as data: 11 joints,
6 motors, a three-axis tactile sensor on every fingertip.

003 §II: "five-module fingers, each of which has two links. Both joints of the module finger
are driven through one motor with cables, and there is one additional motor to drive thumb
abduction/adduction. The maximum fingertip grasping force and joint rotation velocity are 12 N
and 80 deg/s". Motors (actuation groups, in this order): ``thumb_fe``, ``thumb_aa``,
``index_fe``, ``middle_fe``, ``ring_fe``, ``little_fe``; the names carry the finger words the
sensorimotor controller maps (``controllers.sensorimotor.motor_fingers``: ``thumb_aa`` is the
abduction motor, position only).

Each finger's two joints (MCP, PIP; thumb MCP, IP) are flexed by one cable from its motor's
spool (our tension-only tendon ``L = r q_m - sum c_i q_i`` with c = (``R_MCP``, ``R_PIP``))
and extended by springs in the joints; the thumb's ab/adduction (its TM joint) is a cable on
the opposition hinge against its spring, as the IH2's (``sim.hands.ih2``).

What is ours (003 publishes none of it): the sizes, an adult prosthetic hand of the IH2's
proportions (palm, finger lengths and bases, the thumb's base, :data:`FINGERS`), so the
console's grasp poses of the IH2 carry over; the motor constants; the cable radii. The two
numbers 003 gives are calibrated on this model: each finger motor's stall torque makes the
blocked fingertip press :data:`TIP_FORCE_MAX` (``STALL_TORQUE``, measured in
tests/sim/test_hit_hand.py), and the transmission's viscous loss (a DC motor's back-EMF under
a voltage-limited driver) limits the free fingers to :data:`JOINT_SPEED`.

Sensors: 003's fingertip three-axis tactile array (normal and shear force of "the tactile unit
with the maximum normal force", Table I) is the platform's F/T fingertip with intrinsic
contact sensing on all five tips (``FingerSensors.ft``; ``ControlFrame.tip_contact``: ``fn``,
``ft``); its 20 N / 10 N range and 0.05 N resolution are not modelled (the F/T fingertip has
no range, docs/hit_hand.md, "Platform gaps"). The dorsal accelerometers of the simulated hands
are kept for the vibrotactile feedback (not in 003).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from sim.hand_spec import (
    ActuationGroupSpec,
    FingerSensors,
    FingerSpec,
    HandSpec,
    MotorSpec,
    PhalanxSpec,
    TransmissionFriction,
)
from sim.hands.entry import HandEntry
from sim.hands.ih2 import GRASPS as IH2_GRASPS
from sim.hands.two_link import flex_joint, two_link_fingers
from sim.objects import Grasp
from sim.softhand import _thumb_frame

if TYPE_CHECKING:  # the plant builds the sensors; not imported at run time
    from sim.plant import Plant
    from sim.sensors import SensorFrame

#: Maximum fingertip grasping force [N] (003 §II, from its ref [50]).
TIP_FORCE_MAX = 12.0
#: Joint rotation velocity [rad/s] (003 §II, from its ref [50]: 80 deg/s).
JOINT_SPEED = math.radians(80.0)

#: Spool radius at the gearbox output [m] (ours): 4 mm puts the free fingertip's travel at
#: ~44 mm per radian of the motor by the statics (the springs share the cable's pull), near
#: the sensorimotor controller's default ``tip_radius`` 40 mm/rad (eq 8's x in mm); measured
#: over a free close from the home pose 28 mm/rad (docs/hit_hand.md, "Tip travel").
SPOOL_RADIUS = 0.004
#: Cable moment arms at the MCP and PIP (thumb: MCP and IP) [m] (ours, as the IH2's).
R_MCP, R_PIP = 0.008, 0.006
#: Free-finger cable tension at which the MCP / PIP reach their upper limit [N] (ours, as the
#: IH2's: the springs that extend the finger).
T_MCP, T_PIP = 8.0, 14.0
#: Joint upper limits MCP, PIP [rad] (ours).
MCP_HI, PIP_HI = 1.45, 1.6
#: Thumb MCP / IP upper limits [rad] (ours).
THUMB_MCP_HI, THUMB_IP_HI = 1.0, 1.2
#: Moment arm of the thumb's ab/adduction cable on the TM hinge [m] (ours, as the IH2's).
R_TM = 0.006

# (name, base position [m], yaw [rad], proximal / distal lengths [m], radius [m]): the IH2's
# long fingers (sim/hands/ih2.py), an adult hand.
FINGERS = (
    ("index", (0.113, 0.0315, 0.0), 0.08, (0.048, 0.050), 0.009),
    ("middle", (0.115, 0.0105, 0.0), 0.0, (0.052, 0.055), 0.009),
    ("ring", (0.112, -0.0105, 0.0), -0.06, (0.048, 0.050), 0.0085),
    ("little", (0.105, -0.0315, 0.0), -0.12, (0.040, 0.040), 0.008),
)
#: Thumb base (TM joint) in the hand frame [m]: the IH2's, where its pad opposes the index's.
THUMB_BASE = (0.055, 0.035, 0.01)
#: Thumb phalanges (length, radius, mass) [m, m, kg]: TM link, proximal, distal.
THUMB_LINKS = ((0.045, 0.011, 0.025), (0.035, 0.010, 0.015), (0.030, 0.0095, 0.012))

#: Gearbox reduction N [-] and torque constant K_t [Nm/A] of each motor (ours: a 10 mm
#: coreless DC motor class with a 100:1 planetary gearbox).
GEAR_RATIO, TORQUE_CONSTANT = 100.0, 0.0055
#: Stall torque at each motor's output [Nm] (the current limit's N K_t I_max): each flexion
#: motor's calibrated so its blocked fingertip presses TIP_FORCE_MAX (docs/hit_hand.md, "Tip
#: force"; measured by tests/sim/test_hit_hand.py; the shorter thumb and little finger need
#: less). The thumb A/A: ours; at 0.15 Nm the mug, pushed onto the thumb's proximal phalanx
#: by the four fingers, back-drove it out of opposition (1.4 -> 0.2 rad at the motor within
#: 2 s of the protocol's end; docs/hit_hand.md, "The mug").
STALL_TORQUE = {
    "thumb_fe": 0.2106,
    "thumb_aa": 0.45,
    "index_fe": 0.3192,
    "middle_fe": 0.3422,
    "ring_fe": 0.3184,
    "little_fe": 0.2723,
}
#: The joints' no-load speed over the joint speed 003 gives [-] (ours, calibrated): the
#: springs that extend the fingers load the motor and the cable's pull is split unevenly, so
#: this could have had to exceed 1; at 1.0 the free joints measure MCP 82-85, PIP 76-79 deg/s
#: (docs/hit_hand.md, "Speed").
SPEED_MARGIN = 1.0


def no_load_speed(coefficients: dict[str, float]) -> float:
    """The motor's no-load output speed [rad/s]: every joint of its cable at JOINT_SPEED
    times SPEED_MARGIN, the cable paid in at r_spool w = sum_i c_i q_i'."""
    return JOINT_SPEED * SPEED_MARGIN * sum(coefficients.values()) / SPOOL_RADIUS


#: Load-dependent Coulomb coefficient of every transmission, closing and opening [-] (ours:
#: a cable over pulleys, lower than the SoftHand's 0.25 / 0.35 tendon sheath, 001 eq 9).
LOAD_FRICTION = 0.1
#: The F/E motors close this long after the thumb A/A [s] (``ActuationGroupSpec.close_delay``),
#: the IH2's closing order: the thumb swings into opposition first.
FE_CLOSE_DELAY = 0.4


def _motor(travel: float, stall_torque: float) -> MotorSpec:
    """A small DC gearmotor with `stall_torque` [Nm] at the output and `travel` [rad]."""
    return MotorSpec(
        gear_ratio=GEAR_RATIO,
        torque_constant=TORQUE_CONSTANT,
        current_limit=stall_torque / (GEAR_RATIO * TORQUE_CONSTANT),
        rotor_inertia=1.0e-8,
        current_bandwidth=500.0,
        encoder_bits=12,
        current_noise=0.005,
        range=(0.0, travel),
    )


def hit_spec() -> HandSpec:
    """003's dexterous prosthetic hand (right hand), validated."""
    fingers = two_link_fingers(FINGERS, (MCP_HI, R_MCP, T_MCP), (PIP_HI, R_PIP, T_PIP))
    thumb_xyaxes, tm_axis, tm_angle = _thumb_frame()
    tm = replace(flex_joint("thumb_tm", tm_angle, R_TM, 6.0), axis=tm_axis)
    t_mcp = flex_joint("thumb_mcp", THUMB_MCP_HI, R_MCP, T_MCP)
    t_ip = flex_joint("thumb_ip", THUMB_IP_HI, R_PIP, T_PIP)
    (a, b, c) = THUMB_LINKS
    thumb = FingerSpec(
        "thumb",
        THUMB_BASE,
        thumb_xyaxes,
        (PhalanxSpec(*a, (tm,)), PhalanxSpec(*b, (t_mcp,)), PhalanxSpec(*c, (t_ip,))),
    )
    # the cable's excursion over the joints' travel, plus its stretch at stall and a margin
    travel = (R_MCP * MCP_HI + R_PIP * PIP_HI) / SPOOL_RADIUS + 1.5
    thumb_travel = (R_MCP * THUMB_MCP_HI + R_PIP * THUMB_IP_HI) / SPOOL_RADIUS + 1.5
    aa_travel = R_TM * tm_angle / SPOOL_RADIUS + 1.0

    def group(name: str, coefficients: dict[str, float], span: float) -> ActuationGroupSpec:
        # a DC motor's speed-torque line: its back-EMF is a viscous loss of slope
        # stall torque / no-load speed at the output (N^2 K_t K_e / R, the gearbox lumped in)
        viscous = STALL_TORQUE[name] / no_load_speed(coefficients)
        return ActuationGroupSpec(
            name=name,
            motor=_motor(span, STALL_TORQUE[name]),
            spool_radius=SPOOL_RADIUS,
            coefficients=coefficients,
            tendon_stiffness=40000.0,
            tendon_damping=0.0,
            friction=TransmissionFriction(
                n_close=LOAD_FRICTION,
                n_open=LOAD_FRICTION,
                viscous_close=viscous,
                viscous_open=viscous,
            ),
            close_delay=0.0 if name == "thumb_aa" else FE_CLOSE_DELAY,
        )

    def fe(name: str) -> dict[str, float]:
        return {f"{name}_mcp": R_MCP, f"{name}_pip": R_PIP}

    actuation = (
        group("thumb_fe", {"thumb_mcp": R_MCP, "thumb_ip": R_PIP}, thumb_travel),
        group("thumb_aa", {"thumb_tm": R_TM}, aa_travel),
        *(group(f"{n}_fe", fe(n), travel) for n in ("index", "middle", "ring", "little")),
    )
    all_fingers = ("thumb", "index", "middle", "ring", "little")
    spec = HandSpec(
        name="hit_dexterous",
        palm_half_size=(0.0575, 0.045, 0.02),
        palm_center=(0.0575, 0.0, 0.0),
        palm_mass=0.40,
        fingers=(thumb, *fingers),
        actuation=actuation,
        sensors=FingerSensors(ft=all_fingers, fsr=(), accelerometer=all_fingers),
    )
    spec.validate()
    return spec


#: The joints of ``ControlFrame.extra["joint_angle"]``, row per finger (the sensorimotor
#: controller's ``FINGERS`` order), columns (proximal, distal) flexion.
JOINT_ROWS = (
    ("thumb_mcp", "thumb_ip"),
    ("index_mcp", "index_pip"),
    ("middle_mcp", "middle_pip"),
    ("ring_mcp", "ring_pip"),
    ("little_mcp", "little_pip"),
)


class JointSensors:
    """The fingers' joint angle sensors (``sim.hand_extensions.HandSensors``): channel
    ``joint_angle`` (5, 2) [rad], rows :data:`JOINT_ROWS` (thumb MCP, IP; each long finger's
    MCP, PIP), flexion positive from the extended finger; the thumb's TM (ab/adduction) is
    its motor's. What eq 8 of the sensorimotor controller reads as the fingertip's travel
    (through the motor angle it would read the cable's stretch: docs/hit_hand.md).

    003 names no joint sensor of its hand; ours: a joint angle sensor (a Hall or
    potentiometer in each joint, as prosthetic fingers carry) of 12 bits per revolution,
    noise-free.

    Args:
        plant: The built plant of :func:`hit_spec`.
    """

    #: Resolution of each joint angle [rad] (12 bits per revolution).
    STEP = 2.0 * math.pi / 4096

    def __init__(self, plant: Plant) -> None:
        m = plant.model
        self._data = plant.data
        self._adr = np.array(
            [[int(m.jnt_qposadr[m.joint(j).id]) for j in row] for row in JOINT_ROWS]
        )

    @property
    def channels(self) -> Mapping[str, str]:
        return {"joint_angle": "rad"}

    def reset(self) -> None:
        """No state."""

    def read_extra(self, frame: SensorFrame) -> Mapping[str, np.ndarray]:
        q = self._data.qpos[self._adr]
        return {"joint_angle": np.round(q / self.STEP) * self.STEP}


#: 003's hand's own grasp poses: the IH2's (the same palm, fingers and thumb base:
#: ``sim.hands.ih2.GRASPS``, the mug and the soft ball), and two found by sweeps under the
#: sensorimotor controller (docs/hit_hand.md, "Grasp poses"). The paper cup's (tripod): the
#: palm 1.5 cm further out than the library's side pose (dy +0.015) and 1 cm less far past
#: the cup (dx -0.045 instead of -0.055), so that the thumb's, the index's and the middle
#: finger's tips close on the cup and the palm does not touch it. The orange's (power, sm03e):
#: from above, the TCP 9.5 cm short of the fruit's centre and 1 cm below its top (``dz`` 1.5
#: cm under the top pose's 5 mm clearance), so that the long fingers curl down its far side
#: and the thumb's tip closes on it below the equator; sm03d's top poses 7-8 cm short held it
#: by its top and the library's side pose pushed it away: neither lifted it. Measured: M3 9 of
#: 10 seeds lifted, held and replaced, M1 0 of 10.
GRASPS: dict[str, Grasp] = {
    **IH2_GRASPS,
    "paper_cup": Grasp("side", dx=-0.045, dy=0.015, dz=0.005),
    "orange": Grasp("top", dx=-0.095, dz=-0.015),
}

HAND = HandEntry(
    name="hit_dexterous",
    description="003's dexterous prosthetic hand: 11 joints, 6 motors (five two-link cable "
    "fingers, one motor each, + thumb A/A), three-axis tactile fingertips, 12 N, 80 deg/s (003)",
    build_spec=hit_spec,
    default_controller="sensorimotor",
    grasps=GRASPS,
    # eq 8's x: the tip's travel per motor radian once the cable is taken up (the statics'
    # ~44 mm/rad; SPOOL_RADIUS), not the controller's generic 40
    controller_params={"sensorimotor": {"tip_radius": 44.0, "contact_margin": 2.0}},
    sensors=JointSensors,
)
