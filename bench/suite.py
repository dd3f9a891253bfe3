"""Benchmarks of the plant (``make bench``); results go to docs/benchmarks.md.

Measured: bare ``mj_step`` on the hand + arm + mug scene with the hand closed on the mug
(dt = 0.5 ms), one full plant physics step (friction, texture, accelerometers, and every
second step the arm's impedance and the object monitor), and one ``read_sensors`` call.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from sim.plant import Plant
from sim.scene import SceneConfig


def _timed(fn, n: int, repeats: int = 5) -> list[float]:
    """Per-call cost in [us] of `fn` for each of `repeats` runs of `n` calls."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n * 1e6)
    return out


def grasp_scene() -> Plant:
    """The benchmark state: mug on the table, hand in its side grasp, closed at 1.5 A."""
    plant = Plant(SceneConfig(object_name="mug"))
    plant.start_segment("approach")
    plant.step(int(3.2 / plant.dt))
    plant.set_motor_current(1.5)
    plant.step(int(1.5 / plant.dt))
    return plant


def run(n: int = 4000) -> dict[str, object]:
    plant = grasp_scene()
    m, d = plant.model, plant.data
    scene = {
        "ncon": int(d.ncon),
        "nefc": int(d.nefc),
        "grip_force_N": round(plant.truth().object_grip_force, 1),
    }
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    bare = []
    for _ in range(5):  # restore the grasp before each run: the arm is uncontrolled here
        mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        bare += _timed(lambda: mujoco.mj_step(m, d), n, repeats=1)
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    full = _timed(lambda: plant.step(1), n)
    read = _timed(plant.read_sensors, 1000)
    return {
        **scene,
        "mj_step_us": statistics.median(bare),
        "plant_step_us": statistics.median(full),
        "read_sensors_us": statistics.median(read),
    }


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    py, mj = platform.python_version(), mujoco.__version__
    return f"{cpu}, {os.cpu_count()} cores, Python {py}, mujoco {mj}"


def write_markdown(res: dict[str, object], path: Path, sections: list[str] | None = None) -> None:
    today = dt.date.today().isoformat()
    rows = [
        "# Benchmarks",
        "",
        "Written by `make bench` (`teleimpedance bench`; the code is the `bench/` package). "
        "Goals from the issues in brackets.",
        "",
        f"## Plant ({today})",
        "",
        f"Machine: {machine()}.",
        "",
        "Scene: hand + arm + mug, hand closed on the mug at 1.5 A, dt = 0.5 ms "
        f"(ncon {res['ncon']}, nefc {res['nefc']}, grip force {res['grip_force_N']} N). "
        "Median of 5 runs.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| bare `mj_step` [goal <= 60 us] | {res['mj_step_us']:.1f} us/step |",
        f"| full plant step (friction, texture, accelerometers, arm impedance at 1 kHz) | "
        f"{res['plant_step_us']:.1f} us/step |",
        f"| one `read_sensors()` (encoder, current, 2 F/T with centroid, 2 FSR, 5 IMU) | "
        f"{res['read_sensors_us']:.1f} us |",
        f"| plant real-time factor at 2 kHz (physics only) | "
        f"{500.0 / float(res['plant_step_us']):.1f}x |",  # type: ignore[arg-type]
        "",
        *(sections or []),
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(rows) + kept_sections(path))


#: Heading from which an existing benchmarks file is kept by :func:`write_markdown`: the
#: hand-written before/after comparisons (`make bench-compare`), which `make bench` does not
#: produce.
KEPT_FROM = "## Before/after"


