"""``slip_reflexes_pose_sweep``: its ``--pose`` parsing, the plan that puts one pose on the
three blocks and the tied blocks alike, and the tips' hold means on a trace of known
content (no trial is run), and the per-body contact forces on a block at rest."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from server.experiments.slip_reflexes_pose_sweep import (
    POSED_OBJECTS,
    PosedTrial,
    hold_tips,
    main,
    object_forces,
    parse_pose,
    pose_plan,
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
from sim.objects import Grasp
from sim.plant import Plant
from sim.scene import SceneConfig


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


def test_main_rejects_a_bad_pose_naming_it(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--pose", "-0.07,0.01"])
    assert "--pose" in capsys.readouterr().err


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


def test_object_forces_of_a_block_at_rest_carry_its_weight() -> None:
    """A real plant: the wood block standing on the table, the hand away; the contact forces
    on it, in its own frame, sum to its weight upwards (m g within 2 %, nothing sideways)."""
    plant = Plant(SceneConfig(object_name="block_wood"))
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
