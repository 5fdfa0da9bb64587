"""``fusion-arch-report SWEEP_DIR --out OUT [--benchmark-json FILE] [--title T] [--rate HZ] [--strict]``.

Aggregates a Hydra sweep folder (one sub-folder per job with results.parquet, meta.json,
series.npz) into OUT/summary.csv, OUT/figures/*.png, OUT/index.md and a self-contained
OUT/index.html. User errors print one line ``fusion-arch-report: error: …`` and exit with status 2.
Progress goes to stderr, one line per stage, unless the environment variable ``CI`` is set
(non-empty); the final "wrote …" line always goes to stdout.

What the report cannot vouch for is said on stderr as ``fusion-arch-report: warning: …`` even in
CI, and in the report: an incomplete sweep ("19 of 42 jobs", from the sweep's job list
``sweep.json``), an unreadable results file, results whose column types differ from the results
schema. ``--strict`` writes the report and then exits with status 1 if there is any of these.
Rows repeating a configuration, seed and run (a sweep copied twice into one folder) are refused
outright: exit status 2, nothing written.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from fusion_arch.reporting.aggregate import ReportError
from fusion_arch.reporting.report import build_report

PROG = "fusion-arch-report"

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        _fail(f"{message} (see {PROG} --help)")


def _fail(message: str) -> NoReturn:
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    sys.exit(2)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Aggregate a fusion-arch Hydra sweep folder into a report "
        "(summary.csv, figures, index.md, self-contained index.html).",
    )
    parser.add_argument("sweep_dir", metavar="SWEEP_DIR", help="the sweep folder (hydra.sweep.dir)")
    parser.add_argument("--out", required=True, metavar="OUT", help="folder to write the report to")
    parser.add_argument(
        "--benchmark-json", metavar="FILE", help="pytest-benchmark JSON for a measured-cost table"
    )
    parser.add_argument("--title", metavar="T", help="report title")
    parser.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="filter rate of the time-series figures (default: 10 Hz if swept, else the lowest)",
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="exit with status 1 if the sweep is incomplete or any results file is unreadable"
        " or does not match the results schema (the report is still written)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Console entry point ``fusion-arch-report``."""
    args = _parser().parse_args(argv)
    quiet = bool(os.environ.get("CI"))

    def progress(line: str) -> None:
        if not quiet:
            print(f"{PROG}: {line}", file=sys.stderr, flush=True)

    def warn(line: str) -> None:
        print(f"{PROG}: warning: {' '.join(line.split())}", file=sys.stderr, flush=True)

    try:
        result = build_report(
            args.sweep_dir,
            args.out,
            benchmark_json=args.benchmark_json,
            title=args.title,
            figure_rate_hz=args.rate,
            progress=progress,
            warn=warn,
        )
    except ReportError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"cannot write the report: {exc}")
    out = result.out_dir
    print(
        f"wrote {out / 'index.md'}, {out / 'index.html'}, {out / 'summary.csv'} "
        f"and {len(result.figures)} figures"
    )
    if args.strict and result.problems:
        print(
            f"{PROG}: error: --strict: {len(result.problems)} problem(s), the first:"
            f" {' '.join(result.problems[0].split())}",
            file=sys.stderr,
        )
        sys.exit(1)


if __name__ == "__main__":
    main()
