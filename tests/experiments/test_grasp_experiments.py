"""Grasp-and-lift experiments on the real session/plant (shortened runs)."""

from __future__ import annotations

import math

import pytest

from controllers.synergy import SynergyParams, SynergyReference
from server.experiments.teleimpedance_grasp import HEAVY, SOFT, emg_for_posture


def _by(summary):
    return {(r["object"], r["mode"]): r for r in summary["posture"]["runs"]}


def test_stiff_compliant_teleimpedance_ordering(jobs) -> None:
    """001 Fig. 8/10a on shortened runs: Stiff presses hardest, Compliant loses the heavy
    object, Teleimpedance holds all with less torque than Stiff on the soft ball."""
    s = jobs.result("teleimpedance-grasp")
    by = _by(s)
    soft = {m: by[(SOFT, m)] for m in ("stiff", "compliant", "teleimpedance")}
    assert soft["stiff"]["tau_peak_true"] > soft["teleimpedance"]["tau_peak_true"]
    assert soft["stiff"]["tau_peak_true"] > soft["compliant"]["tau_peak_true"]
    # by a clear margin (0.87-0.91 on these shortened runs; 0.87 at impratio 10, 0.91 at 100)
    assert soft["teleimpedance"]["tau_peak_true"] < soft["stiff"]["tau_peak_true"] * 0.95
    assert not by[(HEAVY, "compliant")]["held"]
    assert by[(HEAVY, "teleimpedance")]["held"] and by[(SOFT, "teleimpedance")]["held"]
    # teleimpedance on the heavy object: high co-contraction -> K near the top of [5, 50]
    assert by[(HEAVY, "teleimpedance")]["k_mean"] > 30.0 > by[(SOFT, "teleimpedance")]["k_mean"]
    assert s["claims"] == {
        "stiff_highest": True,
        "compliant_fails_heavy": True,
        "teleimpedance_lifts_all": True,
        "teleimpedance_below_stiff_on_soft": True,
    }
    # the observer tracks the ground truth on every run (the grasp torques are 0.3-1.5 Nm)
    for r in s["posture"]["runs"]:
        assert r["tau_hold_est"] == pytest.approx(r["tau_hold_true"], abs=0.08)
        assert not r["damaged"]


@pytest.mark.parametrize(("posture", "cocontraction"), [(4.0, 0.7), (3.2, 1.5), (2.8, 1.5)])
def test_emg_for_posture_inverts_the_synergy_dynamics(posture: float, cocontraction: float):
    """Independent check: stepping 001 eq 3 with the returned activations settles at the
    posture (normalised q_s = posture / 4.5) with FDS + EDC as asked."""
    fds, edc = emg_for_posture(posture, cocontraction)
    assert fds + edc == pytest.approx(cocontraction, abs=1e-3)
    ref = SynergyReference(SynergyParams(), 0.001)
    for _ in range(20000):
        q = ref.step(fds, edc)
    assert q * 4.5 == pytest.approx(posture, abs=0.01)


def test_emg_for_posture_rejects_unreachable_postures() -> None:
    with pytest.raises(ValueError, match=r"posture must be in \[0.0, 4.5\] rad"):
        emg_for_posture(5.0, 1.0)
    with pytest.raises(ValueError, match="outside"):
        emg_for_posture(4.5, 2.0)  # full closure at full co-contraction needs fds > 1


def test_run_is_deterministic_for_a_seed_and_reports_its_fields(jobs) -> None:
    a, b = jobs.result("run_a"), jobs.result("run_b")
    ta, tb = a.pop("timing"), b.pop("timing")
    assert a == b  # bit-identical physics, controller and EMG for one seed
    for t in (ta, tb):
        assert t["sim_s"] == pytest.approx(4.0, abs=0.002) and t["ticks"] == 4000
        assert t["wall_s"] > 0 and t["sim_per_wall"] == pytest.approx(
            t["sim_s"] / t["wall_s"], rel=0.01
        )
    assert a["object"] == "mug" and a["mode"] == "stiff" and a["seed"] == 3
    assert a["emg"]["fds"] == 0.6 and a["emg"]["edc"] == 0.2
    assert [p["name"] for p in a["phases"]] == ["approach", "grasp"]  # 4 s: no lift yet
    for key in ("estimated", "true"):
        st = a["tau_int_nm"][key]
        assert math.isfinite(st["peak"]) and st["peak"] >= st["mean"]
    assert a["tau_int_nm"]["true"]["peak"] > 0.3  # the stiff hand is squeezing the mug
    assert set(a["object_status"]) >= {"lifted", "dropped", "damaged", "height_m"}
    assert a["stiffness"]["min"] == a["stiffness"]["max"] == 40.0  # stiff mode: K fixed
    assert not a["object_status"]["lifted"]


def test_another_seed_changes_the_noise_not_the_outcome(jobs) -> None:
    """Seed 4 vs 3: the sensor noise (and so the observer's estimate) differs, the physics
    outcome of the stiff mug grasp does not."""
    a, c = jobs.result("run_a"), jobs.result("run_c")
    assert c["seed"] == 4 and a["seed"] == 3
    assert c["tau_int_nm"]["estimated"] != a["tau_int_nm"]["estimated"]
    assert c["tau_int_nm"]["true"]["peak"] == pytest.approx(
        a["tau_int_nm"]["true"]["peak"], rel=0.1
    )
    assert c["tau_int_nm"]["true"]["peak"] > 0.3
    assert [p["name"] for p in c["phases"]] == ["approach", "grasp"]
    assert c["stiffness"]["min"] == c["stiffness"]["max"] == 40.0
    assert c["object_status"]["damaged"] == a["object_status"]["damaged"] is False
