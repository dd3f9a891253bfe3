"""Smoke test of the IH2 force/slip controller's tick benchmark (no timing assertion)."""

from __future__ import annotations

import math

from bench.controllers import bench_ih2_force_slip_tick


def test_ih2_force_slip_tick_benchmark_reports_median_and_p99() -> None:
    r = bench_ih2_force_slip_tick(n=300, warmup=30)
    assert r["n"] == 300
    assert 0.0 < r["ih2_force_slip_tick_median_us"] <= r["ih2_force_slip_tick_p99_us"] < math.inf
