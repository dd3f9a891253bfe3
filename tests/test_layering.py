"""Architecture rules: the layers may only depend downwards.

- ``controllers/`` is the pure-math layer (numpy/scipy): it must not import the
  simulator, the bus, the web stack, or any other project package.
- ``sim/`` (the MuJoCo plant) must not import the server, the console or the
  web/bus libraries.

Imports are found statically with :mod:`ast`, so nothing here is imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CONTROLLERS_FORBIDDEN = frozenset(
    {
        "mujoco",
        "zenoh",
        "fastapi",
        "viser",
        "uvicorn",
        "starlette",
        "server",
        "web_ui",
        "sim",
    }
)
SIM_FORBIDDEN = frozenset({"server", "web_ui", "fastapi", "viser", "zenoh"})

_DYNAMIC_IMPORTERS = {"import_module", "__import__"}


def imported_modules(source: str, filename: str = "<string>") -> list[tuple[int, str]]:
    """Return ``(line, top-level module)`` for every absolute import in ``source``.

    Covers ``import x``, ``from x import y`` and calls of
    ``importlib.import_module("x")`` / ``__import__("x")`` with a literal name.
    Relative imports (``from . import y``) stay inside the package and are skipped.
    """
    tree = ast.parse(source, filename=filename)
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((node.lineno, alias.name.split(".")[0]))
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and node.module:
                found.append((node.lineno, node.module.split(".")[0]))
        elif isinstance(node, ast.Call):
            func = node.func
            name = (
                func.id
                if isinstance(func, ast.Name)
                else func.attr
                if isinstance(func, ast.Attribute)
                else None
            )
            if (
                name in _DYNAMIC_IMPORTERS
                and node.args
                and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)
                and not node.args[0].value.startswith(".")
            ):
                found.append((node.lineno, node.args[0].value.split(".")[0]))
    return found


def violations(package: str, forbidden: frozenset[str]) -> list[str]:
    """List ``path:line imports module`` for every forbidden import under ``package``."""
    bad: list[str] = []
    for path in sorted((ROOT / package).rglob("*.py")):
        rel = path.relative_to(ROOT)
        for line, module in imported_modules(path.read_text(encoding="utf-8"), str(rel)):
            if module in forbidden:
                bad.append(f"{rel}:{line} imports {module!r}")
    return bad


def _py_files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def test_controllers_package_exists() -> None:
    assert (ROOT / "controllers").is_dir(), "controllers/ directory is missing"
    assert _py_files("controllers"), "controllers/ has no .py files to check"


def test_controllers_are_pure_math() -> None:
    bad = violations("controllers", CONTROLLERS_FORBIDDEN)
    assert not bad, "controllers/ must stay pure numpy/scipy:\n" + "\n".join(bad)


def test_sim_does_not_import_upper_layers() -> None:
    if not (ROOT / "sim").is_dir():
        pytest.skip("sim/ does not exist yet")
    bad = violations("sim", SIM_FORBIDDEN)
    assert not bad, "sim/ must not depend on the server, console or bus:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("import mujoco", "mujoco"),
        ("import zenoh as z", "zenoh"),
        ("from fastapi import FastAPI", "fastapi"),
        ("from sim.plant import Plant", "sim"),
        ("import viser.transforms", "viser"),
        ("def f():\n    import uvicorn\n", "uvicorn"),
        ("import importlib\nimportlib.import_module('starlette.requests')", "starlette"),
        ("__import__('web_ui')", "web_ui"),
    ],
)
def test_checker_catches_forbidden_imports(source: str, expected: str) -> None:
    modules = {module for _, module in imported_modules(source)}
    assert expected in modules
    assert modules & CONTROLLERS_FORBIDDEN


def test_checker_allows_numpy_scipy_and_relative() -> None:
    source = "import numpy as np\nfrom scipy import signal\nfrom . import gains\nfrom .x import y\n"
    modules = {module for _, module in imported_modules(source)}
    assert modules == {"numpy", "scipy"}
    assert not modules & CONTROLLERS_FORBIDDEN
