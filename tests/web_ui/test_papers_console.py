"""The console's parts for the papers' hands and controllers (issues 15-18), without an
engine: the object library and its picker labels, the controller status line, per-motor and
hand-sensor plots, the friction estimate's notice and line. ``info`` is built from the real
hand and controller declarations (``HandEntry.as_dict``, ``ControllerSpec.as_dict``); the
panels run on a real in-process viser server."""

from __future__ import annotations

import math
import sys
import time
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import viser

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))

from console_helpers import info_for  # noqa: E402
from server_helpers import free_port  # noqa: E402

from sim import kit_sensors  # noqa: E402
from sim.objects import get_object, object_library, object_names  # noqa: E402
from web_ui.commands_out import CommandSender  # noqa: E402
from web_ui.controller_status import motor_names, status_line, status_signals  # noqa: E402
from web_ui.hand_panel import INTENTS, intent_buttons  # noqa: E402
from web_ui.notices import NoticeBoard, notice_for  # noqa: E402
from web_ui.panels.controller import ControllerPanel  # noqa: E402
from web_ui.panels.scenario import (  # noqa: E402
    ScenarioPanel,
    friction_line,
    object_label,
    picker_label,
)
from web_ui.panels.widgets import PanelContext  # noqa: E402
from web_ui.pick_and_lift import PICK_FDS  # noqa: E402
from web_ui.plot_specs import (  # noqa: E402
    EXTRA_RANGES,
    MAX_EXTRA_ELEMENTS,
    PHYSICAL_RANGES,
    extra_element_names,
    extra_sizes,
    plots_for,
)
from wire.bus import BusClient, BusConfig  # noqa: E402
from wire.messages import ObjectInfo  # noqa: E402


# ------------------------------------------------------------------ object library
def test_object_library_describes_every_object_per_the_contract():
    lib = object_library()
    assert list(lib) == list(object_names()) and "none" not in lib
    for name, entry in lib.items():
        ObjectInfo.model_validate(entry)  # the wire type of info.object_library
        spec = get_object(name)
        assert entry["mass"] == pytest.approx(spec.mass * spec.chain)
        assert len(entry["size"]) == 3 and all(0 < v < 0.5 for v in entry["size"]), name
        assert entry["friction"] == spec.friction
        assert (entry["crush_force"] is None) == (not math.isfinite(spec.fragility))
    egg = lib["egg"]
    # the egg's ellipsoid (half axes 22, 22, 29 mm) lies on its side: 58 mm along x
    assert egg["size"] == pytest.approx([0.058, 0.044, 0.044])
    assert egg["crush_force"] == 15.0 and egg["surface"] == "shell" and not egg["soft"]
    assert lib["soft_ball"]["soft"] and lib["bottle"]["crush_force"] is None
    assert lib["tied_blocks"]["mass"] == pytest.approx(0.3)  # three 0.1 kg blocks


def test_picker_and_object_line_show_properties_not_raw_ids():
    lib = object_library()
    assert picker_label("egg", lib) == "egg · 60 g · 58×44×44 mm · breaks > 15 N"
    assert picker_label("soft_ball", lib).endswith("· soft")
    assert picker_label("egg", None) == "egg"  # an engine without the library
    line = object_label("egg", lib)
    assert "**egg** · 60 g · 58×44×44 mm · shell μ 0.50 · breaks above 15 N · rigid" in line
    assert "raw egg" in line  # the description on the next line
    assert "not fragile" in object_label("bottle", lib)
    assert "fragility: not published" in object_label("egg", None, 0.06, (0.058, 0.044, 0.044))


# ------------------------------------------------------------------ controller status
def test_status_line_names_each_motor_from_the_hand():
    info = info_for("kit_soft", "grasp_phases")
    sig = status_signals(info)
    assert ("phase", False) in sig and ("mode", False) in sig
    names = motor_names(info)
    assert len(names) == 3
    # a per-motor phase (a list) is shown per motor, named from info.hand.motors
    line = status_line(
        (("mode", False), ("phase", True), ("place", False)),
        {"mode": "grasp_phases", "phase": ["load", "load", "reach"], "place": False},
        names,
    )
    head, row = line.split("  \n")
    assert head == "**Controller status:** mode: grasp_phases · place: no"
    assert row == f"phase: {names[0]}: load · {names[1]}: load · {names[2]}: reach"
    ih2 = info_for("ih2", "ih2_force_slip")
    line = status_line(status_signals(ih2), {"mode": "force", "grasp": "pinch"})
    assert line == "**Controller status:** mode: force · grasp: pinch"
    assert status_line((), {"mode": "x"}) == ""
    assert "armed: –" in status_line(status_signals(info_for("softhand", "slip_reflex")), {})


