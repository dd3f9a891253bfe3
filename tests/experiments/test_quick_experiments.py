"""The ``--json`` path of every experiment on its shortened configuration: the key claims."""

from __future__ import annotations

from pathlib import Path

import pytest


def test_observer_four_closures(jobs) -> None:
    """001 §4: ~0 on closures 1 and 4 (free), clearly positive on 2 and 3 (ball); the
    ground truth shows the same, and the estimate lags it by about the filter's 1/lambda."""
    s = jobs.result("observer")
    c = {x["closure"]: x for x in s["closures"]}
    assert max(c[1]["est_peak_nm"], c[4]["est_peak_nm"]) < 0.03
    assert min(c[2]["est_peak_nm"], c[3]["est_peak_nm"]) > 0.1
    assert min(c[2]["true_peak_nm"], c[3]["true_peak_nm"]) > 0.1
    assert c[2]["peak_grip_n"] > 1.0 and c[1]["peak_grip_n"] == 0.0 == c[4]["peak_grip_n"]
    assert 0.0 <= s["lag_est_vs_true_s"] <= 2.0 * s["observer_time_constant_s"]
    assert s["claims"] == {
        "free_near_zero": True,
        "ball_clearly_positive": True,
        "truth_same_pattern": True,
        "means_pattern": True,
    }
    assert Path(s["outputs"][0]).is_file()


def test_identification_feedforward_cuts_mae(jobs) -> None:
    s = jobs.result("identification")
    (m,) = s["sine_checks"]
    assert m["mae_with_rad"] < m["mae_without_rad"]
    # 001 §4 reports 35 % on the real hand; this plant follows the model: docs/controllers.md
    # reports -90 % at 0.5 Hz (and the quick run's sine is that one)
    assert m["reduction"] >= 0.85
    assert s["claims"] == {"feedforward_reduces_mae": True, "reduction_at_least_paper": True}


def test_texture_ratio(jobs) -> None:
    s = jobs.result("texture")
    v = s["rms_voltage_v"]
    assert v["sandpaper"] > v["smooth"] > 0
    assert 1.6 <= s["ratio"] <= 3.2
    assert s["ratio"] == pytest.approx(v["sandpaper"] / v["smooth"], rel=1e-3)
    assert {Path(p).name for p in s["outputs"]} == {"texture.png", "README.md"}
    assert v["sandpaper"] == pytest.approx(0.884, rel=0.10)  # 001 §5.3, absolute
    assert s["claims"] == {"sandpaper_above_smooth": True, "ratio_in_range": True}


def test_cuff_follows_tau_int_within_range(jobs) -> None:
    """Cuff force 0-14 N; it follows a_cuff tau_int_hat with the documented second-order
    delay (2 zeta / wn = 44 ms; accepted 20-120 ms) and 0.952 of it in the hold."""
    s = jobs.result("cuff-grasp")
    assert 0.0 <= s["force_min_n"] and s["force_max_n"] <= 14.0
    assert s["force_max_n"] > 3.0  # it did press: the grasp is ~1 Nm -> ~7 N
    assert 0.02 <= s["lag_s"] <= 0.12
    assert s["hold_ratio"] == pytest.approx(s["documented"]["steady_ratio"], rel=0.05)
    assert s["claims"] == {
        "within_0_14_n": True,
        "lag_in_range": True,
        "hold_ratio_matches": True,
        "mug_held": True,
    }
