"""Per-tick profile of the real engine loop, in-process (docs/engine.md "Staggered periodic
jobs"): ``python -m bench.tickprofile [--seconds 12] [--rt-priority auto] [--json out.json]``.

An :class:`~server.engine_loop.Engine` on a loopback Zenoh endpoint, scheduled as
``server/engine.py`` schedules it (``--rt-priority auto`` by default: SCHED_FIFO 50 where
permitted, its spin, ``gc.freeze``, the 0.5 ms switch interval), runs for ``--seconds``; its
methods and those of its session are wrapped (on the instances, for this run only) to record,
for every tick:

* the lateness and the wall cost of the tick (the Pacer's own figures) and its CPU time
  (``time.thread_time`` of the loop thread, which the machine's load does not inflate: the
  number to judge a cost by on a loaded machine);
* the CPU time of each part of ``Session.tick`` (EMG update, watchdog, sensors, controller,
  arm supervisor and impedance, object monitor, MuJoCo steps with the transmission friction,
  accelerometers, haptics, watchers) and of each publish and timing stage.

It prints the percentiles of each, the mean CPU of a tick by its phase modulo 10 and 100
(a periodic job shows as one phase that costs more), and for every tick whose CPU exceeds
``--spike-us`` (800 us) the part that exceeded its own median the most; for the ticks more
than 1 ms late, the CPU and wall cost of the three ticks before each (``before_late``: a wall
cost far above the CPU is waiting — preemption, the GIL — not work). ``--load flood`` or
``--load blocks`` adds that phase of bench/load.py, sent by a separate process for the whole
run; ``--spin-us`` sets the pacer's spin (server/pacing.py). Each wrapper costs ~1-2 us of
``thread_time`` reads, so the absolute figures are ~30-40 us above an unwrapped loop's;
compare runs of this tool with each other.
"""

from __future__ import annotations

import argparse
import collections
import gc
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from bench.engine import free_port
from server import engine_loop
from server.engine_loop import Engine
from server.scheduling import cpu_budget, loop_spin, parse_rt_priority, schedule_loop
from server.session import Session
from wire.bus import BusConfig
from wire.commands import EmgActivations, ScenarioCommand

#: The parts timed inside ``Session.tick`` (not nested in each other).
SESSION_PARTS = (
    "emg_update", "watchdog", "read_sensors", "controller", "disturbances", "plant_step",
    "haptics", "watch_flags", "divergence",
)  # fmt: skip
#: Ticks of the start left out (warm-up: the first connections, caches).
WARMUP_TICKS = 2000


#: Columns recorded per tick besides the wrapped parts [s] (``tick``: the engine's counter).
TICK_COLUMNS = ("late", "cost", "cpu", "tick")
#: Streams whose publish is timed (``pub_<name>``) and the collector's generations (``gc<n>``).
STREAMS = ("state", "cuff", "vibro", "viz", "events")


class TickRecorder:
    """CPU time [s] per part of each tick, in a preallocated array: the recording allocates no
    objects the cyclic collector tracks (a list of dicts per tick would itself set off the
    collections it measures).

    Args:
        ticks: Most ticks recorded.
    """

    def __init__(self, ticks: int) -> None:
        self.keys: list[str] = [*TICK_COLUMNS, "encode"]
        self.keys += [f"pub_{n}" for n in STREAMS] + [f"gc{g}" for g in range(3)]
        self.parts: dict[str, float] = dict.fromkeys(self.keys, 0.0)
        self._ticks = ticks
        self.data = np.zeros((0, 0))
        self.n = 0

    def wrap(self, obj: Any, name: str, key: str) -> None:
        """Replace ``obj.name`` (a bound method) on the instance by a timed call adding its
        thread CPU time to part `key`."""
        f: Callable[..., Any] = getattr(obj, name)
        parts = self.parts
        parts[key] = 0.0
        self.keys.append(key)
        clock = time.thread_time

        def timed(*a: Any, **k: Any) -> Any:
            c0 = clock()
            try:
                return f(*a, **k)
            finally:
                parts[key] += clock() - c0

        setattr(obj, name, timed)

    def start(self) -> None:
        """Allocate the array (after the last :meth:`wrap`)."""
        self.data = np.zeros((self._ticks, len(self.keys)))

    def clear(self) -> None:
        parts = self.parts
        for k in self.keys:
            parts[k] = 0.0

    def commit(self) -> None:
        """Store the current tick's parts as a row (beyond the last row: dropped)."""
        if self.n < self._ticks:
            row, parts = self.data[self.n], self.parts
            for j, k in enumerate(self.keys):
                row[j] = parts[k]
        self.n += 1

    def columns(self, skip: int) -> dict[str, np.ndarray]:
        """Each column [s] (``tick`` as counted) from row `skip` on, with the derived parts
        ``mj_step`` (the plant's step less what it calls) and ``session_rest``."""
        n = min(self.n, self._ticks)
        col = {k: self.data[skip:n, j].copy() for j, k in enumerate(self.keys)}
        inner = ("arm_supervisor", "object_monitor", "friction", "accel_scan", "accel_sample")
        col["mj_step"] = col["plant_step"] - sum(col[k] for k in inner)
        col["session_rest"] = col["session_tick"] - sum(col[k] for k in SESSION_PARTS)
        return col


