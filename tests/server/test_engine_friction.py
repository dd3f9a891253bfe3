"""The ``friction`` protocol on a running engine (real subprocess, Zenoh on loopback):
``cmd/scenario {"protocol": "friction"}`` -> the arm touches, holds, slides and twists on the
bar, and the engine publishes ``friction_estimate`` with finite numbers and ``state.friction``."""

from __future__ import annotations

import math
from pathlib import Path

from server_helpers import start_engine, stop_engine, wait_event

from sim.objects import SURFACES
from wire.commands import PROTOCOLS
from wire.messages import validate_message

#: Wall-clock budget [s]: ~9 s of simulation in real time, on a loaded 2-core machine.
PROTOCOL_TIMEOUT = 60.0


def test_the_friction_protocol_publishes_an_estimate(tmp_path: Path) -> None:
    e = start_engine(tmp_path, "--object", "bar_smooth", record=False)
    try:
        c = e.client
        assert "friction" in c.info()["protocols"]
        assert c.info()["protocols"]["friction"] == [s for s, _ in PROTOCOLS["friction"]]
        s = c.wait_state(lambda s: True)
        assert s is not None and s["friction"] is None
        c.put("scenario", {"protocol": "friction", "id": "fric"})
        assert wait_event(c, lambda ev: ev.get("type") == "accepted" and ev["id"] == "fric")
        ev = wait_event(c, lambda ev: ev.get("type") == "friction_estimate", PROTOCOL_TIMEOUT)
        assert ev is not None, [x.get("type") for x in c.events]
        validate_message("events", ev)
        assert ev["object"] == "bar_smooth" and ev["reason"] is None
        assert ev["mu_true"] == SURFACES["smooth"].friction
        assert ev["rotational"] is True  # the twist's mu_R
        for key in ("mu_t", "mu_r", "error", "mu_r_true", "error_mu_r"):
            assert isinstance(ev[key], float) and math.isfinite(ev[key]), (key, ev)
        st = c.wait_state(lambda s: s.get("friction") is not None, timeout=5.0)
        assert st is not None and st["friction"]["mu_t"] == ev["mu_t"]
    finally:
        assert stop_engine(e) == 0
