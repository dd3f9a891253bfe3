"""Shared pytest configuration for the Teleimpedance & Haptics Console suite.

Kept deliberately free of imports from the project's packages (only pytest), so that every
test module (including the pure-math layering test) can be collected on its own.
"""

from pathlib import Path

import pytest

#: The experiment tests (their quick runs are CPU work, independent of the wall clock).
EXPERIMENTS_DIR = Path(__file__).parent / "experiments"


def _is_experiment(item: pytest.Item) -> bool:
    return EXPERIMENTS_DIR in Path(str(item.path)).parents


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The experiment tests run last (stable order otherwise), so that their quick runs,
    started when collection ends, overlap the tests before them."""
    items.sort(key=_is_experiment)


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start the experiments' quick runs now, on one worker, if the session runs experiment
    tests and others too (tests/experiments/conftest.py; alone, it starts them itself)."""
    n = sum(_is_experiment(i) for i in session.items)
    if n == 0 or n == len(session.items) or session.config.option.collectonly:
        return
    import sys
    import tempfile

    sys.path.insert(0, str(EXPERIMENTS_DIR))
    from experiment_jobs import Jobs  # tests/experiments/experiment_jobs.py

    out = Path(tempfile.mkdtemp(prefix="experiments-"))
    session.config.experiment_jobs = Jobs(out, workers=1)  # type: ignore[attr-defined]


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    """When each early experiment job ran (seconds after collection ended): shows whether
    the background worker is done before the experiment tests wait for it."""
    jobs = getattr(config, "experiment_jobs", None)
    if jobs is not None:
        terminalreporter.section("experiment jobs")
        for line in jobs.report():
            terminalreporter.write_line(line)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Stop the early experiment jobs if no experiment test did (e.g. an interrupted run)."""
    jobs = getattr(session.config, "experiment_jobs", None)
    if jobs is not None:
        jobs.shutdown()
