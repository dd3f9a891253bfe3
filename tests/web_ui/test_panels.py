"""The panels of issue 18 without an engine: the pure formatting (laws, typed numbers,
EMG drift/MVC/calibration, recording names, haptic devices) and the panels on a real
in-process viser server fed hand-written ``state`` dicts of the wire contract
(docs/protocol.md): gains mirror ``state.controller.params`` unless a user is typing."""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))

from server_helpers import free_port  # noqa: E402

from web_ui.commands_out import CommandSender  # noqa: E402
from web_ui.laws import fill, law_line, laws_markdown  # noqa: E402
from web_ui.panels.controller import ControllerPanel  # noqa: E402
from web_ui.panels.emg import EmgPanel, calibrated_text, drift_text, mvc_text  # noqa: E402
from web_ui.panels.haptics import HapticsPanel, haptics_markdown, level  # noqa: E402
from web_ui.panels.recording import RecordingPanel, check_name, indicator  # noqa: E402
from web_ui.panels.widgets import (  # noqa: E402
    COMMIT_S,
    TOUCH_HOLD_S,
    Bounded,
    PanelContext,
    parse_number,
    show_number,
)
from wire.bus import BusClient, BusConfig  # noqa: E402

K_LAW = {
    "name": "stiffness",
    "template": "K = clamp({k_max}·{a_k}·tanh({b_k}·({emg.fds}+{emg.edc})/2), {k_min}, {k_max})",
    "result": "stiffness",
    "unit": "Nm/rad",
    "source": "001 eq 5",
}


def k_state(fds: float = 0.40, edc: float = 0.41) -> dict:
    """A state message of the contract with the teleimpedance stiffness law's numbers."""
    k = min(max(50.0 * 1.87 * math.tanh(0.579 * (fds + edc) / 2.0), 5.0), 50.0)
    return {
        "controller": {
            "params": {"k_max": 50.0, "a_k": 1.87, "b_k": 0.579, "k_min": 5.0},
            "telemetry": {"stiffness": k},
        },
        "emg": {"fds": fds, "edc": edc},
    }


# ------------------------------------------------------------------ laws
def test_law_filled_with_live_params_emg_and_result():
    k = k_state()["controller"]["telemetry"]["stiffness"]
    line = law_line(K_LAW, k_state())
    assert line == f"K = clamp(50·1.87·tanh(0.579·(0.40+0.41)/2), 5, 50) → {k:.3g} Nm/rad"
    k = k_state(0.8, 0.8)["controller"]["telemetry"]["stiffness"]
    assert law_line(K_LAW, k_state(0.8, 0.8)).endswith(f"→ {k:.3g} Nm/rad")


def test_law_without_values_keeps_names_and_dash():
    assert fill("{k_max}·tanh({emg.fds})", {}, {}) == "k_max·tanh(FDS)"
    assert law_line(K_LAW, {}).endswith("→ – Nm/rad")
    assert fill("{flag} {mode} {x}", {"flag": True, "mode": "stiff", "x": math.nan}, {}) == (
        "True stiff –"
    )
    md = laws_markdown([K_LAW], k_state())
    assert md.startswith("**Active law**") and "(001 eq 5)" in md and "`K = clamp(50·" in md
    assert laws_markdown([], k_state()) == "" and laws_markdown(None, k_state()) == ""


# ------------------------------------------------------------------ typed numbers
@pytest.mark.parametrize(
    ("text", "value"),
    [("1e1", 10.0), ("2e1", 20.0), (" 20 ", 20.0), ("2.5E+1", 25.0), ("1_0", 10.0), (".5", 0.5)],
)
def test_parse_number_takes_what_float_takes(text: str, value: float):
    assert parse_number(text, 0.1, 5000.0, "observer cut-off") == value == float(text)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("abc", "'abc' is not a number"),
        ("", "'' is not a number"),
        ("1e", "'1e' is not a number"),
        ("inf", "not finite"),
        ("nan", "not finite"),
        ("1e9", "1e+09 is outside [0.1, 5000]"),
        ("0.01", "0.01 is outside [0.1, 5000]"),
    ],
)
def test_parse_number_refuses_naming_field_and_range(text: str, why: str):
    with pytest.raises(ValueError, match=r"^observer cut-off: ") as err:
        parse_number(text, 0.1, 5000.0, "observer cut-off")
    assert why in str(err.value) and "[0.1, 5000]" in str(err.value)


