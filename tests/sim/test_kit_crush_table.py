"""docs/kit_hand.md's table of the KIT objects' crush forces is the code's
(``sim.objects_kit.crush_sources``): each bound and where it comes from, visible in the docs."""

from __future__ import annotations

import math
from pathlib import Path

import sim.hands.kit  # noqa: F401  (registers the KIT object pack)
from sim.objects_kit import KIT_OBJECTS, crush_sources

DOC = Path(__file__).resolve().parents[2] / "docs" / "kit_hand.md"
HEADER = "| object | crush force [N] | source |"


def _row(name: str, force: float, source: str) -> str:
    return f"| {name} | {'–' if math.isinf(force) else f'{force:.1f}'} | {source} |"


def test_every_grasp_has_a_bound_and_a_source() -> None:
    rows = crush_sources()
    assert [r[0] for r in rows] == list(KIT_OBJECTS)
    assert all(r[1] > 0.0 and r[2] for r in rows)


def test_the_docs_table_is_the_codes() -> None:
    lines = DOC.read_text(encoding="utf-8").splitlines()
    start = lines.index(HEADER) + 2
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    assert lines[start:end] == [_row(*r) for r in crush_sources()]
