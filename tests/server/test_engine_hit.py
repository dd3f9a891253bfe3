"""003's hand on the running engine (real subprocess, real Zenoh): started with
``--hand hit_dexterous`` it hosts the sensorimotor controller, publishes its telemetry and
closes on an intent; switched live to another hand and back, between ticks, in the same
process. No edit to session, engine, schema or console code (docs/hit_hand.md)."""

from __future__ import annotations

from pathlib import Path

from server_helpers import start_engine, stop_engine, wait_event

from sim.hands import get_hand

HAND = "hit_dexterous"


def test_engine_started_with_the_hit_hand_and_switched_live(tmp_path: Path) -> None:
    e = start_engine(tmp_path, "--hand", HAND, record=False)
    c = e.client
    try:
        pid = e.proc.pid
        s = c.wait_state(lambda s: s["hand"] == HAND, timeout=10)
        assert s is not None and len(s["motor"]["current_cmd"]) == 6
        info = c.info()
        assert info["hand"]["name"] == HAND and info["controller"]["name"] == "sensorimotor"
        assert [m["name"] for m in info["hand"]["motors"]] == list(get_hand(HAND).motor_names)
        assert info["hand"]["sensors"]["ft"] == ["thumb", "index", "middle", "ring", "little"]
        assert s["controller"]["mode"] == "sensorimotor"
        assert {"ratio", "k_virtual", "finger_state", "f_normal"} <= set(
            s["controller"]["telemetry"]
        )
        # a mode the live controller does not declare is refused naming the field
        c.put("controller", {"mode": "position", "id": "bad"})
        ev = wait_event(c, lambda e: e.get("id") == "bad")
        assert ev["type"] == "rejected" and ev["field"] == "mode" and "open_loop" in ev["reason"]
        c.put("controller", {"mode": "open_loop", "id": "ol"})
        assert wait_event(c, lambda e: e.get("id") == "ol")["type"] == "accepted"
        c.put("intent", {"action": "close", "grasp": "tripod", "id": "close"})
        assert wait_event(c, lambda e: e.get("id") == "close")["type"] == "accepted"
        # the tripod closes thumb, index and middle (after the thumb A/A), not ring and little
        s = c.wait_state(lambda s: min(s["motor"]["q"][i] for i in (0, 2, 3)) > 1.0, timeout=10)
        assert s is not None and s["controller"]["telemetry"]["grasp"] == "tripod"
        assert max(s["motor"]["q"][4:]) < 0.2
        for hand, n in (("softhand", 1), (HAND, 6)):
            c.put("scenario", {"hand": hand, "id": f"to-{hand}"})
            ev = wait_event(c, lambda e, h=hand: e.get("id") == f"to-{h}", timeout=10)
            assert ev is not None and ev["type"] == "accepted", ev
            s = c.wait_state(lambda s, h=hand, k=n: s["hand"] == h and len(s["motor"]["q"]) == k)
            assert s is not None
        assert c.info()["controller"]["name"] == "sensorimotor"
        assert e.proc.poll() is None and e.proc.pid == pid
    finally:
        assert stop_engine(e) == 0
