"""Run a fit configuration end to end and write its results (``spheroid fit``).

Output folder:

* ``summary.json`` — main stage ``ERR``, ``AICc``, ``n``, ``m``, ``parameters``,
  ``evaluations``, ``wall_s``, and per stage the same plus per-curve errors, the AICc
  variants, the near-optimal count, ERR at the best point with default solver settings,
  and the paper's reference values when the configuration gives them;
* ``best_parameters.toml`` — a ``spheroid run`` configuration of the first curve with the
  fitted parameters; ``runs/<stage>__<condition>.toml`` one per curve;
* ``results.csv`` — ERR and AICc per stage;
* ``evaluations_<stage>.csv`` — every evaluated parameter set with objective and status
  (``%`` in names written as ``pc``);
* ``evaluations.jsonl`` — the cache that lets an interrupted fit resume;
* ``fit_<stage>.png`` (data with error bars, best fits, bands spanned by the evaluated
  sets within the near-optimal margin), ``violins_<stage>.png`` (distribution of those
  sets) and, with several stages, ``fit_all.png`` (all curves, paper Fig 2A style).

Honesty: a best-fit value within 1 % of a bound of its range (on its scale) is flagged
(``at_bound`` per stage and ``warnings``); the spread of the near-optimal sets is called
``search_spread`` — it is where the search went, not a confidence interval. With
``profile=`` (``spheroid fit --profile``) the main stage also gets profile-likelihood
intervals and their identifiability classes (``identifiability``).
"""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.version import __version__
from ..radial.solvers.options import SolverOptions, resolve_options
from .config import FitConfig
from .objective import aicc, aicc_paper_printed
from .problem import FitProblem, Target, evaluate_point
from .search import Evaluator
from .stages import run_search, stage_problem
from .summaries import json_default

__all__ = ["run_fit", "stage_problem", "near_optimal", "bands", "bound_warnings",
           "BOUND_TOLERANCE", "SEARCH_SPREAD_NOTE"]

#: a best-fit value within this fraction of its range (on its scale) of a bound is flagged
BOUND_TOLERANCE = 0.01
SEARCH_SPREAD_NOTE = (
    "search_spread: per parameter, the [min, max] over the {n} points the search evaluated "
    "whose objective is within {pc:g} % of the best. It measures where the search went, "
    "not the uncertainty: it is not a confidence interval (see identifiability, from "
    "'spheroid fit --profile', or 'spheroid infer').")


def bound_warnings(problem: FitProblem, x, tol: float = BOUND_TOLERANCE
                   ) -> tuple[dict[str, str | None], list[str]]:
    """Per free parameter ``"low"``/``"high"``/``None``: the best value ``x`` lies within
    ``tol`` × its range (on its scale) of that bound; and one warning per flagged one."""
    flags, msgs = {}, []
    for p, v in zip(problem.free, x, strict=True):
        side = p.at_bound(float(v), tol)
        flags[p.name] = side
        if side is not None:
            b, which = (p.low, "lower") if side == "low" else (p.high, "upper")
            msgs.append(f"[{problem.name}] {p.name} = {float(v):.6g} is at its {which} "
                        f"search bound {b:g} (within {100 * tol:g} % of the range "
                        f"[{p.low:g}, {p.high:g}] on its {p.scale} scale): the best value "
                        "may lie beyond it; widen the bound unless it is a physical "
                        "limit, and report the value as a limit, not an estimate")
    return flags, msgs


def near_optimal(records: list[dict], best: float, margin: float) -> list[dict]:
    """Evaluated sets with objective ≤ (1 + margin) · best (the paper's "within 10 %")."""
    lim = best * (1.0 + margin)
    return [r for r in records if math.isfinite(r["objective"]) and r["objective"] <= lim]


