"""Adding a hand is one module plus one registry line: a third hand written in a temporary
module (a 3-motor regrouping of the IH2's fingers) is hosted by the session, accepted by the
command schema and described in the state, with no edit to session, engine, schema or
console code."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest

import sim.hands
from server.session import Session
from wire.commands import parse_command

MODULE = '''
"""A 3-motor test hand: thumb, index, and one cable through middle, ring and little."""

from dataclasses import replace

from sim.hands.entry import HandEntry
from sim.hands.ih2 import ih2_spec


def tri_spec():
    s = ih2_spec()
    thumb, index, middle, ring_little, _aa = s.actuation
    rest = replace(
        ring_little,
        name="rest_fe",
        coefficients={**middle.coefficients, **ring_little.coefficients},
        motor=replace(ring_little.motor, range=(0.0, 3 * middle.motor.range[1])),
    )
    return replace(s, name="tri", actuation=(thumb, index, rest))


HAND = HandEntry(
    name="tri",
    description="test hand: 3 motors",
    build_spec=tri_spec,
    default_controller="position",
)
'''


@pytest.fixture
def tri_hand(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    (tmp_path / "tri_hand_module.py").write_text(textwrap.dedent(MODULE))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(sim.hands.HANDS, "tri", "tri_hand_module")  # the one registry line
    yield "tri"
    sys.modules.pop("tri_hand_module", None)


def test_a_new_hand_module_is_hosted_without_other_edits(tri_hand: str) -> None:
    s = Session(None)
    s.apply(parse_command("scenario", {"hand": tri_hand}))  # the schema knows it now
    assert s.hand.motor_names == ("thumb_fe", "index_fe", "rest_fe")
    s.apply(parse_command("intent", {"action": "close"}))
    for _ in range(600):
        s.tick()
    snap = s.snapshot()
    assert snap["hand"] == "tri" and len(snap["motor"]["q"]) == 3
    assert min(snap["motor"]["q"]) > 0.5  # all three motors closed
    with pytest.raises(ValueError, match=r"\[0, 2\] \(hand tri has 3 motors\)"):
        s.apply(parse_command("controller", {"references": [{"motor": 3, "q": 0.1}]}))