def test_show_number_is_short_and_round_trips():
    for v in (10.0, 0.0005, 20.0, 1234.5, 0.7):
        assert float(show_number(v)) == v
    assert show_number(1e1) == "10" and show_number(0.05) == "0.05"


# ------------------------------------------------------------------ EMG, recording, haptics text
def test_emg_drift_mvc_and_calibration_text():
    emg = {"drift": {"fds": 0.123, "edc": 0.02}, "drift_removal": True}
    assert drift_text(emg) == "drift removal on · estimate FDS 0.123 · EDC 0.020"
    assert "off" in drift_text({"drift_removal": False}) and "FDS –" in drift_text({})
    assert mvc_text({"mvc_scale": {"fds": 0.52, "edc": 0.48}}) == (
        "MVC scale FDS 0.52 mV · EDC 0.48 mV"
    )
    done = calibrated_text({"scale": {"fds": 1.25, "edc": 0.9}, "source": "synthetic"})
    assert "done (synthetic)" in done and "FDS 1.25 mV · EDC 0.9 mV" in done


@pytest.mark.parametrize("good", ["run_1", "a", "x" * 64, "s1.v2-b"])
def test_recording_name_accepts_stems(good: str):
    assert check_name(f" {good} ") == good


@pytest.mark.parametrize("bad", ["../x", "a/b", "x" * 65, "a b", "..", "é", "a\\b"])
def test_recording_name_refuses_paths_and_odd_names(bad: str):
    with pytest.raises(ValueError, match=r"^record: name: .*1-64 of A-Za-z0-9_\.-"):
        check_name(bad)


def test_recording_indicator_shows_path_messages_and_megabytes():
    assert indicator(None) == "○ not recording"
    line = indicator({"path": "/r/a.mcap", "written": 1200, "dropped": 0, "bytes": 2_500_000})
    assert "● recording" in line and "`/r/a.mcap`" in line
    assert "1200 messages" in line and "2.50 MB" in line
    assert "– MB" not in line and "–" in indicator({"path": "p", "written": 3})


def test_haptics_table_names_motors_by_location_and_saturation():
    h = {
        "mode": "half",
        "cuff": {"force": 14.0, "pressure": 7.0},
        "vibro": {"volts": [0.9, 1.8, 0.0, 0.0]},
        "electro": {"frequency": 50.0, "grade": 4, "current": 10.0},
    }
    md = haptics_markdown(h)
    assert "drives cuff + thumb, index motors + electrotactile" in md
    assert "| cuff force | 14.00 N / 14 N (100 %) · **saturated** |" in md
    assert "| vibro 1 thumb | 0.90 V / 1.8 V (50 %) |" in md
    assert "| vibro 2 index | 1.80 V / 1.8 V (100 %) · **saturated** |" in md
    assert "| vibro 3 middle | 0.00 V / 1.8 V (0 %) (off in this mode) |" in md
    assert "vibro 4 ring" in md and "7.00 kPa" in md
    assert "50.0 Hz" in md and "| electrotactile grade | 4 / 8 |" in md and "10.00 mA" in md
    assert "saturated" not in level(13.0, 14.0, "N") and level(None, 14.0, "N") == "–"
    assert "drives nothing" in haptics_markdown({"mode": "off"}) and "–" in haptics_markdown({})


