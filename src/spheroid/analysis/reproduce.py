r"""Regenerate the paper's result figures and tables (``spheroid reproduce``).

:func:`reproduce` computes the datasets behind each figure (parameter studies and named
cases from :mod:`spheroid.analysis.studies`), caches each one as netCDF in ``OUT/data/`` under a
hash of its full configuration (so a re-run reuses it), draws each figure with
:mod:`spheroid.plotting.paper`, and writes ``OUT/<fig>.png``, ``OUT/<fig>.pdf``,
``OUT/<fig>.nc`` (the data behind it) and ``OUT/index.json`` (every file written, with
notes on what is missing).

All simulation points of all figures requested are mapped together over ``workers``
processes (default: all cores). ``quick=True`` uses N = 24, a 0.1-day time-step cap and
fewer sweep values (:data:`spheroid.analysis.studies.PAPER_SWEEPS`); the full run (N = 100) is the
reference.

Figures S1/S2 (violin plots of fit ensembles) need the fitting module's ensembles; when
they are missing, the figure is skipped with a note in the index.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from ..core.errors import ParameterError
from ..core.version import __version__
from ..model.loads import Protocol
from ..model.parameters import parameter_set
from .studies import (
    Plan,
    case_study,
    full_options,
    paper_base,
    paper_study,
    quick_options,
)

__all__ = ["reproduce", "FIGURES", "figure_names", "CAPTIONS", "FigureSpec",
           "FIGURE_SPECS", "register_figure", "Missing", "Inputs"]

MODELS = ("incompressible", "compressible")
STUDY_CASES = ("free", "gel-0.7%", "5000Pa")

#: the paper's captions (abridged only where they refer to other figures)
CAPTIONS: dict[str, str] = {
    "fig2": "A) Model fits (curves) to the data (symbols) of the tumor size evolution in free "
            "suspension, and in 0.3%, 0.5%, 0.7%, 0.8%, 0.9% and 1.0% agarose gels from Fig. "
            "1A in Helmlinger et al. B) Model fits (curves) to the data (symbols with error "
            "bars) when stresses are released by removing the gels [...] Fig. 1B in "
            "Helmlinger et al. C) Model fits (curves) of the data (symbols with errorbars) of "
            "the tumor size evolution in free static suspension, 500 Pa, 2000 Pa and 5000 Pa "
            "from Fig 1 in Montel et al. Bands indicate results that are within 10% of the "
            "best fitting set of parameters. Solid curves: Incompressible model, dashed "
            "curves: Compressible model.",
    "fig3": "The normal stress average sigma_N distributions at different times for A) free "
            "case (F_ext=0), B) 0.7% gel concentration, and C) 1% gel concentration. The "
            "solid and dashed lines show the results of the incompressible and compressible "
            "models, respectively.",
    "fig4": "The volumetric growth rate gamma distributions at different times for A) free "
            "case (F_ext=0), B) 0.7% gel concentration, and C) free case in Parameter Table 2, "
            "and D) 5000 Pa. The solid and dashed lines correspond to results using the "
            "incompressible and compressible models, respectively.",
    "fig5": "The radii (A,B), the growth rates (C,D), the velocities (E,F) and elastic volume "
            "variation (G,H) for the models (solid-incompressible, dashed-compressible) using "
            "the best fit parameters. A) and B) show the radius evolution from T = 0 to T = 20 "
            "for free growth and 0.7% gel confinement, respectively, with error bars from the "
            "experimental data. C) and D) depict the growth rates gamma in the tumor spheroid "
            "at different times for free growth (C) and 0.7% gel confinement (D). E) and F) "
            "show the cell velocities v [...]; G) and H) present the corresponding elastic "
            "volumetric variations J_e.",
    "fig6": "Study of the parameter k, which represents the chemical energy coefficient that "
            "influences the proliferation rate. Figures A), B), and C) show the evolution of "
            "tumor along the time (days) for the free case, with gel confinement (0.7% gel), "
            "and with an applied static external pressure (5000 Pa). The solid and dashed "
            "lines indicate results using the incompressible and compressible models, "
            "respectively. Figures D), E), and F) show the elastic volumetric variations at "
            "time T = 100 for the compressible model.",
    "fig7": "Study of the relaxation parameter beta for the free case, gel confinement (0.7% "
            "gel), and an applied external pressure (5000 Pa). A),B), and C) show tumor "
            "evolution over time (days) for each case. D), E), and F) depict the volumetric "
            "growth rate distributions in the normalized radial direction at T = 100. The "
            "solid and dashed lines correspond to the incompressible and compressible model "
            "results, respectively. G), H), and I) display elastic volumetric variation at "
            "T = 100 for the compressible model.",
    "fig8": "Numerically predicted equilibrium radii (log scale) for the incompressible model "
            "without elastic relaxation beta=0 under A) gel confinement (c_H) and B) external "
            "pressure (P_ext) with L=65, gamma_c=0.7 as functions of chemical energy "
            "coefficient k/2. C) and D) show numerical results of fe_theta (0 to 1) under "
            "varying k, c_H, P_ext.",
    "fig9": "Study of the parameter K, which represents the bulk modulus and influences tissue "
            "compressibility. Figures A) & B) and C) show the evolution of tumor along time "
            "(days) for the free case, with gel confinement (0.7% gel), and with an applied "
            "static external pressure (5000 Pa). [...] The solid lines indicate "
            "incompressible results and dashed lines indicate compressible results. E) and F) "
            "show the elastic volumetric variations at time T = 100 for the compressible "
            "model.",
    "figS1": "Violin plots displaying the distribution of data sets that are within 10% of "
             "the best fitting relative error from Figure 2A [...] blue is for the "
             "incompressible model and red is for the compressible model.",
    "figS2": "Violin plots showing the distribution of data sets that are within 10% of the "
             "best fitting relative error from Figure 2C [...]",
    "figS3": "Study of the parameter beta where A), B), and C) display the normal stress "
             "average sigma_N distribution at T=100 for free case, with gel confinement (0.7% "
             "gel), and with an applied static external pressure (5000 Pa), respectively.",
    "figS4": "Study of the parameter k where A), B), and C) display the normal stress average "
             "sigma_N distribution at T=100 [...] D), E), and F) display the growth rate gamma "
             "distribution at T=100 for free case, with gel confinement (0.7% gel), and with "
             "an applied static external pressure (5000 Pa), respectively.",
    "figS5": "Study of the parameter K where A), B), and C) display the normal stress average "
             "sigma_N distribution at T=100 [...] D), E), and F) display the growth rate gamma "
             "distribution at T=100 [...]",
    "figS6": "Study of the parameter gamma_c, which characterizes the uptake rate in our "
             "nutrient transportation equation [...] A) & B) and C) show the evolution of "
             "tumor [...] D) & E) and F) show the normal stress average sigma_N [...] at "
             "T = 100. G) & H) and I) the volumetric growth rate [...] J) & K) and L) the "
             "elastic volumetric variation at time T = 100 for compressible model.",
    "figS7": "Study of the parameter L=sqrt(D), which characterizes the diffusion length "
             "(D = L^2) [...] same panels as Figure S6.",
    "table3": "AICc scores comparing between incompressible and compressible models.",
}


# ----------------------------------------------------------------------------------------
# jobs: named datasets


@dataclass
class Context:
    quick: bool
    notes: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    _curves: dict | None = None

    @property
    def options(self):
        return quick_options() if self.quick else full_options()

    @property
    def models(self) -> tuple[str, ...]:
        return MODELS

    def curves(self) -> dict[str, Any]:
        """Measured curves keyed ``"A:free"`` etc."""
        if self._curves is None:
            from ..io.data import load_dataset

            self._curves = {}
            for panel, name in (("A", "helmlinger1997-fig1a"), ("B", "helmlinger1997-fig1b"),
                                ("C", "montel2011-fig1b")):
                for curve in load_dataset(name):
                    self._curves[f"{panel}:{curve.condition}"] = curve
        return self._curves


def _profile_cases(ctx: Context) -> Plan:
    cases = {}
    for case in ("free", "gel-0.7%", "gel-1%", "free-table2", "5000Pa"):
        for model in ctx.models:
            p, ld, R0 = paper_base(case, model)
            cases[f"{case}/{model}"] = (p, ld, R0, model)
    return case_study(cases, 40.0, options=ctx.options, profile_times=(1, 5, 10, 20, 40),
                      output_interval=1.0, _plan_only=True)


def _fig5_cases(ctx: Context) -> Plan:
    cases = {}
    for case in ("free", "gel-0.7%"):
        for model in ctx.models:
            p, ld, R0 = paper_base(case, model)
            cases[f"{case}/{model}"] = (p, ld, R0, model)
    return case_study(cases, 20.0, options=ctx.options, profile_times=(1, 5, 10, 20),
                      output_interval=0.5, _plan_only=True)


def _base100_cases(ctx: Context) -> Plan:
    cases = {}
    for case in STUDY_CASES:
        for model in ctx.models:
            p, ld, R0 = paper_base(case, model)
            cases[f"{case}/{model}"] = (p, ld, R0, model)
    return case_study(cases, 100.0, options=ctx.options, profile_times=(100.0,),
                      output_interval=1.0, _plan_only=True)


#: Fig 2: (panel, condition, parameter table, gel release time [day of the experiment])
FIG2_CASES = (("A", "free", "table1", None), ("A", "gel-0.7%", "table1", None),
              ("A", "gel-1%", "table1", None),
              ("B", "free", "table1", None), ("B", "gel-0.7%", "table1", 32.0),
              ("B", "gel-1%", "table1", 26.0),
              ("C", "free", "table2", None), ("C", "500Pa", "table2", None),
              ("C", "2000Pa", "table2", None), ("C", "5000Pa", "table2", None))


def _fig2_cases(ctx: Context) -> tuple[Plan, dict[str, float]]:
    curves = ctx.curves()
    cases, t0s = {}, {}
    t_end = 40.0
    for panel, cond, table, release in FIG2_CASES:
        curve = curves.get(f"{panel}:{cond}")
        if curve is not None:
            t0, R0 = curve.t0, curve.R0
        else:
            t0 = 0.0
            R0 = 100.0 if table == "table2" else (75.0 if cond == "free" else 50.0)
        for model in ctx.models:
            ps = parameter_set(f"{table}-{model}")
            load = ps.load(cond)
            if release is not None:
                load = Protocol.release(load, float(release) - t0)
            label = f"{panel}:{cond}/{model}"
            cases[label] = (ps.parameters, load, R0, model)
            t0s[label] = t0
    return case_study(cases, t_end, options=ctx.options, profile_times=(t_end,),
                      output_interval=0.5, fields=("gamma",), _plan_only=True), t0s


def _study_cases(param: str, ctx: Context) -> list[tuple[str, str]]:
    """(case, model) of the runs of the study of ``param`` (K: compressible only)."""
    return [(case, model) for case in STUDY_CASES for model in ctx.models
            if not (param == "K" and model != "compressible")]


def _study_plans(param: str, ctx: Context) -> dict[tuple[str, str], Plan]:
    return {(case, model): paper_study(param, model, case, quick=ctx.quick, _plan_only=True)
            for case, model in _study_cases(param, ctx)}


def _combine_study(parts: dict[tuple[str, str], xr.Dataset], param: str) -> xr.Dataset:
    dss = []
    for (case, model), ds in parts.items():
        ds = ds.copy()
        ds["base_parameters"] = ((), ds.attrs.get("base_parameters", ""))
        ds["load"] = ((), ds.attrs.get("load", ""))
        dss.append(ds.expand_dims("run").assign_coords(case=("run", [case]),
                                                       model=("run", [model])))
    if not dss:
        return xr.Dataset(coords={"run": [], "value": []})
    out = xr.concat(dss, dim="run", combine_attrs="drop_conflicts")
    out["value"].attrs["parameter"] = param
    out.attrs["parameter"] = param
    return out


# ----------------------------------------------------------------------------------------
# figures: one registered spec each


@dataclass
class Inputs:
    """What a figure's ``draw`` receives: the computed datasets by key, the measured
    curves, the context and where to write extra files."""

    datasets: dict[str, xr.Dataset]
    curves: dict[str, Any]
    ctx: Context
    out: Path
    entry: dict[str, Any]
    quick: bool
    workers: int | None
    log: Callable[[str], None]


@dataclass(frozen=True)
class FigureSpec:
    """One figure or table of the paper.

    Attributes
    ----------
    name : str
        ``fig5``, ``figS3``, ``table3``, ...
    description : str
        One line: what the figure shows here.
    caption : str
        The paper's caption (abridged only where it refers to other figures).
    citation : str
        Where it is in the paper.
    plan : callable ``Context -> dict[key, Plan]``
        The simulation datasets it needs; a key shared by several figures is computed
        once (and cached in ``OUT/data/``).
    draw : callable ``Inputs -> (Figure or None, Dataset or None)``
        Draws the figure (and writes any extra files, listed in ``entry["files"]``);
        returns the figure and the data behind it. Raises :class:`Missing` when data
        it needs is not available.
    needs_curves : bool
        Whether it uses the measured data.
    """

    name: str
    description: str
    caption: str
    citation: str
    plan: Callable[[Context], dict[str, Plan]]
    draw: Callable[[Inputs], tuple[Any, Any]]
    needs_curves: bool = False


#: the registered figures, in the order ``spheroid reproduce`` makes them
FIGURE_SPECS: dict[str, FigureSpec] = {}


def register_figure(spec: FigureSpec) -> FigureSpec:
    """Add ``spec`` to :data:`FIGURE_SPECS` (a new figure touches only its own spec)."""
    if spec.name in FIGURE_SPECS:
        raise ParameterError(f"figure {spec.name!r} is already registered")
    FIGURE_SPECS[spec.name] = spec
    return spec


def figure_names() -> list[str]:
    """All figure (and table) names ``spheroid reproduce`` knows."""
    return list(FIGURE_SPECS)


def _no_plan(ctx: Context) -> dict[str, Plan]:
    return {}


def _fig2_plan(ctx: Context) -> dict[str, Plan]:
    plan, t0s = _fig2_cases(ctx)
    ctx.extra["fig2_t0"] = t0s
    return {"fig2": plan}


def _fig2_data(inp: Inputs) -> xr.Dataset:
    ds = inp.datasets["fig2"]
    if "t0" not in ds:
        t0 = inp.ctx.extra["fig2_t0"]
        ds["t0"] = ("case", [t0[str(c)] for c in ds["case"].values],
                    {"units": "day", "long_name": "day of the first data point"})
    return ds


def _study_keys(param: str, ctx: Context) -> dict[tuple[str, str], str]:
    return {(case, model): f"study-{param}-{case}-{model}"
            for case, model in _study_cases(param, ctx)}


def _study_plan(param: str, with_base: bool = False):
    def plan(ctx: Context) -> dict[str, Plan]:
        by_case = _study_plans(param, ctx)
        plans = {key: by_case[cm] for cm, key in _study_keys(param, ctx).items()}
        if with_base:
            plans["base100"] = _base100_cases(ctx)
        return plans
    return plan


def _study_draw(fig: str, param: str, with_base: bool = False):
    def draw(inp: Inputs):
        from ..plotting import paper as pp

        ds = _combine_study({cm: inp.datasets[key] for cm, key in
                             _study_keys(param, inp.ctx).items()}, param)
        if with_base:
            return getattr(pp, fig)(ds, reference=inp.datasets["base100"]), ds
        return getattr(pp, fig)(ds), ds
    return draw


def _draw_fig2(inp: Inputs):
    from ..plotting import paper as pp

    ds = _fig2_data(inp)
    return pp.fig2(ds, inp.curves), ds


def _draw_profiles(fig: str):
    def draw(inp: Inputs):
        from ..plotting import paper as pp

        return getattr(pp, fig)(inp.datasets["profiles"]), inp.datasets["profiles"]
    return draw


def _draw_fig5(inp: Inputs):
    from ..plotting import paper as pp

    data = {c: inp.curves.get(f"A:{c}") for c in ("free", "gel-0.7%")}
    return pp.fig5(inp.datasets["fig5"], data), inp.datasets["fig5"]


def _draw_fig8(inp: Inputs):
    return _fig8(inp.out, inp.entry, inp.quick)


def _draw_table3(inp: Inputs):
    return None, _table3(_fig2_data(inp), inp.curves, inp.out, inp.entry)


def _draw_violins(fig: str):
    def draw(inp: Inputs):
        return _fitting_figure(fig, inp.out, inp.entry, inp.quick, inp.workers, inp.ctx,
                               inp.log)
    return draw


def _cite(what: str) -> str:
    return f"Olaranont, Wei, Lowengrub & Wu, {what}"


_STUDIES = {"fig6": ("k", False), "fig7": ("beta", False), "fig9": ("K", True),
            "figS3": ("beta", False), "figS4": ("k", False), "figS5": ("K", True),
            "figS6": ("gamma_c", False), "figS7": ("L", False)}
_DESCRIPTIONS = {
    "fig2": "R(t) with the paper's best-fit parameters vs the data (Tables 1, 2)",
    "fig3": "sigma_N profiles at times (free, 0.7 % and 1 % gel)",
    "fig4": "gamma profiles at times (free, 0.7 % gel, free Table 2, 5000 Pa)",
    "fig5": "R, gamma, v, J_e for free and 0.7 % gel, T = 0..20",
    "fig6": "study of k",
    "fig7": "study of beta",
    "fig8": "equilibrium radius phase diagrams (equilibrium module)",
    "fig9": "study of K (compressible)",
    "figS1": "violins of the Helmlinger fits (fitting module)",
    "figS2": "violins of the Montel fits (fitting module)",
    "figS3": "beta study: sigma_N at T = 100",
    "figS4": "k study: sigma_N, gamma at T = 100",
    "figS5": "K study: sigma_N, gamma at T = 100",
    "figS6": "study of gamma_c",
    "figS7": "study of L",
    "table3": "ERR and AICc of both models (fitting module)",
}


def _register_paper_figures() -> None:
    for name, description in _DESCRIPTIONS.items():
        where = ("Table 3" if name == "table3" else
                 f"Supplement Figure {name[3:]}" if name.startswith("figS") else
                 f"Figure {name[3:]}")
        kw: dict[str, Any] = {}
        if name in _STUDIES:
            param, base = _STUDIES[name]
            kw = dict(plan=_study_plan(param, base), draw=_study_draw(name, param, base))
        elif name == "fig2":
            kw = dict(plan=_fig2_plan, draw=_draw_fig2, needs_curves=True)
        elif name in ("fig3", "fig4"):
            kw = dict(plan=lambda ctx: {"profiles": _profile_cases(ctx)},
                      draw=_draw_profiles(name))
        elif name == "fig5":
            kw = dict(plan=lambda ctx: {"fig5": _fig5_cases(ctx)}, draw=_draw_fig5,
                      needs_curves=True)
        elif name == "fig8":
            kw = dict(plan=_no_plan, draw=_draw_fig8)
        elif name == "table3":
            kw = dict(plan=_fig2_plan, draw=_draw_table3, needs_curves=True)
        else:  # figS1, figS2
            kw = dict(plan=_no_plan, draw=_draw_violins(name))
        register_figure(FigureSpec(name=name, description=description,
                                   caption=CAPTIONS[name], citation=_cite(where), **kw))


class _Log:
    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.enabled:
            print(f"[reproduce {time.perf_counter() - self.t0:7.1f} s] {msg}", file=sys.stderr,
                  flush=True)


def _points_progress(log: _Log, n_total: int) -> Callable[[int, int], None]:
    state = {"last": -1}

    def cb(done: int, total: int) -> None:
        step = max(1, total // 20)
        if done == total or done // step != state["last"]:
            state["last"] = done // step
            log(f"simulated {done}/{total} points")
    return cb


def _load_nc(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def _save_nc(ds: xr.Dataset, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    ds.to_netcdf(tmp)
    os.replace(tmp, path)


def reproduce(out: str | Path, *, only: Sequence[str] | None = None, quick: bool = False,
              workers: int | None = None, progress: bool = True, dpi: int = 130,
              formats: Sequence[str] = ("png", "pdf")) -> dict[str, Any]:
    """Regenerate the paper's figures and tables into ``out``.

    Parameters
    ----------
    out : path
        Output folder; ``out/data/`` holds the cached datasets.
    only : sequence of str, optional
        Figure names (:func:`figure_names`), default all.
    quick : bool
        Reduced run (coarse grid, fewer sweep values, small Figure 8 grid).
    workers : int, optional
        Processes for the simulations (default: all cores).
    progress : bool
        Progress lines on stderr.
    dpi : int
        Resolution of the PNG files.

    Returns
    -------
    dict
        The index written to ``out/index.json``.
    """
    import matplotlib.pyplot as plt

    names = figure_names() if not only else list(only)
    bad = [n for n in names if n not in FIGURE_SPECS]
    if bad:
        raise ParameterError(f"unknown figure(s) {', '.join(map(repr, bad))} in 'only'; "
                             f"allowed: {', '.join(FIGURE_SPECS)}")
    out = Path(out)
    datadir = out / "data"
    datadir.mkdir(parents=True, exist_ok=True)
    log = _Log(progress)
    t_start = time.perf_counter()
    ctx = Context(quick=quick)

    # 1. the datasets every requested figure needs (a shared key is computed once)
    plans: dict[str, Plan] = {}
    for fig in names:
        for key, plan in FIGURE_SPECS[fig].plan(ctx).items():
            plans.setdefault(key, plan)

    # 2. load cached datasets, compute the rest with one pool for all points
    datasets: dict[str, xr.Dataset] = {}
    todo: list[tuple[str, Plan, Path]] = []
    for key, plan in plans.items():
        path = datadir / f"{key.replace('%', 'pc')}-{plan.key()}.nc"
        if path.is_file():
            datasets[key] = _load_nc(path)
        else:
            todo.append((key, plan, path))
    log(f"{len(plans)} datasets: {len(datasets)} cached, {len(todo)} to compute "
        f"({sum(len(p.specs) for _, p, _ in todo)} simulation points, "
        f"{workers or os.cpu_count()} workers)")
    if todo:
        from .studies import run_specs

        specs = [s for _, p, _ in todo for s in p.specs]
        results = run_specs(specs, workers, _points_progress(log, len(specs)))
        i = 0
        for key, plan, path in todo:
            ds = plan.assemble(results[i:i + len(plan.specs)])
            i += len(plan.specs)
            ds.attrs.update({"spheroid_version": __version__, "config_hash": plan.key(),
                             "quick": int(quick)})
            _save_nc(ds, path)
            datasets[key] = ds

    # 3. figures
    index: dict[str, Any] = {"spheroid_version": __version__, "quick": bool(quick),
                             "command": _command(out, only, quick), "figures": {},
                             "notes": ctx.notes}
    need_curves = any(FIGURE_SPECS[f].needs_curves for f in names)
    curves = ctx.curves() if need_curves else {}
    for fig in names:
        spec = FIGURE_SPECS[fig]
        entry: dict[str, Any] = {"description": spec.description, "caption": spec.caption,
                                 "citation": spec.citation, "files": [], "notes": []}
        index["figures"][fig] = entry
        inputs = Inputs(datasets=datasets, curves=curves, ctx=ctx, out=out, entry=entry,
                        quick=quick, workers=workers, log=log)
        try:
            figure, data = spec.draw(inputs)
        except Missing as exc:
            entry["missing"] = str(exc)
            log(f"{fig}: skipped ({exc})")
            continue
        except Exception as exc:  # noqa: BLE001 - one broken figure must not stop the rest
            entry["error"] = f"{type(exc).__name__}: {exc}"
            log(f"{fig}: FAILED ({entry['error']})")
            continue
        if data is not None:
            path = out / f"{fig}.nc"
            _save_nc(data, path)
            entry["files"].append(path.name)
        if figure is not None:
            for fmt in formats:
                path = out / f"{fig}.{fmt}"
                figure.savefig(path, dpi=dpi)
                entry["files"].append(path.name)
            plt.close(figure)
        log(f"{fig}: wrote {', '.join(entry['files'])}")
    index["wall_s"] = round(time.perf_counter() - t_start, 1)
    _merge_previous_index(out, index)
    index["files"] = sorted({f for e in index["figures"].values() for f in e["files"]})
    (out / "index.json").write_text(json.dumps(index, indent=2) + "\n")
    log(f"done in {index['wall_s']} s; index: {out / 'index.json'}")
    return index


def _merge_previous_index(out: Path, index: dict) -> None:
    """Keep the entries of figures made by an earlier run into ``out`` (e.g. before an
    ``--only`` re-run) whose files are all still there; this run's entries win."""
    path = out / "index.json"
    if not path.is_file():
        return
    try:
        old = json.loads(path.read_text()).get("figures", {})
    except (json.JSONDecodeError, AttributeError):
        return
    merged = {}
    for name in FIGURE_SPECS:
        if name in index["figures"]:
            merged[name] = index["figures"][name]
        elif name in old and old[name].get("files") and \
                all((out / f).is_file() for f in old[name]["files"]):
            merged[name] = {**old[name], "from_earlier_run": True}
    index["figures"] = merged


