"""Where the slippage index comes from on the three Fig. 10 surfaces (docs/slip_reflex.md
"Where S_w comes from on the three surfaces").

``python -m server.experiments.slip_reflexes_sources [mode ...] [--surface tape ...]
[--gains k=v,...] [--workers 2]`` runs the quick Fig. 10 trials (pinch, its gain set, I_FF
``I_FF_SURFACES``, the push, no place; :func:`server.experiments.slip_trial.run_trial`) with a
1 ms hook that keeps, per sensed tip, the contact quantities the reflex reads (F_n, |F_t|,
tau) and its S_i, and the reflex's S_w, Δq_d and K, and prints :func:`decompose`: per phase
(``grasp`` on the table, ``lift`` the lift-off, ``hold``, ``push`` = push and after-push) and
per sensed tip the terms of 000 eq 2 (the slippage index with the controller's friction and
margin m)::

    S_i = (1 + m) (|F_t| / mu_T + |tau| / mu_R) - F_n          [N]

their means over the phase and over the ticks that tip is the worst case with S_w > 0, the
time share of S_w > 0 and the integral of S_w, which tip and which term carry that integral,
and the time share of Δq_d at its cap ``dq_max`` and of K at ``k_max``; the mean ΔK per phase
and the phase's share of the experiment's ``delta_k_mean`` window (lift to the end).

``--variant --gains k=v,...`` instead runs the quick run's Fig. 8-10 trials
(:data:`VARIANT_KEYS` of ``slip_reflexes.trial_plan(True)``) with the gains on top of each
trial's and prints their summaries, the Fig. 8-10 numbers and :func:`variant_claims` (the
experiment's Fig. 8-10 claims, same tests): one principled change tried on every surface and
on Figs. 8 and 9 alike.

Units: forces and indices [N]; torques [Nm]; mu_T [-], mu_R [m]; integrals [N s]; angles
[rad]; K paper Nm/rad; shares [-].
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from controllers.slip_reflex import SlipReflexController
from controllers.slip_reflex_params import SlipReflexParams
from server.experiments.slip_reflexes import (
    I_FF_SURFACES,
    PUSH,
    QUICK,
    SURFACES,
    pick_claims,
    trial_plan,
)
from server.experiments.slip_trial import TickHook, TrialConfig, TrialResult, run_trial, summarise
from sim.control_loop import StepResult
from sim.plant import Plant

#: Phases of a probed trial, in order (``run_trial``'s).
PHASES = ("approach", "grasp", "lift", "hold", "push", "after_push", "place")
#: Windows of :func:`decompose`: name -> phases (``push`` = push and after-push).
WINDOWS: dict[str, tuple[str, ...]] = {
    "grasp": ("grasp",),
    "lift": ("lift",),
    "hold": ("hold",),
    "push": ("push", "after_push"),
}
#: Phases of the experiment's ``delta_k_mean`` (``slip_trial.summarise``'s ``held``).
HELD = ("lift", "hold", "push", "after_push")
#: Sensed tips (000's ThimbleSenses), in the order of eq 2.
SENSED = ("thumb", "middle")
#: Per-tick signals of :func:`record` (each (n,)): t [s]; phase (index into :data:`PHASES`);
#: s_w [N]; delta_q [rad]; stiffness [paper Nm/rad]; armed [0/1]; per sensed tip f:
#: fn_f, ft_f [N], tau_f [Nm], s_f [N] (the controller's S_i).
SIGNALS = ("t phase s_w delta_q stiffness armed".split()) + [
    f"{q}_{f}" for f in SENSED for q in ("fn", "ft", "tau", "s")
]


class IndexSettings(NamedTuple):
    """What the controller's index and bounds were (read from its params).

    Attributes:
        mu_t: Translational friction [-].
        mu_r: Rotational friction [m].
        margin: Safety margin m [-].
        contact_force: Normal force below which a tip is out of contact [N].
        dq_max: Cap of Δq_d [rad].
        k_max: Upper bound of K [paper Nm/rad].
        k0: K_0 [paper Nm/rad].
    """

    mu_t: float
    mu_r: float
    margin: float
    contact_force: float
    dq_max: float
    k_max: float
    k0: float

    @classmethod
    def of(cls, params: SlipReflexParams) -> IndexSettings:
        s = params.slippage
        return cls(
            s.mu_t,
            s.mu_r,
            s.safety_margin,
            s.contact_force,
            params.dq_max,
            params.k_max,
            params.k_impedance,
        )


def record(cfg: TrialConfig) -> tuple[dict[str, np.ndarray], IndexSettings]:
    """1 ms recording of `cfg` from the grasp on (:data:`SIGNALS`) and the controller's index
    settings."""
    rec, settings, _ = record_run(cfg)
    return rec, settings


def record_run(
    cfg: TrialConfig, also: TickHook | None = None
) -> tuple[dict[str, np.ndarray], IndexSettings, TrialResult]:
    """:func:`record` and the trial's result; `also` sees every tick from the grasp on too
    (e.g. ``slip_reflexes_pose_sweep``'s hold forces)."""
    rows: list[list[float]] = []
    seen: list[IndexSettings] = []

    def hook(phase: str, plant: Plant, ctl: SlipReflexController, step: StepResult) -> None:
        if phase == "approach":
            return
        if also is not None:
            also(phase, plant, ctl, step)
        if not seen:
            seen.append(IndexSettings.of(ctl.params))
        tel = ctl.telemetry()
        c = step.frame.tip_contact
        row = [
            plant.time,
            float(PHASES.index(phase)),
            ctl.s_w,
            float(tel["delta_q"]),  # type: ignore[arg-type]
            ctl.stiffness,
            float(ctl.armed),
        ]
        for f in SENSED:
            tc = c.get(f)
            row += [tc.fn, tc.ft, abs(tc.tau)] if tc is not None else [0.0, 0.0, 0.0]
            row.append(ctl.slip.indices.get(f, 0.0))
        rows.append(row)

    res = run_trial(cfg, hook)
    arr = np.array(rows)
    return {k: arr[:, i] for i, k in enumerate(SIGNALS)}, seen[0], res


def _r(x: Any, nd: int = 3) -> float:
    return round(float(x), nd)


def _mean(x: np.ndarray) -> float | None:
    return _r(np.mean(x)) if x.size else None


def decompose(
    rec: Mapping[str, np.ndarray], ix: IndexSettings, kind: str = "impedance"
) -> dict[str, Any]:
    """Per window of :data:`WINDOWS` (and ``held``: lift to the end) the sources of S_w in
    `rec` (:data:`SIGNALS`, uniformly sampled) with the index settings `ix` (module
    docstring). Per tip f: ``lt`` = |F_t|/mu_T, ``lr`` = |tau|/mu_R, ``fn`` = F_n [N] (means
    over the window's ticks in contact), ``use`` = mean (lt + lr) / F_n [-] (the share of
    eq 1's friction limit in use: S_i > 0 above 1 / (1 + m), a tip sliding on a Coulomb contact
    sits at 1), ``s`` = mean S_i [N], and over the ticks where f is
    the worst tip with S_w > 0 (``worst_share``: their share of the window): ``lt_w``,
    ``lr_w``, ``fn_w`` [N] and ``s_w_int`` [N s] (its part of the integral of S_w). Per
    window: ``s_pos_share`` (S_w > 0) [-], ``s_w_int`` [N s], ``s_w_mean`` [N],
    ``torsion_share`` (of the (1 + m)(lt + lr) load over the worst ticks, the part of lr) [-],
    ``dq_cap_share``, ``k_max_share`` [-] (Δq_d at ``dq_max``, K at ``k_max``; `kind`
    ``impedance`` only for K), ``dk_mean`` (K - K_0) [paper Nm/rad], ``dq_mean`` [rad],
    ``dk_part`` (the window's share of the sum of ΔK over ``held``) [-] and ``seconds``."""
    t = np.asarray(rec["t"])
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    phase = np.asarray(rec["phase"])
    s_w = np.asarray(rec["s_w"])
    one_plus_m = 1.0 + ix.margin
    lt = {f: np.asarray(rec[f"ft_{f}"]) / ix.mu_t for f in SENSED}
    lr = {f: np.abs(np.asarray(rec[f"tau_{f}"])) / ix.mu_r for f in SENSED}
    fn = {f: np.asarray(rec[f"fn_{f}"]) for f in SENSED}
    s_i = np.stack([np.asarray(rec[f"s_{f}"]) for f in SENSED])
    worst = np.argmax(s_i, axis=0)
    pos = s_w > 0.0
    stiff = np.asarray(rec["stiffness"])
    dk = np.where(stiff > 0.0, stiff - ix.k0, 0.0) if kind == "impedance" else np.zeros_like(t)
    dq = np.asarray(rec["delta_q"])
    held = np.isin(phase, [PHASES.index(p) for p in HELD])
    dk_held = float(np.sum(dk[held]))
    out: dict[str, Any] = {}
    for name, phases in {**WINDOWS, "held": HELD}.items():
        w = np.isin(phase, [PHASES.index(p) for p in phases])
        n = int(w.sum())
        if not n:
            continue
        row: dict[str, Any] = {"seconds": _r(n * dt)}
        load_t = load_r = 0.0
        for i, f in enumerate(SENSED):
            touch = w & (fn[f] >= ix.contact_force)
            on = w & pos & (worst == i)
            load_t += float(np.sum(one_plus_m * lt[f][on]))
            load_r += float(np.sum(one_plus_m * lr[f][on]))
            row[f] = {
                "contact_share": _r(touch.sum() / n),
                "lt": _mean(lt[f][touch]),
                "lr": _mean(lr[f][touch]),
                "fn": _mean(fn[f][touch]),
                "use": _mean((lt[f][touch] + lr[f][touch]) / fn[f][touch]),
                "s": _mean(s_i[i][touch]),
                "worst_share": _r(on.sum() / n),
                "lt_w": _mean(lt[f][on]),
                "lr_w": _mean(lr[f][on]),
                "fn_w": _mean(fn[f][on]),
                "s_w_int": _r(float(np.sum(s_w[on])) * dt),
            }
        load = load_t + load_r
        row.update(
            s_pos_share=_r(np.mean(pos[w])),
            s_w_int=_r(float(np.sum(s_w[w])) * dt),
            s_w_mean=_r(np.mean(s_w[w])),
            torsion_share=_r(load_r / load) if load > 0.0 else None,
            dq_cap_share=_r(np.mean(dq[w] >= ix.dq_max - 1e-9)),
            k_max_share=_r(np.mean(stiff[w] >= ix.k_max - 1e-9)) if kind == "impedance" else 0.0,
            dk_mean=_r(np.mean(dk[w])),
            dq_mean=_r(np.mean(dq[w]), 4),
            dk_part=_r(float(np.sum(dk[w])) / dk_held)
            if dk_held > 0.0 and name != "grasp"
            else None,
        )
        out[name] = row
    return out


def surface_config(surface: str, mode: str, gains: Mapping[str, Any]) -> TrialConfig:
    """The quick Fig. 10 trial of `surface` (:data:`SURFACES`) in `mode` with extra `gains`."""
    cfg = TrialConfig(
        object_name=SURFACES[surface],
        mode=mode,
        i_ff=I_FF_SURFACES,
        gains=dict(gains),
        push_force=PUSH[0],
        push_time=PUSH[1],
    )
    return dataclasses.replace(cfg, **QUICK)


def parse_gains(text: str) -> dict[str, Any]:
    """``k=v,...`` as flat overrides: ``true`` / ``false`` as booleans (``auto_arm``), numbers
    as floats, the rest as strings (``limit_surface=elliptic``)."""
    out: dict[str, Any] = {}
    for kv in filter(None, text.split(",")):
        k, v = kv.split("=")
        if v.lower() in ("true", "false"):
            out[k] = v.lower() == "true"
            continue
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v
    return out


def _probe(job: tuple[str, str, dict[str, Any]]) -> tuple[str, dict[str, Any]]:
    surface, mode, gains = job
    rec, ix = record(surface_config(surface, mode, gains))
    return f"{surface}/{mode}", decompose(rec, ix, mode)


#: Keys of ``slip_reflexes.trial_plan(True)`` a variant runs (Figs. 8-10; the Fig. 7 trials
#: run Current with their own gains).
VARIANT_KEYS = (
    "fig8/baseline",
    "fig8/current",
    "fig8/pose",
    "fig8/impedance",
    "surface/wood/baseline",
    "surface/wood/impedance",
    "surface/sandpaper/baseline",
    "surface/sandpaper/impedance",
    "ifloor/sandpaper",
    "fig9/baseline",
    "fig9/impedance",
)


def variant_plan(gains: Mapping[str, Any]) -> dict[str, TrialConfig]:
    """The quick run's Fig. 8-10 trials (:data:`VARIANT_KEYS`) with `gains` on top of each
    trial's own (the baselines run no reflex: their summaries do not depend on `gains`)."""
    plan = trial_plan(True)
    return {
        k: dataclasses.replace(plan[k], gains={**dict(plan[k].gains), **dict(gains)})
        for k in VARIANT_KEYS
    }


def variant_claims(trials: Mapping[str, Mapping[str, Any]]) -> dict[str, bool]:
    """The Fig. 8-10 claims of ``slip_reflexes.run`` (its :func:`pick_claims`: same tests and
    bounds) from the summaries (``slip_trial.summarise``) of :func:`variant_plan`'s trials."""
    return pick_claims(trials)


def _summary(cfg: TrialConfig) -> dict[str, Any]:
    return summarise(run_trial(cfg))


def run_variant(gains: Mapping[str, Any], workers: int = 2) -> dict[str, Any]:
    """:func:`variant_plan` with `gains` on `workers` processes: the trials' summaries, the
    Fig. 10 numbers (mean ΔK, mean Δq_d, hold grip, tip margin per surface; Fig. 8 Pose and
    Impedance in the palm and their grip) and :func:`variant_claims`."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    plan = variant_plan(gains)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max(1, workers), mp_context=ctx) as ex:
        trials = dict(zip(plan, ex.map(_summary, plan.values()), strict=True))
    claims = variant_claims(trials)

    def surf(s: str) -> Mapping[str, Any]:
        return trials["fig8/impedance" if s == "tape" else f"surface/{s}/impedance"]

    fig10 = {
        key: [surf(s)[key] for s in SURFACES]
        for key in (
            "held_in_air",
            "delta_k_mean",
            "delta_q_mean_rad",
            "grip_mean_hold_n",
            "safety_margin",
        )
    }
    fig8 = {
        m: {
            k: trials[f"fig8/{m}"][k]
            for k in (
                "held_in_air",
                "rel_disp_lift_hold_max_m",
                "slip_events_lift_hold",
                "rel_disp_max_m",
                "grip_peak_n",
                "grip_mean_n",
                "current_cmd_peak_a",
            )
        }
        for m in ("current", "pose", "impedance")
    }
    fig9 = {k: trials["fig9/impedance"][k] for k in ("held_in_air", "delta_k_mean")}
    return {
        "gains": dict(gains),
        "n_claims": sum(claims.values()),
        "claims": claims,
        "fig8": fig8,
        "fig9": fig9,
        "fig10": fig10,
        "trials": trials,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modes", nargs="*", default=["baseline", "impedance"])
    ap.add_argument("--surface", action="append", choices=list(SURFACES))
    ap.add_argument("--gains", default="", help="flat overrides, e.g. safety_margin=0.1")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--variant",
        action="store_true",
        help="run the quick Fig. 8-10 trials with --gains; print their claims and summaries",
    )
    a = ap.parse_args(argv)
    gains = parse_gains(a.gains)
    if a.variant:
        print(json.dumps(run_variant(gains, a.workers)))
        return 0
    jobs = [(s, m, gains) for s in a.surface or list(SURFACES) for m in a.modes]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max(1, min(a.workers, len(jobs))), mp_context=ctx) as ex:
        for key, res in ex.map(_probe, jobs):
            print(json.dumps({key: res}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
