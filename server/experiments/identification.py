"""001 §4 identification check: the hand disturbance model (eq 9) and what its feed-forward
buys at K = 5.

Full run: the constant-velocity sweeps and least-squares fit of
``server.experiments.identification_sweeps`` (not saved: ``teleimpedance identify --save`` does
that), then a K = 5 raised-cosine position reference (0.6 -> 3.6 rad) tracked with and without the
feed-forward current of the *fitted* model, at 0.25 and 0.5 Hz; the MAE of the true motor angle
after the first half period (same definition as ``sine_check``). 001 reports a 35 % MAE reduction at
K = 5 on the real hand. Quick run (tests): the saved model (sim/hands/softhand_disturbance.json,
kept equal to a fresh fit by tests/experiments/test_identification_sweeps.py), one 0.5 Hz check of
1.5 periods.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.disturbance import DisturbanceModel, DisturbanceParams, load_disturbance
from server.experiments import claims_line
from server.experiments.identification_sweeps import (
    DEFAULT_PARAMS_PATH,
    SweepData,
    fit_sweeps,
    run_sweeps,
    sine_run,
    steady_mask,
)
from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from sim.softhand import softhand_spec

NAME = "identification"
DESCRIPTION = "001 §4: disturbance model fit and K = 5 sine MAE with vs without feed-forward"
Q_RANGE = (0.6, 3.6)
K_CHECK = 5.0


@dataclass
class IdentificationResult:
    summary: dict[str, Any]
    sweeps: SweepData | None
    params: DisturbanceParams
    sines: dict[str, dict[str, Any]]


def _sine_job(args: tuple[DisturbanceParams, bool, float, float]) -> dict[str, Any]:
    params, ff, frequency, periods = args
    return sine_run(params, ff, K_CHECK, Q_RANGE, frequency, periods)


def _run_sines(
    params: DisturbanceParams, checks: list[tuple[float, float]], workers: int, progress: Any
) -> dict[str, dict[str, Any]]:
    jobs = [(params, ff, f, n) for f, n in checks for ff in (False, True)]
    keys = [f"{f}Hz_{'with' if ff else 'without'}" for f, _ in checks for ff in (False, True)]
    done = run_jobs(_sine_job, jobs, workers, progress, keys)
    return dict(zip(keys, done, strict=True))


def run(
    quick: bool = False, progress: Progress | None = None, workers: int = 2
) -> IdentificationResult:
    checks = [(0.5, 1.5)] if quick else [(0.25, 2.0), (0.5, 2.0)]
    if progress is not None:
        progress.total = 2 * len(checks) + (0 if quick else 1)
    sweeps = None
    summary: dict[str, Any] = {"experiment": NAME, "quick": quick, "k": K_CHECK}
    if quick:
        params = load_disturbance(DEFAULT_PARAMS_PATH)
        summary["model"] = str(DEFAULT_PARAMS_PATH.name)
    else:
        sweeps = run_sweeps()
        fit = fit_sweeps(sweeps)
        params = fit.params
        summary["model"] = "fresh fit"
        summary["fit"] = {
            d: {"samples": f.samples, "r2": round(f.r2, 4), "rms_nm": round(f.rms, 4)}
            for d, f in (("close", fit.close), ("open", fit.open))
        }
        if progress is not None:
            progress.step("sweeps + fit")
    summary["params"] = {
        k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(params).items()
    }
    fr = softhand_spec().actuation[0].friction
    summary["plant_truth"] = {
        "n_close": fr.n_close,
        "n_open": fr.n_open,
        "coulomb_nm": fr.coulomb,
        "d_close": fr.viscous_close,
        "d_open": fr.viscous_open,
    }
    sines = _run_sines(params, checks, workers, progress)
    mae = []
    for f, _ in checks:
        w, wo = sines[f"{f}Hz_with"]["mae"], sines[f"{f}Hz_without"]["mae"]
        mae.append(
            {
                "frequency_hz": f,
                "mae_without_rad": round(wo, 4),
                "mae_with_rad": round(w, 4),
                "reduction": round(1.0 - w / wo, 4),
            }
        )
    summary["sine_checks"] = mae
    summary["paper_reduction"] = 0.35
    summary["claims"] = {
        "feedforward_reduces_mae": all(m["mae_with_rad"] < m["mae_without_rad"] for m in mae),
        "reduction_at_least_paper": all(m["reduction"] >= 0.35 for m in mae),
    }
    return IdentificationResult(summary, sweeps, params, sines)


def write_outputs(res: IdentificationResult, out_dir: Path) -> list[Path]:
    """``identification.png`` (sweep fit, if any, and K = 5 tracking) and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    freqs = [m["frequency_hz"] for m in res.summary["sine_checks"]]
    ncol = len(freqs) + (1 if res.sweeps is not None else 0)
    fig, ax = plt.subplots(1, ncol, figsize=(5 * ncol, 4), squeeze=False)
    col = 0
    if res.sweeps is not None:
        d = res.sweeps
        m = steady_mask(d)
        model = DisturbanceModel(res.params)
        a = ax[0, 0]
        for sign, c, lab in ((1, "tab:red", "closing"), (-1, "tab:blue", "opening")):
            sel = m & (np.sign(d.qd) == sign)
            a.plot(d.q[sel], d.tau[sel], ".", ms=1, color=c, alpha=0.3, label=f"{lab} data")
            qs = np.linspace(d.q[sel].min(), d.q[sel].max(), 100)
            v = float(np.median(d.qd[sel]))
            a.plot(qs, [model.torque(q, v) for q in qs], color=c, lw=1.5, label=f"{lab} fit")
        a.set_xlabel("motor angle q [rad]")
        a.set_ylabel("N K_t I [Nm]")
        a.set_title("Sweeps and eq 9 fit")
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
        col = 1
    for f in freqs:
        a = ax[0, col]
        w, wo = res.sines[f"{f}Hz_with"], res.sines[f"{f}Hz_without"]
        a.plot(w["t"], w["ideal"], "k--", lw=0.8, label="reference")
        a.plot(wo["t"], wo["q"], color="tab:orange", lw=1.0, label=f"no FF (MAE {wo['mae']:.3f})")
        a.plot(w["t"], w["q"], color="tab:green", lw=1.0, label=f"FF (MAE {w['mae']:.3f})")
        a.set_title(f"K = {K_CHECK:g}, {f} Hz")
        a.set_xlabel("time [s]")
        a.set_ylabel("motor angle [rad]")
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
        col += 1
    fig.tight_layout()
    p1 = out_dir / "identification.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)
    s = res.summary
    lines = [
        f"# {NAME}: hand disturbance model (001 eq 9) and feed-forward check (001 §4)\n",
        "Generated by `teleimpedance experiment identification` "
        "(`server/experiments/identification.py`); figure `identification.png`. "
        f"Model: {s['model']}.\n",
    ]
    if "fit" in s:
        lines.append(
            "| direction | samples | R² | RMS [Nm] |\n|---|---|---|---|\n"
            + "\n".join(
                f"| {d} | {f['samples']} | {f['r2']:.3f} | {f['rms_nm']:.4f} |"
                for d, f in s["fit"].items()
            )
            + "\n"
        )
    p = s["params"]
    t = s["plant_truth"]
    lines.append(
        "| parameter | fitted | plant |\n|---|---|---|\n"
        f"| q_o [rad] | {p['q_o']:.3f} | - |\n"
        f"| D_1 closing [Nm s/rad] | {p['d_close']:.4f} | {t['d_close']} |\n"
        f"| D_2 opening [Nm s/rad] | {p['d_open']:.4f} | {t['d_open']} |\n"
        f"| Coulomb closing / opening [Nm] | {p['c_close']:.4f} / {p['c_open']:.4f} | "
        f"±{t['coulomb_nm']} |\n"
        f"| (1 + n_s1), (1 − n_s2) | see tests/experiments/test_identification_sweeps.py | "
        f"{1 + t['n_close']:.2f}, {1 - t['n_open']:.2f} |\n"
    )
    lines.append(
        f"K = {K_CHECK:g} sine {Q_RANGE[0]}–{Q_RANGE[1]} rad, MAE of the true motor angle:\n\n"
        "| frequency [Hz] | MAE without FF [rad] | MAE with FF [rad] | reduction | 001 |\n"
        "|---|---|---|---|---|\n"
        + "\n".join(
            f"| {m['frequency_hz']} | {m['mae_without_rad']:.4f} | {m['mae_with_rad']:.4f} | "
            f"{100 * m['reduction']:.0f} % | 35 % |"
            for m in s["sine_checks"]
        )
        + "\n\nThe simulated transmission follows the eq 9 structure exactly, so the fitted "
        "model removes almost all of the friction and elastic error; the real hand's friction "
        "does not, hence the paper's smaller 35 %.\n"
    )
    lines.append(claims_line(s["claims"]))
    p2 = out_dir / "README.md"
    p2.write_text("\n".join(lines))
    return [p1, p2]
