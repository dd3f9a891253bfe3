"""MCAP recording: the shared engine's live file reads back with state, haptics, events and
command channels (flushed while running); export to CSV; a killed engine loses at most the
flush period (0.5 s, docs/protocol.md), its part is recovered (default reader) and a restarted
engine continues the session."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import httpx
from mcap.reader import make_reader
from server_helpers import (
    ROOT,
    EngineProc,
    free_port,
    start_engine,
    start_serve,
    stop_proc,
    wait_http,
)

from server.pacing import STALL_PERIODS
from server.recording import FLUSH_PERIOD, export_csv, read_messages
from server.recording_session import LIVE_S, finalised
from wire.protocol import SCHEMA


def _topics(path) -> dict[str, list]:
    out: dict[str, list] = {}
    for topic, _, _, msg in read_messages(path):
        out.setdefault(topic, []).append(msg)
    return out


def test_live_recording_has_every_stream_and_commands(engine: EngineProc) -> None:
    c = engine.client
    c.put("emg", {"fds": 0.1, "edc": 0.1, "source": "synthetic"})
    c.put("controller", {"mode": "nope"})
    wanted = ("state", "haptics/cuff", "haptics/vibro", "viz", "events", "cmd/emg",
              "cmd/controller")  # fmt: skip
    t_end = time.monotonic() + 4 * FLUSH_PERIOD + 2.0  # flushed while running
    topics = _topics(engine.record)
    while time.monotonic() < t_end and not (
        all(topics.get(t) for t in wanted)
        and any(m["status"] == "rejected" for m in topics["cmd/controller"])
    ):
        time.sleep(0.05)
        topics = _topics(engine.record)
    for t in wanted:
        assert topics.get(t), f"no {t} messages in the recording"
    statuses = {m["status"] for m in topics["cmd/controller"]}
    assert "rejected" in statuses
    rejected = [m for m in topics["cmd/controller"] if m["status"] == "rejected"]
    assert rejected[-1]["error"]["field"] == "mode"
    assert any(m["status"] == "accepted" for m in topics["cmd/emg"])
    assert topics["state"][-1]["schema"] == SCHEMA


def test_export_csv(engine: EngineProc, tmp_path) -> None:
    # the recording is flushed periodically: wait (generously, for a loaded host) until it
    # holds more than 10 states (9 had been flushed once under load 15)
    t_end = time.monotonic() + 30.0
    while len(_topics(engine.record).get("state", ())) <= 10 and time.monotonic() < t_end:
        time.sleep(0.1)
    counts = export_csv(engine.record, tmp_path)
    assert counts["state"] > 10
    with open(tmp_path / "state.csv") as f:
        rows = list(csv.DictReader(f))
    assert "controller.stiffness" in rows[0] and "haptics.vibro.volts[3]" in rows[0]
    assert float(rows[-1]["sim_time_s"]) >= float(rows[0]["sim_time_s"])
    r = subprocess.run(
        [sys.executable, "-m", "launcher.cli", "export", str(engine.record), "--csv",
         str(tmp_path / "cli")],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cli" / "haptics_cuff.csv").exists()


def test_killed_engine_loses_at_most_the_flush_period(tmp_path) -> None:
    e = start_engine(tmp_path)
    try:
        assert e.client.wait_state(lambda s: s["t"] > 1.5, timeout=10.0) is not None
        t_kill = e.client.state()["t"]
        e.proc.send_signal(signal.SIGKILL)
        e.proc.wait(timeout=10)
    finally:
        e.client.close()
    states = _topics(e.record)["state"]
    assert states, "nothing recorded before the kill"
    # at most one flush period of simulation, plus one 10 ms state period, plus what a
    # catch-up after a short delay runs ahead of the wall clock (up to STALL_PERIODS, 20 ms:
    # the run at 20:10 UTC ended exactly on the bound without it)
    slack = 0.01 + STALL_PERIODS * 1e-3
    assert states[-1]["t"] > t_kill - FLUSH_PERIOD - slack


def test_clean_stop_writes_a_summary(tmp_path) -> None:
    path = tmp_path / "short.mcap"
    r = subprocess.run(
        [sys.executable, "-m", "server.engine", "--listen", "tcp/127.0.0.1:0", "--instance",
         "shortrun", "--duration", "1.0", "--record", str(path), "--rt-priority", "0"],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {ch.topic for ch in summary.channels.values()}
    assert {"state", "haptics/cuff", "haptics/vibro", "events"} <= topics, topics
    assert summary.statistics.message_count > 50, summary.statistics


def _default_reader_messages(path) -> int:
    """Messages the ``mcap`` package's default reader yields (it needs the summary)."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        return sum(1 for _ in reader.iter_messages())


