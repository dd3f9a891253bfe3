"""Jobs the experiment tests run in worker processes (importable by ``spawn`` children).

Each job calls the real command-line entry point in-process and returns its exit code and
stdout, so the tests check exactly what ``teleimpedance ... --json`` prints.
"""

from __future__ import annotations

import contextlib
import io
import json
import multiprocessing
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any, NamedTuple


class JobRun(NamedTuple):
    """What one job did.

    Attributes:
        code: Exit code of the command.
        stdout: What it printed.
        start: ``time.monotonic()`` when it started [s] (one clock for every process).
        wall: Its wall time [s].
        cpu: CPU time of its worker process meanwhile [s] (user + system).
    """

    code: int
    stdout: str
    start: float
    wall: float
    cpu: float


def cli(argv: list[str]) -> JobRun:
    """Run ``teleimpedance <argv>`` in this process."""
    from launcher.cli import main

    buf = io.StringIO()
    t0, c0 = time.monotonic(), time.process_time()
    with contextlib.redirect_stdout(buf):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse errors
            code = int(exc.code or 0)
    return JobRun(code, buf.getvalue(), t0, time.monotonic() - t0, time.process_time() - c0)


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
    "grasp-phases",
    "sensorimotor-grasping",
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
    seed 3, ``run_c`` with seed 4), on `workers` processes."""

    def __init__(self, out: Path, workers: int = 2) -> None:
        #: ``time.monotonic()`` when the jobs were queued, and when :meth:`widen` ran [s].
        self.t_queued = time.monotonic()
        self.t_widened: float | None = None
        self._ctx = multiprocessing.get_context("spawn")
        self.pools = [ProcessPoolExecutor(workers, mp_context=self._ctx)]
        self.out = out
        self.argv: dict[str, list[str]] = {
            name: ["experiment", name, "--quick", "--json", "--workers", "1"]
            + ["--out", str(out / name)]
            for name in EXPERIMENTS  # longest first
        }
        self.argv["run_a"] = [*RUN_ARGS, "--seed", "3"]
        self.argv["run_b"] = [*RUN_ARGS, "--seed", "3"]
        self.argv["run_c"] = [*RUN_ARGS, "--seed", "4"]
        self.futures: dict[str, Future[JobRun]] = {
            name: self.pools[0].submit(cli, argv) for name, argv in self.argv.items()
        }

    def widen(self) -> None:
        """One more worker for the jobs not started yet (when the experiment tests begin,
        nothing else competes for the cores)."""
        self.t_widened = time.monotonic()
        extra = ProcessPoolExecutor(1, mp_context=self._ctx)
        self.pools.append(extra)
        for name, f in list(self.futures.items())[::-1]:  # the last queued first
            if f.cancel():
                self.futures[name] = extra.submit(cli, self.argv[name])

    def shutdown(self) -> None:
        for pool in self.pools:
            pool.shutdown(cancel_futures=True)

    def result(self, name: str, timeout: float = 280.0) -> dict[str, Any]:
        """The JSON job `name` printed, waiting up to `timeout` [s] for it."""
        run = self.futures[name].result(timeout=timeout)
        assert run.code == 0, run.stdout
        return json.loads(run.stdout)

    def report(self) -> list[str]:
        """One line per finished job: start and end [s] after queueing, wall and CPU [s];
        and when the experiment tests began."""
        lines = []
        for name, f in self.futures.items():
            if f.done() and not f.cancelled() and f.exception() is None:
                r = f.result()
                t = r.start - self.t_queued
                lines.append(
                    f"{name:22s} {t:7.1f} -> {t + r.wall:7.1f} s  wall {r.wall:6.1f} s"
                    f"  cpu {r.cpu:6.1f} s"
                )
        if self.t_widened is not None:
            lines.append(f"experiment tests began {self.t_widened - self.t_queued:.1f} s in")
        return lines
