"""Speed of ``spheroid infer`` on the paper's gel fit (incompressible, 7 parameters + σ).

Three parts, all in one run so that the baseline shares the machine's load:

1. **Throughput inside the sampler**: the same emcee run (32 walkers, a fixed number of
   steps from the same start, seed 0) serially (``workers=1``: the serial emcee baseline)
   and on ``--workers`` processes, at the fit's solver settings (N = 40, dt_max = 0.05)
   and at the coarse inference settings (``--coarse``, default N = 25, dt_max = 0.2).
   Printed: log-posterior evaluations/s and simulations/s (3 curves per evaluation).
2. **Accuracy of the coarse settings** against the package default ``SolverOptions()``
   (N = 100, dt_max = 0.05 — the reference of every fit's ``ERR_default_solver``): the
   largest relative difference of R at the data times over 64 points of a ball around
   the paper's parameters, next to the noise level σ the posterior finds (≈ 3-5 %).
3. **Autocorrelation per proposal** (``--tau-steps S``): for each of ``--moves`` (default
   ``stretch,de``: emcee's stretch move, the serial-sampler baseline, and the
   differential-evolution mixture), the same start (a 1 % ball around the paper's
   parameters), seed and coarse settings, ``S`` steps on ``--workers`` processes; printed:
   the largest integrated autocorrelation time τ of the chain and the chain length it
   asks for (50 τ). τ of a short chain is a lower bound; compare at equal length.
4. **Wall time to convergence** (``--full``): ``run_inference`` of the bundled
   ``gel-incompressible`` fit with the coarse settings on ``--workers`` processes, for
   each of ``--moves``, until the chain is 50 τ long and τ is stable (the package's rule),
   from a fresh folder.

Usage::

    python benchmarks/inference.py                 # parts 1-2 (~3 min on 2 quiet cores)
    python benchmarks/inference.py --tau-steps 2000  # + part 3
    python benchmarks/inference.py --full --moves stretch,de   # + part 4 (~10-20 min each)
    python benchmarks/inference.py --steps 50 --workers 2 --coarse 25,0.2
    python benchmarks/inference.py --accuracy-only --accuracy-fits gel-compressible \
        --accuracy-solvers "25,0.2;25,0.1"     # part 2 for other fits and settings

The machine load (``uptime``) is printed before and after: on a shared machine the
figures are lower bounds of what 2 free cores do.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
_SRC = Path(__file__).resolve().parent.parent / "src"
if (_SRC / "spheroid").is_dir() and str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))
    # worker processes (fork server) must import this checkout too
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(_SRC)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])

import numpy as np  # noqa: E402

from spheroid.calibration import build_posterior, inference_settings  # noqa: E402
from spheroid.calibration.config import load_fit_config, paper_fit_path  # noqa: E402
from spheroid.calibration.infer import _batch_workers, _make_executor, run_inference  # noqa: E402
from spheroid.calibration.problem import evaluate_point  # noqa: E402
from spheroid.calibration.sampler import LogPosterior, run_emcee  # noqa: E402
from spheroid.calibration.search import Evaluator  # noqa: E402
from spheroid.radial.solvers.options import SolverOptions  # noqa: E402

PAPER = [0.8, 2.5, 0.8, 65.0, 0.01, 0.32, 0.82]  # Table 1 (beta moved off its bound)
SIGMA0 = 0.04


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def _setup(solver):
    config = load_fit_config(paper_fit_path("gel-incompressible"))
    return config, build_posterior(config, inference_settings({"solver": solver}))


def throughput(solver, workers: int, steps: int, walkers: int = 32,
               moves: str = "stretch") -> dict:
    _, (problem, noise, priors) = _setup(solver)
    mapper, n = _make_executor(workers, None)
    ev = Evaluator(problem, None, workers=_batch_workers(n, walkers) if mapper else 1,
                   executor=mapper)   # workers = 1: serial, in this process
    lp = LogPosterior(ev, noise, priors)
    rng = np.random.default_rng(0)
    u0 = np.array([float(p.to_u(v)) for p, v in zip(priors, PAPER + [SIGMA0], strict=True)])
    span = np.array([p.u_bounds[1] - p.u_bounds[0] for p in priors])
    p0 = u0 + 0.01 * span * rng.standard_normal((walkers, len(priors)))
    lp(p0[:2])  # compile / start the workers outside the timing
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        n0 = ev.n_new
        run = run_emcee(lp, lambda: p0, walkers=walkers, seed=0, moves=moves,
                        checkpoint=Path(tmp) / "c.npz", meta={}, check_every=steps,
                        max_evaluations=walkers * (steps + 1), progress=False)
        wall = time.perf_counter() - t0
    sims = ev.n_new - n0
    ev.close()
    if mapper is not None:
        mapper.close()
    return {"solver": solver, "workers": workers, "steps": int(run.chain.shape[0]),
            "evaluations": int(lp.n_calls), "simulated_points": int(sims),
            "wall_s": wall, "evaluations_per_s": lp.n_calls / wall,
            "simulations_per_s": 3 * sims / wall, "chain_last": run.chain[-1].tolist(),
            "moves": moves, "walkers": walkers, "tau": run.tau.tolist(),
            "acceptance": float(np.mean(run.acceptance))}


def accuracy(solver, n: int = 64, fit: str = "gel-incompressible") -> dict:
    """Largest |R/R_default - 1| at the data times over ``n`` points of a ball (5 % of
    each prior range) around the fit's ``[paper]`` parameters (β moved off its bound)."""
    return accuracy_many([solver], n, fit)[0]


