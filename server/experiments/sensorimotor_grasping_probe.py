"""One Experiment I pick on 003's hand with a swept grasp pose (docs/hit_hand.md, "Grasp
poses"): what the hand's contacts are at the end of the approach, of the close and of the
hold, for finding a pose of an object under the sensorimotor controller.

``python -m server.experiments.sensorimotor_grasping_probe OBJECT [--mode M]
[--seed N ...] [--pose=kind,dx,dy,dz[,roll[,pitch]]] [--preshape S] [--thumb-ref S
[--release]] [--param NAME=VALUE ...] [--full]`` runs, per seed,
the trial of ``sensorimotor_grasping_trial`` (its ``_Rig``, the seeded jitter and added mass
of ``pick_trial``) with the object's grasp pose replaced by ``--pose`` (``sim.objects.Grasp``:
``kind`` top or side, ``dx``, ``dy``, ``dz`` [m], ``roll``, ``pitch`` [rad], the last two top
grasps only; default: the hand's own ``sim.hands.hit.GRASPS`` or the library's), in this
process only, and prints one JSON line per seed:

- quick (default): settle 0.2 s, [pre-shape], approach, close ``CLOSE_S`` with the object's
  posture, add the mass, lift 15 cm, hold ``HOLD_S``: the object's highest and last height
  over lift and hold [cm], its peak grip over the close and the whole run [N], the monitor's
  damage flag, the deepest hand-object penetration [mm]; the hand's contact normal forces
  [N] per hand geom and what it touches (``obj@z``: the object, ``z`` the contact's height
  over the object's centre [mm]; ``table``) at the end of the approach, of the close and of
  the hold; per motor ``f_normal``, ``f_shear`` [N], ``stiffness_class``, ``finger_state`` at
  the end of the close.
- ``--full``: ``pick_trial`` itself (approach to retreat) and its verdict
  (``PickTrial.as_dict``).

``--preshape S`` [s] (0: none; at most ``PRESHAPE_MAX``): before the approach the operator
sends ``close`` with the object's posture, and ``hold`` S seconds later, so that the hand
comes in part-closed (the posture's closure frozen where S of the ramp put it: the thumb's
A/A first, the F/E motors ``FE_CLOSE_DELAY`` later; docs/hit_hand.md); then the trial's
``close``. ``--thumb-ref S`` (0-1; none by default): before the approach the thumb's A/A
motor is held at the end of its range and its F/E motor at S of its range
(``SensorimotorController.set_reference``, for the whole trial: position only, no reflex cap),
so that the thumb comes in flexed under the palm instead of ~70 mm out of it while the long
fingers stay open (what no close-and-hold does: all F/E motors share one ramp); with
``--release`` the two references are dropped at the trial's ``close`` and the controller's
closure of those motors starts from where they were held (the probe writes the controller's
posture state: what a pre-shape in the controller would do), so that the reflex, not the
reference, drives the thumb. ``--param NAME=VALUE``: the sensorimotor parameter set for the
trial (``SensorimotorController.set_params``; validated, e.g. ``contact_margin=1.0``).
Importing it runs nothing. Units: lengths [m] in, [mm]/[cm] out as named; forces
[N]; wall time [s].
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

from controllers.errors import ParameterError
from server.experiments.sensorimotor_grasping_trial import (
    ADDED,
    CLOSE_S,
    GRASPS,
    HOLD_S,
    JITTER,
    MODES,
    _Rig,
    pick_trial,
)
from sim.errors import ConfigError
from sim.hands import hit
from sim.objects import GRASP_KINDS, Grasp, get_object

#: ``--pose`` fields after the kind, in order (roll and pitch may be left off: 0).
POSE_FIELDS = ("dx", "dy", "dz", "roll", "pitch")
#: Longest pre-shape close [s] (the F/E ramp is 1 s after its 0.4 s delay).
PRESHAPE_MAX = 2.0
#: Per-motor telemetry read at the end of the close.
TELEMETRY = ("f_normal", "f_shear", "stiffness_class", "finger_state")


def parse_pose(text: str) -> Grasp:
    """``kind,dx,dy,dz[,roll[,pitch]]`` -> a validated ``Grasp`` (ConfigError naming the
    field and its range)."""
    kind, *vals = (v.strip() for v in text.split(","))
    if kind not in GRASP_KINDS:
        raise ConfigError(f"pose: kind must be one of {GRASP_KINDS}, got {kind!r}")
    if not 3 <= len(vals) <= len(POSE_FIELDS):
        raise ConfigError(
            f"pose: need kind and 3 to 5 numbers {POSE_FIELDS} [m, m, m, rad, rad], got {text!r}"
        )
    try:
        nums = [float(v) for v in vals]
    except ValueError as e:
        raise ConfigError(f"pose: {POSE_FIELDS} must be numbers, got {text!r}") from e
    return Grasp(kind, **dict(zip(POSE_FIELDS, nums, strict=False)))


def parse_params(items: list[str]) -> dict[str, float]:
    """``NAME=VALUE`` items -> {name: value} (ConfigError naming the item; the controller
    checks the names and ranges)."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError as e:
            raise ConfigError(f"param: must be NAME=NUMBER, got {item!r}") from e
    return out


