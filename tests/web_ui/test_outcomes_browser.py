"""The console says what happened, in real headless Chromium against ``teleimpedance serve``
(the session's served console, tests/web_ui/conftest.py): a failed pick is reported, a pick after a reset with a
fist succeeds, a drop shows a notice, a rejection disappears after a reset, and a browser
opened later does not see an old rejection (issue 18 items 2, 3, 6)."""

from __future__ import annotations

import pytest
from browser_helpers import (
    PAGE_TIMEOUT_MS,
    SERVED_NOTICE_S,
    Serve,
    console_url,
    known_state,
    require_chromium,
)
from browser_helpers import launch as _launch
from console_helpers import wait_for

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")
require_chromium()
#: A pick: opening (< 8 s) + the 7 s protocol, on a loaded host [s].
PICK_TIMEOUT_S = 60.0
PICK = "▶ Pick and lift (one click)"


@pytest.fixture(scope="module")
def serve(served: Serve) -> Serve:
    """The session's served console (tests/web_ui/conftest.py) in its known state."""
    known_state(served)
    return served


@pytest.fixture(scope="module")
def page(playwright, serve: Serve):
    b = _launch(playwright)
    ctx = b.new_context(viewport={"width": 1100, "height": 700})
    pg = ctx.new_page()
    pg.set_default_timeout(PAGE_TIMEOUT_MS)
    pg.goto(console_url(serve.url))
    pg.get_by_text("engine up").first.wait_for(timeout=2 * PAGE_TIMEOUT_MS)
    pg.get_by_text("FDS (flexor)").first.wait_for()  # the controls are built
    yield pg
    ctx.close()
    b.close()


def _shows(pg, text: str) -> bool:
    return pg.get_by_text(text).count() > 0


def _notices(pg) -> str:
    """The left panel's text (for failure messages)."""
    return pg.inner_text("body")[:1500]


def _pick(pg) -> None:
    pg.get_by_role("tab", name="Scenario").click()
    pg.get_by_role("button", name=PICK).click()


def test_a_pick_on_the_empty_table_is_reported_as_failed(page, serve: Serve):
    assert serve.call("POST", "/api/scenario", {"object": "none"}).status_code == 200
    _pick(page)
    # the engine refuses the approach without an object; the pick says so, with the reason
    why = "failed: rejected by the engine: scenario"
    assert wait_for(lambda: _shows(page, why), PICK_TIMEOUT_S, every=0.5), _notices(page)
    assert _shows(page, "the scene has no object")


def test_a_pick_after_a_reset_with_a_fist_lifts_the_mug(page, serve: Serve):
    assert serve.call("POST", "/api/scenario", {"object": "mug"}).status_code == 200
    body = {"fds": 0.8, "edc": 0.0, "source": "synthetic"}
    assert serve.call("PUT", "/api/emg", body).status_code == 200
    assert serve.call("POST", "/api/reset", {}).status_code == 200
    assert wait_for(lambda: serve.state()["motor"]["q"][0] > 1.0, 20.0, every=0.2)  # a fist
    _pick(page)
    ok = wait_for(lambda: _shows(page, "mug lifted and held"), PICK_TIMEOUT_S, every=0.5)
    st = serve.state()
    assert ok, (st["object"], st["arm"], st["motor"], _notices(page))
    assert st["object"]["lifted"] and not st["object"]["damaged"]


def test_a_pull_during_the_hold_drops_the_mug_and_says_so(page, serve: Serve):
    if not serve.state()["object"]["lifted"]:
        pytest.skip("needs the mug held by the previous test")
    body = {"kind": "force", "magnitude": 40.0, "direction": [0.0, 0.0, -1.0], "duration": 1.0}
    assert serve.call("POST", "/api/disturbances", body).status_code == 200
    assert wait_for(lambda: _shows(page, "pull 40.0 N for 1.00 s"), 20.0, every=0.25)
    dropped = wait_for(lambda: serve.state()["object"]["dropped"], 20.0, every=0.2)
    assert dropped, serve.state()["object"]
    assert wait_for(lambda: _shows(page, "mug was dropped"), 20.0, every=0.25)
    assert serve.call("POST", "/api/reset", {}).status_code == 200
    assert wait_for(lambda: not _shows(page, "mug was dropped"), 20.0, every=0.25)


def test_a_rejection_disappears_after_a_reset(page, serve: Serve):
    bad = {"params": {"no_such_gain": 1.0}}  # schema-valid; the controller declares no such
    assert serve.call("PUT", "/api/controller", bad).status_code != 200
    assert wait_for(lambda: _shows(page, "no_such_gain"), 20.0, every=0.25)
    assert serve.call("POST", "/api/reset", {}).status_code == 200
    # the notice goes at once; the toast closes by itself within 6 s
    assert wait_for(lambda: not _shows(page, "no_such_gain"), 20.0, every=0.25)


def test_a_browser_opened_later_does_not_show_an_old_rejection(playwright, page, serve):
    bad = {"params": {"another_missing_gain": 1.0}}
    assert serve.call("PUT", "/api/controller", bad).status_code != 200
    assert wait_for(lambda: _shows(page, "another_missing_gain"), 20.0, every=0.25)
    # the served console's rejections end after SERVED_NOTICE_S (serve --notice-seconds; the
    # default REJECTION_TTL_S, 20 s, is the pure board's, tests/web_ui/test_notices.py)
    gone = wait_for(lambda: not _shows(page, "another_missing_gain"), SERVED_NOTICE_S + 20.0, 0.5)
    assert gone, "the rejection did not expire"
    second = _launch(playwright)
    ctx = second.new_context(viewport={"width": 1100, "height": 700})
    try:
        other = ctx.new_page()
        other.set_default_timeout(PAGE_TIMEOUT_MS)
        other.goto(console_url(serve.url))
        other.get_by_text("engine up").first.wait_for(timeout=2 * PAGE_TIMEOUT_MS)
        other.get_by_text("FDS (flexor)").first.wait_for()  # the GUI (notices first) is in
        assert not _shows(other, "another_missing_gain")
        assert not _shows(other, "Rejected by the engine")
    finally:
        ctx.close()
        second.close()
