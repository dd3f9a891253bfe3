"""The ih2-slip experiment's pushes, instrumented or with other gains (docs/ih2.md, *The slip
term's path to the fingertip*).

``python -m server.experiments.ih2_slip_probe trace OBJECT TRIAL [NAME=VALUE ...]``
    One push of the experiment (the object's grasp with the slip term, trial `TRIAL`'s seeded
    push), printed at 1 ms for its first 30 ms, every 10 ms to 150 ms, then at 0.2, 0.4 and
    1 s: alpha, e_s [count], thumb and index slider reference and position [count], cable
    tension [N], true fingertip normal force [N], FSR reading [N], the object's displacement
    relative to the pads [mm] and the pads' slip speed [mm/s].
``python -m server.experiments.ih2_slip_probe counts OBJECTS TRIALS [NAME=VALUE ...]``
    The experiment's outcomes (both variants, `TRIALS` pushes per object, comma-separated
    `OBJECTS`) with controller parameters overridden (``kp3`` only in the slip-term variant):
    compensated, dropped and detected counts.
``python -m server.experiments.ih2_slip_probe pair OBJECT TRIALS [NAME=VALUE ...]``
    The same pushes (comma-separated trial numbers) with and without the slip term, side by
    side: outcome, first alpha [ms], alpha samples and samples over the threshold the pinch
    rule rejects in the first 100 ms, e_s [count] at 20 / 50 / 100 / 300 ms, the true tip
    force (thumb + index) with minus without [N] at the same times, the first time a tip
    reads 0 [ms], the times the object is 5 and 20 mm off [ms] and how long it slides [ms]
    (:func:`pair_metrics`).
``python -m server.experiments.ih2_slip_probe margin OBJECTS [NAME=VALUE ...]``
    The grip's safety margin after the experiment's grasp without the slip term: a downward
    force on the object ramped at MARGIN_RATE until it has moved SLIP_MM on the pads; the
    extra load it held, as a fraction of its weight (:func:`margin`).
``python -m server.experiments.ih2_slip_probe oppose [DX DZ]``
    The thumb-index pad gaps [mm, 5 mm bins] at which both pads face the line joining them
    within OPPOSE_DEG, from the controller's kinematics (thumb A/A 40-80 deg, both cable
    tensions 0-14 N), with the thumb's base moved by DX along the palm (towards the fingers)
    and DZ along its normal [m] (docs/ih2.md, *35 mm ball*).

Parameters are :class:`~controllers.ih2_force_slip.ForceSlipParams` names, and
``object_friction`` (the set-up's object-pad friction coefficient, ``ih2_slip.OBJECT_FRICTION``).
"""

from __future__ import annotations

import copy
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any, cast

import numpy as np

from controllers.ih2_force_slip import INDEX, THUMB, TM_MAX, Chain, forward, joint_angles
from server.experiments import ih2_slip as X

#: Largest angle [deg] between a pad's normal and the line to the other pad for "opposed".
OPPOSE_DEG = 30.0
#: Trace sample indices [ms after the push onset] that :func:`trace` prints.
PRINTED_MS = (*range(0, 30, 3), *range(30, 150, 10), 200, 400, 999)


def _rig(obj: str, variant: str, params: dict[str, float]) -> tuple[X._Rig, int]:
    """The experiment's rig of `obj` in `variant` with `params` ([kp3] only with the slip
    term), grasped and settled as the experiment does (:func:`ih2_slip.grasped`: K_p3 = 0 in
    the grasp, the variant's from the push); its seed."""
    seed = 1 + X.OBJECTS.index(obj)
    if "object_friction" in params:  # the set-up's, not a controller parameter
        X.OBJECT_FRICTION = params["object_friction"]
    own = {
        k: v
        for k, v in params.items()
        if k != "object_friction" and not (k == "kp3" and variant == "no_slip_term")
    }
    rig, _ = X.grasped(obj, variant, seed, **own)
    return rig, seed


