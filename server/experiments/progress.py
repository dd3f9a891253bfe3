"""A dependency-free progress bar on stderr for the experiment commands.

On a terminal it redraws one line (``\\r``); otherwise (pipes, CI logs) it prints a line per
finished step, so logs stay readable. ``Progress(enabled=False)`` is silent (tests).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Progress over `total` steps, each optionally with a fractional sub-progress.

    Args:
        total: Number of steps (runs) [-].
        label: Text before the bar.
        stream: Where to draw (default stderr).
        enabled: Draw at all (None: always; the style depends on ``stream.isatty()``).
    """

    WIDTH = 30

    def __init__(
        self,
        total: int,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool | None = None,
    ) -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = True if enabled is None else enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.done = 0
        self.frac = 0.0
        self.t0 = time.perf_counter()
        self._last_draw = 0.0

    def sub(self, fraction: float) -> None:
        """Progress within the current step, in [0, 1]."""
        self.frac = min(max(float(fraction), 0.0), 1.0)
        now = time.perf_counter()
        if now - self._last_draw > 0.2:
            self._draw("")

    def step(self, note: str = "") -> None:
        """One step finished (`note`: what it was)."""
        self.done = min(self.done + 1, self.total)
        self.frac = 0.0
        self._draw(note, force=True)

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()

    def _draw(self, note: str, force: bool = False) -> None:
        if not self.enabled:
            return
        self._last_draw = time.perf_counter()
        elapsed = self._last_draw - self.t0
        if not self.tty:
            if force:
                self.stream.write(
                    f"{self.label} [{self.done}/{self.total}] {note} ({elapsed:.0f} s)\n"
                )
                self.stream.flush()
            return
        x = (self.done + self.frac) / self.total
        fill = int(round(self.WIDTH * x))
        bar = "#" * fill + "." * (self.WIDTH - fill)
        text = f"\r{self.label} [{bar}] {100 * x:5.1f}% {self.done}/{self.total} {elapsed:5.0f} s"
        self.stream.write(f"{text} {note[:40]:<40}")
        self.stream.flush()