def bands(records: list[dict], n_curves: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per curve, the (lower, upper) envelope of R(t) on the dense times over ``records``."""
    out = []
    for i in range(n_curves):
        arr = np.array([r["R_dense"][i] for r in records if r.get("R_dense")])
        out.append((arr.min(axis=0), arr.max(axis=0)))
    return out


def _curve_errors(problem: FitProblem, rec: dict) -> list[dict[str, Any]]:
    from .objective import residuals

    out = []
    for t, R in zip(problem.targets, rec["R"], strict=True):
        R = np.asarray(R)
        r = residuals(R[t.inverse], t.curve.R, np.full(t.curve.n, t.residual == "relative"))
        d = {"curve": t.curve.name, "condition": t.curve.condition, "n": t.curve.n,
             "ERR": float(np.sum(np.abs(r))), "R_fit": [round(float(v), 6) for v in R]}
        if t.observable != "radius" or t.curve.n != R.size:
            d.update(observable=t.observable, residual=t.residual,
                     rms_residual=float(np.sqrt(np.mean(r ** 2))),
                     t_fit=[float(v) for v in t.t_sim_unique + t.t_origin])
        out.append(d)
    return out


def _write_evaluations(path: Path, problem: FitProblem, records: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(problem.names + ["ERR", "RSS_um2", "objective", "status", "wall_s",
                                    "message"])
        for r in records:
            w.writerow([f"{v:.10g}" for v in r["x"]] +
                       [f"{r['ERR']:.10g}", f"{r['RSS']:.10g}", f"{r['objective']:.10g}",
                        r["status"], f"{r['wall_s']:.4f}", r.get("message", "")])


def _run_toml(config: FitConfig, values: dict[str, float], target: Target) -> str:
    from ..io.config import to_toml

    params = {k: values[k] for k in ("eta", "k", "gamma_c", "beta", "K") if k in values}
    params["D"] = values["L"] ** 2 if "L" in values else values["D"]
    load = target.make_load(values)
    d: dict[str, Any] = {"model": config.model, "parameters": params,
                         "initial": {"R0": target.initial_radius_value(values)}}
    ld = load.to_dict()
    if ld.get("kind") == "protocol":
        d["protocol"] = [{k: v for k, v in st.items() if k != "R_ref"} for st in ld["steps"]]
    else:
        d["load"] = {k: v for k, v in ld.items() if k != "R_ref"}
    d["time"] = {"t_end": float(target.t_sim[-1]), "output_interval": 1.0}
    law = config.law
    if law.name != "paper":
        d["growth"] = {"law": config.growth, **{n: float(values[n]) for n in
                                                 law.parameter_names if n in values}}
    header = (f"# Best fit of '{config.name}' ({config.model}) for {target.curve.name}.\n"
              f"# Simulation time 0 = day {target.t_origin:g} of the experiment.\n"
              "# Fitted values: " +
              ", ".join(f"{k} = {v:.6g}" for k, v in sorted(values.items())) + "\n")
    return header + to_toml(d)


def run_fit(config: FitConfig, out: str | Path, *, workers: int | None = None,
            executor=None, progress: bool = True, figures: bool = True,
            check_default_solver: bool = True,
            profile: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run all stages of ``config``; write the results into ``out``; return the summary.

    Re-running into the same ``out`` reuses every simulation already in
    ``out/evaluations.jsonl`` (resume after an interruption).

    ``profile`` (a dict of options of
    :func:`spheroid.calibration.profile.profile_likelihood` over the configuration's
    ``[profile]`` table, ``{}`` for those alone) adds
    the profile likelihood of every free parameter of the main stage from its best fit:
    ``identifiability`` in summary.json, ``profile_<stage>.png``, ``profile_<stage>.json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    if progress:
        from .config import print_data_report

        print_data_report(config)
    cache = out / "evaluations.jsonl"
    t0 = time.perf_counter()
    carried: dict[str, float] = {}
    stages_out = []
    plotted = []
    for stage in config.stages:
        problem = stage_problem(config, stage, carried)
        with Evaluator(problem, cache, workers=workers, executor=executor,
                       progress=progress, label=f"{config.name}:{stage.name}") as ev:
            res = run_search(ev, stage.search)
            records = ev.records()
        best = res["best"]
        values = problem.values(best["x"])
        carried.update({p.name: values[p.name] for p in problem.free})
        near = near_optimal(records, best["objective"], config.near_optimal)
        n, m = problem.n, problem.m
        st: dict[str, Any] = {
            "stage": stage.name, "model": config.model, "objective": config.objective,
            "ERR": best["ERR"], "RSS_um2": best["RSS"], "RSS_rel": best["RSS_rel"],
            "n": n, "m": m, "free": problem.names,
            "AICc": aicc(best["RSS"], n, m) if n > m + 1 else None,
            "AICc_relative_residuals": aicc(best["RSS_rel"], n, m) if n > m + 1 else None,
            "AICc_paper_printed_formula": aicc_paper_printed(best["ERR"], n, m)
            if n > m + 1 else None,
            "parameters": values, "evaluations": res["evaluations"],
            "simulated": res["simulated"], "cached": res["cached"], "failed": res["failed"],
            "wall_s": res["wall_s"], "search": stage.search,
            "near_optimal_margin": config.near_optimal, "near_optimal_count": len(near),
            "curves": _curve_errors(problem, best),
            "solver": {k: v for k, v in config.options.to_dict().items() if v is not None},
        }
        if check_default_solver:
            fine = FitProblem(problem.model, problem.targets, problem.free, problem.fixed,
                              objective=problem.objective, options=SolverOptions(),
                              name=problem.name, growth=problem.growth)
            chk = evaluate_point(fine, best["x"])
            st["ERR_default_solver"] = chk["ERR"]
            dflt = resolve_options(SolverOptions(), problem.model)
            st["default_solver"] = f"SolverOptions() (N = {dflt.N}, dt_max = {dflt.dt_max:g})"
        ref = (config.paper or {}).get("parameters") or {}
        if stage is config.stages[0] and ref and all(nm in ref for nm in problem.names):
            at_paper = evaluate_point(problem, [float(ref[nm]) for nm in problem.names])
            st["ERR_at_paper_parameters"] = at_paper["ERR"]
            st["status_at_paper_parameters"] = at_paper["status"]
            st["curves_at_paper_parameters"] = (_curve_errors(problem, at_paper)
                                                if at_paper["R"] else None)
        st["at_bound"], st["warnings"] = bound_warnings(problem, best["x"])
        if near and len(problem.names):
            st["search_spread"] = {
                nm: [float(min(r["x"][j] for r in near)), float(max(r["x"][j] for r in near))]
                for j, nm in enumerate(problem.names)}
            st["search_spread_note"] = SEARCH_SPREAD_NOTE.format(
                pc=100 * config.near_optimal, n=len(near))
        if profile is not None and stage is config.stages[0]:
            prof = _profile(out, problem, best, {**config.profile, **profile}, workers,
                            executor, progress, figures, _safe(stage.name))
            st["identifiability"] = prof.to_dict()
        _write_evaluations(out / f"evaluations_{_safe(stage.name)}.csv", problem, records)
        for t in problem.targets:
            fname = _safe(f"{stage.name}__{t.curve.condition}")
            (out / "runs" / f"{fname}.toml").write_text(_run_toml(config, values, t))
        if figures:
            _figures(out, problem, best, near, _safe(stage.name))
        plotted.append((problem, best, near))
        stages_out.append(st)
    if figures and len(plotted) > 1:
        _figure_all(out, plotted, config)
    main = stages_out[0]
    if "identifiability" in main:
        ident = {"identifiability": main["identifiability"]}
    else:
        ident = {}
    summary = {
        "name": config.name, "model": config.model, "objective": config.objective,
        "growth_law": config.growth, "growth_law_dissipative": config.law.dissipative,
        "ignored_parameters": list(config.law.ignored()),
        "ERR": main["ERR"], "AICc": main["AICc"], "AICc_at": "search-best",
        "n": main["n"], "m": main["m"],
        "parameters": dict(main["parameters"], **carried),
        "evaluations": sum(s["evaluations"] for s in stages_out),
        "simulated": sum(s["simulated"] for s in stages_out),
        "wall_s": time.perf_counter() - t0,
        "error_measure": ("ERR = sum_i |R(t_i) - R_i| / R_i over all curves of the main "
                          "stage; AICc = n ln(RSS/n) + 2m + 2m(m+1)/(n-m-1) with RSS = "
                          "sum_i (R(t_i) - R_i)^2 in um^2 (absolute residuals), m = number "
                          "of fitted parameters of the main stage; with observables other "
                          "than the radius, ERR sums each point's residual as its "
                          "observable declares it (absolute for fractions), and the "
                          "objective 'profiled' is -log L with one Gaussian sigma per "
                          "observable at its maximum"),
        "time_origin": ("each curve is simulated from its first data point or its stated "
                        "t_start (t_sim = t - t_0, R(0) = first radius or stated R0; "
                        "curves sharing load, R0 and t_start share one simulation); "
                        "release times are on the "
                        f"{_ORIGIN_TEXT[_origin(config)]} axis"),
        "at_bound": main["at_bound"],
        "warnings": [w for s in stages_out for w in s["warnings"]],
        "paper": config.paper, "stages": stages_out, "source": config.source,
        "observables": _observables(config),
        "data_rows_dropped": list(config.data_report),
        "spheroid_version": __version__,
        **ident,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=json_default) + "\n")
    first = config.stages[0].targets[0]
    (out / "best_parameters.toml").write_text(
        _run_toml(config, summary["parameters"], first))
    with (out / "results.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["stage", "model", "n", "m", "ERR", "RSS_um2", "AICc",
                    "AICc_paper_printed_formula", "evaluations", "wall_s"])
        for s in stages_out:
            w.writerow([s["stage"], s["model"], s["n"], s["m"], f"{s['ERR']:.6g}",
                        f"{s['RSS_um2']:.6g}", s["AICc"] and f"{s['AICc']:.6g}",
                        s["AICc_paper_printed_formula"] and
                        f"{s['AICc_paper_printed_formula']:.6g}",
                        s["evaluations"], f"{s['wall_s']:.1f}"])
    return summary


def _observables(config: FitConfig) -> list[str]:
    return list(dict.fromkeys(t.observable for s in config.stages for t in s.targets))


_ORIGIN_TEXT = {"experiment": "day-of-experiment", "first_point": "time-since-first-point"}


def _origin(config: FitConfig) -> str:
    for s in config.stages:
        for t in s.targets:
            return t.release_origin
    return "experiment"


def _safe(name: str) -> str:
    """A file-name-safe form of a stage/condition name ('gel-0.7%' -> 'gel-0.7pc')."""
    return name.replace("%", "pc").replace("/", "_").replace(" ", "_")


def _figure_all(out: Path, plotted, config: FitConfig) -> None:
    import matplotlib.pyplot as plt

    from ..plotting.fit import plot_fit_stages

    fig = plot_fit_stages(plotted, title=f"{config.name}: all stages (bands: search spread,"
                          f" evaluated sets within {100 * config.near_optimal:g} % of each "
                          "stage's best; not a confidence band)")
    fig.savefig(out / "fit_all.png", dpi=110)
    plt.close(fig)


def _figures(out: Path, problem: FitProblem, best: dict, near: list[dict],
             stage: str) -> None:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..plotting.fit import plot_fit, plot_violins

    fig = plot_fit(problem, best, near)
    fig.savefig(out / f"fit_{stage}.png", dpi=110)
    plt.close(fig)
    if len(near) >= 2:
        fig = plot_violins(problem.names, near, title="search spread: evaluated sets near "
                           "the best (not a confidence interval)")
        fig.savefig(out / f"violins_{stage}.png", dpi=110)
        plt.close(fig)


def _profile(out: Path, problem: FitProblem, best: dict, options: dict[str, Any], workers,
             executor, progress: bool, figures: bool, stage: str):
    """Profile likelihoods of the main stage from its best point (``--profile``)."""
    from .profile import profile_likelihood

    opts = dict(options)
    opts.setdefault("workers", 1 if executor is None and workers is None else workers)
    res = profile_likelihood(problem, best=best["x"], executor=executor,
                             cache_path=out / "evaluations.jsonl", progress=progress,
                             **opts)
    (out / f"profile_{stage}.json").write_text(json.dumps(res.to_dict(), indent=2) + "\n")
    if figures:
        import matplotlib
        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        from ..plotting.profile import plot_profiles_likelihood

        fig = plot_profiles_likelihood(res, title=f"{problem.name}: profile likelihoods "
                                       f"({100 * res.level:g} % threshold)")
        fig.savefig(out / f"profile_{stage}.png", dpi=110)
        plt.close(fig)
    return res
