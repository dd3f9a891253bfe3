"""Engine real time with a real browser on the same machine (docs/engine.md).

Starts an engine (with the given engine options), a console attached to it, and a headless
Chromium (Debian's, as the browser tests use) on the console page; clicks *Pick and lift* and
reads the engine's timing from ``GET /api/health`` over `--seconds`. Everything on loopback.

    python -m bench.browser [--seconds 20] [-- ENGINE OPTIONS, e.g. --rt-priority 50]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx

from bench.engine import free_port, stop_process

ROOT = Path(__file__).resolve().parent.parent


def _health(port: int, timeout: float) -> dict[str, Any]:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        try:
            r = httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1.0)
            if r.status_code == 200:
                return dict(r.json())
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise RuntimeError(f"the console on port {port} did not report a healthy engine")


def run(seconds: float, engine_args: list[str]) -> dict[str, Any]:
    """Engine timing over `seconds` [s] of wall time with a browser showing the console."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        raise RuntimeError("needs Debian's chromium (make test installs it)")
    zport, hport, vport = free_port(), free_port(), free_port()
    inst = f"brw{zport}"
    ep = f"tcp/127.0.0.1:{zport}"
    py = sys.executable
    engine = subprocess.Popen(
        [py, "-m", "server.engine", "--instance", inst, "--listen", ep, *engine_args],
        cwd=ROOT, stdout=subprocess.DEVNULL,
    )  # fmt: skip
    console = subprocess.Popen(
        [py, "-m", "launcher.supervisor", "--no-engine", "--instance", inst, "--connect", ep,
         "--port", str(hport), "--viser-port", str(vport)],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        _health(hport, 60.0)
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium,
                headless=True,
                args=["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
            )
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.set_default_timeout(60_000)
            page.goto(f"http://127.0.0.1:{vport}")
            page.get_by_text("engine up").first.wait_for()
            page.get_by_role("tab", name="Scenario").click()
            page.get_by_role("button", name="Pick and lift").click()
            h0, w0 = _health(hport, 5.0), time.monotonic()
            time.sleep(seconds)
            h1, w1 = _health(hport, 5.0), time.monotonic()
            browser.close()
    finally:
        stop_process(console)
        stop_process(engine)
    t0, t1 = h0["timing"], h1["timing"]
    minutes = (t1["uptime_s"] - t0["uptime_s"]) / 60.0
    return {
        "engine_args": engine_args,
        "seconds": round(w1 - w0, 1),
        "rtf": round((h1["t"] - h0["t"]) / (w1 - w0), 4),
        "lateness_run_ms": {k: v for k, v in t1["run"].items() if k.startswith("lateness")},
        "tick_cost_p50_ms": t1["run"]["tick_cost_p50_ms"],
        "stalls_per_min": round((t1["stalls"] - t0["stalls"]) / minutes, 1),
        "scheduling": t1.get("scheduling"),
    }


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    engine_args: list[str] = []
    if "--" in argv:
        k = argv.index("--")
        argv, engine_args = argv[:k], argv[k + 1 :]
    parser = argparse.ArgumentParser(prog="python -m bench.browser", description=__doc__)
    parser.add_argument("--seconds", type=float, default=20.0, help="measured wall time [s]")
    args = parser.parse_args(argv)
    if not 1.0 <= args.seconds <= 600.0:
        parser.error(f"--seconds must be in [1, 600], got {args.seconds:g}")
    print(json.dumps(run(args.seconds, engine_args), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
