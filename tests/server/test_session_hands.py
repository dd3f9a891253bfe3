"""The session hosting any registered hand and controller (in-process, real plant): commands
checked against the live controller's declaration, per-motor state, the live hand switch,
intents and motor references."""

from __future__ import annotations

import pytest

from controllers.disturbance import load_disturbance
from server.session import Session
from wire.commands import CommandError, parse_command


def cmd(name: str, **payload):
    return parse_command(name, payload)


def ticks(s: Session, n: int) -> None:
    for _ in range(n):
        s.tick()


def test_softhand_session_hosts_the_registry_teleimpedance() -> None:
    s = Session(None)
    assert s.hand.name == "softhand" and s.controller_spec.name == "teleimpedance"
    assert s.controller.params.impedance.inertia == s.hand.motors[0].inertia
    ticks(s, 5)
    snap = s.snapshot()
    assert snap["hand"] == "softhand"
    assert all(len(snap["motor"][k]) == 1 for k in ("q", "current", "current_cmd"))


@pytest.mark.parametrize(
    ("payload", "field", "words"),
    [
        ({"mode": "position"}, "mode", ["teleimpedance", "stiff"]),
        ({"params": {"k_stiff": 70.0}}, "params.k_stiff", ["[5.0, 50.0]", "Nm/rad"]),
        ({"params": {"stiffness": 1.0}}, "params.stiffness", ["unknown", "k_stiff"]),
        ({"references": [{"motor": 1, "q": 1.0}]}, "references.0.motor", ["[0, 0]", "1 motors"]),
        ({"references": [{"motor": 0, "q": 9.0}]}, "references.0.q", ["[0.0, 5.5] rad"]),
    ],
)
def test_bad_controller_commands_name_the_field_and_change_nothing(
    payload: dict, field: str, words: list[str]
) -> None:
    s = Session(None)
    before = (s.controller.params, s.controller.mode)
    # a valid mode change in the same command must not happen either
    with pytest.raises(CommandError) as exc:
        s.apply(cmd("controller", **{"mode": "stiff", **payload}))
    assert exc.value.field == field
    assert all(w in exc.value.reason for w in words), exc.value.reason
    assert (s.controller.params, s.controller.mode) == before


def test_ih2_session_publishes_five_motors_and_rejects_motor_5() -> None:
    s = Session("mug", hand="ih2")
    assert s.controller_spec.name == "position" and s.disturbance_model is None
    ticks(s, 10)
    m = s.snapshot()["motor"]
    assert all(len(m[k]) == 5 for k in ("q", "current", "current_cmd", "tendon_tension"))
    with pytest.raises(CommandError) as exc:
        s.apply(cmd("controller", references=[{"motor": 5, "q": 1.0}]))
    assert exc.value.field == "references.0.motor"
    assert "[0, 4] (hand ih2 has 5 motors), got 5" in exc.value.reason
    with pytest.raises(CommandError) as exc:
        s.apply(cmd("controller", mode="stiff"))
    assert exc.value.field == "mode" and "['position', 'open', 'hold']" in exc.value.reason


def test_motor_reference_moves_only_that_motor() -> None:
    s = Session(None, hand="ih2")
    ticks(s, 50)
    s.apply(cmd("controller", references=[{"motor": 1, "q": 2.0}]))
    ticks(s, 600)
    q = s.snapshot()["motor"]["q"]
    assert q[1] == pytest.approx(2.0, abs=0.25)
    assert max(abs(v) for i, v in enumerate(q) if i != 1) < 0.05


def test_intent_closes_the_ih2_and_is_refused_by_teleimpedance() -> None:
    s = Session(None, hand="ih2")
    s.apply(cmd("intent", action="close"))
    assert "intent" in [e["type"] for e in s.pop_events()]
    ticks(s, 800)
    tel = s.snapshot()["controller"]["telemetry"]
    assert tel["closure"] == pytest.approx(1.0) and tel["intent"] == "close"
    assert min(s.snapshot()["motor"]["q"]) > 0.5
    soft = Session(None)
    with pytest.raises(CommandError) as exc:
        soft.apply(cmd("intent", action="close"))
    assert exc.value.command == "intent" and "reads no intent" in exc.value.reason


def test_live_hand_switch_rebuilds_between_ticks_and_back() -> None:
    s = Session("mug")
    ticks(s, 20)
    s.pop_events()
    s.apply(cmd("scenario", hand="ih2"))
    ev = {e["type"]: e for e in s.pop_events()}
    assert ev["hand_changed"]["hand"] == "ih2" and ev["hand_changed"]["controller"] == "position"
    assert len(ev["hand_changed"]["motors"]) == 5
    assert s.object_name == "mug" and s.time == 0.0
    ticks(s, 20)
    assert len(s.snapshot()["motor"]["q"]) == 5
    s.apply(cmd("scenario", hand="softhand", object="soft_ball"))
    assert s.controller_spec.name == "teleimpedance" and s.object_name == "soft_ball"
    # the SoftHand's identified model is back in the feed-forward
    assert s.controller.disturbance.params == load_disturbance(s.hand.disturbance_model)
    ticks(s, 20)
    assert s.snapshot()["controller"]["mode"] == "teleimpedance"


def test_a_controller_that_cannot_drive_the_hand_is_rejected_and_nothing_changes() -> None:
    s = Session(None, hand="ih2")
    with pytest.raises(CommandError) as exc:
        s.apply(cmd("scenario", controller="teleimpedance"))
    assert "[1, 1] motors, the hand has 5" in exc.value.reason
    assert s.hand.name == "ih2" and s.controller_spec.name == "position"
    ticks(s, 5)