# ------------------------------------------------------------------ panels on a real viser server
class Panels:
    """Controller, EMG, recording and haptics panels on one in-process viser server, with a
    bus client that has no engine (nothing can be sent; refusals still count)."""

    def __init__(self) -> None:
        self.server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        self.client = BusClient(BusConfig(f"panels{free_port()}", connect=()))
        self.notes: list[tuple[str, str, str]] = []
        self.sender = CommandSender(self.client, lambda *a: self.notes.append(a))
        self.ctx = PanelContext(self.server, self.sender)
        info = {
            "controller": {
                "name": "teleimpedance",
                "modes": ["stiff", "compliant", "teleimpedance"],
                "params": [
                    {"name": "k_stiff", "default": 40.0, "min": 5.0, "max": 50.0, "unit": "N"},
                    {"name": "observer_cutoff", "default": 20.0, "min": 0.1, "max": 5000.0},
                ],
                "laws": [K_LAW],
            }
        }
        self.controller = ControllerPanel(self.ctx, info)
        self.emg = EmgPanel(self.ctx)
        self.recording = RecordingPanel(self.ctx)
        self.haptics = HapticsPanel(self.ctx)

    def close(self) -> None:
        self.server.stop()
        self.client.close()


@pytest.fixture(scope="module")
def panels() -> Iterator[Panels]:
    p = Panels()
    yield p
    p.close()


def test_gains_follow_state_params_unless_being_typed(panels: Panels):
    c = panels.controller
    box = c.gains["k_stiff"]
    now = time.monotonic()
    state = {"controller": {"params": {"k_stiff": 25.0, "observer_cutoff": 20.0}}}
    c.sync(state, now)
    assert box.value == 25.0 and box.handle.value == "25"  # e.g. set over REST
    box.handle.value = "3"  # a user starts typing: not overwritten while pending
    c.sync({"controller": {"params": {"k_stiff": 30.0}}}, time.monotonic())
    assert box.handle.value == "3" and box.pending is not None
    refused = panels.sender.refused
    c.sync(state, time.monotonic() + COMMIT_S + 0.01)  # committed: 3 is out of range
    assert panels.sender.refused == refused + 1 and box.handle.value == "25"
    assert "[5, 50]" in panels.sender.last_reason
    c.sync({"controller": {"params": {"k_stiff": 30.0}}}, time.monotonic() + TOUCH_HOLD_S + 1)
    assert box.handle.value == "30" and box.value == 30.0
    c.sync({"controller": {}}, time.monotonic() + 10)  # an engine without params: unchanged
    assert box.value == 30.0


def test_haptic_gains_follow_state(panels: Panels):
    c = panels.controller
    c.sync({"haptics": {"gains": {"cuff_gain": 12.5}}}, time.monotonic() + 20)
    assert c.haptic_gains["cuff_gain"].handle.value == "12.5"


def test_active_law_refreshed_from_state(panels: Panels):
    c = panels.controller
    c.sync(k_state(), time.monotonic() + 30)
    assert "K = clamp(50·1.87·tanh(0.579·(0.40+0.41)/2), 5, 50) → " in c.law.content
    k = k_state(1.0, 1.0)["controller"]["telemetry"]["stiffness"]
    c.sync(k_state(1.0, 1.0), time.monotonic() + 30)
    assert "(1.00+1.00)" in c.law.content and f"→ {k:.3g} Nm/rad" in c.law.content


def test_emg_panel_drift_mvc_and_calibration_countdown(panels: Panels):
    e = panels.emg
    t0 = time.monotonic()
    emg = {"fds": 0.4, "edc": 0.41, "drift": {"fds": 0.1, "edc": 0.0}, "drift_removal": True}
    emg["mvc_scale"] = {"fds": 0.5, "edc": 0.6}
    e.sync({"emg": emg}, t0)
    assert "drift removal on" in e.drift.content and "0.100" in e.drift.content
    assert "FDS 0.5 mV" in e.mvc.content and "co-contraction 0.81 (0–2)" in e.processed.content
    e.on_event({"type": "emg_calibration", "seconds": 5.0}, t0)
    e.sync({"emg": emg}, t0 + 2.0)  # no remaining_s in the state: the local countdown
    assert "3.0 s left" in e.calibration.content
    e.sync({"emg": {**emg, "calibration": {"remaining_s": 1.25}}}, t0 + 2.1)
    assert "1.2 s left" in e.calibration.content  # the engine's own countdown wins
    e.on_event({"type": "emg_calibrated", "scale": {"fds": 0.9, "edc": 0.8}, "source": "x"})
    e.sync({"emg": emg}, t0 + 3.0)
    assert "done (x)" in e.calibration.content and "FDS 0.9 mV" in e.calibration.content


