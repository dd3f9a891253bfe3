"""003 §IV-B, §IV-C and §V on 003's simulated hand: the sensorimotor controller (M3) vs
position control (M1, ``open_loop``).

- **Fig. 6** (``pour``): the paper cup grasped with the tripod, lifted and held; 100 g poured
  in over 3 s (003: rice, shear 80 -> 700 mN). 003: the normal force follows the shear, the
  ratio stays near μ_s ζ_p, the cup is neither dropped nor crushed. Both modes.
- **Fig. 7** (``weights``): the held cup, 50 g dropped in three times 1.5 s apart. 003: the
  Haar detector flags the slip, ζ_p 0.8 -> 0.7 (-> 0.6), the grip rises, the cup is kept. M3.
- **Experiment I** (Fig. 8): pick-lift-replace of delicate objects (the paper cup with water,
  the egg, the orange, the soft ball; grasps ``sensorimotor_grasping_trial.GRASPS``), N trials
  per object and mode with seeded jitter of the pose and the mass; success as
  ``sensorimotor_grasping_verdicts``. 003: success 71 -> 97 % (cup with water), 50 -> 93 %
  (egg), overall 75 -> 96 %.

Trials run on a real Session (``sensorimotor_grasping_trial``), deterministic per seed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from server.experiments import claims_line
from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from server.experiments.sensorimotor_grasping_trial import (
    GRASPS,
    MODES,
    LoadTrial,
    PickTrial,
    load_trial,
    pick_trial,
)
from server.experiments.sensorimotor_grasping_verdicts import (
    DENT_SHARE,
    follows_shear,
    success_rate,
)
from sim.objects import get_object

NAME = "sensorimotor-grasping"
DESCRIPTION = "003 §IV-V: sensorimotor grasping (M3) vs position control (M1) on 003's hand"
HANDS = ("hit_dexterous",)
#: Experiment I objects and trials per object and mode (full, quick).
OBJECTS: tuple[str, ...] = ("paper_cup", "egg", "orange", "soft_ball")
#: The quick run picks the soft ball only: the paper cup's crush in the closing is the same
#: close as the Fig. 6/7 trials' (asserted there), and the suite's time is bounded.
QUICK_OBJECTS: tuple[str, ...] = ("soft_ball",)
TRIALS, QUICK_TRIALS = 10, 1
#: ``--trials``: Experiment I trials per object and mode of the full run (003: 10; fewer when
#: the machine is shared, said in the README's table heading).
OPTIONS = {"trials": (str(TRIALS), "5", "3")}
#: 003 Fig. 8 success [%] (M1, M3); the foam's 60 -> 96 % is 003 §V's text.
PAPER = {
    "paper_cup": (71.0, 97.0),
    "egg": (50.0, 93.0),
    "soft_ball": (60.0, 96.0),
    "overall": (75.0, 96.0),
}
#: Fig. 6: the grip follows the shear when their correlation over the pour is at least this
#: and the median ratio is within RATIO_TOL of μ_s ζ_p [-].
FOLLOW_CORR, RATIO_TOL = 0.8, 0.1


@dataclass
class SensorimotorGraspingResult:
    summary: dict[str, Any]
    picks: list[PickTrial]
    loads: list[LoadTrial]


def _job(args: tuple[str, ...]) -> PickTrial | LoadTrial:
    kind = args[0]
    if kind == "pick":
        return pick_trial(args[1], args[2], int(args[3]))
    return load_trial(args[1], args[2])


def run(
    quick: bool = False,
    progress: Progress | None = None,
    workers: int = 2,
    trials: str = str(TRIALS),
) -> SensorimotorGraspingResult:
    """Fig. 6 under both modes (quick: M3 only), Fig. 7 under M3 and Experiment I
    (``OBJECTS`` x `trials` (``OPTIONS``), or the quick subset), `workers` trials in
    parallel."""
    if trials not in OPTIONS["trials"]:
        raise ValueError(f"trials: got {trials!r}; allowed {list(OPTIONS['trials'])}")
    objs, n = (QUICK_OBJECTS, QUICK_TRIALS) if quick else (OBJECTS, int(trials))
    # the quick run leaves out M1's pour (Fig. 6's comparison; ~15 s CPU)
    jobs: list[tuple[str, ...]] = [
        ("load", "pour", m) for m in MODES if not quick or m != "open_loop"
    ]
    jobs.append(("load", "weights", "sensorimotor"))
    jobs += [("pick", o, m, str(s)) for o in objs for m in MODES for s in range(n)]
    if progress is not None:
        progress.total = len(jobs)
    w0 = time.perf_counter()
    out = run_jobs(_job, jobs, workers, progress, ["/".join(j[1:]) for j in jobs])
    picks = [t for t in out if isinstance(t, PickTrial)]
    loads = [t for t in out if isinstance(t, LoadTrial)]
    wall = time.perf_counter() - w0
    return SensorimotorGraspingResult(
        _summary(picks, loads, objs, n, quick, wall, workers), picks, loads
    )


def _load_summary(t: LoadTrial) -> dict[str, Any]:
    """What a loaded cup did after the load began: held, crushed, the grip's following of the
    shear, ζ_p's lowest value and the slip events, the grip before and at the end [N]."""
    tr = t.trace
    tt = np.array(tr["t"])
    after = tt >= t.t_load
    fn = np.array(tr["fn"]).sum(axis=1)
    ft = np.array(tr["ft"]).sum(axis=1)
    corr, dratio = follows_shear(fn[after], ft[after], t.ratio_target)
    zeta = np.array(tr["zeta"])
    slips = np.array(tr["slips"])
    before = ~after
    return {
        "kind": t.kind,
        "mode": t.mode,
        "lifted_at_load": t.lifted_at_load,
        "peak_before_load_n": round(t.peak_before_load_n, 2),
        "held": t.held,
        "crushed": t.crushed,
        "peak_grip_n": round(t.peak_grip_n, 2),
        "shear_n": [round(float(ft[after][0]), 3), round(float(ft[-1]), 3)] if after.any() else [],
        "normal_n": [round(float(fn[after][0]), 3), round(float(fn[-1]), 3)] if after.any() else [],
        "corr_normal_shear": None if math.isnan(corr) else round(corr, 3),
        "ratio_minus_target": None if math.isnan(dratio) else round(dratio, 3),
        "zeta_min": round(float(zeta[after].min()), 2) if after.any() else None,
        "slips_during_load": int(slips[-1] - (slips[before][-1] if before.any() else 0.0)),
        "wall_s": round(t.wall_s, 1),
    }


