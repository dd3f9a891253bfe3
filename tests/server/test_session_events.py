"""Session behaviour that only shows over a whole scenario, run once per module: the
``pick_and_place`` protocol (its segments, the home/place/retreat moves), the grasp outcome
events (``object_lifted``, ``object_dropped``), ground-truth ``slip``/``slip_end``, and the
physical effect of the EMG-noise, mass, friction and haptics-off commands."""

from __future__ import annotations

import numpy as np
import pytest

from server.session import Session
from sim.segments import HOME_POSITION
from sim.watchers import SLIP_SPEED
from wire.commands import PROTOCOLS, parse_command


def cmd(name: str, **payload):
    return parse_command(name, payload)


@pytest.fixture(scope="module")
def pick_and_place() -> dict:
    """Stiff mode; close (FDS 0.9, EDC 0.3) when the first hold starts, open at retreat."""
    s = Session("mug")
    s.apply(cmd("controller", mode="stiff"))
    s.apply(cmd("scenario", protocol="pick_and_place"))
    events: list[dict] = []
    heights: dict[str, float] = {}
    rest, close, open_ = (cmd("emg", fds=f, edc=e) for f, e in ((0, 0), (0.9, 0.3), (0, 0.9)))
    emg = rest  # one parsed command object per level (commands are immutable)
    for _ in range(16000):
        s.apply(emg)
        s.tick()
        for e in s.pop_events():
            events.append(e)
            if e["type"] == "phase":
                heights[f"{len(heights)}:{e['segment']}"] = s.snapshot()["object"]["height"]
                if e["segment"] == "hold" and emg is rest:
                    emg = close
                elif e["segment"] == "retreat":
                    emg = open_
        if s.plant.segment_active is None and not s._protocol and s.time > 1.0:
            break
    return {"session": s, "events": events, "heights": heights}


def test_pick_and_place_runs_its_segments_in_order(pick_and_place) -> None:
    phases = [e["segment"] for e in pick_and_place["events"] if e["type"] == "phase"]
    assert phases == [seg for seg, _ in PROTOCOLS["pick_and_place"]] + [None]
    assert {e["protocol"] for e in pick_and_place["events"] if e["type"] == "phase"} == {
        "pick_and_place"
    }
    h = pick_and_place["heights"]
    # lifted 15 cm by the end of lift (start of the second hold), back down after place
    assert h["3:hold"] == pytest.approx(0.15, abs=0.02)
    assert abs(h["5:hold"]) < 0.01
    s = pick_and_place["session"]
    assert s.snapshot()["arm"] == {"segment": None, "protocol": "pick_and_place"}
    tcp = s.plant.read_sensors().tcp_pos
    assert tcp[2] > s.plant.object_status().height + 0.09  # retreated 10 cm above


def test_grasp_outcome_and_slip_events(pick_and_place) -> None:
    ev = pick_and_place["events"]
    kinds = [e["type"] for e in ev]
    assert kinds.count("object_lifted") == 1 and kinds.count("object_dropped") == 1
    t_lift = next(e["t"] for e in ev if e["type"] == "object_lifted")
    t_phase = {e["segment"]: e["t"] for e in ev if e["type"] == "phase" and e["segment"]}
    assert t_phase["lift"] < t_lift < t_phase["place"]
    assert next(e["t"] for e in ev if e["type"] == "object_dropped") > t_phase["retreat"]
    slips = [e for e in ev if e["type"] in ("slip", "slip_end")]
    assert slips and [e["type"] for e in slips][::2] == ["slip"] * ((len(slips) + 1) // 2)
    for e in slips:
        if e["type"] == "slip":
            assert e["speed"] > SLIP_SPEED and e["grip_force"] > 1.0


def test_home_segment_returns_to_home() -> None:
    s = Session("mug")
    s.apply(cmd("arm", segment="approach", params={"duration": 0.5}))
    for _ in range(600):
        s.tick()
    assert np.linalg.norm(s.plant.read_sensors().tcp_pos - HOME_POSITION) > 0.1
    s.apply(cmd("arm", segment="home", params={"duration": 0.5}))
    for _ in range(1200):
        s.tick()
    assert s.plant.segment_active is None
    assert np.linalg.norm(s.plant.read_sensors().tcp_pos - HOME_POSITION) < 0.01


def test_emg_noise_moves_the_activations_for_its_duration() -> None:
    """std 0.2 for 0.3 s on an external 0.5/0.5 stream: the activations scatter with about
    that std (clipping to [0, 1] is rare at 2.5 sigma), then are exactly the stream again."""
    s = Session("mug", seed=1)
    s.apply(cmd("emg", fds=0.5, edc=0.5))
    s.tick()
    s.apply(cmd("disturbance", kind="emg_noise", std=0.2, duration=0.3))
    noisy = []
    for _ in range(300):
        s.apply(cmd("emg", fds=0.5, edc=0.5))
        s.tick()
        noisy.append((s.emg.last.fds, s.emg.last.edc))
    assert np.std(noisy, axis=0) == pytest.approx([0.2, 0.2], rel=0.15)
    assert np.mean(noisy) == pytest.approx(0.5, abs=0.03)
    for _ in range(5):
        s.apply(cmd("emg", fds=0.5, edc=0.5))
        s.tick()
        assert (s.emg.last.fds, s.emg.last.edc) == (0.5, 0.5)


def _table_force(s: Session) -> float:
    """Normal force of the table on the object [N] (contact forces, MuJoCo)."""
    import mujoco

    m, d = s.plant.model, s.plant.data
    obj = m.body("object").id
    total = 0.0
    f = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom[0]], m.geom_bodyid[c.geom[1]]
        if obj in (b1, b2) and 0 in (b1, b2):  # world body: the table
            mujoco.mj_contactForce(m, d, i, f)
            total += f[0]
    return total


