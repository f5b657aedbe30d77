"""Wall time and ERR of the bundled compressible fits, compiled loop vs NumPy loop.

    python benchmarks/fit_compressible.py                    # both fits, both backends
    python benchmarks/fit_compressible.py --skip-baseline    # compiled loop only
    python benchmarks/fit_compressible.py --fits gel-compressible --workers 2

Each fit is the user's command ``spheroid fit --paper NAME --workers W --no-figures``
run in a fresh process (so Numba compilation is included in the compiled figure) into a
temporary folder. The baseline is the same bundled configuration with
``[solver] backend = "numpy"`` (what the bundled compressible fits used before they
were moved to the compiled loop). Prints wall time, ERR of the main stage, evaluations
and the machine load (``uptime``) before and after each run.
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
    from spheroid.fitting.config import paper_fit_path

    text = paper_fit_path(name).read_text()
    marker = "[solver]\n"
    if marker not in text:
        raise SystemExit(f"{name}: no [solver] table to put the backend in")
    path = folder / f"{name}-{backend}.toml"
    path.write_text(text.replace(marker, f'{marker}backend = "{backend}"\n', 1))
    return path


def run_one(name: str, backend: str | None, workers: int) -> dict:
    """One fit in a fresh process; backend None = the bundled default."""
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
    return {"fit": name, "backend": backend or "default (bundled)", "wall_s": round(wall, 1),
            "ERR": summary["ERR"], "evaluations": summary.get("evaluations"),
            "load_before": load_before, "load_after": _uptime()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fits", nargs="+", default=list(FITS), choices=FITS)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-baseline", action="store_true",
                    help="do not run the (slow, ~10-30 min per fit) NumPy baseline")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    rows = []
    for name in args.fits:
        runs = [None] if args.skip_baseline else [None, "numpy"]
        for backend in runs:
            row = run_one(name, backend, args.workers)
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
