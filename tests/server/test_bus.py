"""Zenoh configuration of the engine and its clients (server/bus.py): loopback defaults,
multicast scouting off, overrides by flag and by JSON5 file; protocols use valid segments."""

from __future__ import annotations

import json

import pytest

from server.bus import BusConfig, zenoh_config
from server.commands import PROTOCOLS, parse_command
from server.protocol import DEFAULT_ENDPOINT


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
