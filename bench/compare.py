"""Via-point versus B-spline versus the paper's fixed-grid SLSQP: writes docs/benchmarks.md.

Runs every method of drakevia.baselines.compare on the given cases in one process and
writes the generated Markdown report (machine, table, claims) to ``--doc``
(default docs/benchmarks.md) and, with ``--out DIR``, comparison.md and
rows.json to DIR. Run: python bench/compare.py [--cases 1-a,2-a,1-a'] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drakevia.baselines.compare import METHODS, run_comparison


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="1-a,2-a,1-a'", help="comma-separated experiment names")
    parser.add_argument("--out", default=None, help="folder for comparison.md and rows.json")
    parser.add_argument("--doc", default=str(Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"),
                        help="where to write the report ('' for nowhere)")
    parser.add_argument("--methods", default=",".join(METHODS), help="comma-separated, of " + ", ".join(METHODS))
    parser.add_argument("--control-points", default="8,10", help="B-spline control-point counts")
    parser.add_argument("--repeats", type=int, default=1, help="timed calls per measurement (median)")
    args = parser.parse_args(argv)
    doc = run_comparison(cases=tuple(c for c in args.cases.split(",") if c), out_dir=args.out,
                         methods=tuple(m for m in args.methods.split(",") if m),
                         control_points=tuple(int(n) for n in args.control_points.split(",") if n),
                         repeats=args.repeats)
    if args.doc:
        Path(args.doc).parent.mkdir(parents=True, exist_ok=True)
        Path(args.doc).write_text(doc)
    sys.stdout.write(doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
