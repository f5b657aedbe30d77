"""The oblate-spheroid study of docs/axisymmetric.md: does the rearrangement rate beta round
or elongate an initially oblate spheroid (a = 60 um, c = 40 um, Table 2 compressible), in
free growth and in a gel (c_H = 0.87)?

    nice python tools/axisym_oblate_beta.py OUT      # 6 runs, ~5-15 min on 2 loaded cores

Runs `spheroid run` on the bundled configs axisym-oblate-free.toml / axisym-oblate-gel.toml
with [parameters] beta = 0, 0.08, 1 /day, prints the final aspect ratios and writes
OUT/oblate-beta.png (aspect ratio over time).
"""

from __future__ import annotations

import csv
import sys
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from spheroid.cli import main as spheroid_main  # noqa: E402
from spheroid.io.config import example_config_paths, to_toml  # noqa: E402

BETAS = (0.0, 0.08, 1.0)


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:] or ["oblate-beta"])[0])
    out.mkdir(parents=True, exist_ok=True)
    curves = {}
    for load in ("free", "gel"):
        base = tomllib.loads(example_config_paths()[f"axisym-oblate-{load}"].read_text())
        for beta in BETAS:
            cfg = dict(base, parameters={"beta": beta})
            name = f"oblate-{load}-beta{beta:g}"
            path = out / f"{name}.toml"
            path.write_text(to_toml(cfg))
            if not (out / name / "shape.csv").is_file():
                spheroid_main(["run", str(path), "--out", str(out / name), "--quiet"])
            rows = list(csv.DictReader((out / name / "shape.csv").open()))
            curves[(load, beta)] = ([float(r["t"]) for r in rows],
                                    [float(r["aspect_ratio"]) for r in rows])
            print(f"{load:4s} beta = {beta:5g}: aspect ratio {rows[0]['aspect_ratio'][:6]} -> "
                  f"{float(rows[-1]['aspect_ratio']):.3f} at t = {rows[-1]['t']} day")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    for (load, beta), (t, ar) in curves.items():
        ax.plot(t, ar, "-" if load == "free" else "--", marker="o", ms=3,
                label=f"{load}, beta = {beta:g} /day")
    ax.set_xlabel("t [day]")
    ax.set_ylabel("aspect ratio extent_z / extent_r")
    ax.set_title("initially oblate spheroid (60 x 40 um), Table 2 compressible")
    ax.legend(fontsize=8)
    fig.savefig(out / "oblate-beta.png", dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
