"""``slip_reflexes_pose_sweep``: its ``--pose``, ``--kind``, ``--half-size``,
``--thumb-share`` and ``--distal-share`` parsing, the plan that puts one pose (top or side) on
the three blocks and the tied blocks alike, the blocks' half-size override, the closure-share
override of the trials' hand (and the compiled tendon it gives), and the tips' hold means on
a trace of known content (no trial is run), and the per-body contact forces on a block at
rest (own size and resized)."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import pytest

from server.experiments import slip_trial
from server.experiments.slip_reflexes_pose_sweep import (
    DISTAL_JOINTS,
    POSED_OBJECTS,
    SIZED_OBJECTS,
    THUMB_JOINTS,
    PosedTrial,
    block_half_size,
    closure_shares,
    hold_tips,
    main,
    object_forces,
    parse_distal_share,
    parse_half_size,
    parse_pose,
    parse_thumb_share,
    pose_plan,
    sensed_share,
    shared_spec,
    table_row,
    tips_rows,
)
from server.experiments.slip_reflexes_sources import (
    PHASES,
    SENSED,
    VARIANT_KEYS,
    IndexSettings,
    variant_plan,
)
from sim.errors import ConfigError
from sim.hands.softhand import PINCH
from sim.objects import OBJECTS, Grasp, get_object
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.softhand import softhand_spec


def test_parse_pose_reads_three_to_five_fields() -> None:
    assert parse_pose("-0.07,0.01,0.03") == PINCH
    g = parse_pose(" -0.06, 0.02 ,0.025, 0.2,-0.1")
    assert (g.kind, g.dx, g.dy, g.dz, g.roll, g.pitch) == ("top", -0.06, 0.02, 0.025, 0.2, -0.1)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("-0.07,0.01", "expected dx,dy,dz"),
        ("-0.07,0.01,0.03,0,0,1", "expected dx,dy,dz"),
        ("-0.07,x,0.03", "dy must be a number"),
        ("-0.07,0.01,nan", "dz must be finite"),
        ("-0.07,0.01,0.03,0,inf", "pitch must be finite"),
    ],
)
def test_parse_pose_names_the_bad_field(text: str, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        parse_pose(text)


def test_parse_pose_leaves_the_ranges_to_grasp() -> None:
    with pytest.raises(ConfigError, match=r"dx must be in \[-0.1, 0.1\] m"):
        parse_pose("-0.2,0.01,0.03")
    with pytest.raises(ConfigError, match="pitch must be in"):
        parse_pose("-0.07,0.01,0.03,0,2.0")


def test_parse_pose_of_a_side_grasp_takes_no_roll_or_pitch() -> None:
    g = parse_pose("-0.03,-0.02,0.01", "side")
    assert g == Grasp("side", dx=-0.03, dy=-0.02, dz=0.01)
    assert parse_pose("-0.03,-0.02,0.01,0,0", "side") == g
    with pytest.raises(ConfigError, match="roll is for top grasps only"):
        parse_pose("-0.03,-0.02,0.01,0.1", "side")
    with pytest.raises(ConfigError, match="kind must be one of"):
        parse_pose("-0.03,-0.02,0.01", "diagonal")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--pose", "-0.07,0.01"], "--pose"),
        (["--kind", "side", "--pose=-0.03,-0.02,0.01,0,0.2"], "pitch is for top grasps only"),
        (["--kind", "side"], "--kind side needs --pose"),
        (["--kind", "diagonal", "--pose=-0.03,-0.02,0.01"], "--kind"),
    ],
)
def test_main_rejects_a_bad_pose_naming_it(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("text", ["0.01", "0.05", "x", "nan", "inf"])
def test_parse_half_size_names_the_option_and_range(text: str) -> None:
    with pytest.raises(ValueError, match=r"--half-size must be a number in \[0.015, 0.045\] m"):
        parse_half_size(text)


def test_main_rejects_a_bad_half_size(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--half-size", "0.1"])
    assert "--half-size" in capsys.readouterr().err


def test_block_half_size_resizes_the_three_blocks_only_and_restores_them() -> None:
    own = {n: get_object(n) for n in (*SIZED_OBJECTS, "tied_blocks")}
    with block_half_size(0.03):
        for n in SIZED_OBJECTS:
            spec = get_object(n)
            assert spec.geoms[0].size == (0.03, 0.03, own[n].geoms[0].size[2])
            assert (spec.mass, spec.rest_height, spec.surface) == (
                own[n].mass,
                own[n].rest_height,
                own[n].surface,
            )
        assert get_object("tied_blocks") == own["tied_blocks"]
    assert {n: OBJECTS[n] for n in own} == own
    with pytest.raises(RuntimeError), block_half_size(0.02):
        raise RuntimeError("a trial failed")
    assert {n: OBJECTS[n] for n in own} == own
    with block_half_size(None):
        assert {n: OBJECTS[n] for n in own} == own
    with pytest.raises(ValueError, match="--half-size"), block_half_size(0.08):
        pass
    assert {n: OBJECTS[n] for n in own} == own


@pytest.mark.parametrize("text", ["0.49", "2.01", "x", "nan", "inf", "-1"])
@pytest.mark.parametrize(
    ("parse", "option"),
    [(parse_thumb_share, "--thumb-share"), (parse_distal_share, "--distal-share")],
)
def test_parse_share_names_the_option_and_range(text: str, parse: object, option: str) -> None:
    assert callable(parse)
    with pytest.raises(argparse.ArgumentTypeError, match=rf"{option} must be a number in "):
        parse(text)
    with pytest.raises(argparse.ArgumentTypeError, match=r"in \[0.5, 2.0\], got"):
        parse(text)


def test_parse_share_reads_the_range_ends() -> None:
    assert (parse_thumb_share("0.5"), parse_distal_share("2")) == (0.5, 2.0)


@pytest.mark.parametrize("option", ["--thumb-share", "--distal-share"])
def test_main_rejects_a_bad_share_naming_it_and_the_range(
    option: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        main([option, "3"])
    err = capsys.readouterr().err
    assert f"{option} must be a number in [0.5, 2.0], got '3'" in err


def test_shared_spec_scales_only_the_named_moment_arms() -> None:
    own = softhand_spec()
    spec = shared_spec(1.4, 0.5)
    (g0,), (g1,) = own.actuation, spec.actuation
    assert set(g1.coefficients) == set(g0.coefficients)
    for j, c in g0.coefficients.items():
        scale = 1.4 if j in THUMB_JOINTS else 0.5 if j in DISTAL_JOINTS else 1.0
        assert g1.coefficients[j] == pytest.approx(scale * c), j
    assert {j for j in g0.coefficients if j.endswith(("_mcp", "_abd"))} - set(THUMB_JOINTS)
    # the ligaments, the geometry and the motor are the SoftHand's
    assert spec.joints == own.joints and spec.fingers == own.fingers
    assert dataclasses.replace(g1, coefficients=g0.coefficients) == g0
    assert shared_spec() == own
    with pytest.raises(ValueError, match=r"--distal-share must be a number in \[0.5, 2.0\]"):
        shared_spec(1.0, 2.5)


def test_closure_shares_patches_the_trials_scene_and_restores_it() -> None:
    own = slip_trial.SceneConfig
    with closure_shares(0.7, 1.5):
        hand = slip_trial.SceneConfig(object_name="block_wood").hand
        assert hand == shared_spec(0.7, 1.5)
        # a scene built elsewhere keeps the default hand
        assert SceneConfig(object_name="block_wood").hand == softhand_spec()
    assert slip_trial.SceneConfig is own
    with pytest.raises(RuntimeError), closure_shares(1.2, 1.0):
        raise RuntimeError("a trial failed")
    assert slip_trial.SceneConfig is own
    with closure_shares():
        assert slip_trial.SceneConfig is own
    with pytest.raises(ValueError, match="--thumb-share"), closure_shares(0.2, 1.0):
        pass
    assert slip_trial.SceneConfig is own


def test_closure_shares_change_the_compiled_tendon() -> None:
    """A real plant: the synergy tendon's joint coefficients in the compiled MuJoCo model
    (``model.wrap_prm``, -c_i per joint) are the scaled moment arms inside
    :func:`closure_shares` and the SoftHand's own after it."""

    def arms(plant: Plant) -> dict[str, float]:
        m = plant.model
        (adr,), (num,) = m.tendon_adr, m.tendon_num
        rows = range(int(adr), int(adr + num))
        return {m.joint(int(m.wrap_objid[i])).name: -float(m.wrap_prm[i]) for i in rows}

    with closure_shares(1.4, 0.5):
        shared = arms(Plant(slip_trial.SceneConfig(object_name="block_wood")))
    own = arms(Plant(slip_trial.SceneConfig(object_name="block_wood")))
    (g,) = softhand_spec().actuation
    for j, c in g.coefficients.items():
        if c == 0.0:
            continue
        scale = 1.4 if j in THUMB_JOINTS else 0.5 if j in DISTAL_JOINTS else 1.0
        assert own[j] == pytest.approx(c, rel=1e-6), j
        assert shared[j] == pytest.approx(scale * c, rel=1e-6), j
    assert shared["middle_dip"] == pytest.approx(0.002) and shared["thumb_ip"] == pytest.approx(
        0.0056
    )


