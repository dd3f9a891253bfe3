"""``info.hand.motors`` (sim/hands/entry.py ``MotorConstants``, wire/messages.py ``MotorInfo``):
every hand's motors carry the hand's closing order, and the wire's typed model reads them."""

from __future__ import annotations

import pytest

from sim.hands import get_hand, hand_names
from sim.hands.hit import FE_CLOSE_DELAY as HIT_FE_CLOSE_DELAY
from sim.hands.ih2 import FE_CLOSE_DELAY
from wire.messages import HandInfo


@pytest.mark.parametrize("hand", hand_names())
def test_each_motor_publishes_its_closing_delay_and_the_wire_model_reads_it(hand: str) -> None:
    entry = get_hand(hand)
    motors = entry.as_dict()["motors"]
    delays = {m["name"]: m["close_delay"] for m in motors}
    want = {g.name: g.close_delay for g in entry.spec.actuation}
    assert delays == want
    if hand == "ih2":  # the F/E motors close after the thumb's abduction, which has none
        for m in ("thumb_fe", "index_fe", "middle_fe", "ring_little_fe"):
            assert delays.pop(m) == FE_CLOSE_DELAY > 0.0
    if hand == "hit_dexterous":  # the IH2's closing order (sim/hands/hit.py)
        for m in ("thumb_fe", "index_fe", "middle_fe", "ring_fe", "little_fe"):
            assert delays.pop(m) == HIT_FE_CLOSE_DELAY > 0.0
    assert all(d == 0.0 for d in delays.values())
    info = HandInfo.model_validate(entry.as_dict())
    assert [m.close_delay for m in info.motors] == [m["close_delay"] for m in motors]
