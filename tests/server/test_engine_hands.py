"""Any hand on the running engine (real subprocess, real Zenoh, real uvicorn): info from the
registries, the live hand switch between ticks, commands checked against the live hand and
controller over Zenoh and REST, and an engine started with --hand ih2."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from server_helpers import (
    ConsoleProc,
    EngineProc,
    start_engine,
    start_serve,
    stop_engine,
    stop_proc,
    wait_event,
    wait_http,
)

from controllers.registry import controller_names
from sim.hands import hand_names


@pytest.fixture(scope="module")
def api(engine: EngineProc) -> Iterator[ConsoleProc]:
    c = start_serve(
        "--no-engine", "--instance", engine.instance,
        "--connect", f"tcp/127.0.0.1:{engine.port}",
    )  # fmt: skip
    wait_http(c.url + "/api/health")
    yield c
    assert stop_proc(c.proc) == 0


def _switch(engine: EngineProc, hand: str, ident: str) -> dict:
    c = engine.client
    c.put("scenario", {"hand": hand, "id": ident})
    ev = wait_event(c, lambda e: e.get("id") == ident, timeout=10)
    assert ev is not None and ev["type"] == "accepted", ev
    changed = wait_event(c, lambda e: e["type"] == "hand_changed" and e["hand"] == hand)
    assert changed is not None
    s = c.wait_state(lambda s: s["hand"] == hand, timeout=5)
    assert s is not None, "no state of the new hand"
    return changed


def test_info_describes_the_hand_and_the_live_controller(engine: EngineProc) -> None:
    info = engine.client.info()
    assert info is not None
    assert info["hand"]["name"] == "softhand" and info["hands"] == list(hand_names())
    (motor,) = info["hand"]["motors"]
    assert motor["gear_ratio"] == 84.0 and motor["holding_torque"] == pytest.approx(2.0)
    ctl = info["controller"]
    assert ctl["name"] == "teleimpedance" and "teleimpedance" in ctl["modes"]
    k = {p["name"]: p for p in ctl["params"]}["k_stiff"]
    assert (k["default"], k["min"], k["max"], k["unit"]) == (40.0, 5.0, 50.0, "paper Nm/rad")
    assert {t["name"] for t in ctl["telemetry"]} >= {"stiffness", "tau_int", "synergy_ref"}
    assert info["controllers"] == list(controller_names())  # every registered one


def test_live_switch_to_ih2_and_back_over_zenoh(engine: EngineProc) -> None:
    c = engine.client
    pid = engine.proc.pid
    changed = _switch(engine, "ih2", "to-ih2")
    assert changed["controller"] == "position" and len(changed["motors"]) == 5
    info = c.info()
    assert info["hand"]["name"] == "ih2" and info["controller"]["name"] == "position"
    assert info["model"]["motors"] == changed["motors"]
    s = c.wait_state(lambda s: len(s["motor"]["q"]) == 5)
    assert s is not None and s["controller"]["mode"] == "position"
    # commands are checked against the live hand and controller
    c.put("controller", {"references": [{"motor": 7, "q": 1.0}], "id": "m7"})
    ev = wait_event(c, lambda e: e.get("id") == "m7")
    assert ev["type"] == "rejected" and ev["field"] == "references.0.motor"
    assert "[0, 4]" in ev["reason"]
    c.put("controller", {"mode": "teleimpedance", "id": "tm"})
    ev = wait_event(c, lambda e: e.get("id") == "tm")
    assert ev["type"] == "rejected" and ev["field"] == "mode"
    c.put("intent", {"action": "close", "id": "close"})
    assert wait_event(c, lambda e: e.get("id") == "close")["type"] == "accepted"
    s = c.wait_state(lambda s: s["controller"]["telemetry"].get("closure", 0) > 0.99, timeout=5)
    assert s is not None and s["motor"]["q"][4] > 0.5
    # the F/E motors close after the thumb A/A (the IH2's closing order, docs/model.md)
    s = c.wait_state(lambda s: min(s["motor"]["q"]) > 0.5, timeout=5)
    assert s is not None
    _switch(engine, "softhand", "to-soft")
    s = c.wait_state(lambda s: len(s["motor"]["q"]) == 1 and s["controller"]["stiffness"])
    assert s is not None and s["controller"]["name"] == "teleimpedance"
    assert engine.proc.poll() is None and engine.proc.pid == pid


def test_rest_switch_and_rejections_are_422(api: ConsoleProc, engine: EngineProc) -> None:
    r = httpx.post(api.url + "/api/scenario", json={"hand": "ih2"}, timeout=10)
    assert r.status_code == 200, r.text
    r = httpx.put(api.url + "/api/controller", json={"mode": "stiff"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "mode"]
    r = httpx.put(api.url + "/api/controller", json={"params": {"stiffness": 99.0}})
    detail = r.json()["detail"][0]
    assert r.status_code == 422 and detail["loc"] == ["body", "params", "stiffness"]
    assert "[0.01, 20.0] Nm/rad" in detail["msg"]
    assert httpx.put(api.url + "/api/intent", json={"action": "open"}).status_code == 200
    r = httpx.post(api.url + "/api/scenario", json={"hand": "softhand"}, timeout=10)
    assert r.status_code == 200
    r = httpx.put(api.url + "/api/intent", json={"action": "open"})
    assert r.status_code == 422 and "reads no intent" in r.json()["detail"][0]["msg"]
    r = httpx.post(api.url + "/api/scenario", json={"hand": "kit"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "hand"]


def test_engine_started_with_hand_ih2(tmp_path: Path) -> None:
    e = start_engine(tmp_path, "--hand", "ih2", record=False)
    try:
        s = e.client.wait_state(lambda s: True)
        assert s["hand"] == "ih2" and len(s["motor"]["current_cmd"]) == 5
        assert e.client.info()["hand"]["name"] == "ih2"
    finally:
        assert stop_engine(e) == 0


def test_live_switch_to_the_slip_reflex_over_zenoh_and_rest(
    api: ConsoleProc, engine: EngineProc
) -> None:
    """The 000 reflex is one registry entry: selectable on the running SoftHand engine, its
    declaration in info, its modes and params checked live, its telemetry in the state."""
    c = engine.client
    c.put("scenario", {"controller": "slip_reflex", "id": "to-slip"})
    ev = wait_event(c, lambda e: e.get("id") == "to-slip", timeout=10)
    assert ev is not None and ev["type"] == "accepted", ev
    changed = wait_event(
        c, lambda e: e["type"] == "hand_changed" and e["controller"] == "slip_reflex"
    )
    assert changed is not None and changed["hand"] == "softhand"
    ctl = c.info()["controller"]
    assert ctl["name"] == "slip_reflex" and ctl["emg_channels"] == ["fds", "edc"]
    assert set(ctl["modes"]) == {"baseline", "current", "pose", "impedance", "hold", "open"}
    c_f = {p["name"]: p for p in ctl["params"]}["c_f"]
    assert (c_f["default"], c_f["min"], c_f["max"], c_f["unit"]) == (0.2, 0.0, 10.0, "A/N")
    assert {t["name"] for t in ctl["telemetry"]} >= {"s_w", "s_thumb", "s_middle", "i_ff", "mu_t"}
    c.put("controller", {"mode": "pose", "params": {"c_p": 0.2}, "id": "pose"})
    assert wait_event(c, lambda e: e.get("id") == "pose")["type"] == "accepted"
    s = c.wait_state(lambda s: s["controller"]["mode"] == "pose", timeout=5)
    assert s is not None and s["controller"]["name"] == "slip_reflex"
    assert {"s_w", "i_ff", "delta_q", "stiffness", "mu_r"} <= set(s["controller"]["telemetry"])
    c.put("controller", {"mode": "current", "params": {"c_f": 11.0}, "id": "bad"})
    ev = wait_event(c, lambda e: e.get("id") == "bad")
    assert ev["type"] == "rejected" and ev["field"] == "params.c_f"
    assert "[0.0, 10.0] A/N" in ev["reason"]
    r = httpx.put(api.url + "/api/controller", json={"params": {"k_pose": 60.0}})
    detail = r.json()["detail"][0]
    assert r.status_code == 422 and detail["loc"] == ["body", "params", "k_pose"]
    assert httpx.put(api.url + "/api/controller", json={"mode": "impedance"}).status_code == 200
    s = c.wait_state(lambda s: s["controller"]["mode"] == "impedance", timeout=5)
    assert s is not None and s["controller"]["telemetry"]["reflex"] == "impedance"
    r = httpx.post(api.url + "/api/scenario", json={"controller": "teleimpedance"}, timeout=10)
    assert r.status_code == 200, r.text
    s = c.wait_state(lambda s: s["controller"]["name"] == "teleimpedance", timeout=5)
    assert s is not None
