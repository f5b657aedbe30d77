"""Figure of profile likelihoods: one panel per parameter, the profile of −2 log L above
its minimum, the χ² threshold and the confidence interval."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_profiles_likelihood"]

_LABEL = {"identifiable": "identifiable",
          "practically_non_identifiable": "practically non-id.",
          "structurally_non_identifiable": "structurally non-id."}
_COLOUR = {"identifiable": "C0", "practically_non_identifiable": "C1",
           "structurally_non_identifiable": "C3"}


def plot_profiles_likelihood(result, *, title: str | None = None, ncols: int = 4,
                             truth: dict[str, float] | None = None) -> Figure:
    """Profiles of a :class:`~spheroid.calibration.profile.ProfileResult` (or its
    ``to_dict()``).

    Each panel: Δ(−2 log L) = PL − min PL against the parameter (log axis for log-scale
    parameters), the threshold Δ_α (dashed), the interval (shaded; an open end is drawn
    to the bound and marked "open"), the best value (dot) and the classification;
    ``truth`` (e.g. of synthetic data) adds a vertical line per parameter.
    """
    d = result if isinstance(result, dict) else result.to_dict()
    pars = d["parameters"]
    s_min = d["best_statistic"]
    k = len(pars)
    ncols = max(1, min(ncols, k))
    nrows = -(-k // ncols)
    fig = Figure(figsize=(2.6 * ncols, 2.3 * nrows + 0.5))
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False).ravel())
    delta = d["delta"]
    for ax, (name, p) in zip(axes, pars.items(), strict=False):
        g = np.array(p["grid"], dtype=float)
        v = np.array([np.nan if x is None else x for x in p["profile"]], dtype=float)
        ok = np.isfinite(v)
        dv = v - s_min
        c = _COLOUR.get(p["classification"], "k")
        ax.plot(g[ok], dv[ok], "-o", ms=3, color=c, lw=1.2)
        ax.axhline(delta, color="k", ls="--", lw=0.8)
        lo, hi = p["interval"]
        ax.axvspan(lo, hi, color=c, alpha=0.12, lw=0)
        ax.plot([p["best"]], [0.0], "o", color="k", ms=4)
        if truth and name in truth:
            ax.axvline(truth[name], color="0.3", lw=1.0, ls=":")
        top = max(2.0 * delta, float(np.nanmax(np.where(ok, dv, np.nan))) if ok.any()
                  else 2.0 * delta)
        ax.set_ylim(-0.05 * min(top, 3 * delta), min(top, 3 * delta) * 1.05)
        for end, is_open, left in ((lo, p["lo_open"], True), (hi, p["hi_open"], False)):
            if is_open:  # the interval reaches the bound: say so at that end
                ax.text(end, 0.5 * delta, "◂ open" if left else "open ▸", color=c,
                        fontsize=7, ha="left" if left else "right", va="center")
        if p["scale"] == "log":
            ax.set_xscale("log")
        ax.set_xlim(p["bounds"][0], p["bounds"][1])
        ax.set_xlabel(name, fontsize=8)
        ax.set_title(_LABEL.get(p["classification"], p["classification"]), fontsize=8,
                     color=c)
        ax.tick_params(labelsize=7)
    for ax in axes[k:]:
        ax.set_visible(False)
    axes[0].set_ylabel("Δ(−2 log L)", fontsize=8)
    fig.suptitle(title or (f"profile likelihoods ({100 * d['level']:g} % threshold "
                           f"Δ = {delta:.3g}, {d['noise']} noise)"), fontsize=9)
    fig.tight_layout()
    return fig