def test_recording_panel_refuses_a_path_and_shows_events(panels: Panels):
    r = panels.recording
    refused = panels.sender.refused
    r.name.value = "../etc/x"
    assert not r.start() and panels.sender.refused == refused + 1
    assert "record: name:" in panels.sender.last_reason
    r.sync({"timing": {"recording": {"path": "/d/run.mcap", "written": 10, "bytes": 1e6}}})
    assert "● recording" in r.indicator.content and "1.00 MB" in r.indicator.content
    r.on_event({"type": "recording_stopped", "path": "/d/run.mcap", "written": 10, "bytes": 1e6})
    assert "Recording stopped: `/d/run.mcap` (10 messages, 1.00 MB)" == r.message.content
    r.sync({"timing": {}})
    assert r.indicator.content == "○ not recording"
    r.apply_info({"recording": {"dir": "/d"}})
    assert "`/d`" in r.dir.content


def test_haptics_panel_from_state(panels: Panels):
    panels.haptics.sync({"haptics": {"mode": "full", "vibro": {"volts": [0.1, 0.2, 0.3, 0.4]}}})
    assert "vibro 4 ring | 0.40 V" in panels.haptics.table.content


def test_the_write_gate_is_per_thread(panels: Panels):
    """While the render thread writes controls (``PanelContext.writing``), a user's event on
    another thread (viser's) is not taken for the console's own: the Scenario panel's object
    pick, mirrored state in the EMG panel at the same moment, must still send."""
    ctx = panels.ctx
    seen: dict[str, bool] = {}
    inside, release = threading.Event(), threading.Event()

    def render() -> None:
        with ctx.writing():
            seen["writer"] = ctx.quiet
            with ctx.writing():  # nested: still quiet after the inner block
                pass
            seen["writer_after_nested"] = ctx.quiet
            inside.set()
            release.wait(10.0)

    t = threading.Thread(target=render)
    t.start()
    assert inside.wait(10.0)
    seen["other"] = ctx.quiet  # this thread: a user's callback
    release.set()
    t.join(10.0)
    assert seen == {"writer": True, "writer_after_nested": True, "other": False}
    assert ctx.quiet is False and ctx.gate() is True


def test_a_controls_own_write_gate_is_per_thread(panels: Panels):
    """While the render thread mirrors the engine's value into a slider (``set_quietly``:
    viser runs the slider's callbacks in that thread), a user's move of the same slider,
    delivered on another thread, is still applied (one flag for every thread dropped it)."""
    sent: list[float] = []
    handle = panels.server.gui.add_slider(
        "per-thread", min=0.0, max=1.0, step=0.01, initial_value=0.1
    )
    bounded = Bounded(handle, 0.0, 1.0, sent.append, panels.ctx.refuse, panels.ctx.gate, "x")
    inside, release = threading.Event(), threading.Event()
    holder: dict[str, int | None] = {"thread": None}

    def hold(_event: object) -> None:  # the render thread stays inside set_quietly
        if threading.get_ident() == holder["thread"]:
            inside.set()
            release.wait(10.0)

    handle.on_update(hold)

    def mirror() -> None:
        holder["thread"] = threading.get_ident()
        bounded.set_quietly(0.3)

    t = threading.Thread(target=mirror)
    t.start()
    try:
        assert inside.wait(10.0), "viser did not run the callbacks in the assigning thread"
        handle.value = 0.7  # a user's move, on this thread
    finally:
        release.set()
        t.join(10.0)
    assert sent == [0.7]  # the mirrored 0.3 was not sent, the user's 0.7 was
    assert bounded.value == 0.7