def trace(obj: str, trial: int, params: dict[str, float]) -> list[tuple[float, ...]]:
    """Rows at 1 ms of trial `trial` of `obj` with the slip term: (ms, alpha, e_s, slider
    ref / position thumb, index [count], tension thumb, index [N], tip force thumb, index
    [N], FSR thumb, index [N], displacement [mm], slip speed thumb, index [mm/s])."""
    rig, seed = _rig(obj, "slip_term", params)
    rng = np.random.default_rng(seed * 1000 + trial)
    mag = float(rng.uniform(*X.PUSH_N))
    ang = float(rng.uniform(0.0, 2.0 * math.pi))
    force = mag * X.push_direction(rig, ang)
    before = rig.relative()
    p = rig.plant
    rows: list[tuple[float, ...]] = []
    for k in range(int(X.OBSERVE_S * 1000)):
        p.data.xfrc_applied[rig.body][:3] = force if k < int(X.PUSH_S * 1000) else 0.0
        X.control_step(p, rig.ctl)
        p.step(p.substeps)
        tm, tr = rig.ctl.telemetry(), p.truth()
        v = rig.slip_speed()
        tip = tr.tip_normal_force
        ref, x = cast(list[float], tm["slider_ref"]), cast(list[float], tm["slider"])
        num = {
            k: float(cast(float, tm[k])) for k in ("alpha", "slip_term", "fsr_thumb", "fsr_index")
        }
        rows.append(
            (float(k), num["alpha"], num["slip_term"], ref[0], x[0], ref[1], x[1],
             float(tr.tendon_tension[0]), float(tr.tendon_tension[1]), tip.get("thumb", 0.0),
             tip.get("index", 0.0), num["fsr_thumb"], num["fsr_index"],
             float(np.linalg.norm(rig.relative() - before)) * 1e3, v[0] * 1e3, v[1] * 1e3)
        )  # fmt: skip
    print(f"{obj} trial {trial}: push {mag:.2f} N at {math.degrees(ang):.0f} deg, {params}")
    return rows


#: Times after the push onset [ms] at which :func:`pair_metrics` samples e_s and the tip force.
PAIR_MS = (20, 50, 100, 300)


def pair_metrics(rows: list[tuple]) -> dict[str, Any]:
    """Per-trial numbers of one trial's trace (rows of :data:`ih2_slip.TRACE_COLUMNS` at 1 ms):
    first alpha [ms]; alpha samples and rejected samples (over the threshold, alpha 0: the pinch
    rule, e.g. a pad bouncing to 0) in the first 100 ms; e_s [count] and the true tip forces'
    sum [N] at PAIR_MS; the first sample a true tip force is 0 [ms]; the first time the object
    is 5 / 20 mm off its pre-push place on the pads [ms]; sliding time (either pad faster than
    the stick speed, 2 mm/s) [ms]."""
    a = np.array(rows)
    t = np.rint(a[:, 0] * 1e3)
    alpha, rate, disp = a[:, 4], a[:, 3], a[:, 5]
    first = np.flatnonzero(alpha > 0)
    early = t <= 100
    off = np.flatnonzero(np.minimum(a[:, 12], a[:, 13]) <= 0.0)

    def at(col: int, ms: int) -> float:
        return float(a[min(ms, len(a) - 1), col])

    def cross(mm: float) -> float | None:
        k = np.flatnonzero(disp > mm)
        return float(t[k[0]]) if k.size else None

    return {
        "alpha_ms": float(t[first[0]]) if first.size else None,
        "alpha_100": int(np.count_nonzero(alpha[early] > 0)),
        "rejected_100": int(np.count_nonzero((rate[early] > 0.15) & (alpha[early] == 0))),
        "e_s": [round(at(8, ms), 1) for ms in PAIR_MS],
        "tip": [round(at(12, ms) + at(13, ms), 3) for ms in PAIR_MS],
        "off_ms": float(t[off[0]]) if off.size else None,
        "t5_ms": cross(5.0),
        "t20_ms": cross(20.0),
        "slide_ms": int(np.count_nonzero(np.maximum(a[:, 6], a[:, 7]) > 2.0)),
    }


