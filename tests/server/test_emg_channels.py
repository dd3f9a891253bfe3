"""EMG by name: any number of named channels through the same watchdog, dropout and noise
(server/emg_input.py), checked against the live controller's declared channels."""

from __future__ import annotations

import pytest

from server.emg_input import EmgInput, WatchdogConfig
from server.session import Session
from wire.commands import CommandError, EmgChannels, parse_command

SIX = {f"ch{i}": 0.1 * (i + 1) for i in range(6)}


def test_six_named_channels_stream_and_go_stale_together() -> None:
    emg = EmgInput(watchdog=WatchdogConfig(timeout=0.05))
    emg.external_channels(SIX, 0.0, None)
    r = emg.update(0.01)
    assert r.source == "external" and not r.stale
    assert r.channels == pytest.approx({"fds": 0.0, "edc": 0.0, **SIX})
    r = emg.update(0.2)  # 150 ms after the last sample: stale, every channel at 0
    assert r.stale and set(r.channels) == {"fds", "edc", *SIX}
    assert all(v == 0.0 for v in r.channels.values())
    emg.external_channels({"fds": 0.7, "ch5": 0.9}, 0.21, None)  # fresh again
    r = emg.update(0.22)
    assert not r.stale and r.fds == 0.7 and r.channels["ch5"] == 0.9 and "ch0" not in r.channels


def test_dropout_discards_named_samples_and_noise_stays_in_range() -> None:
    emg = EmgInput(watchdog=WatchdogConfig(timeout=0.05))
    emg.external_channels(SIX, 0.0, None)
    emg.dropout(0.01, 1.0)
    emg.external_channels({"ch0": 1.0}, 0.02, None)  # lost
    assert emg.update(0.03).channels["ch0"] == pytest.approx(0.1)
    emg.add_noise(0.5, 0.03, 1.0)
    for k in range(20):
        emg.external_channels(SIX, 1.1 + k * 1e-3, None)
        vals = emg.update(1.1 + k * 1e-3).channels.values()
        assert all(0.0 <= v <= 1.0 for v in vals)


def test_channel_names_are_checked_against_the_live_controller() -> None:
    s = Session(None)
    assert isinstance(parse_command("emg", {"channels": SIX}), EmgChannels)
    with pytest.raises(CommandError) as exc:
        s.apply(parse_command("emg", {"channels": {"fds": 0.5, "ch3": 0.2}}))
    assert exc.value.field == "channels.ch3"
    assert "reads channels ['fds', 'edc']" in exc.value.reason
    assert s.emg.last.source == "synthetic"  # nothing changed
    s.apply(parse_command("emg", {"channels": {"fds": 0.8, "edc": 0.1}}))
    s.tick()
    snap = s.snapshot()["emg"]
    assert snap["source"] == "external" and snap["channels"] == {"fds": 0.8, "edc": 0.1}


def test_bad_channel_payloads_name_the_field() -> None:
    with pytest.raises(CommandError) as exc:
        parse_command("emg", {"channels": {"ch0": 1.5}})
    assert exc.value.field == "channels.ch0"
    with pytest.raises(CommandError) as exc:
        parse_command("emg", {"channels": {}})
    assert exc.value.field == "channels" and "at least 1" in exc.value.reason
    with pytest.raises(CommandError) as exc:
        parse_command("emg", {"channels": {"Bad Name": 0.1}})
    assert exc.value.field.startswith("channels")