# ------------------------------------------------------------------ plots
def _by_title(specs):
    return {s.title: s for s in specs}


def test_ih2_per_motor_telemetry_is_plotted_per_unit_with_motor_names():
    info = info_for("ih2", "ih2_force_slip")
    specs = plots_for(info)
    motors = [s for s in specs if s.group == "Motors"]
    names = motor_names(info)
    assert len(motors) == 2 and len(names) == 5
    slider = _by_title(motors)["slider, slider_ref per motor"]
    labels = [t.label for t in slider.traces]
    assert labels[:5] == [f"{n} slider [count]" for n in names]
    assert labels[5:] == [f"{n} slider_ref [count]" for n in names]
    assert (slider.axes[0].lo, slider.axes[0].hi) == PHYSICAL_RANGES["count"] == (0.0, 255.0)
    state = {"controller": {"telemetry": {"slider": [10.0, 20.0, 30.0, 40.0, 50.0]}}}
    assert slider.traces[2].get(state) == 30.0 and slider.traces[7].get(state) is None
    current = _by_title(motors)["current_cmd per motor"]
    limit = max(m["current_limit"] for m in info["hand"]["motors"])
    assert (current.axes[0].lo, current.axes[0].hi) == (-limit, limit)
    assert max(sum(s.group == g for s in specs) for g in ("Motors", "Controller")) <= 3


def test_ih2_fsr_chart_holds_forces_and_references_on_one_newton_axis_and_alpha_shows():
    specs = plots_for(info_for("ih2", "ih2_force_slip"))
    ctl = [s for s in specs if s.group == "Controller"]
    fsr = next(s for s in ctl if any("fsr_thumb" in t.label for t in s.traces))
    n_axis = next(a for a in fsr.axes if a.label == "[N]")
    on_n = {t.label for t in fsr.traces if t.scale == n_axis.scale}
    assert {"fsr_thumb [N]", "fsr_index [N]", "f_ref_thumb [N]", "f_ref_index [N]"} <= on_n
    assert (n_axis.lo, n_axis.hi) == (0.0, 20.0)  # the FSRs' 0-20 N, the f_ref range
    labels = {t.label for s in ctl for t in s.traces}
    assert "alpha [-]" in labels


def test_kit_pwm_and_barometer_targets_per_motor():
    specs = plots_for(info_for("kit_soft", "grasp_phases"))
    motors = _by_title([s for s in specs if s.group == "Motors"])
    pwm, fbar = motors["pwm per motor"], motors["f_bar, target per motor"]
    assert (pwm.axes[0].lo, pwm.axes[0].hi) == (-100.0, 100.0) and len(pwm.traces) == 3
    assert (fbar.axes[0].lo, fbar.axes[0].hi) == (0.0, kit_sensors.BARO_MAX)
    assert len(fbar.traces) == 6


def _kit_sensor_info() -> dict[str, Any]:
    """``info`` with the KIT hand's sensor channels per the contract (info.hand.extra,
    extra_units), and a state whose ``hand_extra`` has their flattened shapes."""
    info = info_for("kit_soft", "grasp_phases")
    info["hand"]["extra"] = ["barometer", "hall", "proximity", "accel_window", "joint_angle"]
    info["hand"]["extra_units"] = {
        "barometer": "mbar",
        "hall": "N",
        "proximity": "-",
        "accel_window": "LSB",
        "joint_angle": "rad",
    }
    return info


