"""The papers' hands in the console, in real headless Chromium against ``teleimpedance serve``
(the session's served console, tests/web_ui/conftest.py, switched live to the ``kit_soft`` hand
with ``browser_helpers.known_state``; issues 17 and 18): the object picker
shows each object's properties and picking one by its label loads it; the controller status
line shows the grasp-phases phase, and the Intent button *close* starts the grasp (the
engine's phase leaves idle); the per-motor telemetry has its own plot group; live hand
switches (away from the KIT hand with its Motors group shown, issue 15) leave the open page
and a new one up with the new hand's panels; and, on the SoftHand, 000's friction protocol:
the Scenario tab shows μ_R next to its true value."""

from __future__ import annotations

import pytest
from browser_helpers import PAGE_TIMEOUT_MS, Serve, console_url, known_state, require_chromium
from browser_helpers import launch as _launch
from console_helpers import wait_for

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")
require_chromium()

#: Per-action timeout [ms]: SwiftShader on a loaded 2-core host is slow.
TIMEOUT_MS = 3 * PAGE_TIMEOUT_MS
EGG = "egg · 60 g · 58×44×44 mm · breaks > 15 N"


@pytest.fixture(scope="module")
def serve(served: Serve) -> Serve:
    """The session's served console with the kit_soft hand (its grasp-phases controller) and
    the mug: the live hand switch rebuilds the console's controls from the engine's info."""
    known_state(served, hand="kit_soft")
    return served


@pytest.fixture(scope="module")
def page(playwright, serve: Serve):
    b = _launch(playwright)
    ctx = b.new_context(viewport={"width": 1100, "height": 700})  # small: SwiftShader CPU
    pg = ctx.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    pg.goto(console_url(serve.url))
    pg.get_by_text("engine up").first.wait_for(timeout=2 * PAGE_TIMEOUT_MS)
    # The console rebuilds its panels from the new hand's info a moment after the engine
    # switched (its own info query): a click on a picker whose options are being replaced
    # is lost, as a user's would be. Start once the grasp-phases controls are shown.
    pg.get_by_role("tab", name="Controller").click()
    shown = wait_for(lambda: "grasp_phases" in pg.inner_text("body"), 60.0, every=0.25)
    assert shown, pg.inner_text("body")[:1500]
    yield pg
    ctx.close()
    b.close()


def _dropdown(pg, label: str):
    """The input of the viser dropdown labelled `label`."""
    return pg.locator(
        f'xpath=//label[normalize-space(.)="{label}"]'
        '/ancestor::div[contains(@class,"mantine-Flex-root")][1]//input'
    )


def _choose(pg, label: str, option: str) -> None:
    _dropdown(pg, label).first.click()
    pg.get_by_role("option", name=option, exact=True).first.click()


def _telemetry(serve: Serve) -> dict:
    return serve.state()["controller"].get("telemetry") or {}


def test_object_picker_shows_properties_and_loads_the_picked_object(page, serve: Serve):
    page.get_by_role("tab", name="Scenario").click()
    box = _dropdown(page, "Object").first
    assert wait_for(lambda: box.input_value().startswith("mug · 350 g"), 20.0, every=0.25), (
        box.input_value()
    )
    _choose(page, "Object", EGG)
    got = wait_for(lambda: serve.state()["object"]["name"] == "egg", 30.0, every=0.25)
    assert got, serve.state()["object"]
    line = page.get_by_text("breaks above 15 N")
    assert wait_for(lambda: line.count() > 0, 30.0, every=0.25), page.inner_text("body")[:1500]
    assert box.input_value() == EGG


def test_status_line_and_the_start_button_start_the_grasp(page, serve: Serve):
    """The Intent buttons carry 004's words (info.controller.intents): "start" sends
    intent close, "open & retreat" intent open."""
    page.get_by_role("tab", name="Controller").click()
    status = page.get_by_text("Controller status:")
    assert wait_for(lambda: status.count() > 0, 20.0, every=0.25), page.inner_text("body")[:1500]
    phase0 = _telemetry(serve).get("phase")
    shown = f"phase: {phase0}"
    assert wait_for(lambda: shown in page.inner_text("body"), 20.0, every=0.25), shown
    page.get_by_role("button", name="start", exact=True).first.click()
    moved = wait_for(lambda: _telemetry(serve).get("phase") != phase0, 20.0, every=0.2)
    assert moved, f"phase still {phase0}: the close intent did not start the grasp"
    phase1 = _telemetry(serve)["phase"]
    assert wait_for(lambda: "phase: " in page.inner_text("body"), 10.0)
    page.get_by_role("button", name="open & retreat", exact=True).first.click()
    assert phase1 != phase0


