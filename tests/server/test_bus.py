"""Zenoh configuration of the engine and its clients (wire/bus.py, server/engine_bus.py): loopback defaults,
multicast scouting off, overrides by flag and by JSON5 file; protocols use valid segments;
the engine bus's bounded drain on a real loopback pair."""

from __future__ import annotations

import json
import time

import pytest
from server_helpers import free_port

from server.engine_bus import (
    CONTROL_PER_TICK,
    EMG_BYTES_PER_TICK,
    EMG_PER_TICK,
    EMG_RING,
    EngineBus,
)
from wire.bus import CONNECT_RETRY, BusClient, BusConfig, zenoh_config
from wire.commands import PROTOCOLS, parse_command
from wire.protocol import DEFAULT_ENDPOINT, encode


def _get(conf, key: str):
    return json.loads(conf.get_json(key))


def test_defaults_are_loopback_peer_without_multicast() -> None:
    eng = zenoh_config(BusConfig(), "engine")
    cli = zenoh_config(BusConfig(), "client")
    for conf in (eng, cli):
        assert _get(conf, "mode") == "peer"
        assert _get(conf, "scouting/multicast/enabled") is False
        assert _get(conf, "scouting/gossip/enabled") is False
    assert _get(eng, "listen/endpoints") == [DEFAULT_ENDPOINT] == ["tcp/127.0.0.1:7447"]
    assert _get(eng, "connect/endpoints") == []
    assert _get(cli, "connect/endpoints") == [DEFAULT_ENDPOINT]
    assert _get(cli, "listen/endpoints") == []


def test_flags_override_and_file_is_loaded_first(tmp_path) -> None:
    path = tmp_path / "z.json5"
    path.write_text(
        '{ mode: "peer", scouting: { multicast: { enabled: false } },\n'
        '  listen: { endpoints: ["tcp/127.0.0.1:17999"] } }  // JSON5 comment\n'
    )
    conf = zenoh_config(BusConfig(config_file=str(path)), "engine")
    assert _get(conf, "listen/endpoints") == ["tcp/127.0.0.1:17999"]
    conf = zenoh_config(BusConfig(config_file=str(path), listen=("tcp/127.0.0.1:18000",)), "engine")
    assert _get(conf, "listen/endpoints") == ["tcp/127.0.0.1:18000"]
    conf = zenoh_config(BusConfig(connect=("tcp/10.0.0.2:7447",)), "client")
    assert _get(conf, "connect/endpoints") == ["tcp/10.0.0.2:7447"]
    with pytest.raises(ValueError, match="role"):
        zenoh_config(BusConfig(), "router")


def test_loopback_pair_and_instance_keys() -> None:
    eng, cli = BusConfig.loopback(17001, "left")
    assert eng.listen == ("tcp/127.0.0.1:17001",) and cli.connect == eng.listen
    assert cli.keys.state == "teleimpedance/left/state"


@pytest.mark.parametrize("name", sorted(PROTOCOLS))
def test_every_protocol_step_is_a_valid_arm_command(name: str) -> None:
    for segment, params in PROTOCOLS[name]:
        parse_command("arm", {"segment": segment, "params": params})


def test_clients_and_engine_retry_connecting_every_100_to_200_ms() -> None:
    for role in ("engine", "client"):
        assert _get(zenoh_config(BusConfig(), role), "connect/retry") == CONNECT_RETRY
    assert CONNECT_RETRY["period_init_ms"] == 100 and CONNECT_RETRY["period_max_ms"] == 200


def test_emg_intake_per_tick_is_bounded_in_bytes(tmp_path) -> None:
    """Three 400-sample blocks queued: one tick takes one (EMG_BYTES_PER_TICK), the next
    ticks the rest, in order (a real EngineBus and client on a loopback port)."""
    port = free_port()
    eng_cfg, cli_cfg = BusConfig.loopback(port, f"bytes{port}")
    bus = EngineBus(eng_cfg, lambda: {})
    client = BusClient(cli_cfg)
    try:
        assert client.wait_state(lambda s: True, timeout=0.5) is None  # no engine loop here
        block = {"fs": 2000, "fds": [0.0123456789] * 400, "edc": [0.0123456789] * 400}
        for i in range(3):
            client.put("emg", {**block, "id": f"b{i}"})
        got: list[list[str]] = []
        t_end = time.monotonic() + 5
        while sum(map(len, got)) < 3 and time.monotonic() < t_end:
            batch = [json.loads(r.payload)["id"] for r in bus.drain() if r.command == "emg"]
            if batch:
                got.append(batch)
            time.sleep(0.05)
        assert [i for b in got for i in b] == ["b0", "b1", "b2"]
        assert all(len(b) == 1 for b in got), got
        assert len(encode(block)) > EMG_BYTES_PER_TICK
    finally:
        client.close()
        bus.close()


def _wait(pred, timeout: float = 10.0) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_engine_bus_drains_at_most_8_emg_and_4_other_commands_per_tick() -> None:
    """docs/protocol.md: per tick at most 8 ``cmd/emg`` (a ring of 256, oldest dropped) and 4
    other commands (one queue in arrival order), on a real Zenoh loopback pair."""
    eng_cfg, cli_cfg = BusConfig.loopback(free_port(), "drain")
    bus = EngineBus(eng_cfg, lambda: {})
    client = BusClient(cli_cfg, streams=())
    try:
        assert _wait(lambda: client.put("reset", {"id": "probe"}) or bus._control)  # linked
        while bus.drain():
            pass
        for i in range(EMG_RING + 44):
            client.put("emg", {"fds": 0.0, "edc": 0.0, "stamp": float(i)})
        for i in range(10):
            client.put("reset", {"id": f"r{i}"})
        ids = lambda: [json.loads(r.payload)["id"] for r in list(bus._control)]  # noqa: E731
        assert _wait(lambda: sum(i != "probe" for i in ids()) == 10), "commands did not arrive"
        sizes, emg, control = [], [], []
        while batch := bus.drain():
            kinds = [r.command for r in batch]
            sizes.append((kinds.count("emg"), len(kinds) - kinds.count("emg")))
            emg += [json.loads(r.payload)["stamp"] for r in batch if r.command == "emg"]
            control += [json.loads(r.payload)["id"] for r in batch if r.command != "emg"]
        assert all(e <= EMG_PER_TICK and c <= CONTROL_PER_TICK for e, c in sizes)
        assert sizes[0] == (EMG_PER_TICK, CONTROL_PER_TICK)
        assert [c for c in control if c != "probe"] == [f"r{i}" for i in range(10)]  # in order
        assert len(emg) == EMG_RING and emg == sorted(emg)  # the newest 256, oldest dropped
        assert emg[-1] == EMG_RING + 43
    finally:
        client.close()
        bus.close()
