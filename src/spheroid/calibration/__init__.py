"""Calibration against data, layered from the bottom up: the objective and the fitting
problem (:mod:`.objective`, :mod:`.problem`), the fit configurations (:mod:`.config`,
:mod:`.stages`), the evaluator and the searches (:mod:`.search`), profile likelihoods
(:mod:`.profile`), the fit driver (:mod:`.fit`, :mod:`.compare_laws`), Bayesian inference
(:mod:`.likelihood`, :mod:`.priors`, :mod:`.infer_settings`, :mod:`.sampler`,
:mod:`.nested`, :mod:`.infer`, :mod:`.infer_outputs`, :mod:`.compare`), and the design
studies on top (:mod:`.design`, :mod:`.design_observables`, :mod:`.eig`,
:mod:`.sensitivity`). emcee, arviz and corner are the optional extra ``spheroid[infer]``.
"""

from __future__ import annotations

from .compare import compare_runs
from .infer import SUMMARY_KEYS, build_posterior, run_inference
from .infer_settings import BUDGET_KEYS, INFERENCE_KEYS, InferenceSettings, inference_settings
from .likelihood import NOISE_MODELS, NOISE_PARAMETER_PRIORS, NoiseModel, relative_residuals
from .objective import (
                        aicc,
                        aicc_paper_printed,
                        relative_error,
                        relative_sum_of_squares,
                        sum_of_squares,
)
from .priors import PRIOR_DISTRIBUTIONS, Prior, model_prior, noise_prior
from .problem import FitProblem, FreeParameter, LoadSpec, Target, evaluate_point
from .profile import ProfileResult, profile_likelihood
from .search import EvaluationCache, Evaluator, de_search, grid_search, map_points

__all__ = ["relative_error", "sum_of_squares", "relative_sum_of_squares", "aicc",
           "aicc_paper_printed", "FitProblem", "FreeParameter", "LoadSpec", "Target",
           "evaluate_point", "Evaluator", "EvaluationCache", "map_points", "grid_search",
           "de_search", "NOISE_MODELS", "NOISE_PARAMETER_PRIORS", "NoiseModel",
           "relative_residuals", "PRIOR_DISTRIBUTIONS", "Prior", "model_prior", "noise_prior",
           "run_inference", "build_posterior", "SUMMARY_KEYS", "INFERENCE_KEYS", "BUDGET_KEYS",
           "InferenceSettings", "inference_settings", "profile_likelihood", "ProfileResult",
           "compare_runs"]
