"""Grasp-and-lift of the mug with the mechanotactile cuff on (001 §5.1, issue 4).

The teleimpedance grasp of the mug (posture and co-contraction of ``teleimpedance_grasp``)
on a session with haptics mode ``mech``: the cuff presses with
``F_des = clip(a_cuff tau_int_hat, 0, 14 N)`` (001 eq 12) through its motor, belt and tissue
model. Documented dynamics (docs/haptics.md): critically damped, wn = 45 rad/s, so a
10-90 % rise of 74 ms, a low-frequency delay of 2 zeta / wn = 44 ms and a steady force of
0.952 F_des. Checked: the force stays within 0-14 N; its delay behind F_des lies within
0.02-0.12 s; in the hold its
ratio to F_des is 0.952 within 5 %. The delay is the time shift that best aligns the force
with 0.952 F_des over the grasp (least squares).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.haptics.cuff import CuffParams
from server.experiments import claims_line
from server.experiments.grasp_and_lift import RunConfig, RunResult, run_grasp
from server.experiments.progress import Progress
from server.experiments.teleimpedance_grasp import FULL_TIMING, GRASPS, QUICK_TIMING
from server.experiments.teleimpedance_grasp import emg_for_posture as _emg

NAME = "cuff-grasp"
DESCRIPTION = "mug grasp-and-lift with the cuff: force follows tau_int_hat, 0-14 N"
LAG_RANGE = (0.02, 0.12)


@dataclass
class CuffResult:
    summary: dict[str, Any]
    run: RunResult


def lag(x: np.ndarray, y: np.ndarray, dt: float, gain: float = 1.0, max_lag: float = 0.3) -> float:
    """Delay of `y` behind `gain * x` [s]: the shift minimising their RMS difference, refined
    by a parabola through the minimum (resolution below `dt`)."""
    n = int(max_lag / dt)
    e = np.array([float(np.mean((y[k:] - gain * x[: len(x) - k]) ** 2)) for k in range(n + 1)])
    k = int(np.argmin(e))
    if 0 < k < n:
        den = e[k - 1] - 2 * e[k] + e[k + 1]
        off = 0.5 * (e[k - 1] - e[k + 1]) / den if den != 0 else 0.0
        return (k + off) * dt
    return k * dt


def run(quick: bool = False, progress: Progress | None = None, workers: int = 1) -> CuffResult:
    g = next(x for x in GRASPS if x.object == "mug")
    fds, edc = _emg(g.posture, g.cocontraction)
    timing = QUICK_TIMING if quick else FULL_TIMING
    cfg = RunConfig("mug", "teleimpedance", fds, edc, haptics="mech", **timing)  # type: ignore[arg-type]
    if progress is not None:
        progress.total = 1
    r = run_grasp(cfg, progress.sub if progress is not None else None)
    if progress is not None:
        progress.step("mug / teleimpedance / cuff")
    p = CuffParams()
    a = r.trace
    t, tau, force = a["t"], a["tau_int"], a["cuff_force"]
    f_des = np.clip(p.a_cuff * tau, 0.0, p.f_max)
    grasp = t >= cfg.t_grasp
    hold = t >= cfg.t_hold + 0.3
    dt = float(np.median(np.diff(t)))
    d = lag(f_des[grasp], force[grasp], dt, p.steady_state_ratio)
    ratio = float(np.mean(force[hold]) / max(np.mean(f_des[hold]), 1e-9)) if hold.any() else None
    wn = p.natural_frequency
    expect = p.steady_state_ratio
    summary = {
        "experiment": NAME,
        "quick": quick,
        "run": r.summary,
        "a_cuff_n_per_nm": p.a_cuff,
        "force_min_n": round(float(np.min(force)), 4),
        "force_max_n": round(float(np.max(force)), 4),
        "force_hold_mean_n": round(float(np.mean(force[hold])), 4) if hold.any() else None,
        "lag_s": round(d, 4),
        "documented": {
            "rise_10_90_s": round(3.358 / wn, 4),
            "delay_2zeta_over_wn_s": round(2 * p.zeta / wn, 4),
            "steady_ratio": round(expect, 4),
        },
        "hold_ratio": None if ratio is None else round(ratio, 4),
        "claims": {
            "within_0_14_n": bool(np.min(force) >= 0.0 and np.max(force) <= p.f_max),
            "lag_in_range": bool(LAG_RANGE[0] <= d <= LAG_RANGE[1]),
            "hold_ratio_matches": bool(
                ratio is not None and math.isclose(ratio, expect, rel_tol=0.05)
            ),
            "mug_held": bool(r.summary["object_status"]["held_at_end"]),
        },
    }
    return CuffResult(summary, r)


def write_outputs(res: CuffResult, out_dir: Path) -> list[Path]:
    """``cuff_grasp.png`` and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    a = res.run.trace
    p = CuffParams()
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(a["t"], a["tau_int"], label="τ̂_int")
    ax[0].plot(a["t"], a["tau_int_true"], ls="--", label="τ_int true")
    ax[0].set_ylabel("interaction torque [Nm]")
    ax[1].plot(
        a["t"],
        np.clip(p.a_cuff * a["tau_int"], 0, p.f_max),
        "k--",
        lw=0.8,
        label="F_des = a_cuff τ̂ (eq 12)",
    )
    ax[1].plot(a["t"], a["cuff_force"], label="cuff belt force")
    ax[1].axhline(p.f_max, color="r", lw=0.6)
    ax[1].set_ylabel("force [N]")
    ax[2].plot(a["t"], a["height"], color="tab:green")
    ax[2].set_ylabel("mug height [m]")
    ax[2].set_xlabel("time [s]")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend(fontsize=8) if x is not ax[2] else None
    s = res.summary
    fig.suptitle(f"Mug grasp-and-lift with the cuff (lag {1000 * s['lag_s']:.0f} ms)")
    fig.tight_layout()
    p1 = out_dir / "cuff_grasp.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)
    d = s["documented"]
    text = (
        f"# {NAME}: the cuff during a teleimpedance grasp-and-lift of the mug\n\n"
        "Generated by `teleimpedance experiment cuff-grasp` (`server/experiments/cuff_grasp.py`);"
        " figure `cuff_grasp.png`.\n\n"
        "| quantity | measured | documented (docs/haptics.md) |\n|---|---|---|\n"
        f"| cuff force range [N] | {s['force_min_n']:.2f} – {s['force_max_n']:.2f} | 0 – 14 |\n"
        f"| delay behind F_des [s] | {s['lag_s']:.3f} | {d['delay_2zeta_over_wn_s']:.3f} "
        f"(2ζ/ωn; 10–90 % rise {d['rise_10_90_s']:.3f}) |\n"
        f"| hold force / F_des | {s['hold_ratio']} | {d['steady_ratio']} |\n"
        f"| hold force mean [N] | {s['force_hold_mean_n']} | - |\n"
        f"| mug held at the end | {s['claims']['mug_held']} | - |\n\n" + claims_line(s["claims"])
    )
    p2 = out_dir / "README.md"
    p2.write_text(text)
    return [p1, p2]
