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

import httpx
import pytest

from wire.bus import BusClient, BusConfig

ROOT = Path(__file__).resolve().parents[2]
#: Wall-clock budget for an engine or REST server to start answering [s] (imports + plant
#: build + Zenoh): a condition, so only a failure waits this long; a ``serve`` took over 30 s
#: with the host at load 13-17 (full run, three failures at the old 30 s).
START_TIMEOUT = 120.0
#: Engine options of every test engine: sleep between ticks instead of spinning the whole
#: period (the engine's default, which keeps one core busy for its lifetime). On a 2-core
#: host the spin took a core from the test process, Chromium and the other engine of a
#: ``serve``; the tests assert behaviour, not lateness (that is ``make bench``).
TEST_ENGINE_ARGS: tuple[str, ...] = ("--spin-us", "0")
#: And normal scheduling instead of the engine's default ``--rt-priority auto`` (SCHED_FIFO
#: 50 where permitted): the suite runs several engines at once on 2 cores, and FIFO loops
#: there would starve pytest, Chromium and each other.
TEST_PRIORITY_ARGS: tuple[str, ...] = ("--rt-priority", "0")


def with_test_args(
    args: tuple[str, ...] | list[str], *, spin: bool = True, priority: bool = True
) -> list[str]:
    """`args` plus :data:`TEST_ENGINE_ARGS` (`spin`) and :data:`TEST_PRIORITY_ARGS`
    (`priority`), each unless `args` set that option themselves (False: the engine's own
    default for it)."""
    args = list(args)
    if spin and "--spin-us" not in args:
        args += TEST_ENGINE_ARGS
    if priority and "--rt-priority" not in args:
        args += TEST_PRIORITY_ARGS
    return args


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


def start_engine(
    tmp: Path,
    *extra: str,
    record: bool = True,
    stderr: int | None = None,
    default_spin: bool = False,
    default_priority: bool = False,
) -> EngineProc:
    """An engine subprocess publishing on a free loopback port (`stderr`: e.g.
    ``subprocess.PIPE`` to read its messages; `default_spin`, `default_priority`: the
    engine's own spin and scheduling defaults instead of :func:`with_test_args`')."""
    port = free_port()
    instance = f"t{os.getpid()}x{port}"
    rec = tmp / "session.mcap" if record else None
    argv = [sys.executable, "-m", "server.engine", "--instance", instance]
    argv += ["--listen", f"tcp/127.0.0.1:{port}"]
    argv += with_test_args(extra, spin=not default_spin, priority=not default_priority)
    if rec is not None:
        argv += ["--record", str(rec)]
    proc = subprocess.Popen(argv, cwd=ROOT, stderr=stderr)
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


@dataclass
class ConsoleProc:
    proc: subprocess.Popen[bytes]
    url: str


def wait_http(url: str, timeout: float = START_TIMEOUT, status: int = 200) -> httpx.Response:
    """GET `url` until it answers `status` (returns the response) or fail after `timeout`."""
    t_end = time.monotonic() + timeout
    last: object = None
    while time.monotonic() < t_end:
        try:
            r = httpx.get(url, timeout=2.0)
            if r.status_code == status:
                return r
            last = r.status_code
        except httpx.HTTPError as exc:
            last = exc
        time.sleep(0.1)
    pytest.fail(f"{url} did not answer {status} within {timeout} s (last: {last})")


def start_serve(*args: str, stdout: Path | None = None) -> ConsoleProc:
    """``teleimpedance serve --headless`` on a free port with extra `args` (`stdout`: a file
    for its messages and its engines')."""
    port = free_port()
    argv = [sys.executable, "-m", "launcher.supervisor", "--headless", "--port", str(port)]
    argv += with_test_args(args)
    out = None if stdout is None else open(stdout, "wb")  # noqa: SIM115 - the child owns it
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=out)
    if out is not None:
        out.close()
    return ConsoleProc(proc, f"http://127.0.0.1:{port}")


def stop_proc(proc: subprocess.Popen[bytes], timeout: float = 20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            return proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            return -9
    return int(proc.returncode)


def _cpu_of_others() -> float:
    """CPU share [cores] used over the last second by processes that are not this test
    session's (this process and its children), from /proc."""

    def sample() -> dict[int, int]:
        out = {}
        for d in Path("/proc").iterdir():
            if d.name.isdigit():
                try:
                    f = (d / "stat").read_text().rsplit(")", 1)[1].split()
                    out[int(d.name)] = (int(f[11]) + int(f[12]), int(f[1]))  # utime+stime, ppid
                except (OSError, IndexError, ValueError):
                    pass
        return out

    a = sample()
    time.sleep(1.0)
    b = sample()
    mine = {os.getpid()}
    for pid, (_, ppid) in b.items():  # children and grandchildren of this session
        if ppid in mine:
            mine.add(pid)
    for pid, (_, ppid) in b.items():
        if ppid in mine:
            mine.add(pid)
    ticks = sum(b[p][0] - a[p][0] for p in b if p in a and p not in mine)
    return ticks / os.sysconf("SC_CLK_TCK")


def host_load() -> str:
    return f"other processes use {_cpu_of_others():.2f} of {os.cpu_count()} cores"


def host_overloaded() -> bool:
    """True when other processes take more than half a core (the engine needs ~one core)."""
    return _cpu_of_others() > 0.5


def assert_rt(ok: bool, what: str) -> None:
    """Assert a wall-clock (real-time) property; when it fails on a host whose other
    processes take more than half a core, skip with the measured load instead (the engine
    needs about one of the two cores; the failure would say nothing about the engine)."""
    if ok:
        return
    if host_overloaded():
        pytest.skip(f"host overloaded by other processes ({host_load()}): {what}")
    raise AssertionError(what)
