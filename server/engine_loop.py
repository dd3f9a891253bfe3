"""The engine's real-time loop: a paced session on the Zenoh bus (:class:`Engine`; the process
around it, start-up and scheduling, is ``server/engine.py``).

The engine is the single owner of the MuJoCo state. Each 1 ms tick it waits for its
deadline (``server/pacing.py``), drains the command rings (bounded per key), validates and
applies the commands, ticks the :class:`~server.session.Session`, and publishes:

=====================  ===========  ==================================================
key (under prefix)     rate         payload (docs/protocol.md)
=====================  ===========  ==================================================
``state``              100 Hz       snapshot + ``timing``
``haptics/cuff``       250 Hz       cuff force [N], pressure [kPa], current [A]
``haptics/vibro``      100 Hz       blocks of every 2 kHz vibration sample (4, 20) [V]
``viz``                50 Hz        ``qpos`` for a kinematic replica of the model
``events``             on change    phase, object, watchdog, reset, rejected, accepted
=====================  ===========  ==================================================

The periodic jobs (the streams above and the timing statistics) run at different phases of
their periods (:data:`PHASES`), so that no tick carries all of them: the heaviest tick sets
the lateness tail.

It never raises in the loop: bad commands become ``rejected`` events, a controller or
physics failure resets the scenario and publishes an event; :meth:`Engine.stop` ends it and
:meth:`Engine.close` finalises the recording.
"""

from __future__ import annotations

import datetime
import os
import re
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from controllers.registry import controller_names
from server.emg_block import decode_block
from server.engine_bus import EngineBus, Received
from server.loop_profile import PartCost, ThreadSched
from server.pacing import SPIN_S, Histogram, Pacer, window_percentiles
from server.recording import Recorder
from server.session import Session
from sim.hands import hand_names
from sim.objects import object_library, object_names
from sim.scene import build_xml
from sim.segments import SEGMENT_PARAMS
from wire.bus import BusConfig
from wire.commands import (
    HAPTICS_MODES,
    PROTOCOLS,
    RECORDING_NAME_PATTERN,
    CommandError,
    RecordCommand,
    ScenarioCommand,
    parse_command,
)
from wire.messages import message_schemas
from wire.protocol import (
    COMMANDS,
    CUFF_HZ,
    SCHEMA,
    STATE_HZ,
    VIBRO_BLOCK_HZ,
    VIZ_HZ,
    encode,
)

#: Most ``rejected`` events without an id published per second (the rest are counted as
#: suppressed); a rejection with an id is always published.
REJECTED_PER_S = 50
#: Timing statistics are recomputed every this many ticks.
STATS_EVERY = 100
#: ...in four stages, this many ticks after the "stats" phase: the window statistics (+ EMG
#: latency), the run-long histograms, the loop profile of the parts, the kernel counters (and
#: the switch to the new figures). At once they cost one tick ~0.8-1.1 ms on this VM, which made
#: every 100th tick late by ~1 ms: the lateness p99 of an idle engine under SCHED_FIFO
#: (docs/engine.md). Each stage tick (47, 55, 59, 67) is one that no other job uses (below).
STATS_STAGES = (0, 8, 12, 20)
#: Tick offset of each periodic job within its period, measured per job in CPU time
#: (``python -m bench.tickprofile``, docs/engine.md "Staggered periodic jobs"). ``haptics/cuff``
#: (every 4 ticks at 1) takes the odd ticks of each 20 in turn (1, 5, 9, 13, 17), so the dearer
#: 10-tick jobs take even ones: ``haptics/vibro`` 0, the ``state`` snapshot 2 (sent at the start
#: of tick 3, before that tick's commands are applied, so that every ``accepted`` event still
#: comes before the first state that shows its command), the session's object flags 4 and
#: MuJoCo warnings 8 (server/session.py), ``viz`` 6 of 20; the synthetic EMG block runs at 1
#: (its own 10-tick counter, from the first tick; it pauses while an external stream has
#: control). Free for the timing stages: 7, 15, 16 and 19 of each 20.
PHASES = {"state": 2, "cuff": 1, "vibro": 0, "viz": 6, "stats": 47}


#: Stems a ``cmd/record`` name may not have: the ``-r<n>`` parts of a restarted engine's
#: recording (server/recording_session.py would take the file for one of them).
RESERVED_STEM = re.compile(r"-r[0-9]+$")


