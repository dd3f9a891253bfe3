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

from controllers.rotations import rotation_from_axis_angle
from controllers.slip_reflex_params import gain_set
from server.experiments import experiment_options
from server.experiments.cli import experiment_main
from server.experiments.slip_reflexes import (
    HUMAN_MARGIN,
    I_FF_FIG9,
    I_FF_TIED,
    OPTIONS,
    PUSH,
    STOPPED_DISP,
    oscillation,
    run,
    trial_plan,
)
from server.experiments.slip_reflexes_bursts import (
    Pose,
    bursts,
    lift_off,
    pad_slip,
    split_motion,
)
from server.experiments.slip_reflexes_probe import (
    PHASES,
    SIGNALS,
    TOUCH_FN,
    grasp_timeline,
    lift_timeline,
)
from server.experiments.slip_trial import (
    GRASP_KINDS,
    SLIP_SPEED,
    TRACE_DT,
    TrialConfig,
    TrialResult,
    slip_events,
    slip_intervals,
)
from sim.errors import ConfigError
from sim.hands.softhand import HAND, PINCH

SLIP_CLAIMS = {
    "fig8_baseline_loses_tape_block",
    "fig8_all_reflexes_hold_tape_block",
    "fig8_pose_and_impedance_stop_slip",
    "fig8_pose_and_impedance_stop_slip_in_lift_and_hold",
    "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold",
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
    assert slip_intervals(v) == [(10, 19), (100, 159)]
    v[190:] = 2 * SLIP_SPEED  # a run still going at the trace's end counts
    assert slip_intervals(v)[-1] == (190, 199)


def _rot(axis: tuple[float, float, float], deg: float) -> np.ndarray:
    return rotation_from_axis_angle(np.radians(deg) * np.array(axis, dtype=float))


def test_a_swing_about_the_pinch_is_not_a_slide() -> None:
    """A block whose centre hangs 30 mm below the pinch point: turned 10 deg about the pinch
    axis (x) through that point, its centre moves 2 * 30 mm * sin(5 deg) = 5.23 mm, all of it
    swing (the material point at the pinch stays); shifted by 3 mm as well, the shift is the
    slide and the swing is unchanged; a turn about another axis is not counted as about the
    pinch axis."""
    pivot, axis = np.array([0.07, 0.01, 0.05]), np.array([1.0, 0.0, 0.0])
    c0, r0 = pivot + np.array([0.0, 0.0, -0.03]), _rot((0, 0, 1), 20.0)
    r = _rot((1, 0, 0), 10.0)
    c1 = pivot + r @ (c0 - pivot)
    s = split_motion(c0, r0, c1, r @ r0, pivot, axis)
    swing = 2 * 0.03 * math.sin(math.radians(5.0))
    assert np.linalg.norm(s.total) == pytest.approx(swing, rel=1e-9)
    assert np.linalg.norm(s.slide) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(s.swing, s.total)
    assert math.degrees(s.angle_axis) == pytest.approx(10.0) and s.angle_other < 1e-9
    shift = np.array([0.0, 0.003, 0.0])
    s2 = split_motion(c0, r0, c1 + shift, r @ r0, pivot, -2 * axis)
    assert np.allclose(s2.slide, shift) and np.allclose(s2.swing, s.swing)
    assert math.degrees(s2.angle_axis) == pytest.approx(-10.0)  # the axis' own sense
    s3 = split_motion(c0, r0, c0, _rot((0, 1, 0), 4.0) @ r0, pivot, axis)
    assert abs(s3.angle_axis) < 1e-9 and math.degrees(s3.angle_other) == pytest.approx(4.0)


def test_the_pad_slip_of_an_object_the_tip_carries_is_zero() -> None:
    """Object and tip moved by one rigid motion (the soft finger yielding with the block):
    no pad slide, no spin; the object turned 5 deg about the contact normal through the
    contact point with the tip still: spin 5 deg, no slide there; shifted 2 mm along the pad:
    a 2 mm slide."""
    one = lambda p, r: Pose(np.array([p], dtype=float), np.array([r]))  # noqa: E731
    obj0, tip0 = one([0.0, 0.0, 0.0], np.eye(3)), one([0.03, 0.0, 0.01], _rot((0, 1, 0), 30.0))
    point, normal = np.array([0.025, 0.0, 0.01]), np.array([1.0, 0.0, 0.0])
    g = _rot((1, 1, 0), 12.0)
    t = np.array([0.01, -0.02, 0.05])

    def move(p: Pose) -> Pose:
        return one(g @ p.pos[0] + t, g @ p.rot[0])

    assert pad_slip(obj0, tip0, move(obj0), move(tip0), point, normal) == pytest.approx(
        (0.0, 0.0), abs=1e-12
    )
    r = _rot((1, 0, 0), 5.0)
    spun = one(point + r @ (obj0.pos[0] - point), r @ obj0.rot[0])
    d, spin = pad_slip(obj0, tip0, spun, tip0, point, normal)
    assert d == pytest.approx(0.0, abs=1e-12) and math.degrees(spin) == pytest.approx(5.0)
    slid = one(obj0.pos[0] + [0.0, 0.002, 0.0], obj0.rot[0])
    assert pad_slip(obj0, tip0, slid, tip0, point, normal) == pytest.approx((0.002, 0.0))


def test_the_probe_timeline_of_a_known_lift() -> None:
    """1 ms probe traces with a known lift-off: the object moves 10 mm in the palm at 5 cm/s
    in the lift's first 0.2 s, then stands; the command reaches the 2.165 A limit 50 ms into
    the lift; q_d runs 0.3 rad ahead of q. The timeline finds the slip's end (0.2 s), the
    limit (0.05 s), and reads S_w, the error q_d - q and the palm displacement there; a trace
    whose object never moves has no slip end."""
    dt, n = 0.001, 1000
    t = np.arange(n) * dt
    tr = {k: np.zeros(n) for k in SIGNALS}
    lift = t >= 0.1
    tl = t - 0.1
    tr["t"] = t
    tr["phase"] = np.where(lift, PHASES.index("lift"), PHASES.index("grasp")).astype(float)
    tr["rel_disp"] = np.where(lift, np.clip(tl, 0.0, 0.2) * 0.05, 0.0)
    tr["current_cmd"] = np.where(lift & (tl >= 0.05), 2.165, 0.45)
    tr["s_w"] = np.where(lift, 1.5, 0.0)
    tr["motor_q"] = np.full(n, 2.5)
    tr["motor_ref"] = tr["motor_q"] + 0.3
    tl_ = lift_timeline(tr)
    assert 0.2 <= tl_["slip_stop_s"] <= 0.21  # the speed is taken over 10 ms
    assert tl_["limit_s"] == pytest.approx(0.05, abs=0.002)
    assert tl_["s_w_pos_after_stop"] == 1.0
    stop = tl_["at_stop"]
    assert stop["q_err"] == pytest.approx(0.3) and stop["s_w"] == 1.5
    assert stop["rel_disp_mm"] == pytest.approx(10.0, abs=0.1)
    assert tl_["end"]["rel_disp_mm"] == pytest.approx(10.0, abs=1e-6)
    still = dict(tr, rel_disp=np.zeros(n))
    assert lift_timeline(still)["slip_stop_s"] is None


def test_the_probe_grasp_timeline_of_a_known_grasp() -> None:
    """1 ms probe traces of a known grasp on the table (1 s): the index tip touches at 0.2 s,
    the thumb at 0.5 s; meanwhile the fingers push the object 10 mm along -x in the palm and
    tilt it by 5 deg. The timeline finds both touches, the displacement over the grasp and
    the forces at the lift's start; a thumb that never passes TOUCH_FN has no touch."""
    dt, n = 0.001, 1500
    t = np.arange(n) * dt
    tr = {k: np.zeros(n) for k in SIGNALS}
    tg = t - 0.2
    tr["t"] = t
    tr["phase"] = np.select(
        [t < 0.2, t < 1.2],
        [PHASES.index("approach"), PHASES.index("grasp")],
        PHASES.index("lift"),
    ).astype(float)
    tr["fn_index"] = np.where(tg >= 0.2, 0.8, 0.0)
    tr["fn_thumb"] = np.where(tg >= 0.5, 1.5, 0.0)
    tr["grip"] = tr["fn_index"] + tr["fn_thumb"]
    tr["rel_x"] = 0.1 - 0.01 * np.clip((tg - 0.2) / 0.3, 0.0, 1.0)
    tr["rel_z"] = np.full(n, 0.08)
    tr["tilt"] = np.radians(5.0) * np.clip((tg - 0.2) / 0.3, 0.0, 1.0)
    g = grasp_timeline(tr)
    assert g["index_touch_s"] == pytest.approx(0.2, abs=0.002)
    assert g["thumb_touch_s"] == pytest.approx(0.5, abs=0.002)
    assert g["disp_mm"] == [pytest.approx(-10.0, abs=0.05), 0.0, 0.0]
    assert g["disp_norm_mm"] == pytest.approx(10.0, abs=0.05)
    assert (g["fn_thumb"], g["fn_index"], g["grip"]) == (1.5, 0.8, 2.3)
    assert g["tilt_deg"] == pytest.approx(5.0, abs=0.05)
    weak = dict(tr, fn_thumb=np.full(n, 0.5 * TOUCH_FN))
    assert grasp_timeline(weak)["thumb_touch_s"] is None


def test_a_trial_takes_the_pinch_or_the_side_grasp() -> None:
    """The pinch by default (PINCH_GRASPS for the four block objects, the hand's own grasps
    for the rest), the side grasp (the SoftHand's GRASPS, the console's) on request; anything
    else is refused with the choices."""
    side, pinch = TrialConfig(grasp="side").grasps, TrialConfig().grasps
    assert TrialConfig().grasp == "pinch"
    for obj in ("block_tape", "block_wood", "block_sandpaper", "tied_blocks"):
        assert side[obj] == HAND.grasps[obj] and side[obj].kind == "side", obj
        assert pinch[obj] == PINCH, obj
    assert pinch["egg"] == side["egg"]
    with pytest.raises(ConfigError, match=r"grasp must be one of \('pinch', 'side'\)"):
        TrialConfig(grasp="power")


def test_the_grasp_option_of_the_experiment(capsys: pytest.CaptureFixture[str]) -> None:
    """``--grasp pinch|side`` (the module's OPTIONS, pinch first: the default) reaches every
    trial of the plan; a bad value is refused, naming the option and its choices, by the CLI
    (exit 2, before any trial) and by ``run``."""
    assert experiment_options("slip-reflexes") == OPTIONS == {"grasp": GRASP_KINDS}
    for grasp in GRASP_KINDS:
        assert {c.grasp for c in trial_plan(True, grasp).values()} == {grasp}
    assert {c.grasp for c in trial_plan(False).values()} == {"pinch"}
    with pytest.raises(SystemExit) as exc:
        experiment_main(["slip-reflexes", "--quick", "--grasp", "power"])
    assert exc.value.code == 2
    assert "--grasp: got 'power'; allowed ['pinch', 'side']" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"--grasp: got 'power'; allowed \['pinch', 'side'\]"):
        run(quick=True, grasp="power")


