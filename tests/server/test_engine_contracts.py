"""Engine contracts of docs/protocol.md checked through the bus (one engine subprocess for the
module): every documented ``state`` field is published, ``rejected`` events are throttled to
50/s with the rest counted, ``info`` follows a scenario change, ``haptics off`` stops the
devices, and a disturbance moves the object (not only its echo in the state)."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from server_helpers import ROOT, EngineProc, wait_event

from server.engine_loop import REJECTED_PER_S


def documented_state_paths() -> list[str]:
    """Field paths of the ``state`` table in docs/protocol.md (``a.b``, ``a.b``/``.c`` and
    ``a_p50_ms``/``_p99_ms`` shorthand expanded)."""
    text = (ROOT / "docs" / "protocol.md").read_text()
    table = text.split("### state", 1)[1].split("###", 1)[0]
    paths: list[str] = []
    for line in table.splitlines():
        m = re.match(r"\| (`[^|]+`) \|", line)
        if not m or m.group(1) == "`field`":
            continue
        names = re.findall(r"`([^`]+)`", m.group(1))
        first = names[0]
        paths.append(first)
        for more in names[1:]:
            if more.startswith("."):  # `object.lifted`, `.dropped`
                paths.append(first.rsplit(".", 1)[0] + more)
            elif more.startswith("_"):  # `timing.tick_cost_p50_ms`, `_p99_ms`
                paths.append(re.sub(r"_p\d+_ms$|_n$", "", first) + more)
            else:
                paths.append(more)
    return paths


def test_the_doc_table_is_read_whole() -> None:
    paths = documented_state_paths()
    assert len(paths) >= 45
    assert {"object.dropped", "timing.tick_cost_p99_ms", "emg.slider", "haptics.gains"} <= set(
        paths
    )


def test_state_has_every_documented_field(engine: EngineProc) -> None:
    c = engine.client
    c.put("emg", {"fds": 0.3, "edc": 0.2, "stamp": time.perf_counter()})  # latency fields
    s = c.wait_state(
        lambda s: "emg_latency_n" in s.get("timing", {}) and "recording" in s["timing"],
        timeout=10,
    )
    assert s is not None
    missing = []
    for path in documented_state_paths():
        node = s
        for part in path.split("."):
            if not isinstance(node, dict) or part not in node:
                missing.append(path)
                break
            node = node[part]
    assert not missing, f"documented but not published: {missing}"


def test_rejected_events_are_throttled_and_counted(engine: EngineProc) -> None:
    """200 bad commands in a burst: at most 50 ``rejected`` events in that second, the rest
    counted; the next window's first event reports them in ``suppressed``, and
    ``timing.rejected`` counts every one."""
    c = engine.client
    time.sleep(1.05)  # a fresh 1 s throttle window (the engine's wall clock)
    s0 = c.state()
    c.events.clear()
    for _ in range(200):
        c.put("controller", {"mode": "warp"})
    s = c.wait_state(lambda s: s["timing"]["rejected"] >= s0["timing"]["rejected"] + 200, 10)
    assert s is not None, "the engine did not count every bad command"
    burst = [e for e in list(c.events) if e["type"] == "rejected"]
    assert 1 <= len(burst) <= REJECTED_PER_S
    time.sleep(1.05)  # the next window
    c.events.clear()
    c.put("controller", {"mode": "warp"})  # (an id is only read from a valid command)
    ev = wait_event(c, lambda e: e["type"] == "rejected")
    assert ev is not None
    suppressed0 = min(e["suppressed"] for e in burst)
    assert ev["suppressed"] - suppressed0 == 200 - len(burst)


def test_info_follows_a_scenario_change(engine: EngineProc) -> None:
    c = engine.client
    info0 = c.info()
    assert info0["model"]["object"] == "mug"
    c.put("scenario", {"object": "egg", "id": "to-egg"})
    assert wait_event(c, lambda e: e.get("id") == "to-egg", timeout=10) is not None
    assert wait_event(c, lambda e: e["type"] == "scenario_loaded", timeout=10) is not None
    info = c.info()
    assert info["model"]["object"] == "egg"
    assert info["model"]["xml"] != info0["model"]["xml"]
    assert 'type="ellipsoid"' in info["model"]["xml"]  # the egg's geom
    c.put("scenario", {"object": "mug", "id": "to-mug"})
    assert wait_event(c, lambda e: e.get("id") == "to-mug", timeout=10) is not None
    assert c.wait_state(lambda s: s["object"]["name"] == "mug", timeout=10) is not None


def test_haptics_off_through_the_engine(fresh: EngineProc) -> None:
    c = fresh.client
    c.put("controller", {"haptics": "off", "id": "h-off"})
    assert wait_event(c, lambda e: e.get("id") == "h-off") is not None
    s = c.wait_state(lambda s: s["haptics"]["mode"] == "off", timeout=3)
    assert s is not None
    t_end = time.monotonic() + 3.0  # a cuff message of a later tick
    while (got := c.latest("haptics/cuff")) is None or got[1]["t"] <= s["t"]:
        assert time.monotonic() < t_end, "no cuff message after haptics off"
        time.sleep(0.005)
    assert got[1]["current"] == 0.0  # the motor is unpowered at once
    # and the belt relaxes (tissue and belt dynamics, ~0.1 s)
    while (got := c.latest("haptics/cuff")) is None or got[1]["force"] > 0.0:
        assert time.monotonic() < t_end + 1.0, f"cuff still at {got[1]['force']} N"
        time.sleep(0.005)
    assert s["haptics"]["electro"]["grade"] == 0
    c.put("controller", {"haptics": "full", "id": "h-full"})
    assert wait_event(c, lambda e: e.get("id") == "h-full") is not None
    assert c.wait_state(lambda s: s["haptics"]["mode"] == "full", timeout=3) is not None


def test_force_disturbance_lifts_the_object(fresh: EngineProc) -> None:
    """8 N up on the 0.35 kg mug (weight 3.4 N) for 0.5 s: it leaves the table."""
    c = fresh.client
    z0 = c.state()["object"]["height"]
    c.put("disturbance", {"kind": "force", "magnitude": 8.0, "duration": 0.5, "id": "up"})
    assert wait_event(c, lambda e: e.get("id") == "up") is not None
    s = c.wait_state(lambda s: s["object"]["height"] > z0 + 0.01, timeout=3)
    assert s is not None, "the pushed mug did not rise"
    assert np.linalg.norm(s["disturbances"]["force"]) == pytest.approx(8.0)
