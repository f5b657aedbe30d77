"""Speed of ``spheroid design``, ``spheroid sensitivity`` and the nested-sampling evidence
on the paper's gel fit (targets: 20 candidates x 2,000 posterior draws <= 5 min;
Sobol indices of 7 parameters to <= 5 % bootstrap half-width <= 5 min; the nested
evidence of the 8-dimensional gel fit <= 15 min, all on 2 cores).

    python benchmarks/design.py --design gel-post/posterior.nc [--design-out DIR]  # 20 candidates
    python benchmarks/design.py --sobol [--samples 2048] [--sobol-posterior gel-post/posterior.nc]
    python benchmarks/design.py --sobol-solvers 100    # cost / accuracy of coarser solver settings
    python benchmarks/design.py --nested [--nlive 150 --max-wall 900] [--compare gel-post]
    python benchmarks/design.py --check [--seeds 1 --workers 1]    # user-style design check

Each part prints its wall time next to a baseline measured in the same run: the serial
cost of the same simulations (a few points timed in this process, scaled to the part's
number of simulations), i.e. what the part would take without the sweep engine's workers
and (for the design) without sharing one simulation per draw between candidates that
differ only in days or replicates.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DESIGN_TOML = ROOT / "docs" / "design" / "gel-next-experiment.toml"


def _load():
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    return os.getloadavg()[0]


def bench_design(posterior: str, workers: int, draws: int, keep: str | None = None) -> dict:
    from spheroid.calibration.config import load_fit_config
    from spheroid.calibration.design import candidates_from, run_design
    from spheroid.calibration.design_observables import ExperimentTask
    from spheroid.calibration.infer import build_posterior
    from spheroid.calibration.infer_settings import inference_settings

    cfg = load_fit_config(DESIGN_TOML)
    problem, _, _ = build_posterior(cfg, inference_settings(cfg.inference))
    cands = candidates_from(cfg.design, [0.0, 1.0], 75.0)
    # baseline: one simulation per candidate per draw, serially, at the paper's values
    task = ExperimentTask(problem, [c.experiment for c in cands])
    point = dict(zip(problem.names, [0.8, 2.5, 0.8, 65.0, 0.0, 0.32, 0.82], strict=True))
    t = time.perf_counter()
    for _ in range(3):
        task(point)
    per_draw = (time.perf_counter() - t) / 3
    load0 = _load()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        s = run_design(cfg, Path(keep) if keep else Path(tmp) / "o", workers=workers,
                       posterior=str(Path(posterior).resolve()),
                       draws=draws, progress=False, figures=True)
        wall = time.perf_counter() - t
    return {"part": "design", "candidates": len(cands), "draws": draws,
            "conditions_simulated": s["simulations"]["conditions"],
            "simulations": s["simulations"]["total"], "workers": workers,
            "wall_s": wall, "simulation_wall_s": s["simulations"]["wall_s"],
            "eig_wall_s": s["eig_wall_s"],
            "baseline_serial_s": per_draw * draws, "target_s": 300.0,
            "load_before": load0, "load_after": _load(),
            "ranking_top3": s["ranking"][:3]}


def bench_sobol(samples: int, workers: int, posterior: str | None,
                output: str = "log", keep: str | None = None,
                max_steps: int | None = None) -> dict:
    """Sobol indices of the gel fit's 7 parameters over the prior box (or a posterior's
    box). Half-width = SALib's ``*_conf``: the half-width of the 95 % bootstrap interval,
    absolute; the figure reported is the largest over S1 and ST, the 7 parameters and the
    25 data points with variance (R(t0) = R0 has none). Baselines in the same run: the
    serial cost (a few points timed here x the number of runs), and the half-width of the
    same simulations analysed as R [um] (``output = "linear"``) with a failed point
    replaced whole (the analysis before ln R and per-curve replacement)."""
    import numpy as np

    from spheroid.calibration.config import load_fit_config, paper_fit_path
    from spheroid.calibration.design_observables import Experiment
    from spheroid.calibration.infer import build_posterior
    from spheroid.calibration.infer_settings import inference_settings
    from spheroid.calibration.sensitivity import (
        _TargetTask,
        curve_inputs,
        reused_rows,
        run_sensitivity,
        sobol_analyse,
    )
    from spheroid.sweeps import open_results

    cfg = load_fit_config(paper_fit_path("gel-incompressible"))
    problem, _, _ = build_posterior(cfg, inference_settings(cfg.inference))
    exps = [Experiment.make({"kind": "free"}, t.initial_radius, t.t_sim.tolist())
            for t in problem.targets]
    task = _TargetTask(problem, list(problem.targets), exps)
    rng = np.random.default_rng(1)
    pts = [{p.name: p.from_unit(rng.uniform(*p.unit_bounds)) for p in problem.free}
           for _ in range(40)]
    task(pts[0])                                        # compile
    _old_point(problem, exps, pts[0])
    # serial cost per point (3 curves), interleaved: the row path (R at the data times)
    # against the previous path (a whole Solution per curve, then the observable)
    t_new = t_old = 0.0
    for pt in pts:
        t = time.perf_counter()
        task(pt)
        t_new += time.perf_counter() - t
        t = time.perf_counter()
        _old_point(problem, exps, pt)
        t_old += time.perf_counter() - t
    per_point, per_point_old = t_new / len(pts), t_old / len(pts)
    load0 = _load()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(keep) if keep else Path(tmp) / "o"
        t = time.perf_counter()
        over = ({"over": "posterior", "posterior": str(Path(posterior).resolve())}
                if posterior else {})
        if max_steps:
            over["solver"] = {"max_steps": max_steps}
        s = run_sensitivity(cfg, folder, workers=workers, samples=samples,
                            output=output, progress=False, figures=bool(keep), **over)
        wall = time.perf_counter() - t
        load1 = _load()
        ds = open_results(folder / "samples.zarr")
        Y = np.asarray(ds["Y"].values, dtype=float)
        from SALib.sample import sobol as sobol_sample  # the same design, reproduced

        names = s["parameters"]
        U = sobol_sample.sample({"num_vars": len(names), "names": names,
                                 "bounds": [s["box"][n] for n in names]}, samples,
                                calc_second_order=False, seed=s["settings"]["seed"])
        # the curve runs the store leaves out (reused from another row), filled in
        src = reused_rows(U, names, [curve_inputs(problem, t) for t in problem.targets])
        start = 0
        for c, e in enumerate(exps):
            n = len(e.times)
            Y[:, start:start + n] = Y[src[:, c], start:start + n]
            start += n
        ok = np.all(np.isfinite(Y), axis=1)
        Ylin = np.where(ok[:, None], Y, np.nanmean(np.where(ok[:, None], Y, np.nan), axis=0))
        base = sobol_analyse(names, [s["box"][n] for n in names], U, Ylin,
                             resamples=s["settings"]["resamples"], seed=s["settings"]["seed"])
    base_hw = float(max(np.nanmax(base["S1_conf"]), np.nanmax(base["ST_conf"])))
    return {"part": "sobol", "box": s["box_kind"], "output": s["observable"],
            "parameters": len(s["parameters"]), "samples": samples,
            "runs": s["runs"], "failed_runs": s["failed_runs"],
            "failed_curve_runs": s["failed_curve_runs"], "workers": workers,
            "solver": {**{k: getattr(problem.options, k) for k in ("N", "dt_max")},
                       "max_steps": max_steps or s["settings"]["max_steps"]},
            "wall_s": wall,
            "curve_runs": s["curve_runs"],
            "serial_ms_per_point": 1e3 * per_point,
            "baseline_serial_ms_per_point": 1e3 * per_point_old,
            # the same design serially: every curve of every row on the Solution path
            # (before), and the row path with the reused curve runs (now)
            "baseline_serial_s": per_point_old * s["runs"],
            "serial_s": per_point * s["runs"] * s["curve_runs"]["simulated"]
            / s["curve_runs"]["of"],
            "max_half_width": s["max_half_width"],
            "max_ST_half_width": s["max_ST_half_width"],
            "max_S1_half_width": s["max_S1_half_width"],
            "half_width": s["half_width"],
            "baseline_linear_R_max_half_width": base_hw,
            "target_s": 300.0, "target_half_width": 0.05,
            "load_before": load0, "load_after": load1,
            "mean_ST": s["mean_ST"]}


def _old_point(problem, exps, point):
    """One point's 3 curves as the sensitivity runs made them before: a whole Solution per
    curve (simulate_on_context), then the radius observable at the data times."""
    from spheroid.calibration.design_observables import observe
    from spheroid.radial.solvers.batch import simulate_on_context

    values = dict(problem.fixed, **point)
    for t, e in zip(problem.targets, exps, strict=True):
        try:
            sol = simulate_on_context(
                problem.tumour_parameters(values), t.make_load(values), e.R0,
                float(e.times[-1]), model=problem.model, options=problem.options,
                t_eval=list(e.times), growth=problem.growth,
                growth_parameters=problem.growth_parameters(values))
            observe(sol, e.observable, e.times, values)
        except Exception:  # noqa: BLE001 - a failed point costs what it costs
            pass


SOLVER_GRID = ({"N": 40, "dt_max": 0.05}, {"N": 25, "dt_max": 0.2}, {"N": 25, "dt_max": 1.0},
               {"N": 15, "dt_max": 0.5}, {"N": 10, "dt_max": 0.5})


def bench_sobol_solvers(points: int) -> dict:
    """Which solver settings the Sobol runs can use: serial cost per parameter point (the
    3 curves) over ``points`` draws of the prior box, and the largest and 99th-percentile
    change of ln R at the data times against the fit's own [solver] (N = 40, dt_max =
    0.05, first row), for each setting of SOLVER_GRID."""
    import numpy as np

    from spheroid.calibration.config import load_fit_config, paper_fit_path
    from spheroid.calibration.design_observables import Experiment
    from spheroid.calibration.infer import build_posterior
    from spheroid.calibration.infer_settings import inference_settings
    from spheroid.calibration.sensitivity import _TargetTask

    cfg = load_fit_config(paper_fit_path("gel-incompressible"))
    rng = np.random.default_rng(3)
    rows, ref = [], None
    load0 = _load()
    for solver in SOLVER_GRID:
        problem, _, _ = build_posterior(cfg, inference_settings(dict(cfg.inference,
                                                                     solver=solver)))
        if ref is None:
            pts = [{p.name: p.from_unit(rng.uniform(*p.unit_bounds)) for p in problem.free}
                   for _ in range(points)]
        exps = [Experiment.make({"kind": "free"}, t.initial_radius, t.t_sim.tolist())
                for t in problem.targets]
        task = _TargetTask(problem, list(problem.targets), exps)
        task(pts[0])                                    # compile
        t = time.perf_counter()
        Y = np.array([task(pt)["Y"] for pt in pts])
        per_point = (time.perf_counter() - t) / len(pts)
        failed = int((~np.isfinite(Y)).any(axis=1).sum())
        with np.errstate(invalid="ignore"):
            L = np.log(np.maximum(Y, 1e-3 * np.concatenate(
                [np.full(n, e.R0) for e, n in zip(exps, task.sizes, strict=True)])))
        ref = L if ref is None else ref
        d = np.nanmax(np.abs(L - ref), axis=1)
        rows.append({"solver": solver, "per_point_ms": 1e3 * per_point,
                     "failed_points": failed,
                     "max_dlnR": float(np.nanmax(d)), "p99_dlnR": float(np.nanquantile(d, 0.99)),
                     "median_dlnR": float(np.nanmedian(d))})
    return {"part": "sobol-solvers", "points": points, "rows": rows,
            "load_before": load0, "load_after": _load()}


def bench_nested(nlive: int, max_wall: float, workers: int, compare: str | None) -> dict:
    from spheroid.calibration import run_inference
    from spheroid.calibration.config import load_fit_config, paper_fit_path

    cfg = load_fit_config(paper_fit_path("gel-incompressible"))
    load0 = _load()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        s = run_inference(cfg, Path(tmp) / "o", workers=workers, progress=True,
                          figures=False, sampler="nested", nlive=nlive,
                          budget={"wall_s": max_wall},
                          # a prior draw can need millions of steps (a stiff corner of
                          # the 8-d box): such a point counts as failed (likelihood 0)
                          solver=dict(cfg.inference.get("solver", {}), max_steps=5000))
        wall = time.perf_counter() - t
    out = {"part": "nested", "nlive": nlive, "max_steps": 5000, "workers": workers, "wall_s": wall,
           "sampler_wall_s": s["sampler_wall_s"], "evaluations": s["evaluations"],
           "log_evidence": s["log_evidence"], "log_evidence_err": s["log_evidence_err"],
           "converged": s["converged"], "convergence": s["convergence"],
           "target_s": 900.0, "load_before": load0, "load_after": _load(),
           "medians": {k: v["median"] for k, v in s["parameters"].items()},
           "q05": {k: v["q05"] for k, v in s["parameters"].items()},
           "q95": {k: v["q95"] for k, v in s["parameters"].items()}}
    if compare:
        ref = json.loads((Path(compare) / "summary.json").read_text())
        out["emcee_medians"] = {k: v["median"] for k, v in ref["parameters"].items()}
        out["emcee_converged"] = ref["converged"]
    return out


# ------------------------------------------------------------- the user-style design check
CHECK_TRUTH = {"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "L": 65.0, "beta": 0.0, "c_H": 0.5}
CHECK_SIGMA = 0.03          # relative noise of every measurement (error bars sigma R)
CHECK_DAYS = [0.0, 2.0, 4.0, 6.0]


def _check_curve(folder: Path, name: str, load: dict, seed: int) -> dict:
    """Synthetic data of one experiment from CHECK_TRUTH (relative noise CHECK_SIGMA, error
    bars sigma R) written as CSV; returns the [[stage.curves]] entry."""
    import numpy as np

    import spheroid as sp
    from spheroid.calibration.design_observables import Experiment

    e = Experiment.make(load, 50.0, CHECK_DAYS)
    truth = CHECK_TRUTH
    sol = sp.simulate(sp.Parameters(eta=truth["eta"], k=truth["k"], gamma_c=truth["gamma_c"],
                                    D=truth["L"] ** 2, beta=truth["beta"]),
                      e.make_load(truth), 50.0, CHECK_DAYS[-1], t_eval=CHECK_DAYS,
                      options=sp.SolverOptions(N=12, dt_max=0.25), output_interval=None)
    rng = np.random.default_rng(seed)
    R = sol.radius_at(np.array(CHECK_DAYS)) * (1 + CHECK_SIGMA * rng.standard_normal(4))
    R[0] = 50.0
    path = folder / f"{name}-{seed}.csv"
    with open(path, "w") as fh:
        fh.write("t,R,lower,upper\n")
        for t, r in zip(CHECK_DAYS, R, strict=True):
            fh.write(f"{t:.10g},{r:.10g},{r * (1 - CHECK_SIGMA):.10g},"
                     f"{r * (1 + CHECK_SIGMA):.10g}\n")
    return {"file": str(path), "condition": name,
            "load": {k: v for k, v in load.items()}}


def _check_config(curves: list[dict], design: dict | None = None) -> dict:
    cfg = {"name": "design-check", "model": "incompressible",
           "solver": {"N": 12, "dt_max": 0.25},
           "fixed": {k: v for k, v in CHECK_TRUTH.items() if k not in ("k", "c_H")},
           "stage": [{"name": "fit",
                      "parameters": {"k": {"low": 0.5, "high": 10.0},
                                     "c_H": {"low": 0.05, "high": 5.0}},
                      "search": {"method": "de", "maxiter": 4, "popsize": 4},
                      "curves": curves}],
           "inference": {"noise": "error_bars", "walkers": 12, "init": "prior",
                         "check_every": 50, "seed": 0}}
    if design:
        cfg["design"] = design
    return cfg


def _width(post_nc: Path, name: str, groups: int = 4) -> tuple[float, float]:
    """90 % interval width of ``name`` in log10 (its sampling coordinate) and a Monte-Carlo
    error (spread of the width over ``groups`` groups of walkers / sqrt(groups))."""
    import numpy as np
    import xarray as xr

    x = np.log10(np.asarray(xr.open_dataset(post_nc, group="posterior")[name]))
    w = float(np.diff(np.quantile(x.ravel(), [0.05, 0.95]))[0])
    parts = np.array_split(np.arange(x.shape[0]), groups)
    ws = [float(np.diff(np.quantile(x[g].ravel(), [0.05, 0.95]))[0]) for g in parts]
    return w, float(np.std(ws, ddof=1) / math.sqrt(groups))


def bench_check(workers: int, seeds: int, draws: int, keep: str | None) -> dict:
    """Run as a user would, on synthetic data from known parameters (CHECK_TRUTH): infer
    k and c_H from a free and a gel curve; rank candidate experiments for k with spheroid
    design; add the synthetic data of the top- and the bottom-ranked candidate (``seeds``
    noise realisations each), re-infer, and compare the narrowing of k's 90 % interval
    with the design's predicted width ratio (within the scatter of one experiment's ratio,
    width_ratio_sd / sqrt(seeds), and the samplers' Monte-Carlo error)."""
    from spheroid.cli import main as cli
    from spheroid.io.config import to_toml

    load0 = _load()
    t0 = time.perf_counter()
    ctx = tempfile.TemporaryDirectory() if keep is None else None
    root = Path(keep) if keep else Path(ctx.name)
    root.mkdir(parents=True, exist_ok=True)
    w = ["--workers", str(workers), "--quiet", "--no-figures"]
    base = [_check_curve(root, "free", {"kind": "free"}, 1),
            _check_curve(root, "gel", {"kind": "gel", "c_H": "c_H"}, 2)]
    design = {"interest": ["k"], "draws": draws, "seed": 0, "R0": 50.0, "days": CHECK_DAYS,
              "noise": {"kind": "relative", "sigma": CHECK_SIGMA},
              "candidate": [{"name": "gel", "load": {"kind": "gel",
                                                     "c_H": [0.05, 0.2, 1.0, 5.0]}},
                            {"name": "pressure", "load": {"kind": "pressure",
                                                          "P_ext": [0.1, 0.3, 0.6]}},
                            {"name": "free", "load": {"kind": "free"}}]}
    (root / "base.toml").write_text(to_toml(_check_config(base, design)))
    assert cli(["infer", str(root / "base.toml"), "--out", str(root / "base")] + w) == 0
    assert cli(["design", str(root / "base.toml"), "--posterior",
                str(root / "base" / "posterior.nc"), "--out", str(root / "design")]
               + w) == 0
    d = json.loads((root / "design" / "design.json").read_text())
    by = {c["candidate"]["name"]: c for c in d["candidates"]}
    w0, e0 = _width(root / "base" / "posterior.nc", "k")
    base_sum = json.loads((root / "base" / "summary.json").read_text())
    out = {"part": "check", "truth": CHECK_TRUTH, "sigma": CHECK_SIGMA,
           "ranking": d["ranking"], "base_converged": base_sum["converged"],
           "base_width_log10_k": [w0, e0], "candidates": {}}
    for which, name in (("top", d["ranking"][0]), ("bottom", d["ranking"][-1])):
        c = by[name]
        ratios, errs, conv = [], [], []
        for seed in range(seeds):
            cur = _check_curve(root, f"new{which}", c["candidate"]["load"], 100 + seed)
            cur["condition"] = name
            tag = f"{which}-{seed}"
            (root / f"{tag}.toml").write_text(to_toml(_check_config(base + [cur])))
            assert cli(["infer", str(root / f"{tag}.toml"), "--out", str(root / tag)] + w) == 0
            w1, e1 = _width(root / tag / "posterior.nc", "k")
            ratios.append(w1 / w0)
            errs.append(math.hypot(e1 / w0, w1 * e0 / w0 ** 2))
            conv.append(json.loads((root / tag / "summary.json").read_text())["converged"])
        mean = sum(ratios) / len(ratios)
        pred, sd = c["width_ratio"]["k"], c["width_ratio_sd"]["k"]
        mc = math.hypot(sd / math.sqrt(seeds), math.sqrt(sum(e * e for e in errs)) / seeds)
        out["candidates"][which] = {
            "candidate": name, "eig_interest": c["eig_interest"],
            "eig_interest_se": c["eig_interest_se"],
            "predicted_width_ratio": pred, "predicted_width_ratio_sd": sd,
            "observed_width_ratios": ratios, "observed_mean": mean,
            "observed_mc_error": errs, "converged": conv,
            "allowed": 2 * mc, "agrees": abs(mean - pred) <= 2 * mc}
    top, bot = out["candidates"]["top"], out["candidates"]["bottom"]
    out["top_narrows_more"] = top["observed_mean"] < bot["observed_mean"]
    out["wall_s"] = time.perf_counter() - t0
    out["load_before"], out["load_after"] = load0, _load()
    if ctx is not None:
        ctx.cleanup()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", metavar="POSTERIOR_NC", default=None)
    ap.add_argument("--draws", type=int, default=2000)
    ap.add_argument("--design-out", default=None,
                    help="design: keep the outputs (design.json, figures) in this folder")
    ap.add_argument("--sobol", action="store_true")
    ap.add_argument("--samples", type=int, default=2048,
                    help="Sobol base rows N (N (d + 2) = 9 N runs)")
    ap.add_argument("--output", choices=("log", "linear"), default="log",
                    help="Sobol: the analysed output, ln R (default) or R")
    ap.add_argument("--sobol-posterior", metavar="NC", default=None,
                    help="Sobol over the box of this posterior (default: the prior box)")
    ap.add_argument("--sobol-out", default=None,
                    help="Sobol: keep the outputs (store, json, figure) in this folder; a "
                         "second run there reuses the simulations")
    ap.add_argument("--sobol-max-steps", type=int, default=None, metavar="STEPS",
                    help="Sobol: [sensitivity] solver = {max_steps = STEPS} (default: the "
                         "[sensitivity] max_steps, 100,000)")
    ap.add_argument("--sobol-solvers", type=int, default=0, metavar="POINTS",
                    help="cost and ln R error of coarser solver settings over POINTS prior "
                         "draws")
    ap.add_argument("--nested", action="store_true")
    ap.add_argument("--nlive", type=int, default=150)
    ap.add_argument("--max-wall", type=float, default=900.0)
    ap.add_argument("--compare", default=None, help="emcee run folder (summary.json)")
    ap.add_argument("--check", action="store_true",
                    help="the user-style check of spheroid design on synthetic data")
    ap.add_argument("--seeds", type=int, default=2,
                    help="check: noise realisations of each added experiment")
    ap.add_argument("--check-draws", type=int, default=1000)
    ap.add_argument("--keep", default=None, help="check: keep the runs in this folder")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="append the results to this JSON file")
    a = ap.parse_args(argv)
    results = []
    if a.design:
        results.append(bench_design(a.design, a.workers, a.draws, a.design_out))
    if a.sobol:
        results.append(bench_sobol(a.samples, a.workers, a.sobol_posterior, a.output,
                                   a.sobol_out, a.sobol_max_steps))
    if a.sobol_solvers:
        results.append(bench_sobol_solvers(a.sobol_solvers))
    if a.nested:
        results.append(bench_nested(a.nlive, a.max_wall, a.workers, a.compare))
    if a.check:
        results.append(bench_check(a.workers, a.seeds, a.check_draws, a.keep))
    if not results:
        ap.error("give --design POSTERIOR, --sobol, --nested and/or --check")
    for r in results:
        print(json.dumps(r, indent=1, default=float))
        if "target_s" in r:
            ok = "meets" if r["wall_s"] <= r["target_s"] else "MISSES"
            print(f"[{r['part']}] {r['wall_s']:.0f} s on {r['workers']} workers "
                  f"(load {r['load_before']:.1f} -> {r['load_after']:.1f}): {ok} the "
                  f"{r['target_s']:.0f} s target", file=sys.stderr)
        if "target_half_width" in r:
            ok = "meets" if r["max_half_width"] <= r["target_half_width"] else "MISSES"
            print(f"[{r['part']}] largest 95 % bootstrap half-width {r['max_half_width']:.3f}"
                  f" (same runs analysed as R: {r['baseline_linear_R_max_half_width']:.3g}):"
                  f" {ok} the {r['target_half_width']} target", file=sys.stderr)
    if a.json:
        p = Path(a.json)
        old = json.loads(p.read_text()) if p.exists() else []
        p.write_text(json.dumps(old + results, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