def test_each_grasp_runs_its_gain_set_and_its_fig9_current() -> None:
    """The trials' reflex gains are the grasp's declared gain set (side: the defaults) with
    the trial's own overrides on top (the Fig. 7 c_F sweep); on the pinch Fig. 9 runs at its
    own I_FF (``fig9/<mode>``, with the push), on the side grasp at the Fig. 7 lifts'."""
    side, pinch = trial_plan(True, "side"), trial_plan(True, "pinch")
    assert side["fig8/current"].reflex_gains == {}
    assert pinch["fig8/current"].reflex_gains == gain_set("pinch") != {}
    assert pinch["tied/current_cf/1"].reflex_gains == {**gain_set("pinch"), "c_f": 1.0}
    assert side["tied/current_cf/1"].reflex_gains == {"c_f": 1.0}
    assert I_FF_FIG9["side"] == I_FF_TIED and not [k for k in side if k.startswith("fig9/")]
    assert side["tied/impedance/0"].i_ff == I_FF_TIED
    for mode in ("baseline", "impedance"):
        c = pinch[f"fig9/{mode}"]
        assert (c.object_name, c.mode, c.i_ff) == ("tied_blocks", mode, I_FF_FIG9["pinch"])
        assert c.push_force == PUSH[0] and c.i_ff < I_FF_TIED


