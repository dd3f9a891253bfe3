"""The 004 §IV scripted trial as an engine protocol (``kit_trial``): a real Session runs it on
the ice cone with the KIT hand and its grasp-phases controller, the protocol's
intents (start, "about to place", open) reach the controller at their segments, its phases
progress reach & close -> load -> unload -> open, and the cone is lifted and carried through
the 45° disturbance; and the console's one-click pick lifts the mug under the same
controller."""

from __future__ import annotations

import pytest

from controllers.interfaces import INTENT_ACTIONS
from server.session import Session
from wire.commands import PROTOCOL_INTENTS, PROTOCOLS, parse_command

#: A 004 Fig. 4 object the KIT hand holds through the trial with its own grasp pose.
OBJECT = "ice_cone"


def test_protocol_intents_name_steps_of_their_protocols() -> None:
    for name, intents in PROTOCOL_INTENTS.items():
        assert name in PROTOCOLS
        for step, action in intents.items():
            assert 0 <= step < len(PROTOCOLS[name]) and action in INTENT_ACTIONS


@pytest.fixture(scope="module")
def trial() -> dict:
    s = Session(OBJECT, hand="kit_soft")
    assert s.controller_spec.name == "grasp_phases"
    s.apply(parse_command("scenario", {"protocol": "kit_trial"}))
    events: list[dict] = []
    phases: list[str] = []
    heights: dict[str, float] = {}
    for _ in range(30000):  # 30 s at 1 kHz; the protocol takes ~20 s
        s.tick()
        # the controller's telemetry of this tick, which state.controller.telemetry carries
        # (server/state_builder.py), without building the whole state (a third of a tick)
        ph = str(s._telemetry["phase"])
        if not phases or phases[-1] != ph:
            phases.append(ph)
        for e in s.pop_events():
            events.append(e)
            if e["type"] == "phase":
                heights[f"{len(heights)}:{e['segment']}"] = s.plant.object_status().height
        if s.plant.segment_active is None and not s._protocol and s.time > 1.0:
            break
    return {"session": s, "events": events, "phases": phases, "heights": heights}


def test_kit_trial_runs_its_segments_and_sends_its_intents(trial) -> None:
    ev = trial["events"]
    segs = [seg for seg, _ in PROTOCOLS["kit_trial"]]
    distinct = [seg for i, seg in enumerate(segs) if i == 0 or seg != segs[i - 1]]
    assert [e["segment"] for e in ev if e["type"] == "phase"] == [*distinct, None]
    intents = [(e["t"], e["action"]) for e in ev if e["type"] == "intent"]
    assert [a for _, a in intents] == ["close", "release", "open"]
    starts = [e["t"] for e in ev if e["type"] == "phase"]
    # each intent goes out as its step starts: the first hold, the place, the second hold
    t_place = next(e["t"] for e in ev if e["type"] == "phase" and e["segment"] == "place")
    assert intents[0][0] == starts[1] and intents[1][0] == t_place
    assert intents[0][0] < intents[1][0] < intents[2][0] < starts[-1]


def test_kit_trial_grasp_phases_progress_and_the_object_is_lifted(trial) -> None:
    phases = trial["phases"]
    order = ["reach_close", "load", "unload", "open"]
    assert [p for p in phases if p in order] == order, phases
    h = trial["heights"]
    lifted = [v for k, v in h.items() if k.split(":")[1] in ("slide", "rotate")]
    assert lifted and min(lifted) > 0.1, h  # carried 15 cm up through the disturbance
    assert trial["session"].plant.object_status().height < 0.02  # put back down, hand open


def test_protocol_intents_skip_a_controller_that_reads_none() -> None:
    """The SoftHand's teleimpedance controller reads EMG only: ``kit_trial`` still moves the
    arm through its steps, and sends it no intent."""
    s = Session("mug")
    assert "intent" not in s.controller_spec.inputs
    s.apply(parse_command("scenario", {"protocol": "kit_trial"}))
    events: list[dict] = []
    while s._protocol_index < 2 and s.time < 5.0:  # past the step that carries ``close``
        s.tick()
        events += s.pop_events()
    assert s._protocol_index == 2 and s._intent is None
    assert [e["segment"] for e in events if e["type"] == "phase"][:2] == ["approach", "hold"]
    assert not [e for e in events if e["type"] == "intent"]


def test_one_click_pick_lifts_the_mug_under_grasp_phases() -> None:
    """The console's one-click pick (``web_ui/pick_and_lift.py``) on the KIT hand: the
    ``lift_and_hold`` protocol and, as its hold starts, the close the controller declares
    (``ControllerSpec.grip``: intent ``close``); the 350 g mug is lifted and still held at the
    end, without damage (the opposed thumb, docs/kit_hand.md "The thumb's opposition")."""
    from controllers.registry import get_controller

    grip = get_controller("grasp_phases").grip
    assert grip is not None and grip.close_intent == "close" and not grip.close_emg
    s = Session("mug", hand="kit_soft")
    s.apply(parse_command("scenario", {"protocol": "lift_and_hold"}))
    segments: list[str | None] = []
    lifted = False
    for _ in range(15000):  # 15 s at 1 kHz; the protocol takes ~7 s
        s.tick()
        for e in s.pop_events():
            if e["type"] == "phase":
                segments.append(e["segment"])
                if e["segment"] == "hold":
                    s.apply(parse_command("intent", {"action": grip.close_intent}))
            lifted |= e["type"] == "object_lifted"
        if segments and segments[-1] is None:
            break
    assert segments == ["approach", "hold", "lift", None]
    st = s.plant.object_status()
    assert lifted and st.lifted and not st.dropped and not st.damaged, st
    assert st.height > 0.1  # the lift's 15 cm, less the arm's sag under the mug
