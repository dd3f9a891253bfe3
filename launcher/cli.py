"""Command-line entry point: ``teleimpedance <command>``.

Commands:
    engine  Run the real-time engine on the Zenoh bus (own process).
    serve   Start the engine (supervised) and the console: REST API, viser console.
    export  Export a recorded session (MCAP) to CSV files.
    bench   Run the benchmarks and write docs/benchmarks.md.
    run         Headless grasp-and-lift, JSON summary (server/experiments/cli.py).
    identify    Identify the hand disturbance model (001 eq 9).
    experiment  Run a reproduction experiment, write figure + table (docs/experiments/).
    hands       List the registered hands (motors, default controller) and controllers.
"""

from __future__ import annotations

import argparse
import sys

_COMMANDS = {
    "engine": "real-time engine on the Zenoh bus",
    "serve": "engine + REST API + console",
    "export": "export FILE.mcap --csv DIR",
    "bench": "run benchmarks, write docs/benchmarks.md",
    "run": "headless grasp-and-lift, JSON summary",
    "identify": "identify the hand disturbance model",
    "experiment": "run a reproduction experiment (docs/experiments/)",
    "hands": "list the registered hands and controllers",
}


def main(argv: list[str] | None = None) -> int:
    """Parse the sub-command and run it; returns the process exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="teleimpedance", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in _COMMANDS.items():
        sub.add_parser(name, help=text, add_help=False)
    args, rest = parser.parse_known_args(argv)
    if args.command == "engine":
        from server.engine import main as engine_main

        return engine_main(rest)
    if args.command == "serve":
        from launcher.supervisor import main as serve_main

        return serve_main(rest)
    if args.command == "export":
        from server.recording import main as export_main

        return export_main(rest)
    if args.command == "hands":
        from server.hands_cli import main as hands_main

        return hands_main(rest)
    if args.command in ("run", "identify", "experiment"):
        from server.experiments import cli as exp_cli

        entry = {"run": exp_cli.run_main, "identify": exp_cli.identify_main}
        return entry.get(args.command, exp_cli.experiment_main)(rest)
    from bench.suite import main as bench_main

    return bench_main(rest)


if __name__ == "__main__":
    raise SystemExit(main())