def kept_sections(path: Path) -> str:
    """The part of `path` from :data:`KEPT_FROM` on ("" if the file or the heading is
    missing), with the blank line that separates it from the generated sections."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return ""
    i = text.find("\n" + KEPT_FROM)
    return "" if i < 0 else "\n" + text[i:]


def engine_sections(engine_seconds: float, rt_priority: str = "auto") -> list[str]:
    """Engine, controller-tick and haptics sections (bench/engine.py and friends; the real-time
    engine with ``--rt-priority`` `rt_priority`)."""
    from bench.controllers import (
        SLIP_REFLEX_MODES,
        bench_controller_tick,
        bench_grasp_phases_tick,
        bench_ih2_force_slip_tick,
        bench_slip_reflex_tick,
    )
    from bench.engine import (
        HEADLESS_SCENES,
        bench_headless,
        bench_realtime,
        markdown,
        scheduling_text,
    )
    from bench.haptics import bench_haptics_update

    today = dt.date.today().isoformat()
    ctl = bench_controller_tick()
    slip = {m: bench_slip_reflex_tick(m) for m in SLIP_REFLEX_MODES}
    ih2 = bench_ih2_force_slip_tick()
    gp = bench_grasp_phases_tick()
    hap = bench_haptics_update()
    extra: dict[str, object] = {
        "controller tick (EMG 2 samples + synergy + impedance + observer) median / p99 "
        f"[<= {ctl['controller_tick_goal_us']} us]": (
            f"{ctl['controller_tick_median_us']:.1f} / {ctl['controller_tick_p99_us']:.1f} us"
        ),
        **{
            f"slip-reflex tick, {m} (000; S_w + law + impedance) median / p99 "
            f"[<= {r['slip_reflex_tick_goal_us']} us]": (
                f"{r['slip_reflex_tick_median_us']:.1f} / {r['slip_reflex_tick_p99_us']:.1f} us"
            )
            for m, r in slip.items()
        },
        "IH2 force/slip tick (002; slip detector + PI + virtual finger + slider PD) median / p99 "
        f"[<= {ih2['ih2_force_slip_tick_goal_us']} us]": (
            f"{ih2['ih2_force_slip_tick_median_us']:.1f} / "
            f"{ih2['ih2_force_slip_tick_p99_us']:.1f} us"
        ),
        "KIT grasp-phases tick (004; load-lift-hold on the held mug's sensor frames) median / "
        f"p99 [<= {gp['grasp_phases_tick_goal_us']} us]": (
            f"{gp['grasp_phases_tick_median_us']:.1f} / {gp['grasp_phases_tick_p99_us']:.1f} us"
        ),
        f"haptics update per physics step median / p99 [<= {hap['haptics_goal_us']} us]": (
            f"{hap['haptics_update_median_us']:.1f} / {hap['haptics_update_p99_us']:.1f} us"
        ),
    }
    hl = [bench_headless(scene=scene) for scene in HEADLESS_SCENES]
    print("headless:", hl)
    rt = [bench_realtime(engine_seconds, rt_priority=rt_priority, scene=sc)
          for sc in HEADLESS_SCENES] if (
        engine_seconds > 0
    ) else []  # fmt: skip
    print("real time:", rt)
    lines = [f"## Engine ({today})", ""]
    if rt:
        load = ", ".join(
            f"{r['scene']} {r['loadavg_start_end'][0]} / {r['loadavg_start_end'][1]}" for r in rt
        )
        runs = ", ".join(f"{r['scene']} {r['seconds']} s" for r in rt)
        lines += [
            f"Engine process paced at 1 kHz ({runs}) with one console "
            f"process (REST API, Zenoh client) and a Zenoh client injecting EMG at "
            f"{rt[0]['emg_sent_hz']} Hz; percentiles over the whole run after 2 s (10 us bins; "
            "100 ms = overflow). Host load average (1 min, all processes) at start / end: "
            f"{load} on {os.cpu_count()} cores; the engine alone is ~1 at normal priority "
            "(it spins its core), ~0.5 under SCHED_FIFO (100 us spin).",
            "",
            "Engine scheduling: "
            + "; ".join(f"{r['scene']} {scheduling_text(r['scheduling'])}" for r in rt)
            + ".",
            "",
        ]
    lines += [
        "Headless: the same session unpaced (bench/engine.py HEADLESS_SCENES: the hand "
        "closing in the air above the mug, and the mug grasped and lifted).",
        "",
        *markdown(rt, hl, extra),
        "",
    ]
    return lines


def hands_section(seconds: float, rt_priority: str = "auto") -> list[str]:
    """Hands section (bench/hands.py): every hand with its own controller holding the mug
    (headless costs), and its engine for `seconds` [s] with the hand in the air (0: skip)."""
    from bench.engine import bench_realtime
    from bench.hands import bench_hand_grasp, markdown_hands
    from sim.hands import hand_names

    rows = [bench_hand_grasp(h) for h in hand_names()]
    rt = [
        {**bench_realtime(seconds, rt_priority=rt_priority, engine_args=("--hand", h)), "hand": h}
        for h in (hand_names() if seconds > 0 else ())
    ]
    print("hands:", rows, rt)
    return [
        f"## Hands ({dt.date.today().isoformat()})",
        "",
        "Each hand of the registry with its own controller (bench/hands.py): opened, then "
        "`lift_and_hold` on the mug, closed as the controller declares when the hold starts "
        "(what the console's one-click pick sends); once the mug is lifted, "
        f"{rows[0]['ticks'] if rows else 0} unpaced ticks: the session tick, the controller's "
        "tick inside it and the plant's physics per tick (MuJoCo's steps, transmission "
        "friction, arm impedance, object monitor, accelerometers). Then the engine with "
        f"`--hand` for {seconds:g} s, the hand in the air (bench/engine.py's free scene, with the "
        f"console and a 1 kHz EMG client). Load average at the end: {os.getloadavg()[0]:.2f} on "
        f"{os.cpu_count()} cores.",
        "",
        *markdown_hands(rows, rt),
        "",
    ]


def console_section(seconds: float) -> list[str]:
    """Console section: the viser console on a real engine with 0, 1 and 5 clients."""
    from bench.console import markdown, run_bench

    res = run_bench(seconds, 5)
    print("console:", res["phases"])
    return [
        f"## Console ({dt.date.today().isoformat()})",
        "",
        "The viser console (web_ui/console.py) in this process on a real engine subprocess, "
        f"{seconds:g} s per phase; clients are websocket connections speaking viser's protocol "
        "(the server's and the wire's cost, not a browser's rendering).",
        "",
        *markdown(res),
        "",
    ]


def faults_section(kills: int) -> list[str]:
    """Restart section (bench/faults.py): kill -9 -> first state at connected clients."""
    from bench.faults import bench_restart, markdown_restart

    res = bench_restart(kills)
    print("restart:", res)
    return [
        f"## Restart ({dt.date.today().isoformat()})",
        "",
        f"`teleimpedance serve --headless`, {res['kills']} rounds: the engine runs >= 5.5 s "
        "(back-off at its short delay), SIGKILL, then the time until a Zenoh client connected "
        "before the kill receives the new engine's first state, and until the console's "
        f"`/api/health` answers 200 (bench/faults.py). Load average at the end: "
        f"{res['loadavg']} on {os.cpu_count()} cores.",
        "",
        *markdown_restart(res),
        "",
    ]


def load_section(seconds: float, rt_priority: str = "auto") -> list[str]:
    """Under-load section (bench/load.py): RTF and lateness during floods (the engine with
    ``--rt-priority`` `rt_priority`)."""
    from bench.engine import scheduling_text
    from bench.load import bench_under_load, markdown_load, markdown_loop

    rows = bench_under_load(seconds, engine_args=("--rt-priority", rt_priority))
    sched = scheduling_text(rows[0]["scheduling"]) if rows else "n/a"
    print("under load:", rows)
    return [
        f"## Under load ({dt.date.today().isoformat()})",
        "",
        f"Engine + console process, {seconds:g} s per load from this process "
        "(bench/load.py); RTF over the phase and the engine's 2 s windows sampled every "
        "second; the share of the phase's ticks started > 1 ms and > 0.5 ms late (the engine's "
        "exact counters `timing.late_over_1ms` / `late_over_500us`: under 1 % over 1 ms is "
        "the phase's lateness p99 < 1 ms) and the highest window's p99 (one VM stall sets it). "
        f"Load average at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores.",
        f"Engine scheduling: {sched}.",
        "",
        *markdown_load(rows),
        "",
        "Where the loop thread's time went (last 2 s window of each load; bench/load.py):",
        "",
        *markdown_loop(rows),
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="teleimpedance bench", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--out", default="docs/benchmarks.md", help="markdown file to write")
    parser.add_argument("--steps", type=int, default=4000, help="steps per timing run")
    parser.add_argument(
        "--engine-seconds", type=float, default=30.0, help="real-time engine run [s] (0: skip)"
    )
    parser.add_argument(
        "--hand-seconds", type=float, default=10.0,
        help="real-time engine run per hand [s] (0: only the headless hand costs)",
    )  # fmt: skip
    parser.add_argument(
        "--console-seconds", type=float, default=8.0, help="console phase length [s] (0: skip)"
    )
    parser.add_argument(
        "--kills", type=int, default=5, help="engine kills of the restart benchmark (0: skip)"
    )
    parser.add_argument(
        "--load-seconds", type=float, default=10.0, help="under-load phase length [s] (0: skip)"
    )
    parser.add_argument(
        "--rt-priority", default="auto",
        help="--rt-priority of the Engine and Under-load sections' engines (default auto, as "
        "for a user; 0: normal scheduling)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    res = run(args.steps)
    for k, v in res.items():
        print(f"{k}: {v:.1f}" if isinstance(v, float) else f"{k}: {v}")
    sections = engine_sections(args.engine_seconds, args.rt_priority)
    sections += hands_section(args.hand_seconds, args.rt_priority)
    if args.console_seconds > 0:
        sections += console_section(args.console_seconds)
    if args.load_seconds > 0:
        sections += load_section(args.load_seconds, args.rt_priority)
    if args.kills > 0:
        sections += faults_section(args.kills)
    write_markdown(res, Path(args.out), sections)
    print(f"wrote {args.out}")
    return 0
