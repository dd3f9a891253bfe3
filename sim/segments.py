"""Named, parameterised arm trajectory segments (001 §8: approach, grasp, lift-off 15 cm,
slide; 004: rotation disturbance), planned from the current set-point and the object.

Every segment is a short list of minimum-jerk moves of the TCP (palm centre) set-point. The
arm follows through its Cartesian impedance, so contact forces arise from set-point offsets:
``slide`` presses ``normal_force / k_trans`` below the surface it touches and, with
``force_gain > 0`` (the default), regulates the normal force that the fingertip F/T sensors
measure by integrating the force error into the set-point's height (001 §5.3 dragged its
probe under force control). The loop integrates only while the arm's own push on the
set-point, ``k_arm * (z_tcp - z_cmd)``, is below ``SLIDE_PUSH_LIMIT * normal_force``
(conditional-integration anti-windup, ``sim/plant.py``): when something other than a sensed
fingertip carries the load (the palm on the object, a tip off its edge), the set-point stops
sinking instead of winding up to 8 cm and pressing the palm with ~120 N.

``touch`` puts a sensed (F/T) fingertip, not the palm, on the object's top face before a
slide: the hand pitches fingers-down (as the texture experiment, sim/experiments/texture.py)
with the lowest F/T tip ``TOUCH_DROP`` above the face at ``dx``, ``dy`` from the object's
centre, then comes down at ``speed`` until an F/T tip senses ``stop_force`` (a guarded move:
the plant then holds the TCP where it is). The tip's place is predicted from the fingers'
posture when the segment starts, which may differ by centimetres from their posture on
arrival (a hand straight at start-up hangs under gravity later), hence the guard.

``twist`` (after a slide: the last step of protocol ``friction``, 000 §III-B1's rotational
slide for mu_R) holds the press for ``press_time`` and then yaws the hand at constant speed by
``angle_deg`` about the vertical through the lowest F/T tip's lowest point, the pressed
contact, with the slide's normal-force loop on: the contact turns in place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from controllers.arm_trajectory import Pose, Segment
from controllers.rotations import rotation_from_axis_angle
from sim.errors import ConfigError
from sim.scene import TABLE_TOP

SEGMENT_NAMES = (
    "home",
    "approach",
    "touch",
    "lift",
    "hold",
    "slide",
    "rotate",
    "twist",
    "place",
    "retreat",
)

#: name -> {param: (default, lo, hi, unit)}
SEGMENT_PARAMS: dict[str, dict[str, tuple[float, float, float, str]]] = {
    "home": {"duration": (2.0, 0.2, 20.0, "s")},
    "approach": {
        "duration": (3.0, 0.5, 20.0, "s"),
        "clearance": (0.08, 0.02, 0.3, "m"),
        "dx": (0.0, -0.1, 0.1, "m"),
        "dy": (0.0, -0.1, 0.1, "m"),
        "dz": (0.0, -0.05, 0.1, "m"),
    },
    "touch": {
        "duration": (2.5, 0.5, 20.0, "s"),
        "pitch_deg": (20.0, 0.0, 60.0, "deg"),
        "dx": (-0.015, -0.1, 0.1, "m"),
        "dy": (0.0, -0.05, 0.05, "m"),
        "speed": (0.02, 0.005, 0.1, "m/s"),
        "stop_force": (0.5, 0.1, 5.0, "N"),
    },
    "lift": {"duration": (2.0, 0.2, 20.0, "s"), "height": (0.15, 0.0, 0.4, "m")},
    "hold": {"duration": (1.0, 0.01, 600.0, "s")},
    "slide": {
        "speed": (0.05, 0.005, 0.3, "m/s"),
        "distance": (0.08, 0.0, 0.3, "m"),
        "normal_force": (5.0, 0.0, 30.0, "N"),
        "direction_deg": (0.0, -180.0, 180.0, "deg"),
        "k_trans": (1500.0, 100.0, 5000.0, "N/m"),
        "force_gain": (0.01, 0.0, 0.1, "m/(N s)"),
        "press_time": (0.8, 0.1, 5.0, "s"),
        "engage": (0.0, 0.0, 1.0, "-"),
    },
    "rotate": {"duration": (1.0, 0.1, 20.0, "s"), "angle_deg": (45.0, -90.0, 90.0, "deg")},
    "twist": {
        "angle_deg": (34.0, -90.0, 90.0, "deg"),
        "duration": (1.5, 0.1, 20.0, "s"),
        "normal_force": (5.0, 0.0, 30.0, "N"),
        "force_gain": (0.01, 0.0, 0.1, "m/(N s)"),
        "press_time": (0.3, 0.01, 5.0, "s"),
    },
    "place": {"duration": (2.0, 0.2, 20.0, "s"), "height": (0.15, 0.0, 0.4, "m")},
    "retreat": {"duration": (2.0, 0.2, 20.0, "s"), "height": (0.10, 0.0, 0.4, "m")},
}

#: Home TCP position [m]: 32 cm above the table (clear of the 25 cm bottle), in front of the
#: robot.
HOME_POSITION = np.array([0.62, 0.0, TABLE_TOP + 0.32])
#: Home TCP orientation: palm facing down, fingers pointing away from the robot (+x).
R_PALM_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
#: Side-grasp orientation: fingers +x, thumb up (+z), palm facing -y.
R_SIDE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
#: A side grasp comes in along +x from this far behind its final pose [m].
SIDE_RUN_IN = 0.13
#: ``touch`` comes down onto the face from this far above it [m] ...
TOUCH_DROP = 0.05
#: ... aiming this far below it [m]: the guard stops the descent at the contact.
TOUCH_DEPTH = 0.02
#: The slide's force loop stops lowering the set-point once the arm pushes it with this many
#: times the target normal force (our choice: a tip at rest needs 1x; while a pitched finger
#: is dragged, friction along it raises the push to 2-3x, and at 3x the texture experiment's
#: results are unchanged to the last digit, at 2x they move by 2 %).
SLIDE_PUSH_LIMIT = 3.0
#: With ``engage > 0`` the drag waits at most this long [s] after the press for the F/T tip to
#: reach ``engage * normal_force``, then drags anyway.
SLIDE_ENGAGE_TIMEOUT = 3.0


@dataclass(frozen=True)
class TipGeometry:
    """A sensed fingertip's capsule in the TCP frame (what ``touch`` lowers onto a face).

    Attributes:
        finger: Finger name.
        a, b: Ends of the capsule's axis (3,) [m], TCP frame.
        radius: Capsule radius [m].
    """

    finger: str
    a: np.ndarray
    b: np.ndarray
    radius: float


def _resolve(name: str, params: dict[str, float]) -> dict[str, float]:
    if name not in SEGMENT_PARAMS:
        raise ConfigError(f"segment: unknown name {name!r}; choose one of {list(SEGMENT_NAMES)}")
    spec = SEGMENT_PARAMS[name]
    unknown = sorted(set(params) - set(spec))
    if unknown:
        raise ConfigError(f"segment {name}: unknown parameters {unknown}; allowed {sorted(spec)}")
    out = {}
    for key, (default, lo, hi, unit) in spec.items():
        v = float(params.get(key, default))
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ConfigError(f"segment {name}: {key} must be in [{lo}, {hi}] {unit}, got {v}")
        out[key] = v
    return out


def _move(name: str, start: Pose, p: np.ndarray, R: np.ndarray, duration: float) -> Segment:
    return Segment(name, start, Pose(np.asarray(p, float), np.asarray(R, float)), duration)


def plan_segment(
    name: str,
    target: Pose,
    monitor,
    params: dict[str, float],
    tips: Sequence[TipGeometry] = (),
) -> list[Segment]:
    """Moves for segment `name` starting at the current set-point `target`.

    Args:
        name: One of `SEGMENT_NAMES`.
        target: Current TCP set-point.
        monitor: The plant's ObjectMonitor (object position and spec).
        params: Overrides of `SEGMENT_PARAMS[name]` defaults (validated).
        tips: The hand's F/T fingertips (``touch`` lowers one of them onto the object).
    """
    P = _resolve(name, params)
    p0, R0 = target.p, target.R
    if name == "home":
        return [_move(name, target, HOME_POSITION, R_PALM_DOWN, P["duration"])]
    if name == "approach":
        return _approach(target, monitor, P)
    if name == "touch":
        return _touch(target, monitor, P, tips)
    if name == "lift":
        return [_move(name, target, p0 + [0.0, 0.0, P["height"]], R0, P["duration"])]
    if name == "place":
        return [_move(name, target, p0 - [0.0, 0.0, P["height"]], R0, P["duration"])]
    if name == "hold":
        return [_move(name, target, p0, R0, P["duration"])]
    if name == "retreat":
        return [_move(name, target, p0 + [0.0, 0.0, P["height"]], R0, P["duration"])]
    if name == "twist":
        return _twist(target, P, tips)
    if name == "rotate":
        axis = R0[:, 0]  # the hand's x axis: wrist pronation/supination
        R = rotation_from_axis_angle(axis * math.radians(P["angle_deg"])) @ R0
        return [_move(name, target, p0, R, P["duration"])]
    # slide: press down by F / k, then drag horizontally at constant speed; with a force gain
    # the normal force on the F/T fingertip is regulated by shifting the set-point's height
    press = p0 - np.array([0.0, 0.0, P["normal_force"] / P["k_trans"]])
    a = math.radians(P["direction_deg"])
    direction = np.array([math.cos(a), math.sin(a), 0.0])
    end = press + P["distance"] * direction
    drag_time = max(P["distance"] / P["speed"], 0.01)
    f, g = P["normal_force"], P["force_gain"]
    first = SlideSegment("slide", target, Pose(press, R0), P["press_time"], f, g)
    drag = SlideDrag("slide", first.goal, Pose(end, R0), drag_time, f, g, P["engage"])
    return [first, drag]


def _approach(target: Pose, monitor, P: dict[str, float]) -> list[Segment]:
    """Pre-grasp and grasp poses of the object's `Grasp` (sim.objects, or the hand's own),
    shifted by the segment's dx/dy/dz."""
    spec = monitor.spec
    if spec is None:
        raise ConfigError("segment approach: the scene has no object")
    obj = monitor.object_position
    g = spec.grasp
    offset = np.array([g.dx + P["dx"], g.dy + P["dy"], P["dz"]])
    if g.kind == "top":
        # the grasp's roll about the vertical turns the hand and its own (dx, dy) with it
        turn = rotation_from_axis_angle(np.array([0.0, 0.0, g.roll]))
        offset = turn @ np.array([g.dx, g.dy, 0.0]) + np.array([P["dx"], P["dy"], P["dz"]])
        # the pitch tilts the palm-down hand about the world y axis (across the palm) first
        tilt = rotation_from_axis_angle(np.array([0.0, g.pitch, 0.0]))
        R = turn @ tilt @ R_PALM_DOWN
        top = obj[2] + spec.rest_height
        grasp = np.array([obj[0], obj[1], top + 0.005 + g.dz]) + offset
        pre = grasp + np.array([0.0, 0.0, P["clearance"]])
        first = _move("approach", target, pre, R, 0.6 * P["duration"])
        return [first, _move("approach", first.goal, grasp, R, 0.4 * P["duration"])]
    # side: from above and behind the object, down beside it, then in along +x
    y_face = obj[1] + g.half_width_y(spec.geoms[0]) + 0.003
    grasp = np.array([obj[0], y_face, obj[2] + g.dz]) + offset
    behind = grasp - np.array([SIDE_RUN_IN, 0.0, 0.0])
    # come down behind the object from above its top (the fingers reach past it in +x)
    top = obj[2] + spec.rest_height + P["clearance"]
    high = np.array([behind[0], behind[1], max(behind[2] + P["clearance"], top)])
    d = P["duration"]
    first = _move("approach", target, high, R_SIDE, 0.45 * d)
    second = _move("approach", first.goal, behind, R_SIDE, 0.2 * d)
    return [first, second, _move("approach", second.goal, grasp, R_SIDE, 0.35 * d)]


