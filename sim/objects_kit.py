"""The everyday objects and food items of 004 Fig. 4, as documented estimates.

004 gives the names, the range of masses (4.8 g paper cup ... 1133.8 g plastic cola bottle)
and which objects the baseline damaged; sizes, masses, friction and softness here are our
estimates of typical supermarket items (stated per object), as primitives. The library's
``paper_cup`` (4.8 g) and ``bottle`` (the 1133.8 g plastic cola bottle) are reused as
004's paper cup and cola plastic. Three drinking vessels are taken at two liquid levels (004:
31 grasps): the cola glass, the plastic cup and the metal bottle. An object pack: importing
this module registers them (``sim.objects.register_objects``); the KIT hand module
(``sim.hands.kit``) imports it, so the catalogue has them wherever hands are loaded.

Damage model: ``fragility`` is the crush force, the total normal force of the hand on the
object [N] (``sim.object_monitor``, low-passed) beyond which it counts as damaged. Reasoning
per class: thin-walled paper/plastic cups buckle at ~5-10 N of two-sided squeeze; an empty
aluminium can's wall dents at ~20-30 N; empty cartons and paper boxes crease at ~8-15 N;
bread, bananas and the yeast dumpling bruise or dent at ~5-20 N (fruit-firmness and
bread-compression figures of a few N per cm^2 over fingertip areas of ~2 cm^2); glass,
metal, full cartons and full bottles take > 100 N (inf where the hand cannot reach it); soft
bags, sponge and plushie deform without damage (inf).

Checked against 004's own results (§IV-B b, c): its max-force baseline damaged the plastic
and paper cup, both empty cans, the empty juice box, the toast, the bananas, the open PET
bottle, the papercraft cube and the yeast dumpling (:data:`DAMAGED_BY_004_BASELINE`), and
lifted every other object it held undamaged. So in one consistent damage model every object
it damaged is weaker than the hand's full grip and every object it held undamaged bears it.
The full grip: 004's hand is based on [28] (same motors and mechanism), whose grasp force is
31.8 N (``sim.hands.kit.KIT_GRASP_FORCE``, to which our hand's force is calibrated); as a
total normal force on the object, both sides of the grasp, that is 2 x 31.8 = 63.6 N on a
rigid cylinder (our baseline: 64.7 N on the cola glass, ``server.experiments.grasp_phases_force``).
On boxes and irregular objects more of the hand presses (palm, proximal phalanges) and the
calibrated 100 % grasp reaches 58-76 N on the objects 004's baseline held undamaged (75.7 N on
the salt sticks; docs/kit_hand.md, "The damage model's bounds"): the bound is that, rounded
up, 80 N (:data:`BASELINE_HELD_BOUND`). Every object the baseline damaged has an estimate of
at most 25 N (the empty cans' dent, :data:`BASELINE_DAMAGE_BOUND`), below 63.6 N. The objects
the baseline held undamaged with a lower estimate take the bound, a lower bound from 004's
result through our calibrated hand, not a measurement of the object: the empty rectangular
bottle (25 N), the potato starch carton and the bell pepper (40 N), the chips tube and the
mustard bottle (60 N), and the ice cone, the mie noodles, the salt sticks and the peppermint
tea (first estimated 10-15 N, then the cans' 25 N). The library's apple (80 N) and orange
(60 N, ``sim.objects``, shared with 003) keep theirs (the orange's is below the bound). The
jelly cup, which the baseline pushed out of the hand instead of holding, keeps its estimate.

Softness is the contact's solref time constant (0.004 rigid ... 0.03 very soft).
"""

from __future__ import annotations

import math

from sim.objects import GeomSpec, Grasp, ObjectSpec, register_objects


def _cyl(r: float, h: float) -> tuple[GeomSpec, ...]:
    return (GeomSpec("cylinder", (r, h / 2)),)


def _box(x: float, y: float, z: float) -> tuple[GeomSpec, ...]:
    return (GeomSpec("box", (x / 2, y / 2, z / 2)),)


def _o(
    name: str,
    desc: str,
    mass: float,
    geoms: tuple[GeomSpec, ...],
    rest: float,
    surface: str,
    rgba: tuple[float, float, float, float],
    fragility: float = math.inf,
    soft: float = 0.004,
    grasp: Grasp | None = None,
) -> ObjectSpec:
    return ObjectSpec(
        name,
        desc,
        mass,
        geoms,
        rest,
        surface,
        rgba,
        fragility=fragility,
        contact_timeconst=soft,
        grasp=grasp or Grasp("side", dx=-0.03),
    )


