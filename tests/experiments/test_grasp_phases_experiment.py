"""``teleimpedance experiment grasp-phases --quick`` (004 §IV on three objects): the claims
of 004 that the simulated trial reproduces: less motor effort, fewer damaged objects."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.objects_kit import QUICK_OBJECTS

#: Six 15-20 s trials (one of the session's experiment jobs, tests/experiments/conftest.py):
#: 41 s on two workers alone on a quiet machine, more on one worker or a shared machine.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(1200)]


@pytest.fixture(scope="module")
def summary(jobs) -> dict:
    """What ``teleimpedance experiment grasp-phases --quick --json`` printed."""
    return jobs.result("grasp-phases", timeout=900.0)


def test_every_object_runs_with_both_controllers(summary: dict) -> None:
    trials = summary["trials"]
    assert {(t["object"], t["controller"]) for t in trials} == {
        (o, c) for o in QUICK_OBJECTS for c in ("grasp_phases", "max_force")
    }
    for t in trials:
        assert len(t["effort_pct"]) == 3 and all(0.0 <= e <= 100.0 for e in t["effort_pct"])
    gp = [t for t in trials if t["controller"] == "grasp_phases"]
    for t in gp:  # the phases run in order, synchronised, to the open hand
        phases = [p for _, p in t["phases"] if ":" not in p]
        assert phases[:2] == ["reach_close", "load"] and phases[-1] == "open", phases
    assert {Path(p).name for p in summary["outputs"]} == {"effort.png", "trace.png", "README.md"}
    assert summary["tick_us_median"] > 0.0


def test_grasp_phases_uses_less_motor_effort_than_the_max_force_baseline(summary: dict) -> None:
    """004 §IV-B a: the baseline always uses 100 %; the grasp-phases controller less, on
    every motor."""
    c, b = summary["controllers"]["grasp_phases"], summary["controllers"]["max_force"]
    assert b["effort_mean_pct"] > 99.0
    assert all(e < b["effort_mean_pct"] for e in c["effort_per_motor_pct"])
    assert summary["claims"]["effort_lower_than_baseline"] is True


def test_grasp_phases_damages_fewer_objects_than_the_baseline(summary: dict) -> None:
    """004 §IV-B c: the baseline damaged 9 of 31, the grasp-phases controller ~1. On the quick
    subset the baseline crushes the empty can and the paper cup when it closes (~63-64 N with
    the hand's force calibrated to [28]'s 31.8 N grasp force, vs their crush forces of 25 and
    10 N; docs/kit_hand.md, "The hand's force"). The grasp-phases controller crushes the can too
    (35 N) since the silicone skin's friction lets eq 3's target rise further while the hand
    slides up the can in the lift (docs/kit_hand.md, "The silicone skin's friction")."""
    c, b = summary["controllers"]["grasp_phases"], summary["controllers"]["max_force"]
    assert {"can_333_empty", "paper_cup"} <= set(b["damaged"])
    assert len(c["damaged"]) < len(b["damaged"])
    peak = {(t["object"], t["controller"]): t["peak_grip_n"] for t in summary["trials"]}
    for name in QUICK_OBJECTS:
        assert peak[(name, "grasp_phases")] < peak[(name, "max_force")], name
    assert summary["claims"]["fewer_damaged_than_baseline"] is True


def test_grasp_phases_holds_and_replaces_the_can_and_the_cola_bottle(summary: dict) -> None:
    """004 §IV-B b and the placing: with the thumb opposed to the fingers the grasp-phases
    controller lifts, carries through the 45° disturbance and replaces the 13 g empty can and
    the 1.13 kg cola bottle (the former swinging thumb dropped both; docs/kit_hand.md)."""
    c = summary["controllers"]["grasp_phases"]
    gp = {t["object"]: t for t in summary["trials"] if t["controller"] == "grasp_phases"}
    for name in ("can_333_empty", "bottle"):
        assert name not in c["dropped"], name
        assert gp[name]["replaced"] is True, name
    assert c["replaced"] >= 2
