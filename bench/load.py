"""Real time under load (issue 13), for ``make bench``.

An engine subprocess with a console process attached (``serve --headless --no-engine``), and
in this process one load generator per phase, each for ``seconds``:

* ``idle`` — no load (the baseline);
* ``malformed flood`` — 1000 malformed messages/s over Zenoh, alternating ``cmd/emg`` and
  ``cmd/disturbance`` (10 000 in 10 s);
* ``400-sample blocks at 1 kHz`` — schema-valid raw EMG blocks of the largest size
  (``MAX_EMG_BLOCK``), 200x the real 2 kHz sample rate;
* ``3 REST clients`` — three threads, each ``PUT /api/emg`` at 200 requests/s (600/s).

The engine's 2 s windows (``state.timing``: RTF and lateness p99 of the last 2000 ticks) are
sampled every second of each phase (the first 2 s of a phase are left out so that every
window lies inside it; phases under 3 s have none: n/a); reported: the phase's RTF
(simulation over wall time), the lowest window RTF and the highest window lateness p99.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import httpx

from bench.engine import ROOT, free_port, stop_process
from wire.bus import BusClient, BusConfig
from wire.commands import MAX_EMG_BLOCK

#: Goals under load (issue 13).
RTF_GOAL = 0.999
LATENESS_P99_GOAL_MS = 1.0


def _paced(hz: float, seconds: float, send: Callable[[int], None], spin: bool = True) -> int:
    """Call ``send(i)`` at `hz` for `seconds` (hybrid sleep/spin; `spin` False: sleep only,
    for several sending threads, which would hold the GIL for each other while spinning);
    returns the count sent."""
    period = 1.0 / hz
    t_next = time.perf_counter()
    t_end = t_next + seconds
    i = 0
    while True:
        now = time.perf_counter()
        if now >= t_end:
            return i
        if not spin:
            if t_next > now:
                time.sleep(t_next - now)
        else:
            if t_next - now > 300e-6:
                time.sleep(t_next - now - 200e-6)
            while time.perf_counter() < t_next:
                pass
        send(i)
        i += 1
        t_next += period
        if time.perf_counter() > t_next + 20 * period:  # fell behind: do not burst
            t_next = time.perf_counter() + period


def _idle(seconds: float) -> int:
    time.sleep(seconds)
    return 0


def _rest_clients(url: str, seconds: float, clients: int = 3, hz: float = 200.0) -> int:
    done = [0] * clients

    def run(k: int) -> None:
        with httpx.Client(timeout=5.0) as h:
            body = {"fds": 0.3, "edc": 0.1, "source": "synthetic"}

            def send(i: int) -> None:
                try:
                    h.put(url + "/api/emg", json=body)
                    done[k] += 1
                except httpx.HTTPError:
                    pass

            _paced(hz, seconds, send, spin=False)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return sum(done)


def bench_under_load(seconds: float = 10.0) -> list[dict[str, Any]]:
    """One row per phase: name, sent/s, RTF over the phase, window RTF min, lateness p99 max."""
    zport, hport = free_port(), free_port()
    inst = f"load{os.getpid()}"
    ep = f"tcp/127.0.0.1:{zport}"
    py = sys.executable
    engine = subprocess.Popen(
        [py, "-m", "server.engine", "--instance", inst, "--listen", ep], cwd=ROOT
    )
    console = None
    client = BusClient(BusConfig(inst, connect=(ep,)))
    url = f"http://127.0.0.1:{hport}"
    rows = []
    try:
        t_end = time.monotonic() + 60
        while client.state() is None and time.monotonic() < t_end:
            time.sleep(0.05)
        if client.state() is None:
            raise RuntimeError("engine did not start")
        console = subprocess.Popen(
            [py, "-m", "launcher.supervisor", "--headless", "--no-engine", "--instance", inst,
             "--connect", ep, "--port", str(hport)],
            cwd=ROOT, stdout=subprocess.DEVNULL,
        )  # fmt: skip
        t_end = time.monotonic() + 60
        while time.monotonic() < t_end:
            try:
                if httpx.get(url + "/api/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        time.sleep(3.0)  # past the engine's warm-up

        block = {"fs": 2000, "fds": [0.01] * MAX_EMG_BLOCK, "edc": [0.01] * MAX_EMG_BLOCK}
        malformed = b'{"kind": 1, "fds": "x"}'
        phases: list[tuple[str, Callable[[float], int]]] = [
            ("idle", _idle),
            (
                "malformed flood (1000/s on cmd/emg + cmd/disturbance)",
                lambda s: _paced(
                    1000.0, s, lambda i: client.put("emg" if i % 2 else "disturbance", malformed)
                ),
            ),
            (
                f"{MAX_EMG_BLOCK}-sample raw EMG blocks at 1 kHz",
                lambda s: _paced(1000.0, s, lambda i: client.put("emg", block)),
            ),
            ("3 REST clients, 200 req/s each", lambda s: _rest_clients(url, s)),
        ]
        for name, load in phases:
            windows: list[dict[str, Any]] = []
            stop = threading.Event()

            def sample(stop: threading.Event = stop, windows: list[Any] = windows) -> None:
                if stop.wait(2.0):
                    return
                while not stop.wait(1.0):
                    s = client.state()
                    if s is not None and "rtf" in s["timing"]:
                        windows.append(s["timing"])

            sampler = threading.Thread(target=sample)
            s0, w0 = client.state(), time.monotonic()
            sampler.start()
            sent = load(seconds)
            stop.set()
            sampler.join()
            s1, w1 = client.state(), time.monotonic()
            assert s0 is not None and s1 is not None
            rows.append(
                {
                    "phase": name,
                    "sent_per_s": round(sent / (w1 - w0), 1),
                    "rtf": round((s1["t"] - s0["t"]) / (w1 - w0), 4),
                    "rtf_window_min": min((w["rtf"] for w in windows), default=None),
                    "lateness_p99_max_ms": max(
                        (w["lateness_p99_ms"] for w in windows), default=None
                    ),
                    "rejected": s1["timing"]["rejected"] - s0["timing"]["rejected"],
                    "alive": engine.poll() is None,
                }
            )
            time.sleep(2.0)  # let the windows forget this phase
    finally:
        if console is not None:
            stop_process(console)
        client.close()
        stop_process(engine)
    return rows


def markdown_load(rows: list[dict[str, Any]]) -> list[str]:
    out = [
        f"| load | sent/s | RTF [>= {RTF_GOAL}] | lowest 2 s window RTF | highest window "
        f"lateness p99 [< {LATENESS_P99_GOAL_MS:g} ms] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        win = "n/a" if r["rtf_window_min"] is None else r["rtf_window_min"]
        late = "n/a" if r["lateness_p99_max_ms"] is None else f"{r['lateness_p99_max_ms']} ms"
        out.append(f"| {r['phase']} | {r['sent_per_s']} | {r['rtf']} | {win} | {late} |")
    return out
