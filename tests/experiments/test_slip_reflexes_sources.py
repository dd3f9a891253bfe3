"""The S_w decomposition of ``slip_reflexes_sources`` on a synthetic trace of known content,
its recording on one short real trial, and the Fig. 8-10 claims of a variant on known
summaries."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from controllers.slippage import SlippageParams, TipContact, slippage_index
from server.experiments.slip_reflexes_sources import (
    PHASES,
    SENSED,
    SIGNALS,
    VARIANT_KEYS,
    IndexSettings,
    decompose,
    parse_gains,
    record,
    surface_config,
    variant_claims,
    variant_plan,
)

IX = IndexSettings(
    mu_t=0.5, mu_r=0.005, margin=0.2, contact_force=0.2, dq_max=0.2, k_max=30.0, k0=10.0
)
DT = 0.001


def _segment(phase: str, n: int, thumb: TipContact, middle: TipContact, dq: float, k: float):
    p = SlippageParams(mu_t=IX.mu_t, mu_r=IX.mu_r, safety_margin=IX.margin)
    s = {f: slippage_index(c, p) for f, c in (("thumb", thumb), ("middle", middle))}
    row = {
        "phase": float(PHASES.index(phase)),
        "s_w": max(0.0, *s.values()),
        "delta_q": dq,
        "stiffness": k,
        "armed": 1.0,
    }
    for f, c in (("thumb", thumb), ("middle", middle)):
        row.update({f"fn_{f}": c.fn, f"ft_{f}": c.ft, f"tau_{f}": c.tau, f"s_{f}": s[f]})
    return {k: np.full(n, v) for k, v in row.items()}


def _trace() -> dict[str, np.ndarray]:
    """grasp: the thumb alone at 0.9 of its cone, translational (S 0.08 F_n); lift: the middle
    tip worst with torsion, Δq_d at its cap and K at k_max; hold: both inside their cones."""
    segs = [
        _segment("grasp", 100, TipContact(1.0, 0.45), TipContact(0.1, 0.0), 0.05, 15.0),
        _segment("lift", 200, TipContact(2.0, 0.5), TipContact(1.0, 0.3, 0.002), 0.2, 30.0),
        _segment("hold", 100, TipContact(2.0, 0.2), TipContact(1.0, 0.1), 0.0, 10.0),
    ]
    rec = {k: np.concatenate([s[k] for s in segs]) for k in segs[0]}
    rec["t"] = DT * np.arange(rec["phase"].size)
    return rec


def test_the_decomposition_finds_the_term_and_the_tip_of_a_known_trace():
    rec = _trace()
    assert set(rec) == set(SIGNALS)
    out = decompose(rec, IX)
    g, lift, hold, held = out["grasp"], out["lift"], out["hold"], out["held"]
    # grasp: thumb 1.2 * 0.9 - 1 = 0.08 N, translational only; the middle tip out of contact
    assert g["seconds"] == pytest.approx(0.1)
    assert g["thumb"]["lt"] == pytest.approx(0.9) and g["thumb"]["lr"] == 0.0
    assert g["thumb"]["s"] == pytest.approx(0.08) and g["thumb"]["use"] == pytest.approx(0.9)
    assert g["thumb"]["worst_share"] == 1.0 and g["middle"]["contact_share"] == 0.0
    assert g["s_pos_share"] == 1.0 and g["s_w_int"] == pytest.approx(0.008, abs=1e-3)
    assert g["torsion_share"] == 0.0
    assert g["dk_mean"] == pytest.approx(5.0) and g["dk_part"] is None
    # lift: middle 1.2 (0.6 + 0.4) - 1 = 0.2 N > thumb 1.2 * 0.5 - 2 < 0; torsion 0.4 / 1.0
    assert lift["middle"]["worst_share"] == 1.0 and lift["thumb"]["worst_share"] == 0.0
    assert lift["middle"]["lt_w"] == pytest.approx(0.6) and lift["middle"]["lr_w"] == 0.4
    assert lift["middle"]["use"] == pytest.approx(1.0) and lift["thumb"]["use"] == 0.5
    assert lift["s_w_mean"] == pytest.approx(0.2)
    assert lift["middle"]["s_w_int"] == pytest.approx(0.04, abs=1e-3)
    assert lift["torsion_share"] == pytest.approx(0.4)
    assert lift["dq_cap_share"] == 1.0 and lift["k_max_share"] == 1.0
    # hold: no tip at its margin, S_w = 0, no reflex; ΔK held = 20 * 200 / 300 ticks
    assert hold["s_pos_share"] == 0.0 and hold["torsion_share"] is None
    assert hold["middle"]["worst_share"] == 0.0 and hold["middle"]["lt_w"] is None
    assert hold["dq_cap_share"] == 0.0 and hold["dk_mean"] == 0.0
    assert held["dk_mean"] == pytest.approx(20.0 * 2 / 3, abs=1e-3)
    assert lift["dk_part"] == 1.0 and hold["dk_part"] == 0.0
    assert held["s_w_int"] == pytest.approx(lift["s_w_int"] + hold["s_w_int"], abs=1e-3)
    # the baseline reads no K
    assert decompose(rec, IX, "baseline")["lift"]["k_max_share"] == 0.0


def test_the_recording_carries_the_index_the_controller_computed():
    cfg = dataclasses.replace(
        surface_config("tape", "impedance", {}), lift_time=0.5, hold_time=0.1, push_force=0.0
    )
    rec, ix = record(cfg)
    assert ix.mu_t == pytest.approx(0.35) and ix.margin == 0.2 and ix.dq_max == 0.2
    assert set(rec) == set(SIGNALS)
    assert set(np.unique(rec["phase"])) == {PHASES.index(p) for p in ("grasp", "lift", "hold")}
    p = SlippageParams(mu_t=ix.mu_t, mu_r=ix.mu_r, safety_margin=ix.margin)
    touching = 0
    for f in SENSED:
        on = rec[f"fn_{f}"] >= ix.contact_force
        touching += int(on.sum())
        want = [
            slippage_index(TipContact(fn, ft, tau), p)
            for fn, ft, tau in zip(
                rec[f"fn_{f}"][on], rec[f"ft_{f}"][on], rec[f"tau_{f}"][on], strict=True
            )
        ]
        np.testing.assert_allclose(rec[f"s_{f}"][on], want, atol=1e-9)
    assert touching > 0
    worst = np.maximum(np.maximum(rec["s_thumb"], rec["s_middle"]), 0.0)
    np.testing.assert_allclose(rec["s_w"], worst, atol=1e-12)
    out = decompose(rec, ix)
    assert out["held"]["dk_part"] == 1.0
    assert 0.0 < out["held"]["dk_mean"] <= ix.k_max - ix.k0


def test_gains_parse_booleans_and_floats_and_reach_every_variant_trial():
    g = parse_gains("auto_arm=false,safety_margin=0.1,limit_surface=elliptic")
    assert g == {"auto_arm": False, "safety_margin": 0.1, "limit_surface": "elliptic"}
    plan = variant_plan(g)
    assert tuple(plan) == VARIANT_KEYS
    assert all(c.gains["safety_margin"] == 0.1 for c in plan.values())
    assert plan["fig9/impedance"].i_ff == 0.45 and not plan["fig8/pose"].place


def _summary(**kw):
    s = {
        "held_in_air": True,
        "slip_events": 0,
        "rel_disp_max_m": 0.001,
        "slip_events_lift_hold": 0,
        "rel_disp_lift_hold_max_m": 0.001,
        "pad_slip_lift_hold_max_m": {"thumb": 0.001, "middle": 0.001},
        "pad_slip_lift_hold_events": 0,
        "grip_peak_n": 10.0,
        "grip_mean_n": 7.0,
        "delta_k_mean": 3.0,
        "delta_q_mean_rad": 0.08,
        "grip_mean_hold_n": 7.0,
        "safety_margin": 0.3,
    }
    s.update(kw)
    return s


def test_variant_claims_follow_the_experiment_tests():
    trials = {k: _summary() for k in VARIANT_KEYS}
    for k in ("fig8/baseline", "surface/wood/baseline", "ifloor/sandpaper", "fig9/baseline"):
        trials[k] = _summary(held_in_air=False)
    trials["fig8/pose"] = _summary(grip_peak_n=11.0, grip_mean_n=8.0)
    trials["surface/wood/impedance"] = _summary(
        delta_k_mean=2.0, delta_q_mean_rad=0.05, grip_mean_hold_n=6.0
    )
    trials["surface/sandpaper/impedance"] = _summary(
        delta_k_mean=0.5, delta_q_mean_rad=0.01, grip_mean_hold_n=5.0, safety_margin=0.4
    )
    c = variant_claims(trials)
    assert len(c) == 16 and all(c.values())
    worse = copy.deepcopy(trials)
    worse["surface/sandpaper/impedance"]["delta_k_mean"] = 1.5  # above SMALL_DK
    worse["surface/wood/impedance"]["safety_margin"] = 0.5  # above 42 %
    worse["fig8/impedance"]["pad_slip_lift_hold_events"] = 1
    c = variant_claims(worse)
    off = {k for k, v in c.items() if not v}
    assert off == {
        "fig10_reflex_only_for_slippery",
        "fig10_safety_margin_in_human_range",
        "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold",
    }