#: The objects 004's max-force baseline damaged (§IV-B c: nine; b: the yeast dumpling too).
DAMAGED_BY_004_BASELINE: tuple[str, ...] = (
    "plastic_cup", "paper_cup", "can_333_empty", "can_500_empty", "boxed_juice_empty",
    "toast_slices", "bananas", "pet_bottle_open", "papercraft_box", "yeast_dumpling",
)  # fmt: skip
#: The largest crush force among them, the empty cans' dent [N] (module doc).
BASELINE_DAMAGE_BOUND = 25.0
#: The objects 004's baseline held undamaged bear at least the hand's full grip [N]: the
#: largest total normal force of the 100 % grasp (force calibrated to [28]'s 31.8 N, i.e.
#: 2 x 31.8 = 63.6 N on a rigid cylinder) on those objects, 75.7 N measured on the salt sticks,
#: rounded up (module doc).
BASELINE_HELD_BOUND = 80.0
_SIDE = Grasp("side", dx=-0.03)
_TOP = Grasp("top", dx=-0.05)
#: Top grasps of 004's boxes and the dumpling (4-7.5 cm tall) for the KIT hand, whose thumb
#: is opposed to the fingers and points 10.5 cm out of the palm: the hand turned a quarter
#: turn about the vertical (``Grasp.roll``) so the thumb and the fingers close across the
#: box's short side, 2 cm closer to the fingers and 2 cm higher than ``_TOP``, so the open
#: thumb's tip clears the table beside the object instead of propping the hand on it (probe
#: and census, docs/kit_hand.md "Top grasps").
_TOP_ROLLED = Grasp("top", dx=-0.02, dz=0.02, roll=math.pi / 2)
#: The bananas' top grasp (4 cm tall: the palm-down thumb, 10.5 cm out of the palm, props the
#: hand on the table beside them, docs/kit_hand.md "Top grasps"): the hand pitched 0.55 rad
#: (32°) fingertips down (``Grasp.pitch``), so the thumb comes in obliquely from behind and
#: its distal pad meets the bunch (thumb f_Bar 177 mbar, Hall 0.63 N; palm down: none),
#: the TCP 2 cm further along the fingers than ``_TOP``'s and 2 cm higher, so the pitched
#: fingertips press the bunch less in the approach (docs/kit_hand.md "The bananas: a pitched
#: top grasp": the max-force baseline now holds them, damaged as in 004; the grasp-phases
#: controller's finger targets do not lift them).
_TOP_PITCHED = Grasp("top", dx=-0.03, dz=0.02, pitch=0.55)

