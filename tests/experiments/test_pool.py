"""server/experiments/pool.py: the experiments' job loop, here and in a spawned pool."""

from __future__ import annotations

import io
import math

import pytest

from server.experiments.pool import run_jobs
from server.experiments.progress import Progress

#: The first job takes longest, so a pool finishes the others first.
JOBS = [150_000, 1, 20, 5]


def _steps(stream: io.StringIO) -> list[str]:
    # a non-tty Progress writes "label [done/total] note (N s)" per finished job
    return [line.split()[2] for line in stream.getvalue().splitlines()]


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_the_jobs_order(workers: int) -> None:
    stream = io.StringIO()
    names = [f"n{n}" for n in JOBS]
    out = run_jobs(math.factorial, JOBS, workers, Progress(len(JOBS), "t", stream), names)
    assert out == [math.factorial(n) for n in JOBS]
    steps = _steps(stream)
    assert sorted(steps) == sorted(names)  # one step per job, named
    if workers == 1:
        assert steps == names  # one after another


def test_local_runs_the_jobs_here_and_only_here() -> None:
    seen: list[int] = []

    def here(n: int) -> int:
        seen.append(n)
        return math.factorial(n)

    assert run_jobs(math.factorial, [3, 4], 1, local=here) == [6, 24]
    assert seen == [3, 4]
    seen.clear()
    assert run_jobs(math.factorial, [5], 2, local=here) == [120]  # one job: no pool
    assert seen == [5]
    assert run_jobs(math.factorial, [3, 4], 2, local=here) == [6, 24]  # the pool runs fn
    assert seen == [5]


def test_a_name_per_job() -> None:
    with pytest.raises(ValueError, match="names: 1 for 2 jobs"):
        run_jobs(math.factorial, [1, 2], 1, names=["a"])
    assert run_jobs(math.factorial, [], 2) == []
