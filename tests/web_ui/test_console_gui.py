"""The console against a real engine subprocess on loopback Zenoh (no browser): setting a
control sends its command and the engine's published state follows."""

from __future__ import annotations

import numpy as np
import pytest
from console_helpers import RunningConsole, wait_for
from server_helpers import start_engine, stop_engine, wait_event


def state_of(rc: RunningConsole, pred, timeout: float = 5.0):
    return rc.client.wait_state(pred, timeout=timeout)


def test_scene_built_from_engine_model_and_follows_viz(running: RunningConsole):
    c = running.console
    info = running.client.info()
    assert c.replica is not None and c.replica.nq == info["model"]["nq"]
    assert c.view is not None and c.view.geometry.num_instances > 20
    assert wait_for(lambda: c.frames > 30)
    got = c._viz  # newest viz the console received
    assert got is not None
    # the replica is posed from the engine's qpos (some frame of the last 0.1 s)
    q_eng = np.array(got[1]["qpos"], dtype=float)
    assert np.max(np.abs(c.replica.data.qpos - q_eng)) < 0.05
    pos = c.view.handles["sphere"].batched_positions
    assert np.all(np.isfinite(pos)) and pos.shape[0] > 10
    assert c.stats()["frame_p50_ms"] < 20.0


def test_emg_sliders_send_synthetic_emg_and_stiffness_rises(running: RunningConsole):
    ctl = running.console.controls
    ctl.emg.fds.handle.value = 0.8
    ctl.emg.edc.handle.value = 0.8
    s = state_of(running, lambda s: s["emg"]["slider"] == [0.8, 0.8])
    assert s is not None, "the engine did not take the slider values"
    s = state_of(running, lambda s: (s["controller"]["stiffness"] or 0) > 15.0)
    assert s is not None, "co-contraction did not raise the stiffness"
    ctl.emg.fds.handle.value = 0.0
    ctl.emg.edc.handle.value = 0.0
    assert state_of(running, lambda s: s["emg"]["slider"] == [0.0, 0.0])


def test_cocontraction_mode_maps_to_fds_edc(running: RunningConsole):
    ctl = running.console.controls
    ctl.emg.cc_mode.value = True
    assert ctl.emg.cc.handle.visible and ctl.emg.fds.handle.disabled
    ctl.emg.cc.handle.value = 1.0
    ctl.emg.diff.handle.value = 0.4
    s = state_of(running, lambda s: s["emg"]["slider"] == pytest.approx([0.7, 0.3]))
    assert s is not None
    assert ctl.emg.fds.value == pytest.approx(0.7) and "difference +0.40" in ctl.emg.readout.content
    ctl.emg.cc_mode.value = False
    ctl.emg.fds.handle.value = 0.0
    ctl.emg.edc.handle.value = 0.0


def test_mode_and_haptics_and_gain(running: RunningConsole):
    ctl, sender = running.console.controls, running.console.sender
    ctl.controller.mode.value = "stiff"
    assert state_of(running, lambda s: s["controller"]["requested_mode"] == "stiff")
    assert state_of(running, lambda s: abs((s["controller"]["stiffness"] or 0) - 40.0) < 1.0)
    accepted = sender.accepted
    ctl.gains["k_stiff"].handle.value = 30.0
    assert state_of(running, lambda s: abs((s["controller"]["stiffness"] or 0) - 30.0) < 1.0)
    ctl.controller.haptics.value = "off"
    assert wait_for(lambda: sender.accepted >= accepted + 2)
    ctl.controller.haptics.value = "full"
    ctl.gains["k_stiff"].handle.value = 40.0
    ctl.controller.mode.value = "teleimpedance"
    assert state_of(running, lambda s: s["controller"]["requested_mode"] == "teleimpedance")


