"""The fit problem of one stage of a fit configuration, and the search seeds it is given.

The layer below the searches (:mod:`spheroid.fitting.run`) and the profile likelihoods
(:mod:`spheroid.inference.profile`), which both build their problems here.
"""

from __future__ import annotations

from ..errors import ConfigError
from .config import FitConfig, StageConfig
from .problem import TUMOUR_PARAMETERS, FitProblem

__all__ = ["stage_problem", "init_points", "check_model"]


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


def check_model(model: str) -> None:
    """Refuse a model this installation cannot run."""
    if model == "compressible":
        try:
            from ..solvers import compressible  # noqa: F401
        except ImportError:
            raise ConfigError("model = 'compressible' is not available in this "
                              "installation (spheroid.solvers.compressible is missing)") \
                from None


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