class Missing(Exception):
    """A figure cannot be made because data it needs (a bundled fit) is not available."""


def _command(out, only, quick) -> str:
    cmd = f"spheroid reproduce --out {out}"
    if only:
        cmd += f" --only {','.join(only)}"
    if quick:
        cmd += " --quick"
    return cmd


def _fig8(out: Path, entry, quick: bool):
    from .phase import FIGURE8_C_H, FIGURE8_K_HALF, FIGURE8_P_EXT, figure8

    kw = {}
    if quick:
        kw = dict(k_half=FIGURE8_K_HALF[::4], c_H=FIGURE8_C_H[::4], P_ext=FIGURE8_P_EXT[::4])
    folder = out / "fig8"
    stamp = folder / "config.json"
    config = json.dumps({"spheroid_version": __version__,
                         **{k: list(v) for k, v in kw.items()}}, sort_keys=True)
    cached = stamp.is_file() and stamp.read_text() == config
    if cached:
        files = json.loads((folder / "files.json").read_text())
        cached = all((out / f).is_file() for f in files)
    if not cached:
        files = [str(Path(f).relative_to(out)) for f in figure8(folder, **kw)]
        (folder / "files.json").write_text(json.dumps(files))
        stamp.write_text(config)
    else:
        entry["notes"].append("reused the cached Figure 8 files")
    entry["files"].extend(files)
    return None, None