def test_haptic_gains_and_calibration_reach_the_engine(running: RunningConsole):
    ctl, client = running.console.controls, running.client
    ctl.controller.haptic_gains["vibro_gain"].handle.value = 3.0
    s = state_of(running, lambda s: s["haptics"]["gains"]["vibro_gain"] == pytest.approx(3.0))
    assert s is not None, "the vibro gain did not reach the haptics chain"
    ctl.controller.haptic_gains["vibro_gain"].handle.value = 2.0
    assert state_of(running, lambda s: s["haptics"]["gains"]["vibro_gain"] == pytest.approx(2.0))
    client.events.clear()
    assert ctl.emg.calibrate_mvc()
    assert wait_event(client, lambda e: e.get("type") == "emg_calibration") is not None
    assert wait_for(lambda: "s left" in ctl.emg.calibration.content, 10.0)  # the countdown
    client.put("controller", {"haptics": "half"})  # set elsewhere: mirrored into the control
    assert wait_for(lambda: ctl.controller.haptics.value == "half")
    client.put("controller", {"haptics": "full"})
    assert wait_for(lambda: ctl.controller.haptics.value == "full")


def test_out_of_range_value_refused_at_the_control(running: RunningConsole):
    ctl, sender = running.console.controls, running.console.sender
    sent, refused = sender.sent, sender.refused
    h = ctl.gains["k_stiff"].handle
    before = h.value
    h.value = "99"  # as if typed into the box
    assert wait_for(lambda: sender.refused == refused + 1, 15.0)
    assert h.value == before and sender.sent == sent
    assert "K stiff [paper Nm/rad]: 99 is outside [5, 50]" in running.console.message.content
    ctl.disturb.mass.handle.value = "-1"
    assert wait_for(lambda: sender.refused == refused + 2, 15.0)
    assert ctl.disturb.mass.value == pytest.approx(0.1) and sender.sent == sent
    assert ctl.disturb.mass.handle.value == "0.1"


def test_typed_numbers_parse_like_python_float(running: RunningConsole):
    """ "1e1" is 10 (viser's number box made "2e1" 21); "abc" is refused naming the field and
    the range, the box back to the last good value."""
    ctl, sender = running.console.controls, running.console.sender
    box = ctl.gains["observer_cutoff"]
    accepted = sender.accepted
    box.handle.value = "1e1"
    assert wait_for(lambda: box.value == 10.0 and box.handle.value == "10", 15.0), box.handle.value
    command, body = sender.log[-1]
    assert command == "controller" and body["params"] == {"observer_cutoff": 10.0}
    assert wait_for(lambda: sender.accepted > accepted, 15.0), sender.last_reason
    refused = sender.refused
    box.handle.value = "abc"
    assert wait_for(lambda: sender.refused == refused + 1, 15.0)
    msg = running.console.message.content
    assert "observer cut-off λ [rad/s]" in msg and "'abc' is not a number" in msg, msg
    assert "[0.1, 5000]" in msg and box.handle.value == "10" and box.value == 10.0
    for text in ("inf", "nan", "1e9"):
        refused = sender.refused
        box.handle.value = text
        assert wait_for(lambda r=refused: sender.refused == r + 1, 15.0), text
        assert box.value == 10.0
    box.handle.value = "2e1"  # back to the default
    assert wait_for(lambda: box.value == 20.0, 15.0)


def test_engine_rejection_shows_its_reason(running: RunningConsole):
    c = running.console
    rejected = c.sender.rejected
    assert c.sender.send("controller", {"params": {"no_such_gain": 1.0}})  # schema-valid
    assert wait_for(lambda: c.sender.rejected > rejected)
    assert "Rejected by the engine" in c.message.content
    assert "no_such_gain" in c.message.content


def test_disturbance_buttons_produce_events(running: RunningConsole):
    ctl, client = running.console.controls, running.client
    client.events.clear()
    ctl.disturb.mass.handle.value = 0.05
    assert ctl.disturb.add_mass()
    ev = wait_event(client, lambda e: e.get("type") == "disturbance" and e.get("kind") == "mass")
    assert ev is not None and ev["add"] == pytest.approx(0.05)
    assert ctl.disturb.push(0.05)
    assert wait_event(client, lambda e: e.get("type") == "disturbance" and e["kind"] == "force")
    assert ctl.disturb.emg_dropout()
    assert wait_event(client, lambda e: e.get("kind") == "emg_dropout")
    client.put("reset", {})
    assert state_of(running, lambda s: s["disturbances"]["added_mass"] == 0.0)


