"""The placing-event instrument (``server.experiments.grasp_phases_place``) on one real 004 §IV
trial: its per-fingertip band energies are the ones the controller decided on (the tick it
unloaded has >= 3 fingertips above theta_re, 004 §III-C), the touch-down is found in the
lowering, and the report names every fingertip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.grasp_phases_params import GraspPhasesParams
from controllers.kit_tactile import FINGERS
from server.experiments.grasp_phases_place import (
    CONTACT_FORCE,
    TOUCH_WINDOW,
    place_report,
    run_place,
)


@pytest.fixture(scope="module")
def sponge() -> tuple:
    run = run_place("sponge")
    return run, place_report(run)


def test_the_recorded_energies_are_the_controllers_decision(sponge) -> None:
    run, rep = sponge
    assert rep["theta_re"] == GraspPhasesParams().theta_re
    phases = run.rec["phase"]
    e = np.array(run.rec["energy"])
    assert e.shape == (len(phases), len(FINGERS)) and np.all(e >= 0.0)
    above = (e > rep["theta_re"]).sum(axis=1)
    # in load phase after "about to place" the controller unloads on the first tick with >= 3
    # fingertips above theta_re: no earlier tick of the lowering has 3, the unload tick has
    placing = [i for i, s in enumerate(run.rec["seg"]) if s == "place"]
    assert rep["unload_t"] is not None, "the sponge is unloaded on the controller's detection"
    k = phases.index("unload")
    assert above[k] >= 3
    assert sum(v > rep["theta_re"] for v in rep["unload_energy"].values()) >= 3
    first = placing[0]
    assert np.all(above[first:k] < 3)


def test_the_touch_down_is_measured_in_the_lowering(sponge) -> None:
    run, rep = sponge
    assert set(rep["carry_max"]) == set(FINGERS) == set(rep["touch_max"])
    t = np.array(run.rec["t"])
    table = np.array(run.rec["table"])
    seg = np.array(run.rec["seg"])
    t0 = rep["touch_t"]
    assert t0 is not None and math.isfinite(t0)
    # no table contact in the lowering before the touch-down, contact at it
    before = (seg == "place") & (t < t0 - 1e-9)
    assert np.all(table[before] <= CONTACT_FORCE)
    assert rep["touch_table_max_n"] > CONTACT_FORCE
    assert 0 <= rep["touch_above"] <= len(FINGERS)
    assert TOUCH_WINDOW > 0.0
