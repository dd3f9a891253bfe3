"""003 §IV-B, §IV-C and §V on 003's hand (``teleimpedance experiment sensorimotor-grasping``):
the verdicts on known traces, and the claims of the ``--quick`` run (shared through
``conftest.py``'s quick-run pool) checked against the trials it printed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from server.experiments import experiment_hands
from server.experiments.sensorimotor_grasping import FOLLOW_CORR, PAPER, RATIO_TOL
from server.experiments.sensorimotor_grasping_verdicts import (
    DENT_SHARE,
    HELD_HEIGHT,
    REPLACED_XY,
    crushed,
    deformed,
    follows_shear,
    pick_verdict,
    replaced,
    success_rate,
)

HERE = np.zeros(3)
#: A lift to 15 cm held through the hold (m).
LIFTED = np.concatenate([np.linspace(0.0, 0.15, 20), np.full(20, 0.15)])


def _verdict(**kw: Any) -> Any:
    args: dict[str, Any] = {
        "heights": LIFTED,
        "peak_grip": 5.0,
        "fragility": 10.0,
        "dent": 0.001,
        "width": 0.072,
        "start": HERE,
        "end": HERE + [0.005, 0.0, 0.002],
        "tilt_deg": 3.0,
        "standing": True,
    }
    args.update(kw)
    return pick_verdict(**args)


def test_a_clean_pick_lift_replace_is_a_success() -> None:
    v = _verdict()
    assert v.success and v.reason == "ok" and v.lifted and v.replaced and not v.dropped


@pytest.mark.parametrize(
    ("kw", "reason"),
    [
        ({"heights": np.full(10, 0.002)}, "not lifted"),  # never left the table
        ({"heights": np.concatenate([LIFTED, np.full(5, 0.0)])}, "dropped"),
        ({"peak_grip": 10.5}, "crushed"),  # over the cup's 10 N
        ({"dent": DENT_SHARE * 0.072 + 1e-4}, "deformed"),
        ({"end": HERE + [REPLACED_XY + 0.001, 0.0, 0.0]}, "not replaced"),
        ({"tilt_deg": 25.0}, "not replaced"),  # the cup fell over
    ],
)
def test_each_failure_is_named(kw: dict[str, Any], reason: str) -> None:
    v = _verdict(**kw)
    assert not v.success and v.reason == reason


def test_a_lying_object_is_not_judged_by_its_tilt() -> None:
    assert _verdict(tilt_deg=90.0, standing=False).success


def test_the_thresholds_on_their_edges() -> None:
    assert not crushed(10.0, 10.0) and crushed(10.01, 10.0) and not crushed(1e6, math.inf)
    assert not deformed(DENT_SHARE * 0.044, 0.044) and deformed(DENT_SHARE * 0.044 + 1e-6, 0.044)
    assert replaced(HERE, HERE + [REPLACED_XY - 0.001, 0.0, 0.0], 0.0, True)
    assert not replaced(HERE, HERE + [0.0, 0.0, 0.011], 0.0, True)  # not down on the table
    held = np.array([0.0, 0.1, HELD_HEIGHT])  # at the edge at the end: dropped
    assert _verdict(heights=held).reason == "dropped"


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: crushed(math.nan, 10.0), "peak_grip"),
        (lambda: crushed(1.0, 0.0), "fragility"),
        (lambda: deformed(-1e-3, 0.07), "dent"),
        (lambda: deformed(1e-3, 0.0), "width"),
        (lambda: replaced(np.zeros(2), HERE, 0.0, True), "start, end"),
        (lambda: _verdict(heights=np.array([])), "heights"),
        (lambda: follows_shear(np.ones(3), np.ones(4), 0.32), "normal, shear"),
    ],
)
def test_bad_input_names_the_field(call: Any, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        call()


def test_follows_shear_on_a_grip_that_tracks_the_ratio_and_one_that_does_not() -> None:
    shear = np.linspace(0.08, 0.7, 50)  # 003 Fig. 6: 80 -> 700 mN
    corr, d = follows_shear(shear / 0.32, shear, 0.32)
    assert corr == pytest.approx(1.0) and d == pytest.approx(0.0, abs=1e-12)
    corr, d = follows_shear(np.full(50, 3.0) + 1e-3 * np.sin(np.arange(50)), shear, 0.32)
    assert abs(corr) < 0.5 and d < -0.1  # a fixed 3 N grip: the ratio runs under the target
    assert all(math.isnan(v) for v in follows_shear(np.zeros(5), np.zeros(5), 0.32))


def test_success_rate() -> None:
    assert success_rate([True, False, True, True]) == 75.0 and success_rate([]) == 0.0


def test_it_runs_on_003s_hand() -> None:
    assert experiment_hands("sensorimotor-grasping") == ("hit_dexterous",)


# ---------------------------------------------------------------- the quick run's claims


@pytest.fixture(scope="module")
def quick(jobs: Any) -> dict[str, Any]:
    return jobs.result("sensorimotor-grasping")


def test_the_quick_run_has_every_part(quick: dict[str, Any]) -> None:
    assert quick["quick"] is True and quick["experiment"] == "sensorimotor-grasping"
    assert set(quick["fig6_fig7"]) == {"pour/sensorimotor", "weights/sensorimotor"}
    objs = quick["objects"]
    trials = quick["trials"]
    assert len(trials) == 2 * len(objs) * quick["trials_per_object"]
    assert quick["paper"]["overall"] == list(PAPER["overall"])


def test_the_success_rates_are_the_trials_verdicts(quick: dict[str, Any]) -> None:
    for mode, rates in quick["success_pct"].items():
        ts = [t for t in quick["trials"] if t["mode"] == mode]
        assert rates["overall"] == pytest.approx(success_rate([t["success"] for t in ts]), abs=0.1)
        for t in ts:
            assert t["success"] == (t["reason"] == "ok")
            assert t["crushed"] == (t["peak_grip_n"] > _fragility(t["object"]) + 0.01) or (
                abs(t["peak_grip_n"] - _fragility(t["object"])) <= 0.01
            )


def _fragility(obj: str) -> float:
    from sim.objects import get_object

    return float(get_object(obj).fragility)


def test_the_claims_follow_from_the_numbers(quick: dict[str, Any]) -> None:
    """Each claim recomputed from the summary's numbers (the experiment's own verdicts)."""
    c = quick["claims"]
    pour = quick["fig6_fig7"]["pour/sensorimotor"]
    w = quick["fig6_fig7"]["weights/sensorimotor"]
    follows = (
        pour["corr_normal_shear"] is not None
        and pour["corr_normal_shear"] >= FOLLOW_CORR
        and abs(pour["ratio_minus_target"]) <= RATIO_TOL
    )
    assert c["fig6_grip_follows_shear"] == follows
    assert c["fig6_cup_kept_not_crushed"] == (pour["held"] and not pour["crushed"])
    assert c["fig7_slip_lowers_zeta"] == (w["slips_during_load"] > 0 and w["zeta_min"] <= 0.7)
    m1, m3 = quick["success_pct"]["open_loop"], quick["success_pct"]["sensorimotor"]
    assert c["m3_at_least_m1_on_every_object"] == all(m3[o] >= m1[o] for o in quick["objects"])
    assert c["m3_higher_overall"] == (m3["overall"] > m1["overall"])


def test_the_measured_reasons_of_what_does_not_reproduce(quick: dict[str, Any]) -> None:
    """003's paper cup does not reproduce on this hand, and the run says why: even from 003's
    hand's own side pose (the tips, not the palm, on the cup) and with the tips held near
    their contact at the soft class's 1 N, the tripod presses the 4.8 g cup past its 10 N
    crush force while it still stands on the table: the thumb's proximal phalanx, which
    carries no tactile unit, pushed by the thumb A/A (position only, at its stall), takes the
    rest (docs/experiments/sensorimotor-grasping/README.md). The quick run checks it on the
    Fig. 6-7 trials' close under M3; their claims are False for that reason."""
    for key, f in quick["fig6_fig7"].items():
        assert f["peak_before_load_n"] > _fragility("paper_cup"), (key, f)
        if not f["lifted_at_load"]:
            assert not quick["claims"]["fig6_grip_follows_shear"]
            assert not quick["claims"]["fig7_slip_lowers_zeta"]


