"""The "Under load" loop table of ``make bench`` (bench/load.py): one row per phase, every
column filled from the engine's ``timing.loop`` or n/a."""

from __future__ import annotations

import os

import pytest

from bench.load import (
    PHASES,
    bench_under_load,
    host_cpu_ms,
    host_rates,
    late_share,
    markdown_loop,
    phase_p99,
)


def test_loop_table_has_a_row_per_phase_and_marks_missing_values() -> None:
    part = {"mean_us": 12.5, "p50_us": 10.0, "p99_us": 40.0, "max_us": 90.0, "cpu_mean_us": 7.5}
    rows = [
        {"phase": "blocks", "loadavg": 1.5, "tick_cost_p50_ms": 0.31,
         "loop": {"intake": part, "tick": part, "publish": part, "cpu": 0.99,
                  "runqueue_ms_per_s": 2.5, "voluntary_per_s": 0.0, "involuntary_per_s": 30.0,
                  "other_threads_cpu": 0.05},
         "cpu": {"engine": 1.04, "console": 0.1, "load": 0.3},
         "host": {"steal": 4.0, "softirq": 12.5}},
        {"phase": "idle"},
    ]  # fmt: skip
    out = markdown_loop(rows)
    assert len(out) == 4 and all(r.count("|") == 11 for r in out)
    assert out[2] == (
        "| blocks | 1.5 | 10 (12.5) / 10 (12.5) / 10 (12.5) | 7.5 | 40 | 0.31 | 2.5 | 0 / 30 "
        "| 1.04 (0.99 + 0.05) / 0.1 / 0.3 | 4 / 12.5 |"
    )
    assert out[3].count("n/a") == 20  # every value column


def test_host_steal_and_softirq_rates_from_proc_stat(tmp_path) -> None:
    stat = tmp_path / "stat"
    stat.write_text("cpu  10 0 20 30 1 0 7 3 0 0\ncpu0 5 0 10 15 1 0 4 2 0 0\n")
    h0 = host_cpu_ms(str(stat))
    stat.write_text("cpu  10 0 20 30 1 0 9 8 0 0\n")
    h1 = host_cpu_ms(str(stat))
    assert h0 is not None and h1 is not None
    tick = 1e3 / os.sysconf("SC_CLK_TCK")  # USER_HZ: what the cpu line counts in [ms]
    assert h0 == {"softirq": pytest.approx(7 * tick), "steal": pytest.approx(3 * tick)}
    assert host_rates(h0, h1, 2.0) == {"softirq": 2 * tick / 2, "steal": 5 * tick / 2}
    assert host_rates(None, h1, 2.0) == {}
    assert host_cpu_ms(str(tmp_path / "missing")) is None
    real = host_cpu_ms()  # this machine's, when it has /proc/stat
    assert real is None or (real["steal"] >= 0 and real["softirq"] >= 0)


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