def _summary(
    picks: list[PickTrial],
    loads: list[LoadTrial],
    objs: tuple[str, ...],
    n: int,
    quick: bool,
    wall: float,
    workers: int,
) -> dict[str, Any]:
    rate: dict[str, dict[str, float]] = {m: {} for m in MODES}
    reasons: dict[str, dict[str, dict[str, int]]] = {m: {} for m in MODES}
    for m in MODES:
        for o in objs:
            ts = [t for t in picks if t.mode == m and t.object == o]
            rate[m][o] = round(success_rate([t.verdict.success for t in ts]), 1)
            rs: dict[str, int] = {}
            for t in ts:
                rs[t.verdict.reason] = rs.get(t.verdict.reason, 0) + 1
            reasons[m][o] = rs
        ts = [t for t in picks if t.mode == m]
        rate[m]["overall"] = round(success_rate([t.verdict.success for t in ts]), 1)
    fig = {f"{t.kind}/{t.mode}": _load_summary(t) for t in loads}
    frag = {o: float(get_object(o).fragility) for o in objs}
    crushed_closing = {
        m: sum(t.peak_close_n > frag[t.object] for t in picks if t.mode == m) for m in MODES
    }
    pour = fig.get("pour/sensorimotor", {})
    w = fig.get("weights/sensorimotor", {})
    m1, m3 = rate["open_loop"], rate["sensorimotor"]
    claims = {
        "fig6_grip_follows_shear": bool(
            pour.get("lifted_at_load")
            and pour.get("corr_normal_shear") is not None
            and pour["corr_normal_shear"] >= FOLLOW_CORR
            and abs(pour["ratio_minus_target"]) <= RATIO_TOL
        ),
        "fig6_cup_kept_not_crushed": bool(pour.get("held") and not pour.get("crushed")),
        "fig7_slip_lowers_zeta": bool(
            w.get("lifted_at_load")
            and w.get("slips_during_load", 0) > 0
            and (w.get("zeta_min") or 1.0) <= 0.7 + 1e-9
        ),
        "fig7_cup_kept": bool(w.get("held") and not w.get("crushed")),
        "m3_at_least_m1_on_every_object": all(m3[o] >= m1[o] for o in objs),
        "m3_higher_overall": m3["overall"] > m1["overall"],
        "m3_overall_near_003": abs(m3["overall"] - PAPER["overall"][1]) <= 10.0,
    }
    return {
        "experiment": NAME,
        "quick": quick,
        "objects": list(objs),
        "grasps": {o: GRASPS[o] for o in objs},
        "trials_per_object": n,
        "success_pct": rate,
        "failures": reasons,
        "crushed_in_closing": crushed_closing,
        "fig6_fig7": fig,
        "paper": PAPER,
        "wall_s": round(wall, 1),
        "workers": workers,
        "trials": [t.as_dict() for t in picks],
        "claims": claims,
    }


