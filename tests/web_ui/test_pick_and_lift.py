"""The one-click pick-and-lift script (web_ui/pick_and_lift.py) on its own: it opens the
hand and waits until it is open, starts ``lift_and_hold``, closes at the chosen grip when the
hold segment starts, and reports success or failure naming why (the EMG panel and the sender
are stand-ins; the browser test runs it against the real engine)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest
from panel_stand_ins import Slider

from web_ui.pick_and_lift import (
    OPEN_EDC,
    OPEN_SETTLE_S,
    OPEN_TIMEOUT_S,
    PICK_FDS,
    PickAndLift,
    default_grip,
    grasp_grips,
    is_open,
    motor_ranges,
)

INFO = {"hand": {"motors": [{"name": "m0", "angle_range": [0.0, 3.0]}]}}


class _Emg:
    def __init__(self) -> None:
        self.cc_mode = SimpleNamespace(value=True)
        self.fds, self.edc = Slider(0.8), Slider(0.4)
        self.sent: list[tuple[float, float]] = []

    def send_emg(self) -> None:
        self.sent.append((self.fds.value, self.edc.value))


class _Sender:
    def __init__(self) -> None:
        self.sent: list[tuple[str, dict[str, Any]]] = []
        self.notes: list[tuple[str, str, str]] = []
        self.last_reason = ""

    def send(self, name: str, payload: dict[str, Any]) -> bool:
        self.sent.append((name, payload))
        return True

    def notify(self, title: str, body: str, level: str = "info") -> None:
        self.notes.append((title, body, level))


class _Clock:
    t = 0.0

    def __call__(self) -> float:
        return self.t


def _phase(segment: str | None, protocol: str = "lift_and_hold") -> dict[str, Any]:
    return {"type": "phase", "segment": segment, "protocol": protocol}


def _state(q: float, lifted: bool = False, name: str | None = "mug") -> dict[str, Any]:
    obj = {"name": name, "lifted": lifted, "dropped": False, "grip_force": 57.0}
    return {"motor": {"q": [q]}, "object": obj}


def _open(script: PickAndLift, clock: _Clock) -> None:
    """The hand reports open, and still open after the settle time."""
    script.on_state(_state(0.05))
    clock.t += OPEN_SETTLE_S
    script.on_state(_state(0.05))


def _script() -> tuple[PickAndLift, _Emg, _Sender, _Clock]:
    emg, sender, clock = _Emg(), _Sender(), _Clock()
    script = PickAndLift(emg, sender, clock)  # type: ignore[arg-type]
    script.apply_info(INFO)
    return script, emg, sender, clock


def test_open_limit_from_info():
    assert motor_ranges(INFO) == [(0.0, 3.0)] and motor_ranges({}) == []
    assert is_open([0.1], [(0.0, 3.0)]) and not is_open([0.2], [(0.0, 3.0)])
    assert not is_open(None, [(0.0, 3.0)]) and not is_open([float("nan")], [(0.0, 3.0)])
    assert not is_open([0.0, 0.0], [(0.0, 3.0)])  # does not fit the hand


def test_waits_for_the_open_hand_then_closes_at_the_chosen_grip_and_reports_success():
    script, emg, sender, clock = _script()
    script.start(0.35)
    assert emg.cc_mode.value is False and emg.sent == [(0.0, OPEN_EDC)]
    assert script.stage == "opening" and sender.sent == []
    script.on_state(_state(2.5))  # still a fist (after a reset with FDS 0.8)
    assert sender.sent == [] and script.stage == "opening"
    script.on_state(_state(0.05))
    clock.t += OPEN_SETTLE_S / 2
    script.on_state(_state(0.9))  # springs back part-way: not open yet
    clock.t += OPEN_SETTLE_S
    script.on_state(_state(0.05))
    assert sender.sent == []
    clock.t += OPEN_SETTLE_S
    script.on_state(_state(0.05))
    assert sender.sent == [("scenario", {"protocol": "lift_and_hold"})]
    script.on_event(_phase("approach"))
    assert emg.sent == [(0.0, OPEN_EDC)]  # kept open through the approach
    script.on_event(_phase("hold"))
    assert script.stage == "hold" and emg.sent[-1] == (0.35, 0.0)
    script.on_event(_phase("lift"))
    script.on_event({"type": "object_lifted", "object": "mug"})
    script.on_event(_phase(None))
    assert script.result is None  # judged on the next state
    script.on_state(_state(1.2, lifted=True))
    assert script.stage is None and script.result is not None and script.result.ok
    assert (
        sender.notes[-1][2] == "ok" and "mug lifted and held (grip 57.0 N)" in sender.notes[-1][1]
    )


@pytest.mark.parametrize(
    ("events", "final", "why"),
    [
        ([], _state(0.0, name=None), "no object on the table"),
        ([], _state(1.0), "mug was not lifted"),
        ([{"type": "object_lifted"}], _state(1.0), "lifted but not held"),
        ([{"type": "object_dropped", "object": "mug"}], None, "mug was dropped"),
        ([{"type": "object_damaged", "object": "egg"}], None, "egg was damaged"),
        ([{"type": "reset", "reason": "request"}], None, "reset"),
        (
            [{"type": "rejected", "command": "emg", "field": "fds", "reason": "no"}],
            None,
            "rejected by the engine: emg: fds: no",
        ),
        ([_phase("hold", "pick_and_place")], None, "another protocol"),
    ],  # fmt: skip
)
def test_failures_are_reported_naming_why(events, final, why):
    script, _, sender, clock = _script()
    script.start()
    assert script.grip == PICK_FDS
    _open(script, clock)
    script.on_event(_phase("hold"))
    for ev in events:
        script.on_event(ev)
    if final is not None:
        script.on_event(_phase(None))
        script.on_state(final)
    assert script.stage is None and script.result is not None and not script.result.ok
    assert why in script.result.reason and sender.notes[-1][2] == "error"


def test_a_reset_while_opening_does_not_end_the_pick():
    script, _, sender, clock = _script()
    script.start()
    script.on_event({"type": "reset", "reason": "command"})  # e.g. the reset just before
    assert script.stage == "opening" and script.result is None
    _open(script, clock)
    assert sender.sent == [("scenario", {"protocol": "lift_and_hold"})]


def test_a_hand_that_does_not_open_times_out_and_a_bad_grip_is_refused():
    script, _, sender, clock = _script()
    script.start()
    clock.t = OPEN_TIMEOUT_S + 0.1
    script.on_state(_state(2.0))
    assert script.result is not None and "did not open" in script.result.reason
    assert sender.sent == []
    script.start(1.5)
    assert script.result is not None and "outside [0.02, 1]" in script.result.reason


def test_the_hands_recommended_grip_is_the_default_for_its_object():
    info = {"hand": {**INFO["hand"], "grasp_grips": {"egg": 0.15, "bad": 7.0, "nan": "x"}}}
    grips = grasp_grips(info)
    assert grips == {"egg": 0.15} and grasp_grips({}) == {}  # out of range / not a number: left out
    assert default_grip(grips, "egg") == 0.15 and default_grip(grips, "mug") == PICK_FDS
    assert default_grip(grips, None) == PICK_FDS
    script, emg, _, _ = _script()
    script.apply_info({**info, "model": {"object": "mug"}})
    script.on_state(_state(0.0, name="egg"))  # the object was switched since
    script.start()
    assert script.grip == 0.15
    script.on_state(_state(0.0, name="mug"))
    script.start()
    assert script.grip == PICK_FDS
    script.start(0.3)  # the user's choice wins
    assert script.grip == 0.3
