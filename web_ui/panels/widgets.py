"""What every control panel shares: range-checked numeric controls (:class:`Bounded` for
sliders, :class:`NumberBox` for typed numbers), the gate that keeps the console's own writes
from being sent (:class:`PanelContext`), and small GUI helpers.

A numeric value outside its control's range is refused at the control: the control goes back
to its previous value and a notification says why; nothing is sent. A control moved by a user
is not overwritten from the engine's state for :data:`TOUCH_HOLD_S`.

Typed numbers are text boxes parsed by Python's ``float`` (:func:`parse_number`): viser's
number input (Mantine) drops the letters of scientific notation in the browser ("1e9" became
19, "2e1" became 21) and leaves an empty box for "abc" without telling the server. The browser
sends a text box on every keystroke, so a :class:`NumberBox` commits the text once typing has
paused for :data:`COMMIT_S` ("1", "1e", "1e1" typed quickly is one value, 10).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import viser

from web_ui.commands_out import CommandSender

#: A control moved by a user is not overwritten from the engine's state for this long [s].
TOUCH_HOLD_S = 1.0
#: A typed number is committed (parsed, checked, sent) once its text is this old [s].
COMMIT_S = 0.8


def parse_number(text: str, lo: float, hi: float, label: str) -> float:
    """`text` parsed as Python's ``float`` parses it and checked against [`lo`, `hi`].

    Raises:
        ValueError: Not a number, not finite or outside the range; the message names `label`
            and the allowed range.
    """
    rng = f"[{lo:g}, {hi:g}]"
    try:
        v = float(str(text).strip())
    except ValueError:
        raise ValueError(f"{label}: {str(text)!r} is not a number; allowed {rng}") from None
    if not math.isfinite(v):
        raise ValueError(f"{label}: {text!s} is not finite; allowed {rng}")
    if not lo <= v <= hi:
        raise ValueError(f"{label}: {v:g} is outside {rng}; not sent")
    return v


class ThreadFlag:
    """A flag raised per thread: viser runs a control's callbacks synchronously in the thread
    that assigns its value, so a flag the console raises while it writes a control must be
    seen by that thread's callbacks only. A user's event on viser's thread at the same moment
    is not the console's own (one flag for every thread dropped such events)."""

    def __init__(self) -> None:
        self._local = threading.local()

    @property
    def on(self) -> bool:
        """True while the calling thread is inside :meth:`raised`."""
        return bool(getattr(self._local, "on", False))

    @contextlib.contextmanager
    def raised(self) -> Iterator[None]:
        """Raise the flag for the calling thread (nestable)."""
        before = self.on
        self._local.on = True
        try:
            yield
        finally:
            self._local.on = before


def show_number(v: float) -> str:
    """How a :class:`NumberBox` shows an accepted value (``"10"`` for 1e1, ``"0.0005"``)."""
    return format(float(v), ".10g")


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
        self._busy = ThreadFlag()  # this control's own writes (per thread)
        self._apply, self._refuse, self._gate, self.label = apply, refuse, gate, label
        handle.on_update(self._on_update)

    def _on_update(self, _event: Any) -> None:
        if self._busy.on:
            return
        v = self.handle.value
        if not isinstance(v, int | float) or not math.isfinite(v) or not self.lo <= v <= self.hi:
            with self._busy.raised():
                self.handle.value = self.good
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
        with self._busy.raised():
            self.good = float(v)
            self.handle.value = float(v)


