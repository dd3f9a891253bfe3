"""Whether the console has followed a live hand switch (pure; no viser, no zenoh).

The engine switches hands between two ticks (``scenario {hand}``: events ``hand_changed``,
``scenario_loaded``); the console follows by fetching the engine's ``info`` again and
rebuilding its controls, plots and 3D view for the new hand. Until it has, its panels are the
old hand's. :class:`HandSwitchWatch` compares the hand the engine runs (``hand_changed``,
``state.hand``) with the hand the console shows and says what is going on as notices under
one key (:data:`KEY`, each superseding the one before):

===================  =======  ==============================================================
notice               level    when
===================  =======  ==============================================================
Hand switch          info     the engine runs another hand than the console shows
Hand switch slow     warn     the console still shows the old hand :data:`SLOW_S` later
Hand switch failed   error    the console's rebuild for the new hand raised (it retries)
Hand switched        ok       the console shows the new hand (with the time it took)
===================  =======  ==============================================================

While the console lags, :meth:`HandSwitchWatch.want_info` asks for the engine's ``info``
again every :data:`RETRY_S` (an ``info`` answered just before the switch, a lost query or a
failed rebuild are retried instead of leaving the old hand's panels up for good).
"""

from __future__ import annotations

import math
from typing import Any

from web_ui.notices import INFO_TTL_S, Notice

#: Notice key of every hand-switch notice (``console:`` like the console's own messages).
KEY = "console:hand"
#: The console still showing the old hand this long [s] after the engine switched is slow
#: (a rebuild takes well under a second on an idle host, a few seconds on a loaded one).
SLOW_S = 10.0
#: Seconds between two ``info`` requests while the console shows another hand.
RETRY_S = 2.0


def info_hand(info: dict[str, Any]) -> str | None:
    """The hand an ``info`` message describes (``info.hand.name``; None without one)."""
    name = (info.get("hand") or {}).get("name")
    return name if isinstance(name, str) and name else None


class HandSwitchWatch:
    """The hand the console shows against the hand the engine runs.

    Attributes:
        shown: The hand of the ``info`` the console last built its panels from (None
            before the first).
        target: The hand the engine runs while the console shows another (None when they
            agree).
    """

    def __init__(self) -> None:
        self.shown: str | None = None
        self.target: str | None = None
        self._since = math.nan  # when the engine was first seen on `target` (monotonic) [s]
        self._warned = False
        self._failed = ""  # the last failure reported for `target`
        self._asked = -math.inf

    def lag(self, now: float) -> float | None:
        """Seconds [s] the console has been showing another hand than the engine's (None
        when it shows the engine's)."""
        return None if self.target is None else now - self._since

    def on_event(self, event: dict[str, Any], now: float) -> Notice | None:
        """An engine event (``hand_changed`` names the new hand)."""
        if event.get("type") != "hand_changed":
            return None
        return self.on_hand(event.get("hand"), now)

    def on_hand(self, hand: Any, now: float) -> Notice | None:
        """The engine runs `hand` (from an event or the newest ``state.hand``) at `now`
        (monotonic [s]): the notice to post, if any."""
        if not isinstance(hand, str) or not hand or self.shown is None:
            return None
        if hand == self.shown:  # switched back before the console followed
            self.target = None
            return None
        if hand != self.target:
            self.target, self._since, self._warned, self._failed = hand, now, False, ""
            self._asked = -math.inf
            text = (
                f"the engine runs {hand}; the console is rebuilding its controls, plots and "
                f"3D view for it (they are {self.shown}'s until then)"
            )
            return Notice(KEY, "info", "Hand switch", text, now, now + SLOW_S + INFO_TTL_S)
        if not self._warned and now - self._since >= SLOW_S:
            self._warned = True
            text = (
                f"the console still shows {self.shown} {now - self._since:.0f} s after the "
                f"engine switched to {hand}: its controls are the old hand's; asking the "
                f"engine for its info again every {RETRY_S:g} s"
            )
            return Notice(KEY, "warn", "Hand switch slow", text, now)
        return None

    def want_info(self, now: float) -> bool:
        """True (at most every :data:`RETRY_S`) while the console shows another hand than
        the engine's: fetch ``info`` again."""
        if self.target is None or now - self._asked < RETRY_S:
            return False
        self._asked = now
        return True

    def applied(self, hand: str | None, now: float) -> Notice | None:
        """The console has built its panels from an ``info`` of `hand`: the "Hand switched"
        notice when that ends a switch (None for the first ``info`` or the same hand)."""
        old, target, since = self.shown, self.target, self._since
        self.shown = hand
        if hand is None or old is None or hand == old:
            if hand == target:
                self.target = None
            return None
        if target is not None and hand != target:  # an older info than the engine's hand
            return None
        self.target = None
        text = f"{old} → {hand}: controls, plots and 3D view rebuilt"
        if target == hand and math.isfinite(since):
            text += f" {now - since:.1f} s after the engine's switch"
        return Notice(KEY, "ok", "Hand switched", text, now, now + INFO_TTL_S)

    def failed(self, hand: str | None, error: BaseException, now: float) -> Notice | None:
        """Rebuilding the console for `hand` raised `error`: the notice (once per error and
        target hand; the console keeps retrying)."""
        if hand is None or hand == self.shown:
            return None
        if self.target != hand:
            self.on_hand(hand, now)
        what = f"{type(error).__name__}: {error}"
        if what == self._failed:
            return None
        self._failed = what
        text = (
            f"the console could not rebuild its panels for {hand} ({what}); it still shows "
            f"{self.shown} and retries every {RETRY_S:g} s"
        )
        return Notice(KEY, "error", "Hand switch failed", text, now)
