"""``spheroid infer``: Bayesian calibration of a fit configuration (thin CLI layer).

``spheroid infer CONFIG --out DIR`` takes the TOML of ``spheroid fit`` plus an optional
``[inference]`` table (:mod:`spheroid.calibration.infer_settings`); ``spheroid infer --paper NAME
--out DIR`` runs a bundled paper fit. Re-running the same command resumes from the
checkpoint in DIR.
"""

from __future__ import annotations

import argparse
import math
import sys

from ..core.errors import ConfigError
from ._scheduler import add_scheduler_arguments, scheduler_session, scheduler_workers
from .compare import add_compare_arguments

__all__ = ["add_parser"]


#: exit code of a run that finished but whose chains did not converge within the budget
NOT_CONVERGED_EXIT = 3


def add_parser(subparsers) -> None:
    """Register the ``infer`` subcommand."""
    p = subparsers.add_parser(
        "infer", help="Bayesian calibration: posterior of the parameters of a fit "
        "configuration (emcee, or dynesty nested sampling with the evidence), with "
        "convergence check, PSIS-LOO and figures",
        description="Sample the posterior of the first stage of a fit configuration. "
        "Needs pip install 'spheroid[infer]'. Re-running with the same --out resumes "
        "from DIR/checkpoint.npz.")
    p.add_argument("config", nargs="?", default=None,
                   help="fit configuration (TOML) with an optional [inference] table")
    p.add_argument("--paper", default=None, metavar="NAME",
                   help="a bundled configuration of the paper's fits (the names of "
                   "spheroid fit --paper, e.g. gel-incompressible)")
    p.add_argument("--out", default=None, help="output folder (default: ./infer-out)")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: all CPU cores; 1 = serial)")
    p.add_argument("--noise", default=None, help="override [inference] noise")
    p.add_argument("--seed", type=int, default=None, help="override [inference] seed")
    p.add_argument("--walkers", type=int, default=None, help="override [inference] walkers")
    p.add_argument("--max-evaluations", type=int, default=None,
                   help="override [inference] budget.evaluations")
    p.add_argument("--max-wall", type=float, default=None, metavar="SECONDS",
                   help="override [inference] budget.wall_s")
    p.add_argument("--overwrite", action="store_true",
                   help="replace earlier results in --out (and its checkpoint) and start "
                   "afresh")
    p.add_argument("--profile", action="store_true",
                   help="also compute profile likelihoods and fill 'identifiability' per "
                   "parameter (profile.json, profile.png; minutes per parameter)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_scheduler_arguments(p)
    add_compare_arguments(p)
    p.set_defaults(func=_cmd_infer)


def _cmd_infer(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..calibration.config import load_fit_config, paper_fit_path
    from ..calibration.infer import run_inference

    if args.compare:
        if args.config is not None or args.paper is not None:
            raise ConfigError("--compare DIR ... compares finished runs; give no CONFIG or "
                              "--paper with it")
        from ..calibration.compare import run_compare

        return run_compare(args)
    if (args.config is None) == (args.paper is None):
        raise ConfigError("give either a fit configuration CONFIG or --paper NAME (or "
                          "--compare DIR1 DIR2 ...)")
    source = paper_fit_path(args.paper) if args.paper else Path(args.config)
    config = load_fit_config(source)
    budget = dict(config.inference.get("budget", {}))
    if args.max_evaluations is not None:
        budget["evaluations"] = args.max_evaluations
    if args.max_wall is not None:
        budget["wall_s"] = args.max_wall
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    out = args.out or "infer-out"
    from ..calibration.infer_settings import inference_settings
    from .fit import _warn_cost

    _warn_cost(config)
    from ._guard import infer_fingerprint
    from ._output import prepare_output

    settings = inference_settings(config.inference, noise=args.noise, seed=args.seed,
                                  walkers=args.walkers, budget=budget or None)
    with prepare_output(out, overwrite=args.overwrite, kind="infer",
                        fingerprint=infer_fingerprint(config, settings.to_dict())) as folder, \
            scheduler_session(args, source, quiet=args.quiet) as dask_ex:
        from ..sweeps import Mapper

        mapper = Mapper(dask_ex) if dask_ex is not None else None
        s = run_inference(config, folder.path, executor=mapper,
                          workers=scheduler_workers(dask_ex, args.workers)
                          if dask_ex is not None else args.workers,
                          overwrite=args.overwrite,
                          progress=not args.quiet, figures=not args.no_figures,
                          profile=args.profile, noise=args.noise, seed=args.seed,
                          walkers=args.walkers, budget=budget or None)
    conv = "converged" if s["converged"] else "NOT CONVERGED"
    print(f"{s['name']} ({s['model']}, noise {s['noise']}): {conv} - {s['convergence']}")
    if s["sampler"] == "nested":
        print(f"{s['n_samples']} equal-weight posterior draws from nested sampling "
              f"({s['nlive']} live points, {s['iterations']} iterations), "
              f"{s['evaluations']} evaluations, {s['wall_s']:.0f} s; log evidence = "
              f"{s['log_evidence']:.3f} +- {s['log_evidence_err']:.3f}")
    else:
        print(f"{s['n_samples']} posterior draws from {s['walkers']} walkers x {s['steps']} "
              f"steps (burn-in {s['burn_in']}, thin {s['thin']}), {s['evaluations']} "
              f"evaluations, {s['wall_s']:.0f} s")
    print(f"{'parameter':>12} {'median':>10} {'90 % interval':>24} {'r_hat':>6} "
          f"{'ess':>6}  identifiability")
    for name, d in s["parameters"].items():
        r = d["r_hat"]
        ident = d.get("identifiability")
        if isinstance(ident, dict):
            w = ident.get("width_decades")
            ident = ident.get("label", ident.get("classification", "")) + (
                f" ({w:.2f} decades)" if w is not None else "")
        else:
            ident = ident or "-"
        print(f"{name:>12} {d['median']:10.4g} [{d['q05']:10.4g}, {d['q95']:10.4g}] "
              f"{(r if r is not None else math.nan):6.3f} {d['ess_bulk']:6.0f}  {ident}")
    aic = s["AICc"]
    print(f"elpd_loo = {s['elpd_loo']:.2f} +- {s['elpd_loo_se']:.2f}; ERR_best = "
          f"{s['ERR_best']:.4f}; AICc = {'-' if aic is None else format(aic, '.4f')} (at "
          "the smallest RSS among the initial fit and the posterior draws)")
    if s["stages_not_inferred"]:
        print(f"sampled stage {s['stage']!r} only (the shared parameters); not sampled: "
              f"{', '.join(s['stages_not_inferred'])} (use spheroid fit for those)")
    written = ["posterior.nc", "summary.json"]
    if not args.no_figures:
        written += ["corner.png", "predictive.png"]
    if args.profile:
        written += ["profile.json", "profile.png"]
    print(f"wrote {', '.join(written)} to {out}")
    if not s["converged"]:
        print("spheroid infer: warning: the chains did not converge within the budget "
              "(summary.json: converged = false); raise the budget and re-run into the same "
              "folder to resume", file=sys.stderr)
    return 0 if s["converged"] else NOT_CONVERGED_EXIT
