"""Console benchmark: server-side cost per 3D frame and per panel refresh, bytes per second
per client, and the engine's real-time factor with 0, 1 and N clients connected.

A real engine subprocess on a free loopback port, the console in this process, and viser
clients that are plain websocket connections (the protocol a browser speaks, without the
rendering, so the numbers are the server's and the wire's, not SwiftShader's).

Run: ``python -m bench.console [--seconds 8] [--clients 5]``.
"""

from __future__ import annotations

import argparse
import functools
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import viser
import websockets.sync.client as ws_client
from websockets.typing import Subprotocol

from bench.engine import free_port, stop_process
from web_ui.console import Console
from wire.bus import BusClient, BusConfig

ROOT = Path(__file__).resolve().parents[1]


class _Reader(threading.Thread):
    """One websocket viser client that reads and counts every byte it is sent."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        self.conn = ws_client.connect(
            url, subprotocols=[Subprotocol(f"viser-v{viser.__version__}")], max_size=64 * 2**20
        )
        self.bytes = 0
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            try:
                msg = self.conn.recv(timeout=0.5)
            except TimeoutError:
                continue
            except Exception:  # noqa: BLE001 - closed
                return
            self.bytes += len(msg)

    def close(self) -> None:
        self.stop.set()
        self.conn.close()


def _phase(client: BusClient, console: Console, readers: list[_Reader], seconds: float) -> dict:
    """Measure one phase after a 1.5 s settle: bytes/s per reader, engine RTF."""
    time.sleep(1.5)
    s0, b0, w0 = client.state(), [r.bytes for r in readers], time.monotonic()
    f0, u0 = console.frames, console.plots.updates
    time.sleep(seconds)
    s1, w1 = client.state(), time.monotonic()
    wall = w1 - w0
    rates = [(r.bytes - b) / wall for r, b in zip(readers, b0, strict=True)]
    out: dict[str, Any] = {
        "clients": len(readers),
        "engine_rtf": (s1["t"] - s0["t"]) / wall if s0 and s1 else None,
        "engine_lateness_p99_ms": (s1 or {}).get("timing", {}).get("lateness_p99_ms"),
        "frames_per_s": (console.frames - f0) / wall,
        "plot_updates_per_s": (console.plots.updates - u0) / wall,
        "kB_per_s_per_client": [round(r / 1e3, 1) for r in rates],
    }
    return out


def _slider_is(v: float, state: dict[str, Any]) -> bool:
    return bool(state["emg"]["slider"][0] == v)


def _control_latency(client: BusClient, console: Console, n: int = 10) -> list[float]:
    """Seconds from setting the FDS slider (server side) to the engine's published state
    showing it (state runs at 100 Hz, so this includes up to 10 ms of publication period)."""
    out = []
    ctl = console.controls
    assert ctl is not None
    for k in range(n):
        v = round(0.05 + 0.04 * k, 2)
        t0 = time.perf_counter()
        ctl.emg.fds.handle.value = v
        got = client.wait_state(functools.partial(_slider_is, v), timeout=2.0)
        if got is not None:
            out.append(time.perf_counter() - t0)
        time.sleep(0.05)
    ctl.emg.fds.handle.value = 0.0
    return out


def run_bench(seconds: float = 8.0, clients: int = 5) -> dict[str, Any]:
    """Measure with 0, 1 and `clients` websocket clients; returns phases, latency, costs."""
    port, vport = free_port(), free_port()
    instance = f"bench{port}"
    argv_e = [sys.executable, "-m", "server.engine", "--instance", instance]
    argv_e += ["--listen", f"tcp/127.0.0.1:{port}"]
    engine = subprocess.Popen(argv_e, cwd=ROOT)
    client = BusClient(BusConfig(instance, connect=(f"tcp/127.0.0.1:{port}",)))
    server = viser.ViserServer(host="127.0.0.1", port=vport, verbose=False)
    stop = threading.Event()
    console = Console(server, client)
    thread = threading.Thread(target=console.run, args=(stop,), daemon=True)
    thread.start()
    readers: list[_Reader] = []
    try:
        if client.wait_state(lambda s: True, timeout=30.0) is None:
            raise RuntimeError("engine did not start")
        while console.view is None or console.controls is None:
            time.sleep(0.1)
        phases = [_phase(client, console, readers, seconds)]
        for n in sorted({1, clients}):
            while len(readers) < n:
                r = _Reader(f"ws://127.0.0.1:{vport}")
                r.start()
                readers.append(r)
            phases.append(_phase(client, console, readers, seconds))
        lat = sorted(_control_latency(client, console))
        p = console.plots
        return {
            "phases": phases,
            "slider_latency_ms": [round(v * 1e3, 1) for v in lat],
            "costs": {k: round(v, 3) for k, v in console.stats().items()},
            "plot_kB_per_update": p.bytes_sent / max(p.updates, 1) / 1e3,
        }
    finally:
        for r in readers:
            r.close()
        stop.set()
        thread.join(timeout=5)
        console.close()
        server.stop()
        client.close()
        stop_process(engine)


def markdown(res: dict[str, Any]) -> list[str]:
    """Rows of the console section of docs/benchmarks.md."""
    c = {k: float(v) for k, v in res["costs"].items()}
    nan = float("nan")
    lat = res["slider_latency_ms"]
    rows = [
        "| quantity [goal] | value |",
        "|---|---|",
        f"| server cost per 3D frame p50 / p99 [<= 2 ms] | {c.get('frame_p50_ms', nan):.2f}"
        f" / {c.get('frame_p99_ms', nan):.2f} ms |",
        f"| panel refresh (status, controls, plots) p50 / p99 | "
        f"{c.get('panel_p50_ms', nan):.2f} / {c.get('panel_p99_ms', nan):.2f} ms |",
        f"| plot payload per update | {res['plot_kB_per_update']:.1f} kB |",
    ]
    for ph in res["phases"]:
        rate = max(ph["kB_per_s_per_client"], default=0.0)
        rtf = ph["engine_rtf"]
        rows.append(
            f"| {ph['clients']} client(s): frames/s, max kB/s per client [<= 500], engine RTF "
            f"[>= 0.999] | {ph['frames_per_s']:.1f}, {rate:.0f}, "
            f"{'n/a' if rtf is None else f'{rtf:.4f}'} |"
        )
    if lat:
        rows.append(
            f"| slider -> engine's published state, median / max | "
            f"{lat[len(lat) // 2]:.1f} / {lat[-1]:.1f} ms |"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="measurement per phase [s]")
    parser.add_argument("--clients", type=int, default=5, help="clients in the last phase")
    args = parser.parse_args(argv)
    try:
        res = run_bench(args.seconds, args.clients)
    except RuntimeError as exc:
        print(exc, file=sys.stderr)
        return 1
    for ph in res["phases"]:
        print(ph)
    print("\n".join(markdown(res)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