def test_the_burst_split_of_a_known_swing() -> None:
    """A 1 ms record (the probe's keys) of a block pinched along the palm's x axis, its centre
    30 mm below the pinch point: in the lift it turns 10 deg about the pinch axis at a constant
    rate within 0.2-0.4 s, palm and tips still. The probe finds one slip event there, all of
    it swing (5.23 mm, 10 deg about the pinch axis, no slide, no slip at the pads' contact
    points, which lie on the axis, but a spin of 10 deg about each contact normal)."""
    n = 1000
    t = np.arange(n) * 0.001
    theta = np.radians(10.0) * np.clip((t - 0.2) / 0.2, 0.0, 1.0)
    pivot = np.array([0.09, 0.01, 0.06])
    c0 = pivot + np.array([0.0, 0.0, 0.03])
    rot = np.array([_rot((1, 0, 0), math.degrees(a)) for a in theta])
    eye = np.repeat(np.eye(3)[None], n, axis=0)
    thumb, fingers = pivot - [0.02, 0.0, 0.0], pivot + [0.02, 0.0, 0.0]
    rec = {k: np.zeros(n) for k in ("s_w", "delta_q", "stiffness", "current_cmd", "grip")}
    rec.update(t=t, phase=np.full(n, 2.0), s_w=np.where(theta > 0, 1.0, 0.0))
    rec.update(palm_pos=np.zeros((n, 3)), palm_rot=eye)
    rec.update(object_pos=pivot + np.einsum("nij,j->ni", rot, c0 - pivot), object_rot=rot)
    for name, at in (("thumb", thumb), ("middle", fingers)):
        rec[f"{name}_tip_pos"], rec[f"{name}_tip_rot"] = np.tile(at, (n, 1)), eye
    for name, at, normal in (
        ("thumb", thumb, [-1.0, 0.0, 0.0]),
        ("fingers", fingers, [1.0, 0.0, 0.0]),
        ("middle", fingers, [1.0, 0.0, 0.0]),
    ):
        rec[f"{name}_c"], rec[f"{name}_n"] = np.tile(at, (n, 1)), np.tile(normal, (n, 1))
    out = bursts(rec)
    (b,) = out["bursts"]
    assert b["phase"] == "lift" and b["t_s"][0] == pytest.approx(0.2, abs=0.005)
    assert b["t_s"][1] == pytest.approx(0.4, abs=0.005)
    assert b["total_mm"] == pytest.approx(5.23, abs=0.02) and b["slide_mm"] < 0.01
    assert b["swing_mm"] == pytest.approx(b["total_mm"], abs=0.01)
    assert b["swing_pinch_axis_deg"] == pytest.approx(10.0, abs=0.1)
    assert b["pinch_to_com_mm"] == pytest.approx(30.0, abs=0.1)
    assert b["thumb_pad_slide_mm"] < 0.01 and b["middle_pad_slide_mm"] < 0.01
    assert b["thumb_pad_spin_deg"] == pytest.approx(-10.0, abs=0.1)
    assert b["middle_pad_spin_deg"] == pytest.approx(10.0, abs=0.1)
    assert b["s_w_peak"] == 1.0
    assert out["to_end"]["swing_mm"] == pytest.approx(5.23, abs=0.02)


