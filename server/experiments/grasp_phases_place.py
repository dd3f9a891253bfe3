"""The placing event of one 004 §IV trial, measured: each fingertip accelerometer's
400-800 Hz energy against theta_re around the object's touch-down
(``python -m server.experiments.grasp_phases_place OBJECT [OBJECT ...]``).

004 §III-C unloads once "at least three of the accelerometers embedded in each finger tip
sense vibrations in the range of 400 to 800 Hz of the fast Fourier transform of the
accelerator signals in a window with the last 32 measurements and a total energy over
theta_re". :class:`PlaceLoop` records, every 1 ms control tick from the move back above the
grasp position to the end of the trial, the controller's band energy of every fingertip
(``controllers.grasp_phases.band_energy`` on the same window the controller sees, (5,)
[LSB^2]), the object's normal force on the table [N], the hand's on the table [N], the
object's height [m], the phase and the arm segment. :func:`place_report` gives per finger the
largest energy while the hand is still carrying (the noise floor) and from the object's first
table contact on for :data:`TOUCH_WINDOW` (the touch-down), how many fingertips exceeded
theta_re at once at most, and whether the controller unloaded. docs/kit_hand.md, "The placing
event".
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.grasp_phases import GraspPhasesController, band_energy
from controllers.kit_tactile import FINGERS
from server.experiments import grasp_phases as gp_exp
from server.experiments.grasp_phases import Trial, run_trial

#: Segments recorded: the move back above the grasp position and everything after it.
RECORDED = ("back", "place", "open", "retreat")
#: How long after the object's first table contact the touch-down is taken to last [s].
TOUCH_WINDOW = 0.3
#: A table contact force above this counts as contact [N].
CONTACT_FORCE = 1e-3


class PlaceLoop(gp_exp._Loop):
    """The experiment's loop, recording every control tick of :data:`RECORDED`: time [s],
    band energy per fingertip (5,) [LSB^2], the object's and the hand's normal force on the
    table [N], the object's height [m], the phase and the arm segment."""

    def __init__(
        self,
        obj: str,
        controller: str,
        seed: int,
        trace: bool,
        params: dict[str, float] | None = None,
    ) -> None:
        super().__init__(obj, controller, seed, trace, params)
        m = self.plant.model
        mon = self.plant.monitor
        self._table = m.geom("table").id
        self._obj = mon.is_object_geom.tolist()
        self._hand = mon.is_hand_geom.tolist()
        self.rec: dict[str, list[Any]] = {
            k: [] for k in ("t", "energy", "table", "hand_table", "height", "phase", "seg")
        }

    def tick(self) -> None:
        t = self.plant.time
        super().tick()
        if self.seg not in RECORDED:
            return
        d = self.plant.data
        table = hand_table = 0.0
        efc = d.efc_force
        for j in range(d.ncon):
            c = d.contact[j]
            a = int(c.efc_address)
            if a < 0:
                continue
            g1, g2 = int(c.geom1), int(c.geom2)
            if self._table not in (g1, g2):
                continue
            other = g2 if g1 == self._table else g1
            if self._obj[other]:
                table += abs(float(efc[a]))
            elif self._hand[other]:
                hand_table += abs(float(efc[a]))
        r = self.rec
        r["t"].append(t)
        r["energy"].append(band_energy(self.tac.accel_window).tolist())
        r["table"].append(table)
        r["hand_table"].append(hand_table)
        r["height"].append(float(self.plant.monitor.height()))
        r["phase"].append(self.ctrl.phase)
        r["seg"].append(self.seg)


@dataclass(frozen=True)
class PlaceRun:
    """A trial, its record (:class:`PlaceLoop`) and the controller's theta_re [LSB^2]."""

    trial: Trial
    rec: dict[str, list[Any]]
    theta_re: float


def run_place(obj: str, seed: int = 0) -> PlaceRun:
    """One 004 §IV trial of the grasp-phases controller on `obj`, recorded by
    :class:`PlaceLoop`."""
    loops: list[PlaceLoop] = []

    def make(
        obj: str, controller: str, seed: int, trace: bool, params: dict[str, float] | None = None
    ) -> PlaceLoop:
        loops.append(PlaceLoop(obj, controller, seed, trace, params))
        return loops[-1]

    plain = gp_exp._Loop
    gp_exp._Loop = make  # type: ignore[assignment,misc]
    try:
        trial = run_trial(obj, "grasp_phases", seed=seed)
    finally:
        gp_exp._Loop = plain  # type: ignore[misc]
    ctrl = loops[0].ctrl
    assert isinstance(ctrl, GraspPhasesController)
    return PlaceRun(trial, loops[0].rec, float(ctrl.params.theta_re))


def place_report(run: PlaceRun) -> dict[str, Any]:
    """Per fingertip the largest band energy [LSB^2] while carrying (segment ``back``) and
    in the touch-down (:data:`TOUCH_WINDOW` from the object's first table contact in the
    ``place`` segment), the most fingertips above theta_re at one tick of the touch-down, the
    object's largest table force in it [N], whether the hand touched the table, and whether
    the controller unloaded, when, on which energies, with the object how high [m] and how
    hard on the table [N]."""
    r = run.rec
    t = np.array(r["t"])
    e = np.array(r["energy"]).reshape(-1, len(FINGERS))
    seg = np.array(r["seg"])
    table = np.array(r["table"])
    out: dict[str, Any] = {"object": run.trial.object, "theta_re": run.theta_re}
    back = seg == "back"
    out["carry_max"] = dict(zip(FINGERS, e[back].max(axis=0).round(0).tolist(), strict=True))
    placing = seg == "place"
    touch = np.flatnonzero(placing & (table > CONTACT_FORCE))
    unload = np.flatnonzero(np.array(r["phase"]) == "unload")
    out["unload_t"] = round(float(t[unload[0]]), 3) if unload.size else None
    if unload.size:  # what the controller saw when it unloaded, and where the object was
        k = int(unload[0])
        out["unload_energy"] = dict(zip(FINGERS, e[k].round(0).tolist(), strict=True))
        out["unload_height"] = round(float(r["height"][k]), 4)
        out["unload_table_n"] = round(float(table[k]), 2)
    out["missed_place"] = run.trial.missed_place
    if touch.size == 0:
        out["touch_t"] = None
        return out
    t0 = float(t[touch[0]])
    win = placing & (t >= t0) & (t < t0 + TOUCH_WINDOW)
    out["touch_t"] = round(t0, 3)
    out["touch_max"] = dict(zip(FINGERS, e[win].max(axis=0).round(0).tolist(), strict=True))
    out["touch_above"] = int((e[win] > run.theta_re).sum(axis=1).max())
    out["touch_table_max_n"] = round(float(table[win].max()), 2)
    out["hand_on_table_n"] = round(float(np.array(r["hand_table"])[win].max()), 2)
    out["height_at_touch"] = round(float(np.array(r["height"])[touch[0]]), 4)
    return out


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    for obj in argv:
        rep = place_report(run_place(obj))
        for k, v in rep.items():
            print(f"{k}: {v}")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
