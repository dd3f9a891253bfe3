"""000 §IV: the slip-prevention reflexes on scripted trials (Figs. 7-10) and a no-reflex baseline.

Every trial is ``server.experiments.slip_trial.run_trial``: approach (by default the
000-like pinch from above, ``sim/hands/softhand.py`` PINCH_GRASPS: the thumb tip against the
index, middle and ring tips, the two F/T tips carrying ~45 % of the grip, with the pinch's gain
set ``controllers.slip_reflex_params.GAIN_SETS["pinch"]``; ``--grasp side``, :data:`OPTIONS`:
the SoftHand's side grasp of the block, GRASPS, palm 2 cm along -y, palm and fingers wrapped
round it, with the default gains) -> grasp with I_FF -> lift 15 cm -> hold 1 s -> push (the
engine's force disturbance, 1 N down on the object for 0.3 s) -> hold 1 s -> place. The
reflexes use the Slide phase's friction of each surface (``friction-estimation``: within
0.002 of the model's mu_T, so the model's own values are used).

* **Fig. 8** (block_tape, I_FF 0.45 A, in the narrow window docs/slip_reflex.md found):
  baseline / Current / Pose / Impedance. Claims: the baseline loses the block, all three
  reflexes hold it; Pose and Impedance stop the slip (no slip event: palm-frame speed above
  2 cm/s for 10 ms; displacement in the palm below 5 mm, a quarter of the tip pad) from the
  lift to after the push, and in lift and hold (000 Fig. 8's window: its push is Fig. 9's);
  and, where 000 measures slip (at its ThimbleSenses' contacts, eq 2), the same test on the
  object's slip against each sensed tip in lift and hold (``slip_trial.PadTracker``: the
  soft fingers yielding with the block is not slip);
  Impedance holds with lower peak and mean grip (total normal) force than Pose.
* **Fig. 10** (block_tape / block_wood / block_sandpaper, same shape and mass, I_FF the
  smallest multiple of 0.05 A at which the baseline holds the sandpaper block: it loses it
  at I_FF - 0.05 A). Claims: Impedance holds all three; it raises K and q_d (mean over the
  lift and hold) in the order tape > wood > sandpaper and hardly for sandpaper (mean dK below
  1 paper Nm/rad, a tenth of K_0); the hold's grip force is ordered tape > wood >
  sandpaper; the safety margin of the sensed tips (F_n over the normal force eq 1 needs with
  the true friction, minus 1; median over the first hold) lies in the human 16-42 %
  (000 §II) for each surface.
* **Fig. 9** (tied_blocks, I_FF :data:`I_FF_FIG9` of the grasp, the load growing as each
  block leaves the table, then the push): baseline and Impedance. Claims: Impedance keeps
  the blocks, the baseline loses them, and Impedance raises K with the load (mean dK above
  1 paper Nm/rad).
* **Fig. 7** (tied_blocks, I_FF 0.5 A): baseline and Current (no push), the plant's clean
  current loop, in-loop current-sensor noise sigma (``slip_trial`` docstring) and, on the
  clean loop, Current reflex gains c_F above the default (:data:`C_F_SWEEP`). The grip-force
  oscillation during lift-off: RMS and dominant frequency (1-100 Hz) of the grip force minus
  its 0.1 s moving average. "Oscillates": RMS at least 1.5 x the baseline's on the same
  trial (the strings going taut jerk every mode alike), counted only for lifts that kept the
  blocks (a lost grasp's residual is the fall). Claims: the Current reflex
  oscillates on the clean loop; it oscillates with some sigma of the sweep; it oscillates
  with some c_F of the gain sweep (the stick-slip limit cycle of the proportional law).

A result that does not reproduce is reported as a False claim, explained in the README.
The quick configuration (tests) runs the same trials without the place (the claims end
before it), ends a trial once its object is lost (below the lifted height after the lift: the
baseline on tape and the I_FF floor), holds the Fig. 7 lifts (no push) for 0.2 s only, and
sweeps the noise at 0 and 0.2 A and c_F at 1 A/N only (the pinch's quick run: 16 trials,
with the Fig. 9 pair at its own I_FF).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from server.experiments.slip_trial import TRACE_DT, TrialConfig, TrialResult, run_trial, summarise

NAME = "slip-reflexes"
DESCRIPTION = "000 Figs. 7-10: Current/Pose/Impedance reflexes vs baseline, tied blocks, surfaces"
#: Options of ``teleimpedance experiment slip-reflexes`` (``--grasp``): name -> choices, the
#: first the default. ``pinch``: the 000-like pinch (``PINCH_GRASPS``: the two F/T tips carry
#: ~45 % of the grip; its gain set, docs/slip_reflex.md "Gains on the pinch"); ``side``: the
#: SoftHand's side grasp of the blocks (``GRASPS``, the console's; the default gains).
OPTIONS: dict[str, tuple[str, ...]] = {"grasp": ("pinch", "side")}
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
#: I_FF of the tied-blocks trials of Fig. 7 [A] (the baseline lifts them: the oscillation is
#: compared on the same lift).
I_FF_TIED = 0.5
#: I_FF of the Fig. 9 trials per grasp [A]: on the side grasp the Fig. 7 lifts' (no I_FF
#: separates baseline and Impedance there, docs/slip_reflex.md); on the pinch the Fig. 10
#: I_FF, at which the baseline loses the tied blocks (0.5 A keeps them) and Impedance holds
#: them. When it differs from :data:`I_FF_TIED` the Fig. 9 trials are ``fig9/<mode>``.
I_FF_FIG9: dict[str, float] = {"side": I_FF_TIED, "pinch": 0.45}
#: In-loop current-sensor noise sweep [A] (full; the quick run takes the clean loop and 0.2 A).
NOISE_SWEEP = (0.0, 0.05, 0.1, 0.2, 0.4)
QUICK_NOISE = (0.0, 0.2)
#: Current reflex gains c_F of the Fig. 7 gain sweep [A/N] (clean loop; within the declared
#: 0-10 A/N, the default is 0.2; the quick run takes 1 A/N only).
C_F_SWEEP = (0.5, 1.0, 2.0, 5.0)
QUICK_C_F = (1.0,)
#: The quick run (tests): the claims end before the place, so it is skipped (2 s of 9-11 s a
#: trial), and a lost object ends its trial (``TrialConfig.stop_when_lost``). Shorter
#: approach (2 s), grasp (1 s) and holds (0.5 s) cut its CPU by a quarter but flip four claims
#: (the trials are sensitive to the grasp's settling; docs/slip_reflex.md), so they stay.
QUICK: dict[str, Any] = {"place": False, "stop_when_lost": True}
#: Hold after the lift of the quick Fig. 7 trials (no push) [s].
QUICK_FIG7_HOLD = 0.2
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


@dataclass
class SlipReflexesResult:
    summary: dict[str, Any]
    trials: dict[str, TrialResult]


def check_grasp(grasp: str) -> None:
    """ValueError naming the option and its choices unless `grasp` is one of them."""
    if grasp not in OPTIONS["grasp"]:
        raise ValueError(f"--grasp: got {grasp!r}; allowed {list(OPTIONS['grasp'])}")


def grasp_of(cfg: TrialConfig) -> dict[str, Any]:
    """The trial's grasp pose (``sim.objects.Grasp`` fields, ``dy`` with ``approach_dy``)."""
    g = cfg.grasps[cfg.object_name]
    return {
        "grasp": cfg.grasp,
        "kind": g.kind,
        "dx_m": g.dx,
        "dy_m": g.dy + cfg.approach_dy,
        "dz_m": g.dz,
    }


