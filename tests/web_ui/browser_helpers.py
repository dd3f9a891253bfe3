"""Helpers of the browser tests: Debian's headless Chromium (driven by Playwright) and a
``teleimpedance serve`` (supervised engine + REST + viser) on free loopback ports."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from typing import Any

import httpx
import pytest
from console_helpers import wait_for
from server_helpers import ROOT, free_port, with_test_args

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: ``--notice-seconds`` of the session's served console (tests/web_ui/conftest.py) [s]: its
#: rejections and messages end after this long instead of 15-60 s (a test that waits for one
#: to expire waits this long); long enough for a test on a loaded host to see each one.
SERVED_NOTICE_S = 8.0
#: Generous: SwiftShader on 2 cores renders slowly (feasibility §2.4).
PAGE_TIMEOUT_MS = 45_000
#: WebGL canvas pixels per CSS px of every test page (viser's ``?fixedDpr=``). Without it
#: the 3D view renders at ``max(devicePixelRatio, 1)`` (react-three-fiber's default dpr range
#: [1, 2]) whatever the page's device scale, and SwiftShader's cost is per fragment (the
#: cascaded-shadow lookups): an open console page on a loaded 2-core host drew 0.07 frames/s
#: at device scale 0.5, 0.73 frames/s with this, with less CPU taken from the engine.
CANVAS_DPR = 0.5


def console_url(url: str, dpr: float = CANVAS_DPR) -> str:
    """The console at `url` with its 3D view rendered at `dpr` canvas pixels per CSS px."""
    return f"{url}{'&' if '?' in url else '?'}fixedDpr={dpr:g}"


def require_chromium() -> None:
    """Skip the calling test module when Debian's chromium is missing (make test installs
    it)."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(
            "Debian chromium not installed (make test installs it)", allow_module_level=True
        )


def launch(playwright: Any) -> Any:
    """A headless Chromium with WebGL through SwiftShader."""
    return playwright.chromium.launch(
        executable_path=CHROMIUM,
        headless=True,
        args=["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
    )


class Serve:
    """``teleimpedance serve`` (``launcher.supervisor``) on free loopback ports.

    Args:
        extra: More ``serve`` options (e.g. ``--recordings-dir DIR``).
    """

    def __init__(self, extra: tuple[str, ...] = ()) -> None:
        self.zport, self.port, self.vport = free_port(), free_port(), free_port()
        self.instance = f"b{self.zport}"
        argv = [sys.executable, "-m", "launcher.supervisor", "--instance", self.instance]
        argv += ["--listen", f"tcp/127.0.0.1:{self.zport}", "--port", str(self.port)]
        argv += ["--viser-port", str(self.vport), *with_test_args(extra)]
        self.proc = subprocess.Popen(argv, cwd=ROOT)
        self.api = f"http://127.0.0.1:{self.port}"
        self.url = f"http://127.0.0.1:{self.vport}/"

    def state(self) -> dict:
        return httpx.get(f"{self.api}/api/state", timeout=2.0).json()

    def call(self, method: str, route: str, body: dict | None = None) -> httpx.Response:
        return httpx.request(method, f"{self.api}{route}", json=body, timeout=30.0)


def known_state(s: Serve, hand: str = "softhand", obj: str = "mug") -> None:
    """Put the shared served console (``served``, tests/web_ui/conftest.py) in the state a
    test module starts from, whatever the module before it did: hand `hand` with its default
    controller (its default mode and parameters) and object `obj` (the live hand switch
    rebuilds plant, controller and haptics), no recording, the synthetic sliders at rest, and
    a reset (disturbances, haptics)."""
    rec = s.state()["timing"].get("recording")
    if rec is not None:
        r = s.call("POST", "/api/recording", {"action": "stop"})
        assert r.status_code == 200, r.text
    r = s.call("POST", "/api/scenario", {"hand": hand, "object": obj})
    assert r.status_code == 200, r.text
    r = s.call("PUT", "/api/emg", {"fds": 0.0, "edc": 0.0, "source": "synthetic"})
    assert r.status_code == 200, r.text
    assert s.call("POST", "/api/reset", {}).status_code == 200

    def ready() -> bool:
        st = s.state()
        return bool(
            st["hand"] == hand
            and st["object"]["name"] == obj
            and st["emg"]["slider"] == [0.0, 0.0]
            and not st["disturbances"]["active"]
            and st["timing"].get("recording") is None
        )

    assert wait_for(ready, 30.0, every=0.2), s.state()