def _touch(
    target: Pose, monitor, P: dict[str, float], tips: Sequence[TipGeometry]
) -> list[Segment]:
    """Pitch the hand fingers-down by ``pitch_deg`` with the lowest F/T tip's lowest point
    ``TOUCH_DROP`` above the object's top face at (``dx``, ``dy``) from its centre, then a
    guarded descent at ``speed`` towards ``TOUCH_DEPTH`` below the face."""
    spec = monitor.spec
    if spec is None:
        raise ConfigError("segment touch: the scene has no object")
    if not tips:
        raise ConfigError("segment touch: the hand has no F/T fingertip")
    R = rotation_from_axis_angle(np.array([0.0, math.radians(P["pitch_deg"]), 0.0])) @ R_PALM_DOWN
    obj = monitor.object_position
    face = np.array([obj[0] + P["dx"], obj[1] + P["dy"], obj[2] + spec.rest_height])

    def lowest(tip: TipGeometry) -> np.ndarray:
        """Lowest point of the tip's capsule in the new orientation, TCP-relative [m]."""
        pa, pb = R @ tip.a, R @ tip.b
        end = pa if pa[2] <= pb[2] else pb
        return end - np.array([0.0, 0.0, tip.radius])

    low = min((lowest(t) for t in tips), key=lambda v: float(v[2]))
    above = face + np.array([0.0, 0.0, TOUCH_DROP]) - low
    below = face - np.array([0.0, 0.0, TOUCH_DEPTH]) - low
    first = _move("touch", target, above, R, P["duration"])
    descent = (TOUCH_DROP + TOUCH_DEPTH) / P["speed"]
    return [first, GuardedMove("touch", first.goal, Pose(below, R), descent, P["stop_force"])]


