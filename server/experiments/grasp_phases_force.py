"""The KIT hand's full grip: 100 % PWM on a rigid cylinder, against [28]'s grasp force
(``python -m server.experiments.grasp_phases_force [OBJECT]``).

The max-force baseline (004 §IV: every motor at 100 % PWM) takes the 004 §IV grasp pose of
`OBJECT` (default the rigid 70 mm cola glass, which no grip damages), closes and holds
``HOLD`` [s] on the table; the record is the experiment's 1 ms contact booking
(``grasp_phases_probe.CrushLoop``): the hand's normal force on the object per part, summed as
the thumb, the four fingers and the palm, over the last ``WINDOW`` [s] (mean).

``squeeze`` = total / 2 is our reading of [28]'s "grasp force": in a two-sided grasp the
object is squeezed by the force of one side, and the total normal force the damage model
uses (``sim.object_monitor``) counts both sides. [28] gives 31.8 +- 1.2 N
(``sim.hands.kit.KIT_GRASP_FORCE``); the hand's force is calibrated to it by
``sim.hands.kit.FORCE_SCALE`` (docs/kit_hand.md, "The hand's force").
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from server.experiments.grasp_phases_probe import PARTS, CrushLoop
from sim.objects_kit import KIT_OBJECTS

#: Time at 100 % after the start signal [s] (the baseline's close settles within ~0.7 s).
HOLD = 1.5
#: The record's tail that is averaged [s].
WINDOW = 0.5


@dataclass(frozen=True)
class FullGrip:
    """Mean normal forces on the object over the hold's last WINDOW [N]."""

    object: str
    total: float
    thumb: float
    fingers: float
    palm: float

    @property
    def squeeze(self) -> float:
        """Half the total [N]: the force of one side of a two-sided grasp."""
        return self.total / 2.0


def full_grip(obj: str = "cola_glass", seed: int = 0) -> FullGrip:
    """The baseline's 100 % grip on `obj` (one of ``KIT_OBJECTS``), on the table."""
    if obj not in KIT_OBJECTS:
        raise ValueError(f"object: {obj!r}; choose from {list(KIT_OBJECTS)}")
    loop = CrushLoop(obj, "max_force", seed, trace=False)
    loop.run_for(0.2)
    loop.segment("approach")
    loop.ctrl.start()
    loop.seg = "close"
    loop.run_for(HOLD)
    t = np.asarray(loop.rec["t"])
    parts = np.asarray(loop.rec["parts"])[t >= t[-1] - WINDOW]
    mean = parts.mean(axis=0)
    thumb = [i for i, p in enumerate(PARTS) if p.startswith("thumb")]
    palm = PARTS.index("palm")
    fingers = [i for i in range(len(PARTS)) if i not in thumb and i != palm]
    return FullGrip(
        object=obj,
        total=float(mean.sum()),
        thumb=float(mean[thumb].sum()),
        fingers=float(mean[fingers].sum()),
        palm=float(mean[palm]),
    )


if __name__ == "__main__":
    g = full_grip(sys.argv[1] if len(sys.argv) > 1 else "cola_glass")
    print(
        f"{g.object}: total {g.total:.1f} N (thumb {g.thumb:.1f}, fingers {g.fingers:.1f}, "
        f"palm {g.palm:.1f}); squeeze {g.squeeze:.1f} N"
    )
