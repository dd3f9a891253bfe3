"""Architecture rules: the layers may only depend downwards, as allow-lists per package.

Every absolute import of a package must be the standard library or on the package's list
(a new dependency is a decision: add it here, with its reason):

- ``controllers/``: pure math, numpy/scipy only (no simulator, bus, web stack, other project
  packages; not even pydantic or mcap).
- ``sim/``: the MuJoCo plant; may use controllers' data types; matplotlib for its experiment
  figures; never the server, console or bus.
- ``wire/``: the wire protocol (keys, codec, commands, typed messages, bus client), shared by
  every side of the bus; validates commands against the registries of ``sim/`` and
  ``controllers/``; never the server or the console.
- ``server/``: engine, REST API, recording, experiments; never the console (web_ui).
- ``web_ui/``: the viser console, a bus client through ``wire/``; never the server, never the
  simulator (the engine is the one owner of ``MjData``); matplotlib for the plots' PNG export.
- ``launcher/``: the processes (CLI, ``serve``, the console process): the one package that
  composes ``server/`` and ``web_ui/``.
- ``bench/``: the benchmarks (``make bench``); drives engine, console and REST API as their
  users do, with the test set's clients (httpx, playwright, websockets); no runtime package
  imports it (the CLI's ``bench`` command loads it on demand).

Imports are found statically with :mod:`ast`, so nothing here is imported.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
STDLIB = frozenset(sys.stdlib_module_names)

ALLOWED: dict[str, frozenset[str]] = {
    "controllers": frozenset({"controllers", "numpy", "scipy"}),
    "sim": frozenset({"sim", "controllers", "numpy", "scipy", "mujoco", "matplotlib"}),
    "wire": frozenset(
        {
            "wire",
            "controllers",
            "sim",
            "numpy",
            "zenoh",
            "pydantic",
            "pydantic_core",
            "annotated_types",
            "msgspec",  # wire/protocol.py: the bus codec's C encoder
        }
    ),  # fmt: skip
    "server": frozenset(
        {
            "server",
            "wire",
            "controllers",
            "sim",
            "numpy",
            "mujoco",
            "zenoh",
            "fastapi",
            "starlette",
            "uvicorn",
            "pydantic",
            "pydantic_core",
            "annotated_types",
            "mcap",
            "matplotlib",
            "scipy",
            "msgspec",  # server/emg_block.py: the raw-block fast path
        }
    ),  # fmt: skip
    "web_ui": frozenset(
        {
            "web_ui",
            "wire",
            "numpy",
            "mujoco",
            "viser",
            "trimesh",
            "zenoh",
            "playwright",
            "matplotlib",  # PNG export of the live plots (web_ui/plot_export.py, Agg)
        }
    ),  # fmt: skip
    # make bench installs the test set: httpx, playwright and websockets are its clients
    "bench": frozenset(
        {
            "bench",
            "launcher",
            "server",
            "web_ui",
            "wire",
            "sim",
            "controllers",
            "numpy",
            "mujoco",
            "viser",
            "httpx",
            "playwright",
            "websockets",
            "zenoh",  # bench/load.py: the malformed flood and slow subscriber
        }
    ),  # fmt: skip
    "launcher": frozenset(
        {"launcher", "server", "web_ui", "wire", "sim", "controllers", "uvicorn"}
    ),
}
#: Files allowed one more module than their package (path relative to the root -> modules).
EXCEPTIONS: dict[str, frozenset[str]] = {
    # the CLI's `bench` command (launcher/ composes the processes; bench/ is loaded on demand)
    "launcher/cli.py": frozenset({"bench"}),
}
#: Kept for the checker's own tests: what controllers/ must never import.
CONTROLLERS_FORBIDDEN = frozenset(
    {"mujoco", "zenoh", "fastapi", "viser", "uvicorn", "starlette", "server", "web_ui", "sim"}
)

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


def violations(package: str) -> list[str]:
    """``path:line imports module`` for every import under ``package`` that is neither the
    standard library nor on its allow-list (or its file's exception)."""
    bad: list[str] = []
    for path in _py_files(package):
        rel = path.relative_to(ROOT)
        allowed = ALLOWED[package] | EXCEPTIONS.get(rel.as_posix(), frozenset())
        for line, module in imported_modules(path.read_text(encoding="utf-8"), str(rel)):
            if module not in STDLIB and module not in allowed:
                bad.append(f"{rel}:{line} imports {module!r}")
    return bad


def _py_files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_package_imports_only_its_allow_list(package: str) -> None:
    files = _py_files(package)
    assert files, f"{package}/ has no .py files to check"
    bad = violations(package)
    assert not bad, f"{package}/ imports outside its allow-list:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("package", "never"),
    [("web_ui", "server"), ("server", "web_ui"), ("wire", "server"), ("wire", "web_ui")],
)
def test_server_and_console_meet_only_on_the_wire(package: str, never: str) -> None:
    """The console and the server share the wire protocol (``wire/``), not each other's
    modules; only ``launcher/`` composes the two."""
    assert never not in ALLOWED[package]
    bad = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in _py_files(package)
        if never not in EXCEPTIONS.get(path.relative_to(ROOT).as_posix(), frozenset())
        for line, module in imported_modules(path.read_text(encoding="utf-8"))
        if module == never
    ]
    assert not bad, f"{package}/ imports {never}/:\n" + "\n".join(bad)


@pytest.mark.parametrize("package", ["server", "web_ui", "wire", "sim", "controllers"])
def test_runtime_packages_do_not_import_the_benchmarks(package: str) -> None:
    assert "bench" not in ALLOWED[package]


def test_every_package_is_covered() -> None:
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert packages - {"tests", "examples"} <= set(ALLOWED)


@pytest.mark.parametrize("module", ["pydantic", "mcap", "mujoco", "zenoh", "viser", "sim"])
def test_allow_list_rejects_what_the_old_forbidden_list_let_through(module: str) -> None:
    """pydantic or mcap in controllers/ passed the old forbidden list."""
    assert module not in STDLIB and module not in ALLOWED["controllers"]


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
