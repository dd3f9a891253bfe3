"""The console across live hand switches (issue 15): the plot rebuild for a hand without the
shown plot group (real viser server), :class:`web_ui.hand_switch.HandSwitchWatch`'s notices
(pure), and the console on a real engine switched SoftHand → KIT (Motors group shown) →
SoftHand → IH2 → SoftHand: it keeps drawing, its panels follow and it says so; a stalled
render thread is reported on stderr with its stack."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest
import viser
from console_helpers import RunningConsole, info_for, wait_for
from server_helpers import free_port

from web_ui.hand_switch import RETRY_S, SLOW_S, HandSwitchWatch, info_hand
from web_ui.plots import LivePlots, marker_label, plots_for

#: Generous [s]: a loaded 2-core host; a healthy rebuild takes well under a second.
REBUILD_TIMEOUT_S = 30.0


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    s = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield s
    s.stop()


def test_a_rebuild_without_the_shown_group_returns(server: viser.ViserServer):
    """The KIT hand's Motors group shown, then the SoftHand's plots (no Motors group): the
    selector falls back to a group the new plots have. The old code set the selector under
    the plots' lock, and viser runs its ``on_update`` (which takes that lock) right there:
    the rebuild never returned (the console's render thread hung inside ``atomic()``)."""
    kit = plots_for(info_for("kit_soft", "grasp_phases"))
    soft = plots_for(info_for("softhand", "teleimpedance"))
    assert any(p.group == "Motors" for p in kit) and not any(p.group == "Motors" for p in soft)
    plots = LivePlots(server, kit)
    plots.selector.value = "Motors"  # as a user's pick: the callback shows the group
    assert [h.visible for h in plots.handles] == [p.group == "Motors" for p in kit]
    done = threading.Event()

    def rebuild() -> None:
        plots.set_specs(soft)
        done.set()

    threading.Thread(target=rebuild, daemon=True).start()
    assert done.wait(10.0), "LivePlots.set_specs hung (the selector's callback and its lock)"
    assert "Motors" not in plots.selector.options and plots.group == plots.selector.options[0]
    assert [h.visible for h in plots.handles] == [p.group == plots.group for p in soft]
    plots.remove()


def test_the_hand_switch_is_marked_on_the_plots():
    assert marker_label({"type": "hand_changed", "hand": "ih2", "t": 0.0}) == "hand ih2"


# ---------------------------------------------------------------------- HandSwitchWatch
def test_a_switch_is_announced_then_reported_with_its_time():
    w = HandSwitchWatch()
    assert w.applied("softhand", 0.0) is None  # the first info: nothing switched
    assert w.on_hand("softhand", 1.0) is None and w.lag(1.0) is None
    n = w.on_event({"type": "hand_changed", "hand": "kit_soft"}, 2.0)
    assert n is not None and (n.level, n.title) == ("info", "Hand switch")
    assert "kit_soft" in n.text and "softhand" in n.text
    assert w.on_hand("kit_soft", 2.1) is None  # the same switch: said once
    assert w.lag(2.5) == pytest.approx(0.5)
    assert w.applied("softhand", 2.2) is None and w.target == "kit_soft"  # an older info
    done = w.applied("kit_soft", 2.75)
    assert done is not None and (done.level, done.title) == ("ok", "Hand switched")
    rebuilt = "softhand → kit_soft: controls, plots and 3D view rebuilt"
    assert done.text == f"{rebuilt} 0.8 s after the engine's switch"
    assert w.target is None and w.shown == "kit_soft" and w.lag(3.0) is None


def test_a_slow_switch_warns_once_and_asks_for_info_again():
    w = HandSwitchWatch()
    w.applied("softhand", 0.0)
    assert not w.want_info(0.0)  # the console shows the engine's hand
    assert w.on_hand("ih2", 10.0) is not None
    assert w.want_info(10.0) and not w.want_info(10.0 + RETRY_S / 2)
    assert w.want_info(10.0 + RETRY_S)
    assert w.on_hand("ih2", 10.0 + SLOW_S / 2) is None
    slow = w.on_hand("ih2", 10.0 + SLOW_S)
    assert slow is not None and (slow.level, slow.title) == ("warn", "Hand switch slow")
    assert "still shows softhand 10 s after the engine switched to ih2" in slow.text
    assert w.on_hand("ih2", 11.0 + SLOW_S) is None
    assert w.applied("ih2", 30.0) is not None and not w.want_info(40.0)


def test_a_failed_rebuild_is_reported_once_per_error_and_retried():
    w = HandSwitchWatch()
    w.applied("softhand", 0.0)
    err = w.failed("kit_soft", ValueError("no motors"), 1.0)
    assert err is not None and (err.level, err.title) == ("error", "Hand switch failed")
    assert "kit_soft (ValueError: no motors)" in err.text and "still shows softhand" in err.text
    assert w.failed("kit_soft", ValueError("no motors"), 3.0) is None
    assert w.want_info(3.0)  # retried
    assert w.failed("kit_soft", KeyError("x"), 5.0) is not None  # a new error is said
    assert w.failed("softhand", ValueError("any"), 6.0) is None  # not a switch


def test_a_switch_back_before_the_console_followed_ends_quietly():
    w = HandSwitchWatch()
    w.applied("softhand", 0.0)
    assert w.on_hand("ih2", 1.0) is not None
    assert w.on_hand("softhand", 1.1) is None and w.target is None and not w.want_info(5.0)
    assert w.on_hand(None, 2.0) is None and w.on_hand(3, 2.0) is None  # not a hand name
    assert info_hand({"hand": {"name": "ih2"}}) == "ih2" and info_hand({}) is None


# ---------------------------------------------------------------------- the console, live
def _switch(rc: RunningConsole, hand: str) -> None:
    """Switch the engine to `hand` from the console's hand picker and wait until the
    console shows it: panels, plots and frames going on."""
    c = rc.console
    c.controls.controller.hand_panel.hand.value = hand
    assert rc.client.wait_state(lambda s: s["hand"] == hand, timeout=20.0), hand
    assert wait_for(lambda: c.hand_switch.shown == hand, REBUILD_TIMEOUT_S, every=0.1), (
        f"the console still shows {c.hand_switch.shown} (target {c.hand_switch.target})"
    )
    assert c.controls.controller.hand_panel.hand.value == hand
    frames = c.frames
    assert wait_for(lambda: c.frames > frames + 10, REBUILD_TIMEOUT_S, every=0.1), (
        "the console's render thread stopped after the switch"
    )
    assert wait_for(lambda: "Hand switched" in c.message.content, 10.0, every=0.1), (
        c.message.content
    )
    assert f"→ {hand}" in c.message.content


def test_live_switches_keep_the_console_drawing_and_say_so(running: RunningConsole):
    c = running.console
    try:
        _switch(running, "kit_soft")
        assert wait_for(lambda: "Motors" in c.plots.selector.options, 10.0, every=0.1)
        c.plots.selector.value = "Motors"  # the group the SoftHand lacks, as in the browser
        for hand in ("softhand", "ih2", "softhand"):
            _switch(running, hand)
        assert c.plots.group in c.plots.selector.options
        assert set(c.controls.gains) >= {"k_stiff", "observer_cutoff"}  # the SoftHand's
        assert wait_for(lambda: "hand softhand" in c.plots.events_md.content, 10.0, every=0.1)
    finally:
        c.controls.controller.hand_panel.hand.value = "softhand"
        running.client.wait_state(lambda s: s["hand"] == "softhand", timeout=20.0)


def test_a_stalled_render_thread_is_reported_with_its_stack(running: RunningConsole, capfd):
    """The render thread held up (the lock it takes at the start of each frame held here,
    as a hung rebuild would hold it up): the console prints, once, how long it has drawn
    nothing and where the thread is, and that it draws again once released."""
    c = running.console
    assert wait_for(lambda: c.hand_switch.target is None and c.frames > 0, 20.0)
    err: list[str] = []

    def said(text: str) -> bool:
        err.append(capfd.readouterr().err)
        return text in "".join(err)

    c.stall_s = 0.5
    stalls = c.stalls
    try:
        with c._lock:  # noqa: SLF001 - the fault: a frame that cannot start
            assert wait_for(lambda: said("no scene frame for"), 10.0, every=0.05), err
            frames = c.frames
            assert not wait_for(lambda: c.frames > frames, 1.0, every=0.05)  # still held up
        assert c.stalls == stalls + 1  # once per stall
        assert "web_ui/console.py" in "".join(err) and ", in frame\n" in "".join(err), err
        assert wait_for(lambda: said("drawing again after"), 10.0, every=0.05), err
        assert c.frames > frames
    finally:
        c.stall_s = 10.0
