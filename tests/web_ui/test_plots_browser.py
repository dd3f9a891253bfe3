"""The live plots in real headless Chromium (Debian's, Playwright) at 1600x900, against a
real engine subprocess and an in-process console (conftest ``running``): every group's
charts exist with the fixed -10..0 s window and physical ranges, events are marked, and
Export CSV downloads the shown window."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator

import pytest
from browser_helpers import PAGE_TIMEOUT_MS, console_url, launch, require_chromium
from console_helpers import RunningConsole, wait_for

from web_ui.plot_specs import GROUPS

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")
require_chromium()

#: uPlot charts registered by viser's client (window.__viserTestpoints.uplots): title,
#: x range, y ranges (scale -> [min, max]) and the y tick labels of axis 1.
_CHARTS_JS = """() => {
  const reg = (window.__viserTestpoints || {}).uplots || {};
  return Object.values(reg).map(({chart}) => ({
    title: chart.root.querySelector('.u-title')?.textContent || '',
    x: [chart.scales.x.min, chart.scales.x.max],
    y: Object.fromEntries(Object.entries(chart.scales).filter(([k]) => k !== 'x')
         .map(([k, s]) => [k, [s.min, s.max]])),
    labels: chart.axes[1]._values || [],
    n: chart.data[0].length,
    canvas: chart.root.querySelectorAll('canvas').length,
  }));
}"""


@pytest.fixture(scope="module")
def page(running: RunningConsole) -> Iterator:
    with sync_api.sync_playwright() as p:
        b = launch(p)
        ctx = b.new_context(viewport={"width": 1600, "height": 900}, accept_downloads=True)
        pg = ctx.new_page()
        pg.set_default_timeout(PAGE_TIMEOUT_MS)
        pg.goto(console_url(running.url))
        pg.wait_for_function(
            "() => Object.keys((window.__viserTestpoints || {}).uplots || {}).length >= 3",
            timeout=2 * PAGE_TIMEOUT_MS,
        )
        yield pg
        ctx.close()
        b.close()


def _charts(pg) -> list[dict]:
    return pg.evaluate(_CHARTS_JS)


def _show(running: RunningConsole, group: str) -> None:
    """Select `group` in the console's selector (server side: Playwright's clicks wait for
    animation frames, which a software-rendered WebGL scene on a loaded 2-core machine
    delivers too rarely; the browser still receives and draws the change)."""
    running.console.plots.selector.value = group


#: Per group: the browser builds a group's charts when it is shown, and a loaded 2-core host
#: (load ~5, SwiftShader) took over 90 s for one group; the wait ends when they are drawn.
GROUP_WAIT_S = 180.0


@pytest.mark.timeout(900)
def test_every_group_shows_all_its_charts_at_fixed_ranges(page, running: RunningConsole):
    plots = running.console.plots
    assert wait_for(lambda: "Grasp" in plots.selector.options, 20)
    for group in plots.selector.options:
        _show(running, group)
        titles = [s.title for s in plots.specs if s.group == group]

        def ready(titles=titles):
            got = _charts(page)
            shown = [c for c in got if c["title"] in titles]
            return shown if len(shown) == len(titles) and all(c["n"] > 20 for c in shown) else None

        shown = wait_for(ready, GROUP_WAIT_S, 0.25)
        assert shown, f"{group}: charts {titles} not all drawn: {_charts(page)}"
        for c in shown:
            assert c["canvas"] >= 1
            assert c["x"] == [-10, 0], c  # the fixed window, also right after start
        if group == "Operator":
            cuff = next(c for c in shown if c["title"].startswith("Cuff"))
            assert cuff["y"]["N"] == [0, 14] and cuff["y"]["kPa"] == [0, 7]
            assert cuff["labels"] == ["0", "5", "10"]
            emg = next(c for c in shown if c["title"].startswith("EMG"))
            assert emg["y"]["a"] == [0, 1] and emg["y"]["c"] == [0, 2]
            vib = next(c for c in shown if c["title"].startswith("Vibro"))
            assert vib["y"]["V"] == [0, 1.8]
            assert vib["labels"] == ["0.0", "0.5", "1.0", "1.5"]  # decimals of the step
    assert set(plots.selector.options) <= set(GROUPS)
    _show(running, "Operator")


def test_export_csv_downloads_the_shown_window_with_markers(page, running: RunningConsole):
    plots, client = running.console.plots, running.client
    _show(running, "Operator")
    client.put("reset", {})  # a marked event; the window restarts at the engine's t = 0
    assert wait_for(lambda: "reset" in plots.events_md.content, 10), plots.events_md.content
    # a full window: 10.5 s of the engine's time, which on a slow host runs below real time
    assert wait_for(lambda: (plots.buffer.last_t or 0) > 10.5, 120, 0.2)
    client.put("emg", {"fds": 1.5, "edc": 0.0, "source": "synthetic"})  # refused: marked
    assert wait_for(lambda: "rejected" in plots.events_md.content, 10), plots.events_md.content
    with page.expect_download(timeout=PAGE_TIMEOUT_MS) as dl:
        # a DOM click event (no actionability wait, see _show) on the real button
        page.get_by_role("button", name="Export CSV").dispatch_event("click")
    path = dl.value.path()
    assert dl.value.suggested_filename.endswith(".csv")
    rows = list(csv.reader(io.StringIO(open(path).read())))
    head, body = rows[0], rows[1:]
    assert head[0] == "t [s]" and head[-1] == "events"
    for spec in plots.specs:  # every series of every plot, with its unit
        for tr in spec.traces:
            assert f"{spec.title}: {tr.label}" in head
    assert "Cuff (squeeze on the upper arm): force [N]" in head
    t = [float(r[0]) for r in body]
    assert 9.5 <= t[-1] - t[0] <= 10.0 + 1e-6, (t[0], t[-1])
    assert len(body) > 50  # every sample taken (one per scene frame, <= 30 Hz), not decimated
    fds = head.index("EMG (processed activations): FDS")
    assert all(r[fds] != "" for r in body)
    assert any("rejected" in r[-1] for r in body)  # the marker, on its row


def test_pause_freezes_the_display_while_sampling_continues(page, running: RunningConsole):
    plots = running.console.plots
    _show(running, "Operator")
    first = """() => Object.values(window.__viserTestpoints.uplots)
        .map(({chart}) => chart.data[1][chart.data[1].length - 1]).join(',')
        + '|' + Object.values(window.__viserTestpoints.uplots).length"""
    page.get_by_role("button", name="Pause").dispatch_event("click")
    assert wait_for(lambda: plots.paused, 10)
    page.get_by_role("button", name="Resume").wait_for(state="attached")
    t0, frozen = plots.buffer.last_t, page.evaluate(first)
    assert wait_for(lambda: (plots.buffer.last_t or 0) > (t0 or 0) + 1.0, 20)  # sampling goes on
    assert page.evaluate(first) == frozen  # the display does not
    with page.expect_download(timeout=PAGE_TIMEOUT_MS) as dl:
        page.get_by_role("button", name="Export PNG").dispatch_event("click")
    png = open(dl.value.path(), "rb").read()
    assert dl.value.suggested_filename.endswith(".png") and png[:4] == b"\x89PNG"
    page.get_by_role("button", name="Resume").dispatch_event("click")
    assert wait_for(lambda: not plots.paused, 10)
    updates = plots.updates
    assert wait_for(lambda: plots.updates > updates + 3, 10)