def test_the_lift_off_summary_of_a_known_swing() -> None:
    """A 1 ms record: 0.3 s of grasp (the hand on the table for 5 ticks), then a lift in which
    the block, its centre 20 mm below the pinch point, turns 12 deg about the pinch axis
    (x) at a constant rate within 0.4-0.6 s, while the impedance reflex holds K at k0 + 2.
    The summary finds the pinch 20 mm over the centre of mass from the first sample, the
    rotation and the tilt of 12 deg, the centre's chord 2 * 20 sin(6 deg) ~ 4.2 mm in the
    palm, the mean ΔK 2 and the 5 ticks on the table in the grasp."""
    n = 1000
    t = np.arange(n) * 0.001
    theta = np.radians(12.0) * np.clip((t - 0.4) / 0.2, 0.0, 1.0)
    pivot = np.array([0.09, 0.01, 0.06])
    c0 = pivot - np.array([0.0, 0.0, 0.02])
    rot = np.array([_rot((1, 0, 0), math.degrees(a)) for a in theta])
    eye = np.repeat(np.eye(3)[None], n, axis=0)
    phase = np.where(t < 0.3, 1.0, 2.0)  # grasp, then lift
    rec = {
        "t": t,
        "phase": phase,
        "stiffness": np.where(phase == 2.0, 12.0, 10.0),
        "table_hand": np.where(np.arange(n) < 5, 1.0, 0.0),
        "palm_pos": np.zeros((n, 3)),
        "palm_rot": eye,
        "object_pos": pivot + np.einsum("nij,j->ni", rot, c0 - pivot),
        "object_rot": rot,
        "thumb_c": np.tile(pivot - [0.02, 0.0, 0.0], (n, 1)),
        "fingers_c": np.tile(pivot + [0.02, 0.0, 0.0], (n, 1)),
    }
    out = lift_off(rec, k0=10.0)
    assert out["pinch_first_t_s"] == pytest.approx(-0.3, abs=0.002)
    assert out["pinch_above_com_mm"] == pytest.approx(20.0, abs=0.1)
    assert out["pinch_in_object_mm"] == pytest.approx([0.0, 0.0, 20.0], abs=0.1)
    assert out["rotation_max_deg"] == pytest.approx(12.0, abs=0.1)
    assert out["tilt_start_deg"] == pytest.approx(0.0, abs=0.1)
    assert out["tilt_max_deg"] == pytest.approx(12.0, abs=0.1)
    assert out["palm_mm"] == pytest.approx(2e1 * 2 * math.sin(math.radians(6.0)), abs=0.1)
    assert out["delta_k_mean"] == pytest.approx(2.0, abs=1e-6)
    assert out["table_ticks_grasp"] == 5 and out["table_ticks"] == 5


