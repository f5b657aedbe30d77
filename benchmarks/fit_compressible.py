"""Wall time and ERR of the bundled compressible fits, compiled loop vs NumPy loop.

    python benchmarks/fit_compressible.py                    # both fits + replay baseline
    python benchmarks/fit_compressible.py --baseline full    # + the full NumPy fits (slow:
                                                             #   25-60 min each)
    python benchmarks/fit_compressible.py --baseline none --fits gel-compressible

Each fit is the user's command ``spheroid fit --paper NAME --workers W --no-figures``
run in a fresh process (so Numba compilation is included in the compiled figure) into a
temporary folder. Baselines, measured in the same run:

* ``replay`` (default): ``--sample`` points of the fit's own main-stage evaluations,
  evenly spaced through its evaluation log (so the stiff corners the search visits are
  in), re-evaluated in this process with ``backend="numba"`` and ``"numpy"``: per-point
  wall time of each, their ratio, the largest ERR difference and any status mismatch.
  The NumPy-loop fit time is estimated as the compiled fit's wall time times that ratio.
* ``full``: the same bundled configuration with ``[solver] backend = "numpy"`` (what the
  bundled compressible fits used before), run to the end.

Prints wall time, ERR of the main stage, evaluations and the machine load (``uptime``)
before and after each run.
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

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"

FITS = ("gel-compressible", "pressure-compressible")


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:  # pragma: no cover
        return "uptime unavailable"


def _config_with_backend(name: str, backend: str, folder: Path) -> Path:
    sys.path.insert(0, str(SRC))
    from spheroid.calibration.config import paper_fit_path

    text = paper_fit_path(name).read_text()
    marker = "[solver]\n"
    if marker not in text:
        raise SystemExit(f"{name}: no [solver] table to put the backend in")
    path = folder / f"{name}-{backend}.toml"
    path.write_text(text.replace(marker, f'{marker}backend = "{backend}"\n', 1))
    return path


def run_one(name: str, backend: str | None, workers: int, keep: Path | None = None) -> dict:
    """One fit in a fresh process; backend None = the bundled default.

    ``keep``: copy the fit's evaluations.jsonl there."""
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                "MKL_NUM_THREADS"):
        env[var] = "1"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        out = tmp / "out"
        if backend is None:
            cmd = [sys.executable, "-m", "spheroid", "fit", "--paper", name]
        else:
            cmd = [sys.executable, "-m", "spheroid", "fit",
                   str(_config_with_backend(name, backend, tmp))]
        cmd += ["--out", str(out), "--workers", str(workers), "--no-figures", "--quiet"]
        load_before = _uptime()
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
        summary = json.loads((out / "summary.json").read_text())
        if keep is not None:
            keep.write_text((out / "evaluations.jsonl").read_text())
    return {"fit": name, "backend": backend or "default (bundled)", "wall_s": round(wall, 1),
            "ERR": summary["ERR"], "evaluations": summary.get("evaluations"),
            "load_before": load_before, "load_after": _uptime()}


def replay(name: str, log: Path, n_sample: int) -> dict:
    """Re-evaluate ``n_sample`` main-stage points of a fit log with both backends."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    sys.path.insert(0, str(SRC))
    from dataclasses import replace

    from spheroid.calibration.config import load_fit_config, paper_fit_path
    from spheroid.calibration.fit import stage_problem
    from spheroid.calibration.problem import evaluate_point

    cfg = load_fit_config(paper_fit_path(name))
    problem = stage_problem(cfg, cfg.stages[0], {})
    m = len(problem.free)
    xs = [json.loads(line)["x"] for line in log.read_text().splitlines() if line.strip()]
    xs = [x for x in xs if len(x) == m]
    step = max(1, len(xs) // n_sample)
    sample = xs[::step][:n_sample]
    probs = {b: replace(problem, options=problem.options.replace(backend=b))
             for b in ("numba", "numpy")}
    evaluate_point(probs["numba"], sample[0])  # compile / load the cache first
    wall = {"numba": 0.0, "numpy": 0.0}
    dERR, mismatch, n_fail = 0.0, 0, 0
    load_before = _uptime()
    for x in sample:
        rec = {}
        for b in ("numba", "numpy"):
            t0 = time.perf_counter()
            rec[b] = evaluate_point(probs[b], x)
            wall[b] += time.perf_counter() - t0
        if rec["numba"]["status"] != rec["numpy"]["status"]:
            mismatch += 1
        elif rec["numba"]["status"] == "success":
            dERR = max(dERR, abs(rec["numba"]["ERR"] - rec["numpy"]["ERR"]))
        else:
            n_fail += 1
    return {"fit": name, "points": len(sample), "of": len(xs),
            "numba_s": round(wall["numba"], 2), "numpy_s": round(wall["numpy"], 2),
            "ratio": round(wall["numpy"] / wall["numba"], 1), "max_dERR": dERR,
            "status_mismatches": mismatch, "both_failed": n_fail,
            "load_before": load_before, "load_after": _uptime()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fits", nargs="+", default=list(FITS), choices=FITS)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline", choices=("replay", "full", "none"), default="replay")
    ap.add_argument("--sample", type=int, default=12,
                    help="replay: main-stage points re-evaluated with both backends")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    rows = []
    for name in args.fits:
        with tempfile.TemporaryDirectory() as tmp:
            log = Path(tmp) / "evaluations.jsonl"
            row = run_one(name, None, args.workers, keep=log)
            rows.append(row)
            print(f"{row['fit']:24s} {row['backend']:18s} wall {row['wall_s']:8.1f} s  "
                  f"ERR {row['ERR']:.4f}  evaluations {row['evaluations']}\n"
                  f"    load before: {row['load_before']}\n"
                  f"    load after:  {row['load_after']}", flush=True)
            if args.baseline == "replay":
                rp = replay(name, log, args.sample)
                rp["estimated_numpy_fit_s"] = round(row["wall_s"] * rp["ratio"])
                rows.append(rp)
                print(f"    replay of {rp['points']} of {rp['of']} main-stage points: "
                      f"compiled {rp['numba_s']} s, NumPy {rp['numpy_s']} s "
                      f"(x{rp['ratio']}); max |dERR| {rp['max_dERR']:.1e}, status "
                      f"mismatches {rp['status_mismatches']}, both failed "
                      f"{rp['both_failed']}; NumPy-loop fit ~ "
                      f"{rp['estimated_numpy_fit_s']} s\n"
                      f"    load before: {rp['load_before']}\n"
                      f"    load after:  {rp['load_after']}", flush=True)
        if args.baseline == "full":
            row = run_one(name, "numpy", args.workers)
            rows.append(row)
            print(f"{row['fit']:24s} {row['backend']:18s} wall {row['wall_s']:8.1f} s  "
                  f"ERR {row['ERR']:.4f}  evaluations {row['evaluations']}\n"
                  f"    load before: {row['load_before']}\n"
                  f"    load after:  {row['load_after']}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
