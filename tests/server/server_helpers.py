"""Helpers of the server tests: real engine subprocesses on free loopback ports (Zenoh peer,
multicast off) and waiting on their events. Nothing here is mocked."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from server.bus import BusClient, BusConfig

ROOT = Path(__file__).resolve().parents[2]
#: Wall-clock budget for an engine to start publishing [s] (imports + plant build + Zenoh).
START_TIMEOUT = 30.0


def free_port() -> int:
    """A currently free TCP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class EngineProc:
    proc: subprocess.Popen[bytes]
    port: int
    instance: str
    client: BusClient
    record: Path | None

    @property
    def bus(self) -> BusConfig:
        return BusConfig(self.instance, connect=(f"tcp/127.0.0.1:{self.port}",))


def start_engine(tmp: Path, *extra: str, record: bool = True) -> EngineProc:
    port = free_port()
    instance = f"t{os.getpid()}x{port}"
    rec = tmp / "session.mcap" if record else None
    argv = [sys.executable, "-m", "server.engine", "--instance", instance]
    argv += ["--listen", f"tcp/127.0.0.1:{port}", *extra]
    if rec is not None:
        argv += ["--record", str(rec)]
    proc = subprocess.Popen(argv, cwd=ROOT)
    client = BusClient(
        BusConfig(instance, connect=(f"tcp/127.0.0.1:{port}",)),
        streams=("state", "haptics/cuff", "haptics/vibro", "viz"),
    )
    if client.wait_state(lambda s: True, timeout=START_TIMEOUT) is None:
        proc.kill()
        client.close()
        pytest.fail("engine did not publish state within the start timeout")
    return EngineProc(proc, port, instance, client, rec)


def stop_engine(e: EngineProc) -> int:
    e.client.close()
    if e.proc.poll() is None:
        e.proc.send_signal(signal.SIGTERM)
        try:
            return e.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            e.proc.kill()
            e.proc.wait()
            return -9
    return int(e.proc.returncode)


def wait_event(client: BusClient, pred, timeout: float = 3.0) -> dict | None:
    """First event (already received or arriving within `timeout` [s]) satisfying `pred`."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        for ev in list(client.events):
            if pred(ev):
                return ev
        time.sleep(0.005)
    return None
