"""The ``friction`` protocol (slide to estimate friction, 000 §III-B1) through a real session:
``touch`` -> ``hold`` -> ``slide`` -> ``twist`` on a bar, the session runs the friction
estimator (controllers/friction_estimation.py) on its own control frames during the drag (mu_T)
and the twist (mu_R) and emits ``friction_estimate`` against the model's mu of the bar's
surface.

Tolerance: the friction-estimation experiment (docs/experiments/friction-estimation/) gets
mu_T within 0.0022 of the model on fixed blocks; here the bar is free on the table and the
sandpaper's texture makes the drag stick-slip, so its first breakaway peak overshoots the
sliding mu a little (measured: +0.010 sandpaper, +0.002 smooth); we claim |mu_T - mu| <= 0.05,
the brief's bound, which still separates every pair of library surfaces (mu 0.35 ... 1.0,
sim/objects.py SURFACES, nearest pair 0.1 apart).

mu_R: the twist turns the pressed tip about the contact normal; MuJoCo's elliptic cone lowers
the torsion limit by the tangential load the twist carries, so the estimate sits a little
below the model's 5 mm (measured -0.03 mm smooth, -0.01 mm sandpaper; the fixed blocks'
twist of the friction-estimation experiment -1.7 ... -4.9 %): we claim the experiment's range
-8 ... +2 %.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from server.friction_run import NO_FT
from server.session import Session
from sim.hands.ih2 import SKIN_FRICTION as IH2_SKIN
from sim.objects import SURFACES, get_object
from wire.commands import PROTOCOLS, CommandError, parse_command
from wire.messages import validate_message

TOLERANCE = 0.05  # [-] |mu_T - mu_true|, see the module docstring
MU_R_RANGE = (-0.08, 0.02)  # relative mu_R error, see the module docstring
#: [s] of simulation: touch <= 6 s, hold 1 s, press 0.8 s, drag 1.6 s, twist 1.8 s
MAX_SECONDS = 18.0


def run_friction(s: Session) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Start the protocol and tick until the estimate arrives; (estimate events, phases)."""
    s.apply(parse_command("scenario", {"protocol": "friction"}))
    period = s.plant.config.control_period
    found: list[dict[str, Any]] = []
    phases: list[dict[str, Any]] = []
    for _ in range(round(MAX_SECONDS / period)):
        s.tick()
        for e in s.pop_events():
            if e["type"] == "friction_estimate":
                found.append(e)
            elif e["type"] == "phase":
                phases.append(e)
        if found:
            break
    return found, phases


@pytest.fixture(scope="module")
def sessions() -> dict[str, tuple[Session, list[dict[str, Any]], list[dict[str, Any]]]]:
    out = {}
    for obj in ("bar_sandpaper", "bar_smooth"):
        s = Session(obj, seed=0)
        assert s.friction is None
        assert s.snapshot()["friction"] is None
        found, phases = run_friction(s)
        out[obj] = (s, found, phases)
    return out


def test_the_protocol_is_the_slide_protocol_then_a_twist() -> None:
    assert PROTOCOLS["friction"][:3] == PROTOCOLS["slide"]
    assert [seg for seg, _ in PROTOCOLS["friction"]] == ["touch", "hold", "slide", "twist"]


@pytest.mark.parametrize("obj", ["bar_sandpaper", "bar_smooth"])
def test_the_estimate_matches_the_models_friction(sessions, obj: str) -> None:
    s, found, phases = sessions[obj]
    assert len(found) == 1, [p["segment"] for p in phases]
    ev = found[0]
    validate_message("events", ev)
    surface = get_object(obj).surface
    mu = SURFACES[surface].friction
    assert (ev["object"], ev["surface"], ev["mu_true"]) == (obj, surface, pytest.approx(mu))
    assert ev["reason"] is None
    assert ev["fingers"] == ["middle"]  # touch lowers the middle tip onto the bar
    assert ev["samples"] >= 500  # the 600 ms window at 1 kHz, nearly all over 1 N
    assert abs(ev["mu_t"] - mu) <= TOLERANCE, ev
    assert ev["error"] == pytest.approx(ev["mu_t"] - mu, abs=1e-4)
    # the twist gives mu_R against the model's torsional coefficient
    mu_r = s.plant.model.geom_friction[s.plant.model.geom("object_g0").id][1]
    assert ev["mu_r_true"] == pytest.approx(mu_r)
    assert ev["rotational"] is True
    lo, hi = MU_R_RANGE
    assert lo <= ev["mu_r"] / mu_r - 1.0 <= hi, ev
    assert ev["error_mu_r"] == pytest.approx(ev["mu_r"] - mu_r, abs=1e-6)
    assert [p["segment"] for p in phases] == ["touch", "hold", "slide", "twist", None]
    assert ev["t"] == phases[-1]["t"]  # emitted at the protocol's end


