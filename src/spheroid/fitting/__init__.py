"""Calibration against spheroid-radius data (paper Sec 5.1.1, Fig 2, Supplement A-B)."""

from __future__ import annotations

from .objective import (
                        aicc,
                        aicc_paper_printed,
                        relative_error,
                        relative_sum_of_squares,
                        sum_of_squares,
)
from .problem import FitProblem, FreeParameter, LoadSpec, Target, evaluate_point
from .search import EvaluationCache, Evaluator, de_search, grid_search, map_points

__all__ = ["relative_error", "sum_of_squares", "relative_sum_of_squares", "aicc",
           "aicc_paper_printed", "FitProblem", "FreeParameter", "LoadSpec", "Target",
           "evaluate_point", "Evaluator", "EvaluationCache", "map_points", "grid_search",
           "de_search"]
