"""The controller-tick benchmarks run on short inputs and report what make bench prints."""

from __future__ import annotations

import math

import pytest

from bench.controllers import (
    SLIP_REFLEX_MODES,
    bench_controller_tick,
    bench_slip_reflex_tick,
)


def test_teleimpedance_tick_benchmark_reports_median_and_p99() -> None:
    r = bench_controller_tick(n=300, warmup=30)
    assert r["n"] == 300
    assert 0.0 < r["controller_tick_median_us"] <= r["controller_tick_p99_us"] < math.inf


@pytest.mark.parametrize("mode", SLIP_REFLEX_MODES)
def test_slip_reflex_tick_benchmark_runs_every_mode(mode: str) -> None:
    r = bench_slip_reflex_tick(mode, n=300, warmup=30)
    assert r["n"] == 300
    assert 0.0 < r["slip_reflex_tick_median_us"] <= r["slip_reflex_tick_p99_us"] < math.inf