# ---------------------------------------------------------------- slip-reflexes
@pytest.fixture(scope="module")
def slip(jobs):
    s = jobs.result("slip-reflexes")
    assert set(s["claims"]) == SLIP_CLAIMS
    return s


def test_the_sensed_tips_carry_about_half_of_the_pinch(slip) -> None:
    """The pinch (the default): the thumb tip against the index, middle and ring tips, so the
    thumb and middle F/T tips carry ~45 % of the normal force on the object in the holds (the
    side grasp, ``--grasp side``: ~15 %, palm and proximal phalanges carry the rest)."""
    share = slip["tip_share"]
    assert slip["set_up"]["grasp"] == {
        "grasp": "pinch",
        "kind": "top",
        "dx_m": PINCH.dx,
        "dy_m": PINCH.dy,
        "dz_m": PINCH.dz,
    }
    assert slip["set_up"]["gains"] == gain_set("pinch")
    assert 0.35 < share["median"] < 0.7, share
    assert len(share["trials"]) >= 8 and min(share["trials"].values()) > 0.2, share


def test_fig8_reflexes_hold_what_the_baseline_drops(slip) -> None:
    """The baseline loses the tape block (15 cm in the palm), every reflex holds it. With
    the pinch's gains (c_P = c_I 0.3 rad/N, the push bounded: dq_max 0.2 rad, q_0 fixed while
    the reflex acts) Pose and Impedance stop the slip in lift and hold (000 Fig. 8's window):
    no slip event, < 5 mm in the palm; the 1 N push (000's Fig. 9 disturbance) then makes a
    few short bursts, 5-10 mm in the palm in all (docs/slip_reflex.md "What the remaining
    slip is")."""
    f8, c = slip["fig8"], slip["claims"]
    assert slip["set_up"]["gains"]["c_p"] == slip["set_up"]["gains"]["c_i"] == 0.3
    assert not f8["baseline"]["held_in_air"] and f8["baseline"]["rel_disp_max_m"] > 0.1
    for m in ("current", "pose", "impedance"):
        assert f8[m]["held_in_air"], m
    for m in ("pose", "impedance"):
        assert f8[m]["slip_events_lift_hold"] == 0, m
        assert f8[m]["rel_disp_lift_hold_max_m"] <= STOPPED_DISP, m
        assert f8[m]["slip_events"] > 0, m
        assert STOPPED_DISP < f8[m]["rel_disp_max_m"] < 2 * STOPPED_DISP, m
    assert c["fig8_baseline_loses_tape_block"] is True
    assert c["fig8_all_reflexes_hold_tape_block"] is True
    assert c["fig8_pose_and_impedance_stop_slip_in_lift_and_hold"] is True
    assert c["fig8_pose_and_impedance_stop_slip"] is False