def test_sensed_share_is_the_sensed_tips_share_of_the_hands_force() -> None:
    forces = {
        "middle_tip": [3.0, 0.0, 4.0],  # 5 N
        "thumb_tip": [0.0, 0.0, -5.0],  # 5 N
        "hand_palm": [0.0, 10.0, 0.0],  # 10 N
    }
    assert sensed_share(forces) == pytest.approx(0.5)
    assert sensed_share({"hand_palm": [1.0, 0.0, 0.0]}) == 0.0
    assert sensed_share({}) == 0.0


def test_pose_plan_puts_one_pose_on_every_block_and_keeps_the_rest() -> None:
    pose = Grasp("top", dx=-0.065, dy=0.015, dz=0.025, roll=0.2, pitch=-0.1)
    plan = pose_plan(pose)
    ref = variant_plan({})
    assert list(plan) == list(VARIANT_KEYS)
    objects = set()
    for key, cfg in plan.items():
        assert isinstance(cfg, PosedTrial)
        objects.add(cfg.object_name)
        assert cfg.grasps[cfg.object_name] == pose
        assert ref[key].grasps[cfg.object_name] == PINCH
        # the other objects' grasps and every other field as the experiment's trial
        assert {o: g for o, g in cfg.grasps.items() if o != cfg.object_name} == {
            o: g for o, g in ref[key].grasps.items() if o != cfg.object_name
        }
        base = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(ref[key])}
        assert base == {f.name: getattr(ref[key], f.name) for f in dataclasses.fields(ref[key])}
    assert objects == set(POSED_OBJECTS)