def accuracy_many(solvers, n: int = 64, fit: str = "gel-incompressible") -> list[dict]:
    """:func:`accuracy` for several settings, simulating the reference once per point."""
    from dataclasses import replace

    config = load_fit_config(paper_fit_path(fit))
    problem, _, priors = build_posterior(config, inference_settings({"solver": solvers[0]}))
    ref = replace(problem, options=SolverOptions())
    problems = [replace(problem, options=replace(problem.options, **s)) for s in solvers]
    m = len(priors) - 1                       # the last sampled parameter is sigma
    centre = dict(config.paper["parameters"])
    centre["beta"] = max(centre.get("beta", 0.01), 0.01)
    rng = np.random.default_rng(1)
    u0 = np.array([float(p.to_u(centre[p.name])) for p in priors[:m]])
    lo = np.array([p.u_bounds[0] for p in priors[:m]])
    hi = np.array([p.u_bounds[1] for p in priors[:m]])
    worst, used = [0.0] * len(solvers), [0] * len(solvers)
    wall = [0.0] * len(solvers)
    for _ in range(n):
        u = np.clip(u0 + 0.05 * (hi - lo) * rng.standard_normal(m), lo, hi)
        x = [float(p.from_u(v)) for p, v in zip(priors[:m], u, strict=True)]
        b = evaluate_point(ref, x)
        if b["status"] != "success":
            continue
        Rb = np.concatenate([np.asarray(r) for r in b["R"]])
        for i, pr in enumerate(problems):
            t0 = time.perf_counter()
            a = evaluate_point(pr, x)
            wall[i] += time.perf_counter() - t0
            if a["status"] != "success":
                continue
            used[i] += 1
            Ra = np.concatenate([np.asarray(r) for r in a["R"]])
            worst[i] = max(worst[i], float(np.max(np.abs(Ra / Rb - 1))))
    return [{"fit": fit, "solver": s, "points": n, "successful_points": used[i],
             "max_rel_diff_vs_default": worst[i], "wall_s_per_point": wall[i] / max(used[i], 1)}
            for i, s in enumerate(solvers)]


