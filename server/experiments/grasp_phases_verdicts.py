"""Re-summarise a saved grasp-phases run under the current damage model, without re-running it
(``python -m server.experiments.grasp_phases_verdicts RUN.json [OUT_DIR]``).

A trial is *damaged* when the object monitor's low-passed total hand normal force exceeded
the object's crush force (``ObjectSpec.fragility``, ``sim.object_monitor``), i.e. when its
recorded ``peak_grip_n`` [N] is above it; nothing else of a trial depends on the crush force.
So a run's per-trial data (``Trial.as_dict``: the experiment's JSON summary's ``trials``, or a
journal of one trial dict per line) carry every verdict: this module recomputes ``damaged``
from ``peak_grip_n`` and the crush forces of ``sim/objects_kit.py`` as they are now, rebuilds
the summary and its claims, and writes the README table and ``effort.png`` as the experiment
does (``grasp_phases.write_outputs``; a trial's trace is not saved, so ``trace.png`` is left
as it is). It prints which verdicts changed.

This re-summarises a change of crush forces only. A change of the hand's physics or of the
controller (docs/kit_hand.md, "The hand's force") changes the trials themselves: those need
a new run.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from server.experiments.grasp_phases import CONTROLLERS, GraspPhasesResult, Trial, _summary
from sim.objects import get_object
from sim.objects_kit import KIT_OBJECTS

#: The Trial fields a saved trial must carry, with their JSON names.
_FIELDS = {
    "object": "object",
    "controller": "controller",
    "effort": "effort_pct",
    "dropped": "dropped",
    "damaged": "damaged",
    "replaced": "replaced",
    "missed_place": "missed_place",
    "peak_grip_n": "peak_grip_n",
    "phases": "phases",
    "tick_us_median": "tick_us_median",
    "tick_us_p99": "tick_us_p99",
    "sim_s": "sim_s",
    "wall_s": "wall_s",
}


def load_trials(path: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The trial dicts of the run saved at `path` and its summary (``{}`` for a journal):
    a JSON summary with ``trials``, a JSON list of trial dicts, or one trial dict per line."""
    text = path.read_text(encoding="utf-8")
    try:
        data: Any = json.loads(text)
    except json.JSONDecodeError:
        data = [json.loads(line) for line in text.splitlines() if line.strip()]
    if isinstance(data, dict):
        trials, summary = data.get("trials"), data
    else:
        trials, summary = data, {}
    if not isinstance(trials, list) or not trials:
        raise ValueError(f"{path}: no trials (a summary with 'trials', or trial dicts)")
    return trials, summary


def trial_from_dict(d: dict[str, Any]) -> Trial:
    """A :class:`Trial` from its ``as_dict`` form; ValueError names a missing or bad field."""
    missing = [k for k in _FIELDS.values() if k not in d]
    if missing:
        raise ValueError(f"trial {d.get('object')!r}: missing {missing}")
    if d["object"] not in KIT_OBJECTS:
        raise ValueError(f"trial object: {d['object']!r}; choose from {list(KIT_OBJECTS)}")
    if d["controller"] not in CONTROLLERS:
        raise ValueError(f"trial controller: {d['controller']!r}; choose from {CONTROLLERS}")
    peak = float(d["peak_grip_n"])
    if not (math.isfinite(peak) and peak >= 0.0):
        raise ValueError(f"trial {d['object']}: peak_grip_n must be finite and >= 0, got {peak}")
    kw = {f: d[k] for f, k in _FIELDS.items()}
    kw["effort"] = [float(v) for v in d["effort_pct"]]
    kw["phases"] = [(float(t), str(p)) for t, p in d["phases"]]
    return Trial(**kw)


def damaged_now(trial: Trial) -> bool:
    """The damage verdict of `trial` under the current crush force of its object."""
    return trial.peak_grip_n > get_object(trial.object).fragility


def resummarise(path: Path) -> tuple[GraspPhasesResult, list[tuple[str, str, bool, bool]]]:
    """The run saved at `path` with every ``damaged`` recomputed; and the verdicts that
    changed, as (object, controller, before, now)."""
    dicts, old = load_trials(path)
    trials = [trial_from_dict(d) for d in dicts]
    changed = []
    for t in trials:
        now = damaged_now(t)
        if now != t.damaged:
            changed.append((t.object, t.controller, t.damaged, now))
        t.damaged = now
    quick = bool(old.get("quick", False))
    summary = _summary(trials, quick, float(old.get("wall_s", 0.0)), int(old.get("workers", 2)))
    return GraspPhasesResult(summary, trials), changed


def main(argv: list[str]) -> int:
    if not argv or len(argv) > 2:
        print(__doc__.splitlines()[1], file=sys.stderr)
        return 2
    res, changed = resummarise(Path(argv[0]))
    for obj, ctrl, before, now in changed:
        print(f"{obj} / {ctrl}: damaged {before} -> {now}")
    for c, s in res.summary["controllers"].items():
        print(f"{c}: damaged {len(s['damaged'])} {s['damaged']}")
    if len(argv) == 2:
        from server.experiments.grasp_phases import write_outputs

        for p in write_outputs(res, Path(argv[1])):
            print("wrote", p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
