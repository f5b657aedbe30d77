"""Speed of ``spheroid design``, ``spheroid sensitivity`` and the nested-sampling evidence
on the paper's gel fit (targets: 20 candidates x 2,000 posterior draws <= 5 min;
Sobol indices of 7 parameters to <= 5 % bootstrap half-width <= 5 min; the nested
evidence of the 8-dimensional gel fit <= 15 min, all on 2 cores).

    python benchmarks/design.py --design gel-post/posterior.nc   # ranking 20 candidates
    python benchmarks/design.py --sobol [--samples 1024] [--sobol-posterior gel-post/posterior.nc]
    python benchmarks/design.py --nested [--nlive 150 --max-wall 900] [--compare gel-post]

Each part prints its wall time next to a baseline measured in the same run: the serial
cost of the same simulations (a few points timed in this process, scaled to the part's
number of simulations), i.e. what the part would take without the sweep engine's workers
and (for the design) without sharing one simulation per draw between candidates that
differ only in days or replicates.
"""

from __future__ import annotations

import argparse
import json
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


def bench_design(posterior: str, workers: int, draws: int) -> dict:
    from spheroid.design._observables import ExperimentTask
    from spheroid.design.run import candidates_from, run_design
    from spheroid.fitting.config import load_fit_config
    from spheroid.inference.run import build_posterior
    from spheroid.inference.settings import inference_settings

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
        s = run_design(cfg, Path(tmp) / "o", workers=workers,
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


def bench_sobol(samples: int, workers: int, posterior: str | None) -> dict:
    from spheroid.fitting.config import load_fit_config, paper_fit_path
    from spheroid.sensitivity import run_sensitivity

    cfg = load_fit_config(paper_fit_path("gel-incompressible"))
    load0 = _load()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        over = ({"over": "posterior", "posterior": str(Path(posterior).resolve())}
                if posterior else {})
        s = run_sensitivity(cfg, Path(tmp) / "o", workers=workers, samples=samples,
                            progress=False, figures=False, **over)
        wall = time.perf_counter() - t
    return {"part": "sobol", "box": s["box_kind"],
            "parameters": len(s["parameters"]), "samples": samples,
            "runs": s["runs"], "failed_runs": s["failed_runs"], "workers": workers,
            "wall_s": wall, "max_ST_half_width": s["max_ST_half_width"],
            "max_S1_half_width": s["max_S1_half_width"], "target_s": 300.0,
            "target_half_width": 0.05, "load_before": load0, "load_after": _load(),
            "mean_ST": s["mean_ST"]}


def bench_nested(nlive: int, max_wall: float, workers: int, compare: str | None) -> dict:
    from spheroid.fitting.config import load_fit_config, paper_fit_path
    from spheroid.inference import run_inference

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", metavar="POSTERIOR_NC", default=None)
    ap.add_argument("--draws", type=int, default=2000)
    ap.add_argument("--sobol", action="store_true")
    ap.add_argument("--samples", type=int, default=1024)
    ap.add_argument("--sobol-posterior", metavar="NC", default=None,
                    help="Sobol over the box of this posterior (default: the prior box)")
    ap.add_argument("--nested", action="store_true")
    ap.add_argument("--nlive", type=int, default=150)
    ap.add_argument("--max-wall", type=float, default=900.0)
    ap.add_argument("--compare", default=None, help="emcee run folder (summary.json)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="append the results to this JSON file")
    a = ap.parse_args(argv)
    results = []
    if a.design:
        results.append(bench_design(a.design, a.workers, a.draws))
    if a.sobol:
        results.append(bench_sobol(a.samples, a.workers, a.sobol_posterior))
    if a.nested:
        results.append(bench_nested(a.nlive, a.max_wall, a.workers, a.compare))
    if not results:
        ap.error("give --design POSTERIOR, --sobol and/or --nested")
    for r in results:
        print(json.dumps(r, indent=1, default=float))
        if "target_s" in r:
            ok = "meets" if r["wall_s"] <= r["target_s"] else "MISSES"
            print(f"[{r['part']}] {r['wall_s']:.0f} s on {r['workers']} workers "
                  f"(load {r['load_before']:.1f} -> {r['load_after']:.1f}): {ok} the "
                  f"{r['target_s']:.0f} s target", file=sys.stderr)
    if a.json:
        p = Path(a.json)
        old = json.loads(p.read_text()) if p.exists() else []
        p.write_text(json.dumps(old + results, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
