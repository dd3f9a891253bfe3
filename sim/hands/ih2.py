"""The IH2 Azzurra (Prensilia) as data: 11 joints, 5 motors (002 §III-A; REFERENCE G).

Motors (actuation groups, in this order): thumb flexion/extension, index, middle,
ring + little (one slider for both), thumb ab/adduction. Each long finger has two phalanges
(MCP and PIP; the distal phalanx is fused to the middle one) flexed by a cable from a slider in
the palm and extended by torsion springs in the joints. The slider position relates to the
joint angles through the joint pulley radii (002 eq 7)::

    x = r_mcp (q_mcp - q0_mcp) + r_pip (q_pip - q0_pip)        (q0 = 0)

which is exactly our tension-only tendon ``L = r q_m - sum c_i q_i`` with c = (r_mcp, r_pip)
and the slider drive as a spool of radius ``SLIDER_RADIUS`` at the gearbox output. The
ring and little fingers share one cable (adaptive between them). The thumb's ab/adduction
(the TM joint, driven through a universal joint in the real hand) is modelled the same way,
a cable on the opposition hinge against its spring: a simplification (our choice).

Sizes: a human-sized hand, 640 g (002 §III-A); palm and long-finger bases as the SoftHand's so
the arm's grasp poses carry over, the thumb's base moved towards the fingers and into the palm
(``THUMB_BASE``) so that its pad opposes the index's across the 35 mm ball. Closing order: the
thumb A/A swings into opposition first, the F/E motors close ``FE_CLOSE_DELAY`` after it
(``ActuationGroupSpec.close_delay``), as 002 presets the A/A before a grasp. Skin: a silicone
cosmetic glove (``SKIN_FRICTION``). Motor constants are not published in 002: a small DC motor with
a 0.4 Nm holding torque at the slider drive (our choice, giving ~40 N cable tension and a few
newtons per fingertip). Sensors: FSRs on thumb and index pads (002: 0-20 N, 0.2 N); the
dorsal accelerometers of the simulated hands are kept for the vibrotactile feedback (not in
002).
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
from sim.hands.two_link import flex_joint, two_link_fingers
from sim.objects import Grasp
from sim.sensors import SlidingFsr, SlidingFsrParams
from sim.softhand import _thumb_frame

if TYPE_CHECKING:
    from sim.plant import Plant
    from sim.sensors import SensorFrame

#: Effective radius of the slider drive at the gearbox output [m] (our choice).
SLIDER_RADIUS = 0.01
#: Joint pulley radii r_mcp, r_pip [m] (002 eq 7; values our choice).
R_MCP, R_PIP = 0.008, 0.006
#: Free-finger cable tension at which the MCP / PIP reach their upper limit [N].
T_MCP, T_PIP = 8.0, 14.0


def _motor(travel: float) -> MotorSpec:
    """A small DC motor: 0.4 Nm holding torque at the output, `travel` [rad] of slider drive."""
    return MotorSpec(
        gear_ratio=64.0,
        torque_constant=0.0055,
        current_limit=0.4 / (64.0 * 0.0055),
        rotor_inertia=5.0e-8,
        current_bandwidth=200.0,
        encoder_bits=8,  # 002: 0 open ... 255 closed
        current_noise=0.005,
        range=(0.0, travel),
    )


# (name, base position [m], yaw [rad], proximal / distal lengths [m], radius [m])
_FINGERS = (
    ("index", (0.113, 0.0315, 0.0), 0.08, (0.048, 0.050), 0.009),
    ("middle", (0.115, 0.0105, 0.0), 0.0, (0.052, 0.055), 0.009),
    ("ring", (0.112, -0.0105, 0.0), -0.06, (0.048, 0.050), 0.0085),
    ("little", (0.105, -0.0315, 0.0), -0.12, (0.040, 0.040), 0.008),
)
_MCP_HI, _PIP_HI = 1.45, 1.6
#: Thumb base (TM joint) in the hand frame [m]: the SoftHand's (0.025, 0.035, 0.02) moved
#: 3 cm along the palm towards the fingers and 1 cm into it, where a human-sized hand's
#: thenar eminence puts it, so the thumb and index pads face each other across the 35 mm
#: ball (docs/ih2.md, *35 mm ball*: from the SoftHand's base they oppose only at gaps of
#: 65 mm and more).
THUMB_BASE = (0.055, 0.035, 0.01)
#: The F/E motors' closing delay [s] (``ActuationGroupSpec.close_delay``; the thumb A/A has
#: none): the thumb swings into opposition first (the position controller closes a motor in
#: 1 / closure_rate = 0.4 s), then the fingers and the thumb's phalanges close onto the
#: object, in the order of 002 §IV (the A/A preset, then the grasp). With the fingers first
#: the thumb came down onto the mug's rim and pressed it with its middle phalanx; with the A/A
#: first its tip opposes the fingers on the mug's body (docs/ih2.md, *The mug after the lift*).
FE_CLOSE_DELAY = 0.4
#: Sliding friction of the hand's skin against the objects [-] (``HandSpec.skin_friction``; a
#: contact takes the larger of this and the object surface's): the IH2 is worn under a
#: silicone cosmetic glove, which 002 simulates on the thumb and index with a silicone cover
#: (§III-A, Fig. 5); 1.0 lies within dry silicone's ~0.6-2 on smooth glass, metal or ceramic
#: (docs/kit_hand.md). Without it the mug's ceramic (0.6) governs and the ih2_force_slip grip
#: loses the mug after the lift (docs/ih2.md, *The mug after the lift*). The ih2-slip rig
#: sets its own objects' pad friction (0.6, from the Table II grips' human safety margin:
#: ``server.experiments.ih2_slip.set_object_friction``).
SKIN_FRICTION = 1.0


def ih2_spec() -> HandSpec:
    """The IH2 Azzurra description (right hand), validated."""
    fingers = two_link_fingers(_FINGERS, (_MCP_HI, R_MCP, T_MCP), (_PIP_HI, R_PIP, T_PIP))
    thumb_xyaxes, tm_axis, tm_angle = _thumb_frame()
    tm = replace(flex_joint("thumb_tm", tm_angle, 0.006, 6.0), axis=tm_axis)
    t_mcp = flex_joint("thumb_mcp", 1.0, R_MCP, T_MCP)
    t_ip = flex_joint("thumb_ip", 1.2, R_PIP, T_PIP)
    thumb = FingerSpec(
        "thumb",
        THUMB_BASE,
        thumb_xyaxes,
        (
            PhalanxSpec(0.045, 0.011, 0.025, (tm,)),
            PhalanxSpec(0.035, 0.010, 0.015, (t_mcp,)),
            PhalanxSpec(0.030, 0.0095, 0.012, (t_ip,)),
        ),
    )
    travel = (R_MCP * _MCP_HI + R_PIP * _PIP_HI) / SLIDER_RADIUS + 0.6

    def group(name: str, coefficients: dict[str, float], span: float) -> ActuationGroupSpec:
        return ActuationGroupSpec(
            name=name,
            motor=_motor(span),
            spool_radius=SLIDER_RADIUS,
            coefficients=coefficients,
            tendon_stiffness=4000.0,
            tendon_damping=0.0,
            friction=TransmissionFriction(),
        )

    def fe(*names: str) -> dict[str, float]:
        return {k: v for n in names for k, v in ((f"{n}_mcp", R_MCP), (f"{n}_pip", R_PIP))}

    actuation = (
        *(
            replace(g, close_delay=FE_CLOSE_DELAY)
            for g in (
                group("thumb_fe", {"thumb_mcp": R_MCP, "thumb_ip": R_PIP}, travel),
                group("index_fe", fe("index"), travel),
                group("middle_fe", fe("middle"), travel),
                group("ring_little_fe", fe("ring", "little"), 2.0 * travel),
            )
        ),
        group("thumb_aa", {"thumb_tm": 0.006}, 0.006 * tm_angle / SLIDER_RADIUS + 0.4),
    )
    spec = HandSpec(
        name="ih2",
        palm_half_size=(0.0575, 0.045, 0.02),
        palm_center=(0.0575, 0.0, 0.0),
        palm_mass=0.45,
        fingers=(thumb, *fingers),
        actuation=actuation,
        sensors=FingerSensors(
            ft=(),
            fsr=("thumb", "index"),
            accelerometer=("thumb", "index", "middle", "ring", "little"),
        ),
        skin_friction=SKIN_FRICTION,
    )
    spec.validate()
    return spec


#: The IH2's grasp poses (``HandEntry.grasps``; 003's hand, of the same palm, fingers and
#: thumb base, uses them too).
GRASPS: dict[str, Grasp] = {
    # the soft ball from above needs the palm 3 cm further back and 1 cm lower than the
    # SoftHand's pose: the long two-phalanx fingers otherwise push it off the table
    # (measured: with the object's own pose the ball falls; with this one it is lifted 15 cm)
    "soft_ball": Grasp("top", dx=-0.07, dz=-0.01),
    # the mug from the side with the palm 2 cm closer and 1.5 cm further past it than the
    # object's own pose: the opposed thumb's tip then meets the mug's body across from the
    # four fingertips (with the object's pose the fingers hook the handle and drag the mug
    # 7 cm along the palm; docs/ih2.md, *The moved thumb*, *The mug after the lift*)
    "mug": Grasp("side", dx=-0.045, dy=-0.02),
}

HAND = HandEntry(
    name="ih2",
    description="IH2 Azzurra: 11 joints, 5 motors (thumb F/E, index, middle, ring+little, "
    "thumb A/A), two-phalanx cable fingers, FSR thumb/index (002)",
    build_spec=ih2_spec,
    default_controller="position",
    grasps=GRASPS,
    sensors=lambda plant: PadSensors(plant),
)


# ---------------------------------------------------------------- sensors as 002 reads them
#: Slider encoder counts over each motor's travel (002 §III-A: 0 open ... 255 closed).
SLIDER_COUNTS = 255


def slider_counts(angle: float, travel: float) -> int:
    """Encoder reading [count] (0 open ... 255 closed) of a slider at output-shaft `angle`
    [rad] of a motor with `travel` [rad] (its ``MotorSpec.range`` span)."""
    return round(SLIDER_COUNTS * min(max(angle / travel, 0.0), 1.0))


#: FSR chain of 002 §II-B: an Interlink FSR 400 in a Wheatstone bridge of three nominal
#: R0 resistors, a TL074 differential amplifier of nominal gain 2. Numbers are our choice
#: (the FSR 400 datasheet's ~1/F conductance: ~10 kOhm at 1 N).
FSR_R0 = 10.0e3  # bridge resistors [Ohm]
FSR_RK = 10.0e3  # FSR resistance x force, R_s = RK / F [Ohm N]
FSR_R_OPEN = 1.0e6  # unloaded FSR [Ohm]
FSR_SUPPLY = 5.0  # bridge excitation [V]
FSR_GAIN = 2.0  # amplifier gain [-] (002: nominal 2, "empirically determined")


def fsr_voltage(force: float, gain: float = FSR_GAIN) -> float:
    """Amplified bridge voltage [V] at normal `force` [N]: R_s = min(RK / F, R_open),
    V = G V_s (R0 / (R0 + R_s) - 1/2)."""
    r_s = FSR_R_OPEN if force <= FSR_RK / FSR_R_OPEN else FSR_RK / force
    return gain * FSR_SUPPLY * (FSR_R0 / (FSR_R0 + r_s) - 0.5)


def fsr_force(voltage: float, gain: float = FSR_GAIN) -> float:
    """The static calibration (002 §III-A, voltage -> force [N]): the inverse of
    :func:`fsr_voltage` with the calibrated `gain`; 0 at or below the unloaded voltage."""
    ratio = voltage / (gain * FSR_SUPPLY) + 0.5  # R0 / (R0 + R_s)
    if ratio <= FSR_R0 / (FSR_R0 + FSR_R_OPEN) or ratio <= 0.0:
        return 0.0
    r_s = FSR_R0 * (1.0 / min(ratio, 1.0 - 1e-12) - 1.0)
    return 0.0 if r_s >= FSR_R_OPEN * (1.0 - 1e-9) else FSR_RK / r_s


# ---------------------------------------------------------------- the FSR pads sliding
#: The thumb and index pads' FSR under silicone (docs/ih2.md, *The FSR under sliding*).
PAD_FSR = SlidingFsrParams()


def contact_slip_speeds(plant: Plant, geoms: Mapping[str, int]) -> dict[str, float]:
    """Slip speed [m/s] of each geom's most loaded contact now (0 if it touches nothing), by
    name: the tangential relative velocity of the two contact frames, from the solver's
    contact rows (elliptic cones: normal, then the two tangential rows). One pass over the
    contact list in plain Python (a few contacts: cheaper than numpy)."""
    d = plant.data
    out = dict.fromkeys(geoms, 0.0)
    n = d.ncon
    if not n:
        return out
    name_of = {g: k for k, g in geoms.items()}
    best: dict[str, tuple[float, int]] = {}
    pairs = d.contact.geom[:n].tolist()
    adrs = d.contact.efc_address[:n].tolist()
    efc = d.efc_force
    for (g1, g2), a in zip(pairs, adrs, strict=True):
        k = name_of.get(g1) or name_of.get(g2)
        if k is None or a < 0:
            continue
        fn = abs(float(efc[a]))
        cur = best.get(k)
        if cur is None or fn >= cur[0]:
            best[k] = (fn, a)
    vel = d.efc_vel
    for k, (_, a) in best.items():
        out[k] = math.hypot(float(vel[a + 1]), float(vel[a + 2]))
    return out


class PadSensors:
    """The IH2's thumb and index FSRs as sliding-sensitive pads (``sim.hand_extensions.PadFsr``):
    each reads its pad's ``touch`` force through :class:`~sim.sensors.SlidingFsr`, driven by
    the slip speed of the fingertip's most loaded contact. No ``ControlFrame.extra``
    channels; :attr:`slip_speed` keeps the last speeds for plots and tests.

    Args:
        plant: The built plant (its model, data, the hand's FSR range and resolution).
        params: The pads' coefficients.
    """

    def __init__(self, plant: Plant, params: SlidingFsrParams = PAD_FSR) -> None:
        self.plant = plant
        s = plant.hand.sensors
        seed = plant.config.seed
        rng = np.random.default_rng(None if seed is None else (int(seed), 16))
        self.pads = {
            f: SlidingFsr(params, s.fsr_range, s.fsr_threshold, s.fsr_resolution, rng)
            for f in s.fsr
        }
        self._geom = {f: int(plant.model.geom(f"{f}_tip_g").id) for f in s.fsr}
        self.slip_speed: dict[str, float] = {f: 0.0 for f in s.fsr}
        """Slip speed [m/s] of each pad's contact at the last read."""
        self._last: tuple[float, dict[str, float]] | None = None

    @property
    def channels(self) -> Mapping[str, str]:
        return {}

    def reset(self) -> None:
        for pad in self.pads.values():
            pad.reset()
        self.slip_speed = {f: 0.0 for f in self.pads}
        self._last = None

    def read_extra(self, frame: SensorFrame) -> Mapping[str, np.ndarray]:
        return {}

    def read_fsr(self, touch: Mapping[str, float]) -> dict[str, float]:
        """The readings [N] for the pads' `touch` forces [N]; once per simulated instant (a
        second read at the same time returns the first's readings)."""
        t = self.plant.time
        if self._last is not None and self._last[0] == t:
            return dict(self._last[1])
        period = self.plant.substeps * self.plant.dt
        dt = period if self._last is None else t - self._last[0]
        if not 0.0 < dt <= 1.0:  # the time went back (a restored state) or jumped: one tick
            dt = period
        self.slip_speed = contact_slip_speeds(self.plant, self._geom)
        out = {f: pad.read(touch[f], self.slip_speed[f], dt) for f, pad in self.pads.items()}
        self._last = (t, out)
        return dict(out)
