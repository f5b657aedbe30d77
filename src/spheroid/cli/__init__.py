"""Command line: ``spheroid run``, ``spheroid info`` and the subcommands of the analysis
modules. This layer parses arguments and writes files; it holds no physics."""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from .. import __version__
from ..config import RunConfig, default_config_path, example_config_paths, load_config
from ..errors import SpheroidError

__all__ = ["main", "run_config", "SUBCOMMAND_MODULES"]

#: modules that add a subcommand through ``add_parser(subparsers)``
SUBCOMMAND_MODULES: list[str] = [
    "spheroid.cli.equilibrium",
    "spheroid.cli.fit",
    "spheroid.cli.sweep",
    "spheroid.cli.reproduce",
    "spheroid.cli.compare",
    "spheroid.cli.compare_laws",
]


class _Progress:
    """Progress on stderr: a live line on a terminal, a line per 10 % otherwise."""

    def __init__(self, label: str, enabled: bool = True):
        self.label = label
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.last = -1
        self.t0 = time.perf_counter()

    def __call__(self, t: float, t_end: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * t / t_end)
        step = 1 if self.tty else 10
        if pct // step == self.last:
            return
        self.last = pct // step
        el = time.perf_counter() - self.t0
        msg = f"{self.label}: t = {t:7.2f} / {t_end:g} day ({pct:3d} %), {el:5.1f} s"
        if self.tty:
            sys.stderr.write("\r" + msg + ("\n" if pct >= 100 else ""))
        else:
            sys.stderr.write(msg + "\n")
        sys.stderr.flush()


def run_config(config: RunConfig, out: str | Path, *, progress: bool = True) -> dict:
    """Simulate ``config`` and write radius.csv, solution.nc, config.toml, summary.json and
    solution.png into ``out``. Files are written to a temporary folder first and moved into
    ``out`` at the end, so ``out`` never holds a half-written result. Returns the summary."""
    if config.geometry is not None and config.geometry.get("kind") == "axisymmetric":
        from ..axisym import run_config as run_axisymmetric
        return run_axisymmetric(config, out, progress=_Progress("spheroid run", progress))
    from ..plotting import plot_solution
    from ..simulate import simulate

    out = Path(out)
    sol = simulate(config.parameters, config.load, config.R0, config.t_end,
                   model=config.model, options=config.options,
                   output_interval=config.output_interval,
                   progress=_Progress("spheroid run", progress), growth=config.growth,
                   growth_parameters=config.growth_parameters)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        tmpd = Path(tmp)
        sol.to_csv(tmpd / "radius.csv")
        sol.to_netcdf(tmpd / "solution.nc")
        (tmpd / "config.toml").write_text(config.to_toml())
        summary = {
            "status": sol.status,
            "message": sol.message,
            "model": sol.model,
            "R0_um": sol.R0,
            "t_final_day": float(sol.t[-1]),
            "R_final_um": float(sol.R[-1]),
            "n_steps": int(sol.stats["n_steps"]),
            "wall_s": float(sol.stats["wall_s"]),
            "load_switches": sol.stats.get("switches", []),
            **growth_summary(config),
            "spheroid_version": __version__,
        }
        (tmpd / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        fig = plot_solution(sol)
        fig.savefig(tmpd / "solution.png", dpi=110)
        out.mkdir(parents=True, exist_ok=True)
        for f in tmpd.iterdir():
            shutil.move(str(f), out / f.name)
    return summary


def growth_summary(config: RunConfig) -> dict:
    """``growth_law``, ``growth_parameters`` and ``ignored_parameters`` (tumour parameters
    of ``[parameters]`` that cannot change R(t) under the law) for summary.json."""
    law = config.growth_law
    return {"growth_law": config.growth, "growth_parameters": dict(config.growth_parameters),
            "growth_law_dissipative": bool(law.dissipative),
            "ignored_parameters": list(law.ignored())}


def _cmd_run(args: argparse.Namespace) -> int:
    source = args.config if args.config is not None else default_config_path()
    config = load_config(source)
    summary = run_config(config, args.out, progress=not args.quiet)
    print(f"{summary['status']}: {summary['message']}")
    if summary.get("ignored_parameters"):
        print(f"growth law {summary['growth_law']!r} does not use "
              f"{', '.join(summary['ignored_parameters'])} of [parameters] (no effect on R)")
    files = summary.get("files", "radius.csv, solution.nc, solution.png, config.toml, "
                                 "summary.json")
    print(f"R({summary['t_final_day']:g} day) = {summary['R_final_um']:.4g} um; "
          f"wrote {files} to {args.out}")
    return 0 if summary["status"] in ("success", "vanished") else 3


def _cmd_info(args: argparse.Namespace) -> int:
    from ..parameters import parameter_set, parameter_sets

    print(f"spheroid {__version__}")
    print("parameter sets:")
    for name in parameter_sets():
        ps = parameter_set(name)
        print(f"  {name}: {ps.parameters.to_dict()} conditions={list(ps.loads)}")
    from ..growth import growth_law, growth_laws

    print("growth laws ([growth] law = NAME):")
    for name in growth_laws():
        law = growth_law(name)
        pars = ", ".join(f"{p.name}={p.default:g} [{p.unit}]" for p in law.parameters)
        print(f"  {name}: {law.description}; models: {', '.join(law.models)}"
              + (f"; parameters: {pars}" if pars else ""))
    print("example configs:")
    for name, path in example_config_paths().items():
        print(f"  {name}: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spheroid",
        description="Chemomechanical growth of tumour spheroids (Olaranont, Wei, Lowengrub "
        "& Wu). Units: um, day, stresses in units of the tumour shear modulus.")
    parser.add_argument("--version", action="version", version=f"spheroid {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="simulate one configuration (TOML); no CONFIG runs the "
                       "bundled default (Table 1 incompressible, free growth, 30 days)")
    p.add_argument("config", nargs="?", default=None, help="run configuration (TOML)")
    p.add_argument("--out", default="spheroid-out", help="output folder (default: "
                   "./spheroid-out)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("info", help="list parameter sets and example configurations")
    p.set_defaults(func=_cmd_info)
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SpheroidError as exc:
        print(f"spheroid {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
