"""``teleimpedance serve``: the engine as a supervised child process plus the console.

The supervisor starts ``teleimpedance engine`` as a child, restarts it when it dies (after a
short back-off; the console reports "engine down" meanwhile, from the engine's liveliness
token), runs the console (REST API, viser unless ``--headless``) in this process, prints the
URLs, and on Ctrl-C / SIGTERM stops the console and then the engine (SIGTERM, then SIGKILL
after ``STOP_TIMEOUT``). A restarted engine records into ``FILE-r<n>.mcap`` so an earlier
recording is never overwritten.
"""

from __future__ import annotations

import argparse
import ctypes
import secrets
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from controllers.registry import controller_names
from server.bus import BusConfig
from server.console import is_loopback, run_console
from server.engine import add_bus_args, bus_config
from server.protocol import DEFAULT_ENDPOINT
from sim.hands import DEFAULT_HAND, hand_names

#: Seconds between an engine's death and its restart (doubles up to 8 s on repeated crashes).
RESTART_DELAY = 0.5
#: Seconds an engine gets to stop after SIGTERM before SIGKILL.
STOP_TIMEOUT = 5.0


def _die_with_parent() -> None:
    """In the child: receive SIGTERM when the supervisor dies, even by SIGKILL (Linux)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Supervisor:
    """Keeps one engine child running.

    Args:
        engine_args: Arguments of ``teleimpedance engine``.
        record: Recording path (restarts get a ``-r<n>`` suffix), or None.
    """

    def __init__(self, engine_args: list[str], record: str | None = None) -> None:
        self.engine_args = list(engine_args)
        self.record = record
        self.restarts = 0
        self.proc: subprocess.Popen[bytes] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="supervisor", daemon=True)

    def _argv(self) -> list[str]:
        argv = [sys.executable, "-m", "server.engine", *self.engine_args]
        if self.record:
            path = Path(self.record)
            if self.restarts:
                path = path.with_name(f"{path.stem}-r{self.restarts}{path.suffix}")
            argv += ["--record", str(path)]
        return argv

    def _spawn(self) -> subprocess.Popen[bytes]:
        return subprocess.Popen(self._argv(), preexec_fn=_die_with_parent)

    def start(self) -> None:
        self.proc = self._spawn()
        self._thread.start()

    def _watch(self) -> None:
        delay = RESTART_DELAY
        while not self._stop.is_set():
            proc = self.proc
            if proc is not None and proc.poll() is not None:
                started = time.monotonic()
                # a clean exit usually means the whole process group got Ctrl-C / SIGTERM:
                # give our own stop a moment to arrive before announcing a restart
                if proc.returncode == 0 and self._stop.wait(RESTART_DELAY):
                    return
                print(
                    f"teleimpedance serve: engine exited with code {proc.returncode}; "
                    f"restarting in {delay:.1f} s",
                    flush=True,
                )
                if self._stop.wait(delay):
                    return
                self.restarts += 1
                self.proc = self._spawn()
                # back off when it keeps dying quickly
                delay = min(8.0, delay * 2) if time.monotonic() - started < 5.0 else RESTART_DELAY
            self._stop.wait(0.1)

    def stop(self) -> None:
        """Stop watching, then stop the engine (SIGTERM, SIGKILL after STOP_TIMEOUT)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        proc = self.proc
        if proc is None or proc.poll() is not None:
            return
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="teleimpedance serve", description="Engine (supervised) + REST API + console."
    )
    add_bus_args(parser)
    parser.add_argument("--headless", action="store_true", help="no viser console")
    parser.add_argument("--host", default="127.0.0.1", help="REST/console bind address")
    parser.add_argument("--port", type=int, default=8000, help="REST API port")
    parser.add_argument("--viser-port", type=int, default=8080, help="viser console port")
    parser.add_argument(
        "--allow-remote", action="store_true", help="allow binding a non-loopback address"
    )
    parser.add_argument("--token", help="bearer token for mutating routes")
    parser.add_argument(
        "--no-engine", action="store_true", help="do not start an engine; attach to a running one"
    )
    parser.add_argument("--object", default="mug", help="engine: initial object")
    parser.add_argument(
        "--hand", default=DEFAULT_HAND, help=f"engine: hand, one of {list(hand_names())}"
    )
    parser.add_argument("--controller", help="engine: controller (default: the hand's own)")
    parser.add_argument("--seed", type=int, default=0, help="engine: random seed")
    parser.add_argument("--record", help="engine: record to FILE.mcap")
    parser.add_argument("--watchdog-timeout", type=float, default=0.1, help="engine: EMG stale [s]")
    parser.add_argument("--watchdog-action", default="min_stiffness", help="engine: safe state")
    parser.add_argument(
        "--rt-priority", type=int, default=0,
        help="engine: SCHED_FIFO priority of the loop, if permitted (docs/engine.md)",
    )  # fmt: skip
    parser.add_argument("--spin-us", type=float, help="engine: busy-wait before each tick [us]")
    parser.add_argument("--cpu", type=int, help="engine: pin the loop to this CPU (-1: last)")
    args = parser.parse_args(argv)

    token = args.token
    if args.hand not in hand_names():
        print(
            f"teleimpedance serve: --hand: got {args.hand!r}; allowed {list(hand_names())}",
            file=sys.stderr,
        )
        return 2
    if args.controller is not None and args.controller not in controller_names():
        print(
            f"teleimpedance serve: --controller: got {args.controller!r}; allowed "
            f"{list(controller_names())}",
            file=sys.stderr,
        )
        return 2
    if not is_loopback(args.host):
        if not args.allow_remote:
            print(
                f"teleimpedance serve: refusing to bind {args.host} (not loopback) without "
                "--allow-remote",
                file=sys.stderr,
            )
            return 2
        if token is None:
            token = secrets.token_urlsafe(24)
            print(f"teleimpedance serve: bearer token for mutating routes: {token}", flush=True)

    endpoint = (args.listen or [DEFAULT_ENDPOINT])[0]
    bus = bus_config(args)
    client_bus = BusConfig(
        bus.instance,
        connect=tuple(args.connect) if args.connect else (endpoint,),
        config_file=bus.config_file,
    )
    sup = None
    if not args.no_engine:
        engine_args = ["--instance", args.instance, "--listen", endpoint]
        if args.zenoh_config:
            engine_args += ["--zenoh-config", args.zenoh_config]
        engine_args += ["--object", args.object, "--seed", str(args.seed)]
        engine_args += ["--hand", args.hand]
        if args.controller is not None:
            engine_args += ["--controller", args.controller]
        engine_args += ["--watchdog-timeout", str(args.watchdog_timeout)]
        engine_args += ["--watchdog-action", args.watchdog_action]
        engine_args += ["--rt-priority", str(args.rt_priority)]
        if args.spin_us is not None:
            engine_args += ["--spin-us", str(args.spin_us)]
        if args.cpu is not None:
            engine_args += ["--cpu", str(args.cpu)]
        sup = Supervisor(engine_args, record=args.record)
        sup.start()

    def ready() -> None:
        print(
            f"teleimpedance serve: REST API  http://{args.host}:{args.port}/api/health", flush=True
        )
        print(f"teleimpedance serve: API docs  http://{args.host}:{args.port}/docs", flush=True)
        if not args.headless:
            print(
                f"teleimpedance serve: console   http://{args.host}:{args.viser_port}/", flush=True
            )
        print(f"teleimpedance serve: engine    {args.instance} on {endpoint}", flush=True)

    try:
        run_console(
            client_bus,
            host=args.host,
            port=args.port,
            viser_port=args.viser_port,
            token=token,
            headless=args.headless,
            on_ready=ready,
        )
    finally:
        if sup is not None:
            sup.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
