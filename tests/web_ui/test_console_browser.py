"""The console in real headless Chromium (Debian's, driven by Playwright) against
``teleimpedance serve`` (supervised engine + REST + viser) on free loopback ports (the session's
``served``, tests/web_ui/conftest.py)."""

from __future__ import annotations

import io
from collections.abc import Iterator

import numpy as np
import pytest
from browser_helpers import PAGE_TIMEOUT_MS, Serve, console_url, known_state, require_chromium
from browser_helpers import launch as _launch
from console_helpers import wait_for
from server_helpers import wait_event

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")
Image = pytest.importorskip("PIL.Image")
require_chromium()


@pytest.fixture(scope="module")
def serve(served: Serve) -> Serve:
    """The session's served console (tests/web_ui/conftest.py) in its known state."""
    known_state(served)
    return served


@pytest.fixture(scope="module")
def browser(playwright, serve: Serve):
    b = _launch(playwright)
    yield b
    b.close()


class Page:
    """One browser tab on the console, collecting console errors (`size` [CSS px]; `scale`:
    device pixels per CSS px, < 1 for a page that only reads controls: less to render)."""

    def __init__(
        self, browser, url: str, size: tuple[int, int] = (1100, 700), scale: float = 1.0
    ) -> None:
        viewport = {"width": size[0], "height": size[1]}
        self.ctx = browser.new_context(viewport=viewport, device_scale_factor=scale)
        self.page = self.ctx.new_page()
        self.errors: list[str] = []
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.set_default_timeout(PAGE_TIMEOUT_MS)
        self.page.goto(console_url(url))
        self.page.get_by_text("FDS (flexor)").first.wait_for()

    def number_input(self, label: str):
        return self.page.locator(
            f'xpath=//label[normalize-space(text())="{label}"]'
            '/ancestor::div[contains(@class,"mantine-Flex-root")][1]'
            '//input[contains(@class,"mantine-NumberInput-input")]'
        )

    def type_value(self, label: str, value: float) -> None:
        box = self.number_input(label)
        box.fill(str(value))
        box.press("Enter")

    def png(self, locator=None) -> np.ndarray:
        """Screenshot of the page or of `locator`'s box (a clip of the page: an element
        screenshot waits for the element to be "stable", which a live WebGL canvas under
        load may never be)."""
        clip = None if locator is None else locator.bounding_box()
        shot = self.page.screenshot(clip=clip)
        return np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=np.float32)

    def close(self) -> None:
        self.ctx.close()


@pytest.fixture(scope="module")
def page(browser, serve: Serve) -> Iterator[Page]:
    pg = Page(browser, serve.url)
    yield pg
    pg.close()


def test_page_loads_with_a_rendered_scene_and_no_errors(page: Page):
    # the first page of the session also waits for Chromium, the viser client and the
    # engine's first states: give it twice the per-action timeout on a loaded 2-core host
    page.page.get_by_text("engine up").first.wait_for(timeout=2 * PAGE_TIMEOUT_MS)
    canvas = page.page.locator("canvas").first
    canvas.wait_for()

    def drawn():  # SwiftShader has drawn shaded meshes (not a blank canvas or a fill)
        img = page.png(canvas)
        shaded = img.std() > 10.0 and len(np.unique(img.reshape(-1, 3)[::97], axis=0)) > 50
        return (img,) if shaded else None  # wait_for needs a truthy value, not an array

    got = wait_for(drawn, timeout=10.0, every=0.25)
    assert got is not None, "the 3D canvas stayed blank"
    (img,) = got
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert img.std() > 10.0, "the 3D canvas is blank"
    assert len(np.unique(img.reshape(-1, 3)[::97], axis=0)) > 50  # shaded meshes, not a fill
    assert not page.errors, page.errors


def test_fds_edc_change_stiffness_seen_through_rest(page: Page, serve: Serve):
    k0 = serve.state()["controller"]["stiffness"]
    page.type_value("FDS (flexor)", 0.8)
    page.type_value("EDC (extensor)", 0.8)
    got = wait_for(lambda: serve.state()["emg"]["slider"] == [0.8, 0.8], 10.0, every=0.2)
    assert got, serve.state()["emg"]
    got = wait_for(lambda: serve.state()["controller"]["stiffness"] > k0 + 10.0, 10.0, 0.2)
    assert got, serve.state()["controller"]


def test_two_browsers_see_the_same_controls(playwright, page: Page, serve: Serve):
    # A second Chromium process: two WebGL pages sharing one SwiftShader GPU process starve
    # each other on 2 cores. It reads controls only: rendered at device scale 0.5.
    second = _launch(playwright)
    other = Page(second, serve.url, scale=0.5)
    try:
        page.type_value("FDS (flexor)", 0.4)
        box = other.number_input("FDS (flexor)")
        # generous: two SwiftShader pages plus engine and console share 2 cores under CI load
        ok = wait_for(lambda: box.input_value() == "0.4", 40.0, every=0.25)
        assert ok, f"second browser shows FDS {box.input_value()!r}, state {serve.state()['emg']}"
        assert not other.errors, other.errors
    finally:
        other.close()
        second.close()


def test_disturbance_button_produces_its_event(page: Page, serve: Serve):
    from wire.bus import BusClient, BusConfig

    client = BusClient(BusConfig(serve.instance, connect=(f"tcp/127.0.0.1:{serve.zport}",)))
    try:
        assert wait_for(lambda: client.engine_alive, 5.0)
        page.page.get_by_role("tab", name="Disturb").click()
        page.page.get_by_role("button", name="Add mass (rice in the cup)").click()
        ev = wait_event(client, lambda e: e.get("type") == "disturbance", timeout=10.0)
        assert ev is not None and ev["kind"] == "mass" and ev["add"] == pytest.approx(0.1)
        assert wait_for(lambda: serve.state()["disturbances"]["added_mass"] > 0.0, 5.0, 0.2)
    finally:
        client.close()


def test_plots_receive_data(page: Page):
    plot = page.page.locator(".uplot").nth(1)  # vibrotactile channels (sensor noise moves)
    plot.wait_for()
    a = page.png(plot)
    assert a.std() > 5.0, "plot is blank"
    b = wait_for(
        lambda: (lambda b: (b,) if np.abs(a - b).mean() > 0.05 else None)(page.png(plot)),
        timeout=5.0,
        every=0.25,
    )  # fmt: skip  (a tuple: wait_for needs a truthy value)
    assert b is not None, "plot did not change in 5 s"