def _twist(target: Pose, P: dict[str, float], tips: Sequence[TipGeometry]) -> list[Segment]:
    """Hold the press (``press_time``, the force loop on) and then yaw the hand by
    ``angle_deg`` at constant speed about the vertical through the lowest F/T tip's lowest
    point, the contact (000 §III-B1: the Slide phase twists the ThimbleSense about the contact
    normal for mu_R; the touch's pad stays in place, so the contact only turns)."""
    if not tips:
        raise ConfigError("segment twist: the hand has no F/T fingertip")
    p0, R0 = target.p, target.R

    def lowest(tip: TipGeometry) -> np.ndarray:
        pa, pb = R0 @ tip.a, R0 @ tip.b
        end = pa if pa[2] <= pb[2] else pb
        return end - np.array([0.0, 0.0, tip.radius])

    pivot = p0 + min((lowest(t) for t in tips), key=lambda v: float(v[2]))
    f, g = P["normal_force"], P["force_gain"]
    press = SlideSegment("twist", target, target, P["press_time"], f, g)
    angle = math.radians(P["angle_deg"])
    turn = SlideTwist("twist", target, target, P["duration"], f, g, pivot, angle)
    return [press, turn]


@dataclass(frozen=True)
class GuardedMove(Segment):
    """Constant-velocity move that ends early when an F/T fingertip senses ``stop_force`` [N]
    (the plant then holds the TCP where it is)."""

    stop_force: float = 0.5

    def sample(self, t: float) -> Pose:
        u = min(max(t / self.duration, 0.0), 1.0)
        return Pose(self.start.p + u * (self.goal.p - self.start.p), self.start.R)


