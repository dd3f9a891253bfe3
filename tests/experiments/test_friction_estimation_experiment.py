"""000 §III-B1 ``friction-estimation`` on its ``--quick`` run (the shared session fixture of
``conftest.py``): every surface's estimate within the bounds derived from the estimator's
documented accuracy, by claim name against the exact key set."""

from __future__ import annotations

from pathlib import Path

FRICTION_CLAIMS = {
    "mu_t_within_tolerance",
    "mu_r_within_range",
    "mu_t_ordered_tape_wood_sandpaper",
    "engine_mu_r_within_range",
}


def test_friction_estimation_within_the_documented_accuracy(jobs) -> None:
    s = jobs.result("friction-estimation")
    assert set(s["claims"]) == FRICTION_CLAIMS
    rows = {r["surface"]: r for r in s["surfaces"]}
    assert set(rows) == {"tape", "wood", "sandpaper"}
    for r in rows.values():
        assert abs(r["mu_t"] - r["true_mu_t"]) <= s["mu_t_tolerance"]
        lo, hi = s["mu_r_rel_range"]
        assert r["rotational"] and lo <= r["rel_error_mu_r"] <= hi
        assert r["drag_mu_r_m"] < 1e-4  # a drag alone does not twist the contact
    # the engine's protocol ``friction`` (quick: bar_smooth): drag and twist
    assert [e["object"] for e in s["engine"]] == ["bar_smooth"]
    for e in s["engine"]:
        assert e["reason"] is None and e["rotational"] is True
        assert abs(e["mu_t"] - e["mu_true"]) <= s["engine_mu_t_tolerance"]
        lo, hi = s["mu_r_rel_range"]
        assert lo <= e["mu_r"] / e["mu_r_true"] - 1.0 <= hi, e
    assert s["claims"] == dict.fromkeys(FRICTION_CLAIMS, True)
    assert {Path(p).name for p in s["outputs"]} == {"friction_estimation.png", "README.md"}
