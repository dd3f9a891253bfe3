"""001 Fig. 8 / 10a on the simulated plant: one grasp-and-lift per object under Stiff (K = 40),
Compliant (K = 10) and Teleimpedance (K from the co-contraction, 001 eq 5).

Set-up (docs/experiments/teleimpedance-grasp/README.md has the numbers):

* The posture command is the same in every mode (001 §7.1): the operator's EMG drives the
  postural synergy (001 eq 3-4) to a closure **just past the contact** of each object
  (:data:`GRASPS`), and the co-contraction FDS + EDC is low for the soft ball, medium for the
  mug and high for the 1.13 kg bottle. :func:`emg_for_posture` inverts eq 3-5 for the
  activations that give that posture at that co-contraction.
* The grasp force is then the impedance law's ``k (q_ref - q)`` with ``k = 0.084 K`` Nm/rad
  (docs/model.md): for a given posture, K alone orders the forces.
* Variant ``full_closure`` (full experiment only): the same co-contractions with a posture at
  the free full closure (4.5 rad). The reference then lies ~1.5 rad past the contact of the
  mug and the bottle and even K = 10 presses with ~1.2-1.4 Nm, more than these objects need:
  Compliant lifts everything, Stiff and Teleimpedance both saturate the motor on the mug and
  the ordering collapses. This is why the main variant closes
  just past contact, as the paper's subjects did ("fairly good position tracking").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.synergy import SynergyParams
from controllers.teleimpedance import TeleimpedanceParams
from server.experiments import claims_line
from server.experiments.grasp_and_lift import GRASP_MODES, RunConfig, RunResult, run_many
from server.experiments.progress import Progress

NAME = "teleimpedance-grasp"
DESCRIPTION = "001 Fig. 8/10a: grasp-and-lift of soft ball, mug, bottle under 3 modes"


@dataclass(frozen=True)
class GraspSetup:
    """The operator's grasp of one object.

    Attributes:
        object: Library object.
        posture: Motor reference the postural synergy settles at [rad] (0 open, 4.5 free
            full closure).
        cocontraction: FDS + EDC during the grasp [0-2].
        level: ``low`` / ``medium`` / ``high`` (001 §8.1).
    """

    object: str
    posture: float
    cocontraction: float
    level: str


#: Postures and co-contractions (measured thresholds in the README): the ball (top grasp,
#: 70 mm) is first touched at ~2.6 rad and squeezed out of a palm-down grasp at high force, so
#: 4.0 rad at low co-contraction (0.5 let the ball roll out during the hold). The mug and
#: the bottle (80-82 mm, side grasps) are touched
#: at ~1.8-2.2 rad; on this plant the short mug needs ~0.9 Nm of interaction torque to stay
#: in the hand through the lift and the tall bottle ~0.5 Nm (its fingers wrap a longer
#: body), so both are "rigid/heavy" grasps at high co-contraction, the mug closed further.
GRASPS: tuple[GraspSetup, ...] = (
    GraspSetup("soft_ball", 4.0, 0.7, "low"),
    GraspSetup("mug", 3.2, 1.5, "high"),
    GraspSetup("bottle", 2.8, 1.5, "high"),
)
#: The heavy object of the claims.
HEAVY = "bottle"
#: The soft object of the claims.
SOFT = "soft_ball"
#: Full phase timings: 2 s approach, 1 s grasp, 1 s lift, 2 s hold (6.1 s simulated).
FULL_TIMING = {
    "approach_time": 2.0,
    "settle_time": 0.1,
    "grasp_time": 1.0,
    "lift_time": 1.0,
    "duration": 6.1,
}
#: Shortened (tests): the same run with a 0.5 s hold (4.6 s simulated).
QUICK_TIMING = {**FULL_TIMING, "duration": 4.6}


def emg_for_posture(
    posture: float, cocontraction: float, synergy: SynergyParams | None = None
) -> tuple[float, float]:
    """Activations (fds, edc) whose synergy reference settles at motor angle `posture` [rad]
    with FDS + EDC = `cocontraction`: the steady state of 001 eq 3 is
    ``q_s = q_0 + a_tau delta / K_n`` with delta (eq 4) and K_n = K / k_max (eq 5).

    Raises:
        ValueError: no activations in [0, 1] give it (naming the quantity and range).
    """
    sp = synergy or SynergyParams()
    tp = TeleimpedanceParams()
    q_s = (posture - tp.q_open) / (tp.q_closed - tp.q_open)
    if not 0.0 <= q_s <= 1.0:
        raise ValueError(f"posture must be in [{tp.q_open}, {tp.q_closed}] rad, got {posture}")
    if not 0.0 <= cocontraction <= 2.0:
        raise ValueError(f"cocontraction must be in [0, 2], got {cocontraction}")
    k = sp.k_max * sp.a_k * math.tanh(0.5 * sp.b_k * cocontraction)
    k_n = min(max(k, sp.k_min), sp.k_max) / sp.k_max
    delta = (q_s - sp.q_0) * k_n / sp.a_tau
    if not abs(delta) < sp.a_q:
        raise ValueError(f"posture {posture} rad needs |delta| = {abs(delta):.3f} >= a_q")
    diff = 2.0 * math.atanh(delta / sp.a_q) / sp.b_q
    fds, edc = 0.5 * (cocontraction + diff), 0.5 * (cocontraction - diff)
    if not (0.0 <= fds <= 1.0 and 0.0 <= edc <= 1.0):
        raise ValueError(
            f"posture {posture} rad at FDS+EDC = {cocontraction} needs fds = {fds:.3f}, "
            f"edc = {edc:.3f}, outside [0, 1]"
        )
    return round(fds, 4), round(edc, 4)


def configs(quick: bool = False, variant: str = "posture", seed: int = 0) -> list[RunConfig]:
    """Run configurations: every object x mode (quick: only the runs the claims need)."""
    timing = QUICK_TIMING if quick else FULL_TIMING
    out = []
    for g in GRASPS:
        posture = g.posture if variant == "posture" else TeleimpedanceParams().q_closed
        fds, edc = emg_for_posture(posture, g.cocontraction)
        for mode in GRASP_MODES:
            if quick and not _needed(g.object, mode):
                continue
            out.append(RunConfig(g.object, mode, fds, edc, seed=seed, **timing))  # type: ignore[arg-type]
    return out


def _needed(obj: str, mode: str) -> bool:
    return obj == SOFT or (obj == HEAVY and mode != "stiff")


def row(r: RunResult) -> dict[str, Any]:
    s = r.summary
    tau = s["tau_int_nm"]
    st = s["object_status"]
    return {
        "object": s["object"],
        "mode": s["mode"],
        "fds": s["emg"]["fds"],
        "edc": s["emg"]["edc"],
        "k_mean": s["stiffness"]["mean"],
        "tau_peak_est": tau["estimated"]["peak"],
        "tau_peak_true": tau["true"]["peak"],
        "tau_mean_est": tau["estimated"]["mean"],
        "tau_mean_true": tau["true"]["mean"],
        "tau_hold_est": tau["estimated_hold_mean"],
        "tau_hold_true": tau["true_hold_mean"],
        "current_peak": s["current_a"]["peak"],
        "lifted": st["lifted"],
        "dropped": st["dropped"],
        "damaged": st["damaged"],
        "held": st["held_at_end"],
        "height": st["height_m"],
        "sim_per_wall": s["timing"]["sim_per_wall"],
    }


def claims(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The paper's expected outcome checked on `rows` (None where a run is missing).

    * ``stiff_highest``: on every object run under Stiff, Stiff's peak true interaction
      torque is >= every other mode's (2 % tie tolerance);
    * ``compliant_fails_heavy``: Compliant does not hold the heavy object at the end;
    * ``teleimpedance_lifts_all``: Teleimpedance holds every object at the end;
    * ``teleimpedance_below_stiff_on_soft``: lower peak true torque than Stiff on the soft ball
      (quick runs skip Stiff on the heavy object).
    """
    by = {(r["object"], r["mode"]): r for r in rows}
    objs = sorted({r["object"] for r in rows})
    out: dict[str, Any] = {}
    stiff = [o for o in objs if (o, "stiff") in by]
    out["stiff_highest"] = all(
        by[(o, "stiff")]["tau_peak_true"] >= 0.98 * by[(o, m)]["tau_peak_true"]
        for o in stiff
        for m in GRASP_MODES
        if (o, m) in by
    )
    c = by.get((HEAVY, "compliant"))
    out["compliant_fails_heavy"] = None if c is None else not c["held"]
    tele = [by[(o, "teleimpedance")] for o in objs if (o, "teleimpedance") in by]
    out["teleimpedance_lifts_all"] = bool(tele) and all(r["held"] for r in tele)
    ts, ss = by.get((SOFT, "teleimpedance")), by.get((SOFT, "stiff"))
    out["teleimpedance_below_stiff_on_soft"] = (
        None if ts is None or ss is None else ts["tau_peak_true"] < ss["tau_peak_true"]
    )
    return out