def pair(obj: str, trials: list[int], params: dict[str, float]) -> list[dict[str, Any]]:
    """Trials `trials` of `obj` with and without the slip term: per trial and variant the
    push, the outcome and :func:`pair_metrics`."""
    out: list[dict[str, Any]] = []
    rigs = {v: _rig(obj, v, params) for v in X.VARIANTS}
    for i in trials:
        row: dict[str, Any] = {"trial": i}
        for v, (rig, seed) in rigs.items():
            t = X._trial(copy.deepcopy(rig), np.random.default_rng(seed * 1000 + i))
            m = pair_metrics(t.pop("trace"))
            row[v] = {**t, **m}
        out.append(row)
    return out


#: Ramp rate of the margin probe's downward load [N/s] and its end [N].
MARGIN_RATE, MARGIN_MAX = 1.0, 3.0
#: Displacement on the pads [mm] that counts as the grip's slip in the margin probe.
SLIP_MM = 1.0


def margin(obj: str, params: dict[str, float]) -> dict[str, float | None]:
    """The settled grasp of `obj` (no slip term) under a downward load ramped at MARGIN_RATE:
    the weight W [N], the steady FSR readings [N], the extra load [N] at which the object has
    moved SLIP_MM on the pads and the margin (extra load / W) (None: held to MARGIN_MAX)."""
    rig, _ = _rig(obj, "no_slip_term", params)
    m, p = rig.plant.model, rig.plant
    weight = float(m.body_subtreemass[rig.body]) * 9.81
    tm = rig.ctl.telemetry()
    before = rig.relative()
    extra: float | None = None
    n = int(MARGIN_MAX / MARGIN_RATE * 1000)
    for k in range(n):
        load = MARGIN_RATE * k / 1000.0
        p.data.xfrc_applied[rig.body][:3] = (0.0, 0.0, -load)
        X.control_step(p, rig.ctl)
        p.step(p.substeps)
        if np.linalg.norm(rig.relative() - before) * 1e3 > SLIP_MM:
            extra = load
            break
    return {
        "weight_n": round(weight, 3),
        "fsr_thumb": float(cast(float, tm["fsr_thumb"])),
        "fsr_index": float(cast(float, tm["fsr_index"])),
        "extra_n": extra,
        "margin": round(extra / weight, 3) if extra is not None else None,
    }


def _margin(args: tuple[str, dict[str, float]]) -> dict[str, Any]:
    return {"object": args[0], **margin(*args)}


def _counts(args: tuple[str, str, int, dict[str, float]]) -> dict[str, Any]:
    obj, variant, n, params = args
    rig, seed = _rig(obj, variant, params)
    tm = rig.ctl.telemetry()
    held0 = float(cast(float, tm["fsr_thumb"])) > 0.0 and float(cast(float, tm["fsr_index"])) > 0.0
    out = []
    for i in range(n if held0 else 0):
        t = X._trial(copy.deepcopy(rig), np.random.default_rng(seed * 1000 + i))
        t.pop("trace")
        out.append(t)
    return {
        "object": obj,
        "variant": variant,
        "held_before": held0,
        "compensated": [i for i, t in enumerate(out) if t["compensated"]],
        "lost": [i for i, t in enumerate(out) if not t["compensated"]],
        "dropped": [i for i, t in enumerate(out) if not t["held"]],
        "detected": sum(t["slip_detected"] for t in out),
        "trials": len(out),
    }


def counts(objs: list[str], n: int, params: dict[str, float]) -> list[dict[str, Any]]:
    """Both variants of each of `objs`, `n` pushes each, with `params` (2 processes)."""
    jobs = [(o, v, n, params) for o in objs for v in X.VARIANTS]
    with ProcessPoolExecutor(2) as ex:
        return list(ex.map(_counts, jobs))


