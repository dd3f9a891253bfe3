"""Run an experiment's trials, in this process or in a pool of spawned processes.

Every experiment command runs a list of independent, deterministic jobs (a trial per object,
mode and seed) and reports one progress step per finished job. :func:`run_jobs` is that loop,
once: the results come back in the jobs' order whether they ran here or in the pool, so the
summaries and tables do not depend on ``--workers``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, TypeVar, cast

if TYPE_CHECKING:
    from server.experiments.progress import Progress

J = TypeVar("J")
R = TypeVar("R")


def run_jobs(
    fn: Callable[[J], R],
    jobs: Sequence[J],
    workers: int,
    progress: Progress | None = None,
    names: Sequence[str] | None = None,
    local: Callable[[J], R] | None = None,
) -> list[R]:
    """``fn(job)`` for every job, the results in the order of `jobs`.

    Args:
        fn: The job, a module-level function (the pool pickles it by name).
        jobs: The jobs' arguments (picklable).
        workers: Processes [-]: <= 1, or a single job, runs them here one after another;
            otherwise a pool of ``min(workers, len(jobs))`` processes started with ``spawn``
            (the parent may hold Zenoh or viser threads, which ``fork`` would copy mid-state),
            each result taken as its job finishes.
        progress: One step per finished job (None: no report).
        names: The steps' texts, one per job (None: ``str(job)``).
        local: What runs a job in this process instead of `fn` (e.g. with a sub-progress);
            it must return what `fn` does.
    """
    if names is None:
        names = [str(j) for j in jobs]
    if len(names) != len(jobs):
        raise ValueError(f"names: {len(names)} for {len(jobs)} jobs")
    out: list[R | None] = [None] * len(jobs)
    if workers <= 1 or len(jobs) <= 1:
        run = local or fn
        for i, job in enumerate(jobs):
            out[i] = run(job)
            if progress is not None:
                progress.step(names[i])
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=ctx) as ex:
            futs = {ex.submit(fn, job): i for i, job in enumerate(jobs)}
            for fut in as_completed(futs):
                i = futs[fut]
                out[i] = fut.result()
                if progress is not None:
                    progress.step(names[i])
    return cast("list[R]", out)  # every slot filled above
