"""Re-summarising a saved grasp-phases run under the current crush forces
(``server/experiments/grasp_phases_verdicts.py``): damaged = peak grip above the object's
crush force, the summary and claims rebuilt, the README table rewritten."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from server.experiments.grasp_phases import Trial
from server.experiments.grasp_phases_verdicts import load_trials, main, resummarise
from sim.objects import get_object

#: Saved verdicts made under other crush forces (a former damage model), one pair of trials
#: per object; the peaks sit 1 N either side of the crush force of today's model.
_OBJECTS = ("ice_cone", "can_333_empty", "cola_glass")


def _trial(obj: str, controller: str, peak: float, damaged: bool) -> dict:
    t = Trial(obj, controller, [20.0, 20.0, 30.0], False, damaged, True, False, peak,
              [(0.1, "reach_close"), (0.5, "load"), (9.0, "open")], 20.0, 40.0, 15.0, 30.0)  # fmt: skip
    return t.as_dict()


@pytest.fixture()
def saved(tmp_path: Path) -> Path:
    trials = []
    for o in _OBJECTS:
        crush = get_object(o).fragility
        gp_peak = 12.0 if crush == float("inf") else crush - 1.0
        mf_peak = 150.0 if crush == float("inf") else crush + 1.0
        # saved verdicts: the controller's said damaged, the baseline's not (all wrong now
        # except on the unbreakable glass)
        trials.append(_trial(o, "grasp_phases", gp_peak, True))
        trials.append(_trial(o, "max_force", mf_peak, False))
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"quick": False, "wall_s": 99.0, "workers": 2, "trials": trials}))
    return path


def test_damaged_is_the_peak_against_todays_crush_force(saved: Path) -> None:
    res, changed = resummarise(saved)
    by = {(t.object, t.controller): t for t in res.trials}
    for o in _OBJECTS:
        breakable = get_object(o).fragility != float("inf")
        assert by[(o, "grasp_phases")].damaged is False
        assert by[(o, "max_force")].damaged is breakable
    flipped = {(o, c) for o, c, _, _ in changed}
    assert ("cola_glass", "grasp_phases") in flipped  # saved True, now False
    assert ("ice_cone", "max_force") in flipped and ("ice_cone", "grasp_phases") in flipped
    per = res.summary["controllers"]
    assert per["grasp_phases"]["damaged"] == []
    assert per["max_force"]["damaged"] == ["ice_cone", "can_333_empty"]
    assert res.summary["claims"]["fewer_damaged_than_baseline"] is True
    assert res.summary["wall_s"] == 99.0


def test_a_journal_of_trial_lines_reads_the_same(saved: Path, tmp_path: Path) -> None:
    trials, _ = load_trials(saved)
    journal = tmp_path / "journal.jsonl"
    journal.write_text("\n".join(json.dumps(t) for t in trials) + "\n")
    a, _ = resummarise(saved)
    b, _ = resummarise(journal)
    assert a.summary["controllers"] == b.summary["controllers"]


def test_bad_trials_are_refused_naming_the_field(tmp_path: Path) -> None:
    bad = _trial("ice_cone", "grasp_phases", float("nan"), False)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps([bad]))
    with pytest.raises(ValueError, match="peak_grip_n"):
        resummarise(p)
    p.write_text(json.dumps([{**bad, "peak_grip_n": 3.0, "object": "teapot"}]))
    with pytest.raises(ValueError, match="trial object"):
        resummarise(p)
    p.write_text(json.dumps([{k: v for k, v in bad.items() if k != "phases"}]))
    with pytest.raises(ValueError, match="phases"):
        resummarise(p)
    p.write_text(json.dumps({"trials": []}))
    with pytest.raises(ValueError, match="no trials"):
        resummarise(p)


def test_the_readme_is_rewritten_from_the_recomputed_verdicts(saved: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main([str(saved), str(out)]) == 0
    text = (out / "README.md").read_text()
    assert "| damaged | 0 [] | 2 ['ice_cone', 'can_333_empty'] |" in text
    assert (out / "effort.png").is_file() and not (out / "trace.png").exists()
