"""A browser page opened after a live hand switch over REST shows the new hand's controller
(real headless Chromium against the session's ``served`` console, tests/web_ui/conftest.py):
after SoftHand -> KIT soft hand a new page shows the grasp-phases mode, gains and intent
buttons; after the switch back a new page shows the EMG sliders, the teleimpedance gains and
modes (seen missing "FDS (flexor)" for 45 s once, under load). One switch there and back; the
served console is put back in its known state at the end."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest
from browser_helpers import PAGE_TIMEOUT_MS, Serve, known_state, require_chromium
from browser_helpers import launch as _launch
from console_helpers import wait_for

from controllers.registry import get_controller

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")
require_chromium()

#: Per-action timeout [ms]: a loaded 2-core host (see test_panels_browser.py).
TIMEOUT_MS = 3 * PAGE_TIMEOUT_MS
#: How long the served console may take to show the new hand's panels [s] (generous).
SHOW_S = TIMEOUT_MS / 1000.0


class Tab:
    """A NEW browser page (own context) on the console, collecting console errors; unlike
    ``test_console_browser.Page`` it waits :data:`TIMEOUT_MS` for the first controls and
    records how long the page took [s] (``opened_s``: until "FDS (flexor)" shows)."""

    def __init__(self, browser, url: str) -> None:
        t0 = time.monotonic()
        self.ctx = browser.new_context(viewport={"width": 1100, "height": 700})
        self.page = self.ctx.new_page()
        self.errors: list[str] = []
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.set_default_timeout(TIMEOUT_MS)
        self.page.goto(url)
        self.page.get_by_text("FDS (flexor)").first.wait_for(state="visible")
        self.opened_s = time.monotonic() - t0

    def close(self) -> None:
        self.ctx.close()


def control_input(page: Tab, label: str):
    """The input of the viser control labelled `label` (dropdown or text box)."""
    return page.page.locator(
        f'xpath=//label[normalize-space(.)="{label}"]'
        '/ancestor::div[contains(@class,"mantine-Flex-root")][1]//input'
    ).first


@pytest.fixture(scope="module")
def serve(served: Serve) -> Iterator[Serve]:
    known_state(served)
    yield served
    known_state(served)  # the SoftHand again, whatever failed


@pytest.fixture(scope="module")
def browser(playwright) -> Iterator:
    b = _launch(playwright)
    yield b
    b.close()


def switch(serve: Serve, hand: str) -> None:
    """Switch the served engine to `hand` (its default controller) over REST and wait for
    the state to show it."""
    r = serve.call("POST", "/api/scenario", {"hand": hand, "object": "mug"})
    assert r.status_code == 200, r.text
    assert wait_for(lambda: serve.state()["hand"] == hand, 30.0, every=0.2), serve.state()


def new_page(browser, serve: Serve) -> Tab:
    """A NEW browser page on the console, up to the status line's "engine up"."""
    pg = Tab(browser, serve.url)
    pg.page.get_by_text("engine up").first.wait_for()
    return pg


def shows(page: Tab, label: str, value: str) -> bool:
    """The control labelled `label` shows `value` within :data:`SHOW_S`."""
    box = control_input(page, label)
    return wait_for(lambda: box.input_value() == value, SHOW_S, every=0.25)


def test_a_new_page_after_a_live_hand_switch_shows_the_new_controller(browser, serve):
    took: dict[str, float] = {}  # [s], shown with -rP and in a failure
    t0 = time.monotonic()
    switch(serve, "kit_soft")
    took["switch to kit_soft"] = time.monotonic() - t0
    kit = new_page(browser, serve)
    took["kit page: FDS shown"] = kit.opened_s
    try:
        kit.page.get_by_role("tab", name="Controller").click()
        assert shows(kit, "Mode", "grasp_phases"), control_input(kit, "Mode").input_value()
        spec = get_controller("grasp_phases")
        c_max = spec.param("c_max")
        assert shows(kit, f"c_max [{c_max.unit}]", f"{c_max.default:g}")
        start = next(it.label for it in spec.intents if it.action == "close")
        kit.page.get_by_text(start, exact=True).first.wait_for(state="visible")
        assert not kit.errors, kit.errors
        took["kit page: panels shown"] = time.monotonic() - t0 - took["switch to kit_soft"]
    finally:
        kit.close()
    t1 = time.monotonic()
    switch(serve, "softhand")
    took["switch to softhand"] = time.monotonic() - t1
    soft = new_page(browser, serve)  # waits for "FDS (flexor)"
    took["softhand page: FDS shown"] = soft.opened_s
    try:
        soft.page.get_by_text("EDC (extensor)").first.wait_for(state="visible")
        soft.page.get_by_role("tab", name="Controller").click()
        assert shows(soft, "Mode", "teleimpedance"), control_input(soft, "Mode").input_value()
        k_stiff = get_controller("teleimpedance").param("k_stiff")
        assert shows(soft, "K stiff [paper Nm/rad]", f"{k_stiff.default:g}")
        assert control_input(soft, "c_max [%]").count() == 0  # the KIT gains are gone
        assert not soft.errors, (soft.errors, took)
        took["softhand page: panels shown"] = time.monotonic() - t1 - took["switch to softhand"]
    finally:
        soft.close()
        print("hand switch, new pages [s]:", {k: round(v, 1) for k, v in took.items()})
