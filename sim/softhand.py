"""The Pisa/IIT SoftHand-like hand as data (REFERENCE A; 001 §2; 000 §III-A).

19 elastic hinge joints (abduction + MCP + PIP + DIP on each long finger; CMC, MCP and IP on
the thumb), one motor (84:1, 12-bit encoder) and one tendon through all joints: the adaptive
synergy. Sizes follow the paper: 23.5 cm wrist to middle tip, 4 cm thick palm, ~9 cm wide.

Design of the synergy (our choice, documented in docs/model.md):

* every flexion joint has moment arm c_i and ligament stiffness K_i with
  c_i / K_i = range_i / T_i: a free joint sits at q_i = c_i T / K_i and reaches its limit at
  tension T_i; proximal joints lead (T_mcp < T_pip < T_dip = ``T_FULL``), so the free hand
  sweeps open -> wrap -> fist along one synergy;
* abduction joints have small moment arms of the sign that adducts the fingers on closure.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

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

#: Free-hand tendon tension at which all flexion joints reach their upper limit [N].
T_FULL = 24.0

#: Motor of the SoftHand: 6 W Maxon RE-max21, 84:1, 12-bit magnetic encoder (001 §2).
#: K_t and J_m are nominal RE-max21 catalogue magnitudes (our choice); the current limit is set
#: so that the output holding torque is the paper's 2 Nm.
SOFTHAND_MOTOR = MotorSpec(
    gear_ratio=84.0,
    torque_constant=0.011,
    current_limit=2.0 / (84.0 * 0.011),
    rotor_inertia=1.0e-7,
    current_bandwidth=200.0,
    encoder_bits=12,
    current_noise=0.01,
    range=(0.0, 5.5),
)

#: Effective spool radius at the gearbox output [m] (our choice: full closure in ~4.5 rad).
SPOOL_RADIUS = 0.03

# (name, base position [m], yaw of the finger base [rad], segment lengths [m], abd coefficient [m])
_LONG_FINGERS = (
    ("index", (0.113, 0.0315, 0.0), 0.08, (0.047, 0.029, 0.025), -0.0010),
    ("middle", (0.115, 0.0105, 0.0), 0.0, (0.052, 0.033, 0.027), 0.0),
    ("ring", (0.112, -0.0105, 0.0), -0.06, (0.048, 0.031, 0.025), 0.0007),
    ("little", (0.105, -0.0315, 0.0), -0.12, (0.038, 0.024, 0.022), 0.0010),
)
_RADII = (0.0095, 0.009, 0.0085)
_MASSES = (0.020, 0.012, 0.010)

# Flexion joints: (suffix, range [rad], moment arm [m], tension [N] at which a free joint
# reaches its upper limit). Proximal joints lead (MCP at 10 N, PIP 18 N, DIP 24 N), so the
# fingers sweep wide and wrap objects instead of curling into a tight fist.
_FLEX = (
    ("mcp", (-0.05, 1.57), 0.008, 10.0),
    ("pip", (0.0, 1.75), 0.006, 18.0),
    ("dip", (0.0, 1.3), 0.004, T_FULL),
)
_THUMB = (
    ("cmc", (0.0, 1.0), 0.006, 10.0),
    ("mcp", (0.0, 1.0), 0.006, 18.0),
    ("ip", (0.0, 1.2), 0.004, T_FULL),
)
_THUMB_LENGTHS = (0.045, 0.033, 0.028)
_ABD_RANGE = (-0.25, 0.25)
_ABD_STIFFNESS = 0.10


def _flex_joint(name: str, rng: tuple[float, float], c: float, t_limit: float) -> JointSpec:
    """A flexion joint whose free equilibrium c T / K reaches its upper limit at T = t_limit."""
    return JointSpec(name=name, kind="flex", range=rng, stiffness=c * t_limit / rng[1])


def _yaw_axes(yaw: float) -> tuple[float, float, float, float, float, float]:
    c, s = float(np.cos(yaw)), float(np.sin(yaw))
    return (c, s, 0.0, -s, c, 0.0)


#: Thumb geometry (hand frame). The open thumb lies near the palm plane, pointing forward and
#: radially (``_THUMB_REST``); its CMC joint swings it out of the palm into opposition
#: (``_THUMB_OPPOSED``, reached at the CMC's limit); MCP and IP then flex it towards the
#: fingers (``_THUMB_FLEX``, the direction its tip moves once opposed).
_THUMB_BASE = (0.025, 0.035, 0.02)
_THUMB_REST = (0.45, 0.85, 0.2)
_THUMB_OPPOSED = (0.3, -0.25, 0.92)
_THUMB_FLEX = (1.0, 0.0, -0.4)


def _unit(v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation of `v` about unit `axis` by `angle` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


Axes6 = tuple[float, float, float, float, float, float]


def _thumb_frame() -> tuple[Axes6, tuple[float, float, float], float]:
    """Thumb base frame (xyaxes), CMC axis in that frame, and CMC range [rad].

    The CMC axis is perpendicular to the rest and opposed directions, so a CMC rotation by
    the angle between them carries one onto the other; the base frame's z is chosen so that
    after this rotation the MCP/IP flexion moves the tip along ``_THUMB_FLEX``.
    """
    d0, d1 = _unit(_THUMB_REST), _unit(_THUMB_OPPOSED)
    axis = _unit(np.cross(d0, d1))
    angle = float(np.arccos(np.clip(d0 @ d1, -1.0, 1.0)))
    z = _rotate(_unit(_THUMB_FLEX), axis, -angle)
    z = _unit(z - d0 * (z @ d0))
    y = np.cross(z, d0)
    frame = np.stack([d0, y, z])  # rows: thumb axes in the hand frame
    c = frame @ axis
    x_t, y_t = d0, y
    xyaxes: Axes6 = (
        float(x_t[0]),
        float(x_t[1]),
        float(x_t[2]),
        float(y_t[0]),
        float(y_t[1]),
        float(y_t[2]),
    )
    return xyaxes, (float(c[0]), float(c[1]), float(c[2])), angle


def softhand_spec() -> HandSpec:
    """Return the default SoftHand description (right hand)."""
    fingers = []
    coefficients: dict[str, float] = {}
    for name, pos, yaw, lengths, c_abd in _LONG_FINGERS:
        abd = JointSpec(name=f"{name}_abd", kind="abd", range=_ABD_RANGE, stiffness=_ABD_STIFFNESS)
        flex = [_flex_joint(f"{name}_{sfx}", rng, c, t) for sfx, rng, c, t in _FLEX]
        coefficients[abd.name] = c_abd
        coefficients.update({j.name: row[2] for j, row in zip(flex, _FLEX, strict=True)})
        phalanges = (
            PhalanxSpec(lengths[0], _RADII[0], _MASSES[0], (abd, flex[0])),
            PhalanxSpec(lengths[1], _RADII[1], _MASSES[1], (flex[1],)),
            PhalanxSpec(lengths[2], _RADII[2], _MASSES[2], (flex[2],)),
        )
        fingers.append(FingerSpec(name, pos, _yaw_axes(yaw), phalanges))
    thumb_xyaxes, cmc_axis, cmc_angle = _thumb_frame()
    thumb_rows = (("cmc", (0.0, cmc_angle), *_THUMB[0][2:]), *_THUMB[1:])
    thumb_joints = [_flex_joint(f"thumb_{sfx}", rng, c, t) for sfx, rng, c, t in thumb_rows]
    thumb_joints[0] = replace(thumb_joints[0], axis=cmc_axis)
    coefficients.update({j.name: row[2] for j, row in zip(thumb_joints, _THUMB, strict=True)})
    thumb = FingerSpec(
        "thumb",
        _THUMB_BASE,
        thumb_xyaxes,
        tuple(
            PhalanxSpec(length, r, m, (j,))
            for length, r, m, j in zip(
                _THUMB_LENGTHS,
                (0.011, 0.010, 0.0095),
                (0.025, 0.015, 0.012),
                thumb_joints,
                strict=True,
            )
        ),
    )
    group = ActuationGroupSpec(
        name="synergy",
        motor=SOFTHAND_MOTOR,
        spool_radius=SPOOL_RADIUS,
        coefficients=coefficients,
        tendon_stiffness=4000.0,
        tendon_damping=0.0,
        friction=TransmissionFriction(),
    )
    spec = HandSpec(
        name="softhand",
        palm_half_size=(0.0575, 0.045, 0.02),
        palm_center=(0.0575, 0.0, 0.0),
        palm_mass=0.30,
        fingers=(thumb, *fingers),
        actuation=(group,),
        sensors=FingerSensors(
            ft=("thumb", "middle"),
            fsr=("thumb", "index"),
            accelerometer=("thumb", "index", "middle", "ring", "little"),
        ),
    )
    spec.validate()
    return spec
