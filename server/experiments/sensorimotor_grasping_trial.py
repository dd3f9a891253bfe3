"""One trial of the sensorimotor-grasping experiment on a real Session (003's hand
``hit_dexterous``, its ``sensorimotor`` controller in mode M3 ``sensorimotor`` or M1
``open_loop``): the console's path (``Session.tick``, the controller's ``close`` intent
with a grasp, the plant's named arm segments), unpaced.

- :func:`pick_trial` (003 §V Experiment I): approach (seeded jitter of the grasp pose
  ``JITTER`` [m] and of the object's mass), close with the object's grasp, lift 15 cm, hold,
  place, open, retreat; judged by ``sensorimotor_grasping_verdicts.pick_verdict``.
- :func:`load_trial` (Fig. 6 and 7): the paper cup closed on and lifted, then mass added while
  it is held: poured at a steady rate (Fig. 6: rice) or in 50 g steps (Fig. 7: weights).

Every 10th control tick a trace row: time [s], per motor f_normal, f_shear [N], the
controller's zeta_p [-] and slip events, the total grip force [N], the object's height [m]
and the mass added [kg].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from server.experiments.sensorimotor_grasping_verdicts import (
    HELD_HEIGHT,
    PickVerdict,
    pick_verdict,
)
from server.session import Session
from sim.objects import get_object
from wire.commands import parse_command

HAND = "hit_dexterous"
MODES = ("open_loop", "sensorimotor")
#: Grasp posture per object (003 §V: a tripod for the light cups and the egg, the power grasp
#: for the fruit and the foam; the sensorimotor controller's ``POSTURES``).
GRASPS = {"paper_cup": "tripod", "egg": "tripod", "orange": "power", "soft_ball": "power"}
#: Seeded jitter of the grasp pose: dx, dy uniform in ± this [m] (an amputee's placement).
JITTER = 0.004
#: Mass added per object before the lift [kg]: (low, high), uniform (the cup's water:
#: 003 §V's "paper cup with water"; the others ±0 - 10 % of their mass).
ADDED = {"paper_cup": (0.08, 0.12)}
#: Close -> lift wait [s] (the fingers' closing at 80 deg/s and eq 8-10's probe).
CLOSE_S = 2.0
#: Hold after the lift [s].
HOLD_S = 2.0
#: Fig. 6: mass poured [kg] over POUR_S [s]; Fig. 7: WEIGHT [kg] dropped WEIGHTS times every
#: WEIGHT_EVERY [s].
POUR_MASS, POUR_S = 0.10, 3.0
WEIGHT, WEIGHTS, WEIGHT_EVERY = 0.05, 3, 1.5
TRACE_EVERY = 10


@dataclass
class PickTrial:
    """One pick-lift-replace trial: its object, mode, seed, grasp and jitter, the verdict,
    peak grip [N] over the trial and before the lift (the closing on the table), deepest
    dent [mm], mass added [g], sim and wall time [s]."""

    object: str
    mode: str
    seed: int
    grasp: str
    jitter_mm: tuple[float, float]
    added_g: float
    verdict: PickVerdict
    peak_grip_n: float
    peak_close_n: float
    dent_mm: float
    sim_s: float
    wall_s: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "mode": self.mode,
            "seed": self.seed,
            "grasp": self.grasp,
            "jitter_mm": [round(v, 2) for v in self.jitter_mm],
            "added_g": round(self.added_g, 1),
            **{
                k: bool(v) if isinstance(v, bool | np.bool_) else v
                for k, v in self.verdict._asdict().items()
            },
            "peak_grip_n": round(self.peak_grip_n, 2),
            "peak_close_n": round(self.peak_close_n, 2),
            "dent_mm": round(self.dent_mm, 2),
            "sim_s": round(self.sim_s, 2),
            "wall_s": round(self.wall_s, 2),
        }


@dataclass
class LoadTrial:
    """A held cup loaded (Fig. 6 ``pour`` / Fig. 7 ``weights``): the trace, when the loading
    began [s], whether the cup was lifted then and the peak grip [N] until then, the final
    status and the peak grip [N]."""

    kind: str
    mode: str
    t_load: float
    lifted_at_load: bool
    peak_before_load_n: float
    held: bool
    crushed: bool
    peak_grip_n: float
    ratio_target: float
    trace: dict[str, list[Any]] = field(default_factory=dict)
    wall_s: float = 0.0


class _Rig:
    """A Session of `obj` on 003's hand under `mode`, ticked with a trace and the deepest
    hand-object penetration [m]."""

    def __init__(self, obj: str, mode: str, seed: int) -> None:
        if mode not in MODES:
            raise ValueError(f"mode: {mode!r}; choose one of {MODES}")
        self.s = Session(obj, seed=seed, hand=HAND, controller="sensorimotor")
        if mode != "sensorimotor":
            self.s.apply(parse_command("controller", {"mode": mode}))
        self.p = self.s.plant
        mon = self.p.monitor
        self._hand = mon.is_hand_geom
        self._obj = mon.is_object_geom
        self.dent = 0.0
        self.k = 0
        self.trace: dict[str, list[Any]] = {
            k: [] for k in ("t", "fn", "ft", "zeta", "slips", "grip", "height", "added")
        }

    def tick(self) -> None:
        self.s.tick()
        self.k += 1
        if self.k % TRACE_EVERY:
            return
        d = self.p.data
        for j in range(d.ncon):
            c = d.contact[j]
            g1, g2 = int(c.geom1), int(c.geom2)
            if (self._hand[g1] and self._obj[g2]) or (self._hand[g2] and self._obj[g1]):
                self.dent = max(self.dent, -float(c.dist))
        tel = self.s._telemetry
        tr = self.trace
        tr["t"].append(self.p.time)
        tr["fn"].append([float(v) for v in tel["f_normal"]])
        tr["ft"].append([float(v) for v in tel["f_shear"]])
        tr["zeta"].append(float(tel["zeta_p"]))
        tr["slips"].append(float(tel["slip_events"]))
        tr["grip"].append(float(self.p.monitor.grip_force))
        tr["height"].append(float(self.p.monitor.height()))
        tr["added"].append(float(self.p.added_mass))

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds / self.s.control_dt))):
            self.tick()

    def segment(self, name: str, **params: float) -> None:
        self.p.start_segment(name, **params)
        while self.p.segment_active:
            self.tick()

    def grasp(self, grasp: str, dx: float = 0.0, dy: float = 0.0) -> None:
        """Approach (offset dx, dy [m]) and close with `grasp`."""
        self.segment("approach", dx=dx, dy=dy)
        self.s.send_intent("close", grasp)
        self.run(CLOSE_S)

    def tilt_deg(self) -> float:
        R = self.p.data.xmat[self.p.model.body("object").id].reshape(3, 3)
        return math.degrees(math.acos(min(max(float(R[2, 2]), -1.0), 1.0)))


def pick_trial(obj: str, mode: str, seed: int) -> PickTrial:
    """One 003 §V pick-lift-replace of `obj` under `mode` with seeded jitter."""
    w0 = time.perf_counter()
    spec = get_object(obj)
    grasp = GRASPS.get(obj)
    if grasp is None:
        raise ValueError(f"object: {obj!r}; choose one of {list(GRASPS)}")
    rng = np.random.default_rng(seed)
    dx, dy = (float(v) for v in rng.uniform(-JITTER, JITTER, 2))
    lo, hi = ADDED.get(obj, (0.0, 0.1 * spec.mass))
    added = float(rng.uniform(lo, hi))
    r = _Rig(obj, mode, seed)
    r.run(0.2)  # the object settles on the table
    x0 = r.p.monitor.object_position.copy()
    r.grasp(grasp, dx, dy)
    peak_close = float(r.p.object_status().peak_grip_force)
    r.p.add_object_mass(added)
    n0 = len(r.trace["height"])
    r.segment("lift", height=0.15)
    r.run(HOLD_S)
    heights = np.array(r.trace["height"][n0:] or [0.0])
    r.segment("place", height=0.15)
    r.s.send_intent("open", None)
    r.run(1.0)
    r.segment("retreat")
    r.run(0.3)
    st = r.p.object_status()
    width = 2.0 * min(float(v) for v in _radii(obj))
    v = pick_verdict(
        heights,
        float(st.peak_grip_force),
        float(spec.fragility),
        r.dent,
        width,
        x0,
        r.p.monitor.object_position.copy(),
        r.tilt_deg(),
        standing=spec.geoms[0].type == "cylinder",
    )
    return PickTrial(
        obj, mode, seed, grasp, (dx * 1e3, dy * 1e3), added * 1e3, v,
        float(st.peak_grip_force), peak_close, r.dent * 1e3, r.p.time,
        time.perf_counter() - w0,
    )  # fmt: skip


def _radii(obj: str) -> list[float]:
    g = get_object(obj).geoms[0]
    return [float(v) for v in g.size[:1]] if g.type != "ellipsoid" else [float(min(g.size))]


def load_trial(kind: str, mode: str, seed: int = 0) -> LoadTrial:
    """The paper cup grasped (tripod), lifted and held under `mode`, then loaded: `kind`
    ``pour`` adds POUR_MASS evenly over POUR_S; ``weights`` adds WEIGHT every WEIGHT_EVERY,
    WEIGHTS times; then 1 s more."""
    if kind not in ("pour", "weights"):
        raise ValueError(f"kind: {kind!r}; choose pour or weights")
    w0 = time.perf_counter()
    r = _Rig("paper_cup", mode, seed)
    r.run(0.2)
    r.grasp(GRASPS["paper_cup"])
    r.segment("lift", height=0.15)
    r.run(0.5)
    t_load = r.p.time
    lifted_at_load = r.p.monitor.height() > HELD_HEIGHT
    peak_before = float(r.p.object_status().peak_grip_force)
    dt = r.s.control_dt
    if kind == "pour":
        n = int(round(POUR_S / dt))
        for _ in range(n):
            r.p.add_object_mass(POUR_MASS / n)
            r.tick()
    else:
        for _ in range(WEIGHTS):
            r.p.add_object_mass(WEIGHT)
            r.run(WEIGHT_EVERY)
    r.run(1.0)
    st = r.p.object_status()
    params = r.s.controller.params
    return LoadTrial(
        kind, mode, t_load, bool(lifted_at_load), peak_before, bool(st.lifted),
        bool(st.damaged), float(st.peak_grip_force), float(params.mu_s * params.zeta_p),
        r.trace, time.perf_counter() - w0,
    )  # fmt: skip
