"""Honest uncertainty: likelihoods, posterior sampling, profile likelihoods and model
comparison on the fitting problems of :mod:`spheroid.fitting`."""

from __future__ import annotations

# --- profile likelihoods and model comparison (infer-profile) -------------------------
from .compare import compare_runs
from .profile import ProfileResult, profile_likelihood

__all__ = ["profile_likelihood", "ProfileResult", "compare_runs"]
# --- end infer-profile ----------------------------------------------------------------
