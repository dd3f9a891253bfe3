"""002 §IV on the plant (``teleimpedance experiment ih2-slip --quick``): the summary's exact
keys, per-object outcomes consistent with their trials, the claims, and the outputs."""

from __future__ import annotations

from pathlib import Path

import pytest

from server.experiments.ih2_slip import (
    LATENCY_BOUND_MS,
    OBJECTS,
    PUSH_N,
    TRACK_BOUND_N,
    VARIANTS,
)

SUMMARY_KEYS = {
    "experiment", "quick", "seed", "trials_per_object", "push_n", "push_s", "object_friction",
    "bound_mm",
    "objects", "compensated_pct", "paper_compensated_pct", "tracking_error_n_max", "paired",
    "claims", "outputs",
}  # fmt: skip
ROW_KEYS = {
    "object", "variant", "grasp_held", "alpha_before_push", "steady_force_n",
    "tracking_error_n", "trials",
    "compensated", "compensated_pct", "slip_detected", "latency_ms_median", "peak_force_n_max",
    "final_disp_mm_median", "dropped", "details",
}  # fmt: skip
TRIAL_KEYS = {
    "push_n", "push_dir_deg", "slip_detected", "alpha_samples", "latency_ms", "final_disp_mm", "max_disp_mm",
    "late_motion_mm", "held", "compensated", "peak_force_n",
}  # fmt: skip
CLAIMS = {
    "slip_term_compensates_most", "slip_term_better_than_without", "forces_track_references",
    "slip_term_reduces_displacement", "slips_detected_fast", "slips_detected",
}  # fmt: skip


@pytest.fixture(scope="module")
def summary(jobs) -> dict:
    """The quick run from the shared pool of quick experiments (conftest.py)."""
    return jobs.result("ih2-slip")


def test_summary_keys_and_outputs(summary: dict) -> None:
    assert set(summary) == SUMMARY_KEYS and summary["quick"] is True
    assert set(summary["claims"]) == CLAIMS
    assert set(summary["objects"]) == set(OBJECTS)
    for o in OBJECTS:
        assert set(summary["objects"][o]) == set(VARIANTS)
        for row in summary["objects"][o].values():
            assert set(row) == ROW_KEYS
            for t in row["details"]:
                assert set(t) == TRIAL_KEYS
    assert {Path(p).name for p in summary["outputs"]} == {
        "ih2-slip.png",
        "ih2-slip-lost.png",
        "ih2-slip-paired.png",
        "README.md",
    }
    assert all(Path(p).is_file() for p in summary["outputs"])


def test_trial_outcomes_are_consistent(summary: dict) -> None:
    for o in OBJECTS:
        for row in summary["objects"][o].values():
            ts = row["details"]
            assert row["trials"] == len(ts)
            assert row["compensated"] == sum(t["compensated"] for t in ts)
            assert row["dropped"] == sum(not t["held"] for t in ts)
            for t in ts:
                assert PUSH_N[0] <= t["push_n"] <= PUSH_N[1]
                assert t["compensated"] <= t["held"]
                assert (t["latency_ms"] is None) == (not t["slip_detected"])
                assert t["peak_force_n"] <= 20.0  # the FSR's full scale


def test_what_reproduces_on_the_quick_run(summary: dict) -> None:
    """Holds on the shortened run (and on the full one, docs/experiments/ih2-slip): the 60 mm
    ball, the 35 mm ball (with the moved thumb, docs/ih2.md) and the glass are pinched and
    held before the pushes; the steady FSR forces are the Table II references within
    TRACK_BOUND_N (the FSR's 0.2 N resolution); both variants push from the same grasp (the
    grasp runs with K_p3 = 0 and the variant's K_p3 starts at the push: the same steady
    forces and the same alpha count before the pushes); with the sliding-sensitive FSR pads
    a slip is detected on each object, with a median latency under LATENCY_BOUND_MS; most
    pushes are compensated with the slip term. Not asserted here: on the same pushes, held
    and detected, the slip term leaving the object nearer to where it was on the pads holds
    on the full run (30 of 41 pairs) but not on these 4 (2 of 4: the 35 mm ball's squeeze
    moves it 0.55 mm further)."""
    claims = summary["claims"]
    for c in ("slips_detected", "slips_detected_fast", "forces_track_references"):
        assert claims[c] is True, c
    assert claims["slip_term_compensates_most"] is True
    objs = summary["objects"]
    for o in OBJECTS:
        for v in VARIANTS:
            assert objs[o][v]["grasp_held"] is True, (o, v)
            err = objs[o][v]["tracking_error_n"]
            assert max(err.values()) <= TRACK_BOUND_N + 1e-9, (o, v, err)
        with_term, without = (objs[o][v] for v in ("slip_term", "no_slip_term"))
        assert with_term["steady_force_n"] == without["steady_force_n"], o
        assert with_term["alpha_before_push"] == without["alpha_before_push"], o
        row = objs[o]["slip_term"]
        assert row["slip_detected"] > 0, o
        assert row["latency_ms_median"] < LATENCY_BOUND_MS, (o, row["latency_ms_median"])
        pair = summary["paired"][o]
        assert pair["smaller_with_slip_term"] <= pair["detected_held"] <= row["trials"]
    assert sum(r["detected_held"] for r in summary["paired"].values()) > 0