def test_pose_plan_puts_a_side_pose_on_every_block() -> None:
    pose = Grasp("side", dx=-0.02, dy=-0.025, dz=0.0)
    for key, cfg in pose_plan(pose).items():
        assert cfg.grasps[cfg.object_name] == pose, key
        assert cfg.grasp == "pinch"  # the pinch's gain set and I_FF: only the pose changes


def test_table_row_names_a_side_pose_and_its_half_size() -> None:
    tips = {
        s: {f: {"use": 1.0, "ft_fn": 0.5} for f in SENSED} for s in ("tape", "wood", "sandpaper")
    }
    f8 = {
        "held_in_air": True,
        "rel_disp_lift_hold_max_m": 0.002,
        "slip_events_lift_hold": 0,
    }
    r = {
        "pose": {"dx": -0.03, "dy": -0.02, "dz": 0.01, "roll": 0.0, "pitch": 0.0},
        "kind": "side",
        "half_size": 0.03,
        "n_claims": 9,
        "claims": {"fig8_baseline_loses_tape_block": True},
        "tips": tips,
        "fig8": {"pose": f8, "impedance": f8},
        "fig9": {"impedance": True, "delta_k_mean": 3.0},
        "fig10": {
            "held_in_air": [True, True, False],
            "middle_slide_lift_hold_m": [0.001, None, 0.002],
            "delta_k_mean": [3.0, 2.0, 1.0],
            "delta_q_mean_rad": [0.1, 0.05, 0.01],
            "grip_mean_hold_n": [9.0, 7.0, 5.0],
            "safety_margin": [0.2, 0.3, 0.4],
        },
    }
    row = table_row(r, {"fig8_baseline_loses_tape_block": False})
    assert row.startswith("| side -0.03, -0.02, +0.01; h 30.0 mm | **9** | 1.00, 0.50 / ")
    assert "1.00 lost" in row and "| 8 base | — |" in row
    assert "| — / — / — % |" in row  # no sensed share recorded
    tips["tape"]["sensed_share"] = 0.7  # type: ignore[assignment]
    r |= {"half_size": None, "thumb_share": 1.4, "distal_share": 0.5}
    row = table_row(r, {"fig8_baseline_loses_tape_block": False})
    assert row.startswith("| side -0.03, -0.02, +0.01; thumb ×1.4; distal ×0.5 | **9** |")
    assert "| 20 / 30 / 40 % | 70 / — / — % |" in row
    r |= {"thumb_share": 1.0}
    assert table_row(r).startswith("| side -0.03, -0.02, +0.01; distal ×0.5 | **9** |")


