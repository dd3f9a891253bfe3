"""The 3D view in real headless Chromium (1600×900 CSS px at device scale 0.5): the hand
camera frames the hand, and a grasp made over REST shows per-finger force arrows and newton
labels.

One engine subprocess, one in-process console (its scene handles are read to check the labels:
viser draws labels into the WebGL canvas, not the DOM) and the real REST app on uvicorn, all
on loopback. To find the hand in a screenshot its geoms are recoloured magenta (the console's
display colours only; the engine is untouched) and the magenta pixels' bounding box measured.
The page keeps the console's 1600×900 layout (panel widths, camera aspect) but renders and
captures at device scale :data:`SCALE`, its canvas too (``?fixedDpr``,
``browser_helpers.console_url``; the device scale alone leaves the canvas at 1 px per CSS px):
a quarter of the pixels for SwiftShader to draw and encode (each full-size capture took up to
a minute on a loaded 2-core host).
"""

from __future__ import annotations

import base64
import io
import threading
from collections.abc import Iterator

import httpx
import numpy as np
import pytest
from browser_helpers import PAGE_TIMEOUT_MS, console_url, launch, require_chromium
from console_helpers import RunningConsole, wait_for
from server_helpers import EngineProc, free_port, wait_http

from wire.bus import BusClient, BusConfig

#: A capture may take a minute under SwiftShader on a loaded 2-core host.
pytestmark = [pytest.mark.browser, pytest.mark.timeout(900)]
sync_api = pytest.importorskip("playwright.sync_api")
Image = pytest.importorskip("PIL.Image")
require_chromium()
#: The page's layout size [CSS px].
SIZE = (1600, 900)
#: Device pixels per CSS px of the page (its canvas and captures; the layout stays SIZE).
SCALE = 0.5
MAGENTA = (1.0, 0.0, 1.0)


class Api:
    """The REST app of ``teleimpedance serve`` (server.api) on uvicorn in a thread."""

    def __init__(self, bus: BusConfig) -> None:
        import uvicorn

        from server.api import Acks, create_app

        self.acks = Acks()
        self.client = BusClient(bus, on_event=self.acks.on_event)
        self.port = free_port()
        app = create_app(self.client, self.acks)
        cfg = uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning")
        self.server = uvicorn.Server(cfg)
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.port}"
        wait_http(f"{self.url}/api/health", timeout=30.0)

    def put(self, route: str, body: dict) -> None:
        r = httpx.put(f"{self.url}{route}", json=body, timeout=5.0)
        assert r.status_code == 200, r.text

    def post(self, route: str, body: dict) -> None:
        r = httpx.post(f"{self.url}{route}", json=body, timeout=5.0)
        assert r.status_code == 200, r.text

    def state(self) -> dict:
        return httpx.get(f"{self.url}/api/state", timeout=2.0).json()

    def close(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10.0)
        self.client.close()


@pytest.fixture(scope="module")
def api(engine: EngineProc) -> Iterator[Api]:
    a = Api(engine.bus)
    yield a
    a.close()


@pytest.fixture(scope="module")
def page(running: RunningConsole) -> Iterator:
    with sync_api.sync_playwright() as p:
        browser = launch(p)
        ctx = browser.new_context(
            viewport={"width": SIZE[0], "height": SIZE[1]}, device_scale_factor=SCALE
        )
        pg = ctx.new_page()
        pg.set_default_timeout(PAGE_TIMEOUT_MS)
        pg.goto(console_url(running.url, SCALE))
        pg.get_by_text("FDS (flexor)").first.wait_for(timeout=2 * PAGE_TIMEOUT_MS)
        pg.locator("canvas").first.wait_for(state="attached")
        yield pg
        browser.close()


def _png(pg) -> np.ndarray:
    # the DevTools capture (device pixels: SIZE x SCALE): Playwright's page.screenshot waits
    # for a frame that a loaded 2-core host under SwiftShader may not deliver within minutes
    cdp = pg.context.new_cdp_session(pg)
    try:
        shot = base64.b64decode(cdp.send("Page.captureScreenshot", {"format": "png"})["data"])
    finally:
        cdp.detach()
    return np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=np.float32)


#: The 3D view's columns at 1600 px: between the left (400 px) and right (430 px) panels.
VIEW_X = (410, 1160)


def magenta_box(img: np.ndarray) -> tuple[int, int, int, int] | None:
    """Bounding box (x0, y0, x1, y1) [CSS px] of the magenta (shaded) pixels of the 3D view
    (columns :data:`VIEW_X` [CSS px]) in a capture of the page at any device scale (its width
    over ``SIZE[0]``), None if fewer than 50 device pixels."""
    scale = img.shape[1] / SIZE[0]  # device px per CSS px
    x0, x1 = (round(x * scale) for x in VIEW_X)
    view = img[:, x0:x1]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    mask = (r > 60) & (b > 60) & (r > 1.6 * g + 15) & (b > 1.6 * g + 15)
    ys, xs = np.nonzero(mask)
    if len(xs) < 50:
        return None

    def css(v: int) -> int:
        return round(v / scale)

    return css(xs.min() + x0), css(ys.min()), css(xs.max() + x0), css(ys.max())


