"""The ``teleimpedance run | identify | experiment`` sub-commands (thin: argument parsing and
printing; the work is in the experiment modules).

Bad input exits with code 2 and a message naming the field and its allowed range.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from server.experiments import (
    discover_experiments,
    experiment_hands,
    experiment_names,
    experiment_options,
    run_experiment,
)
from server.experiments.grasp_and_lift import (
    EMG_SOURCES,
    GRASP_MODES,
    MAX_DURATION,
    RunConfig,
    RunConfigError,
    default_mode,
    run_grasp,
)
from server.experiments.progress import Progress
from sim.hands import DEFAULT_HAND, hand_names


def _json_default(x: Any) -> Any:
    """numpy scalars -> Python numbers/bools; anything else is an error (no silent str())."""
    if hasattr(x, "item") and callable(x.item):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _print(summary: dict[str, Any], compact: bool) -> None:
    text = json.dumps(
        summary, indent=None if compact else 2, allow_nan=False, default=_json_default
    )
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def parse_emg(text: str) -> tuple[float, float]:
    """``fds=X,edc=Y`` -> (X, Y); ValueError naming the field and the range [0, 1]."""
    vals: dict[str, float] = {}
    for part in text.split(","):
        key, sep, val = part.partition("=")
        key = key.strip()
        if not sep or key not in ("fds", "edc"):
            raise ValueError(f"--emg: expected fds=X,edc=Y with X, Y in [0, 1], got {text!r}")
        try:
            v = float(val)
        except ValueError:
            raise ValueError(f"--emg {key}: not a number: {val!r}; allowed [0, 1]") from None
        if not (math.isfinite(v) and 0.0 <= v <= 1.0):
            raise ValueError(f"--emg {key}: got {v}; allowed [0, 1]")
        vals[key] = v
    if set(vals) != {"fds", "edc"}:
        raise ValueError(f"--emg: both fds and edc are needed (fds=X,edc=Y), got {text!r}")
    return vals["fds"], vals["edc"]


def run_main(argv: list[str]) -> int:
    """``teleimpedance run``: one headless grasp-and-lift, JSON summary on stdout."""
    p = argparse.ArgumentParser(
        prog="teleimpedance run",
        description="Headless grasp-and-lift (approach -> grasp -> lift -> hold) on an "
        "unpaced session; prints a JSON summary.",
    )
    p.add_argument("--object", default="mug", help="library object (default mug)")
    p.add_argument("--hand", default=DEFAULT_HAND, help=f"one of {list(hand_names())}")
    p.add_argument(
        "--mode", default=None,
        help=f"controller mode (softhand: one of {list(GRASP_MODES)}; default: the hand's "
        "controller's default mode)",
    )  # fmt: skip
    p.add_argument("--emg", default="fds=0.6,edc=0.2", help="grasp activations fds=X,edc=Y")
    p.add_argument("--duration", type=float, default=8.0, help="simulated seconds (total)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--emg-source", default="envelope", help=f"one of {list(EMG_SOURCES)}")
    p.add_argument("--json", action="store_true", help="compact JSON, no progress bar")
    a = p.parse_args(argv)
    try:
        fds, edc = parse_emg(a.emg)
        if a.hand not in hand_names():
            raise RunConfigError("hand", a.hand, f"one of {list(hand_names())}")
        cfg = RunConfig(
            object=a.object,
            hand=a.hand,
            mode=a.mode if a.mode is not None else default_mode(a.hand),
            fds=fds,
            edc=edc,
            duration=a.duration,
            seed=a.seed,
            emg_source=a.emg_source,
        )
        cfg.validate()
    except RunConfigError as exc:
        field = exc.field.replace("emg.", "emg ").replace("_", "-")
        p.error(f"--{field}: got {exc.value!r}; allowed {exc.allowed}")
    except ValueError as exc:
        p.error(str(exc))
    bar = Progress(
        1, f"run {cfg.hand}/{cfg.object}/{cfg.mode}", enabled=not a.json and sys.stderr.isatty()
    )
    res = run_grasp(cfg, bar.sub, trace=False)
    bar.step("done")
    bar.close()
    _print(res.summary, a.json)
    return 0


def identify_main(argv: list[str]) -> int:
    """``teleimpedance identify``: sweeps + least squares of 001 eq 9 on the free hand."""
    from server.experiments.identification_sweeps import identify

    p = argparse.ArgumentParser(
        prog="teleimpedance identify",
        description="Identify the hand disturbance model (001 eq 9) on the simulated hand; "
        "prints fitted parameters and fit quality (JSON).",
    )
    p.add_argument("--save", metavar="PATH", help="write the fitted parameters (JSON) here")
    p.add_argument("--no-check", action="store_true", help="skip the K = 5 sine MAE check")
    p.add_argument("--json", action="store_true", help="compact JSON")
    a = p.parse_args(argv)
    if not a.json:
        sys.stderr.write("identify: sweeps open -> closed -> open at 0.8 and 1.6 rad/s ...\n")
    summary = identify(save_to=a.save, check=not a.no_check)
    if a.save:
        summary["saved_to"] = a.save
    _print(summary, a.json)
    return 0


def experiment_main(argv: list[str]) -> int:
    """``teleimpedance experiment NAME``: run, write figure + table, print the summary."""
    p = argparse.ArgumentParser(
        prog="teleimpedance experiment",
        description="Run a reproduction experiment; figure and table go to --out "
        "(default docs/experiments/NAME/).",
    )
    names = list(experiment_names())
    p.add_argument("name", nargs="?", help=f"one of {names}")
    p.add_argument("--list", action="store_true", help="list the experiments and exit")
    p.add_argument("--out", metavar="DIR", help="output folder")
    p.add_argument("--json", action="store_true", help="JSON summary on stdout")
    p.add_argument("--quick", action="store_true", help="shortened configuration (tests)")
    p.add_argument("--workers", type=int, default=2, help="parallel runs, 1-16 (default 2)")
    p.add_argument(
        "--hand", default=None,
        help=f"hand, one of {list(hand_names())} (each experiment lists the hands it supports; "
        "default: its first)",
    )  # fmt: skip
    a, _ = p.parse_known_args(argv)
    if a.list:
        _list_experiments()
        return 0
    if a.name is None:
        p.error(f"NAME: missing; allowed {names} (or --list)")
    if a.name not in names:
        p.error(f"NAME: unknown experiment {a.name!r}; allowed {names}")
    # the experiment's own options (its module's OPTIONS), then every argument is known
    opts = experiment_options(a.name)
    for opt, choices in opts.items():
        p.add_argument(f"--{opt}", default=choices[0], help=f"one of {list(choices)}")
    a = p.parse_args(argv)
    for opt, choices in opts.items():
        if getattr(a, opt) not in choices:
            p.error(f"--{opt}: got {getattr(a, opt)!r}; allowed {list(choices)}")
    supported = experiment_hands(a.name)
    if a.hand is None:
        a.hand = supported[0] if supported else DEFAULT_HAND
    if a.hand not in hand_names():
        p.error(f"--hand: got {a.hand!r}; allowed {list(hand_names())}")
    if a.hand not in supported:
        p.error(f"--hand: experiment {a.name} supports {list(supported)}, got {a.hand!r}")
    if not 1 <= a.workers <= 16:
        p.error(f"--workers: got {a.workers}; allowed [1, 16]")
    bar = Progress(1, a.name)
    options = {opt: getattr(a, opt) for opt in opts}
    summary = run_experiment(
        a.name, a.out, quick=a.quick, progress=bar, workers=a.workers, options=options
    )
    bar.close()
    if a.json:
        _print(summary, compact=False)
    else:
        outs = summary.get("outputs", [])
        sys.stdout.write(f"{a.name}: wrote {', '.join(outs)}\n")
        claims = summary.get("claims")
        if claims is not None:
            sys.stdout.write(f"claims: {json.dumps(claims)}\n")
    return 0


def _list_experiments() -> None:
    """One line per experiment: name, the hands it runs on, its description."""
    for name, info in discover_experiments().items():
        hands = ",".join(experiment_hands(name))
        sys.stdout.write(f"{name:22s} {hands:10s} {info.description}\n")


__all__ = ["MAX_DURATION", "experiment_main", "identify_main", "parse_emg", "run_main"]
