"""``spheroid sensitivity CONFIG --out DIR``: Sobol indices (or Morris screening) of the
radius of every curve at every data time to the free parameters of a fit configuration
(thin CLI layer over :func:`spheroid.calibration.sensitivity.run_sensitivity`)."""

from __future__ import annotations

import argparse

from ..core.errors import ConfigError
from ._scheduler import add_scheduler_arguments, scheduler_session

__all__ = ["add_parser"]


def add_parser(subparsers) -> None:
    """Register the ``sensitivity`` subcommand."""
    p = subparsers.add_parser(
        "sensitivity", help="global sensitivity: first- and total-order Sobol indices "
        "(bootstrap intervals) or Morris screening of R at every data time to every "
        "parameter, over the prior box or a posterior",
        description="Variance-based sensitivity of a fit configuration's curves "
        "([sensitivity] table; needs pip install 'spheroid[design]'). Re-running with the "
        "same --out resumes from DIR/samples.zarr.")
    p.add_argument("config", nargs="?", default=None, help="fit configuration (TOML)")
    p.add_argument("--paper", default=None, metavar="NAME",
                   help="a bundled fit configuration (e.g. gel-incompressible)")
    p.add_argument("--out", default="sensitivity-out", help="output folder")
    p.add_argument("--method", choices=("sobol", "morris"), default=None,
                   help="override [sensitivity] method")
    p.add_argument("--samples", type=int, default=None,
                   help="override [sensitivity] samples (Sobol: N, a power of 2; Morris: "
                   "trajectories)")
    p.add_argument("--posterior", default=None, metavar="NC",
                   help="over the box of this posterior.nc (spheroid infer) instead of the "
                   "prior box")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: all CPU cores; 1 = serial)")
    add_scheduler_arguments(p, chunk=False)
    p.add_argument("--overwrite", action="store_true", help="replace earlier results")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..calibration.config import load_fit_config, paper_fit_path
    from ..calibration.sensitivity import run_sensitivity
    from ._output import prepare_output

    if (args.config is None) == (args.paper is None):
        raise ConfigError("give either a fit configuration CONFIG or --paper NAME")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    config = load_fit_config(paper_fit_path(args.paper) if args.paper else Path(args.config))
    over = {"method": args.method, "samples": args.samples}
    if args.posterior:
        over.update(over="posterior", posterior=str(Path(args.posterior).resolve()))
    with prepare_output(args.out, overwrite=args.overwrite, kind="sensitivity") as folder, \
            scheduler_session(args, args.config, quiet=args.quiet) as dask_ex:
        s = run_sensitivity(config, folder.path, workers=args.workers,
                            scheduler=dask_ex, progress=not args.quiet,
                            figures=not args.no_figures, **over)
    key = "mean_ST" if s["method"] == "sobol" else "mean_mu_star"
    print(f"{s['name']}: {s['method']} over {', '.join(s['parameters'])} ({s['box_kind']}); "
          f"{s['runs']} runs ({s['failed_runs']} failed), {s['wall_s']:.0f} s")
    label = ("mean total index over the data points" if s["method"] == "sobol"
             else "mean mu* over the data points [units of the output: "
                  f"{s['settings']['output']}]")
    print(f"{label}:")
    for n, v in sorted(s[key].items(), key=lambda kv: -(kv[1] or 0)):
        print(f"  {n:>10} {v:8.3f}")
    if s["method"] == "sobol":
        print(f"largest {100 * s['settings']['level']:g} % bootstrap half-width (absolute, "
              f"over the parameters and data points): S1 {s['max_S1_half_width']:.3f}, "
              f"ST {s['max_ST_half_width']:.3f}")
    print(f"wrote sensitivity.json, sensitivity.nc, sensitivity.png to {args.out}")
    return 0
