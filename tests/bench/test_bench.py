"""`make bench`'s engine sections on short runs: the scenes are what they claim to be and the
report has its rows (the numbers themselves belong to docs/benchmarks.md, not to tests)."""

from __future__ import annotations

import pytest

from bench.engine import HEADLESS_SCENES, bench_headless, markdown


@pytest.fixture(scope="module")
def headless() -> list[dict]:
    return [bench_headless(sim_seconds=0.2, scene=sc) for sc in HEADLESS_SCENES]


def test_headless_scenes_are_free_and_grasp(headless: list[dict]) -> None:
    free, grasp = headless
    assert free["scene"] == "free" and grasp["scene"] == "grasp"
    assert free["grip_force_at_end_N"] == 0.0  # the hand closes in the air
    assert grasp["grip_force_at_end_N"] > 20.0  # the mug is held
    assert grasp["ncon_at_start"] > free["ncon_at_start"]
    for h in headless:
        assert h["tick_us"] > h["bare_tick_us"] > 0.0  # the full stack includes the physics
        assert h["ratio_to_bare"] == pytest.approx(h["tick_us"] / h["bare_tick_us"], rel=0.02)


def test_markdown_has_one_column_per_scene(headless: list[dict]) -> None:
    rows = markdown([], headless, {"controller tick": "14 us"})
    assert rows[0] == "| quantity [goal] | free scene | grasp scene |"
    assert any(r.startswith("| ratio of the two [<= 1.5] |") for r in rows)
    assert rows[-1] == "| controller tick | 14 us |  |"
    assert all(r.count("|") == 4 for r in rows if not r.startswith("|---"))


def test_unknown_scene_is_refused() -> None:
    with pytest.raises(ValueError, match="scene must be one of"):
        bench_headless(sim_seconds=0.1, scene="juggling")


def test_fault_and_load_tables_have_their_rows() -> None:
    from bench.faults import markdown_restart
    from bench.load import markdown_load

    rows = markdown_restart(
        {"state_p50_s": 0.7, "state_max_s": 1.1, "health_p50_s": 0.9, "health_max_s": 1.3}
    )
    assert rows[2].startswith("| kill -9 -> first state at a connected Zenoh client [<= 2 s]")
    load = markdown_load(
        [{"phase": "idle", "sent_per_s": 0.0, "rtf": 1.0, "rtf_window_min": 0.9999,
          "lateness_p99_max_ms": 0.2, "late_over_1ms_pct": 0.05, "late_over_500us_pct": 0.3},
         {"phase": "flood", "sent_per_s": 999.0, "rtf": 0.9991, "rtf_window_min": None,
          "lateness_p99_max_ms": None, "late_over_1ms_pct": 0.99, "late_over_500us_pct": 1.0},
         {"phase": "rest", "sent_per_s": 300.0, "rtf": 0.998, "rtf_window_min": 0.99,
          "lateness_p99_max_ms": 3.1}]
    )  # fmt: skip
    assert load[2] == "| idle | 0.0 | 1.0 | 0.05 % | 0.3 % | < 0.5 ms | 0.9999 | 0.2 ms |"
    assert load[3] == "| flood | 999.0 | 0.9991 | 0.99 % | 1 % | 0.5-1 ms | n/a | n/a |"
    assert load[4] == "| rest | 300.0 | 0.998 | n/a | n/a | n/a | 0.99 | 3.1 ms |"
    assert all(r.count("|") == 9 for r in load)
