"""000 §III-B1 friction estimation: the Slide phase on the tape, wood and sandpaper blocks.

For each surface the middle ThimbleSense tip is slid over the fixed block
(``sim.friction_slide.slide_trial``): a *drag* (5 cm/s, 5 N) gives mu_T as the peak of
||F_t||/||F_n|| within the first 600 ms, a *twist* (the pressed tip end yawed 0.6 rad in 1.5 s)
gives mu_R as the peak of |tau|/||F_n|| (``controllers.friction_estimation``). The simulator
knows the true coefficients (``sim.slip_adapter.true_friction``), so the table reports the
estimates against them.

Claimed bounds, derived from the estimator's documented accuracy (docs/slip_reflex.md,
tests/sim/test_friction_slide.py):

* |mu_T error| <= 0.02: MuJoCo's elliptic cone holds ||F_t|| = mu ||F_n|| while sliding, and
  intrinsic contact sensing errs by about 0.03 N + 2 % on forces of ~5 N, i.e. +-0.02 on
  the ratio.
* mu_R relative error within [-8 %, +2 %]: the elliptic cone lowers the torsion limit to
  mu_R F_n sqrt(1 - (F_t / mu_T F_n)^2) by the tangential load the twist carries, so the
  estimate sits a little *below* the model (documented 4.75-4.92 mm of 5 mm); +2 % is the
  sensing error.
* mu_T ordered tape < wood < sandpaper, as the surfaces.

On the engine (``engine``): the console's "slide to estimate friction", protocol ``friction``
of a real ``server.session.Session`` (``server/friction_run.py``: touch, hold, drag, twist
about the pressed contact on a bar free on the table) gives mu_T and mu_R in its
``friction_estimate`` event; the table reports them against the model's as well, with the
same mu_R range (claim ``engine_mu_r_within_range``) and the session test's mu_T bound 0.05
(stick-slip of the free bar, tests/server/test_session_friction.py).

The quick configuration is the same slides (each is short already): 6 slides, and the engine
protocol on ``bar_smooth`` only (the full run adds ``bar_sandpaper``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from server.experiments import claims_line
from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from sim.friction_slide import SURFACE_BLOCKS, SlideConfig, SlideResult, slide_trial

NAME = "friction-estimation"
DESCRIPTION = "000 §III-B1: Slide phase on tape/wood/sandpaper, estimated vs true mu_T, mu_R"
#: Largest |estimated - true| mu_T [-] (module docstring).
MU_T_TOLERANCE = 0.02
#: Accepted relative mu_R error range [-] (module docstring).
MU_R_RANGE = (-0.08, 0.02)
#: Bars of the engine's ``friction`` protocol (full run; quick: the first).
ENGINE_BARS = ("bar_smooth", "bar_sandpaper")
#: Largest |estimated - true| mu_T of the engine protocol on a free bar [-] (module docstring).
ENGINE_MU_T_TOLERANCE = 0.05
#: Simulated time budget of one engine protocol run [s] (it takes ~9 s).
ENGINE_MAX_TIME = 20.0


@dataclass
class FrictionResult:
    summary: dict[str, Any]
    drags: dict[str, SlideResult]
    twists: dict[str, SlideResult]


def engine_estimate(obj: str) -> dict[str, Any]:
    """The ``friction_estimate`` event body of protocol ``friction`` on `obj` in a real
    session (seed 0); ``reason`` says why when it gave none within ``ENGINE_MAX_TIME``."""
    from server.session import Session
    from wire.commands import parse_command

    s = Session(obj, seed=0)
    s.apply(parse_command("scenario", {"protocol": "friction"}))
    for _ in range(round(ENGINE_MAX_TIME / s.plant.config.control_period)):
        s.tick()
        for e in s.pop_events():
            if e["type"] == "friction_estimate":
                return {k: v for k, v in e.items() if k not in ("schema", "type")}
    return {"object": obj, "reason": f"no estimate within {ENGINE_MAX_TIME} s"}


def _slide(job: tuple[str, str]) -> SlideResult | dict[str, Any]:
    obj, motion = job
    if motion == "engine":
        return engine_estimate(obj)
    return slide_trial(obj, SlideConfig(motion=motion))


def run(quick: bool = False, progress: Progress | None = None, workers: int = 2) -> FrictionResult:
    """Drag and twist on each surface (`quick` runs the same six slides)."""
    jobs = [(obj, motion) for obj in SURFACE_BLOCKS.values() for motion in ("drag", "twist")]
    jobs += [(bar, "engine") for bar in (ENGINE_BARS[:1] if quick else ENGINE_BARS)]
    if progress is not None:
        progress.total = len(jobs)
    done = run_jobs(_slide, jobs, workers, progress, [f"{o} {m}" for o, m in jobs])
    results: dict[tuple[str, str], Any] = dict(zip(jobs, done, strict=True))
    drags = {s: results[(o, "drag")] for s, o in SURFACE_BLOCKS.items()}
    twists = {s: results[(o, "twist")] for s, o in SURFACE_BLOCKS.items()}
    rows: list[dict[str, Any]] = []
    for s in SURFACE_BLOCKS:
        d, w = drags[s], twists[s]
        rel_r = w.error_mu_r / w.true_mu_r
        rows.append(
            {
                "surface": s,
                "object": d.object_name,
                "true_mu_t": round(d.true_mu_t, 4),
                "mu_t": round(d.estimate.mu_t, 4),
                "error_mu_t": round(d.error_mu_t, 4),
                "true_mu_r_m": round(w.true_mu_r, 6),
                "mu_r_m": round(w.estimate.mu_r, 6),
                "error_mu_r_m": round(w.error_mu_r, 6),
                "rel_error_mu_r": round(rel_r, 4),
                "rotational": bool(w.estimate.rotational),
                "drag_mu_r_m": round(d.estimate.mu_r, 6),
                "t_peak_mu_t_s": round(d.estimate.t_peak_t, 4),
                "t_peak_mu_r_s": round(w.estimate.t_peak_r, 4),
            }
        )
    engine = [results[j] for j in jobs if j[1] == "engine"]

    def _engine_ok(e: dict[str, Any]) -> bool:
        return bool(
            e.get("reason") is None
            and e["rotational"]
            and abs(e["error"]) <= ENGINE_MU_T_TOLERANCE
            and MU_R_RANGE[0] <= e["error_mu_r"] / e["mu_r_true"] <= MU_R_RANGE[1]
        )

    mus = [r["mu_t"] for r in rows]
    claims = {
        "mu_t_within_tolerance": all(abs(r["error_mu_t"]) <= MU_T_TOLERANCE for r in rows),
        "mu_r_within_range": all(
            r["rotational"] and MU_R_RANGE[0] <= r["rel_error_mu_r"] <= MU_R_RANGE[1] for r in rows
        ),
        "mu_t_ordered_tape_wood_sandpaper": bool(mus[0] < mus[1] < mus[2]),
        "engine_mu_r_within_range": bool(engine) and all(_engine_ok(e) for e in engine),
    }
    summary = {
        "experiment": NAME,
        "quick": quick,
        "surfaces": rows,
        "mu_t_tolerance": MU_T_TOLERANCE,
        "mu_r_rel_range": list(MU_R_RANGE),
        "engine": engine,
        "engine_mu_t_tolerance": ENGINE_MU_T_TOLERANCE,
        "drag": {"speed_m_s": 0.05, "normal_force_n": 5.0, "window_s": 0.6},
        "twist": {"yaw_rad": 0.6, "time_s": 1.5, "normal_force_n": 5.0},
        "claims": claims,
    }
    return FrictionResult(summary, drags, twists)


def write_outputs(res: FrictionResult, out_dir: Path) -> list[Path]:
    """``friction_estimation.png`` (ratios against time with the 600 ms window, per surface)
    and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    colors = {"tape": "tab:green", "wood": "tab:blue", "sandpaper": "tab:red"}
    fig, ax = plt.subplots(2, 1, figsize=(9, 7))
    for s, d in res.drags.items():
        ok = d.fn > 1.0
        ax[0].plot(d.t[ok], d.ft[ok] / d.fn[ok], color=colors[s], label=f"{s} ‖F_t‖/‖F_n‖")
        ax[0].axhline(d.true_mu_t, color=colors[s], ls=":", lw=0.8)
    for s, w in res.twists.items():
        ok = w.fn > 1.0
        ax[1].plot(w.t[ok], 1e3 * np.abs(w.tau[ok]) / w.fn[ok], color=colors[s], label=s)
        ax[1].axhline(1e3 * w.true_mu_r, color="k", ls=":", lw=0.8)
    for a in ax:
        a.axvspan(0.0, 0.6, color="0.9", zorder=0)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    ax[0].set_ylabel("drag: ‖F_t‖/‖F_n‖ [-]")
    ax[1].set_ylabel("twist: |τ|/‖F_n‖ [mm]")
    ax[1].set_xlabel("time since the slide started [s] (grey: 600 ms window)")
    fig.suptitle("000 Slide phase: friction estimates (dotted: the model's μ)")
    fig.tight_layout()
    p1 = out_dir / "friction_estimation.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)
    summ = res.summary
    lines = [
        f"# {NAME}: 000 §III-B1 Slide phase on three surfaces\n",
        "Generated by `teleimpedance experiment friction-estimation` "
        "(`server/experiments/friction_estimation.py`); figure `friction_estimation.png`. "
        "Middle ThimbleSense tip on the fixed blocks of 000 §IV; drag 5 cm/s with 5 N for "
        "μ_T, twist 0.6 rad in 1.5 s about the pressed tip end for μ_R; peaks within the "
        "first 600 ms (`controllers/friction_estimation.py`).\n",
        "| surface | true μ | estimated μ_T | error | true μ_R [mm] | estimated μ_R [mm] "
        "| error [%] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summ["surfaces"]:
        lines.append(
            f"| {r['surface']} | {r['true_mu_t']:.3f} | {r['mu_t']:.4f} | {r['error_mu_t']:+.4f} "
            f"| {1e3 * r['true_mu_r_m']:.2f} | {1e3 * r['mu_r_m']:.3f} "
            f"| {100 * r['rel_error_mu_r']:+.1f} |"
        )
    lines += [
        "",
        "On the engine: protocol `friction` of a session (`server/friction_run.py`: `touch`, "
        "`hold` 1 s, `slide` 8 cm at 5 cm/s with 5 N, `twist` 34° in 1.5 s about the pressed "
        "tip; the bar free on the table), its `friction_estimate` event:",
        "",
        "| object | surface | true μ | μ_T | error | true μ_R [mm] | μ_R [mm] | error [%] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in summ["engine"]:
        if e.get("reason") is not None or not e.get("rotational"):
            lines.append(f"| {e['object']} | – | – | – | – | – | – | {e.get('reason')} |")
            continue
        lines.append(
            f"| {e['object']} | {e['surface']} | {e['mu_true']:.3f} | {e['mu_t']:.4f} "
            f"| {e['error']:+.4f} | {1e3 * e['mu_r_true']:.2f} | {1e3 * e['mu_r']:.3f} "
            f"| {100 * e['error_mu_r'] / e['mu_r_true']:+.1f} |"
        )
    lines += [
        "",
        f"Bounds: |μ_T error| ≤ {MU_T_TOLERANCE} (intrinsic contact sensing: ±0.03 N + 2 % on "
        f"~5 N; on the engine's free bar {ENGINE_MU_T_TOLERANCE}: its stick-slip breakaway "
        "peak); μ_R error within "
        f"{100 * MU_R_RANGE[0]:+.0f} … {100 * MU_R_RANGE[1]:+.0f} % (MuJoCo's elliptic cone "
        "lowers the torsion limit by the tangential load the twist carries, so the estimate "
        "sits below the model). The drag alone gives μ_R ≈ 0 (flagged `rotational` False): "
        '000 slid "along both translational and rotational directions".',
        "",
        claims_line(summ["claims"]),
    ]
    p2 = out_dir / "README.md"
    p2.write_text("\n".join(lines))
    return [p1, p2]