@dataclass
class GraspExperiment:
    """Result of :func:`run`."""

    summary: dict[str, Any]
    results: dict[str, list[RunResult]]


def run(quick: bool = False, progress: Progress | None = None, workers: int = 2) -> GraspExperiment:
    """All runs; the full experiment adds the ``full_closure`` variant."""
    variants = ("posture",) if quick else ("posture", "full_closure")
    cfgs = {v: configs(quick, v) for v in variants}
    flat = [c for v in variants for c in cfgs[v]]
    if progress is not None:
        progress.total = len(flat)
    res = run_many(flat, workers, progress)
    results: dict[str, list[RunResult]] = {}
    i = 0
    for v in variants:
        results[v] = res[i : i + len(cfgs[v])]
        i += len(cfgs[v])
    summary: dict[str, Any] = {"experiment": NAME, "quick": quick}
    for v in variants:
        rows = [row(r) for r in results[v]]
        summary[v] = {"runs": rows, "claims": claims(rows)}
    summary["claims"] = summary["posture"]["claims"]
    summary["grasps"] = [
        {
            "object": g.object,
            "posture_rad": g.posture,
            "cocontraction": g.cocontraction,
            "level": g.level,
        }
        for g in GRASPS
    ]
    return GraspExperiment(summary, results)


