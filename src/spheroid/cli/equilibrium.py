"""``spheroid equilibrium CONFIG --out DIR``: equilibrium radius for one case or a grid.

CONFIG is the TOML of ``spheroid run`` (``model``, optional ``parameter_set``,
``[parameters]``, ``[initial]`` R0 — the gel's stress-free radius — and ``[load]``), plus
two optional tables read only here::

    [equilibrium]        # shooting options (see spheroid.radial.equilibrium.equilibrium_radius)
    N = 2000
    root = "smallest"    # or "continuous"
    quadrature = "trapezoid"  # or "right" (the paper's rule)
    R_max = 20000.0

    [grid]               # a phase diagram instead of one case
    k_half = [0.5, 1.0, 1.5]   # or k = [...]
    c_H = [0.1, 0.3, 1.0]      # gel; or P_ext = [...] for a pressure

One case writes ``DIR/equilibrium.json`` (``R_eq`` in µm or null, ``status``,
``message``, ...) and ``DIR/profile.csv``; a grid writes ``DIR/phase.nc``,
``DIR/phase.png`` and ``DIR/phase.json`` (counts and the failed points).
``spheroid equilibrium --figure8 --out DIR`` regenerates the paper's Figure 8 A–D;
``--figure8 --K 10`` draws the same layout for the compressible model (and the threshold
against K). ``model = "compressible"`` (with K) solves the compressible equilibrium;
for a pressure, equilibrium.json also holds ``threshold_P_ext``.

The module is registered by :mod:`spheroid.cli` through :func:`add_parser`; it also runs
alone as ``python -m spheroid.cli.equilibrium``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError
from ..core.schema import Key

__all__ = ["add_parser", "main", "read_config", "run"]

_EQ_KEYS = {"N": int, "root": str, "quadrature": str, "R_max": float, "R_min": float,
            "n_scan": int, "rtol": float}
#: largest values of the [equilibrium] options (memory and time stay bounded; R in µm)
_EQ_LIMITS = {"N": 1_000_000, "n_scan": 100_000, "R_max": 1e12, "R_min": 1e12, "rtol": 1.0}
_GRID_KEYS = ("k", "k_half", "c_H", "P_ext")

# What each key means (the docs' configuration reference is generated from these
# declarations; the defaults of [equilibrium] are those of equilibrium_radius).
_KEY_DOCS: dict[str, dict[str, Key]] = {
    "equilibrium": {
        "N": Key("int", "shooting intervals on r ∈ [0, R]"),
        "root": Key("string", "root of the cubic at each node: the paper's smallest positive "
                    "root, or the one continuous with the previous node",
                    allowed='"smallest" | "continuous"'),
        "quadrature": Key("string", "predictor-corrector trapezoid (order 2) or the paper's "
                          "right-endpoint rule (order 1)", allowed='"trapezoid" | "right"'),
        "R_min": Key("float", "lower end of the scan for R (default: just above a gel's "
                     "stress-free radius, 1e-3 µm for a pressure)", unit="µm"),
        "R_max": Key("float", "upper end of the scan for R", unit="µm"),
        "n_scan": Key("int", "scan points (log-spaced) bracketing the root in R"),
        "rtol": Key("float", "relative tolerance of the bisection in R"),
    },
    "grid": {
        "k": Key("list of floats", "values of k (a phase-diagram axis)", unit="μ",
                 default="[parameters] k"),
        "k_half": Key("list of floats", "values of k/2 instead of k", unit="μ"),
        "c_H": Key("list of floats", "gel stiffnesses (the load axis of a gel diagram)",
                   unit="μ", default="c_H or P_ext required"),
        "P_ext": Key("list of floats", "pressures (the load axis of a pressure diagram)",
                     unit="μ", default="c_H or P_ext required"),
    },
}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``equilibrium`` subcommand on an argparse ``subparsers`` object."""
    p = subparsers.add_parser(
        "equilibrium", help="equilibrium radius (beta = 0, either model) for one case or "
        "a phase-diagram grid",
        description=__doc__.split("\n\n")[0] + " Method: shooting (incompressible: the "
        "cubic of Supplement E; compressible: force balance, zero growth and the steady "
        "nutrient); assumes beta = 0 and a gel or constant-pressure load.")
    p.add_argument("config", nargs="?", help="TOML file (same as `spheroid run`) or the name "
                   "of a bundled equilibrium config (spheroid info)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the earlier results in --out")
    p.add_argument("--N", type=int, default=None, help="shooting intervals (default 2000)")
    p.add_argument("--root", choices=("smallest", "continuous"), default=None,
                   help="root of the cubic at each node (default: smallest, the paper's)")
    p.add_argument("--quadrature", choices=("trapezoid", "right"), default=None)
    p.add_argument("--figure8", action="store_true",
                   help="regenerate the paper's Figure 8 (A-D) into --out; no CONFIG needed")
    p.add_argument("--K", type=float, default=None,
                   help="with --figure8: the compressible model with this bulk modulus "
                   "(figure8c_* files and threshold_vs_K.png)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)
    return p


# --------------------------------------------------------------------------- config
def read_config(path_or_dict) -> dict[str, Any]:
    """Read an equilibrium config: returns a dict with model, parameters, R0, load,
    options (``[equilibrium]``) and grid (``[grid]`` or None).

    The run part is read by :func:`spheroid.io.config.load_config`.
    """
    if isinstance(path_or_dict, dict):
        raw = dict(path_or_dict)
    else:
        from ..io.config import read_toml

        raw = read_toml(path_or_dict, "config file")
    options = raw.pop("equilibrium", {})
    grid = raw.pop("grid", None)
    if not isinstance(options, dict):
        raise ConfigError(f"[equilibrium] must be a table, got {options!r}")
    if grid is not None and not isinstance(grid, dict):
        raise ConfigError(f"[grid] must be a table, got {grid!r}")
    options = dict(options)
    for key, val in options.items():
        if key not in _EQ_KEYS:
            raise ConfigError(f"[equilibrium] unknown key {key!r}; allowed: "
                              f"{', '.join(_EQ_KEYS)}")
        kind = _EQ_KEYS[key]
        if kind is str:
            if not isinstance(val, str):
                raise ConfigError(f"[equilibrium] {key} = {val!r} is not a string")
        elif isinstance(val, bool) or not isinstance(val, (int, float)) or \
                not math.isfinite(val) or (kind is int and val != int(val)):
            raise ConfigError(f"[equilibrium] {key} = {val!r} is not a finite "
                              f"{'integer' if kind is int else 'number'}")
        elif key in _EQ_LIMITS and not 0 < val <= _EQ_LIMITS[key]:
            raise ConfigError(f"[equilibrium] {key} = {val!r} is out of range; allowed "
                              f"(0, {_EQ_LIMITS[key]:g}]")
        options[key] = kind(val)
    from ..io.config import load_config

    # [time] does not enter an equilibrium; a `spheroid run` config may carry it
    raw.setdefault("time", {"t_end": 1.0})
    rc = load_config(raw)
    model, parameters, R0, load = rc.model, rc.parameters, rc.R0, rc.load
    from ..core.errors import ParameterError
    from ..model.loads import Protocol
    from ..radial.equilibrium import check_equilibrium_case

    try:  # the method's assumptions are checked by the library, reported as config errors
        # (a [grid] replaces the load strength, so a free [load] is fine there)
        skip_load = grid is not None and not isinstance(load, Protocol)
        check_equilibrium_case(model, parameters, None if skip_load else load, R0,
                               growth=getattr(rc, "growth", "paper"))
    except ParameterError as exc:
        raise ConfigError(str(exc)) from None
    if grid is not None:
        grid = _check_grid(grid, parameters)
    return {"model": model, "parameters": parameters, "R0": R0, "load": load,
            "options": options, "grid": grid}


def _check_grid(grid: dict[str, Any], parameters) -> dict[str, Any]:
    for key in grid:
        if key not in _GRID_KEYS:
            raise ConfigError(f"[grid] unknown key {key!r}; allowed: "
                              f"{', '.join(sorted(_GRID_KEYS))}")
    if "k" in grid and "k_half" in grid:
        raise ConfigError("[grid] give either k or k_half (= k/2), not both")
    if ("c_H" in grid) == ("P_ext" in grid):
        raise ConfigError("[grid] needs exactly one load axis: c_H (gel) or P_ext (pressure)")
    out = {}
    for key, val in grid.items():
        if not isinstance(val, list) or not val or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in val):
            raise ConfigError(f"[grid] {key} must be a non-empty list of numbers, got {val!r}")
        out[key] = [float(v) for v in val]
    if "k_half" in out:
        out["k"] = [2.0 * v for v in out.pop("k_half")]
    out.setdefault("k", [parameters.k])
    return out


