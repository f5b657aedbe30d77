"""Honest uncertainty: Bayesian calibration (``spheroid infer``), profile likelihoods and
model comparison on the fitting problems of :mod:`spheroid.fitting`.

Built on the fit configurations of :mod:`spheroid.fitting` and its evaluator (every
likelihood evaluation is :func:`spheroid.fitting.problem.evaluate_point` on the sweep
engine):

- :mod:`.likelihood` — noise models on the relative residual (Gaussian, Laplace,
  Student t, per-point error bars);
- :mod:`.priors` — priors from the ``[stage.parameters]`` bounds and their overrides;
- :mod:`.settings` — the ``[inference]`` table;
- :mod:`.sampler` — emcee with automatic convergence and a resumable checkpoint;
- :mod:`.run` — :func:`run_inference`: posterior.nc, summary.json, figures;
- :mod:`.outputs` — the InferenceData and the figures;
- :mod:`.profile` — profile likelihoods and identifiability (:func:`profile_likelihood`);
- :mod:`.compare` — the model-comparison table of several runs (:func:`compare_runs`).

emcee, arviz and corner are the optional extra ``spheroid[infer]``.
"""

from __future__ import annotations

from .compare import compare_runs
from .likelihood import NOISE_MODELS, NOISE_PARAMETER_PRIORS, NoiseModel, relative_residuals
from .priors import PRIOR_DISTRIBUTIONS, Prior, model_prior, noise_prior
from .profile import ProfileResult, profile_likelihood
from .run import SUMMARY_KEYS, build_posterior, run_inference
from .settings import BUDGET_KEYS, INFERENCE_KEYS, InferenceSettings, inference_settings

__all__ = ["NOISE_MODELS", "NOISE_PARAMETER_PRIORS", "NoiseModel", "relative_residuals",
           "PRIOR_DISTRIBUTIONS", "Prior", "model_prior", "noise_prior", "run_inference",
           "build_posterior", "SUMMARY_KEYS", "INFERENCE_KEYS", "BUDGET_KEYS",
           "InferenceSettings", "inference_settings", "profile_likelihood", "ProfileResult",
           "compare_runs"]