def _fmt(v: Any, nd: int = 3) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return "-" if v is None else str(v)


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of `rows`."""
    head = (
        "| object | mode | FDS, EDC | K mean | peak τ̂_int | peak τ_int true | hold τ̂ | "
        "hold τ true | peak I [A] | lifted | dropped | damaged | held at end |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['object']} | {r['mode']} | {r['fds']:.2f}, {r['edc']:.2f} | {_fmt(r['k_mean'], 1)} "
        f"| {_fmt(r['tau_peak_est'])} | {_fmt(r['tau_peak_true'])} | {_fmt(r['tau_hold_est'])} "
        f"| {_fmt(r['tau_hold_true'])} | {_fmt(r['current_peak'], 2)} | {_fmt(r['lifted'])} "
        f"| {_fmt(r['dropped'])} | {_fmt(r['damaged'])} | {_fmt(r['held'])} |"
        for r in rows
    ]
    return head + "\n".join(lines) + "\n"


NOTES = """## Why this set-up (and what the plant does)

* **Reference, not current, orders the modes.** The grasp force is `0.084 K (q_ref − q)` Nm
  at the spool (docs/model.md). With a postural synergy that saturates at the free full
  closure (variant above) the reference lies ~1.5 rad past the contact of the mug and the
  bottle, so even K = 10 presses with 1.2–1.4 Nm and lifts everything, while K = 26–40 both
  saturate the 2.165 A limit on the mug: no ordering. With the posture just past contact (the
  same posture command in every mode, 001 §7.1), K alone sets the force and the paper's
  ordering appears.
* **What each object needs on this plant** (measured on shortened runs, posture sweeps):
  the 1.13 kg bottle stays in the side grasp from ~0.5 Nm of interaction torque (Compliant
  lost it at 0.35–0.47 Nm and held it at 0.6 Nm), the 0.35 kg mug needs ~0.9 Nm (0.76 Nm
  slipped out during the hold): the short mug is the harder grasp here, so it also gets a
  high co-contraction. The soft ball (top grasp) is held in every mode with the posture
  just past contact; with the full-closure posture (variant) Stiff and Teleimpedance squeeze
  it out of the palm-down grasp at high force, the paper's "undesired deformations" of the
  Stiff controller. (Before the friction cone's `impratio` went from 10 to 100, docs/model.md
  "Grasp creep", Stiff lost the ball in the main set-up too.)
* **Ties.** On the mug and the bottle Teleimpedance's K ≈ 38 and Stiff's K = 40 give the same
  torque within 2 % (the claim allows a 2 % tie); the difference the paper shows is on the
  soft object, where the low co-contraction gives K ≈ 19 and clearly less torque than Stiff.
* The approach to the bottle sweeps the hand through the top of the 25 cm bottle and nudges
  it (~3.5 cm); the grasp still closes on it (reported to the plant owner).