class NumberBox:
    """A typed number: a text box parsed by ``float`` (:func:`parse_number`), range-checked.

    Same interface as :class:`Bounded` (``handle``, ``lo``, ``hi``, ``value``, ``touched``,
    :meth:`set_quietly`). Text typed by a user is pending until :meth:`poll` sees it
    :data:`COMMIT_S` old; then it is accepted (box shows the parsed value, `apply` is called)
    or refused (box back to the last good value, `refuse` says why, nothing sent).

    Args:
        handle: A viser text handle.
        lo, hi: Allowed closed range (units of the control).
        apply: Called with an accepted value (None: only remember it).
        refuse: Called with a message when a value is refused.
        gate: Returns False while the console writes the control itself (no send).
        label: Name used in refusals.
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
        self.handle, self.lo, self.hi, self.label = handle, lo, hi, label
        self.good = float(handle.value)
        self.touched = -math.inf
        #: Text typed by a user and when [monotonic s], not yet committed.
        self.pending: tuple[str, float] | None = None
        self._busy = ThreadFlag()  # this box's own writes (per thread)
        self._lock = threading.Lock()  # viser's callback thread vs the console's poll
        self._apply, self._refuse, self._gate = apply, refuse, gate
        handle.on_update(self._on_update)

    def _on_update(self, _event: Any) -> None:
        if self._busy.on or not self._gate():
            return
        now = time.monotonic()
        self.touched = now
        with self._lock:
            self.pending = (str(self.handle.value), now)

    def poll(self, now: float | None = None) -> bool | None:
        """Commit the pending text if it is :data:`COMMIT_S` old: True accepted, False
        refused, None nothing to do."""
        now = time.monotonic() if now is None else now
        if self.pending is None or now - self.pending[1] < COMMIT_S:
            return None
        return self.commit()

    def commit(self) -> bool | None:
        """Parse and apply the pending text now (True accepted, False refused, None none)."""
        with self._lock:
            if self.pending is None:
                return None
            text, self.pending = self.pending[0], None
        try:
            v = parse_number(text, self.lo, self.hi, self.label)
        except ValueError as err:
            self._show(self.good)
            self._refuse(str(err))
            return False
        self.good = v
        self.touched = time.monotonic()
        self._show(v)
        if self._apply is not None:
            self._apply(v)
        return True

    def _show(self, v: float) -> None:
        with self._busy.raised():
            if self.handle.value != show_number(v):
                self.handle.value = show_number(v)

    @property
    def value(self) -> float:
        return self.good

    def set_quietly(self, v: float) -> None:
        """Show `v` without sending (used to mirror the engine's state)."""
        self.good = float(v)
        self._show(v)


def mirror(box: Bounded | NumberBox, value: Any, now: float) -> bool:
    """Write the engine's `value` into `box` unless a user is editing it (pending text or
    touched within :data:`TOUCH_HOLD_S`); True if written."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return False
    if getattr(box, "pending", None) is not None or now - box.touched <= TOUCH_HOLD_S:
        return False
    if abs(float(value) - box.value) <= 1e-9 * max(1.0, abs(float(value))):
        return False
    box.set_quietly(float(value))
    return True


class PanelContext:
    """The server, the command sender and the write gate the panels of one console share.

    Args:
        server: viser server.
        sender: Sends the commands.
    """

    def __init__(self, server: viser.ViserServer, sender: CommandSender) -> None:
        self.server, self.sender = server, sender
        self._writer = ThreadFlag()

    @property
    def quiet(self) -> bool:
        """True while the calling thread writes controls itself (:meth:`writing`).

        Per thread: viser runs a control's callbacks synchronously in the thread that assigns
        its value, so only the writing thread's callbacks are the console's own. A user's
        pick, delivered on viser's thread while the render thread mirrors the engine's state
        into other controls, still sends (one flag for every thread dropped such picks: the
        papers browser test's object pick, lost under load)."""
        return self._writer.on

    def writing(self) -> contextlib.AbstractContextManager[None]:
        """The console writes controls itself (this thread): their callbacks must not send."""
        return self._writer.raised()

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

    def number(
        self,
        label: str,
        default: float,
        lo: float,
        hi: float,
        apply: Callable[[float], None] | None,
        name: str | None = None,
        hint: str | None = None,
    ) -> NumberBox:
        """A :class:`NumberBox` titled `label` (refusals name `name`, default `label`)."""
        rng = f"{lo:g} … {hi:g}"
        h = self.server.gui.add_text(
            label, show_number(default), hint=hint or f"a number in [{rng}] (1e1 = 10)"
        )
        return NumberBox(h, lo, hi, apply, self.refuse, self.gate, name or label)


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
