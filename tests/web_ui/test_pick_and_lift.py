"""The one-click pick-and-lift script (web_ui/pick_and_lift.py) on its own: it opens the
hand, starts ``lift_and_hold``, closes the hand when the hold segment starts and ends with
the protocol (the EMG panel and the sender are stand-ins)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from web_ui.pick_and_lift import PICK_FDS, PickAndLift


class _Slider:
    def __init__(self, v: float) -> None:
        self.value = v

    def set_quietly(self, v: float) -> None:
        self.value = v


class _Emg:
    def __init__(self) -> None:
        self.cc_mode = SimpleNamespace(value=True)
        self.fds, self.edc = _Slider(0.5), _Slider(0.4)
        self.sent: list[tuple[float, float]] = []

    def send_emg(self) -> None:
        self.sent.append((self.fds.value, self.edc.value))


class _Sender:
    def __init__(self) -> None:
        self.sent: list[tuple[str, dict[str, Any]]] = []

    def send(self, name: str, payload: dict[str, Any]) -> bool:
        self.sent.append((name, payload))
        return True


def _phase(segment: str | None, protocol: str = "lift_and_hold") -> dict[str, Any]:
    return {"type": "phase", "segment": segment, "protocol": protocol}


def test_opens_runs_the_protocol_and_closes_on_hold() -> None:
    emg, sender = _Emg(), _Sender()
    script = PickAndLift(emg, sender)  # type: ignore[arg-type]
    script.start()
    assert emg.cc_mode.value is False and emg.sent == [(0.0, 0.0)]
    assert sender.sent == [("scenario", {"protocol": "lift_and_hold"})]
    assert script.stage == "approach"
    script.on_event(_phase("approach"))
    assert emg.sent == [(0.0, 0.0)]
    script.on_event(_phase("hold"))
    assert script.stage == "hold" and emg.sent[-1] == (PICK_FDS, 0.0)
    script.on_event(_phase("lift"))
    script.on_event(_phase(None))
    assert script.stage is None and len(emg.sent) == 2


def test_another_protocol_ends_the_script() -> None:
    emg, sender = _Emg(), _Sender()
    script = PickAndLift(emg, sender)  # type: ignore[arg-type]
    script.start()
    script.on_event({"type": "mode", "mode": "stiff"})
    assert script.stage == "approach"
    script.on_event(_phase("hold", protocol="pick_and_place"))
    assert script.stage is None and emg.sent == [(0.0, 0.0)]
