"""One stage of a fit configuration: its fit problem, the search seeds it is given, and
the search it asks for.

Above the evaluator and the searches (:mod:`spheroid.calibration.search`), below the fit
driver (:mod:`spheroid.calibration.fit`), the profile likelihoods
(:mod:`spheroid.calibration.profile`) and the initial fit of ``spheroid infer``, which all
build their problems and run their searches here.
"""

from __future__ import annotations

from typing import Any

from ..core.errors import ConfigError
from .config import FitConfig, StageConfig
from .problem import TUMOUR_PARAMETERS, FitProblem
from .search import Evaluator, de_search, grid_search, multistart_search

__all__ = ["stage_problem", "init_points", "run_search"]


def stage_problem(config: FitConfig, stage: StageConfig,
                  carried: dict[str, float]) -> FitProblem:
    """The :class:`FitProblem` of ``stage``: config-fixed < earlier stages < stage-fixed."""
    fixed = dict(config.fixed)
    fixed.update(carried)
    for k, v in stage.fixed.items():
        if k == "D":
            k, v = "L", v ** 0.5
        fixed[k] = v
    free_names = {p.name for p in stage.free}
    for name in free_names:
        fixed.pop(name, None)
        if name in ("D", "L"):
            fixed.pop("L" if name == "D" else "D", None)
    if config.model == "incompressible":
        fixed.pop("K", None)
    needed = {n for t in stage.targets for n in t.parameter_names}
    needed |= {p.name for t in stage.targets for p in t.observable_object.parameters}
    keep = set(TUMOUR_PARAMETERS) | needed | set(config.law.parameter_names)
    fixed = {k: v for k, v in fixed.items() if k in keep}
    return FitProblem(config.model, stage.targets, stage.free, fixed,
                      objective=config.objective, options=config.options, name=stage.name,
                      growth=config.growth)


def init_points(problem: FitProblem, init) -> list[list[float]]:
    """Seed points given as tables {name: value}; missing names take the middle of the
    bounds (in the search coordinate)."""
    pts = []
    for row in init:
        if not isinstance(row, dict):
            raise ConfigError("search 'init' must be a list of tables {parameter = value}")
        x = []
        for p in problem.free:
            if p.name in row:
                x.append(min(max(float(row[p.name]), p.low), p.high))
            else:
                lo, hi = p.unit_bounds
                x.append(p.from_unit(0.5 * (lo + hi)))
        pts.append(x)
    return pts


def run_search(ev: Evaluator, search: dict[str, Any]):
    """Run the search a stage's ``[stage.search]`` table asks for on ``ev``."""
    opts = {k: v for k, v in search.items() if k != "method"}
    if opts.get("init") is not None:
        opts["init"] = init_points(ev.problem, opts["init"])
    if search["method"] == "grid":
        return grid_search(ev, **opts)
    if search["method"] == "multistart":
        return multistart_search(ev, **opts)
    return de_search(ev, **opts)
