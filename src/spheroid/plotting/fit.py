"""Figures of a calibration: data against best fits with the search-spread bands (the
envelope over the evaluated sets within the near-optimal margin of the best, paper
Fig 2A/B/C style) and violin plots of those sets (Supplement Figs S1, S2). The bands and
violins show where the search went, not confidence intervals (for those see
:mod:`spheroid.plotting.profile`). Every function returns a
:class:`matplotlib.figure.Figure`."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_fit", "plot_fit_stages", "plot_violins", "plot_data", "observable_label"]


def plot_fit(problem, best: dict, near: list[dict] | None = None, *,
             title: str | None = None) -> Figure:
    """Data (symbols with error bars) against the best fit (curves) of each target.

    Parameters
    ----------
    problem : spheroid.calibration.FitProblem
        The fitted problem (its targets give the data and the dense times).
    best : dict
        Record of the best point (from :func:`spheroid.calibration.evaluate_point`).
    near : list of dict, optional
        Near-optimal records; their envelope of R(t) is drawn as a band (the search
        spread, not a confidence band).
    """
    title = title or (f"{problem.name}: {problem.model}, ERR = {best['ERR']:.4g}"
                      + (f"\nband: search spread of {len(near)} evaluated sets (not a "
                         "confidence band)" if near else ""))
    return plot_fit_stages([(problem, best, near)], title=title)


def observable_label(observable: str) -> str:
    """Axis label of an observable: its name and unit."""
    from ..model.observables import get_observable

    if observable == "radius":
        return "radius R [µm]"
    o = get_observable(observable)
    return f"{observable} [{o.unit}]" if o.unit not in ("", "1") else observable


def plot_data(ax, t, cu, c, label):
    """Data of a curve: error bars, or one dot per replicate (small, translucent)."""
    if cu.has_error_bars:
        yerr = np.vstack([cu.R - cu.R_lower, cu.R_upper - cu.R])
        ax.errorbar(cu.t, cu.R, yerr=yerr, fmt="o", ms=4, color=c, capsize=2, label=label)
    elif cu.n > len(np.unique(cu.t)):
        ax.plot(cu.t, cu.R, ".", ms=2, color=c, alpha=0.35, label=label)
    else:
        ax.plot(cu.t, cu.R, "o", ms=4, color=c, label=label)


def plot_fit_stages(stages, *, title: str = "") -> Figure:
    """Like :func:`plot_fit` for several (problem, best, near) triples, e.g. the fitting
    group and the test gels of paper Fig 2A. Curves of several observables (radius,
    inhibited fraction, ...) get one panel per observable."""
    obs = list(dict.fromkeys(t.observable for problem, _, _ in stages
                             for t in problem.targets))
    fig = Figure(figsize=(6.4 if len(obs) == 1 else 4.2 * len(obs), 4.4))
    axes = fig.subplots(1, len(obs), squeeze=False)[0]
    colour: dict[str, str] = {}
    for problem, best, near in stages:
        for j, t in enumerate(problem.targets):
            key = f"{problem.name}/{t.curve.condition}" if len(obs) > 1 else \
                f"{problem.name}/{t.curve.condition}/{j}"
            c = colour.setdefault(key, f"C{len(colour) % 10}")
            ax = axes[obs.index(t.observable)]
            cu = t.curve
            plot_data(ax, t, cu, c, f"{cu.condition} (data)")
            td = t.dense_times() + t.t_origin
            if best.get("R_dense"):
                ax.plot(td, best["R_dense"][j], "-", color=c, lw=1.6)
            dense = [r["R_dense"][j] for r in (near or []) if r.get("R_dense")]
            if len(dense) >= 2:
                arr = np.array(dense)
                ax.fill_between(td, arr.min(axis=0), arr.max(axis=0), color=c,
                                alpha=0.2, lw=0)
    for ax, o in zip(axes, obs, strict=True):
        ax.set_xlabel("time [day]")
        ax.set_ylabel(observable_label(o))
        ax.legend(fontsize=7, ncol=2 if len(obs) == 1 else 1)
    if len(obs) == 1:
        axes[0].set_title(title, fontsize=10)
    else:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_violins(names: list[str], records: list[dict], *,
                 title: str = "search spread: evaluated sets near the best") -> Figure:
    """One violin (with median and quartiles) per free parameter over ``records``."""
    k = len(names)
    fig = Figure(figsize=(max(3.0, 1.6 * k), 3.4))
    axes = fig.subplots(1, k, squeeze=False)[0]
    X = np.array([r["x"] for r in records], dtype=float)
    for j, (ax, nm) in enumerate(zip(axes, names, strict=True)):
        v = X[:, j]
        if np.ptp(v) > 0:
            ax.violinplot(v, showextrema=True, showmedians=True)
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        ax.plot([1, 1], [q1, q3], color="k", lw=4, alpha=0.5)
        ax.plot([1], [med], "wo", ms=4, mec="k")
        ax.set_xticks([1], [nm])
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{title} (n = {len(records)})", fontsize=10)
    fig.tight_layout()
    return fig