def instrument(eng: Engine, rec: TickRecorder) -> None:
    """Wrap the engine's and its session's methods (instances only) to fill `rec` per tick."""
    s = eng.session
    p = s.plant
    w = rec.wrap
    w(s, "tick", "session_tick")
    w(s.emg, "update", "emg_update")
    w(s.safety, "update", "watchdog")
    w(p, "read_sensors", "read_sensors")
    w(s.controller, "tick", "controller")
    w(s.disturbances, "step", "disturbances")
    w(p, "step", "plant_step")
    w(p.supervisor, "tick", "arm_supervisor")
    w(p.arm, "control", "arm_impedance")
    w(p.monitor, "update", "object_monitor")
    w(p.transmission, "apply_friction", "friction")
    w(p.accelerometers, "scan", "accel_scan")
    w(p.accelerometers, "sample", "accel_sample")
    w(s, "_haptics_step", "haptics")
    w(s, "_watch_flags", "watch_flags")
    w(s, "_check_divergence", "divergence")
    w(s, "vibro_block", "vibro_block")
    w(s, "snapshot", "snapshot")
    w(eng.bus, "publish", "put")
    w(eng.bus, "drain", "drain")
    for j in range(len(engine_loop.STATS_STAGES)):
        w(eng, f"_timing_stage{j}", f"timing_stage{j}")
    enc = engine_loop.encode

    def encode(body: Any) -> bytes:
        c0 = time.thread_time()
        out = enc(body)
        parts["encode"] += time.thread_time() - c0
        return out

    engine_loop.encode = encode  # type: ignore[assignment] # this process, for the profile
    pub = eng._publish
    parts = rec.parts
    pub_key = {n: f"pub_{n.split('/')[-1]}" for n in ("state", "haptics/cuff", "haptics/vibro",
                                                        "viz", "events")}  # fmt: skip

    def publish(name: str, body: dict[str, Any]) -> None:
        c0 = time.thread_time()
        pub(name, body)
        parts[pub_key[name]] += time.thread_time() - c0

    eng._publish = publish  # type: ignore[method-assign]
    pacer = eng.pacer
    wait, done = pacer.wait, pacer.done
    mark = [0.0]

    def timed_wait() -> float:
        late = wait()
        rec.clear()
        mark[0] = time.thread_time()
        return late

    def timed_done() -> None:
        cpu = time.thread_time() - mark[0]
        done()
        k = (pacer._i - 1) % len(pacer._late)
        parts["late"], parts["cost"] = float(pacer._late[k]), float(pacer._cost[k])
        parts["cpu"], parts["tick"] = cpu, float(eng.ticks)
        rec.commit()

    pacer.wait, pacer.done = timed_wait, timed_done  # type: ignore[method-assign]
    gc_t0 = [0.0]

    def on_gc(phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            gc_t0[0] = time.thread_time()
        else:
            parts[f"gc{info.get('generation', 0)}"] += time.thread_time() - gc_t0[0]

    gc.callbacks.append(on_gc)
    rec.start()


def profile(
    seconds: float,
    rt_priority: str = "auto",
    obj: str | None = "mug",
    load: str | None = None,
    spin_us: float | None = None,
    scene: str = "free",
    warmup: int = WARMUP_TICKS,
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Run an instrumented engine for `seconds` [s] in `scene` (``free``: the hand in the air;
    ``grasp``: bench/engine.py's grasp scene, the mug closed on and lifted first, headless),
    with a phase of bench/load.py (`load`: ``flood`` or ``blocks``, sent by a separate process,
    connected before the run starts, for the whole run); (per-tick columns [s] after the
    first `warmup` ticks, scheduling with the commands accepted and rejected and the
    object's state at the end)."""
    session = Session(obj, seed=0, clock=time.monotonic)
    if scene == "grasp":  # bench/engine.py's grasp scene: the mug closed on, lifted, held
        session.apply(ScenarioCommand(protocol="lift_and_hold"))
        for _ in range(int(3.2 / session.control_dt)):  # approach with the hand relaxed
            session.tick()
        session.apply(EmgActivations(fds=0.8, edc=0.2, source="synthetic"))
        for _ in range(int(1.3 / session.control_dt)):  # close on the mug
            session.tick()
        for _ in range(int(6.0 / session.control_dt)):  # and lift it, on sim time: the run
            if session.plant.object_status().lifted:  # below is timed by the wall clock,
                break  # which a slow host turns into less sim time
            session.tick()
    elif scene != "free":
        raise ValueError(f"scene must be 'free' or 'grasp', got {scene!r}")
    inst, ep = f"tickprof{os.getpid()}", f"tcp/127.0.0.1:{free_port()}"
    cfg = BusConfig(inst, listen=(ep,))
    eng = Engine(session, cfg)
    gen = None
    if load is not None:
        cmd = [sys.executable, "-m", "bench.load", "--generate", load, "--connect", ep,
               "--instance", inst, "--seconds", f"{seconds:g}"]  # fmt: skip
        gen = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
        assert gen.stdout is not None
        if gen.stdout.readline().strip() != "ready":  # connected (blocks until then)
            gen.kill()
            raise RuntimeError(f"the {load} generator did not start: {' '.join(cmd)}")
    sched = schedule_loop(parse_rt_priority(rt_priority), cpu_budget())
    eng.pacer.spin = min(loop_spin(sched.fifo, spin_us), eng.pacer.period)
    eng.scheduling = {**sched.as_dict(), "cpu": None}
    rec = TickRecorder(int(seconds * 1000) + 100)
    sys.setswitchinterval(0.0005)  # as server/engine.py
    gc.collect()
    gc.freeze()
    instrument(eng, rec)  # after the collect: its callback only sees the loop's collections
    try:
        eng.run(seconds)
    finally:
        eng.close()
        if gen is not None:
            gen.kill()
            gen.wait()
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    sched_out = {**eng.scheduling, "spin_us": eng.pacer.spin * 1e6}
    sched_out["commands"] = {"accepted": eng.accepted, "rejected": eng.rejected}
    st = session.plant.object_status()
    sched_out["object"] = {"lifted": st.lifted, "grip_force": session.plant.monitor.grip_force}
    return rec.columns(warmup), sched_out


def summary(columns: dict[str, np.ndarray], spike_us: float = 800.0) -> dict[str, Any]:
    """Percentiles [us] of each column, the mean CPU by phase, and the spikes' causes."""
    keys = sorted(set(columns) - {"tick"})
    col = {k: columns[k] * 1e6 for k in keys}
    pct = {
        k: {
            "p50": round(float(np.percentile(v, 50)), 1),
            "p99": round(float(np.percentile(v, 99)), 1),
            "p99.9": round(float(np.percentile(v, 99.9)), 1),
            "max": round(float(v.max()), 1),
            "mean": round(float(v.mean()), 1),
        }
        for k, v in col.items()
    }
    ticks = columns["tick"].astype(int)
    cpu = col["cpu"]
    by10 = [round(float(cpu[ticks % 10 == j].mean()), 1) for j in range(10)]
    by100 = np.array([cpu[ticks % 100 == j].mean() for j in range(100)])
    top100 = {int(j): round(float(by100[j]), 1) for j in np.argsort(by100)[::-1][:6]}
    periodic = {}  # part: (period, phase, mean there, mean elsewhere) for the clearest period
    for k in keys:
        if k in ("late", "cost", "cpu") or col[k].mean() < 2.0:
            continue
        best = None
        for n in (4, 8, 10, 20, 100):
            means = np.array([col[k][ticks % n == j].mean() for j in range(n)])
            j = int(np.argmax(means))
            rest = float(np.delete(means, j).mean())
            if best is None or means[j] - rest > best[2] - best[3] + 1.0:
                best = (n, j, round(float(means[j]), 1), round(rest, 1))
        periodic[k] = best
    worst_ticks = []
    for i in np.argsort(cpu)[::-1][:8]:
        ex = sorted(((col[k][i] - np.median(col[k]), k) for k in keys
                     if k not in ("late", "cost", "cpu")), reverse=True)[:4]  # fmt: skip
        worst_ticks.append(
            f"tick {int(ticks[i])} cpu {cpu[i]:.0f}: " + ", ".join(f"{k} +{e:.0f}" for e, k in ex)
        )
    med = {k: float(np.median(v)) for k, v in col.items()}
    parts = [k for k in keys if k not in ("late", "cost", "cpu", "session_tick", "plant_step")]
    causes: collections.Counter[str] = collections.Counter()
    spikes = np.nonzero(cpu > spike_us)[0]
    for i in spikes:
        excess = {k: col[k][i] - med[k] for k in parts}
        worst = max(excess, key=lambda k: excess[k])
        causes[f"{worst} (+{50 * round(excess[worst] / 50):.0f} us)"] += 1
    late, cost = col["late"], col["cost"]
    before_late = []  # what led to a tick > 1 ms late: the 3 ticks before it, (CPU, wall cost)
    for i in np.nonzero(late > 1000)[0][:10]:
        prev = range(max(i - 3, 0), i)
        before_late.append(
            f"tick {int(ticks[i])} late {late[i]:.0f}: "
            + ", ".join(f"cpu {cpu[j]:.0f} cost {cost[j]:.0f}" for j in prev)
        )
    return {
        "ticks": len(ticks),
        "percentiles_us": pct,
        "cpu_by_tick_mod_10_us": by10,
        "cpu_by_tick_mod_100_top_us": top100,
        "periodic_parts": periodic,
        "worst_ticks": worst_ticks,
        "late_over_0.5ms": int(np.sum(late > 500)),
        "late_over_1ms": int(np.sum(late > 1000)),
        "spikes": len(spikes),
        "spike_causes": dict(causes.most_common(12)),
        "before_late": before_late,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m bench.tickprofile", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--seconds", type=float, default=12.0, help="run length [s]")
    parser.add_argument("--rt-priority", default="auto", help="as the engine's (default auto)")
    parser.add_argument("--object", default="mug", help="initial object ('none': empty table)")
    parser.add_argument("--spike-us", type=float, default=800.0, help="CPU of a spike [us]")
    parser.add_argument("--json", help="also write the summary to this file")
    parser.add_argument(
        "--scene", default="free", choices=("free", "grasp"),
        help="grasp: the mug closed on and lifted first (bench/engine.py's grasp scene)",
    )  # fmt: skip
    parser.add_argument("--spin-us", type=float, help="the pacer's spin [us] (the engine's option)")
    parser.add_argument(
        "--load", choices=("flood", "blocks"), help="a load phase of bench/load.py, all along"
    )
    args = parser.parse_args(argv)
    if not 3.0 <= args.seconds <= 600.0:
        parser.error(f"--seconds must be in [3, 600] s, got {args.seconds:g}")
    obj = None if args.object == "none" else args.object
    columns, sched = profile(
        args.seconds, args.rt_priority, obj, args.load, args.spin_us, args.scene
    )
    out = summary(columns, args.spike_us)
    out["scheduling"] = sched
    out["loadavg"] = os.getloadavg()
    pct = out["percentiles_us"]
    print(f"scheduling {sched['policy']} (spin {sched['spin_us']:.0f} us), load {out['loadavg']}")
    print(f"{'part [us]':16s} {'p50':>8s} {'p99':>8s} {'p99.9':>8s} {'max':>8s} {'mean':>8s}")
    for k, v in sorted(pct.items(), key=lambda kv: -kv[1]["mean"]):
        cells = " ".join(f"{v[q]:8.1f}" for q in ("p50", "p99", "p99.9", "max", "mean"))
        print(f"{k:16s} {cells}")
    for k in ("ticks", "cpu_by_tick_mod_10_us", "cpu_by_tick_mod_100_top_us", "late_over_0.5ms",
              "periodic_parts", "worst_ticks",
              "late_over_1ms", "spikes", "spike_causes", "before_late"):  # fmt: skip
        print(f"{k}: {out[k]}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
