"""MCAP recording: the shared engine's live file reads back with state, haptics, events and
command channels (flushed while running); export to CSV; a killed engine loses < 1 s."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from server_helpers import ROOT, EngineProc, start_engine

from server.protocol import SCHEMA
from server.recording import FLUSH_PERIOD, export_csv, read_messages


def _topics(path) -> dict[str, list]:
    out: dict[str, list] = {}
    for topic, _, _, msg in read_messages(path):
        out.setdefault(topic, []).append(msg)
    return out


def test_live_recording_has_every_stream_and_commands(engine: EngineProc) -> None:
    c = engine.client
    c.put("emg", {"fds": 0.1, "edc": 0.1, "source": "synthetic"})
    c.put("controller", {"mode": "nope"})
    time.sleep(2 * FLUSH_PERIOD + 0.3)
    topics = _topics(engine.record)
    for t in ("state", "haptics/cuff", "haptics/vibro", "viz", "events", "cmd/emg",
              "cmd/controller"):  # fmt: skip
        assert topics.get(t), f"no {t} messages in the recording"
    statuses = {m["status"] for m in topics["cmd/controller"]}
    assert "rejected" in statuses
    rejected = [m for m in topics["cmd/controller"] if m["status"] == "rejected"]
    assert rejected[-1]["error"]["field"] == "mode"
    assert any(m["status"] == "accepted" for m in topics["cmd/emg"])
    assert topics["state"][-1]["schema"] == SCHEMA


def test_export_csv(engine: EngineProc, tmp_path) -> None:
    counts = export_csv(engine.record, tmp_path)
    assert counts["state"] > 10
    with open(tmp_path / "state.csv") as f:
        rows = list(csv.DictReader(f))
    assert "controller.stiffness" in rows[0] and "haptics.vibro.volts[3]" in rows[0]
    assert float(rows[-1]["sim_time_s"]) >= float(rows[0]["sim_time_s"])
    r = subprocess.run(
        [sys.executable, "-m", "server.cli", "export", str(engine.record), "--csv",
         str(tmp_path / "cli")],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cli" / "haptics_cuff.csv").exists()


def test_killed_engine_loses_at_most_a_second(tmp_path) -> None:
    e = start_engine(tmp_path)
    try:
        time.sleep(1.5)
        t_kill = e.client.state()["t"]
        e.proc.send_signal(signal.SIGKILL)
        e.proc.wait(timeout=10)
    finally:
        e.client.close()
    states = _topics(e.record)["state"]
    assert states, "nothing recorded before the kill"
    assert states[-1]["t"] > t_kill - 1.0


def test_clean_stop_writes_a_summary(tmp_path) -> None:
    path = tmp_path / "short.mcap"
    r = subprocess.run(
        [sys.executable, "-m", "server.engine", "--listen", "tcp/127.0.0.1:0", "--instance",
         "shortrun", "--duration", "1.0", "--record", str(path)],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {ch.topic for ch in summary.channels.values()}
    assert {"state", "haptics/cuff", "haptics/vibro", "events"} <= topics, topics
    assert summary.statistics.message_count > 50, summary.statistics