def write_outputs(res: SensorimotorGraspingResult, out_dir: Path) -> list[Path]:
    """``fig6_pour.png``, ``fig7_weights.png``, ``success.png`` and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    outs: list[Path] = []
    for kind, title in (
        ("pour", "Fig. 6-like: 100 g poured into the held paper cup"),
        ("weights", "Fig. 7-like: 50 g weights dropped into the held paper cup"),
    ):
        ts = [t for t in res.loads if t.kind == kind]
        if not ts:
            continue
        fig, axs = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
        for i, t in enumerate(ts):
            tr = t.trace
            tt = np.array(tr["t"]) - t.t_load
            fn = np.array(tr["fn"]).sum(axis=1)
            ft = np.array(tr["ft"]).sum(axis=1)
            c, lab = f"C{i}", t.mode
            axs[0].plot(tt, ft, color=c, ls="--", label=f"shear {lab}")
            axs[0].plot(tt, fn, color=c, label=f"normal {lab}")
            ratio = np.divide(ft, fn, out=np.zeros_like(ft), where=fn > 0.05)
            axs[1].plot(tt, ratio, color=c, label=lab)
            axs[1].axhline(t.ratio_target, color="k", lw=0.6, ls=":")
            axs[2].plot(tt, tr["zeta"], color=c, label=f"ζ_p {lab}")
            axs[3].plot(tt, tr["height"], color=c, label=f"height {lab}")
            ax3 = axs[3].twinx()
            ax3.plot(tt, np.array(tr["added"]) * 1e3, color=c, lw=0.6, ls=":")
            ax3.set_ylabel("added [g] (:)")
        axs[0].set_ylabel("tips' sum [N]")
        axs[1].set_ylabel("shear / normal [-]")
        axs[1].set_ylim(0, 1.5)
        axs[2].set_ylabel("ζ_p [-]")
        axs[3].set_ylabel("height [m]")
        axs[3].set_xlabel("time from the start of the load [s]")
        for a in axs:
            a.legend(fontsize=7)
        fig.suptitle(title)
        fig.tight_layout()
        p = out_dir / f"fig_{kind}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        outs.append(p)
    s = res.summary
    objs = s["objects"]
    fig, ax = plt.subplots(figsize=(8, 4))
    x = np.arange(len(objs) + 1)
    labels = [*objs, "overall"]
    for k, m in enumerate(MODES):
        ax.bar(x + (k - 0.5) * 0.38, [s["success_pct"][m][o] for o in labels], 0.38, label=m)
    for i, o in enumerate(labels):
        if o in PAPER:
            ax.plot([i - 0.38, i], [PAPER[o][0]] * 2, "k:", lw=1)
            ax.plot([i, i + 0.38], [PAPER[o][1]] * 2, "k-", lw=1)
    ax.set_xticks(x, labels)
    ax.set_ylabel("success [%]")
    ax.set_ylim(0, 105)
    ax.set_title("Experiment I: pick-lift-replace (black: 003 Fig. 8, M1 dotted, M3 solid)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "success.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    outs.append(p)
    p = out_dir / "README.md"
    p.write_text(_readme(s), encoding="utf-8")
    outs.append(p)
    return outs


def _readme(s: dict[str, Any]) -> str:
    objs = s["objects"]
    rows = []
    for o in [*objs, "overall"]:
        m1, m3 = s["success_pct"]["open_loop"][o], s["success_pct"]["sensorimotor"][o]
        paper = PAPER.get(o)
        ref = f"{paper[0]:.0f} → {paper[1]:.0f}" if paper else "–"
        f1 = s["failures"]["open_loop"].get(o, {})
        f3 = s["failures"]["sensorimotor"].get(o, {})
        grasp = s["grasps"].get(o, "")
        rows.append(f"| {o} | {grasp} | {m1:.0f} {f1 or ''} | {m3:.0f} {f3 or ''} | {ref} |")
    figs = []
    for key, f in s["fig6_fig7"].items():
        figs.append(
            f"| {key} | {f['lifted_at_load']} ({f['peak_before_load_n']} N) | {f['held']} | "
            f"{f['crushed']} | {f['peak_grip_n']} | {f['shear_n']} | "
            f"{f['normal_n']} | {f['corr_normal_shear']} | {f['ratio_minus_target']} | "
            f"{f['zeta_min']} | {f['slips_during_load']} |"
        )
    return (
        f"# {NAME}: {DESCRIPTION}\n\n"
        "`teleimpedance experiment sensorimotor-grasping` (trials: "
        "`server/experiments/sensorimotor_grasping_trial.py`, verdicts: "
        "`sensorimotor_grasping_verdicts.py`; hand: [docs/hit_hand.md](../../hit_hand.md), "
        "controller: [docs/sensorimotor.md](../../sensorimotor.md)).\n\n"
        + ("**Quick run.**\n\n" if s["quick"] else "")
        + "## Fig. 6 and 7: the held paper cup loaded\n\n"
        "| trial | lifted at the load (peak grip before) | held at the end | crushed | "
        "peak grip [N] | shear start, end [N] | normal start, end "
        "[N] | corr(normal, shear) | median ratio − μ_s ζ_p | ζ_p min | slips |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(figs) + "\n\n"
        "![pour](fig_pour.png)\n\n![weights](fig_weights.png)\n\n"
        f"## Experiment I: pick-lift-replace, {s['trials_per_object']} trials per object "
        "and mode\n\n"
        "| object | grasp | M1 open_loop success [%] (failures) | M3 sensorimotor [%] "
        "(failures) | 003 Fig. 8 M1 → M3 [%] |\n|---|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\nWall time {s['wall_s']} s on {s['workers']} workers.\n\n"
        "![success](success.png)\n\n" + claims_line(s["claims"]) + "\n" + _reading(s)
    )


def _reading(s: dict[str, Any]) -> str:
    """What the run shows against 003, from its trials: per object and mode the median peak
    grip in the closing (on the table, before the lift) and over the trial [N], the median
    deepest dent [mm], and how many trials were lifted."""
    lines = [
        "## What the run shows\n",
        "| object | mode | lifted | peak grip in the closing, median [N] | peak grip, median "
        "[N] | crush force [N] | dent, median [mm] (limit) |",
        "|---|---|---|---|---|---|---|",
    ]
    for o in s["objects"]:
        spec = get_object(o)
        width = 2.0 * min(float(v) for v in spec.geoms[0].size[:1] or [0.0])
        if spec.geoms[0].type == "ellipsoid":
            width = 2.0 * min(float(v) for v in spec.geoms[0].size)
        for m in MODES:
            ts = [t for t in s["trials"] if t["object"] == o and t["mode"] == m]
            if not ts:
                continue
            med = {k: float(np.median([t[k] for t in ts])) for k in MEDIANS}
            lines.append(
                f"| {o} | {m} | {sum(t['lifted'] for t in ts)}/{len(ts)} | "
                f"{med['peak_close_n']:.1f} | {med['peak_grip_n']:.1f} | {spec.fragility:g} | "
                f"{med['dent_mm']:.1f} ({DENT_SHARE * width * 1e3:.1f}) |"
            )
    return "\n".join(lines) + "\n\n" + READING + (QUICK_READING if s["quick"] else "")


#: Trial fields whose medians :func:`_reading` reports.
MEDIANS = ("peak_close_n", "peak_grip_n", "dent_mm")
#: The measured reasons behind the table above (the full run of 2026-12-17 with the orange
#: re-run on sm03e's pose, sm03d's and sm03e's quick runs and probes; docs/sensorimotor.md,
#: *What 003 leaves open*, docs/hit_hand.md, *Grasp poses*).
READING = (
    "With θ_0 held near the contact angle and eq 6 reading the shear gained since the grip "
    "settled (docs/sensorimotor.md; before, M3 commanded what M1 did and every object "
    "failed under both modes), M3 and M1 part on the two objects this hand lifts:\n\n"
    "1. **The foam ball: M3 succeeds in 6 of 10 trials, M1 in none** (003's point, at a "
    "lower rate than its 96 %). M3's fingers stop `contact_margin` (2 rad on this hand) "
    "past their contact and K sets the force: median peak grip 70.1 N, dent 3.4 mm against "
    "the 3.5 mm limit; its four failures are dents of 3.7-3.8 mm, three of them the trials "
    "whose placement jitter is +3.2 to +3.9 mm in y. M1 closes to the travel's end at the "
    "current limit in every trial: 136-142 N, dent 5.3-5.8 mm (full run, seeds 0-9; the "
    "quick run is seed 0: M3 64.6 N, 3.2 mm).\n"
    "2. **The paper cup is not lifted in Experiment I** (0 of 10 under both modes) and "
    "is crushed on the table: the trials fill it with 82-119 g of water (003 §V), and "
    "the hand's side pose (sim/hands/hit.py `GRASPS`: the palm clear of the cup) presses "
    "~28 N (M1) / ~25 N (M3) in the close and 52 N median before the lift fails, against its "
    "10 N. The tips read 1-3 N; the rest goes through links without a tactile unit, the "
    "thumb's proximal phalanx ~6 N of it in sm03d's pose probe, pushed by the thumb A/A "
    "(position only, closed to its travel at its 0.45 Nm stall in every grasp). No tactile "
    "law acts on an unsensed "
    "link (003 §VI: power grasping without effective tactile unit contacts is not "
    "considered).\n"
    "3. **Fig. 6-7** (the empty cup, no jitter): the cup is lifted (both loads) with 25.8 N "
    "before the load, crushed by the verdict, and lost under the rice and the first 50 g: "
    "the tips' grip at the load is ~1 N (shear 0.46 N, ratio 0.14 over μ_s ζ_p); the "
    "normal force follows the shear (corr 0.99) but the ratio stays over the target and "
    "the cup is not held at the end. Under the rice one slip is flagged (ζ_p 0.8 -> 0.7); "
    "under the weights none before the cup is gone (`fig7_slip_lowers_zeta` False). M1 "
    "under the rice keeps the cup (9.1 N normal on the tips, no relation to the shear) "
    "and crushes it.\n"
    "4. **The orange: M3 succeeds in 9 of 10 trials, M1 in none** (003 has no rate for it). "
    "Its pose (sm03e, sim/hands/hit.py `GRASPS`: from above, the TCP 9.5 cm short of the "
    "fruit's centre and 1 cm below its top) curls the long fingers down its far side and "
    "closes the thumb's tip below its equator. M3 lifts it at a median peak grip of 45.3 N "
    "against its 60 N, dent 1.5 mm; its one failure (seed 3, jitter -3.3 mm in x) is dropped "
    "in the hold. M1 squeezes it at 57-87 N (over 60 N in 9 of 10; the little finger's tip "
    "alone ~25 N in sm03e's probe) and pushes it out of the hand: not lifted in any trial.\n"
    "5. **The egg is not lifted** (0 of 10 under both modes): no pose of this hand lifts it "
    "uncrushed (docs/hit_hand.md, *Grasp poses*, sm03d and sm03e). With the experiment's "
    "pose the tripod's tips and the thumb (77 mm out of the palm at rest) meet the table "
    "beside the 44 mm egg (peak grip 1.1-1.3 N: the egg is barely touched); from the side "
    "the palm's edge makes the index and middle pass over it; with the thumb pre-shaped "
    "under the palm (sm03e's probe, not the experiment) the egg is lifted and held but "
    "pressed 38-56 N against its 15 N: its three tips meet it obliquely (shear over normal "
    "0.33-0.48), and no `contact_margin` both holds it and stays under 15 N. So "
    "`m3_overall_near_003` fails: 37.5 % over the four objects against 003's 96 %, the "
    "ball's and the orange's.\n"
)
#: What a quick run's README says of the full run (only a quick run's README carries it).
QUICK_READING = (
    "6. **This README is the quick run** (the ball, one trial per mode; Fig. 6-7 under M3), "
    "so `m3_higher_overall` and `m3_overall_near_003` stand on the ball's two trials alone; "
    "the full run (`teleimpedance experiment sensorimotor-grasping`, 10 trials per object "
    "and mode, 34 min wall on 2 workers on 2026-12-17's slowed VM) is "
    "docs/experiments/sensorimotor-grasping/README.md; `--trials 5` or `3` shortens it.\n"
)