#: the paper's Table 3: experiment -> model -> (AICc, ERR)
PAPER_TABLE3 = {"gel": {"incompressible": (8.9098, 0.8318), "compressible": (11.1107, 0.7738)},
                "pressure": {"incompressible": (4.1657, 0.4977),
                             "compressible": (5.1822, 0.4276)}}
#: fitted parameters m per experiment and model (Table 1: eta, k, gamma_c, D, beta,
#: c_H(0.7 %), c_H(1 %); Table 2: eta, k, gamma_c, D, beta, three P_ext; + K if compressible)
TABLE3_M = {"gel": 7, "pressure": 8}
TABLE3_GROUPS = {"gel": ("A", ("free", "gel-0.7%", "gel-1%")),
                 "pressure": ("C", ("free", "500Pa", "2000Pa", "5000Pa"))}


def _table3(fig2: xr.Dataset, curves: dict, out: Path, entry) -> xr.Dataset:
    """Table 3 at the paper's parameters: ERR = Σ|R(t_i) − R_i|/R_i over the fitting
    group, and AICc (Burnham & Anderson, from the absolute residuals) — not a refit."""
    import numpy as np

    from ..calibration import aicc, relative_error, sum_of_squares

    rows = []
    for exp, (panel, conds) in TABLE3_GROUPS.items():
        for model in sorted({str(c).rsplit("/", 1)[1] for c in fig2["case"].values}):
            Rm, Rd = [], []
            for cond in conds:
                curve = curves[f"{panel}:{cond}"]
                sub = fig2.sel(case=f"{panel}:{cond}/{model}")
                t_sim = np.asarray(curve.t) - float(sub["t0"])
                Rm.append(np.interp(t_sim, fig2["time"].values, sub["R"].values,
                                    right=np.nan))
                Rd.append(np.asarray(curve.R))
            Rm, Rd = np.concatenate(Rm), np.concatenate(Rd)
            n, m = Rd.size, TABLE3_M[exp] + (model == "compressible")
            err = relative_error(Rm, Rd)
            rows.append({"experiment": exp, "model": model, "n": n, "m": m, "ERR": err,
                         "AICc": aicc(sum_of_squares(Rm, Rd), n, m),
                         "paper_ERR": PAPER_TABLE3[exp][model][1],
                         "paper_AICc": PAPER_TABLE3[exp][model][0]})
    keys = list(rows[0])
    csv = ",".join(keys) + "\n" + "\n".join(
        ",".join(f"{r[k]:.4f}" if isinstance(r[k], float) else str(r[k]) for k in keys)
        for r in rows) + "\n"
    (out / "table3.csv").write_text(csv)
    md = ["| experiment | model | n | m | ERR (ours) | ERR (paper) | AICc (ours) | "
          "AICc (paper) |", "|---|---|---|---|---|---|---|---|"]
    md += [f"| {r['experiment']} | {r['model']} | {r['n']} | {r['m']} | {r['ERR']:.4f} | "
           f"{r['paper_ERR']:.4f} | {r['AICc']:.2f} | {r['paper_AICc']:.4f} |" for r in rows]
    (out / "table3.md").write_text(
        "Table 3 at the paper's parameters (Tables 1, 2; not refitted). ERR = sum |R(t_i) - "
        "R_i| / R_i over the fitting group; AICc = n ln(RSS/n) + 2m + 2m(m+1)/(n-m-1) from "
        "the absolute residuals.\n\n" + "\n".join(md) + "\n")
    entry["files"].extend(["table3.csv", "table3.md"])
    return xr.Dataset({k: ("row", [r[k] for r in rows]) for k in keys})


