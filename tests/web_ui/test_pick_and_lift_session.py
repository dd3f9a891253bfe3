"""The console's default one-click pick (web_ui/pick_and_lift.py, the browser button's path)
against the real engine session (``server.session.Session``: teleimpedance controller +
MuJoCo plant), in-process: the egg is lifted >= 10 cm and held 3 s without ``object_damaged``,
at the Scenario panel's default grip and at the hand's recommended one
(``info.hand.grasp_grips``, used by a pick started without a grip), and the mug still lifts. The EMG panel stand-in sends what ``EmgPanel.send_emg`` sends (the
sliders as a synthetic ``emg`` command); the engine's state and events reach the script as the
console's render thread passes them (docs/console.md, "Pick and lift"). Per controller
(``info.controller.grip``): the slip reflex lifts the tape block in every mode, the IH2's
position controller and the KIT hand's max_force baseline and grasp_phases controller lift the mug by intent."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np
import pytest
from panel_stand_ins import Slider

from controllers.registry import get_controller
from server.session import Session
from web_ui.pick_and_lift import DEFAULT_GRIP, PICK_FDS, RUN_TIMEOUT_S, PickAndLift, grip_of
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


# ---------------------------------------------------------------- per-controller grips
# The pick closes and opens each controller as it declares (``info.controller.grip``,
# controllers/grip_spec.py); the state reaches the script before the click, as in the console.


class _RecordingSender(_Sender):
    """:class:`_Sender` that also keeps every command it applied (name, payload)."""

    def __init__(self, session: Session) -> None:
        super().__init__(session)
        self.sent: list[tuple[str, dict[str, Any]]] = []

    def send(self, name: str, payload: dict[str, Any]) -> bool:
        self.sent.append((name, dict(payload)))
        return super().send(name, payload)


def _controller_pick(obj: str, hand: str, controller: str, mode: str | None = None) -> dict:
    """One one-click pick of `obj` by `hand` under `controller` (in `mode`) at the default
    grip, with the controller's declaration in the script's info; result, events, the last
    state and the commands the script sent."""
    s = Session(obj, seed=1, hand=hand, controller=controller)
    if mode is not None:
        s.apply(parse_command("controller", {"mode": mode}))
    for _ in range(STATE_EVERY):
        s.tick()
    sender = _RecordingSender(s)
    script = PickAndLift(_Emg(s), sender, clock=lambda: s.time)  # type: ignore[arg-type]
    info = {"hand": s.hand.as_dict(), "model": {"object": obj}}
    script.apply_info({**info, "controller": s.controller_spec.as_dict()})
    script.on_state(s.snapshot())
    script.start()
    events: list[dict[str, Any]] = []
    state: dict[str, Any] = {}
    for k in range(int(PICK_S / s.control_dt)):
        s.tick()
        for ev in s.pop_events():
            events.append(ev)
            script.on_event(ev)
        if k % STATE_EVERY == 0:
            state = s.snapshot()
            script.on_state(state)
            if script.result is not None:
                break
    return {"result": script.result, "events": events, "state": state, "sent": sender.sent,
            "grip": script.grip, "session": s}  # fmt: skip


# The grip declaration is the same for every mode: the pick is run with no reflex (I_FF
# alone must be enough) and with the impedance reflex (the one with the most state); the
# experiment holds the block under all four modes (fig8_all_reflexes_hold_tape_block).
@pytest.mark.parametrize("mode", ["baseline", "impedance"])
def test_the_pick_lifts_the_block_under_slip_reflex(mode: str) -> None:
    """Opened by mode ``open`` (I_FF cannot be negative), closed with FDS = EDC = 2.5 g in the
    operator's mode: I_FF ~1.05 A at the default grip (teleimpedance's FDS = g, EDC 0 left
    I_FF at 0.22 A and the hand half-closed on the approach)."""
    run = _controller_pick("block_tape", "softhand", "slip_reflex", mode)
    r = run["result"]
    assert r is not None and r.ok, r
    st = run["state"]
    assert st["object"]["lifted"] and st["object"]["height"] >= MIN_HEIGHT
    assert st["controller"]["mode"] == mode  # the operator's mode is back
    modes = [p["mode"] for name, p in run["sent"] if name == "controller"]
    assert modes == ["open", mode]
    g = run["grip"]
    assert st["emg"]["slider"] == [pytest.approx(2.5 * g), pytest.approx(2.5 * g)]
    assert 0.9 < st["controller"]["telemetry"]["i_ff"] < 1.3  # ~1.05 A (docs/controllers.md)


@pytest.mark.parametrize(
    ("hand", "controller"),
    [
        ("ih2", "position"),
        ("ih2", "ih2_force_slip"),
        ("kit_soft", "max_force"),
        ("kit_soft", "grasp_phases"),
    ],
)
def test_the_pick_lifts_the_mug_by_intent(hand: str, controller: str) -> None:
    run = _controller_pick("mug", hand, controller)
    r = run["result"]
    assert r is not None and r.ok, r
    assert run["state"]["object"]["height"] >= MIN_HEIGHT
    intents = [(e["action"], e["grasp"]) for e in run["events"] if e["type"] == "intent"]
    grasp = "power" if controller in ("position", "ih2_force_slip") else None
    assert intents == [("open", None), ("close", grasp)]
    assert all(p["fds"] == 0.0 for name, p in run["sent"] if name == "emg")


#: The IH2 must still hold the mug this long after ``lift_and_hold`` ends [s] (issue 16).
IH2_AFTER_S = 5.0
#: ... with its axis turning by less than this over that time [rad] (before the fix it tilted
#: 0.13 -> 0.22 rad in the first second and the grasp collapsed; docs/ih2.md).
IH2_TILT_DRIFT = 0.05
#: ... and the thumb's tip pressing on it with at least this normal force [N] (before the fix
#: the thumb pressed the mug's rim with its middle phalanx only, its tip carried 0 N).
IH2_THUMB_TIP_N = 1.0


def _mug_tilt(s: Session) -> float:
    """Angle [rad] between the mug's axis (its body z) and the world vertical."""
    z = s.plant.data.body("object").xmat.reshape(3, 3)[:, 2]
    return float(np.arccos(np.clip(z[2], -1.0, 1.0)))


