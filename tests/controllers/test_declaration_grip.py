"""The grip declaration (``controllers/grip_spec.py``, ``ControllerSpec.grip``): every registered
controller declares how an operator closes it at grip g and opens it, a declaration that does
not fit its controller is refused at registration naming the field, the default of a
controller that declares none is today's FDS = g, and the activations follow the declared
gains (clipped to [0, 1])."""

from __future__ import annotations

import math
from typing import Any

import pytest

from controllers.declaration import ControllerSpec, DeclarationError, IntentSpec
from controllers.errors import ParameterError
from controllers.grip_spec import GripSpec
from controllers.registry import controller_names, get_controller
from controllers.synergy import SynergyParams, stiffness_synergy


def _spec(grip: GripSpec | None, inputs=("emg:fds", "emg:edc"), intents=()) -> ControllerSpec:
    """A declaration like a registered one's, with `grip`, `inputs` and `intents`."""
    base = get_controller("teleimpedance")
    return ControllerSpec(
        name="lab", description="", modes=("run", "open"), default_mode="run", params=(),
        inputs=inputs, sensors=(), telemetry=(), safe_action="", motors=(1, 1),
        build=base.build, intents=intents, grip=grip,
    )  # fmt: skip


@pytest.mark.parametrize("name", controller_names())
def test_every_registered_controller_declares_a_grip_that_fits_it(name: str) -> None:
    spec = get_controller(name)
    assert spec.grip is not None, f"{name} declares no grip"
    d = spec.as_dict()["grip"]
    assert set(d["close_emg"]) | set(d["open_emg"]) <= set(spec.emg_channels)
    declared = {it.action for it in spec.intents}
    for key in ("close_intent", "open_intent"):
        assert d[key] is None or d[key] in (declared or {"open", "close", "hold", "release"})
    assert d["open_mode"] is None or d["open_mode"] in spec.modes
    assert d["close_intent"] is not None or any(v > 0 for v in d["close_emg"].values())
    assert d["doc"]


def test_teleimpedance_closes_with_fds_g_as_before() -> None:
    g = get_controller("teleimpedance").grip_spec
    assert g.close_activations(0.2, ("fds", "edc")) == {"fds": 0.2, "edc": 0.0}
    assert g.open_activations(("fds", "edc")) == {"fds": 0.0, "edc": 0.5}


@pytest.mark.parametrize("g", [0.1, 0.2, 0.3, 0.4, 0.7])
def test_the_slip_reflex_grip_sets_the_feed_forward_current_it_documents(g: float) -> None:
    """I_FF = i_ff_emg_max clip(K_s(FDS + EDC), 0, 1) (001 eq 5) with FDS = EDC = min(2.5 g, 1)."""
    spec = get_controller("slip_reflex")
    act = spec.grip_spec.close_activations(g, spec.emg_channels)
    assert act["fds"] == act["edc"] == pytest.approx(min(2.5 * g, 1.0))
    k_s = stiffness_synergy(act["fds"], act["edc"], SynergyParams())
    i_ff = 2.0 * min(max(k_s, 0.0), 1.0)  # i_ff_emg_max 2.0 A (slip_reflex_params)
    expected = 2.0 * SynergyParams().a_k * math.tanh(SynergyParams().b_k * min(2.5 * g, 1.0))
    assert i_ff == pytest.approx(expected)
    if g == 0.2:
        assert i_ff == pytest.approx(1.05, abs=0.01)  # the doc's 1.05 A at g = 0.2
    assert spec.grip_spec.open_mode == "open"


def test_intent_controllers_close_and_open_by_intent() -> None:
    for name in ("grasp_phases", "max_force", "ih2_force_slip", "position"):
        g = get_controller(name).grip_spec
        assert (g.close_intent, g.open_intent) == ("close", "open"), name
        assert g.close_activations(0.5, ("fds", "edc")) == {"fds": 0.0, "edc": 0.0}


def test_a_controller_without_a_grip_gets_the_default() -> None:
    emg = _spec(None).as_dict()["grip"]
    assert emg["close_emg"] == {"fds": 1.0} and emg["open_emg"] == {"edc": 0.5}
    assert emg["close_intent"] is None and emg["open_mode"] is None
    intents = (IntentSpec("close", "go", ""), IntentSpec("release", "stop", ""))
    it = _spec(None, inputs=("intent",), intents=intents).as_dict()["grip"]
    assert it["close_emg"] == {} and it["close_intent"] == "close"
    assert it["open_intent"] == "release"


BAD: list[tuple[dict[str, Any], str, str]] = [
    ({"close_emg": (("emg", 1.0),)}, "grip.close_emg.emg", "channel the controller reads"),
    ({"close_emg": (("fds", math.nan),)}, "grip.close_emg.fds", "finite in [0, 10]"),
    ({"close_emg": (("fds", 11.0),)}, "grip.close_emg.fds", "finite in [0, 10]"),
    ({"close_emg": (("fds", 1.0), ("fds", 2.0))}, "grip.close_emg", "distinct"),
    ({"open_emg": (("edc", 1.5),)}, "grip.open_emg.edc", "finite in [0, 1]"),
    ({"open_emg": (("edc", True),)}, "grip.open_emg.edc", "finite in [0, 1]"),
    ({"close_intent": "close"}, "grip.close_intent", "reads no intent"),
    ({"grasp": "power"}, "grip.grasp", "close_intent"),
    ({"open_mode": "relax"}, "grip.open_mode", "['run', 'open']"),
    ({"close_emg": (("fds", 0.0),)}, "grip.close_emg", "no way to close"),
]


@pytest.mark.parametrize(("fields", "field", "reason"), BAD, ids=[b[1] for b in BAD])
def test_a_bad_grip_is_refused_at_registration_naming_the_field(
    fields: dict[str, Any], field: str, reason: str
) -> None:
    with pytest.raises(DeclarationError) as exc:
        _spec(GripSpec(**fields))
    assert exc.value.field == field
    assert reason in exc.value.reason and "controller lab" in exc.value.reason
    assert isinstance(exc.value, ParameterError)


def test_an_intent_the_controller_does_not_declare_is_refused() -> None:
    intents = (IntentSpec("close", "go", ""),)
    with pytest.raises(DeclarationError) as exc:
        _spec(GripSpec((), (), "close", None, "open"), inputs=("intent",), intents=intents)
    assert exc.value.field == "grip.open_intent" and "['close']" in exc.value.reason


def test_activations_are_clipped_to_the_unit_range() -> None:
    g = GripSpec(close_emg=(("fds", 4.0), ("edc", 0.5)))
    assert g.close_activations(0.5, ("fds", "edc", "x")) == {"fds": 1.0, "edc": 0.25, "x": 0.0}
    assert g.close_activations(0.0, ("fds",)) == {"fds": 0.0}
