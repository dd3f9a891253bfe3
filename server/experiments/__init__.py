"""Headless, deterministic experiments on the real plant (``teleimpedance experiment NAME``).

Each experiment is one module of this package with ``NAME``, ``DESCRIPTION``, optionally
``HANDS`` (the hands it runs on; default the SoftHand), ``run(quick, progress, workers)``
(returns an object with a JSON-ready ``summary`` dict) and ``write_outputs(result, out_dir)``
(figure via matplotlib Agg + ``README.md`` table). ``quick=True`` is the shortened
configuration the tests use. Optionally ``OPTIONS`` (option -> choices, the first the
default): ``teleimpedance experiment NAME --OPTION VALUE``, passed to ``run`` as keywords.

Experiments register themselves: :func:`discover_experiments` reads every module on the
package's path (``__path__``) without importing it and takes those that define a string
``NAME`` and the functions ``run`` and ``write_outputs`` at module level, so a new paper's
experiment is one module dropped here, with no list to edit. Modules are imported on first use.
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

#: Hands of an experiment module without ``HANDS``.
DEFAULT_HANDS: tuple[str, ...] = ("softhand",)


@dataclass(frozen=True)
class ExperimentInfo:
    """What an experiment module declares, read from its source.

    Attributes:
        name: ``NAME`` (``teleimpedance experiment NAME``).
        module: Import path of the module.
        description: ``DESCRIPTION`` (one line; "" if not a string literal).
        path: The module's file.
        hands: ``HANDS`` if it is a literal tuple of names; None: the module must be imported
            to know (see :func:`experiment_hands`).
    """

    name: str
    module: str
    description: str
    path: Path
    hands: tuple[str, ...] | None = None


def _declared(path: Path) -> tuple[str, str, tuple[str, ...] | None] | None:
    """(NAME, DESCRIPTION, HANDS) of the experiment module at `path` (HANDS: the default
    SoftHand when absent, None when not a literal), or None if it is not an experiment (no
    string ``NAME`` or no module-level ``run``/``write_outputs``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    consts: dict[str, Any] = {}
    funcs: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            funcs.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name) and node.value is not None:
                    try:
                        consts[t.id] = ast.literal_eval(node.value)
                    except (ValueError, TypeError, SyntaxError):  # not a literal
                        consts[t.id] = None
    name = consts.get("NAME")
    if not isinstance(name, str) or not {"run", "write_outputs"} <= funcs:
        return None
    desc = consts.get("DESCRIPTION")
    hands = consts.get("HANDS", DEFAULT_HANDS)
    ok = isinstance(hands, tuple) and all(isinstance(h, str) for h in hands)
    return name, desc if isinstance(desc, str) else "", hands if ok else None


def discover_experiments(
    paths: Iterable[str | Path] | None = None, package: str = __name__
) -> dict[str, ExperimentInfo]:
    """Every experiment module of `package` found in `paths` (default: the package's
    ``__path__``), by name, sorted; ValueError names the two modules of a duplicate name."""
    found: dict[str, ExperimentInfo] = {}
    for folder in paths if paths is not None else list(__path__):
        for path in sorted(Path(folder).glob("*.py")):
            if path.stem.startswith("_"):
                continue
            declared = _declared(path)
            if declared is None:
                continue
            name, desc, hands = declared
            info = ExperimentInfo(name, f"{package}.{path.stem}", desc, path, hands)
            if name in found:
                raise ValueError(
                    f"experiment {name!r} is declared by both {found[name].path} and {path}"
                )
            found[name] = info
    return dict(sorted(found.items()))


def experiment_names() -> tuple[str, ...]:
    """Names of the experiments on the package's path now (sorted)."""
    return tuple(discover_experiments())


#: name -> module path of the experiments found at import (see :func:`discover_experiments`;
#: the functions below look again, so a module added since is found too).
EXPERIMENTS: dict[str, str] = {n: e.module for n, e in discover_experiments().items()}
#: Default output folder of experiment NAME: docs/experiments/NAME/.
DOCS_DIR = Path(__file__).resolve().parents[2] / "docs" / "experiments"


def claims_line(claims: dict[str, Any], fmt: Callable[[Any], str] = str) -> str:
    """The ``Claims: `name` = value, ...`` line that ends an experiment's README table."""
    return "Claims: " + ", ".join(f"`{k}` = {fmt(v)}" for k, v in claims.items()) + "\n"


def experiment_hands(name: str) -> tuple[str, ...]:
    """Hands experiment `name` runs on (its module's ``HANDS``; default: the SoftHand, on
    which the papers' reproductions are defined). Read from the source when it is a literal,
    else from the imported module."""
    declared = discover_experiments().get(name)
    if declared is not None and declared.hands is not None:
        return declared.hands
    return tuple(getattr(get_experiment(name), "HANDS", DEFAULT_HANDS))


def experiment_options(name: str) -> dict[str, tuple[str, ...]]:
    """Options of experiment `name` (its module's ``OPTIONS``: option -> choices, the first
    the default; ``teleimpedance experiment NAME --OPTION VALUE``); {} when it has none."""
    opts = getattr(get_experiment(name), "OPTIONS", {})
    return {str(k): tuple(str(c) for c in v) for k, v in opts.items()}


def get_experiment(name: str) -> ModuleType:
    """The module of experiment `name`; ValueError lists the valid names."""
    found = discover_experiments()
    if name not in found:
        raise ValueError(f"experiment: unknown name {name!r}; choose one of {list(found)}")
    return importlib.import_module(found[name].module)


def run_experiment(
    name: str,
    out_dir: str | Path | None = None,
    quick: bool = False,
    progress: Any = None,
    workers: int = 2,
    write: bool = True,
    options: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Run experiment `name` with `options` (:func:`experiment_options`, passed to its
    ``run`` as keywords); write its figure and table to `out_dir` (default
    docs/experiments/NAME/) when `write`; returns the JSON summary (with ``outputs``)."""
    mod = get_experiment(name)
    result = mod.run(quick=quick, progress=progress, workers=workers, **(options or {}))
    summary: dict[str, Any] = dict(result.summary)
    if write:
        out = Path(out_dir) if out_dir is not None else DOCS_DIR / name
        summary["outputs"] = [str(p) for p in mod.write_outputs(result, out)]
    return summary