#: 004 Fig. 4 objects not already in ``sim.objects`` (name -> spec).
NEW_OBJECTS: tuple[ObjectSpec, ...] = (
    _o("chips", "chips tube 75 mm x 230 mm, 190 g; held undamaged by 004's baseline "
       "(estimate 60 N)", 0.19, _cyl(0.0375, 0.23), 0.115, "paper", (0.9, 0.2, 0.1, 1.0),
       BASELINE_HELD_BOUND),
    _o("rect_bottle_empty", "rectangular empty plastic bottle 60 x 60 x 200 mm, 40 g; held "
       "undamaged by 004's baseline (estimate 25 N)", 0.04, _box(0.06, 0.06, 0.2), 0.1,
       "plastic", (0.8, 0.9, 1.0, 0.7), BASELINE_HELD_BOUND, 0.008),
    _o("cola_glass", "empty cola glass 70 mm x 150 mm, 300 g", 0.30, _cyl(0.035, 0.15),
       0.075, "glass", (0.8, 0.9, 0.9, 0.5), math.inf),
    _o("cola_glass_full", "cola glass 70 mm x 150 mm with 300 ml, 600 g", 0.60,
       _cyl(0.035, 0.15), 0.075, "glass", (0.4, 0.2, 0.1, 0.7), math.inf),
    _o("pet_bottle_open", "empty open PET bottle 65 mm x 220 mm, 25 g; its wall buckles at "
       "~12 N (baseline damaged it in 004)", 0.025, _cyl(0.0325, 0.22), 0.11, "plastic",
       (0.8, 0.95, 1.0, 0.6), 12.0, 0.01),
    _o("sponge", "kitchen sponge 70 x 45 x 100 mm (upright), 10 g", 0.01,
       _box(0.045, 0.07, 0.1), 0.05, "paper", (1.0, 0.9, 0.2, 1.0), math.inf, 0.03),
    _o("metal_bottle", "empty metal drinking bottle 70 mm x 240 mm, 250 g", 0.25,
       _cyl(0.035, 0.24), 0.12, "glass", (0.6, 0.6, 0.65, 1.0), math.inf),
    _o("metal_bottle_full", "metal drinking bottle 70 mm x 240 mm with 500 ml, 750 g", 0.75,
       _cyl(0.035, 0.24), 0.12, "glass", (0.5, 0.5, 0.6, 1.0), math.inf),
    _o("mustard_bottle", "mustard squeeze bottle 55 x 80 x 190 mm, 300 g", 0.30,
       _box(0.08, 0.055, 0.19), 0.095, "plastic", (1.0, 0.85, 0.1, 1.0), BASELINE_HELD_BOUND,
       0.006),
    _o("potato_starch", "potato starch carton 50 x 100 x 160 mm, 500 g", 0.5,
       _box(0.1, 0.05, 0.16), 0.08, "paper", (0.95, 0.95, 0.85, 1.0), BASELINE_HELD_BOUND,
       0.006),
    _o("capri_sun_empty", "empty Capri-Sun pouch 110 x 20 x 170 mm, 5 g (a bag: no damage)",
       0.005, _box(0.11, 0.02, 0.17), 0.085, "plastic", (0.7, 0.7, 0.8, 1.0), math.inf, 0.02),
    _o("capri_sun_full", "full Capri-Sun pouch 110 x 30 x 170 mm, 215 g", 0.215,
       _box(0.11, 0.03, 0.17), 0.085, "plastic", (0.7, 0.7, 0.8, 1.0), math.inf, 0.02),
    _o("can_333_empty", "empty can 333 ml, 66 mm x 115 mm, 13 g; dents at ~25 N", 0.013,
       _cyl(0.033, 0.115), 0.0575, "glass", (0.8, 0.1, 0.1, 1.0), 25.0),
    _o("can_500_empty", "empty can 500 ml, 66 mm x 168 mm, 16 g; dents at ~25 N", 0.016,
       _cyl(0.033, 0.168), 0.084, "glass", (0.2, 0.3, 0.8, 1.0), 25.0),
    _o("boxed_juice_full", "full 1 l juice carton 60 x 90 x 200 mm, 1040 g", 1.04,
       _box(0.09, 0.06, 0.2), 0.1, "paper", (1.0, 0.6, 0.1, 1.0), 150.0, 0.005),
    _o("boxed_juice_empty", "empty 1 l juice carton 60 x 90 x 200 mm, 30 g; creases at ~10 N",
       0.03, _box(0.09, 0.06, 0.2), 0.1, "paper", (1.0, 0.7, 0.3, 1.0), 10.0, 0.006),
    _o("elephant_plushie", "elephant plushie ~100 mm, 60 g", 0.06,
       (GeomSpec("sphere", (0.045,)),), 0.045, "paper", (0.6, 0.6, 0.7, 1.0), math.inf, 0.03),
    _o("peppermint_tea", "peppermint tea box 65 x 130 x 75 mm, 40 g (top grasp); held "
       "undamaged by 004's baseline", 0.04, _box(0.13, 0.065, 0.075), 0.0375,
       "paper", (0.3, 0.7, 0.3, 1.0), BASELINE_HELD_BOUND, 0.005, _TOP_ROLLED),
    _o("salt_sticks", "salt sticks box 40 x 80 x 200 mm, 250 g; held undamaged by 004's "
       "baseline", 0.25, _box(0.08, 0.04, 0.2), 0.1, "paper", (0.2, 0.3, 0.8, 1.0),
       BASELINE_HELD_BOUND, 0.005),
    _o("bell_pepper", "bell pepper 80 mm, 160 g", 0.16, (GeomSpec("sphere", (0.04,)),), 0.04,
       "fruit", (0.9, 0.1, 0.1, 1.0), BASELINE_HELD_BOUND, 0.008),
    _o("papercraft_box", "papercraft cube 60 mm, 15 g; folds in at ~8 N", 0.015,
       _box(0.06, 0.06, 0.06), 0.03, "paper", (0.9, 0.9, 0.6, 1.0), 8.0, 0.006),
    _o("plastic_cup", "empty thin plastic cup 75 mm x 95 mm, 5 g; buckles at ~6 N", 0.005,
       _cyl(0.0375, 0.095), 0.0475, "plastic", (0.9, 0.9, 1.0, 0.5), 6.0, 0.008),
    _o("plastic_cup_water", "thin plastic cup with 150 ml of water, 155 g; buckles at ~6 N",
       0.155, _cyl(0.0375, 0.095), 0.0475, "plastic", (0.6, 0.8, 1.0, 0.6), 6.0, 0.008),
    _o("toast_slices", "two toast slices upright 100 x 25 x 110 mm, 50 g; dented at ~6 N",
       0.05, _box(0.1, 0.025, 0.11), 0.055, "paper", (0.9, 0.75, 0.5, 1.0), 6.0, 0.02),
    _o("jelly_cup", "jelly cup 70 mm x 60 mm with a protruding lid, 150 g", 0.15,
       (GeomSpec("cylinder", (0.033, 0.03)), GeomSpec("cylinder", (0.038, 0.002),
        pos=(0.0, 0.0, 0.03), mass_share=0.0)), 0.03, "plastic", (0.9, 0.3, 0.4, 1.0),
       20.0, 0.006),
    _o("yeast_dumpling", "yeast dumpling 90 mm, 100 g, crumbly; dents at ~5 N (top grasp)",
       0.10, (GeomSpec("ellipsoid", (0.045, 0.045, 0.035)),), 0.035, "paper",
       (0.95, 0.92, 0.85, 1.0), 5.0, 0.025, _TOP_ROLLED),
    _o("ice_cone", "ice-cream cone (wafer) 50 mm x 120 mm, 20 g; held undamaged by 004's "
       "baseline", 0.02, _cyl(0.025, 0.12), 0.06, "paper", (0.85, 0.7, 0.4, 1.0),
       BASELINE_HELD_BOUND, 0.005),
    _o("bananas", "three bananas ~60 x 120 x 40 mm bunch, 500 g; bruise at ~20 N (top)", 0.5,
       (GeomSpec("capsule", (0.02, 0.06), euler=(0.0, math.pi / 2, 0.0)),), 0.02, "fruit",
       (1.0, 0.9, 0.2, 1.0), 20.0, 0.012, _TOP_PITCHED),
    _o("mie_noodles", "mie noodles pack 30 x 120 x 190 mm, 250 g; held undamaged by 004's "
       "baseline", 0.25, _box(0.12, 0.03, 0.19), 0.095, "paper",
       (1.0, 0.8, 0.2, 1.0), BASELINE_HELD_BOUND, 0.006),
)  # fmt: skip

