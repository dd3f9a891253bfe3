"""How an operator closes a controller's hand at a grip g in [0, 1] and opens it again.

A hand controller reads its operator through EMG channels (teleimpedance, the slip reflex),
discrete intents (grasp_phases, max_force, ih2_force_slip) or both (position). A script that
grasps for the operator, such as the console's one-click pick (``web_ui/pick_and_lift.py``),
must not guess which: each controller declares it in its :class:`GripSpec`
(``ControllerSpec.grip``, published as ``info.controller.grip``)::

    close at grip g:  every declared channel c  ->  activation_c = clip(gain_c · g, 0, 1)
                      (channels not declared: 0), then the ``close_intent`` (with ``grasp``)
    open:             the ``open_mode`` if any (a current-driven hand that EMG cannot open),
                      every declared channel c  ->  its ``open_emg`` activation (others 0),
                      then the ``open_intent``; closing then restores the operator's mode

g is dimensionless; what it means for the hand is the declaration's ``doc`` (e.g. FDS
activation for teleimpedance, I_FF / I_FF,max for the slip reflex). A controller closed by an
intent alone has its own force targets and ignores g.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: Largest gain of a grip channel [-] (activation = gain · g is clipped to 1 anyway).
MAX_GAIN = 10.0


class GripError(ValueError):
    """A grip declaration that does not fit its controller.

    Attributes:
        field: Dotted field of the declaration (``grip.close_emg.fds``).
        reason: What is wrong and what is allowed.
    """

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}")
        self.field, self.reason = field, reason


def _clip01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


@dataclass(frozen=True)
class GripSpec:
    """How to close the hand at grip g and open it (``info.controller.grip``).

    Attributes:
        close_emg: (channel, gain) pairs: closing at grip g sets the channel's activation to
            ``clip(gain · g, 0, 1)`` [0-1]; channels the controller reads but not listed are
            set to 0. Empty: closing sends no EMG but rest (all 0).
        open_emg: (channel, activation [0-1]) pairs that open the hand and keep it open
            (unlisted channels 0).
        close_intent: Intent sent to close after the EMG (None: none), e.g. ``close``.
        grasp: Grasp type sent with `close_intent` (None: the controller's default).
        open_intent: Intent sent to open after the EMG (None: none), e.g. ``open``.
        open_mode: Mode that opens the hand and keeps it open (None: none); closing returns
            to the mode the operator had (its default mode if that was `open_mode`).
        doc: One line: what g means for this controller.
    """

    close_emg: tuple[tuple[str, float], ...] = (("fds", 1.0),)
    open_emg: tuple[tuple[str, float], ...] = (("edc", 0.5),)
    close_intent: str | None = None
    grasp: str | None = None
    open_intent: str | None = None
    open_mode: str | None = None
    doc: str = "FDS activation g, EDC 0"

    def check(
        self,
        emg_channels: tuple[str, ...],
        intents: tuple[str, ...] | None,
        modes: tuple[str, ...] = (),
    ) -> None:
        """Fit to a controller reading `emg_channels` and the intent `intents` (None: reads
        no intent) with `modes`; GripError naming the first bad field and what is allowed."""
        if self.open_mode is not None and self.open_mode not in modes:
            raise GripError(
                "grip.open_mode", f"must be one of {list(modes)}, got {self.open_mode!r}"
            )
        for kind, pairs in (("close_emg", self.close_emg), ("open_emg", self.open_emg)):
            names = [c for c, _ in pairs]
            if len(set(names)) != len(names):
                raise GripError(f"grip.{kind}", f"channels must be distinct, got {names}")
            hi = MAX_GAIN if kind == "close_emg" else 1.0
            for c, v in pairs:
                if c not in emg_channels:
                    raise GripError(
                        f"grip.{kind}.{c}", f"must be a channel the controller reads "
                        f"{list(emg_channels)}"
                    )  # fmt: skip
                ok = isinstance(v, int | float) and not isinstance(v, bool)
                if not (ok and math.isfinite(v) and 0.0 <= v <= hi):
                    raise GripError(f"grip.{kind}.{c}", f"must be finite in [0, {hi:g}], got {v!r}")
        for kind, action in (
            ("close_intent", self.close_intent),
            ("open_intent", self.open_intent),
        ):
            if action is None:
                continue
            if intents is None:
                raise GripError(f"grip.{kind}", f"{action!r}: the controller reads no intent")
            if action not in intents:
                raise GripError(f"grip.{kind}", f"must be one of {list(intents)}, got {action!r}")
        if self.grasp is not None and self.close_intent is None:
            raise GripError("grip.grasp", "needs a close_intent to go with")
        if not any(v > 0 for _, v in self.close_emg) and self.close_intent is None:
            raise GripError("grip.close_emg", "declares no way to close: a positive gain or a "
                            "close_intent is needed")  # fmt: skip

    def close_activations(self, g: float, channels: tuple[str, ...]) -> dict[str, float]:
        """Activation [0-1] of each of `channels` when closing at grip `g` [0-1]."""
        gains = dict(self.close_emg)
        return {c: _clip01(gains.get(c, 0.0) * g) for c in channels}

    def open_activations(self, channels: tuple[str, ...]) -> dict[str, float]:
        """Activation [0-1] of each of `channels` that opens the hand."""
        act = dict(self.open_emg)
        return {c: _clip01(act.get(c, 0.0)) for c in channels}

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (``info.controller.grip``)."""
        return {
            "close_emg": {c: float(v) for c, v in self.close_emg},
            "open_emg": {c: float(v) for c, v in self.open_emg},
            "close_intent": self.close_intent,
            "grasp": self.grasp,
            "open_intent": self.open_intent,
            "open_mode": self.open_mode,
            "doc": self.doc,
        }


def default_grip(emg_channels: tuple[str, ...], intents: tuple[str, ...] | None) -> GripSpec:
    """The grip of a controller that declares none: FDS = g, EDC 0 (opened by EDC 0.5) if it
    reads ``fds``; else the ``close``/``open`` intents (those it reads)."""
    if "fds" in emg_channels:
        opening = (("edc", 0.5),) if "edc" in emg_channels else ()
        return GripSpec(close_emg=(("fds", 1.0),), open_emg=opening)
    acts = intents or ()
    return GripSpec(
        close_emg=(),
        open_emg=(),
        close_intent="close" if "close" in acts else None,
        open_intent="open" if "open" in acts else ("release" if "release" in acts else None),
        doc="the controller's own grip on the close intent (g not used)",
    )
