"""Shared real processes for the server tests: one engine subprocess per test module.

Not one per session: a paced engine spins a whole core, and kept alive through the rest of
the suite it starved the browser tests on 2 cores."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from server_helpers import EngineProc, start_engine, stop_engine, wait_event


@pytest.fixture(scope="module")
def engine(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EngineProc]:
    """One engine for the test module (recording to its own file)."""
    e = start_engine(tmp_path_factory.mktemp("engine"))
    yield e
    stop_engine(e)


@pytest.fixture
def fresh(engine: EngineProc) -> EngineProc:
    """The shared engine handed back to the synthetic sliders at rest, mode teleimpedance,
    scenario reset (so tests do not see each other's streams)."""
    c = engine.client
    c.put("emg", {"fds": 0.0, "edc": 0.0, "source": "synthetic"})
    c.put("controller", {"mode": "teleimpedance"})
    c.events.clear()
    c.put("reset", {"id": "fixture-reset"})
    assert wait_event(c, lambda e: e.get("id") == "fixture-reset") is not None
    got = c.wait_state(lambda s: s["emg"]["source"] == "synthetic" and not s["emg"]["stale"])
    assert got is not None, "engine did not return to the synthetic source"
    return engine
