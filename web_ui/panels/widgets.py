"""What every control panel shares: range-checked numeric controls (:class:`Bounded`), the
gate that keeps the console's own writes from being sent (:class:`PanelContext`), and small
GUI helpers.

A numeric value outside its control's range is refused at the control: the control goes back
to its previous value and a notification says why; nothing is sent. A control moved by a user
is not overwritten from the engine's state for :data:`TOUCH_HOLD_S`.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import viser

from web_ui.commands_out import CommandSender

#: A control moved by a user is not overwritten from the engine's state for this long [s].
TOUCH_HOLD_S = 1.0


class Bounded:
    """A numeric control whose out-of-range values are refused (reverted, not sent).

    Args:
        handle: A slider or number handle.
        lo, hi: Allowed closed range (units of the control).
        apply: Called with an accepted value changed by a user or by code (None: only
            remember it, e.g. a parameter read when a button is pressed).
        refuse: Called with a message when a value is refused.
        gate: Returns False while the console writes the control itself (no send).
    """

    def __init__(
        self,
        handle: Any,
        lo: float,
        hi: float,
        apply: Callable[[float], None] | None,
        refuse: Callable[[str], None],
        gate: Callable[[], bool],
        label: str,
    ) -> None:
        self.handle, self.lo, self.hi = handle, lo, hi
        self.good = float(handle.value)
        self.touched = -math.inf
        self._busy = False
        self._apply, self._refuse, self._gate, self.label = apply, refuse, gate, label
        handle.on_update(self._on_update)

    def _on_update(self, _event: Any) -> None:
        if self._busy:
            return
        v = self.handle.value
        if not isinstance(v, int | float) or not math.isfinite(v) or not self.lo <= v <= self.hi:
            self._busy = True
            try:
                self.handle.value = self.good
            finally:
                self._busy = False
            self._refuse(f"{self.label}: {v} is outside [{self.lo:g}, {self.hi:g}]; not sent")
            return
        self.good = float(v)
        if not self._gate():
            return
        self.touched = time.monotonic()
        if self._apply is not None:
            self._apply(float(v))

    @property
    def value(self) -> float:
        return self.good

    def set_quietly(self, v: float) -> None:
        """Show `v` without sending (used to mirror the engine's state)."""
        self._busy = True
        try:
            self.good = float(v)
            self.handle.value = float(v)
        finally:
            self._busy = False


class PanelContext:
    """The server, the command sender and the write gate the panels of one console share.

    Args:
        server: viser server.
        sender: Sends the commands.
    """

    def __init__(self, server: viser.ViserServer, sender: CommandSender) -> None:
        self.server, self.sender = server, sender
        self.quiet = False

    @contextlib.contextmanager
    def writing(self) -> Iterator[None]:
        """The console writes controls itself: their callbacks must not send."""
        self.quiet = True
        try:
            yield
        finally:
            self.quiet = False

    def gate(self) -> bool:
        return not self.quiet

    def refuse(self, reason: str) -> None:
        self.sender.refused += 1
        self.sender.last_reason = reason
        self.sender.notify("Refused", reason, "warn")

    def bounded(
        self, handle: Any, lo: float, hi: float, apply: Callable[[float], None] | None, label: str
    ) -> Bounded:
        """A :class:`Bounded` control with this console's refusal and gate."""
        return Bounded(handle, lo, hi, apply, self.refuse, self.gate, label)


def void(fn: Callable[[], Any]) -> Callable[[Any], None]:
    """A click callback running `fn` and dropping its result."""

    def cb(_event: Any) -> None:
        fn()

    return cb


def pick(options: tuple[str, ...], want: str) -> str:
    """`want` if it is one of `options`, else the first option."""
    return want if want in options else options[0]


def fmt(x: Any, spec: str = ".2f") -> str:
    """A number for a read-out line ("–" for None)."""
    return "–" if x is None else format(float(x), spec)
