"""Haptic feedback devices of 001 §5 and 003 §III-B: upper-arm pressure cuff, forearm
vibrotactile array, electrotactile channel; :class:`HapticsChain` runs them per control tick.
See docs/haptics.md for the signal chain, ranges and sources."""

from controllers.haptics.chain import (
    MODES,
    VIBRO_FINGERS,
    HapticsChain,
    HapticsOutputs,
    HapticsParams,
)
from controllers.haptics.cuff import Cuff, CuffParams
from controllers.haptics.electrotactile import Electrotactile, ElectrotactileParams
from controllers.haptics.vibrotactile import (
    ErmMotor,
    VibrotactileArray,
    VibrotactileParams,
    design_sos,
)

__all__ = [
    "MODES",
    "VIBRO_FINGERS",
    "Cuff",
    "CuffParams",
    "Electrotactile",
    "ElectrotactileParams",
    "ErmMotor",
    "HapticsChain",
    "HapticsOutputs",
    "HapticsParams",
    "VibrotactileArray",
    "VibrotactileParams",
    "design_sos",
]
