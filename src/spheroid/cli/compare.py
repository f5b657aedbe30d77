"""``spheroid compare DIR1 DIR2 ...``: compare models fitted to the same data (thin CLI
layer over :mod:`spheroid.inference.compare`)."""

from __future__ import annotations

import argparse

__all__ = ["add_parser"]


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
    p.add_argument("--table-out", metavar="FILE", default=None,
                   help="also write the table to FILE (.csv or .md)")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from ..inference.compare import run_compare

    return run_compare(args)
