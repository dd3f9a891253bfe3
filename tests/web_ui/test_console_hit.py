"""The console follows 003's hand from ``info`` alone (no browser; real engine, real Zenoh,
real viser): the hand picker switches the running engine to ``hit_dexterous`` and the mode
list, gain panel, plots and replica come from the hand's and the sensorimotor controller's
declarations; the Intent button closes the hand. No console code knows the hand."""

from __future__ import annotations

from console_helpers import RunningConsole, wait_for

from controllers.registry import get_controller

HAND = "hit_dexterous"


def test_the_hand_picker_hosts_003s_hand_and_its_controller(running: RunningConsole) -> None:
    c, client = running.console, running.client
    spec = get_controller("sensorimotor")
    try:
        c.controls.controller.hand_panel.hand.value = HAND
        s = client.wait_state(lambda s: s["hand"] == HAND, timeout=10)
        assert s is not None, "the engine did not switch hand"
        assert wait_for(lambda: tuple(c.controls.controller.mode.options) == spec.modes, 10)
        panel = {p.name for p in spec.params if p.panel}
        assert wait_for(lambda: set(c.controls.gains) == panel, 10)
        assert "6 motor(s)" in c.controls.controller.hand_panel.about.content
        assert wait_for(lambda: "sensorimotor telemetry" in [p.title for p in c.plots.specs], 10)
        motors = next(p for p in c.plots.specs if p.title.startswith("Motor angles"))
        assert [t.label for t in motors.traces][:2] == ["thumb_fe [rad]", "thumb_aa [rad]"]
        assert wait_for(
            lambda: c.replica is not None and c.replica.nq == client.info()["model"]["nq"], 10
        )
        sender = c.sender
        accepted = sender.accepted
        c.controls.gains["closure_rate"].handle.value = 2.0
        assert wait_for(lambda: sender.accepted > accepted, 5), sender.last_reason
        assert c.controls.controller.hand_panel.intent.visible
        assert c.controls.controller.hand_panel.send_intent("close")
        closed = client.wait_state(lambda s: min(s["motor"]["q"]) > 0.5, timeout=10)
        assert closed is not None and closed["controller"]["telemetry"]["grasp"] == "power"
    finally:
        c.controls.controller.hand_panel.hand.value = "softhand"
        assert client.wait_state(lambda s: s["hand"] == "softhand", timeout=10) is not None