@pytest.mark.parametrize("obj", ["bar_sandpaper", "bar_smooth"])
def test_the_state_carries_the_last_estimate_until_reset(sessions, obj: str) -> None:
    s, found, _ = sessions[obj]
    snap = s.snapshot()
    validate_message("state", snap)
    assert snap["friction"] == {
        k: v for k, v in found[0].items() if k not in ("schema", "type", "t")
    }


def test_the_estimates_separate_the_surfaces(sessions) -> None:
    sand = sessions["bar_sandpaper"][0].friction
    smooth = sessions["bar_smooth"][0].friction
    assert sand is not None and smooth is not None
    assert sand["mu_t"] > smooth["mu_t"] + 0.3  # 1.0 vs 0.45


def test_reset_and_scene_change_clear_the_estimate(sessions) -> None:
    s, _, _ = sessions["bar_smooth"]
    s.reset("test")
    assert s.friction is None and s.snapshot()["friction"] is None
    s2, _, _ = sessions["bar_sandpaper"]
    s2.apply(parse_command("scenario", {"object": "bar_smooth"}))
    assert s2.friction is None and s2.snapshot()["friction"] is None


def test_another_arm_command_drops_the_run_without_an_estimate() -> None:
    s = Session("bar_smooth", seed=0)
    s.apply(parse_command("scenario", {"protocol": "friction"}))
    for _ in range(50):
        s.tick()
    assert s.friction_run is not None
    s.apply(parse_command("arm", {"segment": "hold", "params": {"duration": 0.05}}))
    for _ in range(100):
        s.tick()
    assert s.friction_run is None and s.friction is None
    assert not [e for e in s.pop_events() if e["type"] == "friction_estimate"]


def test_a_hand_without_fingertip_ft_gets_a_reason() -> None:
    s = Session("bar_smooth", seed=0, hand="ih2")
    s.apply(parse_command("scenario", {"protocol": "friction"}))
    ev = [e for e in s.pop_events() if e["type"] == "friction_estimate"]
    assert len(ev) == 1
    validate_message("events", ev[0])
    assert ev[0]["reason"] == NO_FT
    assert ev[0]["mu_t"] is None and ev[0]["error"] is None and ev[0]["fingers"] == []
    assert ev[0]["mu_r"] is None and ev[0]["error_mu_r"] is None
    # the IH2's glove (skin pairs at max(skin, surface)) is what its contacts use
    assert math.isclose(ev[0]["mu_true"], max(IH2_SKIN, SURFACES["smooth"].friction))
    assert s.protocol_name == "none" and s.plant.segment_active is None
    assert s.snapshot()["friction"]["reason"] == NO_FT


def test_an_empty_table_is_refused_and_nothing_runs() -> None:
    s = Session(None, seed=0)
    with pytest.raises(CommandError, match="the scene has no object"):
        s.apply(parse_command("scenario", {"protocol": "friction"}))
    assert s.protocol_name == "none" and s.friction_run is None
    for _ in range(20):
        s.tick()
    assert s.plant.segment_active is None and s.friction is None


def test_the_slip_reflex_takes_the_estimated_mu_t_and_mu_r() -> None:
    s = Session("bar_smooth", seed=0, controller="slip_reflex")
    before, before_r = s.controller_params["mu_t"], s.controller_params["mu_r"]
    found, _ = run_friction(s)
    assert len(found) == 1 and found[0]["reason"] is None and found[0]["rotational"] is True
    mu, mu_r = found[0]["mu_t"], found[0]["mu_r"]
    assert abs(mu - before) > 0.05  # the default (wood 0.55) differs from smooth's 0.45
    assert mu_r != pytest.approx(before_r, rel=1e-3)  # the twist's estimate, not the default
    for name, value in (("mu_t", mu), ("mu_r", mu_r)):
        assert s.controller_params[name] == pytest.approx(value)
        assert s.snapshot()["controller"]["params"][name] == pytest.approx(value)
    s.tick()
    tel = s.controller.telemetry()  # the slippage index uses them
    assert tel["mu_t"] == pytest.approx(mu) and tel["mu_r"] == pytest.approx(mu_r)
