"""Benchmarks of one 1 kHz hand-controller tick, in [us]; goal <= 30 us median each.

``bench_controller_tick()``: EMG processing of 2 raw samples per channel + synergy +
impedance loop + disturbance feed-forward + observer (issue 3, 001).
``bench_slip_reflex_tick(mode)``: the 000 slip reflexes (controllers/slip_reflex.py), armed,
on a noisy slippage input (issue 15).
``bench_ih2_force_slip_tick()``: the 002 force/slip controller on the IH2's five motors
(controllers/ih2_force_slip.py, issue 16), grasping with quantised FSR forces and sliders.
"""

from __future__ import annotations

import time

import numpy as np

from controllers.disturbance import DisturbanceParams
from controllers.emg import EmgProcessor, SyntheticEmg
from controllers.interfaces import ActuatorLimits, ControlFrame
from controllers.slip_reflex import SlipFrame, SlipReflexController
from controllers.slippage import TipContact
from controllers.teleimpedance import TeleimpedanceController

#: Modes of the slip-reflex benchmark (controllers/slip_reflex.py).
SLIP_REFLEX_MODES = ("baseline", "current", "pose", "impedance")

_LIMITS = ActuatorLimits(np.array([2.0 / 0.924]), np.array([0.924]), np.array([[0.0, 5.5]]))
_DIST = DisturbanceParams(
    q_o=0.57,
    knots=(1.46, 2.35, 3.23),
    k_close=(0.14, 0.147, 0.143, 0.28),
    k_open=(0.071, 0.078, 0.072, 0.139),
    c_close=0.011,
    c_open=-0.008,
    d_close=0.045,
    d_open=0.032,
)


def bench_controller_tick(n: int = 20000, warmup: int = 2000) -> dict[str, float]:
    """Per-tick cost of EMG processing (2, 2) + TeleimpedanceController.tick, in [us]."""
    gen = SyntheticEmg(seed=0)
    gen.set_activation(0.6, 0.4)
    raw = gen.generate(2 * (n + warmup)).reshape(2, n + warmup, 2).transpose(1, 0, 2).copy()
    proc = EmgProcessor()
    ctl = TeleimpedanceController(_LIMITS, disturbance=_DIST)
    ctl.set_mode("teleimpedance")
    q = 2.0 + 0.5 * np.sin(np.linspace(0, 20 * np.pi, n + warmup))
    current = np.zeros(1)
    ctl.reset(ControlFrame(0.0, 0.001, np.array([q[0]]), current))
    times = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n + warmup):
        t0 = clock()
        a = proc.process(raw[i])
        frame = ControlFrame(i * 1e-3, 1e-3, np.array([q[i]]), current, {"fds": a[0], "edc": a[1]})
        ctl.tick(frame)
        t1 = clock()
        if i >= warmup:
            times[i - warmup] = (t1 - t0) * 1e-3
    return {
        "controller_tick_median_us": float(np.median(times)),
        "controller_tick_p99_us": float(np.percentile(times, 99)),
        "controller_tick_goal_us": 30.0,
        "n": n,
    }


def bench_slip_reflex_tick(
    mode: str = "impedance", n: int = 20000, warmup: int = 2000
) -> dict[str, float]:
    """Per-tick cost of SlipFrame + SlipReflexController.tick in `mode` (armed; thumb slip
    input |N(2, 1)| N, middle steady), in [us]."""
    ctl = SlipReflexController(_LIMITS, disturbance=_DIST)
    ctl.set_mode(mode)
    rng = np.random.default_rng(0)
    q = 2.0 + 0.01 * np.sin(np.linspace(0, 20 * np.pi, n + warmup))
    ft = np.abs(2.0 + rng.standard_normal(n + warmup))
    current = np.zeros(1)
    ctl.reset(SlipFrame(0.0, 1e-3, np.array([q[0]]), current))
    ctl.arm()
    times = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n + warmup):
        t0 = clock()
        contacts = {"thumb": TipContact(4.0, ft[i], 1e-4), "middle": TipContact(4.0, 1.0, 0.0)}
        ctl.tick(SlipFrame(i * 1e-3, 1e-3, np.array([q[i]]), current, tip_contact=contacts))
        t1 = clock()
        if i >= warmup:
            times[i - warmup] = (t1 - t0) * 1e-3
    return {
        "slip_reflex_tick_median_us": float(np.median(times)),
        "slip_reflex_tick_p99_us": float(np.percentile(times, 99)),
        "slip_reflex_tick_goal_us": 30.0,
        "n": n,
    }


def bench_ih2_force_slip_tick(n: int = 20000, warmup: int = 2000) -> dict[str, float]:
    """Per-tick cost of ForceSlipController.tick in ``force_slip``, in [us]: sliders on the
    IH2's 8-bit/rev encoder grid drifting over 0.4 rad (so the cached kinematics miss at each
    new slider triple), FSR forces on their 0.2 N grid around the references."""
    from controllers.ih2_force_slip import MOTORS, ForceSlipController

    lim = ActuatorLimits(
        current_limit=np.full(5, 0.4 / (64.0 * 0.0055)),
        torque_per_amp=np.full(5, 64.0 * 0.0055),
        angle_range=np.array([[0.0, 2.72]] * 3 + [[0.0, 5.44], [0.0, 1.277]]),
        names=MOTORS,
    )
    ctl = ForceSlipController(lim)
    step = 2.0 * np.pi / 256
    drift = 1.0 + 0.2 * np.sin(np.linspace(0, 4 * np.pi, n + warmup))
    q = np.round(np.outer(drift, [1.0, 1.0, 0.0, 0.0, 0.8]) / step) * step
    rng = np.random.default_rng(0)
    f = np.round((0.7 + 0.1 * rng.standard_normal((n + warmup, 2))) / 0.2) * 0.2
    current = np.zeros(5)
    ctl.reset(ControlFrame(0.0, 1e-3, q[0], current))
    ctl.set_mode("force_slip")
    times = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n + warmup):
        frame = ControlFrame(
            i * 1e-3, 1e-3, q[i], current, fsr={"thumb": f[i, 0], "index": f[i, 1]}
        )
        t0 = clock()
        ctl.tick(frame)
        t1 = clock()
        if i >= warmup:
            times[i - warmup] = (t1 - t0) * 1e-3
    return {
        "ih2_force_slip_tick_median_us": float(np.median(times)),
        "ih2_force_slip_tick_p99_us": float(np.percentile(times, 99)),
        "ih2_force_slip_tick_goal_us": 30.0,
        "n": n,
    }


if __name__ == "__main__":
    print(bench_controller_tick())
    for m in SLIP_REFLEX_MODES:
        print(m, bench_slip_reflex_tick(m))
    print(bench_ih2_force_slip_tick())
