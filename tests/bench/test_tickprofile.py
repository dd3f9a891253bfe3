"""The per-tick profile (bench/tickprofile.py): a real in-process engine whose every tick is
recorded with the CPU time of its parts, and the summary that finds periodic jobs and the
causes of the dearest ticks."""

from __future__ import annotations

import numpy as np
import pytest

from bench.tickprofile import SESSION_PARTS, profile, summary

#: Warm-up ticks of the recorded-engine test [-].
WARMUP = 500


def test_a_real_engine_is_recorded_tick_by_tick_with_parts_inside_their_whole() -> None:
    # normal scheduling (tests share 2 cores); 500 warm-up ticks, not the benchmark's 2000:
    # a loaded 2-core host ran this engine at RTF 0.3-0.4, which left no tick of 5 s past 2000
    col, sched = profile(5.0, rt_priority="0", warmup=WARMUP)
    assert sched["policy"] == "normal"
    ticks = col["tick"]
    n = len(ticks)
    assert n >= 100  # 4500 at RTF 1, still 100 at RTF 0.12
    assert np.all(np.diff(ticks) == 1) and ticks[0] == WARMUP + 1  # none missed
    eps = 5e-6  # the clock reads inside and outside the wrappers
    inside = sum(col[k] for k in SESSION_PARTS)
    assert np.all(inside <= col["session_tick"] + eps)
    assert np.all(col["session_tick"] <= col["cpu"] + eps)
    assert np.all(col["snapshot"][(ticks % 10) != 2] == 0.0)  # the state's tick (PHASES)
    assert np.all(col["snapshot"][(ticks % 10) == 2] > 0.0)
    assert np.all(col["pub_state"][(ticks % 10) == 3] > 0.0)  # sent at the next tick
    assert np.all(col["mj_step"] > 0.0)


def test_a_load_phase_is_sent_by_another_process_for_the_whole_run() -> None:
    _, sched = profile(3.0, rt_priority="0", load="blocks")  # bench/load.py's 400-sample blocks
    assert sched["commands"]["accepted"] > 500 and sched["commands"]["rejected"] == 0
    assert sched["object"]["grip_force"] == 0.0  # the free scene: the hand in the air


def test_the_grasp_scene_profiles_the_mug_held() -> None:
    _, sched = profile(3.0, rt_priority="0", scene="grasp")
    assert sched["object"]["lifted"] and sched["object"]["grip_force"] > 1.0
    with pytest.raises(ValueError, match="scene must be 'free' or 'grasp'"):
        profile(3.0, scene="table")


def test_summary_finds_a_periodic_job_and_blames_it_for_the_spikes() -> None:
    rng = np.random.default_rng(0)
    n = 4000
    ticks = np.arange(1, n + 1, dtype=float)
    base = {k: rng.uniform(5e-6, 15e-6, n) for k in SESSION_PARTS}
    job = np.where(ticks % 10 == 7, 600e-6, 0.0)  # a 600 us job every 10 ticks at phase 7
    base["watch_flags"] = base["watch_flags"] + job
    sess = sum(base.values())
    col = {**base, "session_tick": sess, "cpu": sess + 300e-6, "tick": ticks}
    col["late"] = np.zeros(n)
    col["cost"] = col["cpu"]
    out = summary(col, spike_us=800.0)
    assert out["periodic_parts"]["watch_flags"][:2] == (10, 7)
    assert out["cpu_by_tick_mod_10_us"].index(max(out["cpu_by_tick_mod_10_us"])) == 7
    assert out["spikes"] == n // 10
    assert all(k.startswith("watch_flags") for k in out["spike_causes"])
    assert out["before_late"] == []


def test_the_ticks_before_a_late_one_show_whether_it_waited_or_worked() -> None:
    n = 100
    ticks = np.arange(1, n + 1, dtype=float)
    parts = {k: np.full(n, 10e-6) for k in SESSION_PARTS}
    sess = sum(parts.values())
    cpu, cost, late = sess + 300e-6, sess + 300e-6, np.zeros(n)
    cost[49] = 3e-3  # tick 50 waited 3 ms (wall) with its usual CPU: preempted
    late[50] = 2.4e-3
    col = {**parts, "session_tick": sess, "cpu": cpu, "cost": cost, "late": late, "tick": ticks}
    out = summary(col)
    assert len(out["before_late"]) == 1
    line = out["before_late"][0]
    assert line.startswith("tick 51 late 2400:") and line.endswith("cpu 390 cost 3000")