def _normal_force(s: Session, geom: str) -> float:
    """Sum of the normal forces [N] of `geom`'s contacts with the object's geoms now."""
    m, d = s.plant.model, s.plant.data
    g = m.geom(geom).id
    obj = m.body("object").id
    f6 = np.zeros(6)
    total = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        pair = {int(c.geom1), int(c.geom2)}
        other = (pair - {g}).pop() if g in pair and len(pair) == 2 else None
        if other is not None and m.geom_bodyid[other] == obj:
            mujoco.mj_contactForce(m, d, i, f6)
            total += abs(float(f6[0]))
    return total


@pytest.mark.parametrize("controller", ["position", "ih2_force_slip"])
def test_the_ih2_still_holds_the_mug_5_s_after_the_protocol(controller: str) -> None:
    """The console's pick, then the session runs on with no command until the protocol has
    ended (no arm segment left) and :data:`IH2_AFTER_S` more: the mug is still lifted, it has
    not tilted further and the thumb's tip is on it (the opposed thumb, docs/ih2.md)."""
    run = _controller_pick("mug", "ih2", controller)
    r = run["result"]
    assert r is not None and r.ok, r
    s: Session = run["session"]
    limit = s.time + PICK_S
    while s.plant.segment_active is not None and s.time < limit:
        s.tick()
    assert s.plant.segment_active is None, "lift_and_hold did not end"
    end, tilt0 = s.time, _mug_tilt(s)
    while s.time < end + IH2_AFTER_S:
        s.tick()
    st = s.snapshot()["object"]
    assert st["lifted"] and st["height"] >= MIN_HEIGHT, (controller, s.time, st)
    assert abs(_mug_tilt(s) - tilt0) < IH2_TILT_DRIFT, (controller, tilt0, _mug_tilt(s))
    assert _normal_force(s, "thumb_tip_g") >= IH2_THUMB_TIP_N, controller


def test_the_script_reads_the_grip_from_info_and_falls_back_to_fds_g() -> None:
    ctl = get_controller("slip_reflex").as_dict()
    g = grip_of({"controller": ctl})
    assert (g.open_mode, g.default_mode) == ("open", "impedance")
    assert g.close(0.2) == {"fds": pytest.approx(0.5), "edc": pytest.approx(0.5)}
    assert g.close(0.6) == {"fds": 1.0, "edc": 1.0} and g.open() == {"fds": 0.0, "edc": 0.0}
    assert DEFAULT_GRIP.close(0.2) == {"fds": 0.2, "edc": 0.0}  # today's FDS = g
    assert DEFAULT_GRIP.open() == {"fds": 0.0, "edc": 0.5}
    assert grip_of({}) == DEFAULT_GRIP  # an engine without info.controller.grip
    for bad in ({"fds": float("nan")}, {"fds": 11.0}, {"fds": "1"}, [1.0]):
        assert grip_of({"controller": {**ctl, "grip": {**ctl["grip"], "close_emg": bad}}}) == (
            DEFAULT_GRIP
        )


def test_a_pick_that_fails_before_closing_gives_the_operators_mode_back() -> None:
    """The slip reflex opened by mode ``open``; the pick times out on the approach (its clock
    jumps past RUN_TIMEOUT_S): the operator's mode ``pose`` is back."""
    s = Session("block_tape", seed=1, hand="softhand", controller="slip_reflex")
    s.apply(parse_command("controller", {"mode": "pose"}))
    for _ in range(STATE_EVERY):
        s.tick()
    jump = [0.0]
    sender = _RecordingSender(s)
    script = PickAndLift(_Emg(s), sender, clock=lambda: s.time + jump[0])  # type: ignore[arg-type]
    script.apply_info({"hand": s.hand.as_dict(), "controller": s.controller_spec.as_dict()})
    script.on_state(s.snapshot())
    script.start()
    for k in range(int(PICK_S / s.control_dt)):
        s.tick()
        for ev in s.pop_events():
            script.on_event(ev)
        if k % STATE_EVERY == 0:
            script.on_state(s.snapshot())
            if script.stage == "approach":
                break
    assert script.stage == "approach" and s.snapshot()["controller"]["mode"] == "open"
    jump[0] = RUN_TIMEOUT_S + 1.0
    script.on_state(s.snapshot())
    assert script.result is not None and "timed out" in script.result.reason
    s.tick()
    assert s.snapshot()["controller"]["mode"] == "pose"
    assert [p["mode"] for n, p in sender.sent if n == "controller"] == ["open", "pose"]