def test_the_foam_ball_is_lifted_under_both_modes(quick: dict[str, Any]) -> None:
    """What the hand can grasp: the power wrap lifts the soft ball (docs/hit_hand.md)."""
    ball = [t for t in quick["trials"] if t["object"] == "soft_ball"]
    assert {t["mode"] for t in ball} == {"open_loop", "sensorimotor"}
    assert all(t["lifted"] for t in ball), ball


def test_m3_lifts_the_foam_ball_without_denting_it_m1_dents_it(quick: dict[str, Any]) -> None:
    """003's point on its foam: with θ_0 held near the contact angle and eq 6 reading only
    the load's shear (docs/sensorimotor.md), M3 grips the ball lightly enough to keep within
    the dent limit (5 % of its 70 mm: 3.5 mm; measured 3.2 mm) where M1, at the current
    limit, dents it (measured 5.8 mm); both lift and replace it."""
    ball = {t["mode"]: t for t in quick["trials"] if t["object"] == "soft_ball"}
    m1, m3 = ball["open_loop"], ball["sensorimotor"]
    assert m3["success"] and m3["reason"] == "ok", m3
    assert m1["reason"] == "deformed" and m1["lifted"] and m1["replaced"], m1
    assert m3["dent_mm"] < DENT_SHARE * 70.0 < m1["dent_mm"]
    assert m3["peak_grip_n"] < 0.75 * m1["peak_grip_n"]
    assert quick["claims"]["m3_higher_overall"]


def test_m3_is_not_below_m1_on_any_object(quick: dict[str, Any]) -> None:
    assert quick["claims"]["m3_at_least_m1_on_every_object"], quick["success_pct"]