def trial_plan(quick: bool, grasp: str = "pinch") -> dict[str, TrialConfig]:
    """Trials by key (``fig8/<mode>``, ``surface/<surface>/<mode>``, ``ifloor/sandpaper``,
    ``tied/<mode>/<sigma>``, ``tied/current_cf/<c_F>``), all with `grasp` (``TrialConfig``)."""

    def _base(obj: str, mode: str, i_ff: float, **kw: Any) -> TrialConfig:
        return TrialConfig(
            object_name=obj,
            mode=mode,
            i_ff=i_ff,
            push_force=PUSH[0],
            push_time=PUSH[1],
            grasp=grasp,
            **kw,
        )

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
        if I_FF_FIG9[grasp] != I_FF_TIED:
            c9 = _base("tied_blocks", mode, I_FF_FIG9[grasp])
            plan[f"fig9/{mode}"] = replace(c9, place=False)
    for sigma in QUICK_NOISE if quick else NOISE_SWEEP:
        c = _base("tied_blocks", "current", I_FF_TIED, current_noise=sigma)
        plan[f"tied/current/{sigma:g}"] = replace(c, **tied)
    for c_f in QUICK_C_F if quick else C_F_SWEEP:
        c = _base("tied_blocks", "current", I_FF_TIED, gains={"c_f": c_f})
        plan[f"tied/current_cf/{c_f:g}"] = replace(c, **tied)
    if quick:
        plan = {k: replace(c, **QUICK) for k, c in plan.items()}
        fig7 = [f"tied/current/{sg:g}" for sg in QUICK_NOISE]
        fig7 += [f"tied/current_cf/{c_f:g}" for c_f in QUICK_C_F]
        for key in fig7:  # Fig. 7 reads the lift; the hold only tells a kept lift
            plan[key] = replace(plan[key], hold_time=QUICK_FIG7_HOLD)
    return plan


