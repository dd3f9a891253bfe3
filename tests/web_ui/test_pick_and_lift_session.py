"""The console's default one-click pick (web_ui/pick_and_lift.py, the browser button's path)
against the real engine session (``server.session.Session``: teleimpedance controller +
MuJoCo plant), in-process: the egg is lifted >= 10 cm and held 3 s without ``object_damaged``,
at the Scenario panel's default grip and at the hand's recommended one
(``info.hand.grasp_grips``, used by a pick started without a grip), and the mug still lifts. The EMG panel stand-in sends what ``EmgPanel.send_emg`` sends (the
sliders as a synthetic ``emg`` command); the engine's state and events reach the script as the
console's render thread passes them (docs/console.md, "Pick and lift")."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest
from panel_stand_ins import Slider

from server.session import Session
from web_ui.pick_and_lift import PICK_FDS, PickAndLift
from wire.commands import parse_command

#: The lift must raise the object at least this far above its rest height [m] (issue 18).
MIN_HEIGHT = 0.10
#: ... and hold it this long after the pick reported success [s] (issue 18).
HOLD_S = 3.0
#: Longest simulated pick (opening ~0.5 s + the ~7 s protocol, with margin) [s].
PICK_S = 12.0
#: The console passes a state to the script every this many control ticks (the state rate).
STATE_EVERY = 10


class _Emg:
    """The EMG panel's sliders; ``send_emg`` applies them as ``EmgPanel.send_emg`` sends them."""

    def __init__(self, session: Session) -> None:
        self._s = session
        self.cc_mode = SimpleNamespace(value=False)
        self.fds, self.edc = Slider(0.0), Slider(0.0)

    def send_emg(self) -> None:
        payload = {"fds": self.fds.value, "edc": self.edc.value, "source": "synthetic"}
        self._s.apply(parse_command("emg", payload))


class _Sender:
    """Applies each command to the session (what the engine does with ``cmd/<name>``)."""

    last_reason = ""

    def __init__(self, session: Session) -> None:
        self._s = session
        self.notes: list[tuple[str, str, str]] = []

    def send(self, name: str, payload: dict[str, Any]) -> bool:
        self._s.apply(parse_command(name, payload))
        return True

    def notify(self, title: str, body: str, level: str = "info") -> None:
        self.notes.append((title, body, level))


def _default_pick(obj: str, grip: float | None = PICK_FDS) -> dict[str, Any]:
    """One one-click pick of `obj` at `grip` (:data:`PICK_FDS`: the Scenario panel's default;
    None: the hand's recommended grip from ``info.hand.grasp_grips``), then :data:`HOLD_S`
    more; the script's result, the events and the states."""
    s = Session(obj, seed=1)
    sender = _Sender(s)
    script = PickAndLift(_Emg(s), sender, clock=lambda: s.time)  # type: ignore[arg-type]
    script.apply_info({"hand": s.hand.as_dict(), "model": {"object": s.object_name}})
    script.start(grip)
    events: list[dict[str, Any]] = []
    held: list[dict[str, Any]] = []
    done_at = None
    for k in range(int((PICK_S + HOLD_S) / s.control_dt)):
        s.tick()
        for ev in s.pop_events():
            events.append(ev)
            script.on_event(ev)
        if k % STATE_EVERY:
            continue
        state = s.snapshot()
        script.on_state(state)
        if script.result is not None and done_at is None:
            done_at = s.time
        if done_at is not None:
            held.append(state["object"])
            if s.time - done_at >= HOLD_S:
                break
    return {"result": script.result, "events": events, "held": held, "session": s,
            "requested": grip, "grip": script.grip}  # fmt: skip


@pytest.fixture(scope="module", params=[PICK_FDS, None], ids=["default_grip", "recommended"])
def egg(request) -> dict[str, Any]:
    return _default_pick("egg", request.param)


def test_the_default_pick_lifts_the_egg_and_holds_it_without_damage(egg):
    recommended = egg["session"].hand.grasp_grips["egg"]  # info.hand.grasp_grips
    assert egg["grip"] == (recommended if egg["requested"] is None else PICK_FDS)
    r = egg["result"]
    assert r is not None and r.ok, r
    kinds = [e["type"] for e in egg["events"]]
    assert "object_lifted" in kinds
    assert "object_damaged" not in kinds and "object_dropped" not in kinds
    held = egg["held"]
    assert held[-1]["height"] - held[0]["height"] == pytest.approx(0.0, abs=0.02)
    assert all(o["height"] >= MIN_HEIGHT and o["lifted"] and not o["damaged"] for o in held)
    fragility = egg["session"].plant.monitor.spec.fragility
    assert 0.0 < held[-1]["peak_grip_force"] < fragility  # the 5 ms low-passed peak (003 §V)


def test_the_default_pick_still_lifts_the_mug():
    mug = _default_pick("mug")
    r = mug["result"]
    assert r is not None and r.ok, r
    assert all(o["height"] >= MIN_HEIGHT and o["lifted"] for o in mug["held"])
