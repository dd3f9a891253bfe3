"""The EMG watchdog's safety policy: what the session does with the controller when the
operator's EMG goes stale (docs/protocol.md, "EMG watchdog").

On the stale flag's rising edge the controller enters its declared safe action
(``controllers/declaration.py`` ``safe_action``: ``WatchdogConfig.action`` with its ramp),
event ``emg_stale``; once the controller reports the safe state reached, event ``emg_safe``
(once per stale episode); on the falling edge the controller leaves it and gets the mode the
operator asked for back, event ``emg_fresh``. Staleness itself is decided by
:class:`server.emg_input.EmgInput`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from server.emg_input import WatchdogConfig
from server.state_builder import json_float

#: One event for the bus: its type and fields.
Event = tuple[str, dict[str, Any]]


class WatchdogPolicy:
    """Edges of the EMG stale flag -> the controller's safe action and events.

    Args:
        config: The watchdog's action and ramp.

    Attributes:
        active: The controller is in its safe action (operator modes are deferred).
    """

    def __init__(self, config: WatchdogConfig) -> None:
        self.config = config
        self.active = False
        self._reached = False

    def reset(self, controller: Any) -> None:
        """Leave the safe action without events (a reset or a rebuilt controller)."""
        if self.active:
            controller.watchdog_leave()  # restore what the watchdog raised
        self.active = False
        self._reached = False

    def update(
        self, stale: bool, controller: Any, mode: str, sample_age: Callable[[], float]
    ) -> list[Event]:
        """Apply this tick's stale flag; ``mode`` is the operator's requested mode,
        ``sample_age()`` the age of the newest EMG sample [s]. Returns the events."""
        if stale and not self.active:
            self.active = True
            controller.watchdog_enter(self.config.action, self.config.ramp)
            return [("emg_stale", {"action": self.config.action})]
        if not stale and self.active:
            self.active = False
            self._reached = False
            controller.watchdog_leave()
            controller.set_mode(mode)
            return [("emg_fresh", {})]
        if stale and not self._reached:
            safe = controller.watchdog_safe()
            if safe is not None:
                self._reached = True
                shown = {k: json_float(v) for k, v in safe.items()}
                return [("emg_safe", {"since_last_sample_s": json_float(sample_age()), **shown})]
        return []
