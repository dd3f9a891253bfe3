"""The console's status line, built from what the bus says (pure; no viser, no zenoh).

One line for a glance: engine up/down, real-time factor, tick lateness p99, EMG source and
staleness, recording. :func:`engine_status` decides "up" from both the liveliness token and
the age of the newest ``state`` (a hung engine keeps its token but stops publishing).
"""

from __future__ import annotations

import dataclasses
from typing import Any

#: State older than this [s] means the engine is not publishing (state runs at 100 Hz).
STALE_STATE_S = 0.5
#: Real-time factor below which the status warns.
RTF_WARN = 0.98


@dataclasses.dataclass(frozen=True)
class Status:
    """What the status line shows.

    Attributes:
        up: The engine is alive and publishing.
        text: Markdown of the status line.
        level: ``"ok"``, ``"warn"`` or ``"down"``.
    """

    up: bool
    text: str
    level: str


def _num(x: Any, fmt: str) -> str:
    return "–" if x is None else format(float(x), fmt)


def engine_status(alive: bool, state: dict[str, Any] | None, age: float | None) -> Status:
    """The status line.

    Args:
        alive: The engine's liveliness token is present.
        state: Newest ``state`` message (None if none yet).
        age: Seconds since that state arrived (None if none yet).
    """
    if state is None or age is None or age > STALE_STATE_S or not alive:
        why = "no liveliness token" if not alive else "no state"
        if alive and age is not None:
            why = f"no state for {age:.1f} s"
        return Status(
            False,
            f"**ENGINE DOWN** ({why}): commands are not sent; waiting for it…",
            "down",
        )
    timing = state.get("timing") or {}
    emg = state.get("emg") or {}
    rtf = timing.get("rtf")
    late = timing.get("lateness_p99_ms")
    source = emg.get("source") or "?"
    stale = bool(emg.get("stale"))
    rec = timing.get("recording")
    warn = stale or (rtf is not None and rtf < RTF_WARN)
    parts = [
        f"**engine {'up (check)' if warn else 'up'}** t={_num(state.get('t'), '.1f')} s",
        f"RTF {_num(rtf, '.3f')}",
        f"lateness p99 {_num(late, '.2f')} ms",
        f"EMG {source}{' **STALE**' if stale else ''} (state age {age * 1e3:.0f} ms)",
        f"rec {'● ' + str(rec.get('written', 0)) if isinstance(rec, dict) else 'off'}",
    ]
    return Status(True, " · ".join(parts), "warn" if warn else "ok")


def emg_readout(fds: float | None, edc: float | None) -> str:
    """Co-contraction (FDS + EDC) and difference (FDS − EDC) of two activations [0-1]."""
    if fds is None or edc is None:
        return "co-contraction – · difference –"
    return f"co-contraction {fds + edc:.2f} · difference {fds - edc:+.2f}"


def from_cocontraction(c: float, d: float) -> tuple[float, float, bool]:
    """(fds, edc, clipped) from co-contraction ``c = fds + edc`` in [0, 2] and difference
    ``d = fds − edc`` in [-1, 1]; activations are clipped to [0, 1] (``clipped`` says so)."""
    fds, edc = (c + d) / 2.0, (c - d) / 2.0
    f2, e2 = min(max(fds, 0.0), 1.0), min(max(edc, 0.0), 1.0)
    return f2, e2, (f2 != fds or e2 != edc)
