"""The hand registry: name -> module whose ``HAND`` is a :class:`~sim.hands.entry.HandEntry`.

Adding a hand is one module under ``sim/hands/`` and one line here. Modules are imported on
first use.
"""

from __future__ import annotations

import importlib

from sim.errors import ConfigError
from sim.hand_spec import HandSpec
from sim.hands.entry import HandEntry, MotorConstants

#: name -> module path (each defines ``HAND``).
HANDS: dict[str, str] = {
    "softhand": "sim.hands.softhand",
    "ih2": "sim.hands.ih2",
    "kit_soft": "sim.hands.kit",
    "hit_dexterous": "sim.hands.hit",
}
#: Hand of the console when none is chosen.
DEFAULT_HAND = "softhand"


def hand_names() -> tuple[str, ...]:
    """Registered hand names."""
    return tuple(HANDS)


def get_hand(name: str) -> HandEntry:
    """The entry of hand `name`; ConfigError lists the valid names."""
    if name not in HANDS:
        raise ConfigError(f"hand must be one of {list(HANDS)}, got {name!r}")
    entry = importlib.import_module(HANDS[name]).HAND
    assert isinstance(entry, HandEntry)
    return entry


def entry_for_spec(spec: HandSpec) -> HandEntry | None:
    """The entry registered under ``spec.name`` (whose sensors and drive the plant builds),
    or None for a spec no hand module registers (a test variant, a scratch hand)."""
    return get_hand(spec.name) if spec.name in HANDS else None


__all__ = [
    "DEFAULT_HAND",
    "HANDS",
    "HandEntry",
    "MotorConstants",
    "entry_for_spec",
    "get_hand",
    "hand_names",
]
