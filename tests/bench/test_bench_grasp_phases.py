"""Smoke test of the KIT grasp-phases controller's tick benchmark (no timing assertion)."""

from __future__ import annotations

import math

import numpy as np

from bench.controllers import bench_grasp_phases_tick, kit_hold_frames
from controllers.kit_tactile import TactileFrame


def test_grasp_phases_tick_benchmark_reports_median_and_p99_in_the_load_phase() -> None:
    r = bench_grasp_phases_tick(n=300, warmup=30)  # raises unless the controller is in load
    assert r["n"] == 300
    assert 0.0 < r["grasp_phases_tick_median_us"] <= r["grasp_phases_tick_p99_us"] < math.inf


def test_kit_hold_frames_look_like_the_kit_sensors() -> None:
    """Shapes the controller accepts, the sensors' grids and ranges, contact on every motor."""
    frames = kit_hold_frames(200)
    assert [f.t for f in frames[:2]] == [0.0, 1e-3]
    baro = np.array([f.extra["barometer"] for f in frames])
    hall = np.array([f.extra["hall"] for f in frames])
    for f in frames[:3]:
        TactileFrame.from_extra(f.extra)  # raises on a wrong shape
    assert np.all(baro >= 0.0) and np.allclose(baro * 10.0, np.round(baro * 10.0))
    assert np.allclose(hall * 100.0, np.round(hall * 100.0))
    assert np.all(baro[:, :, 2:].max(axis=2) >= 21.0)  # each finger's distal pad in contact
    step = 2.0 * np.pi / 4096
    q = np.array([f.motor_angle for f in frames])
    assert np.allclose(q / step, np.round(q / step)) and len(np.unique(q[:, 0])) > 3