def test_per_motor_telemetry_has_its_own_plot_group(page):
    _choose(page, "Plot group", "Motors")
    title = page.get_by_text("pwm per motor")
    assert wait_for(lambda: title.count() > 0, 30.0, every=0.25), page.inner_text("body")[:2000]


#: Live hand switches from the KIT hand, the Motors group shown before each switch away from
#: it (the group the next hand lacks: it hung the console's render thread, issue 15); twice,
#: so a rebuilt console is rebuilt again (the IH2's and 003's hands are built from `info` in
#: tests/web_ui/test_console_hands.py and test_console_hit.py, without a browser).
SWITCHES = ("softhand", "kit_soft", "softhand")
#: Wall-clock budget of one switch as the open page sees it [s]: the engine's rebuild, the
#: console's info query and rebuild, and the page's update on a loaded 2-core host.
SWITCH_TIMEOUT_S = 90.0


def _body(pg) -> str:
    return pg.inner_text("body")


def _shows(pg, text: str, timeout: float) -> bool:
    """Wait up to `timeout` [s] for `text` on page `pg`."""
    return bool(wait_for(lambda: text in _body(pg), timeout, every=0.5))


def test_live_hand_switches_leave_the_open_page_and_a_new_page_up(playwright, page, serve):
    """After each switch the open page says "Hand switched … → <hand>" (the console rebuilt
    its panels for the hand); then it and a page opened afterwards show "engine up", the
    SoftHand's gains on the Controller tab and the Scenario tab's friction line."""
    for hand in SWITCHES:
        if serve.state()["hand"] == "kit_soft":
            _choose(page, "Plot group", "Motors")
            assert _shows(page, "pwm per motor", 30.0), _body(page)[:2000]
        known_state(serve, hand=hand)
        done = f"→ {hand}: controls, plots and 3D view rebuilt"
        assert _shows(page, done, SWITCH_TIMEOUT_S), (hand, _body(page)[:2000])
    second = _launch(playwright)
    try:
        other = second.new_context(viewport={"width": 1100, "height": 700}).new_page()
        other.set_default_timeout(TIMEOUT_MS)
        other.goto(console_url(serve.url))
        for pg in (page, other):
            assert _shows(pg, "engine up", 90.0), _body(pg)[:1500]
            pg.get_by_role("tab", name="Controller").click()
            assert _shows(pg, "K stiff", 30.0), _body(pg)[:2000]
            pg.get_by_role("tab", name="Scenario").click()
            assert _shows(pg, "run the friction protocol", 30.0), _body(pg)[:2000]
    finally:
        second.close()


#: Wall-clock budget of the friction protocol on the served engine [s]: ~9 s of simulation
#: (touch, hold, slide, twist) on a loaded 2-core host, as tests/server/test_engine_friction.py.
FRICTION_TIMEOUT_S = 120.0


def test_the_friction_line_shows_mu_r_against_its_true_value(page, serve: Serve):
    """000's Slide phase on the SoftHand (last: it leaves the SoftHand and the bar; the next
    module starts from ``known_state``): the ``friction`` protocol's estimate reaches
    ``state.friction``, and the Scenario tab's friction line shows μ_R next to the model's
    true μ_R (``mu_r_true``), both in mm, with the relative error, as it does μ_T."""
    known_state(serve, hand="softhand", obj="bar_smooth")
    assert serve.state()["friction"] is None  # cleared on the scenario change
    r = serve.call("POST", "/api/scenario", {"protocol": "friction"})
    assert r.status_code == 200, r.text

    def finished() -> bool:  # the estimate after the whole protocol: the twist updates mu_R
        st = serve.state()
        return st["friction"] is not None and not st["arm"]["segment"]

    done = wait_for(finished, FRICTION_TIMEOUT_S, every=0.5)
    est = serve.state()["friction"]
    assert done and est["rotational"] is True, est
    mu_r, mu_r_true = est["mu_r"], est["mu_r_true"]
    assert mu_r_true == 0.005 and abs(mu_r / mu_r_true - 1.0) < 0.08, est  # the model's 5 mm
    rel = (mu_r - mu_r_true) / mu_r_true * 100.0
    want = (
        f"μ_R {mu_r * 1e3:.2f} mm (true {mu_r_true * 1e3:.2f} mm, "
        f"{'−' if rel < 0 else '+'}{abs(rel):.0f} %)"
    )
    page.get_by_role("tab", name="Scenario").click()
    shown = wait_for(lambda: want in _body(page), 30.0, every=0.25)
    assert shown, (want, _body(page)[:2000])
