"""Command-line entry point: ``teleimpedance <command>``.

Commands:
    view    Start the browser view of the plant (http://127.0.0.1:8080 by default).
    bench   Run the benchmarks and write docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    """Parse the sub-command and run it; returns the process exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="teleimpedance", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("view", help="browser view of the plant (viser)", add_help=False)
    sub.add_parser("bench", help="run benchmarks, write docs/benchmarks.md", add_help=False)
    args, rest = parser.parse_known_args(argv)
    if args.command == "view":
        from web_ui.plant_demo import main as view_main

        return view_main(rest)
    from server.bench import main as bench_main

    return bench_main(rest)


if __name__ == "__main__":
    raise SystemExit(main())