#: The grasps of 004 §IV in Fig. 4 order (library names): the 30 names of Fig. 4's caption
#: and three at a second liquid level, 33 (004 counts 31 grasps; its caption and count differ
#: by two, we keep every named object).
KIT_OBJECTS: tuple[str, ...] = (
    "chips", "rect_bottle_empty", "cola_glass", "cola_glass_full", "pet_bottle_open",
    "bottle", "sponge", "metal_bottle", "metal_bottle_full", "mustard_bottle",
    "potato_starch", "capri_sun_empty", "can_333_empty", "can_500_empty", "boxed_juice_full",
    "elephant_plushie", "capri_sun_full", "boxed_juice_empty", "peppermint_tea",
    "salt_sticks", "apple", "bell_pepper", "papercraft_box", "paper_cup", "plastic_cup",
    "plastic_cup_water", "orange", "toast_slices", "jelly_cup", "yeast_dumpling",
    "ice_cone", "bananas", "mie_noodles",
)  # fmt: skip
#: The --quick subset: fragile and heavy, rigid and soft.
QUICK_OBJECTS: tuple[str, ...] = ("paper_cup", "can_333_empty", "bottle")


def crush_sources() -> list[tuple[str, float, str]]:
    """Each of the 33 grasps' crush force [N] (inf: none) and where it comes from, in
    ``KIT_OBJECTS`` order: (name, crush force, source); the table of docs/kit_hand.md
    ("The damage model's bounds")."""
    from sim.objects import get_object

    pack = {o.name for o in NEW_OBJECTS}
    unbound = {
        "jelly_cup": "estimate; 004's baseline pushed it out of the hand (no verdict)",
        "plastic_cup_water": "the plastic cup's estimate (004: one verdict per vessel)",
    }
    out = []
    for name in KIT_OBJECTS:
        f = get_object(name).fragility
        own = "" if name in pack else " (library object, `sim.objects`)"
        if name in DAMAGED_BY_004_BASELINE:
            src = "estimate of its class, damaged by 004's baseline: below 2 x 31.8 N"
        elif name in unbound:
            src = unbound[name]
        elif f == BASELINE_HELD_BOUND and name in pack:
            src = "held undamaged by 004's baseline: the calibrated hand's full grip"
        elif math.isinf(f):
            src = "no damage (glass, metal, full bottle, bag, sponge or plushie)"
        elif f >= BASELINE_HELD_BOUND:
            src = "estimate of its class, at least the full grip (004's baseline: undamaged)"
        else:
            src = "estimate, below the full grip although 004's baseline held it undamaged"
        src += own
        out.append((name, f, src))
    return out


register_objects(NEW_OBJECTS)
