"""Helpers of the console tests: an in-process viser console on a real engine's bus."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))

from server_helpers import EngineProc, free_port  # noqa: E402

from controllers.registry import get_controller  # noqa: E402
from sim.hands import get_hand  # noqa: E402


def info_for(hand: str, controller: str | None = None) -> dict[str, Any]:
    """The hand and controller blocks of ``info`` as the engine builds them."""
    entry = get_hand(hand)
    spec = get_controller(controller or entry.default_controller)
    return {"hand": entry.as_dict(), "controller": spec.as_dict()}


def wait_for(pred, timeout: float = 20.0, every: float = 0.02):
    """Poll `pred` until it returns a truthy value (returned) or `timeout` [s] (None).

    The default is long because it costs nothing when `pred` comes true: the CI host has run
    the engine at RTF 0.64 and the console's mirror of a REST change took over 5 s there."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        got = pred()
        if got:
            return got
        time.sleep(every)
    return None


class RunningConsole:
    """A Console on its own viser server, rendered by a thread like in ``serve``."""

    def __init__(self, engine: EngineProc) -> None:
        import viser

        from web_ui.console import Console
        from wire.bus import BusClient

        self.client = BusClient(engine.bus)
        self.server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        self.console = Console(self.server, self.client)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.console.run, args=(self.stop,), daemon=True)
        self.thread.start()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.get_port()}/"

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5.0)
        self.console.close()
        self.server.stop()
        self.client.close()
