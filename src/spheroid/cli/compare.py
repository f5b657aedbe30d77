"""``spheroid compare DIR1 DIR2 ...``: compare models fitted to the same data (thin CLI
layer over :mod:`spheroid.calibration.compare`)."""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "add_compare_arguments", "add_table_out_argument"]


def add_parser(subparsers) -> None:
    """Register the ``compare`` subcommand."""
    p = subparsers.add_parser(
        "compare", help="compare runs of 'spheroid infer' or 'spheroid fit' on the same "
        "data (AICc, Akaike weights, PSIS-LOO, log-evidence)",
        description="Read each run's summary.json and print the comparison table: dAICc "
        "and Akaike weights, delta elpd_loo with its standard error (paired when every "
        "run has posterior.nc), log-evidence differences.")
    p.add_argument("compare", nargs="+", metavar="DIR",
                   help="run folders (at least two) with summary.json")
    add_table_out_argument(p)
    p.set_defaults(func=_cmd_compare)


def add_table_out_argument(parser) -> None:
    """``--table-out FILE``: also write the comparison table as CSV or Markdown."""
    parser.add_argument("--table-out", metavar="FILE", default=None,
                        help="also write the comparison table to FILE (.csv or .md)")


def add_compare_arguments(parser, *, flag: str = "--compare") -> None:
    """Add ``FLAG DIR1 DIR2 ...`` and ``--table-out FILE`` to another command's parser
    (``spheroid infer --compare``); building them imports no numerical module."""
    parser.add_argument(flag, nargs="+", metavar="DIR", default=None, dest="compare",
                        help="compare earlier runs (folders with summary.json of spheroid "
                        "infer or fit, fitted to the same data): dAICc, Akaike weights, "
                        "delta elpd_loo with its standard error, log-evidence differences")
    add_table_out_argument(parser)


def _cmd_compare(args: argparse.Namespace) -> int:
    from ..calibration.compare import run_compare

    return run_compare(args)
