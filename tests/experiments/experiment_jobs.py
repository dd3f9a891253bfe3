"""Jobs the experiment tests run in worker processes (importable by ``spawn`` children).

Each job calls the real command-line entry point in-process and returns its exit code and
stdout, so the tests check exactly what ``teleimpedance ... --json`` prints.
"""

from __future__ import annotations

import contextlib
import io
import time


def cli(argv: list[str]) -> tuple[int, str, float]:
    """Run ``teleimpedance <argv>``; returns (exit code, stdout, wall seconds)."""
    from launcher.cli import main

    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse errors
            code = int(exc.code or 0)
    return code, buf.getvalue(), time.perf_counter() - t0
