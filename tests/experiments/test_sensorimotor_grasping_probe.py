"""The grasp-pose probe of 003's hand (``server/experiments/sensorimotor_grasping_probe.py``):
its pose argument and the pose it swaps in (no simulation: a probe trial takes ~30 s)."""

from __future__ import annotations

import pytest

from server.experiments.sensorimotor_grasping_probe import (
    main,
    parse_params,
    parse_pose,
    posed,
    quick_probe,
)
from sim.errors import ConfigError
from sim.hands import hit
from sim.objects import Grasp


def test_a_pose_reads_kind_then_three_to_five_numbers() -> None:
    assert parse_pose("top,-0.095,0,-0.02") == Grasp("top", dx=-0.095, dz=-0.02)
    g = parse_pose("top, -0.09, 0.02, 0.0, 1.5, 0.2")
    assert (g.dx, g.dy, g.dz, g.roll, g.pitch) == (-0.09, 0.02, 0.0, 1.5, 0.2)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("front,0,0,0", "kind"),
        ("top,0,0", "3 to 5 numbers"),
        ("top,0,0,0,0,0,0", "3 to 5 numbers"),
        ("top,a,0,0", "numbers"),
        ("top,-0.2,0,0", "dx must be in [-0.1, 0.1]"),
        ("side,0,0,0,0.5", "roll"),
    ],
)
def test_a_bad_pose_names_the_field(text: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field.replace("[", r"\[").replace("]", r"\]")):
        parse_pose(text)


def test_the_swapped_pose_is_undone_on_leaving() -> None:
    cup = hit.GRASPS["paper_cup"]
    probe = Grasp("side", dx=0.01)
    with posed("paper_cup", probe):
        assert hit.GRASPS["paper_cup"] is probe
    assert hit.GRASPS["paper_cup"] is cup
    had = "egg" in hit.GRASPS
    with posed("egg", probe):
        assert hit.GRASPS["egg"] is probe
    assert ("egg" in hit.GRASPS) == had


def test_bad_command_lines_exit_2_naming_the_field(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["egg", "--pose=top,0,0"]) == 2
    assert "pose" in capsys.readouterr().err
    assert main(["egg", "--preshape", "5"]) == 2
    assert "preshape: must be in [0, 2.0] s" in capsys.readouterr().err


def test_params_read_name_equals_number() -> None:
    assert parse_params(["contact_margin=1.0", " k_init = 4"]) == {
        "contact_margin": 1.0,
        "k_init": 4.0,
    }
    for bad in ("contact_margin", "contact_margin=x"):
        with pytest.raises(ConfigError, match="param: must be NAME=NUMBER"):
            parse_params([bad])


def test_release_needs_the_thumb_references() -> None:
    with pytest.raises(ConfigError, match="release: needs thumb_ref"):
        quick_probe("egg", "sensorimotor", 0, release=True)
    with pytest.raises(ConfigError, match=r"thumb_ref: must be in \[0, 1\]"):
        quick_probe("egg", "sensorimotor", 0, thumb_ref=1.5)
