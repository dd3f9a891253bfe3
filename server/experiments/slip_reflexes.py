"""000 §IV: the slip-prevention reflexes on scripted trials (Figs. 7-10) and a no-reflex baseline.

Every trial is ``server.experiments.slip_trial.run_trial``: approach (side grasp, palm 2 cm
along -y so the thumb tip opposes the middle tip, as 000's two ThimbleSenses) -> grasp with
I_FF -> lift 15 cm -> hold 1 s -> push (the engine's force disturbance, 1 N down on the
object for 0.3 s) -> hold 1 s -> place. The reflexes use the Slide phase's friction of each
surface (``friction-estimation``: within 0.002 of the model's mu_T, so the model's own values
are used) and the default gains of ``controllers/slip_reflex_params.py``.

* **Fig. 8** (block_tape, I_FF 0.45 A, in the narrow window docs/slip_reflex.md found):
  baseline / Current / Pose / Impedance. Claims: the baseline loses the block, all three
  reflexes hold it; Pose and Impedance stop the slip (no slip event: palm-frame speed above
  2 cm/s for 10 ms; displacement in the palm below 5 mm, a quarter of the tip pad);
  Impedance holds with lower peak and mean grip (total normal) force than Pose.
* **Fig. 10** (block_tape / block_wood / block_sandpaper, same shape and mass, I_FF the
  smallest multiple of 0.05 A at which the baseline holds the sandpaper block: it loses it
  at I_FF - 0.05 A). Claims: Impedance holds all three; it raises K and q_d (mean over the
  lift and hold) in the order tape > wood > sandpaper and hardly for sandpaper (mean dK below
  1 paper Nm/rad, a tenth of K_0); the hold's grip force is ordered tape > wood >
  sandpaper; the safety margin of the sensed tips (F_n over the normal force eq 1 needs with
  the true friction, minus 1; median over the first hold) lies in the human 16-42 %
  (000 §II) for each surface.
* **Fig. 9** (tied_blocks, I_FF 0.5 A, the load growing as each block leaves the table,
  then the push): baseline and Impedance. Claims: Impedance keeps the blocks, the baseline
  loses them, and Impedance raises K with the load (mean dK above 1 paper Nm/rad).
* **Fig. 7** (tied_blocks, I_FF 0.5 A): baseline and Current (no push), the plant's clean
  current loop and in-loop current-sensor noise sigma (``slip_trial`` docstring). The grip-force
  oscillation during lift-off: RMS and dominant frequency (1-100 Hz) of the grip force minus
  its 0.1 s moving average. "Oscillates": RMS at least 1.5 x the baseline's on the same
  trial (the strings going taut jerk every mode alike), counted only for lifts that kept the
  blocks (a lost grasp's residual is the fall). Claims: the Current reflex
  oscillates on the clean loop; it oscillates with some sigma of the sweep.

A result that does not reproduce is reported as a False claim, explained in the README.
The quick configuration (tests) runs the same trials without the place (the claims end
before it) and the noise sweep at 0 and 0.2 A only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from server.experiments import claims_line
from server.experiments.progress import Progress
from server.experiments.slip_trial import TRACE_DT, TrialConfig, TrialResult, run_trial, summarise

NAME = "slip-reflexes"
DESCRIPTION = "000 Figs. 7-10: Current/Pose/Impedance reflexes vs baseline, tied blocks, surfaces"
#: Modes of the Fig. 8 comparison.
MODES = ("baseline", "current", "pose", "impedance")
#: Blocks of Fig. 10 by surface.
SURFACES = {"tape": "block_tape", "wood": "block_wood", "sandpaper": "block_sandpaper"}
#: I_FF of the Fig. 8 trials [A] (docs/slip_reflex.md: the baseline loses block_tape).
I_FF_FIG8 = 0.45
#: I_FF of Fig. 10 [A]: just enough for the sandpaper block (checked by the I_FF - 0.05 A
#: trial).
I_FF_SURFACES = 0.45
#: Step of the I_FF grid [A].
I_FF_STEP = 0.05
#: I_FF of the tied-blocks trials [A] (the baseline lifts them: the oscillation is compared
#: on the same lift).
I_FF_TIED = 0.5
#: In-loop current-sensor noise sweep [A] (full; the quick run takes the clean loop and 0.2 A).
NOISE_SWEEP = (0.0, 0.05, 0.1, 0.2, 0.4)
QUICK_NOISE = (0.0, 0.2)
#: Push on the held object: magnitude [N], duration [s] (downwards: it loads the grip along
#: the slip; 1 N ~ 0.7 x the block's weight).
PUSH = (1.0, 0.3)
#: Largest palm-frame displacement of a stopped slip [m] (a quarter of the ~2 cm tip pad).
STOPPED_DISP = 0.005
#: Oscillation: residual RMS ratio over the baseline's (module docstring).
OSC_RATIO = 1.5
#: Largest mean dK of "no reflex needed" [paper Nm/rad] (a tenth of K_0 = 10).
SMALL_DK = 1.0
#: Human safety margin of 000 §II [-].
HUMAN_MARGIN = (0.16, 0.42)
#: Moving-average window of the oscillation residual [s].
OSC_WINDOW = 0.1


#: What each claim says when it holds and, when it does not, why (the plant's physics).
READING: dict[str, tuple[str, str]] = {
    "fig8_baseline_loses_tape_block": (
        "as 000: with I_FF alone the tape block slides out during the lift.",
        "the baseline keeps the tape block at this I_FF: no reflex is needed.",
    ),
    "fig8_all_reflexes_hold_tape_block": (
        "as 000: Current, Pose and Impedance all keep it through lift, hold and push.",
        "a reflex lost the tape block (see the table).",
    ),
    "fig8_pose_and_impedance_stop_slip": (
        "as 000 Fig. 8: no slip event, the block moves < 5 mm in the palm.",
        "Pose or Impedance let the block slip (see the table).",
    ),
    "fig8_impedance_lower_peak_force": (
        "as 000 Fig. 8 (footnote 8): Impedance reaches the hold with a lower peak grip.",
        "Impedance peaked above Pose.",
    ),
    "fig8_impedance_lower_mean_force": (
        "as 000 Fig. 8: and a lower mean grip.",
        "Impedance held with more mean grip than Pose.",
    ),
    "fig10_i_ff_just_enough_for_sandpaper": (
        "I_FF is the smallest 0.05 A step at which the baseline keeps the sandpaper block.",
        "the baseline does not separate the sandpaper block at these two currents.",
    ),
    "fig10_baseline_loses_tape_and_wood": (
        "as 000: without the reflex the tape and wood blocks are lost.",
        "not as 000: the baseline keeps the wood block at the sandpaper's I_FF. On this "
        "plant the lift threshold is set by the hand closing against its own ligaments, not "
        "by friction: at 0.40 A every surface is lost (the fingers barely press: grip "
        "< 1 N), at 0.45 A wood and sandpaper are held, and on a finer grid the outcome near "
        "the threshold is not ordered by mu (0.44 A lifts wood, not sandpaper; "
        "docs/slip_reflex.md). The grasp is carried mostly by palm and finger contacts the "
        "two ThimbleSenses do not see (tip F_n ~2 N of a ~15 N grip).",
    ),
    "fig10_impedance_holds_all_surfaces": (
        "as 000: Impedance keeps all three blocks.",
        "Impedance lost a block (see the table).",
    ),
    "fig10_reflex_only_for_slippery": (
        "as 000 Fig. 10: K and q_d rise most for tape, less for wood, hardly for sandpaper "
        "(mean dK < 1 Nm/rad).",
        "the increments of K and q_d are not ordered by the surfaces' friction.",
    ),
    "fig10_normal_force_tape_wood_sandpaper": (
        "as 000 §II and Fig. 10: the lower the friction, the higher the grip.",
        "the grip is not ordered tape > wood > sandpaper.",
    ),
    "fig10_safety_margin_in_human_range": (
        "every surface's tip margin lies in the human 16-42 %.",
        "not as the humans of 000 §II: only sandpaper's tip margin is in 16-42 %. On tape "
        "and wood the proportional reflex (000 eq 11 as written) needs S_w > 0 to sustain "
        "its increments, so it settles with the sensed tips at about their slip limit "
        "(margins near 0), and the tips creep there (docs/model.md, Grasp creep); on "
        "sandpaper the reflex hardly acts and I_FF alone leaves the margin shown.",
    ),
    "fig9_impedance_holds_tied_blocks": (
        "as 000 Fig. 9: Impedance keeps the tied blocks through the growing load and the push.",
        "Impedance lost the tied blocks.",
    ),
    "fig9_baseline_loses_tied_blocks": (
        "as 000: without the reflex the tied blocks are lost.",
        "not as 000: at this I_FF the baseline keeps the tied blocks too (with less grip, "
        "see the table). No I_FF separates them on this plant: one-off runs at 0.47 and "
        "0.48 A lose the blocks in both modes, and Impedance hardly acts there (mean dK "
        "~0.03 Nm/rad): the top block slides on palm and finger contacts the two sensed tips "
        "do not see, so S_w stays near 0 while it slips (docs/slip_reflex.md).",
    ),
    "fig9_impedance_raises_k_with_the_load": (
        "as 000 Fig. 9: K and q_d rise as the blocks leave the table and at the push.",
        "K hardly moves with the load.",
    ),
    "fig7_current_oscillates_clean_loop": (
        "as 000 Fig. 7: the Current reflex's grip force oscillates on the plant's loop.",
        "not as 000 Fig. 7: the plant's current loop is clean (its 0.01 A sensor noise is "
        "only on the reading), so the Current reflex's grip-force residual stays at the "
        "baseline's, which is the jerk of the strings going taut.",
    ),
    "fig7_current_oscillates_with_sensor_noise": (
        "in-loop current-sensor noise of the sigma reported makes the grip force oscillate.",
        "no noise level of the sweep makes the grip force oscillate: the noise reaches the "
        "drive current (its residual grows with sigma behind the 200 Hz loop) but the "
        "tendon, the soft fingers and the contacts filter it out of the grip force; instead "
        "some noisy lifts lose the blocks (column 'held'), the grasp failure 000 warns of.",
    ),
}


@dataclass
class SlipReflexesResult:
    summary: dict[str, Any]
    trials: dict[str, TrialResult]


def _base(obj: str, mode: str, i_ff: float, **kw: Any) -> TrialConfig:
    return TrialConfig(
        object_name=obj, mode=mode, i_ff=i_ff, push_force=PUSH[0], push_time=PUSH[1], **kw
    )


def trial_plan(quick: bool) -> dict[str, TrialConfig]:
    """Trials by key (``fig8/<mode>``, ``surface/<surface>/<mode>``, ``ifloor/sandpaper``,
    ``tied/<mode>/<sigma>``)."""
    plan: dict[str, TrialConfig] = {}
    for mode in MODES:
        plan[f"fig8/{mode}"] = _base(SURFACES["tape"], mode, I_FF_FIG8)
    for s, obj in SURFACES.items():
        for mode in ("baseline", "impedance"):
            key = f"surface/{s}/{mode}"
            if s == "tape" and I_FF_SURFACES == I_FF_FIG8:
                continue  # the Fig. 8 trial
            plan[key] = _base(obj, mode, I_FF_SURFACES)
    plan["ifloor/sandpaper"] = _base(SURFACES["sandpaper"], "baseline", I_FF_SURFACES - I_FF_STEP)
    tied: dict[str, Any] = {"place": False, "push_force": 0.0}
    # Fig. 9: baseline and Impedance through the growing load and the push (the lift, the
    # window of the Fig. 7 oscillation, is the same with or without the later push)
    for mode in ("baseline", "impedance"):
        plan[f"tied/{mode}/0"] = replace(_base("tied_blocks", mode, I_FF_TIED), place=False)
    for sigma in QUICK_NOISE if quick else NOISE_SWEEP:
        c = _base("tied_blocks", "current", I_FF_TIED, current_noise=sigma)
        plan[f"tied/current/{sigma:g}"] = replace(c, **tied)
    if quick:  # the claims end before the place: skip it (and save 2 s of 9-11 s a trial)
        plan = {k: replace(c, place=False) for k, c in plan.items()}
    return plan


def surface_trial(plan_results: dict[str, TrialResult], surface: str, mode: str) -> TrialResult:
    """The trial of `surface` in `mode` (tape's is the Fig. 8 one when I_FF agrees)."""
    key = f"surface/{surface}/{mode}"
    return plan_results[key] if key in plan_results else plan_results[f"fig8/{mode}"]


def oscillation(res: TrialResult) -> dict[str, float | None]:
    """Grip-force oscillation during lift-off: RMS [N] and peak-to-peak (1st-99th percentile)
    [N] of the grip force minus its :data:`OSC_WINDOW` moving average, its dominant
    frequency in 1-100 Hz [Hz], and the same RMS of the drive current [A]."""
    w = res.window("lift")
    n = max(1, round(OSC_WINDOW / TRACE_DT))
    out: dict[str, float | None] = {}
    for key, sig in (("grip", res.trace["grip"][w]), ("current", res.trace["current"][w])):
        if sig.size <= 3 * n:
            out[f"{key}_rms"] = None
            continue
        trend = np.convolve(sig, np.ones(n) / n, mode="same")
        r = (sig - trend)[n:-n]
        out[f"{key}_rms"] = round(float(np.std(r)), 4)
        if key == "grip":
            out["grip_p2p"] = round(float(np.percentile(r, 99) - np.percentile(r, 1)), 4)
            f = np.fft.rfftfreq(r.size, TRACE_DT)
            p = np.abs(np.fft.rfft(r - r.mean())) ** 2
            band = (f >= 1.0) & (f <= 100.0)
            out["grip_freq_hz"] = round(float(f[band][np.argmax(p[band])]), 2)
            out["grip_mean"] = round(float(np.mean(sig)), 3)
    return out


def _run_one(cfg: TrialConfig) -> TrialResult:
    return run_trial(cfg)


def _run_all(
    plan: dict[str, TrialConfig], workers: int, progress: Progress | None
) -> dict[str, TrialResult]:
    keys = list(plan)
    out: dict[str, TrialResult] = {}
    if workers <= 1:
        for k in keys:
            out[k] = run_trial(plan[k])
            if progress is not None:
                progress.step(k)
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(min(workers, len(keys)), mp_context=ctx) as ex:
        futs = {ex.submit(_run_one, plan[k]): k for k in keys}
        for fut in as_completed(futs):
            out[futs[fut]] = fut.result()
            if progress is not None:
                progress.step(futs[fut])
    return {k: out[k] for k in keys}


def _lt(a: float | None, b: float | None) -> bool:
    return a is not None and b is not None and a < b


def run(
    quick: bool = False, progress: Progress | None = None, workers: int = 2
) -> SlipReflexesResult:
    """All trials of :func:`trial_plan` (on `workers` processes) and the claims."""
    plan = trial_plan(quick)
    if progress is not None:
        progress.total = len(plan)
    res = _run_all(plan, workers, progress)
    trials = {k: summarise(r) for k, r in res.items()}
    # Fig. 8
    f8 = {m: trials[f"fig8/{m}"] for m in MODES}
    pose, imp = f8["pose"], f8["impedance"]

    def stopped(s: dict[str, Any]) -> bool:
        return bool(
            s["held_in_air"] and s["slip_events"] == 0 and s["rel_disp_max_m"] <= STOPPED_DISP
        )

    # Fig. 10
    sur = {s: summarise(surface_trial(res, s, "impedance")) for s in SURFACES}
    base = {s: summarise(surface_trial(res, s, "baseline")) for s in SURFACES}
    dk = [sur[s]["delta_k_mean"] for s in SURFACES]
    dq = [sur[s]["delta_q_mean_rad"] for s in SURFACES]
    grip = [sur[s]["grip_mean_hold_n"] for s in SURFACES]
    margins = {s: sur[s]["safety_margin"] for s in SURFACES}
    # Fig. 7
    osc = {k: oscillation(r) for k, r in res.items() if k.startswith("tied/")}
    ref = osc["tied/baseline/0"]["grip_rms"]
    ratios: dict[str, float | None] = {}
    for k, o in osc.items():
        if not k.startswith("tied/current/"):
            continue
        rms = o["grip_rms"]
        # only a lift that kept the blocks: a lost grasp's residual is the fall, not a loop
        ok = trials[k]["held_in_air"] and rms is not None and ref
        ratios[k.split("/")[2]] = round(rms / ref, 3) if ok else None  # type: ignore[operator]
    noisy = [
        float(s) for s, r in ratios.items() if float(s) > 0 and r is not None and r >= OSC_RATIO
    ]
    lost = [float(k.split("/")[2]) for k in osc if k.startswith("tied/current/")]
    lost = [sg for sg in lost if not trials[f"tied/current/{sg:g}"]["held_in_air"]]
    claims = {
        "fig8_baseline_loses_tape_block": not f8["baseline"]["held_in_air"],
        "fig8_all_reflexes_hold_tape_block": all(
            f8[m]["held_in_air"] for m in ("current", "pose", "impedance")
        ),
        "fig8_pose_and_impedance_stop_slip": stopped(pose) and stopped(imp),
        "fig8_impedance_lower_peak_force": _lt(imp["grip_peak_n"], pose["grip_peak_n"]),
        "fig8_impedance_lower_mean_force": _lt(imp["grip_mean_n"], pose["grip_mean_n"]),
        "fig10_i_ff_just_enough_for_sandpaper": bool(
            base["sandpaper"]["held_in_air"] and not trials["ifloor/sandpaper"]["held_in_air"]
        ),
        "fig10_baseline_loses_tape_and_wood": not (
            base["tape"]["held_in_air"] or base["wood"]["held_in_air"]
        ),
        "fig10_impedance_holds_all_surfaces": all(sur[s]["held_in_air"] for s in SURFACES),
        "fig10_reflex_only_for_slippery": bool(
            dk[0] > dk[1] > dk[2] and dq[0] > dq[1] > dq[2] and dk[2] < SMALL_DK
        ),
        "fig10_normal_force_tape_wood_sandpaper": bool(
            None not in grip and grip[0] > grip[1] > grip[2]  # type: ignore[operator]
        ),
        "fig10_safety_margin_in_human_range": all(
            m is not None and HUMAN_MARGIN[0] <= m <= HUMAN_MARGIN[1] for m in margins.values()
        ),
        "fig9_impedance_holds_tied_blocks": bool(trials["tied/impedance/0"]["held_in_air"]),
        "fig9_baseline_loses_tied_blocks": not trials["tied/baseline/0"]["held_in_air"],
        "fig9_impedance_raises_k_with_the_load": bool(
            trials["tied/impedance/0"]["delta_k_mean"] > SMALL_DK
        ),
        "fig7_current_oscillates_clean_loop": bool((ratios.get("0") or 0.0) >= OSC_RATIO),
        "fig7_current_oscillates_with_sensor_noise": bool(noisy),
    }
    summary = {
        "experiment": NAME,
        "quick": quick,
        "set_up": {
            "approach_dy_m": plan["fig8/baseline"].approach_dy,
            "i_ff_fig8_a": I_FF_FIG8,
            "i_ff_surfaces_a": I_FF_SURFACES,
            "i_ff_tied_a": I_FF_TIED,
            "push_n_s": list(PUSH),
            "lift_m": plan["fig8/baseline"].lift_height,
            "noise_sweep_a": list(QUICK_NOISE if quick else NOISE_SWEEP),
        },
        "trials": trials,
        "fig8": f8,
        "surfaces": {"impedance": sur, "baseline": base},
        "safety_margins": margins,
        "oscillation": osc,
        "oscillation_ratio_vs_baseline": ratios,
        "oscillating_noise_a": min(noisy) if noisy else None,
        "current_noise_lost_blocks_a": lost,
        "claims": claims,
    }
    return SlipReflexesResult(summary, res)


def _fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def _plot_runs(ax: Any, runs: dict[str, TrialResult], keys: tuple[str, ...], lift0: bool) -> None:
    """Columns of `ax` (rows: grip, S_w, height) for the labelled trials."""
    for label, r in runs.items():
        a = r.trace
        t = a["t"] - (r.phase_start("lift") if lift0 else 0.0)
        for row, k in zip(ax, keys, strict=True):
            row.plot(t, a[k], lw=0.9, label=label)


def write_outputs(res: SlipReflexesResult, out_dir: Path) -> list[Path]:
    """``fig8_modes.png``, ``fig10_surfaces.png``, ``fig7_tied_blocks.png`` and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    T = res.trials
    s = res.summary
    paths: list[Path] = []
    # Fig. 8: modes on the tape block
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    rows = ("grip", "s_w", "rel_disp", "height")
    _plot_runs(ax, {m: T[f"fig8/{m}"] for m in MODES}, rows, True)
    for a, lab in zip(
        ax,
        ("grip force [N]", "S_w [N]", "object in palm: displacement [m]", "object height [m]"),
        strict=True,
    ):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[-1].set_xlabel("time since lift-off [s] (lift 2 s, hold 1 s, push 1 N 0.3 s, hold, place)")
    fig.suptitle(f"000 Fig. 8: block_tape, I_FF {I_FF_FIG8} A")
    fig.tight_layout()
    paths.append(out_dir / "fig8_modes.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # Fig. 10: Impedance on three surfaces
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    runs = {sf: surface_trial(T, sf, "impedance") for sf in SURFACES}
    _plot_runs(ax, runs, ("s_w", "delta_q", "stiffness", "grip"), True)
    for a, lab in zip(
        ax, ("S_w [N]", "Δq_d [rad]", "K [paper Nm/rad]", "grip force [N]"), strict=True
    ):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[-1].set_xlabel("time since lift-off [s]")
    fig.suptitle(f"000 Fig. 10: Impedance reflex, I_FF {I_FF_SURFACES} A")
    fig.tight_layout()
    paths.append(out_dir / "fig10_surfaces.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # Fig. 7: tied blocks
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    tied = {k.removeprefix("tied/"): r for k, r in T.items() if k.startswith("tied/")}
    _plot_runs(ax, tied, ("grip", "current", "height"), True)
    labels = ("grip force [N]", "drive current [A]", "top block height [m]")
    for a, lab in zip(ax, labels, strict=True):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, title="mode/σ [A]")
    ax[-1].set_xlabel("time since lift-off [s]")
    fig.suptitle(f"000 Fig. 7: tied blocks, Current reflex, I_FF {I_FF_TIED} A")
    fig.tight_layout()
    paths.append(out_dir / "fig7_tied_blocks.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # README
    f8 = s["fig8"]
    L = [
        f"# {NAME}: 000 slip-prevention reflexes (Figs. 7-10) on the plant\n",
        "Generated by `teleimpedance experiment slip-reflexes` "
        "(`server/experiments/slip_reflexes.py`, trials `server/experiments/slip_trial.py`); "
        "figures `fig8_modes.png`, `fig10_surfaces.png`, `fig7_tied_blocks.png`. Side grasp "
        f"with the palm {100 * s['set_up']['approach_dy_m']:+.0f} cm along y (thumb tip on the "
        f"object), lift {100 * s['set_up']['lift_m']:.0f} cm, hold 1 s, push "
        f"{PUSH[0]:g} N down for {PUSH[1]:g} s, hold 1 s, place; default gains "
        "(docs/slip_reflex.md). Grip = total normal force of the hand on the object; tip F_n = "
        "the two sensed tips. One seed (0).\n",
        f"## Fig. 8: modes on block_tape, I_FF {I_FF_FIG8} A\n",
        "| mode | held in air | slip events | max displacement in palm [mm] | grip mean / peak "
        "[N] | tip F_n mean / peak [N] | peak S_w [N] | peak current [A] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in MODES:
        t = f8[m]
        L.append(
            f"| {m} | {_fmt(t['held_in_air'])} | {t['slip_events']} | "
            f"{1e3 * t['rel_disp_max_m']:.1f} | {_fmt(t['grip_mean_n'], 1)} / "
            f"{_fmt(t['grip_peak_n'], 1)} | {_fmt(t['tip_fn_mean_n'])} / "
            f"{_fmt(t['tip_fn_peak_n'])} | {_fmt(t['s_w_peak_n'])} | "
            f"{_fmt(t['current_cmd_peak_a'])} |"
        )
    L += [
        "",
        f"## Fig. 10: three surfaces, I_FF {I_FF_SURFACES} A (baseline at "
        f"{I_FF_SURFACES - I_FF_STEP:.2f} A on sandpaper: held "
        f"{_fmt(s['trials']['ifloor/sandpaper']['held_in_air'])})\n",
        "| surface | baseline held | Impedance held | mean ΔK [Nm/rad] | mean Δq_d [rad] | "
        "grip in hold [N] | tip F_n mean [N] | safety margin (tips) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sf in SURFACES:
        i, b = s["surfaces"]["impedance"][sf], s["surfaces"]["baseline"][sf]
        m = i["safety_margin"]
        L.append(
            f"| {sf} | {_fmt(b['held_in_air'])} | {_fmt(i['held_in_air'])} | "
            f"{_fmt(i['delta_k_mean'])} | {_fmt(i['delta_q_mean_rad'], 3)} | "
            f"{_fmt(i['grip_mean_hold_n'], 1)} | {_fmt(i['tip_fn_mean_n'])} | "
            f"{'–' if m is None else f'{100 * m:.0f} %'} |"
        )
    L += [
        "",
        f"Human safety margin (000 §II): {100 * HUMAN_MARGIN[0]:.0f}–"
        f"{100 * HUMAN_MARGIN[1]:.0f} %.\n",
        f"## Fig. 9: tied blocks, I_FF {I_FF_TIED} A, lift, hold, push {PUSH[0]:g} N\n",
        "| mode | held in air | slip events | max displacement in palm [mm] | grip mean / peak "
        "[N] | mean ΔK [Nm/rad] | mean Δq_d [rad] | peak S_w [N] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in ("baseline", "impedance"):
        t = s["trials"][f"tied/{m}/0"]
        L.append(
            f"| {m} | {_fmt(t['held_in_air'])} | {t['slip_events']} | "
            f"{1e3 * t['rel_disp_max_m']:.1f} | {_fmt(t['grip_mean_n'], 1)} / "
            f"{_fmt(t['grip_peak_n'], 1)} | {_fmt(t['delta_k_mean'])} | "
            f"{_fmt(t['delta_q_mean_rad'], 3)} | {_fmt(t['s_w_peak_n'])} |"
        )
    L += [
        "",
        f"## Fig. 7: tied blocks, I_FF {I_FF_TIED} A, grip-force oscillation during lift-off\n",
        "| trial (mode/σ [A]) | held | grip mean [N] | residual RMS [N] | p-p [N] | dominant "
        "[Hz] | ratio to baseline | drive-current residual RMS [A] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    ratios = s["oscillation_ratio_vs_baseline"]
    ref_rms = s["oscillation"]["tied/baseline/0"]["grip_rms"]
    for k, o in s["oscillation"].items():
        name = k.removeprefix("tied/")
        sig = name.split("/")[1]
        if name.startswith("current"):
            r = ratios.get(sig)
        else:
            r = o["grip_rms"] / ref_rms if o.get("grip_rms") and ref_rms else None
        L.append(
            f"| {name} | {_fmt(s['trials'][k]['held_in_air'])} | {_fmt(o.get('grip_mean'), 1)} | "
            f"{_fmt(o.get('grip_rms'), 3)} | {_fmt(o.get('grip_p2p'))} | "
            f"{_fmt(o.get('grip_freq_hz'), 1)} | {_fmt(r)} | {_fmt(o.get('current_rms'), 3)} |"
        )
    L += ["", "## Against 000\n"]
    c = s["claims"]
    for key, (ok_text, bad_text) in READING.items():
        L.append(f"- `{key}`: " + (ok_text if c[key] else bad_text))
    L += ["", claims_line(s["claims"])]
    p = out_dir / "README.md"
    p.write_text("\n".join(L))
    paths.append(p)
    return paths
