"""Two-link cable-driven fingers, shared by the IH2 Azzurra (002) and 003's hand.

Each finger is two phalanges on an MCP and a PIP flexion hinge; one cable flexes both against
return springs whose stiffness puts the free finger's equilibrium at the joint's upper limit
at a given cable tension (:func:`flex_joint`).
"""

from __future__ import annotations

from collections.abc import Iterable

from sim.hand_spec import FingerSpec, JointSpec, PhalanxSpec
from sim.softhand import _yaw_axes

#: One finger: name, base position in the palm [m], yaw [rad], (proximal, distal) phalanx
#: lengths [m], proximal phalanx radius [m].
FingerRow = tuple[str, tuple[float, float, float], float, tuple[float, float], float]


def flex_joint(name: str, hi: float, c: float, t_limit: float) -> JointSpec:
    """Flexion hinge whose free equilibrium c T / K reaches `hi` [rad] at the cable tension
    T = `t_limit` [N], with the cable's moment arm `c` [m] (the return springs)."""
    return JointSpec(name=name, kind="flex", range=(0.0, hi), stiffness=c * t_limit / hi)


def two_link_fingers(
    rows: Iterable[FingerRow],
    mcp: tuple[float, float, float],
    pip: tuple[float, float, float],
) -> list[FingerSpec]:
    """The fingers of `rows`, each with an MCP and a PIP of (upper limit [rad], cable moment
    arm [m], tension at the limit [N]) `mcp` and `pip`; the distal phalanx is 0.95 times the
    proximal one's radius."""
    fingers = []
    for name, pos, yaw, (l1, l2), r in rows:
        phalanges = (
            PhalanxSpec(l1, r, 0.018, (flex_joint(f"{name}_mcp", mcp[0], mcp[1], mcp[2]),)),
            PhalanxSpec(l2, r * 0.95, 0.016, (flex_joint(f"{name}_pip", pip[0], pip[1], pip[2]),)),
        )
        fingers.append(FingerSpec(name, pos, _yaw_axes(yaw), phalanges))
    return fingers
