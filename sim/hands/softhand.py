"""The Pisa/IIT SoftHand (001, 000): one synergy motor, the teleimpedance controller.

The spec is ``sim/softhand.py``; the identified disturbance model (001 eq 9) is
``sim/hands/softhand_disturbance.json`` (``teleimpedance identify --save``). The
objects' own grasp poses (``sim/objects.py``) were tuned on this hand; it overrides the egg's
and the side grasps of the 000 blocks (:data:`GRASPS`), and recommends the egg's pick grip,
:data:`GRASP_GRIPS`.
"""

from __future__ import annotations

from pathlib import Path

from sim.hands.entry import HandEntry
from sim.objects import Grasp
from sim.softhand import softhand_spec

#: The identified disturbance model (written by ``teleimpedance identify --save``; the same
#: file as ``server.experiments.identification_sweeps.DEFAULT_PARAMS_PATH``).
DISTURBANCE_MODEL = Path(__file__).resolve().with_name("softhand_disturbance.json")

#: Per-object grasp poses of this hand (docs/model.md, "Grip force"). The egg's own pose (from
#: above, fingers 8 cm past it) jams the fingertips on the table while the hand closes; when
#: they slip off, the tendon's stored tension snaps them into the shell (5 ms peak 16-20 N,
#: raw 48 N, above its 15 N). From the side, as the mug, the fingers meet the egg first:
#: the default pick (FDS 0.2) peaks at 10-13 N and holds it at ~9 N (seeds 0, 1, 3, 7).
#:
#: Side grasps of the 000 blocks with the palm 2 cm closer (``dy`` -0.02 m): the thumb tip and
#: the middle tip, the two F/T fingertips, then oppose on the block as 000's two ThimbleSenses
#: (the objects' own side grasps leave the thumb tip off it: S_thumb = 0, docs/slip_reflex.md).
#: dx, dz as the objects' own.
GRASPS: dict[str, Grasp] = {
    "block_tape": Grasp("side", dx=-0.03, dy=-0.02, dz=0.01),
    "block_wood": Grasp("side", dx=-0.03, dy=-0.02, dz=0.01),
    "block_sandpaper": Grasp("side", dx=-0.03, dy=-0.02, dz=0.01),
    "tied_blocks": Grasp("side", dx=-0.03, dy=-0.02),
    "egg": Grasp("side", dx=-0.03, dz=0.0),  # see above
}

#: The 000-like precision grasp of the blocks (the default grasp of ``teleimpedance
#: experiment slip-reflexes``, ``server/experiments/slip_trial.py``, with the reflex gains of
#: ``controllers.slip_reflex_params.GAIN_SETS["pinch"]``; ``--grasp side`` runs the side
#: grasps of :data:`GRASPS`): palm down, the TCP 3 cm above the
#: block's top (``dz``), the block's centre 7 cm ahead of the palm centre (``dx``) and 1 cm to
#: the thumb's side (``dy`` +0.01 m: the thumb is at -y in the palm-down pose). The thumb tip
#: then presses the block's -x face against the index, middle and ring tips on its +x face;
#: palm and proximal phalanges stay off it, so the two F/T tips (thumb, middle) carry ~70 %
#: of the normal force in the hold (the experiment's holds: ~45 %; the side grasps above:
#: ~15 %), as 000's ThimbleSenses.
#: Searched on block_wood at I_FF 0.45 A (dx -0.04..-0.10, dy +0.01..+0.036, dz -0.02..+0.03;
#: docs/slip_reflex.md, "The pinch"). It is a low-current grasp: at 1 A on the table the
#: closing fingers squeeze the block out of it (grip 0), so the console's EMG grasps (~1 A)
#: keep the side grasps of :data:`GRASPS`.
PINCH = Grasp("top", dx=-0.07, dy=0.01, dz=0.03)
PINCH_GRASPS: dict[str, Grasp] = {
    "block_tape": PINCH,
    "block_wood": PINCH,
    "block_sandpaper": PINCH,
    "tied_blocks": PINCH,
}

#: Recommended one-click pick grip per object, FDS [0-1] (``info.hand.grasp_grips``; the
#: console's default 0.2 elsewhere). The egg from the side at FDS 0.15 peaks at 9.6-10.6 N
#: and is held at 9-10 N (seeds 0, 1, 3), 1-2 N below the default's peak; FDS 0.3 crushes it.
GRASP_GRIPS = {"egg": 0.15}

HAND = HandEntry(
    name="softhand",
    description="Pisa/IIT SoftHand: 19 joints, one motor and tendon (adaptive synergy), 001/000",
    build_spec=softhand_spec,
    default_controller="teleimpedance",
    disturbance_model=DISTURBANCE_MODEL,
    grasps=GRASPS,
    grasp_grips=GRASP_GRIPS,
)