def fig9_key(trials: dict[str, Any], mode: str) -> str:
    """Key of the Fig. 9 trial in `mode` (``fig9/<mode>`` when the grasp's Fig. 9 I_FF
    differs from the Fig. 7 lifts', else ``tied/<mode>/0``)."""
    return f"fig9/{mode}" if f"fig9/{mode}" in trials else f"tied/{mode}/0"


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


def tip_share(res: dict[str, TrialResult]) -> dict[str, Any]:
    """Share of the grip carried by the two sensed tips (tip F_n sum / total normal force of
    the hand on the object) in each held trial's hold [-], and their median."""
    per: dict[str, float] = {}
    for k, r in res.items():
        w = r.window("hold") & (r.trace["grip"] > 0.5)
        if w.sum() > 10:
            fn = r.trace["fn_thumb"][w] + r.trace["fn_middle"][w]
            per[k] = round(float(np.median(fn / r.trace["grip"][w])), 3)
    return {"median": float(np.median(list(per.values()))) if per else 0.0, "trials": per}


def _run_one(cfg: TrialConfig) -> TrialResult:
    return run_trial(cfg)


def _run_all(
    plan: dict[str, TrialConfig], workers: int, progress: Progress | None
) -> dict[str, TrialResult]:
    keys = list(plan)
    done = run_jobs(_run_one, [plan[k] for k in keys], workers, progress, keys)
    return dict(zip(keys, done, strict=True))


def _lt(a: float | None, b: float | None) -> bool:
    return a is not None and b is not None and a < b


