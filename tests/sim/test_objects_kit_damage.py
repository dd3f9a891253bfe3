"""The KIT objects' crush forces against 004's own damage results (§IV-B b, c) and the KIT
hand's full grip ([28]'s grasp force, ``sim.hands.kit.KIT_GRASP_FORCE``)."""

from __future__ import annotations

import math

from sim.hands.kit import KIT_GRASP_FORCE
from sim.objects import get_object
from sim.objects_kit import (
    BASELINE_DAMAGE_BOUND,
    BASELINE_HELD_BOUND,
    DAMAGED_BY_004_BASELINE,
    KIT_OBJECTS,
    NEW_OBJECTS,
)

#: Grasped by 004's baseline but not held (the jelly cup was pushed out of the hand), or the
#: same object at a second liquid level whose 004 verdict is not given separately.
_UNCONSTRAINED = ("jelly_cup", "plastic_cup_water")


def test_objects_the_baseline_damaged_are_in_the_pack() -> None:
    assert set(DAMAGED_BY_004_BASELINE) <= set(KIT_OBJECTS)
    assert len(DAMAGED_BY_004_BASELINE) == 10  # 004: nine (§IV-B c) and the dumpling (b)


def test_the_bounds_bracket_the_hands_full_grip() -> None:
    """Damaged by 004's baseline: below the full grip on a rigid cylinder, both sides of
    [28]'s 31.8 N; held undamaged: at least that (the largest 100 % grip measured on them,
    docs/kit_hand.md)."""
    assert BASELINE_DAMAGE_BOUND < 2.0 * KIT_GRASP_FORCE <= BASELINE_HELD_BOUND


def test_crush_forces_order_as_004s_baseline_damaged_them() -> None:
    """Every object 004's max-force baseline damaged is weaker than the hand's full grip, and
    every object of the pack it held undamaged bears it: one grip damaged the first and not
    the second. (The library's apple and orange, shared with 003, keep their own.)"""
    damaged = {o: get_object(o).fragility for o in DAMAGED_BY_004_BASELINE}
    pack = {o.name for o in NEW_OBJECTS}
    held = {
        o: get_object(o).fragility
        for o in KIT_OBJECTS
        if o in pack and o not in DAMAGED_BY_004_BASELINE and o not in _UNCONSTRAINED
    }
    assert max(damaged.values()) == BASELINE_DAMAGE_BOUND
    assert all(math.isfinite(f) for f in damaged.values())
    weaker = {o: f for o, f in held.items() if f < BASELINE_HELD_BOUND}
    assert not weaker, f"held undamaged by 004's baseline, yet weaker than its grip: {weaker}"