@dataclass(frozen=True)
class SlideSegment(Segment):
    """A slide move that carries the normal-force loop's target.

    Attributes:
        normal_force: Target normal force on the F/T fingertip [N].
        force_gain: Integral gain of the force loop on the set-point height [m/(N s)];
            0 leaves the press open loop.
    """

    normal_force: float = 0.0
    force_gain: float = 0.0


@dataclass(frozen=True)
class SlideDrag(SlideSegment):
    """Constant-velocity move (the slide's drag phase).

    Attributes:
        engage: The drag starts once an F/T tip carries this fraction of ``normal_force``
            (0: at once; the plant gives up waiting after ``SLIDE_ENGAGE_TIMEOUT``): a
            finger hanging flexed takes up centimetres of slack before it presses.
    """

    engage: float = 0.0

    def sample(self, t: float) -> Pose:
        u = min(max(t / self.duration, 0.0), 1.0)
        return Pose(self.start.p + u * (self.goal.p - self.start.p), self.start.R)


@dataclass(frozen=True)
class SlideTwist(SlideSegment):
    """Constant-speed yaw of the set-point about the vertical through ``pivot`` (the twist
    phase of ``twist``), the normal-force loop on.

    Attributes:
        pivot: Point on the yaw axis, world (3,) [m] (the pressed contact).
        angle: Total yaw [rad] (positive: counter-clockwise seen from above).
    """

    pivot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angle: float = 0.0

    def sample(self, t: float) -> Pose:
        u = min(max(t / self.duration, 0.0), 1.0)
        Rz = rotation_from_axis_angle(np.array([0.0, 0.0, u * self.angle]))
        p = self.pivot + Rz @ (self.start.p - self.pivot)
        return Pose(p, Rz @ self.start.R)
