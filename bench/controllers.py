"""Benchmarks of one 1 kHz hand-controller tick, in [us]; goal <= 30 us median each.

``bench_controller_tick()``: EMG processing of 2 raw samples per channel + synergy +
impedance loop + disturbance feed-forward + observer (issue 3, 001).
``bench_slip_reflex_tick(mode)``: the 000 slip reflexes (controllers/slip_reflex.py), armed,
on a noisy slippage input (issue 15).
``bench_ih2_force_slip_tick()``: the 002 force/slip controller on the IH2's five motors
(controllers/ih2_force_slip.py, issue 16), grasping with quantised FSR forces and sliders.
``bench_grasp_phases_tick()``: the 004 grasp-phases controller of the KIT hand
(controllers/grasp_phases.py, issue 17) in its load-lift-hold phase, on KIT sensor frames
shaped like the held mug's (:func:`kit_hold_frames`).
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


#: The KIT hand holding the mug (bench/hands.py's hold, 3000 ticks after the lift): mean
#: barometers (5, 4) [mbar] and their spread, Hall forces (5, 3) [N], motor angles (3,) [rad].
_KIT_BARO = np.array(
    [[0.1, 0.1, 0.3, 99.0], [0.1, 0.1, 53.0, 225.0], [0.1, 0.1, 155.0, 53.0],
     [0.1, 0.1, 69.0, 133.0], [0.1, 0.1, 37.0, 142.0]]
)  # fmt: skip
_KIT_BARO_SPREAD = np.array([[0.2, 0.2, 0.3, 4.0], [0.2, 0.2, 13.0, 55.0],
     [0.2, 0.2, 28.0, 10.0], [0.2, 0.2, 11.0, 21.0], [0.2, 0.2, 5.0, 21.0]])  # fmt: skip
_KIT_HALL = np.array(
    [[0.04, 0.07, 0.36], [0.17, -0.06, 0.83], [0.13, -0.13, 0.73], [0.07, -0.27, 0.65],
     [0.0, -0.2, 0.51]]
)  # fmt: skip
_KIT_Q = np.array([2.108, 1.807, 2.007])
_KIT_PROX = np.array([0.996, 0.518, 0.178, 0.514, 0.005])


def kit_hold_frames(n: int, seed: int = 0) -> list[ControlFrame]:
    """`n` KIT-hand control frames of a held object, 1 ms apart, as sim/kit_sensors.py
    produces them: barometers (5, 4) [mbar] drifting slowly (0.5 Hz) around the held mug's
    readings plus 0.3 mbar noise, quantised to 0.1 mbar and clipped at 0 (so -0.0 appears);
    Hall forces (5, 3) [N] with 0.03 N noise on a 0.01 N grid; proximity (5,) on a 1/4096
    grid; a fingertip accelerometer window (5, 32, 3) [LSB] of gravity plus noise, rounded;
    12-bit motor encoders (3,) [rad] dithering by a few steps. The first frame carries the
    ``close`` intent (the start signal); the barometers are in contact from the start, so
    the controller enters ``load`` on the first tick."""
    from controllers.interfaces import Intent

    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    slow = np.sin(2 * np.pi * 0.5 * t)[:, None, None]
    baro = _KIT_BARO + _KIT_BARO_SPREAD * slow + 0.3 * rng.standard_normal((n, 5, 4))
    baro = np.clip(np.round(baro / 0.1) * 0.1, 0.0, 4000.0)
    hall = np.round((_KIT_HALL + 0.03 * rng.standard_normal((n, 5, 3))) / 0.01) * 0.01
    prox = np.clip(_KIT_PROX + 0.005 * rng.standard_normal((n, 5)), 0.0, 1.0)
    prox = np.round(prox * 4096.0) / 4096.0
    step = 2.0 * np.pi / 4096
    q = np.round((_KIT_Q + 0.005 * rng.standard_normal((n, 3))) / step) * step
    g = np.array([0.0, 1000.0, 50.0])
    acc = np.round(g + 15.0 * rng.standard_normal((n, 5, 3, 3)))  # 3 new samples per tick
    window = np.tile(g, (5, 32, 1))
    current = np.zeros(3)
    close = Intent("close", None, 0.0)
    frames = []
    for i in range(n):
        window = np.concatenate((window[:, 3:], acc[i]), axis=1)  # a new array each tick
        extra = {
            "barometer": baro[i],
            "hall": hall[i],
            "proximity": prox[i],
            "accel_window": window,
            "joint_angle": np.zeros(15),
        }
        frames.append(ControlFrame(t[i], 1e-3, q[i], current, intent=close, extra=extra))
    return frames


def bench_grasp_phases_tick(n: int = 20000, warmup: int = 2000) -> dict[str, float]:
    """Per-tick cost of GraspPhasesController.tick (004, the KIT hand's three motors) in its
    load-lift-hold phase, in [us]: frames of :func:`kit_hold_frames` (what the KIT sensors
    report on the held mug), the ``TactileFrame`` read from ``frame.extra`` included."""
    from controllers.grasp_phases import GraspPhasesController

    frames = kit_hold_frames(n + warmup)
    ctl = GraspPhasesController(
        angle_range=np.array([[0.0, 4.0]] * 3), stall_current=np.full(3, 1.38)
    )
    times = np.empty(n)
    clock = time.perf_counter_ns
    for i, frame in enumerate(frames):
        t0 = clock()
        ctl.tick(frame)
        t1 = clock()
        if i >= warmup:
            times[i - warmup] = (t1 - t0) * 1e-3
    if ctl.phase != "load":
        raise RuntimeError(f"grasp_phases bench left the load phase: {ctl.phase}")
    return {
        "grasp_phases_tick_median_us": float(np.median(times)),
        "grasp_phases_tick_p99_us": float(np.percentile(times, 99)),
        "grasp_phases_tick_goal_us": 30.0,
        "n": n,
    }


if __name__ == "__main__":
    print(bench_controller_tick())
    for m in SLIP_REFLEX_MODES:
        print(m, bench_slip_reflex_tick(m))
    print(bench_ih2_force_slip_tick())
    print(bench_grasp_phases_tick())