def opposed_gaps(dx: float = 0.0, dz: float = 0.0) -> dict[int, tuple[float, float]]:
    """{gap [mm, 5 mm bin]: (worst pad angle [deg], thumb A/A [deg])} of the poses where both
    pads face each other within OPPOSE_DEG, the thumb chain moved by (dx, 0, dz) [m]."""
    move = np.array([dx, 0.0, dz])
    thumb = Chain(
        THUMB.anchors + move, THUMB.axes, THUMB.pad + move, THUMB.normal, THUMB.cable,
        THUMB.stiffness, THUMB.q_max,
    )  # fmt: skip
    index = [forward(INDEX, joint_angles(INDEX, t))[:2] for t in np.arange(0.0, 15.0)]
    out: dict[int, tuple[float, float]] = {}
    for aa in np.radians(np.arange(40.0, 84.0, 4.0)):
        for t in np.arange(0.0, 15.0):
            q = np.concatenate([[min(aa, TM_MAX)], joint_angles(thumb, t)[1:]])
            p_t, n_t, _, _ = forward(thumb, q)
            for p_i, n_i in index:
                d = p_i - p_t
                gap = float(np.linalg.norm(d))
                u = d / gap
                worst = math.degrees(
                    max(
                        math.acos(np.clip(n_t @ u, -1.0, 1.0)),
                        math.acos(np.clip(-n_i @ u, -1.0, 1.0)),
                    )
                )
                k = int(gap * 1000.0) // 5 * 5
                if worst <= OPPOSE_DEG and (k not in out or out[k][0] > worst):
                    out[k] = (round(worst, 1), round(math.degrees(aa), 1))
    return out


def _params(args: list[str]) -> dict[str, float]:
    return {k: float(v) for k, v in (a.split("=", 1) for a in args)}


def main(argv: list[str]) -> int:
    if len(argv) >= 3 and argv[0] == "trace":
        rows = trace(argv[1], int(argv[2]), _params(argv[3:]))
        for k in PRINTED_MS:
            r = rows[k]
            print(
                f"{k:4d} ms a{int(r[1])} e_s {r[2]:6.1f} | ref/x thumb {r[3]:6.1f}/{r[4]:6.1f} "
                f"index {r[5]:6.1f}/{r[6]:6.1f} | T {r[7]:5.2f}/{r[8]:5.2f} N | tip "
                f"{r[9]:4.2f}/{r[10]:4.2f} N | FSR {r[11]:.1f}/{r[12]:.1f} | d {r[13]:5.1f} mm "
                f"| v {r[14]:4.0f}/{r[15]:4.0f} mm/s"
            )
        return 0
    if len(argv) >= 3 and argv[0] == "counts":
        for r in counts(argv[1].split(","), int(argv[2]), _params(argv[3:])):
            print(
                f"{r['object']:8s} {r['variant']:13s} "
                f"compensated {len(r['compensated'])}/{r['trials']} detected {r['detected']} "
                f"lost {r['lost']} dropped {r['dropped']}"
            )
        return 0
    if len(argv) >= 3 and argv[0] == "pair":
        trials = [int(v) for v in argv[2].split(",")]
        for r in pair(argv[1], trials, _params(argv[3:])):
            w = r["slip_term"]
            print(
                f"{argv[1]} trial {r['trial']}: push {w['push_n']:.2f} N at "
                f"{w['push_dir_deg']:.0f} deg"
            )
            tip0 = r["no_slip_term"]["tip"]
            for v in X.VARIANTS:
                m = r[v]
                dtip = [round(a - b, 2) for a, b in zip(m["tip"], tip0, strict=True)]
                print(
                    f"  {v:13s} comp {int(m['compensated'])} held {int(m['held'])} "
                    f"final {m['final_disp_mm']:5.1f} mm | alpha@{m['alpha_ms']} n100 "
                    f"{m['alpha_100']} rej100 {m['rejected_100']} | e_s {m['e_s']} | tip "
                    f"{m['tip']} d {dtip} | off@{m['off_ms']} 5mm@{m['t5_ms']} "
                    f"20mm@{m['t20_ms']} slide {m['slide_ms']} ms"
                )
        return 0
    if len(argv) >= 2 and argv[0] == "margin":
        with ProcessPoolExecutor(2) as ex:
            jobs = [(o, _params(argv[2:])) for o in argv[1].split(",")]
            for r in ex.map(_margin, jobs):
                print(r)
        return 0
    if argv and argv[0] == "oppose":
        dx, dz = (float(v) for v in argv[1:3]) if len(argv) >= 3 else (0.0, 0.0)
        gaps = opposed_gaps(dx, dz)
        print(
            f"thumb moved by ({dx}, 0, {dz}) m: smallest opposed gap {min(gaps, default=None)} mm"
        )
        for k in sorted(gaps):
            print(f"  {k:3d} mm: worst pad angle {gaps[k][0]} deg at thumb A/A {gaps[k][1]} deg")
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
