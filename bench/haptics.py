"""Benchmark of the haptic feedback chain (issue 4): the cost of one physics-rate update.

One :meth:`HapticsChain.update` call is a control tick: four vibration channels over
``n_substeps`` physics samples, the cuff integrated over the same steps, and the
electrotactile channel. The reported cost is per physics step (tick cost / n_substeps);
the goal is a median of at most 10 us.
"""

from __future__ import annotations

import time

import numpy as np

from controllers.haptics import HapticsChain

GOAL_US = 10.0


def bench_haptics_update(ticks: int = 20000, seed: int = 0) -> dict[str, float | int | str]:
    """Median and 99th percentile cost [us] of one physics-rate haptics update.

    Inputs are realistic: a 120 Hz, 4 m/s^2 texture vibration plus noise on all four
    channels, a slowly varying interaction torque and grasp force, mode ``full``.
    """
    chain = HapticsChain()
    n = chain.n_substeps
    rng = np.random.default_rng(seed)
    t = np.arange(ticks * n).reshape(ticks, n) * chain.physics_dt
    acc = 5.66 * np.sin(2 * np.pi * 120.0 * t)[:, None, :] + rng.normal(0, 0.1, (ticks, 4, n))
    tau = 1.0 + np.sin(2 * np.pi * 0.5 * t[:, 0])
    force = 10.0 * (1.0 + np.sin(2 * np.pi * 0.3 * t[:, 0]))
    cost = np.empty(ticks)
    clock = time.perf_counter_ns
    for k in range(ticks):
        a = acc[k]
        t0 = clock()
        chain.update(tau[k], force[k], a)
        cost[k] = clock() - t0
    per_step = cost[ticks // 10 :] / 1e3 / n  # skip warm-up
    return {
        "haptics_update_median_us": float(np.median(per_step)),
        "haptics_update_p99_us": float(np.percentile(per_step, 99)),
        "haptics_goal_us": GOAL_US,
        "haptics_substeps_per_tick": n,
        "haptics_unit": "us per physics step (tick cost / substeps)",
    }


if __name__ == "__main__":
    import json

    print(json.dumps(bench_haptics_update(), indent=2))