"""


COLORS = {"stiff": "tab:red", "compliant": "tab:blue", "teleimpedance": "tab:green"}


def write_outputs(exp: GraspExperiment, out_dir: Path) -> list[Path]:
    """``grasp_traces.png`` (Fig. 8-like), ``grasp_summary.png`` (Fig. 10a-like), README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    res = exp.results["posture"]
    objs = [g.object for g in GRASPS if any(r.summary["object"] == g.object for r in res)]
    fig, ax = plt.subplots(4, len(objs), figsize=(4.2 * len(objs), 10), sharex=True, squeeze=False)
    for j, o in enumerate(objs):
        for r in (r for r in res if r.summary["object"] == o):
            a, m = r.trace, r.summary["mode"]
            col = COLORS[m]
            ax[0, j].plot(a["t"], a["tau_int"], color=col, lw=1.0, label=f"{m} τ̂")
            ax[0, j].plot(a["t"], a["tau_int_true"], color=col, lw=0.8, ls="--")
            ax[1, j].plot(a["t"], a["motor_q"], color=col, lw=1.0, label=m)
            ax[1, j].plot(a["t"], a["motor_ref"], color=col, lw=0.7, ls=":")
            ax[2, j].plot(a["t"], a["stiffness"], color=col, lw=1.0, label=m)
            ax[3, j].plot(a["t"], a["height"], color=col, lw=1.0, label=m)
            if m == "teleimpedance":
                ax[2, j].plot(
                    a["t"],
                    50 * (a["fds"] + a["edc"]) / 2,
                    color="0.5",
                    lw=0.6,
                    label="50·(FDS+EDC)/2",
                )
        ax[0, j].set_title(o)
        for t0 in (r.summary["phases"] for r in res[:1]):
            for p in t0:
                for k in range(4):
                    ax[k, j].axvline(p["t"], color="0.85", lw=0.6)
    ax[0, 0].set_ylabel("τ_int [Nm] (solid est., dashed true)")
    ax[1, 0].set_ylabel("motor q, q_ref (dotted) [rad]")
    ax[2, 0].set_ylabel("K [paper Nm/rad]")
    ax[3, 0].set_ylabel("object height [m]")
    for a_ in ax[-1]:
        a_.set_xlabel("time [s]")
    for a_ in ax.ravel():
        a_.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    ax[2, -1].legend(fontsize=7)
    fig.suptitle("Grasp-and-lift under Stiff / Compliant / Teleimpedance (001 Fig. 8)")
    fig.tight_layout()
    p1 = out_dir / "grasp_traces.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)

    rows = exp.summary["posture"]["runs"]
    fig2, bx = plt.subplots(1, 1, figsize=(7, 4))
    w = 0.26
    for k, m in enumerate(GRASP_MODES):
        xs, ys, held = [], [], []
        for j, o in enumerate(objs):
            row = next((x for x in rows if x["object"] == o and x["mode"] == m), None)
            if row is None:
                continue
            xs.append(j + (k - 1) * w)
            ys.append(row["tau_mean_true"])
            held.append(row["held"])
        bars = bx.bar(xs, ys, w, color=COLORS[m], label=m)
        for b, h in zip(bars, held, strict=True):
            bx.text(
                b.get_x() + w / 2,
                b.get_height(),
                "" if h else "not held",
                ha="center",
                va="bottom",
                fontsize=7,
                rotation=90,
            )
    bx.set_xticks(range(len(objs)), objs)
    bx.set_ylabel("mean true τ_int, grasp onset to end [Nm]")
    bx.set_title("Mean interaction torque per object and mode (001 Fig. 10a)")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3, axis="y")
    fig2.tight_layout()
    p2 = out_dir / "grasp_summary.png"
    fig2.savefig(p2, dpi=100)
    plt.close(fig2)

    s = exp.summary
    text = [
        f"# {NAME}: 001 Fig. 8 / 10a on the simulated plant\n",
        "Generated by `teleimpedance experiment teleimpedance-grasp` "
        "(`server/experiments/teleimpedance_grasp.py`). Figures: `grasp_traces.png` "
        "(Fig. 8-like traces), `grasp_summary.png` (Fig. 10a-like bars).\n",
        "Torques are output-shaft interaction torques [Nm] (docs/model.md); τ̂ the observer "
        "(001 eq 11), τ true the plant's ground truth. Peak and mean over grasp onset to end, "
        "hold = the final hold phase. K in the paper's Nm/rad.\n",
        "## Grasps (same posture command in every mode)\n",
        "| object | posture q_ref [rad] | FDS+EDC | level |\n|---|---|---|---|\n"
        + "\n".join(
            f"| {g['object']} | {g['posture_rad']} | {g['cocontraction']} | {g['level']} |"
            for g in s["grasps"]
        )
        + "\n",
        "## Results: posture just past contact\n",
        table(s["posture"]["runs"]),
        claims_line(s["posture"]["claims"], _fmt),
    ]
    if "full_closure" in s:
        text += [
            "## Variant: posture at the free full closure (4.5 rad)\n",
            table(s["full_closure"]["runs"]),
            claims_line(s["full_closure"]["claims"], _fmt),
        ]
    text.append(NOTES)
    p3 = out_dir / "README.md"
    p3.write_text("\n".join(text))
    return [p1, p2, p3]


def _check_numbers(rows: list[dict[str, Any]]) -> bool:
    """All torque fields finite (sanity for the tests)."""
    return all(np.isfinite(r["tau_peak_true"]) for r in rows)
