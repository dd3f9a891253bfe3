"""Grasp-outcome monitor: contact forces between hand and object, lifted/dropped/damaged.

Updated once per control period. Damage uses the hand's total normal force on the object,
low-passed with a 5 ms time constant so a single-step impact spike does not count.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from sim.objects import SURFACES, Grasp, Surface, get_object
from sim.sensors import ObjectStatus

LIFT_THRESHOLD = 0.02  # [m] above rest height
DROP_NO_CONTACT = 0.05  # [s] without any hand contact after a lift
DAMAGE_TAU = 0.005  # [s] low-pass of the grip force for the damage test
TABLE_SURFACE = "wood"


class ObjectMonitor:
    """Resolves hand/object geoms once and tracks the object's state."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        object_name: str | None,
        tip_geoms: dict[str, int],
        grasp: Grasp | None = None,
    ):
        self.m, self.d = model, data
        self.spec = get_object(object_name) if object_name else None
        if self.spec is not None and grasp is not None:  # the hand's own grasp of it
            self.spec = dataclasses.replace(self.spec, grasp=grasp)
        hand_root = model.body("hand_base").id
        in_hand = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):
            p = b
            while p > 0 and p != hand_root:
                p = model.body_parentid[p]
            in_hand[b] = p == hand_root
        self.is_hand_geom = in_hand[model.geom_bodyid]
        self.object_bodies: list[int] = []
        self.is_object_geom = np.zeros(model.ngeom, dtype=bool)
        if self.spec is not None:
            names = ["object"] + [f"object_b{k + 1}" for k in range(1, self.spec.chain)]
            self.object_bodies = [model.body(n).id for n in names]
            self.is_object_geom = np.isin(model.geom_bodyid, self.object_bodies)
        self.tip_geoms = dict(tip_geoms)
        self._fingers = list(tip_geoms)
        # geom -> finger index of the tip shells (-1 otherwise), and the hand/object tables
        # as Python lists: the per-contact loop of update() indexes them
        self._tip_of_geom = [-1] * model.ngeom
        for i, f in enumerate(self._fingers):
            self._tip_of_geom[tip_geoms[f]] = i
        self._is_hand: list[bool] = self.is_hand_geom.tolist()
        self._is_object: list[bool] = self.is_object_geom.tolist()
        self.rest_z = 0.0
        self.reset()

    def surface_table(self) -> list[Surface | None]:
        """Texture of every geom (None for hand, arm and untextured geoms)."""
        table: list[Surface | None] = [None] * self.m.ngeom
        for g in range(self.m.ngeom):
            name = self.m.geom(g).name
            if name == "table":
                table[g] = SURFACES[TABLE_SURFACE]
            elif self.is_object_geom[g] and self.spec is not None:
                table[g] = SURFACES[self.spec.surface]
        return table

    def reset(self) -> None:
        self.grip_force = 0.0
        self._grip_lp = 0.0
        self.peak_grip_force = 0.0
        self.was_lifted = False
        self.dropped = False
        self.damaged = False
        self._last_contact_t = 0.0
        self._tip_forces = {f: 0.0 for f in self.tip_geoms}
        self._load = 0.0
        self._t = 0.0
        if self.object_bodies:
            self.rest_z = float(self.m.body_pos[self.object_bodies[0]][2])

    @property
    def object_position(self) -> np.ndarray:
        """World position (3,) [m] of the (first) object body; zeros without object."""
        if not self.object_bodies:
            return np.zeros(3)
        return self.d.xpos[self.object_bodies[0]].copy()

    def update(self, t: float) -> None:
        """Scan contacts once (call once per control period)."""
        d = self.d
        dt = t - self._t if t > self._t else 0.0
        self._t = t
        grip = 0.0
        load = 0.0
        tips = dict.fromkeys(self.tip_geoms, 0.0)
        touching = False
        n = d.ncon
        if n:
            # Plain Python over the contact list: with ~10-20 contacts this is about 3x
            # faster than the ~25 small numpy operations of a vectorised scan.
            con = d.contact
            pairs = con.geom[:n].tolist()
            adrs = con.efc_address[:n].tolist()
            dims = con.dim[:n].tolist()
            frames = con.frame[:n]
            efc = d.efc_force
            hand, obj, tip = self._is_hand, self._is_object, self._tip_of_geom
            per_tip = [0.0] * len(self._fingers)
            for j in range(n):
                g1, g2 = pairs[j]
                if hand[g1]:
                    hand_g, other, sign = g1, g2, 1.0
                elif hand[g2]:
                    hand_g, other, sign = g2, g1, -1.0
                else:
                    continue
                on_obj = obj[other]
                touching = touching or on_obj
                a = adrs[j]
                if a < 0:  # contact not in the solver: no force
                    continue
                # elliptic cones: rows normal, tangent1, tangent2 in the contact frame
                dim = dims[j]
                f0 = float(efc[a])
                fn = abs(f0)
                k = tip[hand_g]
                if k >= 0:
                    per_tip[k] += fn
                if on_obj:
                    grip += fn
                    # upward force on the object from the hand (the normal points g1 -> g2)
                    fr = frames[j]
                    fz = f0 * fr[2]
                    if dim > 1:
                        fz += efc[a + 1] * fr[5]
                    if dim > 2:
                        fz += efc[a + 2] * fr[8]
                    load += sign * float(fz)
            if any(per_tip):
                tips = dict(zip(self._fingers, per_tip, strict=True))
        self.grip_force = grip
        self._load = load
        self._tip_forces = tips
        a = 1.0 - math.exp(-dt / DAMAGE_TAU) if dt > 0 else 1.0
        self._grip_lp += a * (grip - self._grip_lp)
        self.peak_grip_force = max(self.peak_grip_force, self._grip_lp)
        if self.spec is not None and self._grip_lp > self.spec.fragility:
            self.damaged = True
        if touching:
            self._last_contact_t = t
        h = self.height()
        if touching and h > LIFT_THRESHOLD:
            self.was_lifted = True
        if self.was_lifted and not touching and t - self._last_contact_t > DROP_NO_CONTACT:
            self.dropped = True

    def height(self) -> float:
        """Height of the object above its rest height [m]."""
        if not self.object_bodies:
            return 0.0
        return float(self.d.xpos[self.object_bodies[0]][2]) - self.rest_z

    def tip_normal_forces(self) -> dict[str, float]:
        return dict(self._tip_forces)

    def hand_load(self) -> float:
        """Upward force the hand exerts on the object(s) [N]."""
        return self._load

    def status(self) -> ObjectStatus:
        name = self.spec.name if self.spec else ""
        lifted = (not self.dropped) and self.height() > LIFT_THRESHOLD and self.grip_force > 0.0
        return ObjectStatus(
            name, self.height(), lifted, self.dropped, self.damaged, self.peak_grip_force
        )
