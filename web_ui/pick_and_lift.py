"""The console's one-click pick-and-lift script, which reports how it went.

Stages (driven by the engine's ``state`` and events on the console's render thread):

1. ``opening``: open the hand as the live controller declares (``info.controller.grip``,
   :class:`Grip`: its EMG opening activations on the sliders, co-contraction mode off, then
   its open intent; without a declaration FDS 0 and EDC :data:`OPEN_EDC`) and wait until
   every motor is open (``state.motor.q`` within :data:`OPEN_TOL_FRAC` of the travel from
   its open limit, ``info.hand.motors[i].angle_range[0]``) and has stayed open for
   :data:`OPEN_SETTLE_S`, at most :data:`OPEN_TIMEOUT_S`;
2. ``approach``: run the arm protocol ``lift_and_hold`` (the opening inputs held);
3. ``hold``: at the protocol's hold segment close the hand at the chosen grip g as the
   controller declares (teleimpedance: FDS = g, EDC 0; the slip reflex: FDS = EDC = g; the
   intent controllers: their close intent) (g from the Scenario panel; without one, the
   hand's recommended grip for the object, ``info.hand.grasp_grips``, else :data:`PICK_FDS`:
   :func:`default_grip`);
4. at the end of the protocol: **success** if the object was lifted (``object_lifted`` or
   ``state.object.lifted``) and is still held, otherwise **failure** naming why: nothing was
   lifted, a drop, damage, an engine rejection, a reset, another protocol, a timeout
   (:data:`RUN_TIMEOUT_S`), or a command that could not be sent.

The report is a console notice (``notify`` with title "Pick and lift"); :attr:`result` keeps the
last one.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from web_ui.commands_out import CommandSender
    from web_ui.panels.emg import EmgPanel

#: Default FDS activation the pick closes the hand with [0-1]. Chosen from the measured grip
#: force of the SoftHand model (docs/model.md, "Grip force"): 0.2 holds the mug at ~57 N
#: (peak 62 N), within the real hand's range; 0.8 (the old default) squeezed it at 113 N.
PICK_FDS = 0.2
#: Allowed range of the pick's grip (FDS) [0-1].
GRIP_RANGE = (0.02, 1.0)
#: EDC activation the pick opens the hand with [0-1] (an extensor command opens a fist in
#: ~1 s; with FDS = EDC = 0 the SoftHand creeps open over > 6 s, and dropping EDC to 0 before
#: the hold half-closes it again), held through the approach; 0 when the hand closes.
OPEN_EDC = 0.5
#: A motor is open within this fraction of its travel from the open limit [-].
OPEN_TOL_FRAC = 0.05
#: The hand must stay open this long before the approach starts (a hand opening from a fist
#: springs back part-way; approaching then knocks the object away) [s].
OPEN_SETTLE_S = 0.5
#: Longest wait for the hand to open [s].
OPEN_TIMEOUT_S = 8.0
#: Longest whole run (the protocol takes ~7 s of simulated time) [s].
RUN_TIMEOUT_S = 40.0
#: Commands the script sends; a rejection of one ends the pick.
SENT_COMMANDS = ("scenario", "emg", "arm", "intent", "controller")
#: Title of the report notice.
TITLE = "Pick and lift"


@dataclasses.dataclass(frozen=True)
class Grip:
    """How the live controller closes at grip g and opens (``info.controller.grip``, declared
    by ``controllers/grip_spec.py``).

    Attributes:
        close_emg: Channel -> gain: closing at g sets clip(gain·g, 0, 1), other channels 0.
        open_emg: Channel -> activation [0-1] that opens the hand, other channels 0.
        close_intent: Intent sent after the EMG to close (None: none).
        grasp: Grasp type with `close_intent` (None: the controller's default).
        open_intent: Intent sent after the EMG to open (None: none).
        open_mode: Mode that opens the hand (None: none); closing restores the operator's.
        default_mode: The controller's default mode (restored if the operator's was
            `open_mode`).
    """

    close_emg: dict[str, float]
    open_emg: dict[str, float]
    close_intent: str | None = None
    grasp: str | None = None
    open_intent: str | None = None
    open_mode: str | None = None
    default_mode: str | None = None

    def close(self, g: float) -> dict[str, float]:
        """FDS and EDC [0-1] of a close at grip `g` [0-1]."""
        return {c: min(max(self.close_emg.get(c, 0.0) * g, 0.0), 1.0) for c in ("fds", "edc")}

    def open(self) -> dict[str, float]:
        """FDS and EDC [0-1] that open the hand."""
        return {c: min(max(self.open_emg.get(c, 0.0), 0.0), 1.0) for c in ("fds", "edc")}


#: The grip of a console whose engine publishes none (before ``info.controller.grip``).
DEFAULT_GRIP = Grip({"fds": 1.0}, {"edc": OPEN_EDC})


def _gains(raw: Any, hi: float) -> dict[str, float] | None:
    if not isinstance(raw, dict):
        return None
    out = {}
    for k, v in raw.items():
        if not (isinstance(v, int | float) and math.isfinite(v) and 0.0 <= v <= hi):
            return None
        out[str(k)] = float(v)
    return out


def _name(raw: Any) -> str | None:
    return raw if isinstance(raw, str) and raw else None


def grip_of(info: dict[str, Any]) -> Grip:
    """The live controller's :class:`Grip` (``info.controller.grip``); :data:`DEFAULT_GRIP`
    when the info has none or a malformed one (gains outside [0, 10], activations outside
    [0, 1])."""
    ctl = info.get("controller") or {}
    raw = ctl.get("grip")
    if not isinstance(raw, dict):
        return DEFAULT_GRIP
    close, opening = _gains(raw.get("close_emg"), 10.0), _gains(raw.get("open_emg"), 1.0)
    if close is None or opening is None:
        return DEFAULT_GRIP
    return Grip(
        close, opening, _name(raw.get("close_intent")), _name(raw.get("grasp")),
        _name(raw.get("open_intent")), _name(raw.get("open_mode")), _name(ctl.get("default_mode")),
    )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class PickResult:
    """How a pick ended.

    Attributes:
        ok: The object was lifted and is still held.
        reason: One line: what happened (success) or why it failed.
    """

    ok: bool
    reason: str


def is_open(q: Any, ranges: list[tuple[float, float]], tol_frac: float = OPEN_TOL_FRAC) -> bool:
    """Every motor angle `q` [rad] within `tol_frac` of its travel from its open (lower)
    limit; False when `q` is missing or does not fit `ranges` ((lo, hi) [rad] per motor)."""
    if not isinstance(q, list) or not q or len(q) != len(ranges):
        return False
    for x, (lo, hi) in zip(q, ranges, strict=True):
        if not isinstance(x, int | float) or not math.isfinite(x):
            return False
        if x > lo + tol_frac * (hi - lo):
            return False
    return True


def grasp_grips(info: dict[str, Any]) -> dict[str, float]:
    """The hand's recommended pick grip per object (``info.hand.grasp_grips``, FDS [0-1]);
    entries outside :data:`GRIP_RANGE` or not numbers are left out (empty if info lacks it)."""
    raw = (info.get("hand") or {}).get("grasp_grips")
    lo, hi = GRIP_RANGE
    if not isinstance(raw, dict):
        return {}
    return {
        str(k): float(v)
        for k, v in raw.items()
        if isinstance(v, int | float) and math.isfinite(v) and lo <= v <= hi
    }


def default_grip(grips: dict[str, float], object_name: str | None) -> float:
    """The pick grip [0-1] for `object_name`: the hand's recommended one (`grips`, from
    :func:`grasp_grips`), else :data:`PICK_FDS`."""
    return grips.get(object_name or "", PICK_FDS)


def motor_ranges(info: dict[str, Any]) -> list[tuple[float, float]]:
    """(lo, hi) [rad] of each motor of ``info.hand.motors`` (empty if info lacks them)."""
    out = []
    for m in (info.get("hand") or {}).get("motors") or []:
        r = m.get("angle_range") if isinstance(m, dict) else None
        if isinstance(r, list) and len(r) == 2 and all(isinstance(v, int | float) for v in r):
            out.append((float(r[0]), float(r[1])))
    return out


class PickAndLift:
    """The script's stage (None, ``opening``, ``approach``, ``hold``, ``lift``, ``judging``).

    Args:
        emg: The EMG panel whose sliders the script moves (and sends).
        sender: Sends the commands; its ``notify`` shows the report.
        clock: Monotonic clock [s] (tests pass their own).
    """

    def __init__(
        self,
        emg: EmgPanel,
        sender: CommandSender,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._emg, self._sender, self._clock = emg, sender, clock
        self.stage: str | None = None
        self.grip = PICK_FDS
        self.ranges: list[tuple[float, float]] = []
        self.grips: dict[str, float] = {}
        self.hand_grip = DEFAULT_GRIP
        #: The controller's mode in the newest state; the one the pick restores to close.
        self.mode: str | None = None
        self._restore: str | None = None
        self.object: str | None = None
        self.result: PickResult | None = None
        self._t0 = 0.0
        self._open_since: float | None = None
        self._lifted = False

    def apply_info(self, info: dict[str, Any]) -> None:
        """The hand's motor travel (``info.hand.motors``), its recommended grips
        (``info.hand.grasp_grips``), how its controller closes (``info.controller.grip``) and
        the object on the table (``info.model.object``)."""
        self.ranges = motor_ranges(info)
        self.grips = grasp_grips(info)
        self.hand_grip = grip_of(info)
        obj = (info.get("model") or {}).get("object")
        if isinstance(obj, str):
            self.object = obj

    def start(self, grip: float | None = None) -> None:
        """Open the hand; :meth:`on_state` starts the approach once it is open.

        Args:
            grip: FDS activation to close with [0-1] (None: :func:`default_grip` for the
                object on the table); outside :data:`GRIP_RANGE` the pick fails at once,
                naming the range.
        """
        g = default_grip(self.grips, self.object) if grip is None else grip
        lo, hi = GRIP_RANGE
        if not (isinstance(g, int | float) and math.isfinite(g) and lo <= g <= hi):
            self._finish(False, f"grip {g} is outside [{lo:g}, {hi:g}]")
            return
        self.grip = float(g)
        self._t0 = self._clock()
        self._open_since = None
        self._lifted = False
        self.result = None
        emg = self._emg
        if emg.cc_mode.value:
            emg.cc_mode.value = False  # type: ignore[misc]  # viser types it read-only
        self.stage = "opening"
        hg = self.hand_grip
        found = self.mode if self.mode != hg.open_mode else None
        self._restore = (found or hg.default_mode) if hg.open_mode is not None else None
        if not self._drive(hg.open_mode, hg.open(), hg.open_intent, None):
            return
        self._sender.notify(TITLE, f"opening the hand (grip {self.grip:.2f})", "info")

    def _drive(
        self, mode: str | None, emg: dict[str, float], intent: str | None, grasp: str | None
    ) -> bool:
        """`mode` if any, the EMG sliders to `emg` (sent), then `intent` (with `grasp`) if
        any; False (and the pick failed) if the mode or the intent could not be sent."""
        if mode is not None and not self._sender.send("controller", {"mode": mode}):
            self._finish(False, f"mode {mode} not sent ({self._sender.last_reason})")
            return False
        self._emg.fds.set_quietly(emg["fds"])
        self._emg.edc.set_quietly(emg["edc"])
        self._emg.send_emg()
        if intent is None:
            return True
        payload = {"action": intent} if grasp is None else {"action": intent, "grasp": grasp}
        if self._sender.send("intent", payload):
            return True
        self._finish(False, f"intent {intent} not sent ({self._sender.last_reason})")
        return False

    def _finish(self, ok: bool, reason: str) -> None:
        """End the pick; a pick that opened the hand by a mode and never closed it gives the
        operator's mode back (best effort)."""
        mode, self._restore = self._restore, None
        if mode is not None:
            self._sender.send("controller", {"mode": mode})
        self.stage = None
        self.result = PickResult(ok, reason)
        self._sender.notify(TITLE, ("succeeded: " if ok else "failed: ") + reason,
                            "ok" if ok else "error")  # fmt: skip

    def on_state(self, state: dict[str, Any]) -> None:
        """The newest state (panel refresh): which object is on the table; the hand open yet?
        timed out?"""
        mode = (state.get("controller") or {}).get("mode")
        if isinstance(mode, str):
            self.mode = mode
        if "object" in state:  # the object on the table (None: the empty table)
            name = (state["object"] or {}).get("name")
            self.object = name if isinstance(name, str) else None
        if self.stage is None:
            return
        elapsed = self._clock() - self._t0
        if self.stage == "opening":
            now = self._clock()
            if not is_open((state.get("motor") or {}).get("q"), self.ranges):
                self._open_since = None
            elif self._open_since is None:
                self._open_since = now
            if self._open_since is not None and now - self._open_since >= OPEN_SETTLE_S:
                if self._sender.send("scenario", {"protocol": "lift_and_hold"}):
                    self.stage = "approach"
                else:
                    self._finish(False, f"protocol not sent ({self._sender.last_reason})")
            elif elapsed > OPEN_TIMEOUT_S:
                q = (state.get("motor") or {}).get("q")
                self._finish(False, f"the hand did not open in {OPEN_TIMEOUT_S:g} s (motor {q})")
            return
        if (state.get("object") or {}).get("lifted"):
            self._lifted = True
        if self.stage == "judging":
            self._judge(state)
        elif elapsed > RUN_TIMEOUT_S:
            self._finish(False, f"timed out after {RUN_TIMEOUT_S:g} s in {self.stage}")

    def on_event(self, event: dict[str, Any]) -> None:
        """Engine events (render thread): phases move the script on; drops, damage,
        rejections and resets end it."""
        if self.stage is None:
            return
        kind = event.get("type")
        if kind == "reset" and self.stage != "opening":  # while opening, a reset is harmless
            self._restore = None  # the reset chose the controller's mode
            self._finish(False, "the scenario was reset")
        elif kind == "rejected" and event.get("command") in SENT_COMMANDS:
            self._finish(False, f"rejected by the engine: {event.get('command')}: "
                         f"{event.get('field') or 'payload'}: {event.get('reason')}")  # fmt: skip
        elif kind == "object_dropped" and self.stage != "opening":
            self._finish(False, f"{event.get('object') or 'the object'} was dropped")
        elif kind == "object_damaged" and self.stage != "opening":
            self._finish(False, f"{event.get('object') or 'the object'} was damaged "
                         f"(grip {self.grip:.2f} too hard)")  # fmt: skip
        elif kind == "object_lifted" and self.stage in ("hold", "lift"):
            self._lifted = True
        elif kind == "phase" and self.stage != "opening":
            self._on_phase(event)

    def _on_phase(self, event: dict[str, Any]) -> None:
        seg, proto = event.get("segment"), event.get("protocol")
        if proto != "lift_and_hold":
            self._finish(False, f"another protocol ({proto}) started")
        elif seg == "hold" and self.stage == "approach":
            self.stage = "hold"
            g = self.hand_grip
            mode, self._restore = self._restore, None
            self._drive(mode, g.close(self.grip), g.close_intent, g.grasp)
        elif seg == "lift" and self.stage == "hold":
            self.stage = "lift"
        elif seg is None:
            self.stage = "judging"  # on the next state, which shows the end of the protocol

    def _judge(self, state: dict[str, Any]) -> None:
        obj = state.get("object") or {}
        name = obj.get("name") or "no object"
        held = bool(obj.get("lifted")) and not obj.get("dropped")
        grip = obj.get("grip_force")
        if obj.get("name") is None:
            self._finish(False, "nothing lifted: there is no object on the table")
        elif self._lifted and held:
            g = "–" if grip is None else f"{float(grip):.1f} N"
            self._finish(True, f"{name} lifted and held (grip {g})")
        elif self._lifted:
            self._finish(False, f"{name} was lifted but not held at the end")
        else:
            self._finish(False, f"{name} was not lifted (grip {self.grip:.2f})")