@contextlib.contextmanager
def posed(obj: str, grasp: Grasp | None) -> Iterator[None]:
    """The hand's grasp pose of `obj` replaced by `grasp` (None: unchanged) while inside."""
    if grasp is None:
        yield
        return
    had = obj in hit.GRASPS
    old = hit.GRASPS.get(obj)
    hit.GRASPS[obj] = grasp
    try:
        yield
    finally:
        if had and old is not None:
            hit.GRASPS[obj] = old
        else:
            hit.GRASPS.pop(obj, None)


def contacts(r: _Rig) -> dict[str, float]:
    """The hand's contact normal forces [N] per ``hand geom>what`` (``obj@z``: the object,
    z the contact's height over its centre [mm]; else the other geom's name)."""
    m, d = r.p.model, r.p.data
    out: dict[str, float] = {}
    f6 = np.zeros(6)
    z0 = float(r.p.monitor.object_position[2])
    for j in range(d.ncon):
        c = d.contact[j]
        g1, g2 = int(c.geom1), int(c.geom2)
        if r._hand[g1] == r._hand[g2]:
            continue  # no hand geom, or two of them
        hg, og = (g1, g2) if r._hand[g1] else (g2, g1)
        mujoco.mj_contactForce(m, d, j, f6)
        other = f"obj@{(float(c.pos[2]) - z0) * 1e3:+.0f}" if r._obj[og] else m.geom(og).name
        key = f"{m.geom(hg).name.removesuffix('_g')}>{other}"
        out[key] = round(out.get(key, 0.0) + float(f6[0]), 1)
    return out


