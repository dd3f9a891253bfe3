"""``teleimpedance serve --headless``: the supervised engine is restarted after a kill, the
health route reports it, and SIGTERM stops everything cleanly."""

from __future__ import annotations

import os
import re
import signal
import time

import httpx
import pytest
from server_helpers import free_port, start_serve, stop_proc, wait_http

from launcher.supervisor import (
    BACKOFF_RESET_S,
    MAX_RESTART_DELAY,
    RESTART_DELAY,
    restart_delay,
)
from launcher.supervisor import main as supervisor_main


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


def _kill_engine_and_read_delay(url: str, log, n: int) -> tuple[int, float]:
    """SIGKILL the engine behind `url`; (its PID, the restart delay [s] the supervisor
    announced for this, the `n`-th, death)."""
    pid = httpx.get(url + "/api/info").json()["pid"]
    os.kill(pid, signal.SIGKILL)
    t_end = time.monotonic() + 10
    while time.monotonic() < t_end:
        found = re.findall(r"restarting in ([0-9.]+) s", log.read_text())
        if len(found) >= n:
            return pid, float(found[n - 1])
        time.sleep(0.05)
    raise AssertionError(f"no restart announced for death {n}: {log.read_text()}")


def _wait_uptime(url: str, seconds: float) -> None:
    wait_http(url + "/api/health", timeout=40)
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end:
        timing = httpx.get(url + "/api/health").json().get("timing") or {}
        if timing.get("uptime_s", 0.0) >= seconds:
            return
        time.sleep(0.2)
    raise AssertionError(f"engine did not reach {seconds} s of uptime")


def test_back_off_resets_after_an_engine_ran_five_seconds(tmp_path) -> None:
    """Issue 13 defect 6: the back-off doubled on every crash however long the engine had run.
    Now: killed after >= 5 s of run -> the short delay; killed again right after its restart
    -> doubled; then after >= 5 s of run -> the short delay again."""
    zport = free_port()
    log = tmp_path / "serve.log"
    c = start_serve("--listen", f"tcp/127.0.0.1:{zport}", "--instance", f"bo{zport}", stdout=log)
    try:
        _wait_uptime(c.url, BACKOFF_RESET_S + 0.3)
        _, d1 = _kill_engine_and_read_delay(c.url, log, 1)
        assert d1 == RESTART_DELAY
        wait_http(c.url + "/api/health", timeout=40)  # restarted, ran well under 5 s
        _, d2 = _kill_engine_and_read_delay(c.url, log, 2)
        assert d2 == 2 * RESTART_DELAY
        _wait_uptime(c.url, BACKOFF_RESET_S + 0.3)
        _, d3 = _kill_engine_and_read_delay(c.url, log, 3)
        assert d3 == RESTART_DELAY
        wait_http(c.url + "/api/health", timeout=40)
    finally:
        assert stop_proc(c.proc) == 0


def test_restart_delay_doubles_only_while_engines_die_young() -> None:
    assert restart_delay(None, 0.0) == RESTART_DELAY  # first death
    assert restart_delay(RESTART_DELAY, 1.0) == 2 * RESTART_DELAY
    assert restart_delay(4.0, 1.0) == MAX_RESTART_DELAY
    assert restart_delay(MAX_RESTART_DELAY, 0.0) == MAX_RESTART_DELAY
    assert restart_delay(MAX_RESTART_DELAY, BACKOFF_RESET_S) == RESTART_DELAY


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


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--watchdog-action", "warp"], "--watchdog-action: invalid choice"),
        (["--watchdog-timeout", "99"], "watchdog timeout must be in [0.005, 10] s"),
        (["--object", "anvil"], "--object 'anvil' unknown"),
        (["--rt-priority", "100"], "--rt-priority must be in [0, 99]"),
        (["--spin-us", "5000"], "--spin-us must be in [0, 1000] us"),
        (["--notice-seconds", "0.5"], "--notice-seconds: got 0.5; allowed [1, 3600] s"),
        (["--notice-seconds", "nan"], "--notice-seconds: got nan; allowed [1, 3600] s"),
    ],
)
def test_serve_refuses_bad_engine_options_before_starting(args, message, capsys) -> None:
    """Exit code 2 naming the option, at once (no engine is started, so none is restarted
    forever). ``serve``'s ``main`` in this process: the same code as ``python -m
    launcher.supervisor`` (which the served-console tests start), without a 10-20 s
    interpreter start-up and import per case on a loaded 2-core host."""
    argv = ["--headless", "--port", str(free_port()), *args]
    try:
        rc = supervisor_main(argv)
    except SystemExit as exc:  # argparse's own refusals (invalid choice)
        rc = exc.code
    out = capsys.readouterr()
    assert rc == 2, out.err
    assert message in out.err
    assert "engine" not in out.out  # nothing started