def test_fig8_the_slip_against_the_sensed_tips(slip) -> None:
    """Where 000 measures slip (at its ThimbleSenses' contacts): in lift and hold the tape
    block slips less than half the 5 mm bound against the thumb and the middle tip under
    Pose and Impedance, while it moves at least twice that in the palm: the motion in the
    palm is the thumb yielding with the block. Impedance has no slip event at the tips;
    Pose one short one at lift-off (~1 mm), so the claim is False. Through the push the
    reflex's closure curls the fingers and the middle tip sweeps more than 5 mm along the
    block's face, the thumb pad still holding (docs/slip_reflex.md "What the remaining slip
    is"). The baseline's block slides out past both tips."""
    f8, c = slip["fig8"], slip["claims"]
    for m in ("pose", "impedance"):
        t = f8[m]
        lift = t["pad_slip_lift_hold_max_m"]
        assert max(lift.values()) < 0.5 * STOPPED_DISP, (m, lift)
        assert t["rel_disp_lift_hold_max_m"] > 2 * max(lift.values()), (m, t)
        push = t["pad_slip_max_m"]
        assert push["middle"] > STOPPED_DISP > push["thumb"], (m, push)
    assert f8["impedance"]["pad_slip_lift_hold_events"] == 0
    assert f8["pose"]["pad_slip_lift_hold_events"] >= 1
    assert max(f8["baseline"]["pad_slip_max_m"].values()) > 0.05
    assert c["fig8_no_slip_at_the_sensed_tips_in_lift_and_hold"] is False


