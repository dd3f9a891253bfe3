"""Where the loop thread's time goes (``state.timing.loop``, docs/engine.md "Under load").

Two cheap in-process measurements, both read by the loop thread itself:

* :class:`PartCost` — the wall time [s] of each part of a tick (``intake``: drain, validate
  and apply the commands; ``tick``: ``Session.tick``; ``publish``: the streams and events
  due, with the ``state`` snapshot of the tick before, sent before the intake), over the
  same 2000-tick window as the other timing statistics (four ``perf_counter`` reads per
  tick, ~0.5 us), and the loop thread's CPU time of the intake
  (read only in ticks that have commands: ``thread_time`` costs ~1-2 us), which a preemption
  does not inflate: the load-insensitive cost of a load;
* :class:`ThreadSched` — what the kernel did to the loop thread: its CPU time, the time it
  waited on a run queue while runnable (preempted by another thread or process: the
  machine's load) and its context switches, voluntary (it blocked: in a spinning loop that
  means waiting for the GIL) and involuntary (preempted), from
  ``/proc/thread-self/schedstat`` and ``/proc/thread-self/status`` (Linux; elsewhere
  absent), per second of wall time over the same window.
"""

from __future__ import annotations

import collections
import os
import threading
import time

import numpy as np

from server.pacing import window_percentiles

#: The parts of a tick, in order.
PARTS = ("intake", "tick", "publish")


class PartCost:
    """Cost of each part of the last `window` ticks [s].

    Args:
        window: Ticks kept (the timing window, 2000 = 2 s).
    """

    def __init__(self, window: int = 2000) -> None:
        #: One row per part (and the intake's CPU time), one column per tick: rows are
        #: contiguous, so the statistics are four 1-D sorts (~60 us in all, against ~350 us
        #: for ``np.percentile``/``mean``/``max`` along the first axis of a (2000, 4) array).
        self._cost = np.zeros((len(PARTS) + 1, window))
        self._i = 0

    def add(self, intake: float, tick: float, publish: float, intake_cpu: float = 0.0) -> None:
        """One tick's part costs [s] (wall time) and its intake's CPU time [s]."""
        k = self._i % self._cost.shape[1]
        c = self._cost
        c[0, k], c[1, k], c[2, k], c[3, k] = intake, tick, publish, intake_cpu
        self._i += 1

    def as_dict(self) -> dict[str, dict[str, float]]:
        """``{part: {"mean_us", "p50_us", "p99_us", "max_us"}}`` over the window (empty
        before the first tick); ``intake`` also has ``cpu_mean_us`` (CPU time per tick) and
        ``cpu_max_us``."""
        n = min(self._i, self._cost.shape[1])
        if n == 0:
            return {}
        out: dict[str, dict[str, float]] = {}
        for j, p in enumerate(PARTS):
            row = self._cost[j, :n]
            p50, p99 = window_percentiles(row, (50, 99))
            out[p] = {
                "mean_us": round(float(row.mean()) * 1e6, 1),
                "p50_us": round(p50 * 1e6, 1),
                "p99_us": round(p99 * 1e6, 1),
                "max_us": round(float(row.max()) * 1e6, 1),
            }
        cpu = self._cost[3, :n]
        out["intake"]["cpu_mean_us"] = round(float(cpu.mean()) * 1e6, 1)
        out["intake"]["cpu_max_us"] = round(float(cpu.max()) * 1e6, 1)
        return out


def _read(fd: int) -> str:
    return os.pread(fd, 4096, 0).decode("ascii", "replace")


class ThreadSched:
    """Kernel scheduling counters of the calling thread, as rates over a window of samples.

    Create and :meth:`sample` it on the thread to watch (the loop thread). Without
    ``/proc/thread-self`` (not Linux) :meth:`as_dict` is empty.

    Args:
        samples: Samples kept; rates are taken between the oldest and the newest.
    """

    def __init__(self, samples: int = 21) -> None:
        self._hist: collections.deque[tuple[float, ...]] = collections.deque(maxlen=samples)
        self._fds: tuple[int, int] | None = None
        self._tid = 0

    def _open(self) -> tuple[int, int] | None:
        tid = threading.get_native_id()
        if self._fds is not None and tid == self._tid:
            return self._fds
        self.close()
        try:
            fds = (
                os.open(f"/proc/self/task/{tid}/schedstat", os.O_RDONLY),
                os.open(f"/proc/self/task/{tid}/status", os.O_RDONLY),
            )
        except OSError:
            return None
        self._fds, self._tid = fds, tid
        self._hist.clear()
        return fds

    def sample(self) -> None:
        """Take one sample (call it periodically, e.g. every 100 ticks)."""
        fds = self._open()
        if fds is None:
            return
        try:
            cpu_ns, wait_ns, _ = (int(x) for x in _read(fds[0]).split()[:3])
            vol = invol = 0
            for line in _read(fds[1]).splitlines():
                if line.startswith("voluntary_ctxt_switches:"):
                    vol = int(line.split()[1])
                elif line.startswith("nonvoluntary_ctxt_switches:"):
                    invol = int(line.split()[1])
        except (OSError, ValueError):
            return
        proc_cpu = sum(os.times()[:2])  # the whole process: user + system [s]
        self._hist.append((time.monotonic(), cpu_ns * 1e-9, wait_ns * 1e-9, vol, invol, proc_cpu))

    def as_dict(self) -> dict[str, float]:
        """Rates between the oldest and newest sample: ``cpu`` (loop thread CPU time per
        wall second, 1 = a whole core), ``runqueue_ms_per_s`` (time runnable but waiting for
        a CPU), ``voluntary_per_s``, ``involuntary_per_s`` (context switches) and
        ``other_threads_cpu`` (CPU of the process's other threads per wall second)."""
        if len(self._hist) < 2:
            return {}
        a, b = self._hist[0], self._hist[-1]
        wall = b[0] - a[0]
        if wall <= 0:
            return {}
        cpu = (b[1] - a[1]) / wall
        return {
            "cpu": round(cpu, 3),
            "runqueue_ms_per_s": round((b[2] - a[2]) / wall * 1e3, 2),
            "voluntary_per_s": round((b[3] - a[3]) / wall, 1),
            "involuntary_per_s": round((b[4] - a[4]) / wall, 1),
            "other_threads_cpu": round(max(0.0, (b[5] - a[5]) / wall - cpu), 3),
        }

    def close(self) -> None:
        if self._fds is not None:
            for fd in self._fds:
                os.close(fd)
            self._fds = None