#: S1/S2: figure -> paper fit configurations (spheroid.calibration) per model
FIT_CONFIGS = {"figS1": "gel", "figS2": "pressure"}
#: search budget of the fits behind S1/S2 (stage "fit" only; multistart from the paper's
#: values): full run and quick run
#: (a short local search around the paper's values that fits a 2-core machine; not the
#: paper's grid search, so the ensembles are narrower than the paper's)
FIT_BUDGET = {False: {"starts": 1, "max_nfev": 6, "polish": False, "polish_maxfev": 0},
              True: {"starts": 1, "max_nfev": 1, "polish": False, "polish_maxfev": 0}}


def _fit_ensemble(name: str, out: Path, quick: bool, workers, log) -> dict[str, Any]:
    """Run the bundled paper fit ``name`` (first stage, :data:`FIT_BUDGET`) into
    ``out/fits/name`` (re-runs reuse its evaluations) and return the sets within 10 % of the
    best ERR."""
    import csv
    import tomllib

    from ..calibration.config import load_fit_config, paper_fit_path
    from ..calibration.fit import run_fit

    raw = tomllib.loads(paper_fit_path(name).read_text())
    raw["stage"] = raw["stage"][:1]
    search = raw["stage"][0]["search"]
    search["method"] = "multistart"
    ms = dict(search.get("multistart", {}))
    ms.update(FIT_BUDGET[bool(quick)])
    search["multistart"] = ms
    folder = out / "fits" / name
    log(f"fit {name}: multistart {FIT_BUDGET[bool(quick)]} into {folder}")
    summary = run_fit(load_fit_config(raw), folder, workers=workers, progress=False,
                      figures=False, check_default_solver=False)
    with (folder / f"evaluations_{raw['stage'][0]['name']}.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    names = [k for k in rows[0] if k not in ("ERR", "RSS_um2", "objective", "status",
                                             "wall_s", "message")]
    ok = [r for r in rows if r["status"] == "success" and float(r["ERR"]) < float("inf")]
    best = min(float(r["ERR"]) for r in ok)
    near = [r for r in ok if float(r["ERR"]) <= 1.1 * best]
    return {"names": names, "X": [[float(r[n]) for n in names] for r in near],
            "best_ERR": best, "n_evaluations": len(rows), "summary": summary}