def test_hand_sensor_plots_one_chart_per_unit_a_series_per_element():
    info = _kit_sensor_info()
    fingers = info["hand"]["fingers"]
    state = {
        "hand_extra": {
            "barometer": [float(i) for i in range(20)],
            "hall": [0.0] * 15,
            "proximity": [1.0] * 5,
            "accel_window": [0.0] * 480,
            "joint_angle": [0.1] * 15,
        }
    }
    sizes = extra_sizes(state)
    assert sizes["barometer"] == 20
    assert not [s for s in plots_for(info) if s.group == "Sensors"]  # before any state
    sensors = _by_title([s for s in plots_for(info, sizes) if s.group == "Sensors"])
    assert set(sensors) == {
        "Hand sensors: barometer",
        "Hand sensors: hall",
        "Hand sensors: proximity",
        "Hand sensors: joint_angle",
    }  # accel_window: 480 elements, a window of samples, not plotted
    assert sizes["accel_window"] > MAX_EXTRA_ELEMENTS
    baro = sensors["Hand sensors: barometer"]
    assert baro.traces[0].label == f"barometer {fingers[0]} 1 [mbar]"
    assert baro.traces[7].label == f"barometer {fingers[1]} 4 [mbar]"
    assert baro.traces[7].get(state) == 7.0
    assert (baro.axes[0].lo, baro.axes[0].hi) == (0.0, kit_sensors.BARO_MAX)
    assert EXTRA_RANGES["mbar"][1] == kit_sensors.BARO_MAX
    prox = sensors["Hand sensors: proximity"]
    assert [t.label for t in prox.traces] == [f"proximity {f} [-]" for f in fingers]
    assert (prox.axes[0].lo, prox.axes[0].hi) == (0.0, 1.0)
    assert extra_element_names("x", 3, ["a", "b"]) == ["x[0]", "x[1]", "x[2]"]
    # a hand without extra sensors: no Sensors group
    assert not [s for s in plots_for(info_for("softhand"), {}) if s.group == "Sensors"]


# ------------------------------------------------------------------ friction estimate
EST = {
    "type": "friction_estimate",
    "object": "block_sandpaper",
    "surface": "sandpaper40",
    "mu_true": 1.0,
    "mu_t": 0.98,
    "mu_r": 0.004,
    "mu_r_true": 0.005,
    "error": -0.02,
    "fingers": ["thumb", "middle"],
    "reason": None,
}


def test_friction_estimate_notice_and_line():
    n = notice_for(EST, 0.0)
    assert n is not None and n.level == "ok" and n.key == "friction"
    assert n.text == (
        "block_sandpaper: μ_T 0.98 vs true 1.00, error -0.02 (-2 %) · μ_R 4.00 mm vs true 5.00 mm"
        " · from thumb, middle"
    )
    none = {**EST, "mu_t": None, "mu_r": None, "error": None, "reason": "no tip contact"}
    n = notice_for(none, 0.0)
    assert n is not None and n.level == "warn" and "no estimate (no tip contact)" in n.text
    board = NoticeBoard()
    board.on_event(EST, 0.0)
    assert "Friction estimate" in board.markdown(1.0) and board.markdown(100.0) == ""
    line = friction_line({k: v for k, v in EST.items() if k != "type"})
    assert line.startswith("friction (block_sandpaper): μ_T 0.98 (true 1.00, −2 %)")
    assert "· μ_R 4.00 mm (true 5.00 mm, −20 %) ·" in line
    no_truth = friction_line({**EST, "mu_r_true": None})
    assert "μ_R 4.00 mm ·" in no_truth and "true 5.00 mm" not in no_truth
    assert "no estimate: no tip contact" in friction_line(none)
    assert friction_line(None).startswith("friction: –")


# ------------------------------------------------------------------ panels on a real viser server
class Panels:
    """Scenario and controller panels on one viser server, a bus client without engine."""

    def __init__(self) -> None:
        self.server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        self.client = BusClient(BusConfig(f"papers{free_port()}", connect=()))
        self.sender = CommandSender(self.client, lambda *a: None)
        self.ctx = PanelContext(self.server, self.sender)
        self.info = {
            **info_for("kit_soft", "grasp_phases"),
            "objects": ["none", *object_names()],
            "object_library": object_library(),
            "model": {"object": "mug"},
        }
        self.scenario = ScenarioPanel(self.ctx, self.info, lambda grip: None)
        self.controller = ControllerPanel(self.ctx, self.info)

    def close(self) -> None:
        self.server.stop()
        self.client.close()


@pytest.fixture(scope="module")
def panels() -> Iterator[Panels]:
    p = Panels()
    yield p
    p.close()