def test_added_mass_weighs_on_the_table() -> None:
    """+0.5 kg on the resting mug: the table carries 0.5 g = 4.9 N more (within 2 %)."""
    s = Session("mug")
    for _ in range(300):
        s.tick()
    before = _table_force(s)
    s.apply(cmd("disturbance", kind="mass", add=0.5))
    for _ in range(300):
        s.tick()
    assert _table_force(s) - before == pytest.approx(0.5 * 9.81, rel=0.02)


@pytest.mark.parametrize(("mu", "slides"), [(0.05, True), (1.5, False)])
def test_friction_decides_whether_a_push_slides_the_object(mu: float, slides: bool) -> None:
    """A 2 N horizontal push on the 0.35 kg mug for 0.3 s: above mu m g (mu = 0.05: 0.17 N)
    it slides, below (mu = 1.5: 5.1 N) it stays."""
    s = Session("mug")
    for _ in range(200):
        s.tick()
    obj = s.plant.model.body("object").id
    x0 = s.plant.data.xpos[obj].copy()
    s.apply(cmd("disturbance", kind="friction", mu=mu))
    s.apply(cmd("disturbance", kind="force", magnitude=2.0, direction=[0, 1, 0], duration=0.3))
    for _ in range(400):
        s.tick()
    moved = float(np.linalg.norm(s.plant.data.xpos[obj][:2] - x0[:2]))
    assert (moved > 0.01) is slides, moved
    if not slides:
        assert moved < 0.002


def test_haptics_off_relaxes_the_cuff() -> None:
    """Pressing on a held object, then ``haptics off``: the unpowered belt relaxes to 0 N
    within the tissue's time scale, vibration and electrotactile stop."""
    s = Session("mug")
    s.apply(cmd("controller", mode="stiff"))
    s.apply(cmd("arm", segment="approach", params={"duration": 0.8}))
    for _ in range(900):
        s.apply(cmd("emg", fds=0.0, edc=0.0))
        s.tick()
    for _ in range(800):
        s.apply(cmd("emg", fds=0.9, edc=0.3))
        s.tick()
    h = s.snapshot()["haptics"]
    assert h["cuff"]["force"] > 3.0
    s.apply(cmd("controller", haptics="off"))
    for _ in range(300):
        s.apply(cmd("emg", fds=0.9, edc=0.3))
        s.tick()
    h = s.snapshot()["haptics"]
    assert h["mode"] == "off"
    assert h["cuff"]["force"] < 0.05 and h["cuff"]["current"] == 0.0
    assert h["vibro"]["volts"] == [0.0] * 4 or max(h["vibro"]["volts"]) < 1e-3
    assert h["electro"]["grade"] == 0 and h["electro"]["current"] == 0.0


def test_object_damaged_event_when_the_egg_is_crushed() -> None:
    """Stiff (K = 50) full flexion on the egg: the grip exceeds its fragility, the session
    sends ``object_damaged`` once (the flag is sticky until reset)."""
    s = Session("egg")
    s.apply(cmd("controller", mode="stiff", params={"k_stiff": 50.0}))
    s.apply(cmd("arm", segment="approach", params={"duration": 0.8}))
    rest, crush = cmd("emg", fds=0.0, edc=0.0), cmd("emg", fds=1.0, edc=0.0)
    events = []
    for i in range(2600):
        s.apply(rest if i < 900 else crush)
        s.tick()
        events += s.pop_events()
    damaged = [e for e in events if e["type"] == "object_damaged"]
    assert len(damaged) == 1 and damaged[0]["object"] == "egg"
    st = s.plant.object_status()
    assert st.damaged and st.peak_grip_force > s.plant.monitor.spec.fragility
