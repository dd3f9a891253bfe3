"""Real processes for the console tests: one engine subprocess (Zenoh on a free loopback
port) per module that asks for it, an in-process viser console connected to it, one
Playwright driver per browser-test module, and one ``teleimpedance serve`` for the whole
session shared by the browser modules that use a default one (``served``)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from browser_helpers import SERVED_NOTICE_S, Serve
from console_helpers import RunningConsole, wait_for
from server_helpers import EngineProc, start_engine, stop_engine, stop_proc, wait_http


@pytest.fixture(scope="module")
def engine(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EngineProc]:
    e = start_engine(tmp_path_factory.mktemp("engine"), record=False)
    yield e
    stop_engine(e)


@pytest.fixture(scope="module")
def running(engine: EngineProc) -> Iterator[RunningConsole]:
    rc = RunningConsole(engine)
    assert wait_for(lambda: rc.console.controls is not None and rc.console.view, 20.0), (
        "console did not build its scene and controls from the engine's info"
    )
    yield rc
    rc.close()


@pytest.fixture(scope="module")
def playwright() -> Iterator:
    """One Playwright driver per browser-test module (tests/web_ui/browser_helpers.py)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        yield p


@pytest.fixture(scope="session")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Serve]:
    """One ``teleimpedance serve`` (supervised engine + REST + viser, ``--recordings-dir`` a
    temporary directory, notices ending after ``SERVED_NOTICE_S``) for the session's browser
    modules; each module puts it in the state it starts from with
    ``browser_helpers.known_state`` so their order does not matter."""
    recordings = str(tmp_path_factory.mktemp("recordings"))
    s = Serve(("--recordings-dir", recordings, "--notice-seconds", str(SERVED_NOTICE_S)))
    try:
        wait_http(f"{s.api}/api/health", timeout=150.0)  # generous: a loaded 2-core host
        yield s
    finally:
        stop_proc(s.proc)
