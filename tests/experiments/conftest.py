"""All shortened (``--quick``) experiments and the determinism runs, started once per test
session on two worker processes (the suite's budget is < 90 s on 2 cores); each test then
checks the JSON its command printed."""

from __future__ import annotations

import json
import multiprocessing
import sys
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from experiment_jobs import cli  # noqa: E402

#: ``teleimpedance run`` twice with one seed (determinism), once with another.
RUN_ARGS = [
    "run",
    "--object",
    "mug",
    "--mode",
    "stiff",
    "--emg",
    "fds=0.6,edc=0.2",
    "--duration",
    "4.0",
    "--json",
]
EXPERIMENTS = (
    "slip-reflexes",
    "ih2-slip",
    "teleimpedance-grasp",
    "texture",
    "observer",
    "identification",
    "cuff-grasp",
    "friction-estimation",
)


class Jobs:
    """Futures of the quick experiments (by name) and of the runs (``run_a``, ``run_b`` with
    seed 3, ``run_c`` with seed 4)."""

    def __init__(self, out: Path) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.pool = ProcessPoolExecutor(2, mp_context=ctx)
        self.out = out
        self.futures: dict[str, Future[tuple[int, str, float]]] = {}
        for name in EXPERIMENTS:  # longest first
            argv = [
                "experiment",
                name,
                "--quick",
                "--json",
                "--workers",
                "1",
                "--out",
                str(out / name),
            ]
            self.futures[name] = self.pool.submit(cli, argv)
        self.futures["run_a"] = self.pool.submit(cli, [*RUN_ARGS, "--seed", "3"])
        self.futures["run_b"] = self.pool.submit(cli, [*RUN_ARGS, "--seed", "3"])
        self.futures["run_c"] = self.pool.submit(cli, [*RUN_ARGS, "--seed", "4"])

    def result(self, name: str) -> dict[str, Any]:
        code, out, _ = self.futures[name].result(timeout=280)
        assert code == 0, out
        return json.loads(out)


@pytest.fixture(scope="session")
def jobs(tmp_path_factory: pytest.TempPathFactory):
    j = Jobs(tmp_path_factory.mktemp("experiments"))
    yield j
    j.pool.shutdown(cancel_futures=True)
