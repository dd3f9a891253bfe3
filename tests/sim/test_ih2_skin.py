"""The IH2's silicone glove (``sim.hands.ih2.SKIN_FRICTION``, ``HandSpec.skin_friction``): every
hand geom meets the mug through an explicit pair with the glove's friction (above the ceramic's)
and the mug's own softness, its automatic contacts with the mug excluded (docs/ih2.md, *The mug
after the lift*)."""

from __future__ import annotations

import pytest

from sim.hand_mjcf import hand_contact_geoms
from sim.hands import get_hand
from sim.hands.ih2 import SKIN_FRICTION
from sim.objects import SURFACES, get_object
from sim.plant import Plant
from sim.scene import SceneConfig, build_model
from sim.slip_adapter import true_friction


def test_the_mug_meets_every_ih2_geom_with_the_gloves_friction() -> None:
    hand = get_hand("ih2")
    mug = get_object("mug")
    ceramic = SURFACES[mug.surface].friction
    assert ceramic < SKIN_FRICTION  # the glove, not the ceramic, governs
    m = build_model(SceneConfig(object_name="mug", hand=hand.spec, grasps=hand.grasps))
    geoms = {g for _, g in hand_contact_geoms(hand.spec)}
    pairs = {}
    for k in range(m.npair):
        a, b = m.geom(m.pair_geom1[k]).name, m.geom(m.pair_geom2[k]).name
        pairs[(a, b)] = (m.pair_friction[k].copy(), m.pair_solref[k].copy())
    want = {(g, f"object_g{i}") for g in geoms for i in range(len(mug.geoms))}
    assert set(pairs) == want
    for friction, solref in pairs.values():
        assert friction[0] == pytest.approx(SKIN_FRICTION)
        assert solref[0] == pytest.approx(mug.contact_timeconst)
    assert m.nexclude == len(geoms)  # each hand body x the mug: its automatic contacts off


def test_the_true_friction_is_the_gloves_not_the_ceramics() -> None:
    """The friction protocol's ground truth (``sim.slip_adapter.true_friction``) is what the
    contacts use: the skin pair's, not the object geom's own (the mug's ceramic)."""
    hand = get_hand("ih2")
    mug = get_object("mug")
    plant = Plant(SceneConfig(object_name="mug", hand=hand.spec, grasps=hand.grasps))
    assert plant.model.geom_friction[plant.model.geom("object_g0").id][0] == pytest.approx(
        SURFACES[mug.surface].friction
    )
    assert true_friction(plant) == pytest.approx((SKIN_FRICTION, 0.005))