def _fitting_figure(fig: str, out: Path, entry, quick: bool, workers, ctx, log):
    from ..calibration.config import paper_fit_names
    from ..plotting import paper as pp

    exp = FIT_CONFIGS[fig]
    ens = {}
    for model in ctx.models:
        name = f"{exp}-{model}"
        if name not in paper_fit_names():
            raise Missing(f"no bundled paper fit {name!r}")
        ens[model] = _fit_ensemble(name, out, quick, workers, log)
        entry["notes"].append(f"{name}: {ens[model]['n_evaluations']} evaluations, best ERR "
                              f"{ens[model]['best_ERR']:.4f}, {len(ens[model]['X'])} sets "
                              "within 10 %")
    what = "Helmlinger gels" if exp == "gel" else "Montel pressure"
    figure = pp.fig_violins(ens, title=f"Fig. {fig[3:]}: parameter sets within 10 % of the "
                            f"best ERR ({what})")
    data = xr.Dataset()
    for model, e in ens.items():
        data[f"sets_{model}"] = ((f"set_{model}", f"parameter_{model}"),
                                 xr.DataArray(e["X"]).values if e["X"] else
                                 [[float("nan")] * len(e["names"])])
        data = data.assign_coords({f"parameter_{model}": e["names"]})
        data.attrs[f"best_ERR_{model}"] = e["best_ERR"]
    return figure, data


_register_paper_figures()
#: figure -> description (derived from :data:`FIGURE_SPECS`)
FIGURES: dict[str, str] = {n: spec.description for n, spec in FIGURE_SPECS.items()}
