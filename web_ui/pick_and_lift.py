"""The console's one-click pick-and-lift script: open the hand, run the arm protocol
``lift_and_hold``, and close the hand (FDS :data:`PICK_FDS`) when the protocol's ``hold``
segment starts (engine ``phase`` events); it ends with the protocol.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from web_ui.commands_out import CommandSender
    from web_ui.panels.emg import EmgPanel

#: FDS activation the one-click pick-and-lift uses to close the hand [0-1].
PICK_FDS = 0.8


class PickAndLift:
    """The script's stage (None, ``approach``, ``hold``) driven by the engine's events.

    Args:
        emg: The EMG panel whose sliders the script moves (and sends).
        sender: Sends the protocol command.
    """

    def __init__(self, emg: EmgPanel, sender: CommandSender) -> None:
        self._emg, self._sender = emg, sender
        self.stage: str | None = None

    def start(self) -> None:
        """Open the hand and run ``lift_and_hold``; :meth:`on_event` closes the hand during
        the protocol's hold segment."""
        emg = self._emg
        if emg.cc_mode.value:
            emg.cc_mode.value = False  # type: ignore[misc]  # viser types it read-only
        emg.fds.set_quietly(0.0)
        emg.edc.set_quietly(0.0)
        emg.send_emg()
        if self._sender.send("scenario", {"protocol": "lift_and_hold"}):
            self.stage = "approach"

    def on_event(self, event: dict[str, Any]) -> None:
        """Engine events (render thread): a ``phase`` event moves the script on."""
        if event.get("type") != "phase" or self.stage is None:
            return
        seg, proto = event.get("segment"), event.get("protocol")
        if proto != "lift_and_hold":
            self.stage = None
        elif seg == "hold" and self.stage == "approach":
            self.stage = "hold"
            self._emg.fds.set_quietly(PICK_FDS)
            self._emg.send_emg()
        elif seg is None:
            self.stage = None
