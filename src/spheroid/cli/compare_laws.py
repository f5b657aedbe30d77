"""``spheroid compare-laws``: fit every growth law to the same data and rank them
(thin CLI layer over :func:`spheroid.calibration.compare_laws.run_comparison`)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_parser"]


def add_parser(subparsers) -> None:
    """Register the ``compare-laws`` subcommand."""
    p = subparsers.add_parser(
        "compare-laws", help="fit every growth law to the Helmlinger gel and Montel "
        "pressure groups and rank them by AICc (table, Akaike weights, free-growth fate)",
        description="Model comparison of growth laws: the bundled compare-GROUP-LAW fit "
        "configurations, the same curves, solver and budget for every law. Re-running "
        "with the same --out resumes.")
    p.add_argument("--out", default="compare-out", help="output folder (default: "
                   "./compare-out)")
    p.add_argument("--groups", default="gel,pressure", help="comma-separated: gel, "
                   "pressure (default: both)")
    p.add_argument("--laws", default="", help="comma-separated growth laws (default: all "
                   "with a bundled comparison configuration)")
    p.add_argument("--workers", type=int, default=1, help="processes (default: 1)")
    p.add_argument("--overwrite", action="store_true",
                   help="delete the earlier results in --out and start over (default: "
                   "resume the same comparison)")
    p.add_argument("--t-long", type=float, default=200.0, help="length [day] of the "
                   "free-growth run that tests for an equilibrium (default: 200)")
    p.add_argument("--starts", type=int, default=None, help="random starts of every "
                   "law's multistart search (default: as configured, 2)")
    p.add_argument("--max-nfev", type=int, default=None, help="iterations per start "
                   "(default: as configured, 12)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    from ..calibration.compare_laws import run_comparison
    from ..core.errors import ConfigError
    from ._output import prepare_output

    for name in ("workers", "starts", "max_nfev"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    if not args.t_long > 0:
        raise ConfigError(f"--t-long must be > 0 days, got {args.t_long:g}")
    split = [s.strip() for s in args.groups.split(",") if s.strip()]
    laws = [s.strip() for s in args.laws.split(",") if s.strip()] or None
    search = {k: v for k, v in (("starts", args.starts), ("max_nfev", args.max_nfev))
              if v is not None}
    fingerprint = {"groups": split, "laws": laws, "t_long": args.t_long, "search": search}
    with prepare_output(args.out, kind="compare-laws", fingerprint=fingerprint,
                        overwrite=args.overwrite) as folder:
        run_comparison(folder.path, groups=split, laws=laws, workers=args.workers,
                       t_long=args.t_long, progress=not args.quiet,
                       figures=not args.no_figures, search=search or None)
    print((Path(args.out) / "comparison.md").read_text(), end="")
    print(f"wrote comparison.md, comparison.csv, fits_*.png and every fit to {args.out}")
    return 0