def test_tips_rows_give_one_row_per_surface_with_the_tips_forces() -> None:
    tips = {
        "tape": {
            "middle": {"use": 1.06, "ft_fn": 0.5, "fn": 2.0},
            "thumb": {"use": 0.6, "ft_fn": 0.2, "fn": 3.0},
            "forces": {"middle_tip": [-2.0, 0.1, 0.8], "hand_palm": [0.0, 1.0, 0.0]},
            "sensed_share": 0.684,
        },
        "wood": {
            "middle": {"use": None},
            "thumb": {"use": None},
            "forces": {},
            "sensed_share": 0.0,
        },
    }
    tips["sandpaper"] = tips["tape"]
    r = {
        "pose": {"dx": -0.07, "dy": 0.01, "dz": 0.03, "roll": 0.0, "pitch": 0.0},
        "distal_share": 1.5,
        "tips": tips,
        "fig10": {
            "held_in_air": [True, False, True],
            "delta_k_mean": [3.0, 0.1, 1.0],
            "grip_mean_hold_n": [9.0, None, 5.0],
        },
    }
    tape, wood, sandpaper = tips_rows(r)
    assert tape == (
        "| -0.07, +0.01, +0.03, +0, +0; distal ×1.5 | tape | held | 3.00 | 9.0 | 1.06, 0.50, 2.00 "
        "| 0.60, 0.20, 3.00 | -2.00, +0.10, +0.80 | — | 68 % |"
    )
    assert wood == "|  | wood | lost | 0.10 | — | — | — | — | — | 0 % |"
    assert sandpaper.startswith("|  | sandpaper | held | 1.00 | 5.0 |")


def test_hold_tips_means_over_the_hold_ticks_in_contact() -> None:
    ix = IndexSettings(
        mu_t=0.5, mu_r=0.005, margin=0.2, contact_force=0.2, dq_max=0.2, k_max=30.0, k0=10.0
    )
    n = 10
    phase = np.r_[np.full(n, PHASES.index("lift")), np.full(2 * n, PHASES.index("hold"))]
    rec = {"phase": phase.astype(float)}
    # thumb: in the hold F_n 2 N, F_t 0.5 N, tau 1 mNm (use (1 + 0.2) / 2 = 0.6); the lift's
    # samples (F_t 5 N) must not count
    rec["fn_thumb"] = np.full(3 * n, 2.0)
    rec["ft_thumb"] = np.r_[np.full(n, 5.0), np.full(2 * n, 0.5)]
    rec["tau_thumb"] = np.full(3 * n, -0.001)
    # middle: half the hold out of contact (F_n 0.1 N < 0.2 N), the rest F_n 1, F_t 0.5
    rec["fn_middle"] = np.r_[np.full(n, 1.0), np.full(n, 0.1), np.full(n, 1.0)]
    rec["ft_middle"] = np.full(3 * n, 0.5)
    rec["tau_middle"] = np.zeros(3 * n)
    tips = hold_tips(rec, ix)
    assert set(tips) == set(SENSED)
    assert tips["thumb"] == {"use": 0.6, "ft_fn": 0.25, "fn": 2.0, "contact": 1.0}
    assert tips["middle"] == {"use": 1.0, "ft_fn": 0.5, "fn": 1.0, "contact": 0.5}
    rec["fn_middle"] = np.zeros(3 * n)
    assert hold_tips(rec, ix)["middle"]["use"] is None


@pytest.mark.parametrize("half", [None, 0.035])
def test_object_forces_of_a_block_at_rest_carry_its_weight(half: float | None) -> None:
    """A real plant: the wood block standing on the table (its own size, and resized by
    :func:`block_half_size`: the compiled box has the new half-size), the hand away; the
    contact forces on it, in its own frame, sum to its weight upwards (m g within 2 %,
    nothing sideways)."""
    with block_half_size(half):
        plant = Plant(SceneConfig(object_name="block_wood"))
    geom = next(
        g
        for g in range(plant.model.ngeom)
        if plant.model.geom_bodyid[g] == plant.model.body("object").id
    )
    assert plant.model.geom_size[geom][:2] == pytest.approx([half or 0.025] * 2)
    plant.step(500)
    forces = object_forces(plant)
    hand = [b for b in forces if b.startswith(("hand", "thumb", "index", "middle", "ring"))]
    assert not hand
    total = np.sum(list(forces.values()), axis=0)
    m, d = plant.model, plant.data
    obj = m.body("object").id
    weight = float(m.body_subtreemass[obj]) * float(-m.opt.gravity[2])
    up_obj = d.xmat[obj].reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])
    assert total == pytest.approx(weight * up_obj, abs=0.02 * weight)