def inside(box: tuple[int, int, int, int]) -> bool:
    """The box does not touch the 3D view's edges (the whole hand is in view)."""
    return box[0] > VIEW_X[0] + 2 and box[2] < VIEW_X[1] - 3 and box[1] > 2 and box[3] < SIZE[1] - 3


def _hand_magenta(running: RunningConsole) -> None:
    rep = running.console.replica
    assert rep is not None
    rep.rgba[rep.hand_geoms, :3] = MAGENTA  # the colours the console draws (next frame)


def _hand_box(pg, timeout: float = 240.0) -> tuple[int, int, int, int] | None:
    """The hand's box once two screenshots in a row agree within 4 px (camera settled; one
    capture takes up to a minute on a loaded 2-core host, hence the timeout [s])."""
    last: list = [None]

    def settled():
        box = magenta_box(_png(pg))
        prev, last[0] = last[0], box
        if box is None or prev is None:
            return None
        return box if max(abs(a - b) for a, b in zip(box, prev, strict=True)) <= 4 else None

    return wait_for(settled, timeout, every=0.5)


def _choose_camera(running: RunningConsole, name: str) -> None:
    """The View tab's Camera dropdown handler (``Console.set_camera``), called directly:
    clicking the Mantine option list did not resolve within the timeouts under load."""
    controls = running.console.controls
    assert controls is not None
    controls.view.camera.value = name  # the dropdown every browser shows
    running.console.set_camera(name)


def test_hand_camera_frames_the_hand_at_home(page, running: RunningConsole):
    _hand_magenta(running)
    box = _hand_box(page)
    assert box is not None, "the hand is not visible in the overview"
    overview_h = box[3] - box[1]
    print(f"\noverview: hand bbox {box}, {overview_h} px tall at {SIZE}")
    view = running.console.view
    assert view is not None
    sends = view.camera_sends
    _choose_camera(running, "hand")
    assert wait_for(lambda: view.camera_preset == "hand" and view.camera_sends > sends, 10.0)
    box = _hand_box(page)
    assert box is not None, "the hand is not visible in the hand camera"
    h = box[3] - box[1]
    print(f"hand camera at home: hand bbox {box}, {h} px tall")
    assert h > 0.2 * SIZE[1] and h > 1.2 * overview_h, box
    # the whole hand is in the view: its box does not touch the window's edges
    assert inside(box), box


def test_grasp_over_rest_shows_force_labels(page, running: RunningConsole, api: Api):
    # the one-click pick's sequence, over REST, at FDS 0.6: open, lift_and_hold, close on hold
    api.put("/api/emg", {"fds": 0.0, "edc": 0.0, "source": "synthetic"})
    api.post("/api/scenario", {"protocol": "lift_and_hold"})
    assert wait_for(lambda: api.state()["arm"]["segment"] == "hold", 30.0, every=0.1), api.state()[
        "arm"
    ]
    api.put("/api/emg", {"fds": 0.6, "edc": 0.0, "source": "synthetic"})
    st = wait_for(
        lambda: (lambda s: s if (s["object"]["grip_force"] or 0) > 10.0 else None)(api.state()),
        20.0,
        every=0.2,
    )  # fmt: skip
    assert st is not None, api.state()["object"]
    arrows = running.console.arrows

    def labelled():
        shown = {f: h.text for f, h in arrows.labels.items() if h.visible}
        return shown if len(shown) >= 2 else None

    shown = wait_for(labelled, 10.0, every=0.2)
    assert shown, {f: (h.visible, h.text) for f, h in arrows.labels.items()}
    assert wait_for(lambda: api.state()["object"]["lifted"], 30.0, every=0.2), api.state()

    def agree():  # held: the labels (<= 0.2 s old) match the engine's fingertip forces
        shown, tips = labelled(), api.state()["object"]["tip_forces"]
        if not shown:
            return None
        for finger, text in shown.items():
            name, value, unit = text.split()
            assert name == finger and unit == "N"
            newton = float(value)
            assert 0.05 <= newton <= 300.0, text  # plausible for a SoftHand fingertip
            if abs(newton - tips[finger]) > 0.3 * tips[finger] + 1.0:
                return None
        return shown

    assert wait_for(agree, 20.0, every=0.3), (labelled(), api.state()["object"]["tip_forces"])
    assert arrows.arrows.visible
    seg = np.asarray(arrows.arrows.points)
    lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    assert np.all(lengths > 0.0) and np.all(lengths < 0.12), lengths  # log scale, no cap
    # the hand camera follows the lift and keeps the whole hand in view
    _choose_camera(running, "hand")
    box = _hand_box(page)
    assert box is not None, "the hand left the hand camera's view after lift"
    assert box[3] - box[1] > 0.2 * SIZE[1] and inside(box), box