def test_scenario_picker_labels_map_back_to_names(panels: Panels):
    sc = panels.scenario
    assert sc.selected == "mug" and sc.object.value.startswith("mug · 350 g")
    assert "egg · 60 g · 58×44×44 mm · breaks > 15 N" in sc.object.options
    sc.sync({"object": {"name": "egg"}}, time.monotonic() + 10)  # set elsewhere: mirrored
    assert sc.selected == "egg" and sc.object.value == picker_label("egg", object_library())
    refused = panels.sender.refused
    sc.select("paper_cup")  # a user picks by label (no engine here: not sent, said so)
    assert sc.selected == "paper_cup" and panels.sender.refused == refused + 1
    est = {k: v for k, v in EST.items() if k != "type"}
    sc.sync({"object": {"name": "paper_cup"}, "friction": est}, time.monotonic() + 20)
    assert "μ_T 0.98 (true 1.00, −2 %)" in sc.friction.content
    assert "μ_R 4.00 mm (true 5.00 mm, −20 %)" in sc.friction.content
    sc.apply_info({**panels.info, "object_library": None})  # an engine without the library
    assert "egg" in sc.object.options and sc.selected == "paper_cup"


def test_controller_panel_status_line_follows_state(panels: Panels):
    c = panels.controller
    tel = {"phase": "load", "place": True}  # the engine publishes the mode beside telemetry
    c.sync({"controller": {"mode": "grasp_phases", "telemetry": tel}}, time.monotonic() + 10)
    assert c.status.content.startswith("**Controller status:** mode: grasp_phases · phase: load")
    assert "place: yes" in c.status.content
    assert c.hand_panel.intent.visible  # grasp_phases reads intent: the buttons show


def test_intent_buttons_take_labels_from_the_declaration(panels: Panels):
    """grasp_phases reads intent and declares what each does (``info.controller.intents``,
    004's words): the buttons carry those labels and a click sends the action, not the
    label; a declaration without intents (or with clashing labels) gets the action names."""
    hp = panels.controller.hand_panel
    hp.apply_info(panels.info)
    assert hp.intent.visible
    assert tuple(hp.intent.options) == ("start", "about to place", "open & retreat")
    assert "about to place = intent {release}: unload once the fingertips" in hp.intent.hint
    click = types.SimpleNamespace(target=types.SimpleNamespace(value="about to place"))
    hp._on_intent(click)  # valid action "release": refused only because no engine runs here
    assert panels.sender.last_reason == "intent not sent: the engine is down"
    ctl = panels.info["controller"]
    dup = {**ctl, "intents": [{"action": "close", "label": "x"}, {"action": "open", "label": "x"}]}
    assert intent_buttons(dup) == tuple((a, a, "") for a in INTENTS)
    hp.apply_info({**panels.info, "controller": {**ctl, "intents": []}})
    assert tuple(hp.intent.options) == INTENTS and "intent {close}" in hp.intent.hint
    hp.apply_info(panels.info)


def test_pick_grip_follows_the_hands_recommendation_for_the_object():
    """The SoftHand recommends a gentler grip for the egg (``info.hand.grasp_grips``): the
    Pick grip slider takes it when the egg becomes the object and the console default for
    the mug; a user's own value stays until the object changes."""
    p = Panels()
    try:
        info = {**p.info, **info_for("softhand"), "model": {"object": "mug"}}
        grips = info["hand"]["grasp_grips"]
        assert grips.get("egg", 1.0) < PICK_FDS  # the hand module recommends less for the egg
        sc = ScenarioPanel(p.ctx, info, lambda grip: None)
        assert sc.grip.value == pytest.approx(PICK_FDS)
        sc.sync({"object": {"name": "egg"}}, time.monotonic() + 10)
        assert sc.grip.value == pytest.approx(grips["egg"])
        sc._grip_slider.value = 0.3  # the user's own choice
        sc.sync({"object": {"name": "egg"}}, time.monotonic() + 11)
        assert sc.grip.value == pytest.approx(0.3)
        sc.sync({"object": {"name": "mug"}}, time.monotonic() + 12)
        assert sc.grip.value == pytest.approx(PICK_FDS)
    finally:
        p.close()
