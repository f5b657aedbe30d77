"""``spheroid fit``: calibrate the model against spheroid-radius data (thin CLI layer)."""

from __future__ import annotations

import argparse
import json
import math
import tomllib
from pathlib import Path

from ..core.errors import ConfigError
from ._scheduler import add_scheduler_arguments, scheduler_session, scheduler_workers

__all__ = ["add_parser"]

#: search methods of ``--search`` (the keys of ``spheroid.calibration.config._SEARCH``)
SEARCH_METHODS = ("grid", "de", "multistart")


def add_parser(subparsers) -> None:
    """Register the ``fit`` subcommand (cheap: the fitting modules load when it runs)."""
    p = subparsers.add_parser(
        "fit", help="fit parameters to spheroid-radius data (a fit TOML or a bundled paper "
        "fit)", description="Fit model parameters to growth curves. Re-running with the "
        "same --out resumes: finished simulations are read from DIR/evaluations.jsonl. "
        "A folder holding other results, or a fit of another configuration, is refused "
        "(naming what differs).")
    p.add_argument("config", nargs="?", default=None, help="fit configuration (TOML)")
    p.add_argument("--paper", default=None, metavar="NAME",
                   help="run a bundled configuration reproducing the paper's fits "
                   "(`spheroid info` lists them, e.g. gel-incompressible)")
    p.add_argument("--out", required=False, default=None,
                   help="output folder (default: ./fit-out)")
    p.add_argument("--overwrite", action="store_true",
                   help="delete the earlier results in --out and start over (default: "
                   "resume a fit in the same folder)")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: all CPU cores)")
    p.add_argument("--params", default=None,
                   help="summary.json or best_parameters.toml of an earlier fit: its "
                   "parameters replace the fixed values (e.g. gel fit -> release fit)")
    p.add_argument("--search", choices=SEARCH_METHODS, default=None,
                   help="search method of every stage: the paper's coarse-then-fine grid, "
                   "differential evolution, or multistart least squares (default: as "
                   "configured). A stage configured with another method uses its options "
                   "for this method if it has them, else this method's defaults, and says "
                   "so in a warning")
    p.add_argument("--maxiter", type=int, default=None,
                   help="override the generations of every differential-evolution stage")
    p.add_argument("--profile", action="store_true",
                   help="also compute the profile likelihood of every free parameter of "
                   "the main stage: 95 %% intervals and identifiability classes in "
                   "summary.json ('identifiability') and profile_<stage>.png")
    p.add_argument("--profile-points", type=int, default=None, metavar="N",
                   help="grid values per parameter of --profile (default: the "
                   "configuration's [profile] points, else 11)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_scheduler_arguments(p)
    p.set_defaults(func=_cmd_fit)


def _read_params(path: str) -> dict[str, float]:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--params file {path!r} does not exist")
    try:
        if p.suffix == ".json":
            d = json.loads(p.read_text()).get("parameters")
        else:
            d = tomllib.loads(p.read_text()).get("parameters")
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--params file {path!r} is not valid "
                          f"{'JSON' if p.suffix == '.json' else 'TOML'}: {exc}") from None
    except AttributeError:
        d = None
    if not isinstance(d, dict):
        raise ConfigError(f"--params file {path!r} has no 'parameters' table")
    out = {}
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"--params file {path!r}: parameter {k!r} = {v!r} is not a "
                              "finite number")
        out[k] = float(v)
    return out


def _warn_cost(config) -> None:
    import warnings

    from ..core.errors import SpheroidWarning
    from ..radial.solvers.cost import fit_cost_warning

    text = fit_cost_warning(config)
    if text:
        warnings.warn(text, SpheroidWarning, stacklevel=2)


def _cmd_fit(args: argparse.Namespace) -> int:
    from ..calibration.config import load_fit_config, paper_fit_path
    from ..calibration.fit import run_fit
    from ._guard import fit_fingerprint
    from ._output import prepare_output

    if (args.config is None) == (args.paper is None):
        raise ConfigError("give either a fit configuration CONFIG or --paper NAME")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.maxiter is not None and args.maxiter < 1:
        raise ConfigError(f"--maxiter must be >= 1, got {args.maxiter}")
    source = paper_fit_path(args.paper) if args.paper else Path(args.config)
    override = _read_params(args.params) if args.params else None
    config = load_fit_config(source, override_fixed=override, method=args.search)
    if args.maxiter is not None:
        stages = [st for st in config.stages if st.search.get("method") == "de"]
        if not stages:
            raise ConfigError("--maxiter applies to differential-evolution stages, and this "
                              "fit has none; add --search de or drop --maxiter")
        for st in stages:
            st.search["maxiter"] = int(args.maxiter)
    out = args.out or "fit-out"
    _warn_cost(config)
    if args.profile and args.profile_points is not None and args.profile_points < 2:
        raise ConfigError(f"--profile-points must be >= 2, got {args.profile_points}")
    # over the configuration's [profile] table (run_fit reads it)
    profile = ({} if args.profile_points is None else {"points": args.profile_points}) \
        if args.profile else None
    with prepare_output(out, overwrite=args.overwrite, kind="fit",
                        fingerprint=fit_fingerprint(config)) as folder, \
            scheduler_session(args, source, quiet=args.quiet) as dask_ex:
        from ..sweeps import Mapper

        mapper = Mapper(dask_ex) if dask_ex is not None else None
        summary = run_fit(config, folder.path, executor=mapper,
                          workers=scheduler_workers(dask_ex, args.workers)
                          if dask_ex is not None else args.workers,
                          progress=not args.quiet, figures=not args.no_figures,
                          profile=profile)
    aic = summary["AICc"]
    print(f"{summary['name']}: ERR = {summary['ERR']:.4f} (n = {summary['n']}, m = "
          f"{summary['m']}), AICc = {aic if aic is None else round(aic, 4)}, "
          f"{summary['evaluations']} evaluations ({summary['simulated']} simulated), "
          f"{summary['wall_s']:.0f} s")
    ref = summary.get("paper") or {}
    if "ERR" in ref and math.isfinite(summary["ERR"]):
        print(f"paper: ERR = {ref['ERR']}; ratio = {summary['ERR'] / ref['ERR']:.3f}")
    for st in summary["stages"][1:]:
        print(f"  stage {st['stage']}: ERR = {st['ERR']:.4f}, " + ", ".join(
            f"{k} = {st['parameters'][k]:.4g}" for k in st["free"]))
    print("parameters: " + ", ".join(f"{k} = {v:.4g}" for k, v in
                                     sorted(summary["parameters"].items())))
    for w in summary["warnings"]:
        print(f"warning: {w}")
    spread = summary["stages"][0].get("search_spread")
    if spread:
        print("search spread (evaluated sets within "
              f"{100 * summary['stages'][0]['near_optimal_margin']:g} % of the best; not a "
              "confidence interval): " + ", ".join(
                  f"{k} in [{lo:.4g}, {hi:.4g}]" for k, (lo, hi) in spread.items()))
    if "identifiability" in summary:
        from ..calibration.profile import table_from_dict

        idf = summary["identifiability"]
        print(f"profile likelihood ({100 * idf['level']:g} % intervals, {idf['noise']} "
              "noise on the relative residuals; see summary.json 'identifiability'):")
        print(table_from_dict(summary["identifiability"]))
    print(f"wrote summary.json, best_parameters.toml, results.csv, evaluations_*.csv, "
          f"figures to {out}")
    return 0
