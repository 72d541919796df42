"""The capability-map commands: sweep (on Dask, into a resumable SQLite store) and map."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from drakevia.cli.args import whole

__all__ = ["add_commands"]


def _cmd_sweep(args: argparse.Namespace) -> int:
    from drakevia.sweep.engine import RunOptions, run_sweep
    from drakevia.sweep.spec import SweepSpec

    options = RunOptions(scheduler=args.scheduler, workers=args.workers, chunk_size=args.chunk,
                         append=args.append, progress=not args.no_progress, wait_workers=args.wait_workers,
                         connect_timeout_s=args.connect_timeout, warm_start=args.warm_start)
    report = run_sweep(SweepSpec.load(args.sweep), args.store, options)
    print(report.summary())
    for line in report.errors:
        print(f"drakevia: {line}", file=sys.stderr)
    print(f"wrote {args.store}")
    return 1 if report.lost else 0


def _cmd_map(args: argparse.Namespace) -> int:
    from drakevia.sweep.maps import write_maps

    for path in write_maps(args.store, args.out).values():
        print(f"wrote {path}")
    return 0


def add_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Add the sweep, map subcommands to ``sub`` (their parsers share ``common``).

    Args:
        sub: the ``argparse._SubParsersAction`` of the top-level parser (``Any``: that class is
            private to argparse).
        common: parent parser with the options every verb shares.
    """
    p = sub.add_parser("sweep", help="plan every case of a sweep file on Dask into a resumable SQLite store",
                       parents=[common])
    p.add_argument("sweep", help="sweep YAML/JSON: a base KickSpec, its axes, an optional re-plan stage")
    p.add_argument("--store", required=True,
                   help="SQLite store (created, or resumed: only missing cases run)")
    p.add_argument("--scheduler",
                   help="tcp://HOST:PORT of an existing Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=whole(1, 256),
                   help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--chunk", type=whole(1, 10000),
                   help="cases per Dask task (default: automatic, at most 8)")
    p.add_argument("--wait-workers", type=whole(1, 100000), default=1,
                   help="with --scheduler: wait for this many workers before submitting (default: 1)")
    p.add_argument("--connect-timeout", type=whole(1, 86400), default=60,
                   help="seconds to wait for the scheduler and its workers (default: 60)")
    p.add_argument("--warm-start", action="store_true",
                   help="start each plan from its nearest solved neighbour's X (a failed warm start "
                        "is re-run cold)")
    p.add_argument("--append", action="store_true", help="add to a store made by another sweep file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("map", help="capability maps (PNG) and a Markdown summary of a sweep store",
                       parents=[common])
    p.add_argument("store")
    p.add_argument("--out", default="out/map", help="output directory (default: out/map)")
    p.set_defaults(func=_cmd_map)
