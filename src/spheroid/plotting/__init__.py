"""Figures. Every function returns a :class:`matplotlib.figure.Figure`; nothing here
computes physics."""

from __future__ import annotations

from .fit import plot_fit, plot_fit_stages, plot_violins
from .profile import plot_profiles_likelihood
from .solution import plot_profiles, plot_radius, plot_solution

__all__ = ["plot_radius", "plot_profiles", "plot_solution", "plot_fit", "plot_fit_stages",
           "plot_violins", "plot_profiles_likelihood"]