def check_recordings_dir(path: str | Path | None, record: str | None = None) -> Path:
    """The directory of ``cmd/record`` recordings (absolute): `path`, else the `record`
    file's directory, else ``recordings/`` under the working directory; created when the
    first recording starts. ValueError if it exists and is not a directory."""
    if path is not None:
        d = Path(path)
    elif record:
        d = Path(record).parent
    else:
        d = Path("recordings")
    d = d.absolute()
    if d.exists() and not d.is_dir():
        raise ValueError(f"--recordings-dir: {d} exists and is not a directory")
    return d


class Engine:
    """A session paced to the wall clock and connected to the bus.

    Args:
        session: The session to run (owned by the engine's loop thread from now on).
        bus: Configuration of the engine's Zenoh session.
        record: Optional MCAP file to record into for the engine's life (``--record``).
        spin: Busy-wait before each deadline [s] (server/pacing.py).
        recordings_dir: Directory of recordings started by ``cmd/record`` (None: the
            ``record`` file's directory, else ``recordings/`` under the working directory).

    Raises:
        ValueError: `recordings_dir` exists and is not a directory.
    """

    def __init__(
        self,
        session: Session,
        bus: BusConfig,
        record: str | None = None,
        spin: float = SPIN_S,
        recordings_dir: str | Path | None = None,
    ) -> None:
        self.session = session
        self.instance = bus.instance
        self.recordings_dir = check_recordings_dir(recordings_dir, record)
        #: The recorder was started by ``cmd/record`` (else by ``--record``, or none).
        self._ui_recording = False
        self._info_cache = self._build_info()
        self.bus = EngineBus(bus, lambda: self._info_cache)
        self.recorder = Recorder(record, {"instance": bus.instance}) if record else None
        self.keys = self.bus.keys
        ctrl = session.control_dt
        self.pacer = Pacer(ctrl, spin=min(spin, ctrl))  # at most the whole period
        every = {
            "state": max(1, round(1.0 / (STATE_HZ * ctrl))),
            "cuff": max(1, round(1.0 / (CUFF_HZ * ctrl))),
            "vibro": max(1, round(1.0 / (VIBRO_BLOCK_HZ * ctrl))),
            "viz": max(1, round(1.0 / (VIZ_HZ * ctrl))),
            "stats": STATS_EVERY,
        }
        #: (period, phase) in ticks of each periodic job.
        self._every = {k: (n, PHASES[k] % n) for k, n in every.items()}
        self._vibro: list[np.ndarray] = []
        self._timing: dict[str, Any] = {}
        self._timing_next: dict[str, Any] = {}  # being built by the stages
        #: Tick offset after the "stats" phase -> the name of the ``timing`` stage run then
        #: (looked up on the instance at each call, so bench/tickprofile.py can wrap it).
        self._timing_stages = {off: f"_timing_stage{i}" for i, off in enumerate(STATS_STAGES)}
        self._state_out: dict[str, Any] | None = None  # snapshot to send at the next tick
        self._latency = np.zeros(2000)
        self._n_latency = 0
        self.run_latency = Histogram()
        #: Cost of each part of the tick and the loop thread's scheduling (``timing.loop``).
        self.parts = PartCost(len(self._latency))
        self.sched = ThreadSched(len(self._latency) // STATS_EVERY + 1)
        self._rejected_window = (0.0, 0)
        self.suppressed = 0
        self.rejected = 0
        self.accepted = 0
        self.ticks = 0
        self._stop = threading.Event()
        self._t_start = time.monotonic()
        self._seq = {"state": 0, "cuff": 0, "vibro": 0, "viz": 0, "events": 0}
        #: How the loop thread is scheduled, and why (``timing.scheduling`` and the
        #: ``engine_started`` event; set by server/engine.py).
        self.scheduling: dict[str, Any] = {"policy": "normal", "cpu": None}

    # ------------------------------------------------------------------ info
    def _build_info(self) -> dict[str, Any]:
        s = self.session
        m = s.plant.model
        keys = BusConfig(self.instance).keys
        return {
            "schema": SCHEMA,
            "instance": self.instance,
            "pid": os.getpid(),
            "model": {
                "object": s.object_name,
                "nq": int(m.nq),
                "nv": int(m.nv),
                "nbody": int(m.nbody),
                "timestep": s.plant.dt,
                "control_period": s.control_dt,
                "current_limit": float(s.plant.motor.current_limit),
                "motors": list(s.hand.motor_names),
                "xml": build_xml(s.plant.config),
            },
            "hand": s.hand.as_dict(s.plant),
            "hands": list(hand_names()),
            "controller": {
                **s.controller_spec.as_dict(),
                "haptics_modes": list(HAPTICS_MODES),
            },
            "controllers": list(controller_names()),
            "objects": ["none", *object_names()],
            "object_library": object_library(),
            "protocols": {k: [seg for seg, _ in v] for k, v in PROTOCOLS.items()},
            "segments": {
                name: {
                    p: {"default": d, "min": lo, "max": hi, "unit": u}
                    for p, (d, lo, hi, u) in spec.items()
                }
                for name, spec in SEGMENT_PARAMS.items()
            },  # fmt: skip
            "watchdog": {
                "timeout": s.watchdog.timeout,
                "ramp": s.watchdog.ramp,
                "action": s.watchdog.action,
            },
            "rates_hz": {
                "control": 1.0 / s.control_dt,
                "physics": 1.0 / s.plant.dt,
                "state": STATE_HZ,
                "haptics/cuff": CUFF_HZ,
                "haptics/vibro": VIBRO_BLOCK_HZ,
                "viz": VIZ_HZ,
            },
            "recording": {"dir": str(self.recordings_dir)},
            "keys": {
                **keys.published(),
                "info": keys.info,
                "alive": keys.alive,
                **{f"cmd/{c}": keys.cmd(c) for c in COMMANDS},
            },
            "schemas": message_schemas(),
        }

    # ------------------------------------------------------------------ publishing
    def _publish(self, name: str, body: dict[str, Any]) -> None:
        seq_key = name.split("/")[-1]
        body.setdefault("schema", SCHEMA)
        body.setdefault("t", round(self.session.time, 6))
        body["seq"] = self._seq[seq_key]
        self._seq[seq_key] += 1
        payload = encode(body)
        self.bus.publish(name, payload)
        if self.recorder is not None:
            self.recorder.record(name, payload, self.session.time)

    def _publish_event(self, event: dict[str, Any]) -> None:
        self._publish("events", event)

    def _reject(self, r: Received, err: CommandError, ident: str | None = None) -> None:
        self.rejected += 1
        if self.recorder is not None:
            self.recorder.record_command(
                r.command, r.payload, self.session.time, False, err.as_dict()
            )
        now = time.monotonic()
        t0, n = self._rejected_window
        if now - t0 >= 1.0:
            t0, n = now, 0
        # a rejection with an id is always published: someone waits for it (the REST API
        # answers 504 otherwise); the intake per tick bounds how many there can be
        if n >= REJECTED_PER_S and ident is None:
            self.suppressed += 1
            self._rejected_window = (t0, n)
            return
        self._rejected_window = (t0, n + 1)
        self._publish_event(
            {
                "type": "rejected",
                "key": self.keys.cmd(r.command),
                "command": r.command,
                "field": err.field,
                "reason": err.reason,
                "id": ident,
                "suppressed": self.suppressed,
            }
        )

    def _handle(self, r: Received) -> None:
        """Validate and apply one command; never raises."""
        if r.command == "emg" and self._fast_block(r):
            return
        ident = None
        try:
            cmd = parse_command(r.command, r.payload)
            ident = cmd.id
            if isinstance(cmd, RecordCommand):
                self._record(cmd)
            else:
                self.session.apply(cmd)
        except CommandError as err:
            self._reject(r, err, ident or err.ident)
            return
        except Exception as exc:  # noqa: BLE001 - the loop must survive anything
            self._reject(r, CommandError(r.command, "", f"internal error: {exc!r}"), ident)
            return
        self.accepted += 1
        if self.recorder is not None:
            self.recorder.record_command(r.command, r.payload, self.session.time, True)
        if ident is not None:
            self._publish_event({"type": "accepted", "command": r.command, "id": ident})
        if isinstance(cmd, ScenarioCommand) and (
            cmd.object is not None or cmd.hand is not None or cmd.controller is not None
        ):
            self._info_cache = self._build_info()
            self.pacer.reanchor()  # the plant rebuild is a deliberate pause, not a stall

    def _fast_block(self, r: Received) -> bool:
        """Apply `r` if it is a plainly valid raw EMG block (server/emg_block.py: the same
        samples, stamp and id as the schema's path, 25-35 % less CPU for 400 samples); False
        leaves it to :meth:`_handle`'s schema path (which names what is wrong)."""
        blk = decode_block(r.payload)
        if blk is None:
            return False
        s = self.session
        try:
            s.emg.external_block(blk.raw, s.plant.time, blk.stamp)
        except Exception as exc:  # noqa: BLE001 - the loop must survive anything
            err = CommandError("emg", "", f"internal error: {exc!r}")
            self._reject(r, err, blk.id)
            return True
        self.accepted += 1
        if self.recorder is not None:
            self.recorder.record_command(r.command, r.payload, s.time, True)
        if blk.id is not None:
            self._publish_event({"type": "accepted", "command": r.command, "id": blk.id})
        return True

    # ------------------------------------------------------------------ recording
    def _record(self, cmd: RecordCommand) -> None:
        """Start or stop a UI recording (``cmd/record``); CommandError naming ``action`` or
        ``name`` when it cannot."""
        rec = self.recorder
        if cmd.action == "start":
            if rec is not None:
                how = "cmd/record" if self._ui_recording else "--record (for the engine's life)"
                raise CommandError(
                    "record", "action", f"already recording to {rec.path} ({how}); stop it first"
                )
            path = self._recording_path(cmd.name)
            try:
                self.recorder = Recorder(path, {"instance": self.instance, "by": "cmd/record"})
            except OSError as exc:
                raise CommandError("record", "name", f"cannot write {path}: {exc}") from None
            self._ui_recording = True
            self._publish_event({"type": "recording_started", "path": str(path)})
        else:
            if cmd.name is not None:
                raise CommandError("record", "name", "only with action start")
            if rec is None:
                raise CommandError("record", "action", "not recording; start one first")
            if not self._ui_recording:
                raise CommandError(
                    "record", "action", f"{rec.path} is the --record recording of the "
                    "engine's life; only a cmd/record recording can be stopped",
                )  # fmt: skip
            self.recorder, self._ui_recording = None, False
            rec.close()
            self.pacer.reanchor()  # finalising the file is a deliberate pause, not a stall
            self._publish_event(
                {"type": "recording_stopped", "path": str(rec.path), "written": rec.written,
                 "bytes": rec.size}
            )  # fmt: skip

    def _recording_path(self, name: str | None) -> Path:
        """``recordings_dir/<name>.mcap`` (a new timestamped stem for None); CommandError
        naming ``name`` if it is taken or reserved."""
        d = self.recordings_dir
        if name is None:
            stem = datetime.datetime.now().strftime("rec-%Y%m%d-%H%M%S")
            n, base = 1, stem
            while (d / f"{stem}.mcap").exists():
                stem, n = f"{base}-{n}", n + 1
            return d / f"{stem}.mcap"
        if RESERVED_STEM.search(name):
            raise CommandError(
                "record", "name", f"{name!r}: a stem ending in -r<n> is reserved for the parts "
                f"of a restarted engine's recording; allowed {RECORDING_NAME_PATTERN} otherwise",
            )  # fmt: skip
        path = d / f"{name}.mcap"
        if path.exists():
            raise CommandError("record", "name", f"{path} exists; choose another name")
        return path

    # ------------------------------------------------------------------ loop
    def stop(self) -> None:
        self._stop.set()

    def timing(self) -> dict[str, Any]:
        """Timing statistics and counters (the ``timing`` field of ``state``)."""
        return dict(self._timing)

    def run_stats(self) -> dict[str, float]:
        """Percentiles [ms] over the whole run (histograms with 10 us bins)."""
        p = self.pacer
        l50, l99, l999 = p.run_lateness.percentiles((50, 99, 99.9))
        c50, c99 = p.run_cost.percentiles((50, 99))
        out = {
            "lateness_p50_ms": l50 * 1e3,
            "lateness_p99_ms": l99 * 1e3,
            "lateness_p999_ms": l999 * 1e3,
            "tick_cost_p50_ms": c50 * 1e3,
            "tick_cost_p99_ms": c99 * 1e3,
        }
        if self.run_latency.n:
            e50, e99 = self.run_latency.percentiles((50, 99))
            out["emg_latency_p50_ms"] = e50 * 1e3
            out["emg_latency_p99_ms"] = e99 * 1e3
        return {k: round(v, 3) for k, v in out.items()}

    def _timing_stage0(self) -> None:
        st: dict[str, Any] = dict(self.pacer.stats().as_dict())
        n = min(self._n_latency, len(self._latency))
        if n:
            p50, p99 = window_percentiles(self._latency[:n], (50, 99))
            st["emg_latency_p50_ms"] = round(p50 * 1e3, 4)
            st["emg_latency_p99_ms"] = round(p99 * 1e3, 4)
            st["emg_latency_n"] = int(self._n_latency)
        st["uptime_s"] = round(time.monotonic() - self._t_start, 3)
        self._timing_next = st

    def _timing_stage1(self) -> None:
        self._timing_next["run"] = self.run_stats()

    def _timing_stage2(self) -> None:
        self._timing_next["loop"] = self.parts.as_dict()

    def _timing_stage3(self) -> None:
        st = self._timing_next
        st["rejected"] = self.rejected
        st["accepted"] = self.accepted
        st["scheduling"] = {**self.scheduling, "spin_us": round(self.pacer.spin * 1e6, 1)}
        self.sched.sample()
        loop = dict(st.get("loop") or {})  # the parts' costs of stage 2
        loop.update(self.sched.as_dict())
        st["loop"] = loop
        if self.recorder is not None:
            gap = self.recorder.take_gap()
            if gap is not None:  # this engine continues a session a dead one recorded
                self._publish_event({"type": "recording_gap", **gap})
            st["recording"] = {
                "path": str(self.recorder.path),
                "written": self.recorder.written,
                "dropped": self.recorder.dropped,
                "bytes": self.recorder.size,
            }
        self._timing = st

    def run(self, duration: float | None = None) -> None:
        """Run until :meth:`stop` (or `duration` [s] of wall time)."""
        s = self.session
        t_end = None if duration is None else time.monotonic() + duration
        every = self._every
        sched = {**self.scheduling, "spin_us": round(self.pacer.spin * 1e6, 1)}
        self._publish_event({"type": "engine_started", "pid": os.getpid(), "scheduling": sched})
        self.pacer.reanchor()
        while not self._stop.is_set():
            self.pacer.wait()
            t0 = time.perf_counter()
            if self._state_out is not None:  # the snapshot of the last tick
                self._publish("state", self._state_out)
                self._state_out = None
            ti = time.perf_counter()
            cpu = 0.0
            received = self.bus.drain()
            if received:
                c0 = time.thread_time()
                for r in received:
                    self._handle(r)
                cpu = time.thread_time() - c0
            t1 = time.perf_counter()
            try:
                s.tick()
            except Exception as exc:  # noqa: BLE001
                s.event("engine_error", reason=repr(exc))
                try:
                    s.reset("engine error")
                except Exception:  # noqa: BLE001
                    pass
            t2 = time.perf_counter()
            stamp = s.emg_stamp
            if stamp is not None:
                lat = time.perf_counter() - stamp
                self._latency[self._n_latency % len(self._latency)] = lat
                self._n_latency += 1
                self.run_latency.add(lat)
            self.ticks += 1
            k = self.ticks
            block = s.vibro_block()
            if block is not None:
                self._vibro.append(block)
            n, ph = every["cuff"]
            if k % n == ph:
                self._publish("haptics/cuff", s.cuff())
            n, ph = every["vibro"]
            if k % n == ph and self._vibro:
                data = np.concatenate(self._vibro, axis=1)
                self._vibro.clear()
                self._publish(
                    "haptics/vibro",
                    {"fs": 1.0 / s.plant.dt, "volts": np.round(data, 5).tolist()},
                )
            n, ph = every["viz"]
            if k % n == ph:
                self._publish("viz", s.viz())
            n, ph = every["stats"]
            stage = self._timing_stages.get((k - ph) % n)
            if stage is not None:  # the last one publishes the new figures
                getattr(self, stage)()
            n, ph = every["state"]
            if k % n == ph:  # sent at the start of the next tick (PHASES)
                snap = s.snapshot()
                snap["timing"] = self._timing
                snap["instance"] = self.instance
                self._state_out = snap
            for ev in s.pop_events():
                self._publish_event(ev)
            self.parts.add(t1 - ti, t2 - t1, time.perf_counter() - t2 + (ti - t0), cpu)
            self.pacer.done()
            if t_end is not None and time.monotonic() >= t_end:
                break

    def close(self) -> None:
        """Undeclare the bus entities and finalise the recording."""
        try:
            self._publish_event({"type": "engine_stopping", "pid": os.getpid()})
        except Exception:  # noqa: BLE001
            pass
        try:
            self.bus.close()
        finally:
            self.sched.close()
            if self.recorder is not None:
                self.recorder.close()