def test_killed_part_is_recovered_by_export(tmp_path) -> None:
    """Issue 13: what a killed engine leaves opens with the default reader after
    ``teleimpedance export`` (which finalises it, keeping every complete record)."""
    e = start_engine(tmp_path)
    try:
        time.sleep(1.5)
        e.proc.send_signal(signal.SIGKILL)
        e.proc.wait(timeout=10)
    finally:
        e.client.close()
    n_before = len(_topics(e.record)["state"])
    assert not finalised(e.record), "a killed recorder writes no summary"
    time.sleep(LIVE_S + 0.2)  # export leaves parts alone that may still be written
    r = subprocess.run(
        [sys.executable, "-m", "launcher.cli", "export", str(e.record), "--csv", str(tmp_path / "csv")],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert finalised(e.record)
    assert _default_reader_messages(e.record) > 100
    assert len(_topics(e.record)["state"]) == n_before  # nothing complete was lost
    with open(tmp_path / "csv" / "state.csv") as f:
        assert sum(1 for _ in csv.DictReader(f)) == n_before


def test_restarted_engine_continues_the_session(tmp_path) -> None:
    """kill -9 under ``serve --record``: the restarted engine recovers the killed part,
    records the gap as an event, and the index ties the parts; export reads them all."""
    zport = free_port()
    rec = tmp_path / "rec.mcap"
    c = start_serve("--listen", f"tcp/127.0.0.1:{zport}", "--instance", f"rec{zport}",
                    "--record", str(rec))  # fmt: skip
    try:
        wait_http(c.url + "/api/health")
        time.sleep(1.0)
        pid = httpx.get(c.url + "/api/info").json()["pid"]
        os.kill(pid, signal.SIGKILL)
        wait_http(c.url + "/api/health", timeout=10, status=503)
        wait_http(c.url + "/api/health", timeout=40)
        assert httpx.get(c.url + "/api/info").json()["pid"] != pid
        time.sleep(2 * FLUSH_PERIOD + 1.5)  # the gap event: first timing update after recovery
    finally:
        assert stop_proc(c.proc) == 0
    part1 = tmp_path / "rec-r1.mcap"
    assert finalised(rec), "the restarted engine finalises the killed part"
    assert finalised(part1)
    index = json.loads((tmp_path / "rec.session.json").read_text())
    assert [p["file"] for p in index["parts"]] == ["rec.mcap", "rec-r1.mcap"]
    assert index["parts"][0]["recovered"] and index["parts"][0]["messages"] > 50
    (gap,) = index["gaps"]
    assert gap["after"] == "rec.mcap" and gap["before"] == "rec-r1.mcap" and gap["gap_s"] > 0
    events = _topics(part1)["events"]
    ev = [e for e in events if e["type"] == "recording_gap"]
    assert ev and ev[0]["gap_s"] == gap["gap_s"]
    counts = export_csv(rec, tmp_path / "csv")
    with open(tmp_path / "csv" / "state.csv") as f:
        parts = {row["part"] for row in csv.DictReader(f)}
    recorded = len(_topics(rec)["state"]) + len(_topics(part1)["state"])
    assert parts == {"0", "1"} and counts["state"] == recorded  # every state, both parts
