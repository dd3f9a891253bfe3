"""002 §IV on the plant: the IH2 pinches each object at its Table II force, an impulsive push
once the grip is steady, with and without the slip term (K_p3 = 4 vs 0).

Set-up (our choices, docs/ih2.md). The object sits on a 16 mm fixed pedestal 6 cm above the
table (the scene's ``blocker``) so the opposed thumb clears the table; the palm faces down,
pitched 29 deg fingers-down so the thumb-index pinch axis is horizontal; the TCP is placed so
the object's centre is at the hand-frame pinch point ``PINCH[obj]`` (found from the controller's
kinematics: the thumb and index pads facing each other across the object; the hand raised by
``GRIP_ABOVE_CENTRE_M`` so the pads grip the glass near its rim), the thumb's A/A at
``AA_PRESET[obj]`` (our model's opposition angle: 002's 86 deg lies past our TM range and
opposes the pads less). The object-pad friction is OBJECT_FRICTION (0.6: the Table II grips
then hold the 60 mm ball and the glass with a safety margin over their weight of 37 % and
31 %, measured, inside the humans' 16-42 % (000), from whom 002 took these forces; at 1.0 the
margins were 124 % and 113 % and no push needed more grip than the steady one: docs/ih2.md,
*Why the slip term changed no outcome, and the friction*). Protocol per object: preshape
above the object (1.5 s), down (1 s), grasp (``force_slip``, GRASP_S), lift by LIFT_M
(LIFT_S), settle (1 s), all with K_p3 = 0, so both variants push from the same grasp
(:func:`grasped`); the state is then copied for each trial, the variant's K_p3 set (the slip
integral cleared), and the object pushed with a force of magnitude uniform in PUSH_N for
PUSH_S in a direction uniform in the plane tangential to the pads (perpendicular to the
thumb-index pinch axis; angle 0 horizontal, 90 deg down, seeded per trial), and watched for
OBSERVE_S. A push along the pinch axis unloads a pad rather than making the object slip over
it; the range runs from a third of the grip's friction capacity 2 mu F_n to 1.25 times it
(docs/ih2.md, *The push*).

Per trial: slip detected (alpha within DETECT_WINDOW_S of the push) and its latency; the
object's displacement relative to the fingertips (the midpoint of the thumb and index pads, in
the hand frame); compensated = not dropped (both FSRs still loaded at the end) and the
relative displacement stopped (moved < STOP_MM over the last STOP_WINDOW_S) within BOUND_MM of
where it was before the push; the peak FSR force. Per object: the steady force-tracking error
before the pushes.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import mujoco
import numpy as np

from controllers.ih2_force_slip import TABLE_II, ForceSlipController, ForceSlipParams
from server.experiments import claims_line
from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from sim.adapters import actuator_limits, control_frame
from sim.control_loop import control_step
from sim.hands import get_hand
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.segments import R_PALM_DOWN

NAME = "ih2-slip"
DESCRIPTION = "002 §IV: IH2 pinch at Table II forces, impulsive pushes, slip term on vs off"
HANDS = ("ih2",)
OBJECTS = ("ball_60", "ball_35", "glass")
#: Hand-frame pinch point [m] (object centre) per object.
PINCH: dict[str, tuple[float, float, float]] = {
    "ball_60": (0.129, 0.034, 0.0675),
    "ball_35": (0.125, 0.033, 0.066),
    "glass": (0.130, 0.034, 0.067),
}
#: Height [m] above the object's centre at which the pads grip it (the hand that much
#: higher): the 100 mm glass's rim otherwise touches the pitched palm, which then presses the
#: glass onto the pedestal (8 N palm, 16 N pedestal contact at the first grasp alpha). With
#: the moved thumb 20 mm (35 mm, as for the SoftHand's thumb base, grips it 10 mm nearer the
#: rim and loses 9 of 30 pushes; docs/ih2.md, *35 mm ball*).
GRIP_ABOVE_CENTRE_M: dict[str, float] = {"ball_60": 0.0, "ball_35": 0.0, "glass": 0.02}
#: Thumb A/A preset [deg] per object (our model's opposition, see the module docstring).
AA_PRESET: dict[str, float] = {"ball_60": 69.0, "ball_35": 76.0, "glass": 70.0}
PITCH_DEG = 29.0
PEDESTAL_M = 0.06
#: Object-pad sliding friction [-]: the Table II grips' measured safety margin over the
#: weight is then 37 % (60 mm ball) and 31 % (glass), inside the humans' 16-42 % (000).
OBJECT_FRICTION = 0.6
OBJECT_XY = (0.72, 0.0)
TABLE_Z = 0.72
GRASP_S, LIFT_M, LIFT_S = 5.0, 0.03, 1.0
#: Push magnitude range [N]: from a third of the grip's friction capacity to 1.25 times it
#: (2 mu F_n = 0.96 N at mu 0.6, F_n 0.8 N; the 60 mm ball's weight takes 0.57 N of it). The
#: rule of the earlier 0.5-2 N at mu 1.0, rescaled with the friction.
PUSH_N = (0.3, 1.2)
PUSH_S = 0.02
OBSERVE_S = 1.0
DETECT_WINDOW_S = 0.3
BOUND_MM, STOP_MM, STOP_WINDOW_S = 20.0, 1.0, 0.2
#: Force tracking bound [N]: the FSR's resolution. The integral loop settles where the
#: 0.2 N-quantised reading balances the reference, i.e. on the grid point within half a step
#: of it (+- 0.1 N) plus the reading's noise and rounding toggles: within one step.
TRACK_BOUND_N = 0.2
#: Bound on the median slip-detection latency per object [ms] (002 gives none; measured on the
#: full run: 29 ms ball, 25 ms glass; docs/ih2.md).
LATENCY_BOUND_MS = 50.0
#: Trials per object and variant.
TRIALS_FULL, TRIALS_QUICK = 30, 2
TCP_IN_HAND = np.array([0.0575, 0.0, 0.02])
VARIANTS = {"slip_term": 4.0, "no_slip_term": 0.0}


def set_object_friction(m: mujoco.MjModel, body: int, mu: float) -> None:
    """The rig's object-pad sliding friction `mu` [-] on every contact with `body`'s geoms:
    the geoms' own (the priority rule) and, as the IH2 has a skin
    (``HandSpec.skin_friction``: the hand-object contacts are explicit pairs that took the
    glove's 1.0 at compile time), every pair with one of them. The rig's objects (balls,
    glass) take the set-up's 0.6, not the glove's 1.0 of the console's mug grasp (docs/ih2.md,
    *Why the slip term changed no outcome, and the friction*)."""
    geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == body}
    for g in geoms:
        m.geom_friction[g, 0] = mu
    for k in range(m.npair):
        if m.pair_geom1[k] in geoms or m.pair_geom2[k] in geoms:
            m.pair_friction[k, 0:2] = mu


def _rotation() -> np.ndarray:
    t = math.radians(PITCH_DEG)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ R_PALM_DOWN


class _Rig:
    """Plant, controller and the ids of one object's set-up."""

    def __init__(self, obj: str, kp3: float, seed: int) -> None:
        cfg = SceneConfig(
            object_name=obj,
            object_xy=OBJECT_XY,
            hand=get_hand("ih2").spec,
            seed=seed,
            blocker=(OBJECT_XY[0], OBJECT_XY[1], TABLE_Z + PEDESTAL_M - 0.008),
        )
        self.plant = p = Plant(cfg)
        m, d = p.model, p.data
        self.body = m.body("object").id
        adr = m.jnt_qposadr[m.body_jntadr[self.body]]
        d.qpos[adr + 2] += PEDESTAL_M
        mujoco.mj_forward(m, d)
        set_object_friction(m, self.body, OBJECT_FRICTION)
        f_i, f_t = TABLE_II[obj]
        params = ForceSlipParams(
            f_ref_index=f_i, f_ref_thumb=f_t, kp3=kp3, aa_preset=AA_PRESET[obj]
        )
        self.ctl = ForceSlipController(actuator_limits(p), params, dt=p.substeps * p.dt)
        self.ctl.reset(control_frame(p, p.read_sensors()))
        self.hb = m.body("hand_base").id
        self.pads = [m.site(f"{f}_pad").id for f in ("thumb", "index")]
        self.R = _rotation()
        c = d.xpos[self.body].copy()
        self.goal = c - self.R @ (np.array(PINCH[obj]) - TCP_IN_HAND)
        self.goal[2] += GRIP_ABOVE_CENTRE_M[obj]

    def run(self, ticks: int, rows: list | None = None) -> None:
        p = self.plant
        for _ in range(ticks):
            control_step(p, self.ctl)
            p.step(p.substeps)
            if rows is not None:
                tm = self.ctl.telemetry()
                v = self.slip_speed()
                tr = p.truth()
                tip = tr.tip_normal_force
                ref, x = cast(list[float], tm["slider_ref"]), cast(list[float], tm["slider"])
                rows.append(
                    (p.time, tm["fsr_thumb"], tm["fsr_index"], tm["slip_rate"], tm["alpha"],
                     *self.relative(), v[0], v[1], tm["slip_term"], ref[1], x[1],
                     float(tr.tendon_tension[1]), tip.get("thumb", 0.0), tip.get("index", 0.0))
                )  # fmt: skip

    def slip_speed(self) -> tuple[float, float]:
        """Slip speed [m/s] of the thumb and index pads' contacts at the last FSR read
        (``sim.hands.ih2.PadSensors``; 0, 0 for a plant without sliding-sensitive pads)."""
        pads = self.plant.pad_fsr
        v = getattr(pads, "slip_speed", None) or {}
        return float(v.get("thumb", 0.0)), float(v.get("index", 0.0))

    def relative(self) -> np.ndarray:
        """Object centre relative to the pads' midpoint, hand frame (3,) [m]."""
        d = self.plant.data
        R = d.xmat[self.hb].reshape(3, 3)
        mid = 0.5 * (d.site_xpos[self.pads[0]] + d.site_xpos[self.pads[1]])
        return R.T @ (d.xpos[self.body] - mid)

    def grasp(self) -> list[tuple]:
        """Preshape, down, grasp, lift, settle; returns the rows of the grasp and settle."""
        p, ms = self.plant, 1000
        self.ctl.set_mode("preshape")
        p.move_to(self.goal + [0.0, 0.0, 0.08], self.R, 1.5)
        self.run(int(1.5 * ms))
        p.move_to(self.goal, self.R, 1.0)
        self.run(int(1.0 * ms))
        self.ctl.set_mode("force_slip")
        rows: list[tuple] = []
        self.run(int(GRASP_S * ms), rows)
        p.move_to(self.goal + [0.0, 0.0, LIFT_M], self.R, LIFT_S)
        self.run(int(LIFT_S * ms), rows)
        self.run(int(1.0 * ms), rows)
        return rows


