"""The "Under load" loop table of ``make bench`` (bench/load.py): one row per phase, every
column filled from the engine's ``timing.loop`` or n/a."""

from __future__ import annotations

import pytest

from bench.load import PHASES, bench_under_load, late_share, markdown_loop, phase_p99


def test_loop_table_has_a_row_per_phase_and_marks_missing_values() -> None:
    part = {"mean_us": 12.5, "p50_us": 10.0, "p99_us": 40.0, "max_us": 90.0, "cpu_mean_us": 7.5}
    rows = [
        {"phase": "blocks", "loadavg": 1.5, "tick_cost_p50_ms": 0.31,
         "loop": {"intake": part, "tick": part, "publish": part, "cpu": 0.99,
                  "runqueue_ms_per_s": 2.5, "voluntary_per_s": 0.0, "involuntary_per_s": 30.0,
                  "other_threads_cpu": 0.05},
         "cpu": {"engine": 1.04, "console": 0.1, "load": 0.3}},
        {"phase": "idle"},
    ]  # fmt: skip
    out = markdown_loop(rows)
    assert len(out) == 4 and all(r.count("|") == 10 for r in out)
    assert out[2] == (
        "| blocks | 1.5 | 10 (12.5) / 10 (12.5) / 10 (12.5) | 7.5 | 40 | 0.31 | 2.5 | 0 / 30 "
        "| 1.04 (0.99 + 0.05) / 0.1 / 0.3 |"
    )
    assert out[3].count("n/a") == 18  # every value column


def test_unknown_phase_is_refused_naming_the_choices() -> None:
    with pytest.raises(ValueError, match="choose from"):
        bench_under_load(1.0, ("idle", "juggling"))
    assert PHASES == ("idle", "flood", "blocks", "rest")


def test_late_share_is_the_phase_share_of_ticks_over_the_threshold() -> None:
    t0 = {"ticks": 1000, "late_over_1ms": 7, "late_over_500us": 9}
    t1 = {"ticks": 11000, "late_over_1ms": 57, "late_over_500us": 209}
    assert late_share(t0, t1, "late_over_1ms") == 0.5  # 50 of 10 000 ticks
    assert late_share(t0, t1, "late_over_500us") == 2.0
    assert phase_p99({"late_over_500us_pct": 2.0, "late_over_1ms_pct": 0.5}) == "0.5-1 ms"
    assert phase_p99({"late_over_500us_pct": 2.0, "late_over_1ms_pct": 1.0}) == "> 1 ms"
    assert late_share({"ticks": 5}, t1, "late_over_1ms") is None  # an older engine
    assert late_share(t1, t1, "late_over_1ms") is None  # no tick between