# --------------------------------------------------------------------------- commands
def _write_profile_csv(path: Path, result) -> None:
    cols = result.profile_table()
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["r_um" if name == "r" else name for name in cols])
        for row in zip(*cols.values(), strict=True):
            w.writerow([f"{v:.12g}" for v in row])


def _one_case(cfg, out: Path, quiet: bool) -> int:
    from ..radial.equilibrium import equilibrium_radius

    t0 = time.perf_counter()
    res = equilibrium_radius(cfg["parameters"], cfg["load"], cfg["R0"], **cfg["options"])
    summary = res.to_dict()
    summary.update(parameters=cfg["parameters"].to_dict(), load=cfg["load"].to_dict(),
                   R0=cfg["R0"], wall_time_s=round(time.perf_counter() - t0, 3))
    (out / "equilibrium.json").write_text(json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
    if res.ok:
        _write_profile_csv(out / "profile.csv", res)
    if not quiet:
        R = "none" if res.R_eq is None else f"{res.R_eq:.6g} um"
        print(f"status: {res.status}; R_eq = {R}\n{res.message}\nwrote {out}")
    return 0


def _grid(cfg, out: Path, quiet: bool) -> int:
    from ..analysis.phase import phase_diagram
    from ..plotting.equilibrium import plot_phase_diagram

    g = cfg["grid"]
    t0 = time.perf_counter()
    axis = {"c_H": g["c_H"]} if "c_H" in g else {"P_ext": g["P_ext"]}
    R0 = cfg["R0"] if cfg["R0"] is not None else 50.0
    ds = phase_diagram(cfg["parameters"], g["k"], R0=R0, **axis, **cfg["options"])
    ds.to_netcdf(out / "phase.nc")
    plot_phase_diagram(ds).savefig(out / "phase.png", dpi=120)
    _write_phase_summary(ds, out / "phase.json", time.perf_counter() - t0)
    if not quiet:
        print(f"{ds.R_eq.size} grid points, {int((ds.status == 0).sum())} equilibria; "
              f"wrote {out / 'phase.nc'}, phase.png, phase.json")
    return 0


def _write_phase_summary(ds, path: Path, wall: float) -> None:
    from ..radial.equilibrium import STATUSES

    axis = "c_H" if "c_H" in ds.dims else "P_ext"
    counts = {s: int((ds.status == i).sum()) for i, s in enumerate(STATUSES)}
    failed = []
    for i, k in enumerate(ds.k.values):
        for j, v in enumerate(ds[axis].values):
            if STATUSES[int(ds.status[i, j])] == "failed":
                failed.append({"k": float(k), axis: float(v),
                               "message": str(ds.message.values[i, j])})
    path.write_text(json.dumps({"counts": counts, "failed": failed,
                                "wall_time_s": round(wall, 2)}, indent=2) + "\n")


def run(args) -> int:
    """Entry of the subcommand; returns the exit code (errors go to the one handler of
    :func:`spheroid.cli.main`)."""
    from ._output import prepare_output

    if args.figure8:
        from ..analysis.phase import figure8

        with prepare_output(args.out, overwrite=args.overwrite, kind="equilibrium") as folder:
            t0 = time.perf_counter()
            files = figure8(folder.path, K=args.K)
        if not args.quiet:
            print(f"Figure 8 in {time.perf_counter() - t0:.1f} s: "
                  + ", ".join(str(f.name) for f in files))
        return 0
    if args.config is None:
        raise ConfigError("give a CONFIG file (or --figure8)")
    from ..io.config import resolve_config

    cfg = read_config(resolve_config(args.config, "equilibrium"))
    for key in ("N", "root", "quadrature"):
        if getattr(args, key) is not None:
            cfg["options"][key] = getattr(args, key)
    with prepare_output(args.out, overwrite=args.overwrite, kind="equilibrium") as folder:
        if cfg["grid"] is not None:
            return _grid(cfg, folder.path, args.quiet)
        return _one_case(cfg, folder.path, args.quiet)


def main(argv=None) -> int:
    """``python -m spheroid.cli.equilibrium``: the ``spheroid`` command line (give
    ``equilibrium`` as the first argument)."""
    from . import main as spheroid_main

    return spheroid_main(argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