def test_fig8_impedance_holds_with_less_force_than_pose_below_the_limit(slip) -> None:
    """As 000 Fig. 8 on the pinch: with the push bounded (dq_max, q_0 fixed while acting) and
    Impedance's K capped at Pose's (k_max = K_pose, footnote 8), neither runs the current to
    the 2.165 A limit (both did before, at 53-54 N) and Impedance holds the tape block with
    lower peak and mean grip than Pose."""
    pose, imp, c = slip["fig8"]["pose"], slip["fig8"]["impedance"], slip["claims"]
    gains = slip["set_up"]["gains"]
    assert gains["k_max"] == gains["k_pose"] and gains["qd_margin"] == 0.0
    limit = 2.165
    for m in (pose, imp):
        assert m["current_cmd_peak_a"] < limit - 0.3
        assert m["grip_peak_n"] < 0.5 * 53.7  # the runaway's peak grip
    assert imp["stiffness_peak"] <= gains["k_pose"] == pose["stiffness_peak"]
    assert imp["grip_peak_n"] < pose["grip_peak_n"]
    assert imp["grip_mean_n"] < pose["grip_mean_n"]
    assert c["fig8_impedance_lower_peak_force"] is True
    assert c["fig8_impedance_lower_mean_force"] is True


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


def test_fig10_the_baseline_needs_the_reflex(slip) -> None:
    """As 000 on the pinch: at the sandpaper's I_FF the baseline loses tape and wood (friction
    sets the threshold) and keeps sandpaper, which it loses 0.05 A lower; Impedance keeps all
    three."""
    base, imp, c = slip["surfaces"]["baseline"], slip["surfaces"]["impedance"], slip["claims"]
    assert not base["tape"]["held_in_air"] and not base["wood"]["held_in_air"]
    assert base["sandpaper"]["held_in_air"]
    assert not slip["trials"]["ifloor/sandpaper"]["held_in_air"]
    assert all(imp[s]["held_in_air"] for s in ("tape", "wood", "sandpaper"))
    for k in (
        "fig10_i_ff_just_enough_for_sandpaper",
        "fig10_baseline_loses_tape_and_wood",
        "fig10_impedance_holds_all_surfaces",
    ):
        assert c[k] is True, k


def test_fig10_what_does_not_reproduce_and_why(slip) -> None:
    """Not as in 000 (README): the reflex reads about the same slip on every surface. The
    synergy's closure drags the fingertips up the block's face at their friction limit on all
    three blocks, so the middle tip's shear is the grasp's internal force and S_w ~ 0.27 F_n
    whatever mu is (docs/slip_reflex.md "Where S_w comes from" and "A pinch that presses into
    the face"; the per-tip split is slip_reflexes_sources', tested there); the sandpaper block
    also swings at lift-off (> 2 cm in the palm in the baseline's lift). So the increments for
    tape and wood are alike (within 5 %), sandpaper's lower but its mean dK above a tenth of
    K_0; sandpaper gets the least hold grip, tape and wood about the same (within 10 %). The
    tips' safety margins: only tape's (the slipperiest) lies in the human 16-42 %; wood and
    sandpaper are held far inside their cones."""
    base, imp, c = slip["surfaces"]["baseline"], slip["surfaces"]["impedance"], slip["claims"]
    assert base["sandpaper"]["rel_disp_max_m"] > 0.02
    dk = [imp[s]["delta_k_mean"] for s in ("tape", "wood", "sandpaper")]
    dq = [imp[s]["delta_q_mean_rad"] for s in ("tape", "wood", "sandpaper")]
    grip = [imp[s]["grip_mean_hold_n"] for s in ("tape", "wood", "sandpaper")]
    for x in (dk, dq):
        assert x[2] < min(x[0], x[1]) and abs(x[0] - x[1]) < 0.05 * x[1], x
    assert dk[2] > 1.0
    assert grip[2] < min(grip[0], grip[1]) and abs(grip[0] - grip[1]) < 0.1 * grip[1]
    assert c["fig10_reflex_only_for_slippery"] is False
    assert c["fig10_normal_force_tape_wood_sandpaper"] is (grip[0] > grip[1] > grip[2])
    m = slip["safety_margins"]
    assert HUMAN_MARGIN[0] <= m["tape"] <= HUMAN_MARGIN[1]
    assert m["wood"] > HUMAN_MARGIN[1] and m["sandpaper"] > HUMAN_MARGIN[1]
    assert c["fig10_safety_margin_in_human_range"] is False


