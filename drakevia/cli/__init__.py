"""The drakevia command line: ``drakevia <command> ...`` or ``python -m drakevia``.

Every failure the user can fix (bad input, unreachable ball, failed solve)
prints one clear message on stderr and exits with status 2, with no traceback
and no output file; every output path is checked before any work starts.
Ctrl-C exits with status 130 and leaves every file whole or absent. Long
commands print progress on a terminal (stderr), nothing when piped or --quiet.
Warnings are printed after the command's output, or at the end of its error line.
"""

from __future__ import annotations

import argparse
import sys

from drakevia.cli import notices, planning, sweeping, viewing
from drakevia.cli.args import Parser, input_files
from drakevia.errors import DrakeviaError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The ``drakevia`` parser: one subcommand per verb, each module adding its own."""
    common = Parser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true",
                        help="no progress lines (they are shown on a terminal only, on stderr)")
    parser = Parser(prog="drakevia", description=(__doc__ or "drakevia").splitlines()[0], parents=[common])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for commands in (planning, viewing, sweeping):
        commands.add_commands(sub, common)
    return parser


def _error(text: str) -> int:
    """Print an error (its first line ends with the command's kept warnings); returns 2."""
    lines = text.splitlines() or [""]
    if notices.pending():
        lines[0] += " (warning: " + "; ".join(notices.pending()) + ")"
    print("drakevia: error: " + "\n".join(lines), file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit status (0 ok, 1 a check outside tolerance, 2 an error,
    130 interrupted)."""
    from drakevia import progress
    from drakevia._interrupt import handle_sigint, is_interrupt
    from drakevia._io import reading

    notices.clear()
    try:
        with handle_sigint():
            args = build_parser().parse_args(argv)
            progress.enable(False if args.quiet else None)
            with reading(input_files(args)):  # no output over an input file
                code = int(args.func(args))
        for text in notices.pending():
            print(f"drakevia: warning: {text}", file=sys.stderr)
        return code
    except DrakeviaError as exc:
        return _error(str(exc))
    except (KeyboardInterrupt, RuntimeError) as exc:
        # Any solver (the planner's, the standing posture's, a baseline's) wraps a Ctrl-C
        # raised in its Python callback in a RuntimeError.
        if isinstance(exc, RuntimeError) and not is_interrupt(exc):
            raise
        print("drakevia: interrupted (Ctrl-C): stopped; every file written is complete, none half-written",
              file=sys.stderr)
        return 130
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        return _error(f"cannot read or write{where}: {exc.strerror or exc}")
    except RecursionError:
        return _error("an input nests too deeply to read")


if __name__ == "__main__":
    sys.exit(main())
