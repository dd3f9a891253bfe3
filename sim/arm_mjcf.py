"""7-DoF KUKA LBR iiwa 7 R800-like arm as MJCF.

Kinematics: the iiwa 7 R800 offsets (base to A2 0.34 m, A2 to A4 0.40 m, A4 to A6 0.40 m,
A6 to flange 0.126 m; axes z, y, z, -y, z, y, z in the zero, straight-up configuration),
joint limits and torque limits from the KUKA LBR iiwa 7 R800 datasheet. Link masses: the
public iiwa7 description (iiwa_stack / Drake, ~22 kg in total; datasheet 23.9 kg).

Gravity of the arm links is compensated (``gravcomp="1"``), as the KUKA controller does; the
hand's weight is compensated by the Cartesian impedance controller as a tool load.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmLinkSpec:
    """One arm link: joint at its origin, capsule from the origin to the next joint.

    Attributes:
        offset: Position of this joint in the parent frame in [m], shape (3,).
        axis: Joint axis in the link frame.
        limit: Symmetric joint limit in [rad].
        torque_limit: Joint torque limit in [Nm].
        mass: Link mass in [kg].
        armature: Reflected rotor inertia in [kg m^2] (our choice, of the drive-train order).
    """

    offset: tuple[float, float, float]
    axis: tuple[float, float, float]
    limit: float
    torque_limit: float
    mass: float
    armature: float


_DEG = np.pi / 180.0

#: iiwa 7 R800 links A1..A7.
IIWA7_LINKS = (
    ArmLinkSpec((0, 0, 0.15), (0, 0, 1), 170 * _DEG, 176.0, 3.45, 0.40),
    ArmLinkSpec((0, 0, 0.19), (0, 1, 0), 120 * _DEG, 176.0, 3.48, 0.40),
    ArmLinkSpec((0, 0, 0.21), (0, 0, 1), 170 * _DEG, 110.0, 4.06, 0.20),
    ArmLinkSpec((0, 0, 0.19), (0, -1, 0), 120 * _DEG, 110.0, 3.48, 0.20),
    ArmLinkSpec((0, 0, 0.21), (0, 0, 1), 170 * _DEG, 110.0, 2.16, 0.10),
    ArmLinkSpec((0, 0, 0.19), (0, 1, 0), 120 * _DEG, 40.0, 2.35, 0.05),
    ArmLinkSpec((0, 0, 0.081), (0, 0, 1), 175 * _DEG, 40.0, 0.80, 0.05),
)
#: Flange offset from A7 along its z axis [m].
FLANGE_OFFSET = 0.045
ARM_JOINTS = tuple(f"arm_a{i}" for i in range(1, 8))
_ARM_RGBA = ("0.95 0.55 0.1 1", "0.85 0.85 0.85 1")


def arm_xml(base_pos: tuple[float, float, float], hand_xml: str) -> str:
    """The arm's body tree with `hand_xml` attached at the flange.

    Args:
        base_pos: World position of the robot base in [m].
        hand_xml: Hand body tree (from `sim.hand_mjcf.hand_body_xml`), placed at the flange.
    """
    parts = [
        f'<body name="arm_base" pos="{base_pos[0]:.6g} {base_pos[1]:.6g} {base_pos[2]:.6g}">',
        '<geom type="cylinder" size="0.08 0.075" pos="0 0 0.075" rgba="0.3 0.3 0.3 1" '
        'contype="0" conaffinity="0" mass="4"/>',
    ]
    for i, link in enumerate(IIWA7_LINKS, start=1):
        length = IIWA7_LINKS[i].offset[2] if i < len(IIWA7_LINKS) else FLANGE_OFFSET
        ox, oy, oz = link.offset
        ax = " ".join(str(a) for a in link.axis)
        radius = 0.065 if i <= 4 else 0.055
        parts.append(f'<body name="arm_link{i}" pos="{ox} {oy} {oz}" gravcomp="1">')
        parts.append(
            f'<joint name="arm_a{i}" type="hinge" axis="{ax}" range="{-link.limit:.6g} '
            f'{link.limit:.6g}" damping="0.5" armature="{link.armature:.6g}"/>'
        )
        parts.append(
            f'<geom type="capsule" fromto="0 0 0 0 0 {length:.6g}" size="{radius}" '
            f'rgba="{_ARM_RGBA[i % 2]}" contype="0" conaffinity="0" mass="{link.mass:.6g}"/>'
        )
    parts.append(
        f'<site name="arm_flange" pos="0 0 {FLANGE_OFFSET}" size="0.01" rgba="1 0 1 0.4"/>'
    )
    parts.append(f'<body name="arm_flange_body" pos="0 0 {FLANGE_OFFSET}">{hand_xml}</body>')
    parts.append("</body>" * len(IIWA7_LINKS))
    parts.append("</body>")
    return "\n".join(parts)


def arm_actuator_rows() -> str:
    """Joint torque motors, MJCF rows for ``<actuator>`` (the impedance commands torques)."""
    rows = [
        f'<motor name="{name}" joint="{name}" ctrllimited="true" '
        f'ctrlrange="{-lk.torque_limit:.6g} {lk.torque_limit:.6g}"/>'
        for name, lk in zip(ARM_JOINTS, IIWA7_LINKS, strict=True)
    ]
    return "".join(rows)