def test_fig7_the_current_reflex_oscillates_at_the_pinch_gain(slip) -> None:
    """At the pinch's c_F (0.4 A/N, the smallest of the sweep that stops the tape block's
    slip) the clean loop's Current reflex oscillates (>= 1.5 x the baseline's residual, the
    strings' jerks) at the hand's ~10 Hz; in-loop noise of 0.2 A reaches the drive current but
    adds no oscillation of its own (its residual stays below the clean loop's)."""
    r, osc, c = slip["oscillation_ratio_vs_baseline"], slip["oscillation"], slip["claims"]
    assert slip["set_up"]["gains"]["c_f"] == 0.4
    assert slip["trials"]["tied/current/0"]["held_in_air"]
    assert r["0"] is not None and r["0"] >= 1.5
    assert 5.0 <= osc["tied/current/0"]["grip_freq_hz"] <= 30.0
    assert c["fig7_current_oscillates_clean_loop"] is True
    assert osc["tied/current/0.2"]["current_rms"] > osc["tied/current/0"]["current_rms"]
    assert r["0.2"] is None or r["0.2"] < r["0"]
    assert c["fig7_current_oscillates_with_sensor_noise"] is (
        r["0.2"] is not None and r["0.2"] >= 1.5
    )


def test_fig7_the_current_reflex_oscillates_above_the_default_gain(slip) -> None:
    """At c_F = 1 A/N (declared range 0-10 A/N) the grip force and the current oscillate
    during the lift far more: the stick-slip limit cycle of the proportional law (000 eq 4)
    at the hand's mechanics' ~10 Hz, not the 200 Hz loop's, with the current slamming to its
    limit (docs/slip_reflex.md)."""
    g, osc, c = slip["oscillation_ratio_vs_gain"], slip["oscillation"], slip["claims"]
    assert g["1"] is not None and g["1"] >= 1.5, g
    cf, clean = osc["tied/current_cf/1"], osc["tied/current/0"]
    assert slip["trials"]["tied/current_cf/1"]["held_in_air"]
    assert cf["current_rms"] > 2 * clean["current_rms"]
    assert cf["grip_rms"] > 2 * clean["grip_rms"]
    assert 2.0 <= cf["grip_freq_hz"] <= 30.0
    assert cf["grip_mean"] > 2 * clean["grip_mean"]
    assert c["fig7_current_oscillates_at_higher_gain"] is True
    assert slip["oscillating_c_f_a_per_n"] == 1.0


def test_fig9_impedance_keeps_what_the_baseline_loses(slip) -> None:
    """As 000 on the pinch at the Fig. 10 I_FF (0.45 A): the baseline loses the tied blocks,
    Impedance keeps them through the growing load and the push and raises K with it; at the
    Fig. 7 lifts' 0.5 A the baseline keeps them too."""
    imp, base, c = slip["fig9"]["impedance"], slip["fig9"]["baseline"], slip["claims"]
    assert imp == slip["trials"]["fig9/impedance"]
    assert slip["set_up"]["i_ff_fig9_a"] == I_FF_FIG9["pinch"] == imp["i_ff_a"]
    assert imp["held_in_air"] and imp["delta_k_mean"] > 1.0
    assert not base["held_in_air"]
    assert slip["trials"]["tied/baseline/0"]["held_in_air"]
    for k in (
        "fig9_impedance_holds_tied_blocks",
        "fig9_baseline_loses_tied_blocks",
        "fig9_impedance_raises_k_with_the_load",
    ):
        assert c[k] is True, k
