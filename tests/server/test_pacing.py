"""Pacing and timing statistics (server/pacing.py) against the wall clock."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from server.pacing import HIST_BIN, STALL_PERIODS, Histogram, Pacer, window_percentiles


def test_histogram_percentiles_match_numpy_within_a_bin() -> None:
    rng = np.random.default_rng(0)
    x = rng.exponential(0.3e-3, 20000)
    h = Histogram()
    for v in x:
        h.add(float(v))
    for q, tol in ((50, 1), (99, 1), (99.9, 5)):  # the sparse tail: a few bins
        assert h.percentile(q) == pytest.approx(np.percentile(x, q), abs=tol * HIST_BIN)
    h.add(10.0)  # overflow lands in the last bin, not out of range
    assert h.n == len(x) + 1


def test_window_percentiles_are_numpys_from_one_sort() -> None:
    rng = np.random.default_rng(1)
    for n in (1, 2, 7, 2000):
        x = rng.exponential(0.3e-3, n)
        qs = (0, 50, 99, 99.9, 100)
        assert window_percentiles(x, qs) == pytest.approx(np.percentile(x, qs), rel=1e-12)
    assert window_percentiles(np.zeros(0), (50, 99)) == [0.0, 0.0]
    h = Histogram()
    for v in rng.exponential(0.3e-3, 5000):
        h.add(float(v))
    assert h.percentiles((50, 99, 99.9)) == [h.percentile(q) for q in (50, 99, 99.9)]


def test_pacer_holds_the_period_and_reanchors_after_a_stall() -> None:
    p = Pacer(0.002, spin=0.0005)
    t0 = time.perf_counter()
    for _ in range(100):
        p.wait()
        p.done()
    elapsed = time.perf_counter() - t0
    assert elapsed >= 0.2 - 0.002  # never early: absolute deadlines
    if elapsed > 0.23:  # only a loaded host is late, and the lateness is counted
        assert p.overruns > 0
    p.wait()
    time.sleep(0.1)  # a stall of 50 periods > STALL_PERIODS
    p.done()
    t1 = time.perf_counter()
    for _ in range(10):
        p.wait()
        p.done()
    assert p.stalls >= 1
    # re-anchored: the 10 ticks after the stall take ~10 periods, no catch-up burst
    assert time.perf_counter() - t1 > 0.015
    st = p.stats()
    assert st.ticks == 111 and 0.0 < st.rtf <= 1.05


def test_pacer_catches_up_after_a_short_preemption() -> None:
    """A delay shorter than STALL_PERIODS is made up by back-to-back ticks: no stall counted,
    and the schedule (hence the simulated time) is back on the wall clock afterwards. The
    period is 10 ms (the engine's is 1 ms; the Pacer counts in periods) so that the host's own
    preemptions stay far below the stall limit of 200 ms: at 2 ms a loaded 2-core host
    (load ~5) stretched the 20 ms sleep past the 40 ms limit."""
    period = 0.01
    p = Pacer(period, spin=0.0005)
    p.wait()
    t0 = time.perf_counter()  # the schedule's origin: tick k is due at t0 + k * period
    time.sleep(STALL_PERIODS // 2 * period)  # a preemption of 10 periods
    p.done()
    for _ in range(30):
        p.wait()
        p.done()
    assert p.stalls == 0
    assert p.overruns >= 1
    # 30 more ticks end on the original schedule, not 10 periods later: the next deadline is
    # tick 32's (the schedule, not the wall clock, so a preemption of this test at its end
    # does not count; the elapsed-time check failed at load 13 by 2 ms)
    assert p._next - t0 < 32 * period + period / 2


def test_pacer_rejects_bad_settings() -> None:
    with pytest.raises(ValueError, match="period"):
        Pacer(0.0)
    with pytest.raises(ValueError, match="spin"):
        Pacer(0.001, spin=0.01)


def test_histogram_takes_any_float_without_overflow() -> None:
    """Issue 13: a latency of -1e308 s or inf (a sender's absurd stamp) once overflowed the
    bin index; now out-of-range values land in the end bins."""
    h = Histogram()
    for x in (1e308, -1e308, math.inf, -math.inf, math.nan, 5e-6, 0.5):
        h.add(x)
    assert h.n == 7
    assert h.counts[0] == 4  # -1e308, -inf, nan, 5 us
    assert h.counts[-1] == 3  # 1e308, inf, and 0.5 s (beyond the 100 ms range)


def test_late_ticks_are_counted_exactly_at_both_thresholds() -> None:
    """``late_over_500us`` / ``late_over_1ms`` count every tick later than 0.5 / 1 ms, as the
    recorded lateness of each tick says: the exact figure bench/load.py takes the phase's
    "lateness p99 < 1 ms" from (fewer than 1 % of the ticks > 1 ms late)."""
    period = 0.005
    p = Pacer(period, spin=period)
    for i in range(40):
        p.wait()
        if i in (10, 20):
            time.sleep(period + 0.002)  # the next tick starts >= 2 ms late
        p.done()
    late = p._late[:40]
    assert late[11] > 1e-3 and late[21] > 1e-3
    assert p.late_over == [int(np.sum(late > 0.5e-3)), int(np.sum(late > 1e-3))]
    st = p.stats().as_dict()
    assert st["late_over_1ms"] == p.late_over[1] >= 2
    assert st["late_over_500us"] == p.late_over[0] >= st["late_over_1ms"]
