"""The 002 force/slip controller hosted by the real engine (subprocess, Zenoh): chosen for the
IH2 through the registries by a live scenario switch, its declaration in info, its
parameters checked against that declaration, its intents and telemetry in the state."""

from __future__ import annotations

from pathlib import Path

from server_helpers import start_engine, stop_engine, wait_event


def test_ih2_force_slip_selectable_on_the_running_engine(tmp_path: Path) -> None:
    e = start_engine(tmp_path, record=False)
    try:
        c = e.client
        pid = e.proc.pid
        assert "ih2_force_slip" in c.info()["controllers"]
        c.put("scenario", {"hand": "ih2", "controller": "ih2_force_slip", "id": "sw"})
        ev = wait_event(c, lambda ev: ev.get("id") == "sw", timeout=10)
        assert ev is not None and ev["type"] == "accepted", ev
        changed = wait_event(c, lambda ev: ev["type"] == "hand_changed", timeout=10)
        assert changed is not None and changed["controller"] == "ih2_force_slip"
        info = c.info()
        assert info["hand"]["name"] == "ih2"
        ctl = info["controller"]
        assert ctl["name"] == "ih2_force_slip" and ctl["modes"] == [
            "force_slip",
            "preshape",
            "hold",
            "open",
        ]
        kp = {p["name"]: p for p in ctl["params"]}
        assert (kp["kp1"]["default"], kp["kp1"]["unit"]) == (0.1, "count/(N ms)")
        assert (kp["kp3"]["default"], kp["slip_threshold"]["default"]) == (4.0, 0.15)
        s = c.wait_state(lambda s: "fsr_thumb" in s["controller"]["telemetry"], timeout=5)
        assert s is not None and s["controller"]["mode"] == "open"
        # a parameter outside its declaration is rejected naming the field and range
        c.put("controller", {"params": {"kp3": -1.0}, "id": "bad"})
        ev = wait_event(c, lambda ev: ev.get("id") == "bad")
        assert ev["type"] == "rejected" and ev["field"] == "params.kp3"
        assert "[0.0, 100.0] count/ms" in ev["reason"]
        c.put("controller", {"params": {"kp3": 0.0}, "id": "ok"})
        assert wait_event(c, lambda ev: ev.get("id") == "ok")["type"] == "accepted"
        # a close intent starts the force loop: the sliders' references rise, the hand closes
        c.put("intent", {"action": "close", "grasp": "pinch", "id": "close"})
        assert wait_event(c, lambda ev: ev.get("id") == "close")["type"] == "accepted"
        s = c.wait_state(
            lambda s: (
                s["controller"]["mode"] == "force_slip"
                and s["controller"]["telemetry"]["slider"][1] > 5.0
            ),
            timeout=10,
        )
        assert s is not None
        tel = s["controller"]["telemetry"]
        assert tel["slip_term"] == 0.0 and tel["slider_ref"][1] > 0.0
        assert e.proc.poll() is None and e.proc.pid == pid
    finally:
        assert stop_engine(e) == 0