def test_the_slip_term_compensates_more_pushes_than_without(summary: dict) -> None:
    """002: the slip loop compensates 94 % of the slips; here the same pushes from the same
    grasp without it (K_p3 = 0) are the baseline: more compensated with it over the objects
    pinched, and no push compensated without it is lost with it (quick run: the 60 mm ball's
    trial 1, 0.85 N, is caught only with it; full run 28/30 vs 23/30 balls, 30/30 vs 15/30
    glasses: docs/ih2.md, *Why the slip term changed no outcome, and the friction*)."""
    assert summary["claims"]["slip_term_better_than_without"] is True
    pct = summary["compensated_pct"]
    assert pct["slip_term"] > pct["no_slip_term"]
    for o in OBJECTS:
        w, wo = (summary["objects"][o][v]["details"] for v in ("slip_term", "no_slip_term"))
        assert len(w) == len(wo)
        assert all(a["compensated"] for a, b in zip(w, wo, strict=True) if b["compensated"]), o


def test_ih2_slip_runs_on_its_own_hand_by_default_and_rejects_another(capsys) -> None:
    from launcher.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["experiment", "ih2-slip", "--hand", "softhand"])
    assert exc.value.code == 2
    assert "supports ['ih2'], got 'softhand'" in capsys.readouterr().err


def test_the_thumb_opposes_the_index_at_35_mm_only_from_its_moved_base() -> None:
    """docs/ih2.md, *35 mm ball*: with the hand's thumb base (the SoftHand's moved 3 cm
    towards the fingers and 1 cm into the palm) the pads face each other (within 30 deg) at
    the 35 mm ball's gap; from the SoftHand's base only at gaps >= 60 mm."""
    from server.experiments.ih2_slip_probe import OPPOSE_DEG, opposed_gaps

    now = opposed_gaps()
    assert 35 in now and now[35][0] <= OPPOSE_DEG
    softhand = opposed_gaps(-0.03, 0.01)
    assert min(softhand) >= 60


def test_the_set_up_friction_gives_the_table_ii_grips_the_humans_safety_margin() -> None:
    """docs/ih2.md, *Why the slip term changed no outcome, and the friction*: at the set-up's
    object-pad friction the settled Table II pinch (no slip term) of the 60 mm ball and of
    the glass holds a downward load of 16-42 % of the object's weight on top of it before the
    object moves 1 mm on the pads (000: the humans' safety margin, from whom 002 took the
    forces); at mu 1.0 it held more than the weight again (124 %, 113 %)."""
    from server.experiments.ih2_slip_probe import margin

    for obj in ("ball_60", "glass"):
        m = margin(obj, {})
        assert m["margin"] is not None and 0.16 <= m["margin"] <= 0.42, (obj, m)


def test_the_rigs_friction_reaches_the_skin_pairs() -> None:
    """The IH2's glove (``HandSpec.skin_friction`` 1.0) makes its hand-object contacts explicit
    pairs compiled at max(1.0, surface): the rig's object-pad friction (``OBJECT_FRICTION``)
    must be on those pairs, not only on the object's geoms, or the pinch runs at 1.0."""
    from server.experiments.ih2_slip import OBJECT_FRICTION, _Rig

    rig = _Rig("ball_60", VARIANTS["slip_term"], 0)
    m = rig.plant.model
    geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == rig.body}
    pairs = [k for k in range(m.npair) if {m.pair_geom1[k], m.pair_geom2[k]} & geoms]
    assert pairs  # the IH2 has a skin: its contacts with the ball are pairs
    assert all(m.pair_friction[k][0] == pytest.approx(OBJECT_FRICTION) for k in pairs)
    assert all(m.geom_friction[g][0] == pytest.approx(OBJECT_FRICTION) for g in geoms)
