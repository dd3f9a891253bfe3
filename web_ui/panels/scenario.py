"""The Scenario panel: object picker, the one-click pick-and-lift button, arm protocols and
segments, and the arm/object read-out.

Sends ``scenario {object}``, ``scenario {protocol}`` and ``arm {segment}``; the
pick-and-lift script is :mod:`web_ui.pick_and_lift`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from web_ui.panels.widgets import TOUCH_HOLD_S, PanelContext, fmt, pick, void
from web_ui.pick_and_lift import PICK_FDS
from wire.commands import PROTOCOLS


class ScenarioPanel:
    """Object, pick-and-lift, protocol and arm segment; built into the current container.

    Args:
        ctx: The console's panel context.
        info: The engine's info message (objects, protocols, segments, current object).
        on_pick: Starts the one-click pick-and-lift.
    """

    def __init__(
        self, ctx: PanelContext, info: dict[str, Any], on_pick: Callable[[], None]
    ) -> None:
        self._ctx = ctx
        gui = ctx.server.gui
        objects = tuple(info.get("objects") or ("none",))
        protocols = tuple(info.get("protocols") or PROTOCOLS)
        segments = tuple(info.get("segments") or ())
        current = info.get("model", {}).get("object") or "none"
        self.object = gui.add_dropdown("Object", objects, initial_value=pick(objects, current))
        self.object.on_update(self._on_object)
        self._object_touched = -math.inf
        self.pick = gui.add_button(
            "▶ Pick and lift (one click)",
            color="green",
            hint="arm: approach → hold → lift; the console closes the hand (FDS "
            f"{PICK_FDS}) during the hold",
        )
        self.pick.on_click(void(on_pick))
        self.protocol = gui.add_dropdown(
            "Protocol", protocols, initial_value=pick(protocols, "pick_and_place")
        )
        self.run_protocol = gui.add_button("Run protocol")
        self.run_protocol.on_click(
            void(lambda: ctx.sender.send("scenario", {"protocol": self.protocol.value}))
        )
        if segments:
            self.segment = gui.add_button_group("Arm segment", segments)
            self.segment.on_click(self._on_segment)
        self.phase = gui.add_markdown("arm: –")

    def _on_segment(self, event: Any) -> None:
        self._ctx.sender.send("arm", {"segment": event.target.value})

    def _on_object(self, _event: Any) -> None:
        if self._ctx.quiet:
            return
        self._object_touched = time.monotonic()
        self._ctx.sender.send("scenario", {"object": self.object.value})

    def sync(self, state: dict[str, Any], now: float | None = None) -> None:
        """The object set elsewhere (unless picked within :data:`TOUCH_HOLD_S`) and the
        arm/object line."""
        now = time.monotonic() if now is None else now
        obj = (state.get("object") or {}).get("name") or "none"
        if (
            obj in self.object.options
            and obj != self.object.value
            and now - self._object_touched > TOUCH_HOLD_S
        ):
            with self._ctx.writing():
                self.object.value = obj  # type: ignore[misc]
        arm = state.get("arm") or {}
        obj_st = state.get("object") or {}
        flags = [k for k in ("lifted", "dropped", "damaged") if obj_st.get(k)]
        self.phase.content = (
            f"arm: {arm.get('segment') or 'idle'} (protocol {arm.get('protocol')}) · object "
            f"{obj_st.get('name')}: {', '.join(flags) or 'resting'} · grip "
            f"{fmt(obj_st.get('grip_force'), '.1f')} N"
        )
