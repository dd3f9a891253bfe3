"""The notice board (web_ui/notices.py) on its own: which events raise notices, what clears
them, and that old ones expire so a browser opened later sees only current ones."""

from __future__ import annotations

import math

import pytest

from web_ui.notices import (
    BADGES,
    INFO_TTL_S,
    REJECTION_TTL_S,
    Notice,
    NoticeBoard,
    notice_for,
)


def _keys(board: NoticeBoard, now: float) -> set[str]:
    return {n.key for n in board.current(now)}


def test_outcomes_raise_notices_with_levels():
    b = NoticeBoard()
    lifted = b.on_event({"type": "object_lifted", "object": "mug"}, 0.0)
    assert lifted is not None and lifted.level == "ok" and "mug is lifted" in lifted.text
    dropped = b.on_event({"type": "object_dropped", "object": "mug"}, 1.0)
    assert dropped is not None and dropped.level == "error"
    assert _keys(b, 1.0) == {"object"}  # the drop superseded the lift
    b.on_event({"type": "object_damaged", "object": "egg"}, 2.0)
    b.on_event({"type": "slip", "speed": 0.031, "grip_force": 12.5}, 3.0)
    md = b.markdown(3.0)
    assert "0.031 m/s" in md and "12.5 N" in md and "was damaged" in md and "was dropped" in md
    assert md.splitlines()[0].startswith("**[!] Slip")  # newest first
    b.on_event({"type": "slip_end"}, 4.0)
    assert "slip" not in _keys(b, 4.0)
    assert notice_for({"type": "accepted", "command": "emg"}, 0.0) is None


def test_reset_clears_drop_damage_rejections_and_disturbances():
    b = NoticeBoard()
    b.on_event({"type": "object_dropped", "object": "mug"}, 0.0)
    b.on_event({"type": "object_damaged", "object": "mug"}, 0.0)
    b.on_event({"type": "rejected", "command": "emg", "field": "fds", "reason": "1.5 > 1"}, 0.0)
    b.on_event({"type": "disturbance", "kind": "mass", "add": 0.1}, 0.0)
    b.post(Notice("refused", "warn", "Refused", "FDS (flexor): 1.5 is outside [0, 1]", 0.0))
    b.on_event({"type": "reset", "reason": "request"}, 1.0)
    assert _keys(b, 1.0) == {"reset"}
    assert "Refused" not in b.markdown(1.0) and "1.5" not in b.markdown(1.0)


def test_accepted_command_of_the_same_kind_clears_its_rejection():
    b = NoticeBoard()
    b.on_event({"type": "rejected", "command": "emg", "field": "fds", "reason": "bad"}, 0.0)
    b.on_event({"type": "rejected", "command": "arm", "field": "segment", "reason": "x"}, 0.0)
    b.on_event({"type": "accepted", "command": "scenario", "id": "a"}, 1.0)
    assert _keys(b, 1.0) == {"rejected:emg", "rejected:arm"}
    b.on_event({"type": "accepted", "command": "emg", "id": "b"}, 2.0)
    assert _keys(b, 2.0) == {"rejected:arm"}
    b.post(Notice("refused", "warn", "Refused", "x", 2.0))
    b.accepted_locally("arm")
    assert _keys(b, 2.0) == set()


def test_old_notices_expire_but_standing_conditions_stay():
    b = NoticeBoard()
    b.on_event({"type": "rejected", "command": "emg", "field": "fds", "reason": "r"}, 0.0)
    b.on_event({"type": "object_lifted", "object": "mug"}, 0.0)
    b.on_event({"type": "emg_stale", "action": "hold"}, 0.0)
    assert _keys(b, REJECTION_TTL_S - 0.1) >= {"rejected:emg"}
    late = max(INFO_TTL_S, REJECTION_TTL_S) + 1.0
    assert _keys(b, late) == {"emg"}  # a 10-minute-old rejection is not shown to anyone
    fresh = b.on_event({"type": "emg_fresh"}, late)
    assert fresh is not None and fresh.level == "ok"
    assert _keys(b, late + 600.0) == set()


def test_max_seconds_shortens_self_ending_notices_only():
    """``serve --notice-seconds 3``: rejections, lifts and console messages end after 3 s,
    a shorter timed disturbance keeps its own end, standing conditions stay."""
    b = NoticeBoard(max_seconds=3.0)
    b.on_event({"type": "rejected", "command": "emg", "field": "fds", "reason": "r"}, 0.0)
    b.on_event({"type": "object_dropped", "object": "mug"}, 0.0)
    b.on_event({"type": "emg_stale", "action": "hold"}, 0.0)
    b.on_event({"type": "disturbance", "kind": "force", "magnitude": 5.0, "duration": 0.05}, 0.0)
    b.post(Notice("console:x", "error", "X", "a console message", 0.0, 60.0))
    assert _keys(b, 1.2) == {"rejected:emg", "object", "emg", "console:x"}
    assert _keys(b, 2.9) == {"rejected:emg", "object", "emg", "console:x"}
    assert _keys(b, 3.0) == {"object", "emg"}
    d = NoticeBoard()
    d.on_event({"type": "rejected", "command": "emg", "field": "fds", "reason": "r"}, 0.0)
    assert _keys(d, 3.0) == {"rejected:emg"}  # the default keeps REJECTION_TTL_S


@pytest.mark.parametrize("bad", [0.5, 3601.0, math.nan, math.inf, -1.0, True, "5"])
def test_max_seconds_out_of_range_is_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match=r"notice_seconds: got .*allowed .*\[1, 3600\] s"):
        NoticeBoard(max_seconds=bad)


def test_timed_disturbance_ends_with_its_event_or_its_duration():
    b = NoticeBoard()
    n = b.on_event({"type": "disturbance", "kind": "force", "magnitude": 20.0,
                    "direction": [0, 0, 1], "duration": 1.0}, 0.0)  # fmt: skip
    assert n is not None and n.text == "pull 20.0 N for 1.00 s"
    push = notice_for({"type": "disturbance", "kind": "force", "magnitude": 5.0,
                       "duration": 0.05}, 0.0)  # fmt: skip
    assert push is not None and push.text.startswith("push 5.0 N")
    b.on_event({"type": "disturbance", "kind": "emg_noise", "std": 0.2, "duration": 3.0}, 0.0)
    b.on_event({"type": "disturbance", "kind": "emg_dropout", "duration": 2.0}, 0.0)
    assert dict(b.timed(1.0)) == {"emg_noise": 2.0, "emg_dropout": 1.0}  # the force is over
    b.on_event({"type": "disturbance_end", "kind": "emg_noise"}, 1.5)
    assert "disturbance:emg_noise" not in _keys(b, 1.5)
    assert [k for k, _ in b.timed(1.5)] == ["emg_dropout"]
    assert "disturbance:force" in _keys(b, 1.5) and "disturbance:force" not in _keys(b, 2.5)
    assert b.timed(2.5) == ()


def test_faults_and_badges_render_as_text():
    for ev, key in (
        ({"type": "controller_fault", "reason": "nan"}, "controller"),
        ({"type": "engine_error", "reason": "boom"}, "engine"),
        ({"type": "diverged", "warnings": "nan qacc"}, "engine"),
    ):
        n = notice_for(ev, 0.0)
        assert n is not None and n.key == key and n.level == "error"
        assert n.markdown().startswith(f"**{BADGES['error']} ")
    assert all(b.isascii() for b in BADGES.values())  # no emoji: headless fonts box them