def quick_probe(
    obj: str,
    mode: str,
    seed: int,
    preshape: float = 0.0,
    thumb_ref: float | None = None,
    release: bool = False,
    params: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Approach, close, lift, hold (``pick_trial``'s jitter and mass for `seed`) with the
    contacts at each stage; see the module docstring."""
    if not 0.0 <= preshape <= PRESHAPE_MAX:
        raise ConfigError(f"preshape: must be in [0, {PRESHAPE_MAX}] s, got {preshape}")
    if thumb_ref is not None and not 0.0 <= thumb_ref <= 1.0:
        raise ConfigError(f"thumb_ref: must be in [0, 1] of the thumb F/E's range, got {thumb_ref}")
    w0 = time.perf_counter()
    spec = get_object(obj)
    grasp = GRASPS.get(obj)
    if grasp is None:
        raise ConfigError(f"object: {obj!r}; choose one of {list(GRASPS)}")
    rng = np.random.default_rng(seed)  # the same draws as pick_trial
    dx, dy = (float(v) for v in rng.uniform(-JITTER, JITTER, 2))
    lo, hi = ADDED.get(obj, (0.0, 0.1 * spec.mass))
    added = float(rng.uniform(lo, hi))
    if release and thumb_ref is None:
        raise ConfigError("release: needs thumb_ref (the references it releases)")
    r = _Rig(obj, mode, seed)
    ctl = r.s.controller
    if params:
        ctl.set_params(**params)
    r.run(0.2)
    names = list(ctl.names)
    aa, fe = names.index("thumb_aa"), names.index("thumb_fe")
    if thumb_ref is not None:
        ctl.set_reference(ctl._lo[aa] + ctl._span[aa], aa)
        ctl.set_reference(ctl._lo[fe] + thumb_ref * ctl._span[fe], fe)
        r.run(1.0)  # the thumb swings in (A/A, then F/E) before the arm moves
    if preshape > 0.0:
        r.s.send_intent("close", grasp)
        r.run(preshape)
        r.s.send_intent("hold", None)
        r.run(0.05)
    r.segment("approach", dx=dx, dy=dy)
    tcp_mm = r.p.data.site_xpos[r.p.model.site("hand_tcp").id][2] - r.p.monitor.object_position[2]
    at_approach = contacts(r)
    if release and thumb_ref is not None:
        ctl.set_reference(None, aa)
        ctl.set_reference(None, fe)
        ctl._c[aa], ctl._c[fe] = 1.0, thumb_ref  # the closure resumes from the pre-shape
    r.s.send_intent("close", grasp)
    r.run(CLOSE_S)
    at_close = contacts(r)
    tel = r.s._telemetry
    motors = {k: [round(float(v), 1) for v in tel[k]] for k in TELEMETRY if k in tel}
    peak_close = float(r.p.object_status().peak_grip_force)
    r.p.add_object_mass(added)
    n0 = len(r.trace["height"])
    r.segment("lift", height=0.15)
    r.run(HOLD_S)
    h = np.array(r.trace["height"][n0:] or [0.0])
    st = r.p.object_status()
    return {
        "object": obj,
        "mode": mode,
        "seed": seed,
        "pose": list(_pose(obj)),
        "preshape_s": preshape,
        "thumb_ref": thumb_ref,
        "release": release,
        "params": params or {},
        "lifted_cm": round(float(h.max()) * 100, 1),
        "end_cm": round(float(h[-1]) * 100, 1),
        "peak_close_n": round(peak_close, 1),
        "peak_grip_n": round(float(st.peak_grip_force), 1),
        "damaged": bool(st.damaged),
        "dent_mm": round(r.dent * 1e3, 2),
        "tcp_over_object_mm": round(float(tcp_mm) * 1e3),
        "contacts_approach": at_approach,
        "contacts_close": at_close,
        "contacts_hold": contacts(r),
        "motors_close": motors,
        "wall_s": round(time.perf_counter() - w0, 1),
    }


def _pose(obj: str) -> tuple[Any, ...]:
    g = hit.GRASPS.get(obj) or get_object(obj).grasp
    return (g.kind, g.dx, g.dy, g.dz, g.roll, g.pitch)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sensorimotor_grasping_probe", description=__doc__)
    ap.add_argument("object", choices=sorted(GRASPS))
    ap.add_argument("--mode", choices=MODES, default="sensorimotor")
    ap.add_argument("--seed", type=int, nargs="+", default=[0])
    ap.add_argument("--pose", default=None, help="kind,dx,dy,dz[,roll[,pitch]] (write --pose=)")
    ap.add_argument("--preshape", type=float, default=0.0, help="close -> hold after S [s]")
    ap.add_argument("--thumb-ref", type=float, default=None, help="thumb F/E held at S (0-1)")
    ap.add_argument("--release", action="store_true", help="thumb references off at the close")
    ap.add_argument("--param", action="append", default=[], help="NAME=VALUE (set_params)")
    ap.add_argument("--full", action="store_true", help="pick_trial and its verdict")
    a = ap.parse_args(argv)
    try:
        grasp = parse_pose(a.pose) if a.pose else None
        params = parse_params(a.param)
        if a.full and (a.preshape or a.thumb_ref is not None or params):
            raise ConfigError(
                "preshape, thumb_ref, param: --full runs pick_trial as the experiment does"
            )
        with posed(a.object, grasp):
            for seed in a.seed:
                if a.full:
                    row = pick_trial(a.object, a.mode, seed).as_dict()
                    row["pose"] = list(_pose(a.object))
                else:
                    row = quick_probe(
                        a.object, a.mode, seed, a.preshape, a.thumb_ref, a.release, params
                    )
                print(json.dumps(row), flush=True)
    except (ConfigError, ParameterError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
