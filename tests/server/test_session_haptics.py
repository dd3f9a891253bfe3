"""Haptic channels of a session on real grasps: the electrotactile channel follows the force
the hand's fingertip F/T sensors measure (not the simulator's ground truth), and its 0.5-30 N
range spreads this hand's grasps over the grades (a light mug grasp low, a stiff bottle grasp
high; the ground-truth grip, 60-110 N, would put every firm grasp at grade 8)."""

from __future__ import annotations

import math

import pytest

from server.session import Session, sensed_grasp_force
from sim.adapters import control_frame
from wire.commands import parse_command

#: (object, mode, params, fds, edc): a light and a firm grasp of docs/haptics.md.
GRASPS = {
    "light": ("mug", "teleimpedance", {}, 0.8, 0.6),
    "firm": ("bottle", "stiff", {"k_stiff": 50.0}, 1.0, 0.0),
}


def grasp(obj: str, mode: str, params: dict, fds: float, edc: float) -> Session:
    """Approach (0.9 s), then close with external EMG for 1.5 s."""
    s = Session(obj)
    s.apply(parse_command("controller", {"mode": mode, "params": params}))
    s.apply(parse_command("arm", {"segment": "approach", "params": {"duration": 0.8}}))
    for _ in range(900):
        s.apply(parse_command("emg", {"fds": 0.0, "edc": 0.0}))
        s.tick()
    for _ in range(1500):
        s.apply(parse_command("emg", {"fds": fds, "edc": edc}))
        s.tick()
    return s


@pytest.fixture(scope="module")
def grasps() -> dict[str, Session]:
    return {k: grasp(*v) for k, v in GRASPS.items()}


def test_electrotactile_follows_the_sensed_force_not_ground_truth(grasps) -> None:
    """Each tick's grade is that of the F/T force read before it (same physics state; the
    sensor noise differs between the two reads, so a grade boundary may be off by one)."""
    for name, s in grasps.items():
        same = 0
        for _ in range(50):
            frame = control_frame(s.plant, s.plant.read_sensors(), {})
            sensed = sensed_grasp_force(frame)
            expected = sum(math.dist(f, (0.0, 0.0, 0.0)) for f in frame.tip_force.values())
            assert sensed == pytest.approx(expected)
            assert s.plant.monitor.grip_force > 2.0 * sensed, name  # sensors see part of it
            s.tick()
            e = s.snapshot()["haptics"]["electro"]
            grade = s.haptics.electro.grade_of(sensed)
            assert abs(e["grade"] - grade) <= 1, name
            same += e["grade"] == grade
            assert e["frequency"] == pytest.approx(12.5 * e["grade"])
            assert e["current"] == pytest.approx(10.0)  # mA, the stimulator's limit
        assert same >= 45, name


def test_electrotactile_grades_spread_over_this_hands_grasps(grasps) -> None:
    light = grasps["light"].snapshot()["haptics"]["electro"]["grade"]
    firm = grasps["firm"].snapshot()["haptics"]["electro"]["grade"]
    assert 1 <= light <= 3, "a light mug grasp is a low grade"
    assert 6 <= firm <= 8, "a stiff bottle grasp is a high grade"
    g = grasps["firm"].haptics.electro
    assert g.grade_of(grasps["firm"].plant.monitor.grip_force) == 8  # ground truth saturates