def full(solver, workers: int, moves: str) -> dict:
    config = load_fit_config(paper_fit_path("gel-incompressible"))
    config.inference.update({"solver": solver, "moves": moves})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = run_inference(config, Path(tmp) / "gel", workers=workers, progress=True,
                          figures=False)
        wall = time.perf_counter() - t0
    return {"moves": moves, "wall_s": wall, "converged": s["converged"],
            "convergence": s["convergence"],
            "steps": s["steps"], "evaluations": s["evaluations"],
            "initial_fit_evaluations": s["initial_fit_evaluations"], "tau": s["tau"],
            "evaluations_per_s": s["evaluations"] / s["sampler_wall_s"],
            "elpd_loo": s["elpd_loo"],
            "medians": {k: v["median"] for k, v in s["parameters"].items()}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--coarse", default="25,0.2", help="N,dt_max of the coarse settings")
    ap.add_argument("--moves", default="stretch,de",
                    help="comma-separated emcee proposals for parts 3-4 (stretch, de)")
    ap.add_argument("--walkers", type=int, default=32, help="ensemble size of part 3")
    ap.add_argument("--tau-steps", type=int, default=0,
                    help="part 3: steps per proposal (0 = skip)")
    ap.add_argument("--skip-throughput", action="store_true", help="skip parts 1-2")
    ap.add_argument("--accuracy-only", action="store_true", help="only part 2")
    ap.add_argument("--accuracy-fits", default="gel-incompressible",
                    help="comma-separated bundled fits checked in part 2")
    ap.add_argument("--accuracy-solvers", default=None,
                    help="part 2: semicolon-separated N,dt_max settings to check "
                         "(default: the fit's 40,0.05 and --coarse), e.g. '25,0.2;25,0.1'")
    ap.add_argument("--accuracy-points", type=int, default=64,
                    help="part 2: points of the ball around the paper's parameters")
    ap.add_argument("--full", action="store_true", help="also run to convergence")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    N, dt = args.coarse.split(",")
    coarse = {"N": int(N), "dt_max": float(dt)}
    fit = {"N": 40, "dt_max": 0.05}
    out: dict = {"uptime_before": uptime(), "cpus": os.cpu_count()}
    print(out["uptime_before"])
    moves = [m.strip() for m in args.moves.split(",") if m.strip()]
    if args.skip_throughput:
        return _later_parts(args, coarse, moves, out)
    if args.accuracy_only:
        args.tau_steps, args.full = 0, False
    if not args.accuracy_only:
        print("== 1. throughput inside the sampler (32 walkers, "
              f"{args.steps} steps, same start and seed) ==")
    rows = []
    for solver in (fit, coarse) if not args.accuracy_only else ():
        for w in (1, args.workers):
            r = throughput(solver, w, args.steps)
            rows.append(r)
            print(f"  N={solver['N']:3d} dt_max={solver['dt_max']:<5g} workers={w}: "
                  f"{r['evaluations_per_s']:7.1f} evaluations/s, {r['simulations_per_s']:7.1f}"
                  f" simulations/s ({r['evaluations']} evaluations, {r['wall_s']:.1f} s)",
                  flush=True)
    for a, b in ((rows[0], rows[1]), (rows[2], rows[3])) if rows else ():
        same = np.array_equal(np.array(a["chain_last"]), np.array(b["chain_last"]))
        print(f"  speed-up {b['evaluations_per_s'] / a['evaluations_per_s']:.2f}x on "
              f"{args.workers} workers; same chain as serial: {same}")
    if rows:
        gain = rows[3]["evaluations_per_s"] / rows[1]["evaluations_per_s"]
        print(f"  coarse vs fit settings: {gain:.2f}x")
    out["throughput"] = [{k: v for k, v in r.items() if k != "chain_last"} for r in rows]
    print("== 2. accuracy of the coarse settings against SolverOptions() ==")
    solvers = [fit, coarse]
    if args.accuracy_solvers:
        solvers = [{"N": int(n), "dt_max": float(d)} for n, d in
                   (s.split(",") for s in args.accuracy_solvers.split(";") if s.strip())]
    for name in args.accuracy_fits.split(","):
        t0 = time.perf_counter()
        for a in accuracy_many(solvers, n=args.accuracy_points, fit=name.strip()):
            print(f"  {a['fit']}: N={a['solver']['N']} dt_max={a['solver']['dt_max']}: max "
                  f"|R/R_default - 1| at the data times over {a['successful_points']} "
                  f"points = {a['max_rel_diff_vs_default']:.2e} "
                  f"({1e3 * a['wall_s_per_point']:.0f} ms per point)", flush=True)
            out.setdefault("accuracy", []).append(a)
        print(f"  ({time.perf_counter() - t0:.0f} s | {uptime()})", flush=True)
    return _later_parts(args, coarse, moves, out)


def _later_parts(args, coarse, moves, out) -> int:
    if args.tau_steps:
        print(f"== 3. autocorrelation time per proposal ({args.walkers} walkers, "
              f"{args.tau_steps} steps, N={coarse['N']} dt_max={coarse['dt_max']}, "
              f"{args.workers} workers) ==")
        for m in moves:
            r = throughput(coarse, args.workers, args.tau_steps, walkers=args.walkers,
                           moves=m)
            tmax = max(r["tau"])
            print(f"  {m:8s}: max tau {tmax:7.1f} (tau per parameter "
                  f"{', '.join(f'{t:.0f}' for t in r['tau'])}), acceptance "
                  f"{r['acceptance']:.2f}, needs >= {50 * tmax:.0f} steps = "
                  f"{50 * tmax * args.walkers:.0f} evaluations; "
                  f"{r['evaluations_per_s']:.0f} evaluations/s ({r['wall_s']:.0f} s) | "
                  f"{uptime()}", flush=True)
            out.setdefault("tau", []).append({k: v for k, v in r.items()
                                              if k != "chain_last"})
    if args.full:
        for m in moves:
            print(f"== 4. wall time to convergence, moves {m}, coarse settings, "
                  f"{args.workers} workers ==")
            f = full(coarse, args.workers, m)
            print(f"  converged={f['converged']} ({f['convergence']}); {f['wall_s']:.0f} s, "
                  f"{f['steps']} steps, {f['evaluations']} evaluations "
                  f"({f['evaluations_per_s']:.1f}/s), max tau {max(f['tau'].values()):.1f} "
                  f"| {uptime()}", flush=True)
            out.setdefault("full", []).append(f)
    out["uptime_after"] = uptime()
    print(out["uptime_after"])
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
