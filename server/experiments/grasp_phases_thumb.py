"""Where the thumb meets each object: a census over the 004 §IV grasps
(``python -m server.experiments.grasp_phases_thumb [OBJECT ...]``).

Per object, the grasp-phases controller runs the trial's approach and reach & close, then
``SETTLE`` [s] of its load phase on the table (no lift). Reported: the thumb's largest
barometer [mbar] and Hall normal force [N] (what the controller sees), the normal contact force
[N] on each thumb segment (proximal, intermediate, distal: what touches), the thumb's contact
normal against the index's and middle's (``oppose``: the cosine between the mean contact
normals pointing into the object, -1 = the thumb pushes straight against the fingers), and the
verdict ``sensed`` (thumb f_Bar >= theta_contact or Hall normal >= 0.1 N). Used for
docs/kit_hand.md, "The thumb's opposition".
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.grasp_phases import GraspPhasesController
from controllers.grasp_phases_params import GraspPhasesParams
from server.experiments.grasp_phases import LOAD_TIMEOUT, _Loop
from sim.objects_kit import KIT_OBJECTS
from sim.plant import Plant

#: Time in the load phase, on the table, before the census is taken [s].
SETTLE = 0.5
#: Hall normal force that counts as a sensed thumb contact [N].
HALL_SENSED = 0.1


@dataclass(frozen=True)
class ThumbContact:
    object: str
    reached_load: bool
    f_bar: float
    hall_n: float
    segment_n: tuple[float, float, float]
    oppose: float
    sensed: bool


def _normals(plant: Plant, obj_body: int, prefixes: tuple[str, ...]) -> tuple[np.ndarray, float]:
    """Force-weighted mean contact normal [-] (3,) from the hand into the object, total N."""
    m, d = plant.model, plant.data
    acc = np.zeros(3)
    total = 0.0
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
        n1, n2 = m.geom(c.geom1).name, m.geom(c.geom2).name
        if b2 == obj_body and n1.startswith(prefixes):
            sign = 1.0
        elif b1 == obj_body and n2.startswith(prefixes):
            sign = -1.0
        else:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        normal = c.frame[:3] * sign  # from geom1 to geom2: from the finger into the object
        acc += normal * f6[0]
        total += f6[0]
    return acc / max(float(np.linalg.norm(acc)), 1e-12), total


def census(obj: str, seed: int = 0) -> ThumbContact:
    """The thumb's contact on `obj` after reach & close and ``SETTLE`` s of load."""
    L = _Loop(obj, "grasp_phases", seed, trace=False)
    c = L.ctrl
    assert isinstance(c, GraspPhasesController)
    L.run_for(0.2)
    L.segment("approach")
    c.start()
    reached = L.run_for(LOAD_TIMEOUT, lambda: c.phase == "load")
    L.run_for(SETTLE)
    p = L.plant
    ob = p.model.body("object").id
    prox, mid, tip = (_normals(p, ob, (f"thumb_{s}",))[1] for s in ("p1_g", "p2_g", "tip_g"))
    n_t, f_t = _normals(p, ob, ("thumb_",))
    n_f, f_f = _normals(p, ob, ("index_", "middle_"))
    oppose = float(n_t @ n_f) if f_t > 0 and f_f > 0 else float("nan")
    f_bar = float(L.tac.barometer[0].max())
    hall_n = float(L.tac.hall[0, 2])
    theta = GraspPhasesParams().theta_contact
    return ThumbContact(
        obj,
        reached,
        f_bar,
        hall_n,
        (prox, mid, tip),
        oppose,
        f_bar >= theta or hall_n >= HALL_SENSED,
    )


if __name__ == "__main__":
    names = tuple(sys.argv[1:]) or KIT_OBJECTS
    n_sensed = 0
    for name in names:
        r = census(name)
        n_sensed += r.sensed
        s = " ".join(f"{v:5.1f}" for v in r.segment_n)
        print(
            f"{name:20s} load {r.reached_load!s:5s} fbar {r.f_bar:6.0f} hall_n {r.hall_n:5.2f} "
            f"seg[N] {s} oppose {r.oppose:+.2f} sensed {r.sensed}",
            flush=True,
        )
    print(f"thumb sensed on {n_sensed} of {len(names)}")
