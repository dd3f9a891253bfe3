"""The console process: REST API (FastAPI/uvicorn) and, unless headless, the viser console.

Both are plain Zenoh clients of one engine instance (:class:`wire.bus.BusClient`).

Unless headless, ``web_ui.console.run(client, host, port, stop)`` is started in a daemon
thread with the shared client and returns soon after ``stop`` is set (imported only then, so
a headless console does not load viser).
"""

from __future__ import annotations

import contextlib
import ipaddress
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

import uvicorn

from server.api import Acks, create_app
from wire.bus import BusClient, BusConfig


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class _Server(uvicorn.Server):
    """uvicorn server whose signals are handled by :func:`run_console` (uvicorn's own
    handling re-raises the signal after shutdown, which would skip our clean-up)."""

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        yield


def run_console(
    bus: BusConfig,
    host: str = "127.0.0.1",
    port: int = 8000,
    viser_port: int = 8080,
    token: str | None = None,
    headless: bool = False,
    on_ready: Callable[[], None] | None = None,
    notice_seconds: float | None = None,
) -> None:
    """Serve the REST API (and the viser console) until SIGINT/SIGTERM (`notice_seconds`:
    the console's longest notice lifetime [s], ``web_ui.console.Console``)."""
    acks = Acks()
    client = BusClient(bus, on_event=acks.on_event)
    stop = threading.Event()
    try:
        app = create_app(client, acks, token)
        if not headless:
            from web_ui.console import run

            threading.Thread(
                target=run,
                args=(client, host, viser_port, stop, notice_seconds),
                name="viser",
                daemon=True,
            ).start()
        config = uvicorn.Config(app, host=host, port=port, log_level="warning", access_log=False)
        server = _Server(config)

        def on_signal(*_: Any) -> None:
            server.should_exit = True

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, on_signal)
        if on_ready is not None:
            on_ready()
        server.run()
    finally:
        stop.set()
        client.close()