def test_values_set_elsewhere_show_in_the_controls(running: RunningConsole):
    """Another client (REST, a script) moves the synthetic sliders: the console mirrors it,
    so every browser shows the engine's value."""
    ctl = running.console.controls
    running.client.put("emg", {"fds": 0.25, "edc": 0.5, "source": "synthetic"})
    running.client.put("controller", {"mode": "compliant"})
    assert wait_for(lambda: ctl.emg.fds.handle.value == 0.25 and ctl.emg.edc.handle.value == 0.5)
    assert wait_for(lambda: ctl.controller.mode.value == "compliant")
    running.client.put("emg", {"fds": 0.0, "edc": 0.0, "source": "synthetic"})
    running.client.put("controller", {"mode": "teleimpedance"})
    assert wait_for(
        lambda: ctl.emg.fds.handle.value == 0.0 and ctl.controller.mode.value == "teleimpedance"
    )


def test_plots_fill_at_bounded_size(running: RunningConsole):
    p = running.console.plots
    updates = p.updates
    assert wait_for(lambda: p.updates >= updates + 10, 5.0)  # >= 10 Hz nominal, 2 s budget
    assert wait_for(lambda: p.handles[2].data[0][0] < -1.0, 10.0)  # >= 1 s of engine time
    x = p.handles[2].data[0]
    assert 20 <= len(x) <= 150 and x[-1] == 0.0
    per_update = p.bytes_sent / p.updates
    assert per_update * 10 < 500e3  # plot payload per client at 10 Hz


def test_object_picker_labels_from_the_engines_library(running: RunningConsole):
    """info.object_library (validated by its wire type) labels the picker; picking the egg
    by its label loads the egg in the engine; the line under the picker and the status line
    follow (issue 18 item 14, the controller status line)."""
    from wire.messages import validate_message

    info = running.client.info()
    validate_message("info", info)
    lib = info["object_library"]
    assert set(lib) == set(info["objects"]) - {"none"}
    sc = running.console.controls.scenario
    egg = "egg · 60 g · 58×44×44 mm · breaks > 15 N"
    assert egg in sc.object.options
    sc.object.value = egg  # as a user picks it
    assert state_of(running, lambda s: s["object"]["name"] == "egg", 20.0)
    assert wait_for(lambda: "breaks above 15 N" in sc.object_info.content, 20.0)
    status = running.console.controls.controller.status
    assert wait_for(lambda: "mode: teleimpedance" in status.content), status.content
    sc.select(info["model"]["object"])
    assert state_of(running, lambda s: s["object"]["name"] == info["model"]["object"], 20.0)


def test_engine_down_then_back(tmp_path):
    """Kill the engine: the status says so; a new engine on the same endpoint: it recovers
    and the scene is rebuilt from the new engine's model."""
    e = start_engine(tmp_path, "--object", "ball_60", record=False)
    rc = RunningConsole(e)
    port, instance = e.port, e.instance
    try:
        up = lambda: rc.console.view is not None and "engine up" in rc.console.status.content  # noqa: E731
        assert wait_for(up, 20.0)
        e.proc.kill()
        e.proc.wait()
        assert wait_for(lambda: "ENGINE DOWN" in rc.console.status.content)
        assert not rc.console.controls.emg.fds.handle.disabled
        rc.console.controls.emg.fds.handle.value = 0.3  # not sent while down, and says so
        assert "engine is down" in rc.console.message.content
        old_view = rc.console.view
        e2 = _restart_on(tmp_path, port, instance)
        try:
            assert wait_for(lambda: "engine up" in rc.console.status.content, 30.0)
            assert wait_for(lambda: rc.console.view is not old_view, 10.0)
            assert rc.console._object == "egg"
        finally:
            stop_engine(e2)
    finally:
        rc.close()
        stop_engine(e)


def _restart_on(tmp_path, port: int, instance: str):
    import subprocess
    import sys

    from server_helpers import ROOT, EngineProc

    from wire.bus import BusClient, BusConfig

    argv = [sys.executable, "-m", "server.engine", "--instance", instance, "--object", "egg"]
    argv += ["--listen", f"tcp/127.0.0.1:{port}", "--rt-priority", "0"]
    proc = subprocess.Popen(argv, cwd=ROOT)
    client = BusClient(BusConfig(instance, connect=(f"tcp/127.0.0.1:{port}",)))
    assert client.wait_state(lambda s: True, timeout=30.0)
    return EngineProc(proc, port, instance, client, None)
