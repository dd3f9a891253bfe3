"""The hand skin friction (``HandSpec.skin_friction``, sim/scene.py's explicit hand-object
pairs): the KIT hand's (and the IH2's glove's) silicone against the objects, every other hand
unchanged."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from sim.errors import ConfigError
from sim.hand_mjcf import HAND_CONTYPE, hand_contact_geoms
from sim.hand_spec import SKIN_FRICTION_RANGE
from sim.hands import get_hand, hand_names
from sim.hands.ih2 import SKIN_FRICTION as IH2_SKIN_FRICTION
from sim.hands.kit import SKIN_FRICTION
from sim.objects import get_object
from sim.scene import SceneConfig, build_model


def _contacts_at_index_tip(obj: str, skin: float | None) -> dict[str, np.ndarray]:
    """Hand geom name -> contact (friction (5,), solref (2,), solimp[:3]) of the KIT hand with
    `obj` placed on the index fingertip, with the given skin friction."""
    hand = get_hand("kit_soft")
    spec = dataclasses.replace(hand.spec, skin_friction=skin)
    m = build_model(SceneConfig(object_name=obj, hand=spec, grasps=hand.grasps))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    j = m.joint("object_free").qposadr[0]
    d.qpos[j : j + 3] = d.geom_xpos[m.geom("index_tip_g").id]
    mujoco.mj_forward(m, d)
    out = {}
    for i in range(d.ncon):
        c = d.contact[i]
        n1, n2 = m.geom(c.geom1).name, m.geom(c.geom2).name
        if n2.startswith("object"):
            out[n1] = np.concatenate([c.friction, c.solref, c.solimp[:3]])
        elif n1.startswith("object"):
            out[n2] = np.concatenate([c.friction, c.solref, c.solimp[:3]])
    return out


def test_only_the_kit_hand_and_the_ih2_have_a_skin_friction() -> None:
    assert get_hand("kit_soft").spec.skin_friction == SKIN_FRICTION
    assert get_hand("ih2").spec.skin_friction == IH2_SKIN_FRICTION  # docs/ih2.md
    for name in hand_names():
        if name not in ("kit_soft", "ih2"):
            spec = get_hand(name).spec
            assert spec.skin_friction is None, name
            m = build_model(SceneConfig(object_name="paper_cup", hand=spec))
            assert m.npair == 0 and m.nexclude == 0, name  # contacts as before: by priority


@pytest.mark.parametrize("obj", ["metal_bottle", "sponge"])
def test_skin_friction_sets_only_the_contact_friction(obj: str) -> None:
    """The same hand geoms touch the object; each contact's sliding friction becomes
    max(skin, surface), its spin/roll friction and softness (solref, solimp) stay the
    object's."""
    before = _contacts_at_index_tip(obj, None)
    after = _contacts_at_index_tip(obj, SKIN_FRICTION)
    surface = get_object(obj).friction
    assert before and sorted(before) == sorted(after)
    mu = max(SKIN_FRICTION, surface)
    for geom, a in after.items():
        b = before[geom]
        np.testing.assert_allclose(b[:2], surface, rtol=1e-6)
        np.testing.assert_allclose(a[:2], mu, rtol=1e-6)
        np.testing.assert_allclose(a[2:], b[2:], rtol=1e-6)  # spin, roll, solref, solimp


def test_a_surface_above_the_skin_keeps_its_own_friction() -> None:
    hand = get_hand("kit_soft")
    low = min(SKIN_FRICTION_RANGE)
    after = _contacts_at_index_tip("metal_bottle", low)
    surface = get_object("metal_bottle").friction
    assert surface > low and after
    for a in after.values():
        np.testing.assert_allclose(a[:2], surface, rtol=1e-6)
    assert hand.spec.skin_friction == SKIN_FRICTION  # the registry's spec is untouched


def test_pairs_cover_every_colliding_hand_geom() -> None:
    """hand_contact_geoms names every geom of the hand's collision class, each with its body."""
    spec = get_hand("kit_soft").spec
    m = build_model(SceneConfig(object_name="sponge", hand=spec))
    colliding = {
        (m.body(m.geom_bodyid[g]).name, m.geom(g).name)
        for g in range(m.ngeom)
        if m.geom_contype[g] == HAND_CONTYPE and not m.geom(g).name.startswith("object")
    }
    assert set(hand_contact_geoms(spec)) == colliding
    assert m.npair == len(colliding) * len(get_object("sponge").geoms)


@pytest.mark.parametrize("bad", [0.0, 2.5, math.nan, math.inf, -0.3])
def test_skin_friction_out_of_range_is_rejected_naming_it(bad: float) -> None:
    spec = dataclasses.replace(get_hand("kit_soft").spec, skin_friction=bad)
    lo, hi = SKIN_FRICTION_RANGE
    with pytest.raises(ConfigError, match=rf"skin_friction must be in \[{lo}, {hi}\]"):
        spec.validate()
