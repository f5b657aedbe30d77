"""Outputs of ``spheroid infer``: posterior.nc (ArviZ InferenceData), summary statistics,
the corner plot and the posterior-predictive figure.

``posterior.nc`` groups (netCDF4 groups, so plain ``xarray.open_dataset(path,
group="posterior")`` reads each):

* ``posterior`` — one variable per sampled parameter (its value θ, not log₁₀θ), dims
  (chain, draw); each emcee walker is a chain;
* ``sample_stats`` — ``lp`` (log-posterior);
* ``log_likelihood`` — ``R`` (chain, draw, obs): pointwise ℓᵢ [log(1/µm)], for PSIS-LOO;
* ``posterior_predictive`` — ``R`` (chain, draw, obs): replicated data with noise [µm];
  ``R_model`` (chain, draw, obs): the simulated radius at the data times [µm];
  ``R_model_dense`` (chain, draw, curve, dense): simulated curves on ``t_dense``;
* ``observed_data`` — ``R`` (obs) [µm], with ``R_lower``/``R_upper`` (NaN without bars).

``obs`` carries the coordinates ``curve`` (condition of each point) and ``t`` (day of the
experiment).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["QUANTILES", "inference_data", "parameter_summary", "corner_figure",
           "predictive_figure"]

#: summary key -> quantile
QUANTILES = {"q005": 0.005, "q025": 0.025, "q05": 0.05, "q95": 0.95, "q975": 0.975,
             "q995": 0.995}


def inference_data(names, values, lp, ll_point, R_model, R_rep, R_dense, t_dense,
                   problem, attrs: dict[str, Any]):
    """ArviZ InferenceData of the posterior draws (see the module docstring).

    ``values`` (chain, draw, ndim); ``lp`` (chain, draw); ``ll_point``, ``R_model``,
    ``R_rep`` (chain, draw, obs); ``R_dense`` (chain, draw, curve, dense); ``t_dense``
    (curve, dense) on the day axis of the experiment.
    """
    import arviz as az

    curves = [t.curve for t in problem.targets]
    cond = np.concatenate([[c.condition] * c.n for c in curves]).astype(str)
    obs_of = np.concatenate([[t.observable] * t.curve.n for t in problem.targets]).astype(str)
    t_obs = np.concatenate([c.t for c in curves])
    R_obs = np.concatenate([c.R for c in curves])
    lower = np.concatenate([c.R_lower if c.has_error_bars else np.full(c.n, np.nan)
                            for c in curves])
    upper = np.concatenate([c.R_upper if c.has_error_bars else np.full(c.n, np.nan)
                            for c in curves])
    nobs = R_obs.size
    coords = {"obs": np.arange(nobs),
              "curve": [t.curve.condition if t.observable == "radius"
                        else f"{t.curve.condition}:{t.observable}" for t in problem.targets],
              "dense": np.arange(t_dense.shape[1])}
    dims = {"R": ["obs"], "R_model": ["obs"], "R_model_dense": ["curve", "dense"],
            "R_lower": ["obs"], "R_upper": ["obs"]}
    idata = az.from_dict(
        posterior={n: values[..., j] for j, n in enumerate(names)},
        sample_stats={"lp": lp},
        log_likelihood={"R": ll_point},
        posterior_predictive={"R": R_rep, "R_model": R_model, "R_model_dense": R_dense},
        observed_data={"R": R_obs, "R_lower": lower, "R_upper": upper},
        coords=coords, dims=dims, attrs=attrs)
    for group in idata.groups():
        getattr(idata, group).attrs.update(attrs)
    for group in ("log_likelihood", "posterior_predictive", "observed_data"):
        ds = getattr(idata, group)
        ds = ds.assign_coords(condition=("obs", cond), t=("obs", t_obs),
                              observable=("obs", obs_of))
        if "dense" in ds.dims:
            ds = ds.assign_coords(t_dense=(("curve", "dense"), t_dense),
                                  curve_observable=("curve", [t.observable for t in
                                                              problem.targets]))
        setattr(idata, group, ds)
    idata.posterior_predictive["R"].attrs.update(
        units="um", long_name="replicated data (model + noise)")
    idata.posterior_predictive["R_model"].attrs.update(units="um",
                                                       long_name="simulated radius")
    idata.observed_data["R"].attrs.update(
        units="um", long_name="measured radius (for other observables, coordinate "
        "'observable', the measured value in its own unit)")
    idata.log_likelihood["R"].attrs.update(units="log(1/um)",
                                           long_name="pointwise log-likelihood")
    return idata


def parameter_summary(idata, names) -> dict[str, dict[str, Any]]:
    """Per parameter: mean, median, the quantiles of :data:`QUANTILES`, r_hat, ess_bulk,
    identifiability (None until a profile likelihood fills it)."""
    import arviz as az

    rhat = az.rhat(idata)
    ess = az.ess(idata, method="bulk")
    out = {}
    for n in names:
        x = np.asarray(idata.posterior[n]).ravel()
        d = {"mean": float(np.mean(x)), "median": float(np.median(x))}
        for key, q in QUANTILES.items():
            d[key] = float(np.quantile(x, q))
        r = float(rhat[n])
        d["r_hat"] = r if math.isfinite(r) else None
        d["ess_bulk"] = float(ess[n])
        d["identifiability"] = None
        out[n] = d
    return out


def corner_figure(u_flat: np.ndarray, labels, truths=None):
    """Corner plot of the posterior in the sampling coordinates (log₁₀ where sampled so)."""
    import corner

    fig = corner.corner(u_flat, labels=labels, quantiles=[0.05, 0.5, 0.95],
                        show_titles=True, title_fmt=".3g", truths=truths,
                        plot_datapoints=False, fill_contours=True, levels=(0.5, 0.9),
                        color="C0",
                        title_kwargs={"fontsize": 8}, label_kwargs={"fontsize": 8})
    return fig


def predictive_figure(problem, R_dense, t_dense, R_rep, title: str = ""):
    """Data against the posterior median curve and its 50 %/90 % bands, one panel per
    curve (a row per observable when the curves measure several); dashed ticks: 90 %
    posterior-predictive interval of the data (model + noise) at the data times (one
    per distinct time when a curve has replicates)."""
    import matplotlib.pyplot as plt

    from ..plotting.fit import observable_label, plot_data

    targets = list(problem.targets)
    obs = list(dict.fromkeys(t.observable for t in targets))
    rows = [[i for i, t in enumerate(targets) if t.observable == o] for o in obs]
    ncol = max(len(r) for r in rows)
    fig, axes = plt.subplots(len(obs), ncol, figsize=(3.6 * ncol, 3.2 * len(obs)),
                             squeeze=False)
    flat_dense = R_dense.reshape(-1, *R_dense.shape[2:])
    flat_rep = R_rep.reshape(-1, R_rep.shape[-1])
    starts = np.cumsum([0] + [t.curve.n for t in targets])
    for r, idx in enumerate(rows):
        for col in range(ncol):
            ax = axes[r][col]
            if col >= len(idx):
                ax.set_visible(False)
                continue
            i = idx[col]
            t, c = targets[i], targets[i].curve
            Rd = flat_dense[:, i, :]
            q = np.nanquantile(Rd, [0.05, 0.25, 0.5, 0.75, 0.95], axis=0)
            td = t_dense[i]
            ax.fill_between(td, q[0], q[4], color="C0", alpha=0.2, lw=0, label="90 % band")
            ax.fill_between(td, q[1], q[3], color="C0", alpha=0.4, lw=0, label="50 % band")
            ax.plot(td, q[2], color="C0", lw=1.5, label="posterior median")
            rep = flat_rep[:, starts[i]:starts[i + 1]]
            qr = np.nanquantile(rep, [0.05, 0.95], axis=0)
            tu, first = np.unique(c.t, return_index=True)
            ax.vlines(tu, qr[0][first], qr[1][first], color="C1", lw=1,
                      linestyles="dashed", label="90 % predictive (with noise)")
            plot_data(ax, t, c, "k", "data")
            ax.set_title(f"{c.condition}: {t.observable}", fontsize=9)
            ax.set_xlabel("t [day]")
            if col == 0:
                ax.set_ylabel(observable_label(t.observable))
            if r == 0 and col == 0:
                ax.legend(fontsize=6, loc="upper left")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
