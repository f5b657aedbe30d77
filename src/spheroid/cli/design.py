"""``spheroid design CONFIG --out DIR``: rank candidate experiments by their expected
information gain (thin CLI layer over :func:`spheroid.calibration.design.run_design`)."""

from __future__ import annotations

import argparse

from ..core.errors import ConfigError
from ._scheduler import add_scheduler_arguments, scheduler_session

__all__ = ["add_parser"]


def add_parser(subparsers) -> None:
    """Register the ``design`` subcommand."""
    p = subparsers.add_parser(
        "design", help="which experiment next: expected information gain of candidate "
        "experiments (loads, release/apply times, days, replicates) about the parameters "
        "of interest, from a posterior or a prior; ranking, greedy batch, figures",
        description="Bayesian experimental design on a fit configuration with a [design] "
        "table. Re-running with the same --out resumes from DIR/simulations.zarr.")
    p.add_argument("config", help="fit configuration (TOML) with a [design] table")
    p.add_argument("--out", default="design-out", help="output folder")
    p.add_argument("--posterior", default=None, metavar="NC",
                   help="current knowledge: this posterior.nc (overrides [design] "
                   "posterior)")
    p.add_argument("--draws", type=int, default=None, help="override [design] draws")
    p.add_argument("--interest", default=None,
                   help="comma-separated parameters of interest (overrides [design])")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: all CPU cores; 1 = serial)")
    add_scheduler_arguments(p, chunk=False)
    p.add_argument("--overwrite", action="store_true", help="replace earlier results")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..calibration.config import load_fit_config
    from ..calibration.design import run_design
    from ._output import prepare_output

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    config = load_fit_config(Path(args.config))
    over = {"draws": args.draws,
            "posterior": str(Path(args.posterior).resolve()) if args.posterior else None,
            "interest": [s.strip() for s in args.interest.split(",") if s.strip()]
            if args.interest else None}
    with prepare_output(args.out, overwrite=args.overwrite, kind="design") as folder, \
            scheduler_session(args, args.config, quiet=args.quiet) as dask_ex:
        s = run_design(config, folder.path, workers=args.workers, scheduler=dask_ex,
                       progress=not args.quiet, figures=not args.no_figures, **over)
    print(f"{s['name']}: {len(s['candidates'])} candidates, {s['draws_simulated']} draws "
          f"of the {s['knowledge']}; interest {', '.join(s['interest'])}; "
          f"{s['wall_s']:.0f} s")
    print(f"{'rank':>4}  {'EIG interest [nat]':>19}  {'EIG all [nat]':>15}  "
          "90 % width after / now  candidate")
    by = {c["candidate"]["name"]: c for c in s["candidates"]}
    for k, name in enumerate(s["ranking"], 1):
        c = by[name]
        w = ", ".join(f"{n} {v:.2f}" for n, v in c["width_ratio"].items())
        print(f"{k:>4}  {c['eig_interest']:9.3f} +- {c['eig_interest_se']:5.3f}  "
              f"{c['eig']:7.3f} +- {c['eig_se']:5.3f}  {w}  {name}"
              + ("  (saturated)" if c["saturated"] else ""))
    if s.get("batch"):
        last = s["batch"]["steps"][-1]
        if "eig_interest" in last:
            print(f"greedy batch: {' + '.join(last['candidates'])}: EIG interest "
                  f"{last['eig_interest']:.3f} +- {last['eig_interest_se']:.3f} nat")
    print(f"wrote design.json, design.nc, eig.png, bands.png to {args.out}")
    return 0
