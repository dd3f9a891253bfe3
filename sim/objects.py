"""Library of graspable objects from the papers, with surfaces, softness and fragility.

Each object is a free body named ``object`` (tied blocks add ``object_b2``, ``object_b3``);
its geoms are named ``object_g<i>``. Sizes and masses come from the papers where given
(000 §IV, 001 §8, 002 §IV, 003 §V, 004 Table II); the rest are documented choices.

Fragility is the largest total normal force [N] that the hand may press on the object before
it counts as ``damaged`` (sticky until reset). Soft objects use a soft contact model
(MuJoCo ``solref`` time constant / damping ratio): a larger time constant is a softer contact.

Object packs: a hand's own objects live in a module of their own that calls
:func:`register_objects` on import (e.g. the KIT hand's pack of 004's objects), and the hand
module imports its pack. The catalogue (:func:`object_names`, :func:`get_object`) loads every
registered hand module (``sim.hands``) on first use, so a new hand's objects need no edit
here.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from sim.errors import ConfigError


@dataclass(frozen=True)
class Surface:
    """A surface finish: friction and the texture that a sliding fingertip feels.

    Attributes:
        name: Surface name.
        friction: Coulomb sliding friction coefficient against the finger skin [-].
        wavelength: Spatial period of the texture in [m]; vibration frequency = speed / wavelength.
        roughness: RMS tangential acceleration of a fingertip sliding at 5 cm/s with 5 N normal
            force, in [m/s^2] (001 §5.3: sandpaper no. 40 gave ~0.41 g at ~120 Hz).
        irregularity: Relative random jitter of the texture period [-] (0 = a pure grating).
    """

    name: str
    friction: float
    wavelength: float
    roughness: float
    irregularity: float


#: Surfaces. Sandpaper no. 40: grains ~0.43 mm (FEPA P40 median 425 um) -> ~118 Hz at 5 cm/s.
#: Smooth: a fine in-band ripple (0.8 mm -> ~62 Hz) whose amplitude gives the drive-voltage
#: ratio sandpaper/smooth ~2.2 of 001 §5.3 (docs/haptics.md, texture experiment).
SURFACES: dict[str, Surface] = {
    s.name: s
    for s in (
        Surface("smooth", 0.45, 0.8e-3, 1.9, 0.5),
        Surface("plastic", 0.5, 2.0e-3, 0.4, 0.5),
        Surface("glass", 0.45, 2.0e-3, 0.25, 0.5),
        Surface("ceramic", 0.6, 1.5e-3, 0.4, 0.5),
        Surface("paper", 0.5, 0.8e-3, 0.6, 0.5),
        Surface("tape", 0.35, 1.5e-3, 0.35, 0.5),
        Surface("wood", 0.55, 0.9e-3, 1.2, 0.4),
        Surface("sandpaper40", 1.0, 0.43e-3, 4.0, 0.35),
        Surface("file_parallel", 0.8, 1.0e-3, 3.0, 0.05),
        Surface("file_crosscut", 0.9, 0.6e-3, 3.5, 0.3),
        Surface("fruit", 0.6, 1.0e-3, 0.5, 0.5),
        Surface("shell", 0.5, 0.5e-3, 0.4, 0.5),
    )
}


@dataclass(frozen=True)
class GeomSpec:
    """One collision/visual primitive of an object, in the object body frame.

    Attributes:
        type: MJCF geom type: ``sphere``, ``box``, ``cylinder``, ``capsule``, ``ellipsoid``.
        size: MJCF size (half extents / radius, half length) in [m].
        pos: Position in the body frame in [m].
        euler: Orientation in the body frame, XYZ Euler angles in [rad].
        mass_share: Fraction of the object mass carried by this geom [-].
    """

    type: str
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass_share: float = 1.0


GRASP_KINDS = ("top", "side")
#: Largest hand roll of a top grasp about the approach axis [rad] (``Grasp.roll``).
ROLL_LIMIT = math.pi
#: Largest hand pitch of a top grasp about the hand's across-the-palm axis [rad]
#: (``Grasp.pitch``): a quarter turn, fingers pointing straight down or straight up.
PITCH_LIMIT = math.pi / 2
#: Centre distance of the bodies of a chained object [m].
CHAIN_SPACING = 0.07


@dataclass(frozen=True)
class Grasp:
    """Where the `approach` segment puts the palm (TCP) for this object.

    ``top``: palm down above the object, fingers pointing away from the robot (+x); the TCP
    ends ``dz`` above the object's top. ``side``: thumb up, palm facing -y, the hand coming in
    along +x beside the object so that the thumb passes behind it; the TCP ends at the
    object's +y face, ``dz`` above its body origin. In both, ``dx`` is the TCP's offset along
    +x from the object's centre [m] (negative: the fingers reach past the object) and ``dy``
    its offset along y [m] (side: negative brings the palm closer, so that the thumb tip, not
    only the palm, meets the object). ``roll`` [rad], top grasps only: the hand turned about
    the approach axis (the vertical, positive counter-clockwise seen from above) by this, and
    ``dx``/``dy`` turned with it (they stay along the fingers and across the palm), so that a
    thumb opposed to the fingers closes across the object's short side; within
    ``ROLL_LIMIT``. ``pitch`` [rad], top grasps only: the palm-down hand tilted about the
    horizontal axis across the palm through the TCP before the roll, positive fingertips
    down (as the ``touch`` segment's ``pitch_deg``), so that a thumb pointing out of the palm
    comes in obliquely instead of straight down; the TCP's position is unchanged; within
    ``PITCH_LIMIT``.
    """

    kind: str = "top"
    dx: float = -0.04
    dz: float = 0.0
    dy: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in GRASP_KINDS:
            raise ConfigError(f"grasp: kind must be one of {GRASP_KINDS}, got {self.kind!r}")
        for f in ("dx", "dy", "dz"):
            v = getattr(self, f)
            if not (math.isfinite(v) and abs(v) <= 0.1):
                raise ConfigError(f"grasp: {f} must be in [-0.1, 0.1] m, got {v}")
        for f, limit, deg in (("roll", ROLL_LIMIT, "±180°"), ("pitch", PITCH_LIMIT, "±90°")):
            v = getattr(self, f)
            if not (math.isfinite(v) and abs(v) <= limit):
                raise ConfigError(
                    f"grasp: {f} must be in [-{limit:.4g}, {limit:.4g}] rad ({deg}), got {v}"
                )
            if v != 0.0 and self.kind != "top":
                raise ConfigError(
                    f"grasp: {f} is for top grasps only (kind 'top'), got {self.kind!r}"
                )

    def half_width_y(self, geom: GeomSpec) -> float:
        """Half extent along y of the object's main primitive (upright, unrotated about z)."""
        if geom.type in ("sphere", "cylinder", "capsule"):
            return geom.size[0]
        return geom.size[1]


@dataclass(frozen=True)
class ObjectSpec:
    """A graspable object.

    Attributes:
        name: Library key.
        description: What it is and where it comes from.
        mass: Total mass in [kg].
        geoms: Primitives; the body origin is at the geometric centre.
        rest_height: Height of the body origin above the table top when resting, in [m].
        surface: Surface finish (key of `SURFACES`).
        rgba: Colour.
        fragility: Largest total hand normal force before damage, in [N] (inf: unbreakable).
        contact_timeconst: Contact softness, MuJoCo solref time constant in [s]
            (0.004 rigid ... 0.03 very soft).
        chain: Number of identical bodies tied in a row by strings (tied blocks: 3); the row
            runs along -y, away from the hand of a side grasp, ``CHAIN_SPACING`` apart.
        string_length: Length of each string between consecutive bodies in [m].
        grasp: How the hand takes it (see :class:`Grasp`).
    """

    name: str
    description: str
    mass: float
    geoms: tuple[GeomSpec, ...]
    rest_height: float
    surface: str
    rgba: tuple[float, float, float, float]
    fragility: float = math.inf
    contact_timeconst: float = 0.004
    chain: int = 1
    string_length: float = 0.0
    grasp: Grasp = Grasp()

    @property
    def friction(self) -> float:
        return SURFACES[self.surface].friction


def _cyl(r: float, h: float) -> tuple[GeomSpec, ...]:
    return (GeomSpec("cylinder", (r, h / 2)),)


def _lib() -> dict[str, ObjectSpec]:
    objs = [
        ObjectSpec(
            "mug",
            "ceramic mug, 82 mm x 100 mm, 0.35 kg (001 §8, Fig. 8)",
            0.35,
            (
                GeomSpec("cylinder", (0.041, 0.05), mass_share=0.97),
                GeomSpec("box", (0.008, 0.006, 0.03), pos=(0.05, 0.0, 0.0), mass_share=0.03),
            ),
            0.05,
            "ceramic",
            (0.9, 0.9, 0.85, 1.0),
            fragility=400.0,
            grasp=Grasp("side", dx=-0.03),
        ),
        ObjectSpec(
            "soft_ball",
            "soft deformable foam ball, 70 mm, 80 g (001 §4)",
            0.08,
            (GeomSpec("sphere", (0.035,)),),
            0.035,
            "plastic",
            (0.2, 0.6, 0.9, 1.0),
            contact_timeconst=0.03,
            grasp=Grasp("top", dx=-0.04),
        ),
        ObjectSpec(
            "tied_blocks",
            "three 50 x 50 x 100 mm wooden blocks, 0.1 kg each, tied top to top by 9 cm "
            "strings in a row; the load grows as each leaves the table (000 §IV, Fig. 4)",
            0.10,
            (GeomSpec("box", (0.025, 0.025, 0.05)),),
            0.05,
            "wood",
            (0.75, 0.55, 0.3, 1.0),
            chain=3,
            string_length=0.09,
            grasp=Grasp("side", dx=-0.03),
        ),
        ObjectSpec(
            "block_tape",
            "block covered in tape; shape and mass as block_wood/block_sandpaper (000 §IV)",
            0.15,
            (GeomSpec("box", (0.025, 0.025, 0.04)),),
            0.04,
            "tape",
            (0.9, 0.85, 0.2, 1.0),
            grasp=Grasp("side", dx=-0.03, dz=0.01),
        ),
        ObjectSpec(
            "block_wood",
            "bare wooden block (000 §IV)",
            0.15,
            (GeomSpec("box", (0.025, 0.025, 0.04)),),
            0.04,
            "wood",
            (0.75, 0.55, 0.3, 1.0),
            grasp=Grasp("side", dx=-0.03, dz=0.01),
        ),
        ObjectSpec(
            "block_sandpaper",
            "block covered in sandpaper no. 40 (000 §IV)",
            0.15,
            (GeomSpec("box", (0.025, 0.025, 0.04)),),
            0.04,
            "sandpaper40",
            (0.45, 0.35, 0.25, 1.0),
            grasp=Grasp("side", dx=-0.03, dz=0.01),
        ),
        ObjectSpec(
            "paper_cup",
            "paper cup, 4.8 g, rice can be added while held (004 Table II)",
            0.0048,
            _cyl(0.036, 0.09),
            0.045,
            "paper",
            (0.95, 0.95, 0.95, 1.0),
            fragility=10.0,
            contact_timeconst=0.01,
            grasp=Grasp("side", dx=-0.055, dz=0.005),
        ),
        ObjectSpec(
            "glass",
            "drinking glass, 78 mm diameter, 50 g (002 §IV)",
            0.05,
            _cyl(0.039, 0.10),
            0.05,
            "glass",
            (0.7, 0.85, 0.95, 0.6),
            fragility=60.0,
            grasp=Grasp("side", dx=-0.04),
        ),
        ObjectSpec(
            "ball_60",
            "ball, 60 mm, 58 g (002 §IV)",
            0.058,
            (GeomSpec("sphere", (0.03,)),),
            0.03,
            "plastic",
            (0.9, 0.3, 0.3, 1.0),
            grasp=Grasp("top", dx=-0.06, dz=-0.01),
        ),
        ObjectSpec(
            "ball_35",
            "ball, 35 mm, 17 g (002 §IV)",
            0.017,
            (GeomSpec("sphere", (0.0175,)),),
            0.0175,
            "plastic",
            (0.3, 0.8, 0.3, 1.0),
            grasp=Grasp("top", dx=-0.05, dz=-0.005),
        ),
        ObjectSpec(
            "bar_smooth",
            "plastic bar 30 mm x 180 mm, smooth (001 §5.3)",
            0.12,
            (GeomSpec("box", (0.09, 0.015, 0.015)),),
            0.015,
            "smooth",
            (0.85, 0.85, 0.95, 1.0),
            grasp=Grasp("top", dx=-0.04),
        ),
        ObjectSpec(
            "bar_sandpaper",
            "plastic bar 30 mm x 180 mm covered in sandpaper no. 40 (001 §5.3)",
            0.12,
            (GeomSpec("box", (0.09, 0.015, 0.015)),),
            0.015,
            "sandpaper40",
            (0.45, 0.35, 0.25, 1.0),
            grasp=Grasp("top", dx=-0.04),
        ),
        ObjectSpec(
            "apple",
            "apple, 80 mm, 180 g (003 §V)",
            0.18,
            (GeomSpec("sphere", (0.04,)),),
            0.04,
            "fruit",
            (0.8, 0.1, 0.1, 1.0),
            fragility=80.0,
            contact_timeconst=0.008,
            grasp=Grasp("side", dx=-0.03, dz=0.01),
        ),
        ObjectSpec(
            "orange",
            "orange, 80 mm, 200 g (003 §V)",
            0.20,
            (GeomSpec("sphere", (0.04,)),),
            0.04,
            "fruit",
            (1.0, 0.55, 0.0, 1.0),
            fragility=60.0,
            contact_timeconst=0.012,
            grasp=Grasp("side", dx=-0.03, dz=0.01),
        ),
        ObjectSpec(
            "file_parallel",
            "round file, parallel cut, 16 mm x 200 mm (001 §8.3)",
            0.10,
            (GeomSpec("capsule", (0.008, 0.09), euler=(0.0, math.pi / 2, 0.0)),),
            0.008,
            "file_parallel",
            (0.5, 0.5, 0.55, 1.0),
            grasp=Grasp("top", dx=-0.04),
        ),
        ObjectSpec(
            "file_crosscut",
            "round file, cross cut, 16 mm x 200 mm (001 §8.3)",
            0.10,
            (GeomSpec("capsule", (0.008, 0.09), euler=(0.0, math.pi / 2, 0.0)),),
            0.008,
            "file_crosscut",
            (0.45, 0.45, 0.5, 1.0),
            grasp=Grasp("top", dx=-0.04),
        ),
        ObjectSpec(
            "egg",
            "raw egg lying on its side, 44 x 58 mm, 60 g; breaks above ~15 N of squeeze (003 §V)",
            0.06,
            (GeomSpec("ellipsoid", (0.022, 0.022, 0.029), euler=(0.0, math.pi / 2, 0.0)),),
            0.022,
            "shell",
            (0.95, 0.9, 0.8, 1.0),
            fragility=15.0,
            grasp=Grasp("top", dx=-0.08, dz=-0.01),
        ),
        ObjectSpec(
            "bottle",
            "full bottle, 80 mm x 250 mm, 1.13 kg (004 Table II: 1133.8 g)",
            1.1338,
            _cyl(0.04, 0.25),
            0.125,
            "plastic",
            (0.3, 0.5, 0.9, 0.8),
            grasp=Grasp("side", dx=0.0),
        ),
    ]
    return {o.name: o for o in objs}


OBJECTS: dict[str, ObjectSpec] = _lib()
#: Set once the hand modules (and through them their object packs) were imported.
_packs_loaded = False


def register_objects(specs: Iterable[ObjectSpec]) -> tuple[str, ...]:
    """Add an object pack's `specs` to the catalogue; returns their names. ConfigError (and
    nothing is added) when a name is taken by a different object."""
    new = list(specs)
    for o in new:
        if not isinstance(o, ObjectSpec):
            raise ConfigError(f"register_objects: need ObjectSpec entries, got {type(o).__name__}")
        known = OBJECTS.get(o.name)
        if known is not None and known != o:
            raise ConfigError(f"object {o.name!r} is already registered (a different object)")
    OBJECTS.update({o.name: o for o in new})
    return tuple(o.name for o in new)


def _load_packs() -> None:
    """Import every registered hand module once; each imports (registers) its object packs."""
    global _packs_loaded
    if _packs_loaded:
        return
    _packs_loaded = True  # first: a hand module being imported may itself list the objects
    from sim.hands import HANDS  # lazy: hand modules import this module

    for module in HANDS.values():
        # import only (a hand module still being imported, whose HandEntry checks its
        # grasps against this catalogue, is returned as is: its packs came first)
        importlib.import_module(module)


def object_names() -> tuple[str, ...]:
    """Names of all library objects, the object packs' included."""
    _load_packs()
    return tuple(OBJECTS)


def get_object(name: str) -> ObjectSpec:
    """Look up an object (library or object pack); raises ConfigError listing the valid
    names."""
    if name not in OBJECTS:
        _load_packs()
    try:
        return OBJECTS[name]
    except KeyError:
        raise ConfigError(
            f"object: unknown name {name!r}; choose one of {sorted(OBJECTS)}"
        ) from None


#: Contact time constant of a rigid object [s] (``ObjectSpec.contact_timeconst`` default);
#: a larger one is a soft object.
RIGID_TIMECONST = 0.004


def _rotation_xyz(ax: float, ay: float, az: float) -> np.ndarray:
    """Rotation matrix of XYZ Euler angles [rad] (``Rx·Ry·Rz``)."""
    cx, sx, cy, sy, cz, sz = (f(a) for a in (ax, ay, az) for f in (math.cos, math.sin))
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rx @ ry @ rz


def _bounding_size(geoms: Iterable[GeomSpec]) -> list[float]:
    """Axis-aligned bounding box (x, y, z) [m] of `geoms` in the object body frame: each
    primitive's half extents rotated by its Euler angles (``|R|·h``)."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in geoms:
        s = g.size
        if g.type == "sphere":
            half = np.array([s[0], s[0], s[0]])
        elif g.type == "cylinder":
            half = np.array([s[0], s[0], s[1]])
        elif g.type == "capsule":
            half = np.array([s[0], s[0], s[1] + s[0]])
        else:  # box, ellipsoid: three half extents
            half = np.array(s[:3], dtype=float)
        ext = np.abs(_rotation_xyz(*g.euler)) @ half
        c = np.asarray(g.pos, dtype=float)
        lo, hi = np.minimum(lo, c - ext), np.maximum(hi, c + ext)
    return [round(float(v), 6) for v in hi - lo]


def object_library() -> dict[str, dict[str, object]]:
    """Every catalogue object's properties for the console (``info.object_library``).

    Returns:
        ``{name: {"description": str, "mass": kg (all bodies of a chain), "size": [x, y, z]
        m (bounding box of one body, unrotated), "surface": str, "friction": float (Coulomb
        against the finger skin), "crush_force": N or None (``fragility``; None: not
        fragile), "soft": bool (contact softer than rigid, ``RIGID_TIMECONST``)}}``, in
        catalogue order, object packs included.
    """
    out: dict[str, dict[str, object]] = {}
    for name in object_names():
        o = OBJECTS[name]
        out[name] = {
            "description": o.description,
            "mass": round(o.mass * o.chain, 6),
            "size": _bounding_size(o.geoms),
            "surface": o.surface,
            "friction": o.friction,
            "crush_force": o.fragility if math.isfinite(o.fragility) else None,
            "soft": o.contact_timeconst > RIGID_TIMECONST,
        }
    return out