def _views(
    trials: Mapping[str, Mapping[str, Any]],
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Fig. 8 summaries by mode, Fig. 10 Impedance and baseline summaries by surface (tape's
    are the Fig. 8 trials' when the I_FF agrees) and Fig. 9's by mode, from the trials'
    summaries by plan key."""

    def surf(s: str, mode: str) -> Any:
        key = f"surface/{s}/{mode}"
        return trials[key] if key in trials else trials[f"fig8/{mode}"]

    f8 = {m: trials[f"fig8/{m}"] for m in MODES}
    sur = {s: surf(s, "impedance") for s in SURFACES}
    base = {s: surf(s, "baseline") for s in SURFACES}
    f9 = {m: trials[fig9_key(dict(trials), m)] for m in ("baseline", "impedance")}
    return f8, sur, base, f9


def pick_claims(trials: Mapping[str, Mapping[str, Any]]) -> dict[str, bool]:
    """The Fig. 8, 10 and 9 claims (module docstring) from the trials' summaries
    (``slip_trial.summarise``) by plan key; the Fig. 7 claims need the traces (:func:`run`).
    ``slip_reflexes_sources`` scores its gain variants with it."""
    f8, sur, base, f9 = _views(trials)
    pose, imp = f8["pose"], f8["impedance"]

    def stopped(s: Mapping[str, Any], window: str = "") -> bool:
        """Held, no palm-frame slip event, at most STOPPED_DISP in the palm (``window`` "" =
        lift to after the push, "_lift_hold" = lift and hold)."""
        return bool(
            s["held_in_air"]
            and s[f"slip_events{window}"] == 0
            and s[f"rel_disp{window}_max_m"] <= STOPPED_DISP
        )

    def stopped_at_tips(s: Mapping[str, Any]) -> bool:
        """Held, and in lift and hold no slip event and at most STOPPED_DISP of slip against
        either sensed tip."""
        pads = list(s["pad_slip_lift_hold_max_m"].values())
        return bool(
            s["held_in_air"]
            and s["pad_slip_lift_hold_events"] == 0
            and None not in pads
            and max(pads) <= STOPPED_DISP
        )

    dk = [sur[s]["delta_k_mean"] for s in SURFACES]
    dq = [sur[s]["delta_q_mean_rad"] for s in SURFACES]
    grip = [sur[s]["grip_mean_hold_n"] for s in SURFACES]
    margins = [sur[s]["safety_margin"] for s in SURFACES]
    return {
        "fig8_baseline_loses_tape_block": not f8["baseline"]["held_in_air"],
        "fig8_all_reflexes_hold_tape_block": all(
            f8[m]["held_in_air"] for m in ("current", "pose", "impedance")
        ),
        "fig8_pose_and_impedance_stop_slip": stopped(pose) and stopped(imp),
        "fig8_pose_and_impedance_stop_slip_in_lift_and_hold": stopped(pose, "_lift_hold")
        and stopped(imp, "_lift_hold"),
        "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold": stopped_at_tips(pose)
        and stopped_at_tips(imp),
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
            None not in dk + dq
            and dk[0] > dk[1] > dk[2]
            and dq[0] > dq[1] > dq[2]
            and dk[2] < SMALL_DK
        ),
        "fig10_normal_force_tape_wood_sandpaper": bool(
            None not in grip and grip[0] > grip[1] > grip[2]  # type: ignore[operator]
        ),
        "fig10_safety_margin_in_human_range": all(
            m is not None and HUMAN_MARGIN[0] <= m <= HUMAN_MARGIN[1] for m in margins
        ),
        "fig9_impedance_holds_tied_blocks": bool(f9["impedance"]["held_in_air"]),
        "fig9_baseline_loses_tied_blocks": not f9["baseline"]["held_in_air"],
        "fig9_impedance_raises_k_with_the_load": bool(f9["impedance"]["delta_k_mean"] > SMALL_DK),
    }


def run(
    quick: bool = False, progress: Progress | None = None, workers: int = 2, grasp: str = "pinch"
) -> SlipReflexesResult:
    """All trials of :func:`trial_plan` with `grasp` (:data:`OPTIONS`; on `workers`
    processes) and the claims."""
    check_grasp(grasp)
    plan = trial_plan(quick, grasp)
    if progress is not None:
        progress.total = len(plan)
    res = _run_all(plan, workers, progress)
    trials = {k: summarise(r) for k, r in res.items()}
    f8, sur, base, f9 = _views(trials)
    margins = {s: sur[s]["safety_margin"] for s in SURFACES}
    # Fig. 7
    osc = {k: oscillation(r) for k, r in res.items() if k.startswith("tied/")}
    ref = osc["tied/baseline/0"]["grip_rms"]
    ratio_of: dict[str, float | None] = {}
    for k, o in osc.items():
        rms = o["grip_rms"]
        # only a lift that kept the blocks: a lost grasp's residual is the fall, not a loop
        ok = trials[k]["held_in_air"] and rms is not None and ref
        ratio_of[k] = round(rms / ref, 3) if ok else None  # type: ignore[operator]
    ratios = {k.split("/")[2]: r for k, r in ratio_of.items() if k.startswith("tied/current/")}
    gain_ratios = {
        k.split("/")[2]: r for k, r in ratio_of.items() if k.startswith("tied/current_cf/")
    }
    gains_osc = [float(g) for g, r in gain_ratios.items() if r is not None and r >= OSC_RATIO]
    noisy = [
        float(s) for s, r in ratios.items() if float(s) > 0 and r is not None and r >= OSC_RATIO
    ]
    lost = [float(k.split("/")[2]) for k in osc if k.startswith("tied/current/")]
    lost = [sg for sg in lost if not trials[f"tied/current/{sg:g}"]["held_in_air"]]
    claims = {
        **pick_claims(trials),
        "fig7_current_oscillates_clean_loop": bool((ratios.get("0") or 0.0) >= OSC_RATIO),
        "fig7_current_oscillates_with_sensor_noise": bool(noisy),
        "fig7_current_oscillates_at_higher_gain": bool(gains_osc),
    }
    summary = {
        "experiment": NAME,
        "quick": quick,
        "set_up": {
            "grasp": grasp_of(plan["fig8/baseline"]),
            "i_ff_fig8_a": I_FF_FIG8,
            "i_ff_surfaces_a": I_FF_SURFACES,
            "i_ff_tied_a": I_FF_TIED,
            "i_ff_fig9_a": I_FF_FIG9[grasp],
            "gains": plan["fig8/baseline"].reflex_gains,
            "push_n_s": list(PUSH),
            "lift_m": plan["fig8/baseline"].lift_height,
            "noise_sweep_a": list(QUICK_NOISE if quick else NOISE_SWEEP),
            "c_f_sweep_a_per_n": list(QUICK_C_F if quick else C_F_SWEEP),
        },
        "trials": trials,
        "fig8": f8,
        "fig9": f9,
        "surfaces": {"impedance": sur, "baseline": base},
        "safety_margins": margins,
        "oscillation": osc,
        "oscillation_ratio_vs_baseline": ratios,
        "oscillating_noise_a": min(noisy) if noisy else None,
        "oscillation_ratio": ratio_of,
        "oscillation_ratio_vs_gain": gain_ratios,
        "oscillating_c_f_a_per_n": min(gains_osc) if gains_osc else None,
        "current_noise_lost_blocks_a": lost,
        "tip_share": tip_share(res),
        "claims": claims,
    }
    return SlipReflexesResult(summary, res)


def write_outputs(res: SlipReflexesResult, out_dir: Path) -> list[Path]:
    """``fig8_modes.png``, ``fig10_surfaces.png``, ``fig7_tied_blocks.png`` and README.md
    (``server/experiments/slip_reflexes_report.py``)."""
    from server.experiments.slip_reflexes_report import write_report

    return write_report(res, out_dir)
