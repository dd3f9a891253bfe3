"""Fault benchmarks (issue 13), for ``make bench``.

**Restart as connected clients see it.** ``teleimpedance serve --headless`` (supervised
engine, REST API) on free loopback ports and, in this process, a Zenoh client connected
before the first kill. Each round waits until the engine's loop has run
``BACKOFF_RESET_S`` + 0.5 s (so the supervisor's back-off is at its short delay), kills the
engine with SIGKILL and measures the wall time until (a) this client receives the first
``state`` of the new engine (its ``seq`` restarts at 0) and (b) the console's
``GET /api/health`` answers 200 again.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Any

import httpx
import numpy as np

from bench.engine import ROOT, free_port, stop_process
from launcher.supervisor import BACKOFF_RESET_S
from wire.bus import BusClient, BusConfig

#: Goal: a restarted engine is seen by connected clients within this [s] of the kill.
RESTART_GOAL_S = 2.0


def _wait(pred: Any, timeout: float, poll: float = 0.002) -> float | None:
    """Monotonic time at which `pred()` first held, or None after `timeout` [s]."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return time.monotonic()
        time.sleep(poll)
    return None


def _health_ok(url: str) -> bool:
    try:
        return httpx.get(url, timeout=0.5).status_code == 200
    except httpx.HTTPError:
        return False


def bench_restart(kills: int = 5) -> dict[str, Any]:
    """`kills` rounds of kill -9 -> first state at an already connected client [s]."""
    zport, hport = free_port(), free_port()
    inst = f"restart{os.getpid()}"
    ep = f"tcp/127.0.0.1:{zport}"
    serve = subprocess.Popen(
        [sys.executable, "-m", "launcher.supervisor", "--headless", "--instance", inst,
         "--listen", ep, "--port", str(hport)],
        cwd=ROOT, stdout=subprocess.DEVNULL,
    )  # fmt: skip
    client = BusClient(BusConfig(inst, connect=(ep,)))
    health = f"http://127.0.0.1:{hport}/api/health"
    to_state: list[float] = []
    to_health: list[float] = []
    try:
        for _ in range(kills):

            def ran_enough() -> bool:
                s = client.state(max_age=0.2)
                return s is not None and s["timing"].get("uptime_s", 0.0) >= BACKOFF_RESET_S + 0.5

            if _wait(ran_enough, 90, poll=0.05) is None:
                raise RuntimeError("engine did not come up (or did not run 5 s)")
            info = client.info()
            if info is None:
                raise RuntimeError("engine did not answer info")
            got = client.latest("state")
            assert got is not None
            seq = got[1]["seq"]
            os.kill(int(info["pid"]), signal.SIGKILL)
            t_kill = time.monotonic()

            def new_state(seq: int = seq, t_kill: float = t_kill) -> bool:
                latest = client.latest("state")
                return latest is not None and latest[1]["seq"] < seq and latest[0] > t_kill

            if _wait(new_state, 60) is None:
                raise RuntimeError("no state from a restarted engine within 60 s")
            latest = client.latest("state")
            assert latest is not None
            to_state.append(latest[0] - t_kill)
            t_ok = _wait(lambda: _health_ok(health), 60, poll=0.01)
            if t_ok is None:
                raise RuntimeError("REST health did not recover within 60 s")
            to_health.append(t_ok - t_kill)
    finally:
        client.close()
        stop_process(serve)
    st, he = np.array(to_state), np.array(to_health)
    return {
        "kills": kills,
        "state_p50_s": round(float(np.median(st)), 3),
        "state_max_s": round(float(st.max()), 3),
        "health_p50_s": round(float(np.median(he)), 3),
        "health_max_s": round(float(he.max()), 3),
        "state_s": [round(float(x), 3) for x in st],
        "loadavg": round(os.getloadavg()[0], 2),
    }


def markdown_restart(res: dict[str, Any]) -> list[str]:
    return [
        "| quantity [goal] | p50 | max |",
        "|---|---|---|",
        f"| kill -9 -> first state at a connected Zenoh client [<= {RESTART_GOAL_S:g} s] | "
        f"{res['state_p50_s']} s | {res['state_max_s']} s |",
        f"| kill -9 -> `GET /api/health` 200 again (console's REST API) | "
        f"{res['health_p50_s']} s | {res['health_max_s']} s |",
    ]
