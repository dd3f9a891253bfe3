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

from server.experiments.slip_reflexes import HUMAN_MARGIN, STOPPED_DISP, oscillation
from server.experiments.slip_trial import (
    SLIP_SPEED,
    TRACE_DT,
    TrialConfig,
    TrialResult,
    slip_events,
)
from sim.errors import ConfigError
from sim.hands.softhand import PINCH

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


def test_a_trial_takes_the_pinch_or_the_side_grasp() -> None:
    """The pinch by default (PINCH_GRASPS for the four block objects, the hand's own grasps
    for the rest), the side grasp on request; anything else is refused with the choices."""
    pinch, side = TrialConfig().grasps, TrialConfig(grasp="side").grasps
    for obj in ("block_tape", "block_wood", "block_sandpaper", "tied_blocks"):
        assert pinch[obj] == PINCH and side[obj].kind == "side", obj
    assert pinch["egg"] == side["egg"]
    with pytest.raises(ConfigError, match=r"grasp must be one of \('pinch', 'side'\)"):
        TrialConfig(grasp="power")


# ---------------------------------------------------------------- slip-reflexes
@pytest.fixture(scope="module")
def slip(jobs):
    s = jobs.result("slip-reflexes")
    assert set(s["claims"]) == SLIP_CLAIMS
    return s


def test_the_sensed_tips_carry_the_pinch(slip) -> None:
    """The 000 pinch (sim/hands/softhand.py PINCH_GRASPS): the thumb and middle F/T tips carry
    most of the normal force on the object in the holds (the side grasp: ~15 %); nearly half
    in every hold at the default gains (the tied blocks' ~0.5; the c_F = 1 A/N oscillation
    squeezes the block onto more contacts)."""
    share = slip["tip_share"]
    assert slip["set_up"]["grasp"]["kind"] == "top"
    assert share["median"] > 0.5, share
    default = {k: v for k, v in share["trials"].items() if "current_cf" not in k}
    assert len(default) >= 8 and min(default.values()) > 0.45, share


def test_fig8_baseline_drops_pose_and_impedance_hold(slip) -> None:
    """As 000: the baseline loses the tape block, Pose and Impedance keep it. Not as 000
    (README): the Current reflex at the default c_F loses it too, and Pose and Impedance
    stop the slip only after more than 5 mm (the pinch's tips slide before S_w > 0)."""
    f8, c = slip["fig8"], slip["claims"]
    assert not f8["baseline"]["held_in_air"]
    for m in ("pose", "impedance"):
        assert f8[m]["held_in_air"], m
        assert f8[m]["rel_disp_max_m"] < 0.05, m  # slowed to a stop, not sliding out
    assert not f8["current"]["held_in_air"]
    assert f8["pose"]["rel_disp_max_m"] > STOPPED_DISP or f8["pose"]["slip_events"] > 0
    assert c["fig8_baseline_loses_tape_block"] is True
    assert c["fig8_all_reflexes_hold_tape_block"] is False
    assert c["fig8_pose_and_impedance_stop_slip"] is False


def test_fig8_impedance_holds_with_less_mean_force_than_pose(slip) -> None:
    """As 000: a lower mean grip; not as 000: a higher peak (the pinch's slip bursts)."""
    pose, imp = slip["fig8"]["pose"], slip["fig8"]["impedance"]
    assert imp["grip_mean_n"] < pose["grip_mean_n"]
    assert imp["grip_peak_n"] > pose["grip_peak_n"]
    assert slip["claims"]["fig8_impedance_lower_peak_force"] is False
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


def test_fig10_the_pinch_loses_tape_and_wood_at_the_sandpapers_i_ff(slip) -> None:
    """As 000: I_FF just enough for sandpaper (it is lost 0.05 A lower) loses tape and wood;
    Impedance keeps all three."""
    base, imp, c = slip["surfaces"]["baseline"], slip["surfaces"]["impedance"], slip["claims"]
    assert base["sandpaper"]["held_in_air"]
    assert not slip["trials"]["ifloor/sandpaper"]["held_in_air"]
    assert not base["tape"]["held_in_air"] and not base["wood"]["held_in_air"]
    assert all(imp[s]["held_in_air"] for s in ("tape", "wood", "sandpaper"))
    for k in (
        "fig10_i_ff_just_enough_for_sandpaper",
        "fig10_baseline_loses_tape_and_wood",
        "fig10_impedance_holds_all_surfaces",
    ):
        assert c[k] is True, k


def test_fig10_what_does_not_reproduce_and_why(slip) -> None:
    """Not as 000 (README): on the pinch the sandpaper block slides during the lift too, so
    Impedance acts on every surface (sandpaper's mean dK above 1 Nm/rad) and the hold's grip
    is not ordered by friction; the reflex settles with a margin on every surface (the side
    grasp left tape and wood near 0), but above the human 16-42 %."""
    imp, c = slip["surfaces"]["impedance"], slip["claims"]
    assert imp["sandpaper"]["delta_k_mean"] > 1.0
    assert c["fig10_reflex_only_for_slippery"] is False
    assert c["fig10_normal_force_tape_wood_sandpaper"] is False
    m = slip["safety_margins"]
    assert all(v is not None and v > HUMAN_MARGIN[0] for v in m.values()), m
    assert any(v > HUMAN_MARGIN[1] for v in m.values()), m
    assert c["fig10_safety_margin_in_human_range"] is False


def test_fig7_the_current_reflex_oscillates_above_the_default_gain(slip) -> None:
    """The clean loop at the default c_F (0.2 A/N): the grip-force residual stays at the
    baseline's (the strings going taut), and in-loop noise of 0.2 A reaches the drive current
    but not the grip force. At c_F = 1 A/N (declared range 0-10 A/N) the grip force and the
    current oscillate: the stick-slip limit cycle of the proportional law (000 eq 4)."""
    r, osc, c = slip["oscillation_ratio_vs_baseline"], slip["oscillation"], slip["claims"]
    assert r["0"] is not None and r["0"] < 1.5
    assert c["fig7_current_oscillates_clean_loop"] is False
    assert osc["tied/current/0.2"]["current_rms"] > 3 * osc["tied/current/0"]["current_rms"]
    assert r["0.2"] is None or r["0.2"] < 1.5
    assert c["fig7_current_oscillates_with_sensor_noise"] is False
    g = slip["oscillation_ratio_vs_gain"]
    assert g["1"] is not None and g["1"] >= 1.5, g
    cf = osc["tied/current_cf/1"]
    assert cf["current_rms"] > 5 * osc["tied/current/0"]["current_rms"]
    assert 2.0 <= cf["grip_freq_hz"] <= 30.0  # the hand's mechanics, not the 200 Hz loop
    assert c["fig7_current_oscillates_at_higher_gain"] is True
    assert slip["oscillating_c_f_a_per_n"] == 1.0


def test_fig9_impedance_follows_the_growing_load(slip) -> None:
    """Impedance keeps the tied blocks and raises K as they leave the table; not as 000, the
    baseline keeps them too at this I_FF (README)."""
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
