"""Headless, deterministic experiments on the real plant (``teleimpedance experiment NAME``).

Each experiment is one module with ``NAME``, ``DESCRIPTION``, ``run(quick, progress, workers)``
(returns an object with a JSON-ready ``summary`` dict) and ``write_outputs(result, out_dir)``
(figure via matplotlib Agg + ``README.md`` table). ``quick=True`` is the shortened
configuration the tests use. The registry below maps names to modules (imported lazily).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

#: name -> module path.
EXPERIMENTS: dict[str, str] = {
    "teleimpedance-grasp": "server.experiments.teleimpedance_grasp",
    "observer": "server.experiments.observer",
    "identification": "server.experiments.identification",
    "texture": "server.experiments.texture",
    "cuff-grasp": "server.experiments.cuff_grasp",
    "friction-estimation": "server.experiments.friction_estimation",
    "slip-reflexes": "server.experiments.slip_reflexes",
    "ih2-slip": "server.experiments.ih2_slip",
    "grasp-phases": "server.experiments.grasp_phases",
}
#: Default output folder of experiment NAME: docs/experiments/NAME/.
DOCS_DIR = Path(__file__).resolve().parents[2] / "docs" / "experiments"


def claims_line(claims: dict[str, Any], fmt: Callable[[Any], str] = str) -> str:
    """The ``Claims: `name` = value, ...`` line that ends an experiment's README table."""
    return "Claims: " + ", ".join(f"`{k}` = {fmt(v)}" for k, v in claims.items()) + "\n"


def experiment_hands(name: str) -> tuple[str, ...]:
    """Hands experiment `name` runs on (its module's ``HANDS``; default: the SoftHand, on
    which the papers' reproductions are defined)."""
    return tuple(getattr(get_experiment(name), "HANDS", ("softhand",)))


def get_experiment(name: str) -> ModuleType:
    """The module of experiment `name`; ValueError lists the valid names."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment: unknown name {name!r}; choose one of {list(EXPERIMENTS)}")
    return importlib.import_module(EXPERIMENTS[name])


def run_experiment(
    name: str,
    out_dir: str | Path | None = None,
    quick: bool = False,
    progress: Any = None,
    workers: int = 2,
    write: bool = True,
) -> dict[str, Any]:
    """Run experiment `name`; write its figure and table to `out_dir` (default
    docs/experiments/NAME/) when `write`; returns the JSON summary (with ``outputs``)."""
    mod = get_experiment(name)
    result = mod.run(quick=quick, progress=progress, workers=workers)
    summary: dict[str, Any] = dict(result.summary)
    if write:
        out = Path(out_dir) if out_dir is not None else DOCS_DIR / name
        summary["outputs"] = [str(p) for p in mod.write_outputs(result, out)]
    return summary
