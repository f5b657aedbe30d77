"""The ``[inference]`` table of a fit configuration (``spheroid infer``).

Every key is declared in :data:`INFERENCE_KEYS` (key -> (type, unit, default, meaning))
and :data:`BUDGET_KEYS`, so the configuration reference can be generated from them::

    [inference]
    sampler = "emcee"          # affine-invariant ensemble; "nested": dynesty (evidence)
    noise = "gaussian"         # "laplace" | "student_t" | "error_bars"
    walkers = 32               # default: max(32, 4 x number of sampled parameters)
    seed = 0
    moves = "de"               # differential evolution (default) | "stretch"
    budget = { evaluations = 400000, wall_s = 3600 }
    [inference.priors]
    k = { dist = "normal", mu = 2.5, sigma = 0.5 }
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import ConfigError
from ..core.schema import only
from .likelihood import BOUNDED_NOISE_MODELS, NOISE_MODELS

__all__ = ["INFERENCE_KEYS", "BUDGET_KEYS", "SAMPLERS", "MOVES", "INITS", "InferenceSettings",
           "inference_settings"]

SAMPLERS = ("emcee", "nested")
MOVES = {"de": "differential-evolution moves: 80 % DEMove, 20 % DESnookerMove (ter Braak "
               "& Vrugt 2008); the default, measured to mix faster along the curved "
               "ridge of the paper's gel posterior (benchmarks/inference.py)",
         "stretch": "emcee's affine-invariant stretch move (Goodman & Weare 2010)"}
INITS = {"fit": "run the stage's configured search first and start the walkers in a small "
                "ball around its best point",
         "prior": "start the walkers at draws from the prior"}

#: key of ``[inference]`` -> (type, unit, default, meaning)
INFERENCE_KEYS: dict[str, tuple[str, str, Any, str]] = {
    "sampler": ("str", "", "emcee", "posterior sampler: emcee (ensemble MCMC) or nested "
                "(dynesty nested sampling: also the evidence log Z; "
                "spheroid.calibration.nested)"),
    "noise": ("str", "", "gaussian", "noise model: " + "; ".join(
        f"{k} = {v}" for k, v in NOISE_MODELS.items())),
    "noise_by_observable": ("table", "", {}, "per observable, a bounded noise model for a "
                            "fraction instead of noise, e.g. { inhibited_fraction = "
                            "\"beta\" }: " + "; ".join(f"{k} = {v}" for k, v in
                                                       BOUNDED_NOISE_MODELS.items())),
    "fraction_floor": ("float", "", 0.01, "bounded noise: measured fractions within this "
                                          "of 0 or 1 are censored (no region seen)"),
    "nu": ("float or \"sampled\"", "", 4.0,
           "student_t degrees of freedom; \"sampled\": log-uniform prior on [1, 100]"),
    "inflation": ("float or \"sampled\"", "", 1.0,
                  "error_bars: common factor of the error bars; \"sampled\": log-uniform "
                  "prior on [0.1, 10]"),
    "walkers": ("int", "", None, "ensemble size (default max(32, 4 x sampled parameters); "
                                 "at least 2 x sampled parameters + 2)"),
    "seed": ("int", "", 0, "seed of the initial ball and of the sampler"),
    "moves": ("str", "", "de", "emcee proposal: " + "; ".join(
        f"{k} = {v}" for k, v in MOVES.items())),
    "init": ("str", "", "fit", "walker start: " + "; ".join(f"{k} = {v}"
                                                           for k, v in INITS.items())),
    "check_every": ("int", "steps", 100, "steps between convergence checks (and the unit "
                                         "of the budget checks)"),
    "tau_factor": ("float", "", 50.0, "converged when the chain is at least this many "
                                      "integrated autocorrelation times long ..."),
    "tau_rtol": ("float", "", 0.02, "... and tau changed by less than this (relative) "
                                    "since the previous check, for every parameter"),
    "runs": ("int", "", 1, "emcee: independent runs (run 1 from init, the others from "
                           "prior draws, seeds seed + 1000 i); converged needs every run "
                           "converged and split-R-hat across the runs < rhat_max for "
                           "every parameter and principal coordinate"),
    "rhat_max": ("float", "", 1.01, "emcee with runs > 1: largest split-R-hat across "
                                    "the runs"),
    "nlive": ("int", "", 250, "nested: live points"),
    "dlogz": ("float", "", 0.1, "nested: stop when the remaining prior volume changes "
                                "log Z by less than this"),
    "nested_sample": ("str", "", "rwalk", "nested: dynesty's proposal (rwalk, rslice, "
                                          "slice, unif)"),
    "budget": ("table", "", {}, "stop (converged = false) when a budget runs out; keys "
                                "of BUDGET_KEYS"),
    "max_draws": ("int", "", 200, "posterior draws kept per walker (thinning is raised "
                                  "above tau/2 if needed); nested: 5 x max_draws "
                                  "equal-weight draws in all"),
    "solver": ("table", "", {}, "SolverOptions of the sampler's simulations replacing "
                                "entries of the fit's [solver] (e.g. N = 25, dt_max = "
                                "0.1: check them against the default with "
                                "benchmarks/inference.py)"),
    "priors": ("table", "", {}, "per-parameter priors replacing the default (uniform on "
                                "the stated scale); see spheroid.calibration.priors"),
}

#: key of ``[inference] budget`` -> (type, unit, default, meaning)
BUDGET_KEYS: dict[str, tuple[str, str, Any, str]] = {
    "evaluations": ("int", "", 400_000, "log-posterior evaluations of the sampler"),
    "wall_s": ("float", "s", None, "wall time of the sampler, summed over resumed runs"),
}


@dataclass(frozen=True)
class InferenceSettings:
    """The validated ``[inference]`` table (defaults in :data:`INFERENCE_KEYS`)."""

    sampler: str = "emcee"
    noise: str = "gaussian"
    nu: float | str = 4.0
    inflation: float | str = 1.0
    noise_by_observable: dict[str, str] = field(default_factory=dict)
    fraction_floor: float = 0.01
    walkers: int | None = None
    seed: int = 0
    moves: str = "de"
    init: str = "fit"
    check_every: int = 100
    tau_factor: float = 50.0
    tau_rtol: float = 0.02
    max_evaluations: int = 400_000
    max_wall_s: float = math.inf
    max_draws: int = 200
    runs: int = 1
    rhat_max: float = 1.01
    nlive: int = 250
    dlogz: float = 0.1
    nested_sample: str = "rwalk"
    priors: dict[str, Any] = field(default_factory=dict)
    solver: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"sampler": self.sampler, "noise": self.noise, "nu": self.nu,
                "inflation": self.inflation,
                "noise_by_observable": dict(self.noise_by_observable),
                "fraction_floor": self.fraction_floor,
                "walkers": self.walkers, "seed": self.seed,
                "moves": self.moves, "init": self.init, "check_every": self.check_every,
                "tau_factor": self.tau_factor, "tau_rtol": self.tau_rtol,
                "budget": {"evaluations": self.max_evaluations,
                           "wall_s": None if math.isinf(self.max_wall_s) else
                           self.max_wall_s},
                "max_draws": self.max_draws, "runs": self.runs,
                "rhat_max": self.rhat_max, "nlive": self.nlive, "dlogz": self.dlogz,
                "nested_sample": self.nested_sample, "priors": self.priors,
                "solver": self.solver}


def _choice(v, allowed, key):
    if v not in allowed:
        raise ConfigError(f"[inference] {key} must be one of {', '.join(allowed)}, got {v!r}")
    return v


def _posint(v, key, minimum=1):
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise ConfigError(f"[inference] {key} must be an integer >= {minimum}, got {v!r}")
    return v


def _posnum(v, key):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ConfigError(f"[inference] {key} must be a positive number, got {v!r}")
    return float(v)


def inference_settings(table: dict[str, Any] | None, **override) -> InferenceSettings:
    """Validate an ``[inference]`` table; keyword arguments replace its entries."""
    table = dict(table or {})
    table.update({k: v for k, v in override.items() if v is not None})
    if not isinstance(table, dict):
        raise ConfigError("[inference] must be a table")
    only(table, INFERENCE_KEYS, "[inference]")
    kw: dict[str, Any] = {}
    if "sampler" in table:
        kw["sampler"] = _choice(table["sampler"], SAMPLERS, "sampler")
    if "noise" in table:
        kw["noise"] = _choice(table["noise"], NOISE_MODELS, "noise")
    if "noise_by_observable" in table:
        nb = table["noise_by_observable"]
        if not isinstance(nb, dict):
            raise ConfigError("[inference] noise_by_observable must be a table observable = "
                              f"model, e.g. {{ inhibited_fraction = \"beta\" }}, got {nb!r}")
        kw["noise_by_observable"] = {str(k): _choice(v, BOUNDED_NOISE_MODELS,
                                                     f"noise_by_observable.{k}")
                                     for k, v in nb.items()}
    if "fraction_floor" in table:
        kw["fraction_floor"] = _posnum(table["fraction_floor"], "fraction_floor")
    for key in ("nu", "inflation"):
        if key in table:
            v = table[key]
            kw[key] = v if v == "sampled" else _posnum(v, key)
    if "walkers" in table:
        kw["walkers"] = _posint(table["walkers"], "walkers", 4)
    if "seed" in table:
        kw["seed"] = _posint(table["seed"], "seed", 0)
    if "moves" in table:
        kw["moves"] = _choice(table["moves"], MOVES, "moves")
    if "init" in table:
        kw["init"] = _choice(table["init"], INITS, "init")
    if "check_every" in table:
        kw["check_every"] = _posint(table["check_every"], "check_every", 2)
    if "tau_factor" in table:
        kw["tau_factor"] = _posnum(table["tau_factor"], "tau_factor")
    if "tau_rtol" in table:
        kw["tau_rtol"] = _posnum(table["tau_rtol"], "tau_rtol")
    if "max_draws" in table:
        kw["max_draws"] = _posint(table["max_draws"], "max_draws", 1)
    if "runs" in table:
        kw["runs"] = _posint(table["runs"], "runs", 1)
    if "rhat_max" in table:
        kw["rhat_max"] = _posnum(table["rhat_max"], "rhat_max")
        if kw["rhat_max"] <= 1.0:
            raise ConfigError(f"[inference] rhat_max must be > 1, got {kw['rhat_max']!r}")
    if "nlive" in table:
        kw["nlive"] = _posint(table["nlive"], "nlive", 10)
    if "dlogz" in table:
        kw["dlogz"] = _posnum(table["dlogz"], "dlogz")
    if "nested_sample" in table:
        kw["nested_sample"] = _choice(table["nested_sample"],
                                      ("rwalk", "rslice", "slice", "unif"), "nested_sample")
    budget = table.get("budget", {})
    if not isinstance(budget, dict):
        raise ConfigError("[inference] budget must be a table, e.g. budget = { evaluations "
                          "= 400000, wall_s = 3600 }")
    only(budget, BUDGET_KEYS, "[inference] budget")
    if "evaluations" in budget:
        kw["max_evaluations"] = _posint(budget["evaluations"], "budget.evaluations")
    if "wall_s" in budget:
        kw["max_wall_s"] = _posnum(budget["wall_s"], "budget.wall_s")
    priors = table.get("priors", {})
    if not isinstance(priors, dict):
        raise ConfigError("[inference.priors] must be a table of parameter = { dist = ... }")
    kw["priors"] = priors
    solver = table.get("solver", {})
    if not isinstance(solver, dict):
        raise ConfigError("[inference.solver] must be a table of SolverOptions, e.g. "
                          "solver = { N = 25, dt_max = 0.1 }")
    kw["solver"] = solver
    return InferenceSettings(**kw)