def push_direction(rig: _Rig, angle: float) -> np.ndarray:
    """Unit push direction (3,) (world) at `angle` [rad] in the plane perpendicular to the
    thumb-index pinch axis: 0 horizontal (along pinch axis x world z), pi / 2 the downward
    direction of that plane."""
    d = rig.plant.data
    axis = d.site_xpos[rig.pads[0]] - d.site_xpos[rig.pads[1]]
    axis = axis / np.linalg.norm(axis)
    u = np.cross(axis, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    w = w if w[2] <= 0.0 else -w
    return math.cos(angle) * u + math.sin(angle) * w


def _trial(rig: _Rig, rng: np.random.Generator) -> dict[str, Any]:
    """One push from the settled grasp `rig` (a copy); its outcome."""
    p = rig.plant
    mag = float(rng.uniform(*PUSH_N))
    ang = float(rng.uniform(0.0, 2.0 * math.pi))
    force = mag * push_direction(rig, ang)
    before = rig.relative()
    t0 = p.time
    rows: list[tuple] = []
    xf = p.data.xfrc_applied[rig.body]
    xf[:3] = force
    rig.run(int(PUSH_S * 1000), rows)
    xf[:3] = 0.0
    rig.run(int((OBSERVE_S - PUSH_S) * 1000), rows)
    a = np.array(rows)
    t, alpha = a[:, 0], a[:, 4]
    rel = a[:, 5:8] - before
    # t, F thumb, F index, |d sqrt(F)|, alpha, |displacement rel. to the pads| [mm], slip
    # speed thumb, index [mm/s], e_s, index slider ref, index slider [count], index cable
    # tension [N], true tip normal force thumb, index [N] (TRACE_COLUMNS)
    trace = [
        (float(r[0] - t0), *r[1:5], float(d * 1e3), float(r[8] * 1e3), float(r[9] * 1e3),
         *r[10:16])
        for r, d in zip(rows, np.linalg.norm(rel, axis=1), strict=True)
    ]  # fmt: skip
    disp = np.linalg.norm(rel, axis=1) * 1e3
    hit = np.flatnonzero((alpha > 0) & (t - t0 <= DETECT_WINDOW_S))
    n_stop = int(STOP_WINDOW_S * 1000)
    moved_late = float(np.linalg.norm(rel[-1] - rel[-n_stop]) * 1e3)
    held = bool(a[-1, 1] > 0.0 and a[-1, 2] > 0.0)
    return {
        "push_n": round(mag, 4),
        "push_dir_deg": round(math.degrees(ang), 2),
        "slip_detected": bool(hit.size),
        "alpha_samples": int(np.count_nonzero(alpha > 0)),
        "latency_ms": round(float(t[hit[0]] - t0) * 1e3, 1) if hit.size else None,
        "final_disp_mm": round(float(disp[-1]), 2),
        "max_disp_mm": round(float(disp.max()), 2),
        "late_motion_mm": round(moved_late, 3),
        "held": held,
        "compensated": held and moved_late < STOP_MM and float(disp[-1]) < BOUND_MM,
        "peak_force_n": round(float(a[:, 1:3].max()), 3),
        "trace": trace,
    }


def grasped(obj: str, variant: str, seed: int, **params: float) -> tuple[_Rig, list[tuple]]:
    """`obj`'s rig grasped, lifted and settled with K_p3 = 0 (the grasp is the same for both
    variants), then set to `variant`'s K_p3 with the slip integral cleared, `params`
    (:class:`ForceSlipParams` names) applied from the start; the grasp's rows."""
    rig = _Rig(obj, 0.0, seed)
    if params:
        rig.ctl.set_params(None, **{k: v for k, v in params.items() if k != "kp3"})
    rows = rig.grasp()
    rig.ctl.set_params(None, kp3=params.get("kp3", VARIANTS[variant]))
    rig.ctl.reset_slip_term()
    return rig, rows


def _job(args: tuple[str, str, int, int]) -> dict[str, Any]:
    """Grasp `obj` with `variant`, then `n` pushes (seeds base_seed + i)."""
    obj, variant, n, base_seed = args
    rig, rows = grasped(obj, variant, base_seed)
    a = np.array(rows)
    steady = a[a[:, 0] >= a[-1, 0] - 0.5]
    f_i, f_t = TABLE_II[obj]
    held0 = bool(steady[-1, 1] > 0.0 and steady[-1, 2] > 0.0)
    trials = []
    trace: list = []
    lost: list = []
    traces: list[np.ndarray] = []
    for i in range(n if held0 else 0):
        t = _trial(copy.deepcopy(rig), np.random.default_rng(base_seed * 1000 + i))
        tr = t.pop("trace")
        traces.append(np.asarray(tr, dtype=np.float32))
        if i == 0 and variant == "slip_term":
            trace = tr
        if not lost and not t["compensated"] and variant == "slip_term":
            lost = [i, tr]
        trials.append(t)
    return {
        "object": obj,
        "variant": variant,
        "grasp_held": held0,
        "alpha_before_push": int(np.count_nonzero(a[:, 4] > 0)),
        "steady_force_n": {
            "thumb": round(float(steady[:, 1].mean()), 3),
            "index": round(float(steady[:, 2].mean()), 3),
        },
        "tracking_error_n": {
            "thumb": round(float(np.abs(steady[:, 1] - f_t).mean()), 3),
            "index": round(float(np.abs(steady[:, 2] - f_i).mean()), 3),
        },
        "trials": trials,
        "trace": trace,
        "lost_trace": lost,
        "traces": traces,
    }


#: Columns of a trial's trace rows (times after the push onset).
TRACE_COLUMNS = (
    "t [s]", "FSR thumb [N]", "FSR index [N]", "|d sqrt(F)| [sqrt(N)/ms]", "alpha",
    "displacement rel. to the pads [mm]", "slip speed thumb [mm/s]", "slip speed index [mm/s]",
    "e_s [count]", "index slider ref [count]", "index slider [count]", "index tension [N]",
    "tip force thumb [N]", "tip force index [N]",
)  # fmt: skip


@dataclass
class SlipResult:
    """The summary; per object the first trial's trace with the slip term (rows of
    :data:`TRACE_COLUMNS`); per object the first push lost with the slip term, as (trial,
    trace) (absent if none was lost); per object the first push compensated with the slip
    term and lost without it, as (trial, trace with, trace without) (absent if none)."""

    summary: dict[str, Any]
    trace: dict[str, list]
    lost: dict[str, tuple[int, list]] = field(default_factory=dict)
    won: dict[str, tuple[int, np.ndarray, np.ndarray]] = field(default_factory=dict)


def run(
    quick: bool = False, progress: Progress | None = None, workers: int = 2, seed: int = 0
) -> SlipResult:
    """Every object x variant (in `workers` processes); deterministic per `seed`."""
    n = TRIALS_QUICK if quick else TRIALS_FULL
    jobs = [(o, v, n, seed + 1 + i) for i, o in enumerate(OBJECTS) for v in VARIANTS]
    if progress is not None:
        progress.total = len(jobs)
    out = run_jobs(_job, jobs, workers, progress, [f"{j[0]} {j[1]}" for j in jobs])
    per: dict[str, dict[str, Any]] = {}
    trace = {}
    lost: dict[str, tuple[int, list]] = {}
    traces = {(r["object"], r["variant"]): r.pop("traces") for r in out}
    for r in out:
        tr = r.pop("trials")
        if r["trace"]:
            trace[r["object"]] = r["trace"]
        r.pop("trace")
        lost_trace = r.pop("lost_trace")
        if lost_trace:
            lost[r["object"]] = (int(lost_trace[0]), lost_trace[1])
        k = len(tr)
        comp = sum(t["compensated"] for t in tr)
        det = [t for t in tr if t["slip_detected"]]
        r.update(
            {
                "trials": k,
                "compensated": comp,
                "compensated_pct": round(100.0 * comp / k, 1) if k else 0.0,
                "slip_detected": len(det),
                "latency_ms_median": float(np.median([t["latency_ms"] for t in det]))
                if det
                else None,
                "peak_force_n_max": max((t["peak_force_n"] for t in tr), default=0.0),
                "final_disp_mm_median": float(np.median([t["final_disp_mm"] for t in tr]))
                if tr
                else None,
                "dropped": sum(not t["held"] for t in tr),
                "details": tr,
            }
        )
        per.setdefault(r["object"], {})[r["variant"]] = r
    tot = {
        v: (
            sum(per[o][v]["compensated"] for o in OBJECTS),
            sum(per[o][v]["trials"] for o in OBJECTS),
        )
        for v in VARIANTS
    }
    pct = {v: round(100.0 * c / t, 1) if t else 0.0 for v, (c, t) in tot.items()}
    paired = {o: _paired(per[o]) for o in OBJECTS}
    n_det = sum(r["detected_held"] for r in paired.values())
    n_less = sum(r["smaller_with_slip_term"] for r in paired.values())
    # tracking over the objects pinched (an object not pinched has no force to track)
    err = [
        per[o][v]["tracking_error_n"][d]
        for o in OBJECTS
        for v in VARIANTS
        for d in ("thumb", "index")
        if per[o][v]["grasp_held"]
    ]
    summary = {
        "experiment": NAME,
        "quick": quick,
        "seed": seed,
        "trials_per_object": n,
        "push_n": list(PUSH_N),
        "push_s": PUSH_S,
        "object_friction": OBJECT_FRICTION,
        "bound_mm": BOUND_MM,
        "objects": per,
        "compensated_pct": pct,
        "paper_compensated_pct": 94.0,
        "tracking_error_n_max": max(err, default=None),
        "paired": paired,
        "claims": {
            "slip_term_compensates_most": pct["slip_term"] > 50.0,
            "slip_term_better_than_without": pct["slip_term"] > pct["no_slip_term"],
            "forces_track_references": bool(err) and max(err) <= TRACK_BOUND_N,
            "slip_term_reduces_displacement": n_det > 0 and n_less > n_det / 2,
            "slips_detected_fast": all(
                per[o]["slip_term"]["latency_ms_median"] is not None
                and per[o]["slip_term"]["latency_ms_median"] < LATENCY_BOUND_MS
                for o in OBJECTS
                if per[o]["slip_term"]["slip_detected"]
            ),
            "slips_detected": all(
                per[o]["slip_term"]["slip_detected"] > 0
                for o in OBJECTS
                if per[o]["slip_term"]["trials"]
            ),
        },
    }
    won: dict[str, tuple[int, np.ndarray, np.ndarray]] = {}
    for o in OBJECTS:
        a, b = (per[o][v]["details"] for v in VARIANTS)
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            if x["compensated"] and not y["compensated"]:
                won[o] = (i, traces[(o, "slip_term")][i], traces[(o, "no_slip_term")][i])
                break
    return SlipResult(summary, trace, lost, won)


def _paired(rows: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The same pushes with and without the slip term (same seeds): over the pushes held in
    both variants whose slip was detected, how many end with a smaller displacement relative
    to the pads with the slip term, and the median difference (with - without) [mm]."""
    pairs = [
        (a, b)
        for a, b in zip(rows["slip_term"]["details"], rows["no_slip_term"]["details"], strict=True)
        if a["held"] and b["held"] and a["slip_detected"]
    ]
    diff = [a["final_disp_mm"] - b["final_disp_mm"] for a, b in pairs]
    return {
        "detected_held": len(pairs),
        "smaller_with_slip_term": sum(d < 0.0 for d in diff),
        "median_disp_change_mm": round(float(np.median(diff)), 2) if diff else None,
    }


#: Time span [s] after the push onset of the lost-push figure.
LOST_FIGURE_S = 0.15


def _lost_figure(res: SlipResult, path: Path) -> None:
    """``ih2-slip-lost.png``: the first push lost with the slip term (the first object that
    lost one) at 1 ms over LOST_FIGURE_S: the true tip forces and the FSR readings, alpha
    and e_s, the index slider's reference and position with its cable tension, and the
    object's displacement relative to the pads."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    obj = next(iter(res.lost), None)
    if obj is None:
        axes[0].set_title("no push was lost with the slip term in this run")
    else:
        trial, rows = res.lost[obj]
        a = np.array(rows)
        a = a[a[:, 0] <= LOST_FIGURE_S]
        t = a[:, 0] * 1e3
        axes[0].plot(t, a[:, 12], label="thumb tip (true)")
        axes[0].plot(t, a[:, 13], label="index tip (true)")
        axes[0].step(t, a[:, 1], where="post", ls="--", label="thumb FSR")
        axes[0].step(t, a[:, 2], where="post", ls="--", label="index FSR")
        axes[0].set_ylabel("F [N]")
        axes[0].legend(loc="upper right", fontsize=7)
        axes[1].step(t, a[:, 4], color="k", where="post", label="alpha")
        axes[1].set_ylabel("alpha")
        ax = axes[1].twinx()
        ax.plot(t, a[:, 8], color="tab:red", label="e_s")
        ax.set_ylabel("e_s [count]", color="tab:red")
        axes[2].plot(t, a[:, 9], label="index slider ref")
        axes[2].plot(t, a[:, 10], label="index slider")
        axes[2].set_ylabel("count")
        axes[2].legend(loc="upper left", fontsize=7)
        ax = axes[2].twinx()
        ax.plot(t, a[:, 11], color="tab:green")
        ax.set_ylabel("index cable tension [N]", color="tab:green")
        axes[3].plot(t, a[:, 5], color="k")
        axes[3].set_ylabel("object rel. to the pads [mm]")
        axes[3].set_xlabel("t after the push onset [ms]")
        axes[0].set_title(f"{obj}, trial {trial}: a push lost with the slip term, at 1 ms")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


#: Time span [s] after the push onset of the paired figure.
PAIRED_FIGURE_S = 0.4


def _paired_figure(res: SlipResult, path: Path) -> None:
    """``ih2-slip-paired.png``: the first push compensated with the slip term and lost
    without it (the first object that has one), both variants over PAIRED_FIGURE_S: the true
    tip forces, alpha and e_s (with), the index slider's reference and position, and the
    object's displacement relative to the pads."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    obj = next(iter(res.won), None)
    if obj is None:
        axes[0].set_title("no push was compensated with the slip term and lost without it")
    else:
        trial, w, wo = res.won[obj]
        for a, v, ls in ((w, "with", "-"), (wo, "without", "--")):
            a = a[a[:, 0] <= PAIRED_FIGURE_S]
            t = a[:, 0] * 1e3
            axes[0].plot(t, a[:, 12] + a[:, 13], ls=ls, label=f"tip forces, thumb + index ({v})")
            axes[2].plot(t, a[:, 9], ls=ls, label=f"index slider ref ({v})")
            axes[2].plot(t, a[:, 10], ls=ls, label=f"index slider ({v})")
            axes[3].plot(t, a[:, 5], ls=ls, label=f"{v} the slip term")
            if v == "with":
                axes[1].step(t, a[:, 4], color="k", where="post", label="alpha")
                ax = axes[1].twinx()
                ax.plot(t, a[:, 8], color="tab:red")
                ax.set_ylabel("e_s [count]", color="tab:red")
        axes[0].set_ylabel("F [N]")
        axes[0].legend(loc="upper right", fontsize=7)
        axes[1].set_ylabel("alpha (with)")
        axes[2].set_ylabel("count")
        axes[2].legend(loc="upper left", fontsize=7)
        axes[3].axhline(BOUND_MM, color="k", lw=0.8)
        axes[3].set_ylabel("object rel. to the pads [mm]")
        axes[3].legend(loc="upper left", fontsize=7)
        axes[3].set_xlabel("t after the push onset [ms]")
        axes[0].set_title(f"{obj}, trial {trial}: the same push with and without the slip term")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_outputs(res: SlipResult, out_dir: Path) -> list[Path]:
    """``ih2-slip.png`` (a Fig. 2-like trial: F, d sqrt(F)/dt, threshold, alpha),
    ``ih2-slip-lost.png`` (the first push lost with the slip term, :func:`_lost_figure`),
    ``ih2-slip-paired.png`` (a push won by the slip term, both variants, :func:`_paired_figure`) and
    ``README.md`` (the per-object table and the claims)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    s = res.summary
    fig_path = out_dir / "ih2-slip.png"
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    obj = next(iter(res.trace), None)
    if obj is not None:
        a = np.array(res.trace[obj])
        t = a[:, 0]
        axes[0].plot(t, a[:, 1], label="thumb FSR")
        axes[0].plot(t, a[:, 2], label="index FSR")
        axes[0].set_ylabel("F [N]")
        axes[0].legend(loc="upper right")
        axes[1].plot(t, a[:, 3], color="tab:red", label="|d sqrt(F)/dt|")
        axes[1].axhline(0.15, color="k", label="threshold 0.15")
        axes[1].set_ylabel("sqrt(N)/ms")
        axes[1].legend(loc="upper right")
        axes[2].step(t, a[:, 4], color="k", where="post")
        axes[2].set_ylabel("alpha")
        axes[3].plot(t, a[:, 6], label="thumb pad slip speed [mm/s]")
        axes[3].plot(t, a[:, 7], label="index pad slip speed [mm/s]")
        axes[3].plot(t, a[:, 5], color="k", label="object rel. to the pads [mm]")
        axes[3].set_ylabel("mm/s, mm")
        axes[3].legend(loc="upper right")
        axes[3].set_xlabel("t after the push onset [s] (first trial)")
        axes[0].set_title(f"{obj}: force, processed signal, threshold, slip flag (002 Fig. 2)")
    fig.tight_layout()
    fig.savefig(fig_path, dpi=100)
    plt.close(fig)
    lost_path = out_dir / "ih2-slip-lost.png"
    _lost_figure(res, lost_path)
    paired_path = out_dir / "ih2-slip-paired.png"
    _paired_figure(res, paired_path)
    lines = [
        "# ih2-slip: 002 §IV pinch, impulsive pushes, slip term on vs off\n",
        "Generated by `teleimpedance experiment ih2-slip` (set-up: "
        "`server/experiments/ih2_slip.py`, docs/ih2.md).\n",
        f"Pushes: {s['push_n'][0]}-{s['push_n'][1]} N for {s['push_s'] * 1e3:.0f} ms, "
        f"random direction tangential to the pads; object-pad friction {s['object_friction']}; "
        f"{s['trials_per_object']} trials per object and variant, from the same grasp "
        f"(K_p3 from the push); compensated = held and stopped within {s['bound_mm']:.0f} mm.\n",
        "| object | variant | F thumb / index [N] (ref) | track err [N] | alpha before the "
        "pushes | compensated | slip detected | latency [ms] | peak F [N] | dropped |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in OBJECTS:
        f_i, f_t = TABLE_II[o]
        for v in VARIANTS:
            r = s["objects"][o][v]
            sf, te = r["steady_force_n"], r["tracking_error_n"]
            lines.append(
                f"| {o} | {v} | {sf['thumb']:.2f} / {sf['index']:.2f} ({f_t} / {f_i}) | "
                f"{te['thumb']:.2f} / {te['index']:.2f} | {r['alpha_before_push']} | "
                f"{r['compensated']}/{r['trials']} "
                f"({r['compensated_pct']} %) | {r['slip_detected']}/{r['trials']} | "
                f"{r['latency_ms_median']} | {r['peak_force_n_max']:.2f} | {r['dropped']} |"
            )
    lines.append("")
    lines.append(
        f"Compensated over all objects: slip term {s['compensated_pct']['slip_term']} %, "
        f"without {s['compensated_pct']['no_slip_term']} % (002: 94 %).\n"
    )
    lines.append(
        "Same pushes with and without the slip term, held in both and detected: final "
        "displacement relative to the pads smaller with the slip term in "
        + ", ".join(
            f"{o} {r['smaller_with_slip_term']}/{r['detected_held']} "
            f"(median change {r['median_disp_change_mm']} mm)"
            for o, r in s["paired"].items()
            if r["detected_held"]
        )
        + ".\n"
    )
    lines.append("![trial](ih2-slip.png)\n")
    lines.append(
        "A push lost with the slip term, at 1 ms (docs/ih2.md, *The slip term's path to the "
        "fingertip*):\n"
    )
    lines.append("![lost push](ih2-slip-lost.png)\n")
    lines.append(
        "The first push compensated with the slip term and lost without it (docs/ih2.md, "
        "*Why the slip term changed no outcome, and the friction*):\n"
    )
    lines.append("![paired push](ih2-slip-paired.png)\n")
    lines.append(claims_line(s["claims"]))
    md = out_dir / "README.md"
    md.write_text("\n".join(lines), encoding="utf-8")
    return [fig_path, lost_path, paired_path, md]
