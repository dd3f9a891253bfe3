"""000 Figs. 7-10 ``slip-reflexes`` on its ``--quick`` run, and the trial analysis on signals
of known content.

The quick runs come from the shared session fixture (``conftest.py``). Each claim is checked
by name against the exact key set, with the value the plant gives; the claims that do not
reproduce 000 are asserted False with the physical reason checked as well (their README
explains it), so a change of plant that makes them reproduce fails here and gets documented.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from server.experiments import experiment_options
from server.experiments.cli import experiment_main
from server.experiments.slip_reflexes import (
    HUMAN_MARGIN,
    OPTIONS,
    STOPPED_DISP,
    oscillation,
    run,
    trial_plan,
)
from server.experiments.slip_trial import (
    GRASP_KINDS,
    SLIP_SPEED,
    TRACE_DT,
    TrialConfig,
    TrialResult,
    slip_events,
)
from sim.errors import ConfigError
from sim.hands.softhand import HAND, PINCH

SLIP_CLAIMS = {
    "fig8_baseline_loses_tape_block",
    "fig8_all_reflexes_hold_tape_block",
    "fig8_pose_and_impedance_stop_slip",
    "fig8_impedance_lower_peak_force",
    "fig8_impedance_lower_mean_force",
    "fig10_i_ff_just_enough_for_sandpaper",
    "fig10_baseline_loses_tape_and_wood",
    "fig10_impedance_holds_all_surfaces",
    "fig10_reflex_only_for_slippery",
    "fig10_normal_force_tape_wood_sandpaper",
    "fig10_safety_margin_in_human_range",
    "fig9_impedance_holds_tied_blocks",
    "fig9_baseline_loses_tied_blocks",
    "fig9_impedance_raises_k_with_the_load",
    "fig7_current_oscillates_clean_loop",
    "fig7_current_oscillates_with_sensor_noise",
    "fig7_current_oscillates_at_higher_gain",
}


# ---------------------------------------------------------------- analysis on known signals
def _result(grip: np.ndarray, current: np.ndarray) -> TrialResult:
    n = grip.size
    t = np.arange(n) * TRACE_DT
    z = np.zeros(n)
    trace = {k: z for k in ("height", "rel_disp", "rel_speed", "s_w", "stiffness")}
    trace.update(t=t, phase=np.zeros(n), grip=grip, current=current)
    return TrialResult(TrialConfig(), (("lift", 0.0),), trace, (0.35, 0.005), False, 0.15)


def test_oscillation_of_a_sine_on_a_ramp() -> None:
    """A 20 Hz, 1 N sine on a slow ramp: RMS 1/sqrt(2) N (the 0.1 s moving average holds
    5 periods, so it removes the ramp and passes the sine), 20 Hz, p-p ~2 N."""
    t = np.arange(1000) * TRACE_DT
    grip = 10.0 + 2.0 * t + np.sin(2 * np.pi * 20.0 * t)
    o = oscillation(_result(grip, 0.5 + 0.0 * t))
    assert o["grip_rms"] == pytest.approx(1 / math.sqrt(2), rel=0.02)
    assert o["grip_freq_hz"] == pytest.approx(20.0, abs=0.6)
    assert o["grip_p2p"] == pytest.approx(2.0, rel=0.03)
    assert o["current_rms"] == pytest.approx(0.0, abs=1e-12)


def test_slip_events_count_debounced_runs() -> None:
    """Two runs above 2 cm/s of >= 10 ms and one 4 ms blip: two events."""
    v = np.zeros(200)
    v[10:20] = 2 * SLIP_SPEED  # 20 ms
    v[50:52] = 2 * SLIP_SPEED  # 4 ms: debounced
    v[100:160] = 2 * SLIP_SPEED  # 120 ms
    assert slip_events(v) == 2


def test_a_trial_takes_the_side_grasp_or_the_pinch() -> None:
    """The side grasp by default (the SoftHand's GRASPS), the pinch (PINCH_GRASPS for the
    four block objects, the hand's own grasps for the rest) on request; anything else is
    refused with the choices."""
    side, pinch = TrialConfig().grasps, TrialConfig(grasp="pinch").grasps
    assert TrialConfig().grasp == "side"
    for obj in ("block_tape", "block_wood", "block_sandpaper", "tied_blocks"):
        assert side[obj] == HAND.grasps[obj] and side[obj].kind == "side", obj
        assert pinch[obj] == PINCH, obj
    assert pinch["egg"] == side["egg"]
    with pytest.raises(ConfigError, match=r"grasp must be one of \('side', 'pinch'\)"):
        TrialConfig(grasp="power")


def test_the_grasp_option_of_the_experiment(capsys: pytest.CaptureFixture[str]) -> None:
    """``--grasp side|pinch`` (the module's OPTIONS, side first: the default) reaches every
    trial of the plan; a bad value is refused, naming the option and its choices, by the CLI
    (exit 2, before any trial) and by ``run``."""
    assert experiment_options("slip-reflexes") == OPTIONS == {"grasp": GRASP_KINDS}
    for grasp in GRASP_KINDS:
        assert {c.grasp for c in trial_plan(True, grasp).values()} == {grasp}
    assert {c.grasp for c in trial_plan(False).values()} == {"side"}
    with pytest.raises(SystemExit) as exc:
        experiment_main(["slip-reflexes", "--quick", "--grasp", "power"])
    assert exc.value.code == 2
    assert "--grasp: got 'power'; allowed ['side', 'pinch']" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"--grasp: got 'power'; allowed \['side', 'pinch'\]"):
        run(quick=True, grasp="power")


# ---------------------------------------------------------------- slip-reflexes
@pytest.fixture(scope="module")
def slip(jobs):
    s = jobs.result("slip-reflexes")
    assert set(s["claims"]) == SLIP_CLAIMS
    return s


def test_the_sensed_tips_carry_a_sixth_of_the_side_grasp(slip) -> None:
    """The side grasp (the default): palm, proximal phalanges and the other fingers carry
    most of the normal force on the object; the thumb and middle F/T tips ~15 % in the holds
    (the pinch, ``--grasp pinch``: ~56 %; tests/server/test_session_000_grasps.py)."""
    share = slip["tip_share"]
    assert slip["set_up"]["grasp"] == {
        "grasp": "side",
        "kind": "side",
        "dx_m": HAND.grasps["block_tape"].dx,
        "dy_m": HAND.grasps["block_tape"].dy,
        "dz_m": HAND.grasps["block_tape"].dz,
    }
    assert 0.1 < share["median"] < 0.25, share
    assert len(share["trials"]) >= 8 and max(share["trials"].values()) < 0.5, share


def test_fig8_reflexes_hold_what_the_baseline_drops(slip) -> None:
    f8, c = slip["fig8"], slip["claims"]
    assert not f8["baseline"]["held_in_air"]
    for m in ("current", "pose", "impedance"):
        assert f8[m]["held_in_air"], m
    for m in ("pose", "impedance"):
        assert f8[m]["slip_events"] == 0 and f8[m]["rel_disp_max_m"] <= STOPPED_DISP, m
    assert c["fig8_baseline_loses_tape_block"] is True
    assert c["fig8_all_reflexes_hold_tape_block"] is True
    assert c["fig8_pose_and_impedance_stop_slip"] is True


def test_fig8_impedance_holds_with_less_force_than_pose(slip) -> None:
    pose, imp = slip["fig8"]["pose"], slip["fig8"]["impedance"]
    assert imp["grip_peak_n"] < pose["grip_peak_n"]
    assert imp["grip_mean_n"] < pose["grip_mean_n"]
    assert imp["current_cmd_peak_a"] < pose["current_cmd_peak_a"]
    assert slip["claims"]["fig8_impedance_lower_peak_force"] is True
    assert slip["claims"]["fig8_impedance_lower_mean_force"] is True


def test_fig7_oscillation_reported(slip) -> None:
    osc = slip["oscillation"]
    assert set(osc) == {
        "tied/baseline/0",
        "tied/impedance/0",
        "tied/current/0",
        "tied/current/0.2",
        "tied/current_cf/1",
    }
    for o in osc.values():
        assert o["grip_rms"] is not None and o["grip_rms"] > 0.0
        assert 1.0 <= o["grip_freq_hz"] <= 100.0


def test_fig10_impedance_raises_pose_and_k_only_for_slippery_blocks(slip) -> None:
    imp, c = slip["surfaces"]["impedance"], slip["claims"]
    order = ("tape", "wood", "sandpaper")
    assert all(imp[s]["held_in_air"] for s in order)
    dk = [imp[s]["delta_k_mean"] for s in order]
    dq = [imp[s]["delta_q_mean_rad"] for s in order]
    grip = [imp[s]["grip_mean_hold_n"] for s in order]
    assert dk[0] > dk[1] > dk[2] and dk[2] < 1.0
    assert dq[0] > dq[1] > dq[2]
    assert grip[0] > grip[1] > grip[2]
    for k in (
        "fig10_impedance_holds_all_surfaces",
        "fig10_reflex_only_for_slippery",
        "fig10_normal_force_tape_wood_sandpaper",
        "fig10_i_ff_just_enough_for_sandpaper",
    ):
        assert c[k] is True, k
    assert slip["surfaces"]["baseline"]["sandpaper"]["held_in_air"]
    assert not slip["trials"]["ifloor/sandpaper"]["held_in_air"]


def test_fig10_what_does_not_reproduce_and_why(slip) -> None:
    """Not as in 000 (README): the baseline keeps the wood block at the sandpaper's I_FF (the
    threshold is the hand's closing against its own springs, not friction: 0.40 A loses all
    three); the proportional reflex settles with the slippery blocks' sensed tips near their
    slip limit, so only sandpaper's margin is human-like."""
    base, c = slip["surfaces"]["baseline"], slip["claims"]
    assert not base["tape"]["held_in_air"] and base["wood"]["held_in_air"]
    assert c["fig10_baseline_loses_tape_and_wood"] is False
    m = slip["safety_margins"]
    assert HUMAN_MARGIN[0] <= m["sandpaper"] <= HUMAN_MARGIN[1]
    assert m["tape"] < HUMAN_MARGIN[0] and m["wood"] < HUMAN_MARGIN[0]
    assert c["fig10_safety_margin_in_human_range"] is False


def test_fig7_no_oscillation_beyond_the_strings_jerks(slip) -> None:
    """The clean current loop: the Current reflex's grip-force residual stays at the
    baseline's (the strings going taut); in-loop noise of 0.2 A reaches the drive current
    (~0.15 A residual behind the 200 Hz loop) but not the grip force."""
    r, osc, c = slip["oscillation_ratio_vs_baseline"], slip["oscillation"], slip["claims"]
    assert r["0"] is not None and r["0"] < 1.5
    assert c["fig7_current_oscillates_clean_loop"] is False
    assert osc["tied/current/0.2"]["current_rms"] > 5 * osc["tied/current/0"]["current_rms"]
    assert r["0.2"] is None or r["0.2"] < 1.5
    assert c["fig7_current_oscillates_with_sensor_noise"] is False


def test_fig7_the_current_reflex_oscillates_above_the_default_gain(slip) -> None:
    """At c_F = 1 A/N (declared range 0-10 A/N; the default 0.2) the grip force and the
    current oscillate during the lift: the stick-slip limit cycle of the proportional law
    (000 eq 4) at the hand's mechanics' few Hz, not the 200 Hz loop's; the creep's standing
    S_w grows ~2.4 N per A of grip on the side grasp, so the law feeds itself from
    c_F ~0.4 A/N and the grip runs far above the default's (docs/slip_reflex.md)."""
    g, osc, c = slip["oscillation_ratio_vs_gain"], slip["oscillation"], slip["claims"]
    assert g["1"] is not None and g["1"] >= 1.5, g
    cf, clean = osc["tied/current_cf/1"], osc["tied/current/0"]
    assert slip["trials"]["tied/current_cf/1"]["held_in_air"]
    assert cf["current_rms"] > 5 * clean["current_rms"]
    assert 2.0 <= cf["grip_freq_hz"] <= 30.0
    assert cf["grip_mean"] > 2 * clean["grip_mean"]
    assert c["fig7_current_oscillates_at_higher_gain"] is True
    assert slip["oscillating_c_f_a_per_n"] == 1.0


def test_fig9_impedance_follows_the_growing_load(slip) -> None:
    """Impedance keeps the tied blocks and raises K as they leave the table; not as 000, the
    baseline keeps them too at this I_FF (README: no I_FF separates them here)."""
    imp, base, c = (
        slip["trials"]["tied/impedance/0"],
        slip["trials"]["tied/baseline/0"],
        slip["claims"],
    )
    assert imp["held_in_air"] and imp["delta_k_mean"] > 1.0
    assert c["fig9_impedance_holds_tied_blocks"] is True
    assert c["fig9_impedance_raises_k_with_the_load"] is True
    assert base["held_in_air"] and base["grip_mean_n"] < imp["grip_mean_n"]
    assert c["fig9_baseline_loses_tied_blocks"] is False
