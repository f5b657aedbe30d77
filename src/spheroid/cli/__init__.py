"""Command line: ``spheroid run``, ``spheroid info`` and the subcommands of the analysis
modules. This layer parses arguments and writes files; it holds no physics.

One entry point, :func:`main`, turns every error a user can cause into a one-line
``spheroid CMD: error: ...`` and exit code 2: a :class:`~spheroid.SpheroidError` from
the library, an OS error on a file or folder, a malformed TOML, JSON or CSV file.
Ctrl-C ends with a line and exit code 130. An unexpected internal error (a bug) prints
one line saying so and where its traceback was written (``--debug`` shows it instead).
Warnings (:class:`~spheroid.SpheroidWarning`) are printed as one ``warning:`` line.

Exit codes: 0 success (including a tumour that vanished), 2 refused input or a failed
simulation (its outputs say why), 1 an internal error (a bug: please report it),
130 interrupted, 141 when the reader of the output went away (``| head``).
``spheroid sweep`` returns 1 when points are left unfinished and
``spheroid reproduce`` 1 when a figure failed.

A subcommand is a module ``spheroid.cli.NAME`` with ``add_parser(subparsers)`` that sets
``func``, listed in :data:`SUBCOMMAND_MODULES`; ``add_parser`` must stay cheap (no
NumPy-heavy imports), so that ``spheroid --version`` and ``--help`` start fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from ..core.errors import SpheroidError, SpheroidWarning
from ..core.version import __version__

if TYPE_CHECKING:
    from ..io.config import RunConfig

__all__ = ["main", "run_config", "SUBCOMMAND_MODULES", "build_parser"]

#: modules that add a subcommand through ``add_parser(subparsers)``
SUBCOMMAND_MODULES: list[str] = [
    "spheroid.cli.equilibrium",
    "spheroid.cli.fit",
    "spheroid.cli.sweep",
    "spheroid.cli.reproduce",
    "spheroid.cli.infer",
    "spheroid.cli.compare",
    "spheroid.cli.compare_laws",
    "spheroid.cli.sensitivity",
    "spheroid.cli.design",
]


class _Progress:
    """Progress on stderr: a live line on a terminal, a line per 10 % (and at least one
    every :attr:`every` seconds of a long run) otherwise, with the time left at the
    rate so far."""

    every = 10.0

    def __init__(self, label: str, enabled: bool = True):
        self.label = label
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.last = -1
        self.t0 = time.perf_counter()
        self.printed = self.t0

    def __call__(self, t: float, t_end: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * t / t_end)
        step = 1 if self.tty else 10
        now = time.perf_counter()
        if pct // step == self.last and now - self.printed < (1.0 if self.tty
                                                               else self.every):
            return
        self.last = pct // step
        self.printed = now
        el = now - self.t0
        msg = f"{self.label}: t = {t:7.2f} / {t_end:g} day ({pct:3d} %), {el:5.1f} s"
        if 0 < t < t_end and el > 2.0:
            left = el * (t_end - t) / t
            msg += (f", about {left:.0f} s left" if left < 120 else
                    f", about {left / 60:.0f} min left")
        if self.tty:
            sys.stderr.write("\r" + msg + ("\n" if pct >= 100 else ""))
        else:
            sys.stderr.write(msg + "\n")
        sys.stderr.flush()


def run_config(config, out: str | Path, *, progress: bool = True) -> dict:
    """Simulate ``config`` and write radius.csv, solution.nc, config.toml, summary.json and
    solution.png into ``out``. Files are written to a temporary folder first and moved into
    ``out`` at the end, so ``out`` never holds a half-written result. Returns the summary.

    A failed simulation (breakdown, step budget, ...) is a complete result too: its files
    hold the solution up to the failure, ``summary.json`` the status and message, and the
    figure says that it failed.
    """
    import json
    import shutil
    import tempfile

    import numpy as np

    if config.geometry is not None and config.geometry.get("kind") == "axisymmetric":
        from ..axisym import run_config as run_axisymmetric
        return run_axisymmetric(config, out, progress=_Progress("spheroid run", progress))
    from ..plotting import plot_solution
    from ..radial.solvers.cost import cost_warning

    out = Path(out)
    costly = cost_warning(config.options, config.t_end, config.model)
    if costly:
        warnings.warn(costly, SpheroidWarning, stacklevel=2)
    sol = config.run(progress=_Progress("spheroid run", progress)).checked()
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
            "parameter_set": config.parameter_set,
            "load": config.load.to_dict(),
            "R0_um": sol.R0,
            "t_final_day": float(sol.t[-1]),
            # null (valid JSON) rather than NaN after a failure
            "R_final_um": float(sol.R[-1]) if np.isfinite(sol.R[-1]) else None,
            "n_steps": int(sol.stats["n_steps"]),
            "wall_s": float(sol.stats["wall_s"]),
            "units": "length um, time day, stresses in units of the tumour shear modulus mu",
            "load_switches": sol.stats.get("switches", []),
            **growth_summary(config),
            "spheroid_version": __version__,
        }
        (tmpd / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        fig = plot_solution(sol, parameter_set=config.parameter_set)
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
    from ..io.config import default_config_path, load_config, resolve_config
    from ._output import prepare_output

    source = (resolve_config(args.config, "run") if args.config is not None
              else default_config_path())
    config = load_config(source)
    with prepare_output(args.out, overwrite=args.overwrite, kind="run") as folder:
        summary = run_config(config, folder.path, progress=not args.quiet)
    print(f"{summary['status']}: {summary['message']}")
    if summary.get("ignored_parameters"):
        print(f"growth law {summary['growth_law']!r} does not use "
              f"{', '.join(summary['ignored_parameters'])} of [parameters] (no effect on R)")
    files = summary.get("files", "radius.csv, solution.nc, solution.png, config.toml, "
                                 "summary.json")
    R_final = summary["R_final_um"]
    R_text = "undefined (failed)" if R_final is None else f"{R_final:.4g} um"
    print(f"R({summary['t_final_day']:g} day) = {R_text}; wrote {files} to {args.out}")
    from ..core.status import OK_STATUSES

    if summary["status"] in OK_STATUSES:
        return 0
    print(f"spheroid run: error: the simulation failed ({summary['status']}); the files in "
          f"{args.out} describe the failure", file=sys.stderr)
    return 2


_UNITS_TEXT = """units: length um, time day, nutrient in units of its boundary value c_0,
  stresses (sigma, p, W, P_ext, c_H, k, K) in units of the tumour shear modulus mu
  (mu = 1; not Pa). The paper's pressure levels are fitted values per condition, not
  converted from Pa: use them by name, e.g. parameter_set = "table2-incompressible" and
  [load] condition = "2000Pa" (P_ext = 0.45 mu)."""


def _describe_load(load) -> str:
    d = load.to_dict()
    kind = d.pop("kind")
    return kind if not d else f"{kind} " + ", ".join(f"{k} = {v:g}" for k, v in d.items())


def _first_comment(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def _info_overview() -> None:
    from ..io.config import bundled_configs
    from ..io.data import dataset_info, list_datasets
    from ..model.parameters import parameter_set, parameter_sets

    print(f"spheroid {__version__}")
    print(_UNITS_TEXT)
    print("\nparameter sets (`spheroid info NAME` prints values, units and citation):")
    for name in parameter_sets():
        ps = parameter_set(name)
        conds = "; ".join(f"{c}: {_describe_load(ld)}" for c, ld in ps.loads.items())
        print(f"  {name} ({ps.model})\n    conditions: {conds}")
    _info_growth_laws()
    _info_loads()
    configs = bundled_configs()
    for kind, usage in (("run", "spheroid run NAME --out DIR"),
                        ("equilibrium", "spheroid equilibrium NAME --out DIR"),
                        ("fit", "spheroid fit --paper NAME --out DIR")):
        print(f"\n{kind} configs ({usage}):")
        for name, path in configs[kind].items():
            print(f"  {name:28s} {_first_comment(path)}")
    print("\ndatasets (`spheroid info NAME`; in fit configs: dataset = \"NAME\"):")
    for name in list_datasets():
        info = dataset_info(name)
        print(f"  {name:28s} {info['citation']}, {info['figure']}")
    from ..io.data.structure import list_structure_datasets, structure_dataset_info

    print("\nstructure datasets (replicates; in fit configs: dataset = \"NAME\", "
          "condition, observable):")
    for name in list_structure_datasets():
        info = structure_dataset_info(name)
        print(f"  {name:28s} {info['description']}; {info['licence']}")
    _info_observables()


def _info_observables() -> None:
    from ..model.observables import get_observable, observables

    print("\nobservables (fit/infer curves: observable = NAME, its parameters fitted or "
          "fixed by name):")
    for name in observables():
        o = get_observable(name)
        pars = ", ".join(f"{p.name}={p.default:g}" for p in o.parameters)
        print(f"  {name} [{o.unit}]: {o.description}" + (f"; parameters: {pars}" if pars
                                                         else ""))


def _info_growth_laws() -> None:
    from ..model.growth import growth_law, growth_laws

    print("\ngrowth laws ([growth] law = NAME, with the law's parameters in that table):")
    for name in growth_laws():
        law = growth_law(name)
        pars = ", ".join(f"{p.name}={p.default:g} [{p.unit}]" for p in law.parameters)
        print(f"  {name}: {law.description}; models: {', '.join(law.models)}"
              + (f"; parameters: {pars}" if pars else ""))


def _info_loads() -> None:
    from ..model.loads import BUILTIN_LOADS, load_kinds, load_plugin

    print("\nloads ([load] kind = NAME with its parameters; or an import path "
          "'module:NAME'):")
    print(f"  built-in: {', '.join(BUILTIN_LOADS)}")
    for name in load_kinds():
        if name in BUILTIN_LOADS:
            continue
        plugin = load_plugin(name)
        pars = ", ".join(f"{p.name}={p.default:g} [{p.unit}]" for p in plugin.parameters)
        print(f"  {name}: {plugin.description}" + (f"; parameters: {pars}" if pars else ""))


def _info_parameter_set(name: str) -> None:
    from ..model.parameters import PARAMETER_FIELDS, parameter_set

    ps = parameter_set(name)
    print(f"parameter set {ps.name} ({ps.model} model)")
    print(f"citation: {ps.citation}")
    print("parameters:")
    for key, value in ps.parameters.to_dict().items():
        if value is None:
            continue
        meta = PARAMETER_FIELDS[key]
        print(f"  {key:8s} = {value:<10g} [{meta['units']}]  {meta['meaning']}")
    print(f"  {'L':8s} = {ps.parameters.L:<10g} [um]  nutrient diffusion length L = sqrt(D)")
    print("conditions (use as [load] condition = \"NAME\" with parameter_set = "
          f"\"{ps.name}\"):")
    for cond, load in ps.loads.items():
        print(f"  {cond:10s} {_describe_load(load)}")
    print("units: stresses, P_ext, c_H, k and K in units of the tumour shear modulus mu; the "
          "pressure and gel values are fitted per condition (not converted from Pa)")


def _cmd_info(args: argparse.Namespace) -> int:
    if args.name is None:
        _info_overview()
        return 0
    from ..core.errors import ConfigError
    from ..core.schema import unknown_message
    from ..io.config import bundled_configs
    from ..io.data import dataset_info, list_datasets
    from ..model.parameters import parameter_sets

    name = args.name
    if name in parameter_sets():
        _info_parameter_set(name)
        return 0
    if name in list_datasets():
        info = dataset_info(name)
        print(f"dataset {name}: {info['description']}\ncitation: {info['citation']}, "
              f"{info['figure']}\nsource: {info['source']}")
        if info.get("note"):
            print(f"note: {info['note']}")
        for c in info["curves"]:
            print(f"  condition {c['condition']!r}: {c['description']} ({c['kind']})")
        return 0
    from ..model.growth import growth_law, growth_laws

    if name in growth_laws():
        law = growth_law(name)
        print(f"growth law {law.name}: {law.description}")
        print(f"citation: {law.citation}")
        print(f"models: {', '.join(law.models)}; energy-dissipative: "
              f"{'yes' if law.dissipative else 'no'}; uses from [parameters]: "
              f"{', '.join(law.uses) or 'none'}")
        for par in law.parameters:
            print(f"  {par.name:10s} = {par.default:<8g} [{par.unit}]  {par.meaning}")
        if law.assumptions:
            print(f"assumptions: {law.assumptions}")
        return 0
    for kind, configs in bundled_configs().items():
        if name in configs:
            print(f"# bundled {kind} config {name}: {configs[name]}")
            print(configs[name].read_text(), end="")
            return 0
    known = parameter_sets() + list_datasets() + growth_laws() + [
        n for c in bundled_configs().values() for n in c]
    raise ConfigError(unknown_message("parameter set, dataset, growth law or bundled "
                                      "config", name, known))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``spheroid`` with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="spheroid",
        description="Chemomechanical growth of tumour spheroids (Olaranont, Wei, Lowengrub "
        "& Wu). Units: um, day, stresses in units of the tumour shear modulus mu (not Pa); "
        "`spheroid info` lists parameter sets, bundled configs and datasets.")
    parser.add_argument("--version", action="version", version=f"spheroid {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback of an internal error")
    parser.add_argument("--allow-import", action="store_true",
                        help="allow a configuration to import Python code it names as "
                        "'module:NAME' (e.g. [growth] law = \"mylaws:LAW\"); accepted "
                        "after any command too. Without it such an import is refused "
                        "(see also SPHEROID_ALLOW_IMPORT)")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="simulate one configuration (TOML file or the NAME of a "
                       "bundled run config); no CONFIG runs the bundled default (Table 1 "
                       "incompressible, free growth, 30 days)")
    p.add_argument("config", nargs="?", default=None,
                   help="run configuration: a TOML file or a bundled name (spheroid info)")
    p.add_argument("--out", default="spheroid-out", help="output folder (default: "
                   "./spheroid-out); refused if it holds earlier results, unless --overwrite")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the earlier results in --out")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("info", help="units; parameter sets, growth laws, bundled configs and "
                       "datasets; `info NAME` for one of them")
    p.add_argument("name", nargs="?", default=None,
                   help="a parameter set, growth law, dataset or bundled config")
    p.set_defaults(func=_cmd_info)
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
    return parser


def _user_error_types() -> tuple[type[BaseException], ...]:
    """Errors a user causes with a bad file: OS errors and malformed TOML/JSON/CSV."""
    import csv
    import json
    import tomllib

    return (OSError, tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError,
            csv.Error)


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename!s}" if exc.filename else ""
        return f"{exc.strerror}{where}"
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    sys.stderr.write(f"spheroid: warning: {' '.join(str(message).split())}\n")


def _internal_error(command: str, exc: BaseException, debug: bool) -> int:
    import tempfile
    import traceback

    if debug:
        traceback.print_exception(exc)
        return 1
    text = "".join(traceback.format_exception(exc))
    try:
        with tempfile.NamedTemporaryFile("w", prefix="spheroid-traceback-", suffix=".txt",
                                         delete=False) as fh:
            fh.write(f"spheroid {__version__}: {' '.join(sys.argv)}\n{text}")
            where = f"traceback written to {fh.name}"
    except OSError:
        where = "rerun with --debug to see the traceback"
    print(f"spheroid {command}: internal error (a bug in spheroid, not in your input): "
          f"{type(exc).__name__}: {_one_line(exc)}; {where}; please report it",
          file=sys.stderr)
    return 1


def _ignore_further_interrupts() -> None:
    """After the first Ctrl-C, a second one (while the command cleans up) must not end
    in a traceback."""
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):  # not the main thread
        pass


def _exit_now(code: int) -> None:
    """End the process after Ctrl-C without the interpreter's shutdown: the command's
    ``finally`` blocks have run (workers stopped, temporary folders removed), and the
    final garbage collection of a large run can take seconds the user asked not to wait."""
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def main(argv: list[str] | None = None) -> int:
    """Run the ``spheroid`` command line with ``argv`` (default ``sys.argv[1:]``); returns
    the exit code (see the module docstring)."""
    import os

    args_list = sys.argv[1:] if argv is None else list(argv)

    from ..core.plugins import ENV_VAR

    allow_before = os.environ.get(ENV_VAR)
    if "--allow-import" in args_list:  # accepted anywhere on the line, for every command
        from ..core.plugins import allow_imports

        args_list = [a for a in args_list if a != "--allow-import"]
        allow_imports("all")
    try:
        return _main(args_list, argv)
    finally:
        if argv is None:
            # the command has finished (its results are written or it was refused): a
            # Ctrl-C while the interpreter exits must not end in a traceback
            _ignore_further_interrupts()
        else:  # a call from Python: leave its environment as it was
            if allow_before is None:
                os.environ.pop(ENV_VAR, None)
            else:
                os.environ[ENV_VAR] = allow_before


def _main(args_list: list[str], argv: list[str] | None) -> int:
    debug = "--debug" in args_list
    from ._guard import note_interrupt

    note_interrupt("")  # (a note of an earlier call in this process does not carry over)
    command = "?"
    with warnings.catch_warnings():
        warnings.simplefilter("default", SpheroidWarning)
        warnings.showwarning = _show_warning
        try:
            parser = build_parser()
            args = parser.parse_args(args_list)
            command = args.command
            return int(args.func(args) or 0)
        except SpheroidError as exc:
            print(f"spheroid {command}: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            from ._guard import interrupted

            if argv is None:  # the process's own command line (not a call from Python)
                _ignore_further_interrupts()  # (a second Ctrl-C while this line prints)
            print(interrupted(command), file=sys.stderr)
            if argv is None:
                _exit_now(130)
            return 130
        except BrokenPipeError:  # e.g. `spheroid info | head`: the reader left, not an error
            import os

            try:  # no second BrokenPipeError when Python flushes stdout at exit
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return 141  # 128 + SIGPIPE, as a shell reports it
        except SystemExit:
            raise
        except Exception as exc:  # noqa: BLE001 - the one handler of the command line
            if isinstance(exc, _user_error_types()):
                print(f"spheroid {command}: error: {_one_line(exc)}", file=sys.stderr)
                return 2
            return _internal_error(command, exc, debug)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
