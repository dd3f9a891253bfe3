"""``teleimpedance serve --headless``: the supervised engine is restarted after a kill, the
health route reports it, and SIGTERM stops everything cleanly."""

from __future__ import annotations

import os
import signal
import time

import httpx
from server_helpers import free_port, start_serve, stop_proc, wait_http


def test_engine_restarted_after_kill_and_clean_stop(tmp_path) -> None:
    zport = free_port()
    rec = tmp_path / "serve.mcap"
    c = start_serve(
        "--listen", f"tcp/127.0.0.1:{zport}", "--instance", f"sup{zport}", "--record", str(rec)
    )
    try:
        wait_http(c.url + "/api/health")
        pid = httpx.get(c.url + "/api/info").json()["pid"]
        os.kill(pid, signal.SIGKILL)
        down = wait_http(c.url + "/api/health", timeout=10, status=503)
        assert down.json()["status"] == "engine down"
        wait_http(c.url + "/api/health", timeout=40)
        new_pid = httpx.get(c.url + "/api/info").json()["pid"]
        assert new_pid != pid
        r = httpx.put(c.url + "/api/emg", json={"fds": 0.3, "edc": 0.1, "source": "synthetic"})
        assert r.status_code == 200
        assert (tmp_path / "serve-r1.mcap").exists(), "restart must not overwrite the recording"
    finally:
        code = stop_proc(c.proc)
    assert code == 0
    assert not _alive_after(new_pid, 5.0), "engine child survived the supervisor's SIGTERM"


def _alive_after(pid: int, timeout: float) -> bool:
    """Whether process `pid` still exists `timeout` [s] from now (returns as soon as it is
    gone; a reaped child or a zombie of another parent both count as gone)."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        try:
            state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
        except OSError:
            return False
        if state == "Z":
            return False
        time.sleep(0.02)
    return True
