"""Figures of the equilibrium analysis (paper Fig. 8): phase diagrams and f_eθ profiles.

Each function returns a :class:`matplotlib.figure.Figure` built with the object API (no
pyplot state), so it works under the Agg backend and in scripts.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

__all__ = ["plot_phase_diagram", "plot_fe_theta_profiles", "plot_threshold_curve"]


def plot_phase_diagram(ds: xr.Dataset, *, ax=None, title: str | None = None) -> Figure:
    """Heat map of log R_eq over (k/2, load) from :func:`spheroid.analysis.phase.phase_diagram`.

    Points without an equilibrium are left blank (white); for a pressure diagram the
    threshold line is drawn: P_ext = k/2 (incompressible) or the compressible
    :math:`P^*(k, K)` with k/2 dotted (when the Dataset has attribute ``K_mu``).
    """
    axis = "c_H" if "c_H" in ds.dims else "P_ext"
    if ax is None:
        fig = Figure(figsize=(6.0, 4.5), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    kh = ds["k_half"].values
    load = ds[axis].values
    R = ds["R_eq"].values.T  # rows: load, cols: k/2
    Rm = np.ma.masked_invalid(R)
    if Rm.count() > 0:
        vmin, vmax = float(Rm.min()), float(Rm.max())
        norm = LogNorm(vmin=vmin, vmax=vmax if vmax > vmin else vmin * 1.01)
        mesh = ax.pcolormesh(kh, load, Rm, shading="nearest", norm=norm, cmap="viridis")
        cb = fig.colorbar(mesh, ax=ax)
        cb.set_label(r"equilibrium radius $R_{eq}$ [µm] (log scale)")
        if Rm.count() > 3 and len(kh) > 1 and len(load) > 1:
            levels = np.geomspace(vmin, vmax, 7)[1:-1]
            cs = ax.contour(kh, load, Rm, levels=levels, colors="w", linewidths=0.7)
            ax.clabel(cs, fmt="%.0f", fontsize=7)
    if axis == "P_ext":
        K = ds.attrs.get("K_mu")
        if K is None or not np.isfinite(K):
            kk = np.linspace(kh.min(), kh.max(), 50)
            ax.plot(kk, kk, "r--", lw=1.5, label=r"$P_{ext} = k/2$ (no equilibrium above)")
        else:
            from ..radial.equilibrium import pressure_threshold

            kk = np.linspace(kh.min(), kh.max(), 100)
            ax.plot(kk, [pressure_threshold(2.0 * v, K) for v in kk], "r--", lw=1.5,
                    label=rf"$P^* = K(1-\sqrt{{1-k/K}})$, K = {K:g} (none above)")
            ax.plot(kk, kk, "r:", lw=1.0, label=r"$k/2$ (incompressible threshold)")
        ax.set_ylim(load.min(), load.max())
        ax.legend(loc="upper left", fontsize=8)
        ax.set_ylabel(r"external pressure $P_{ext}$ [$\mu$]")
    else:
        ax.set_ylabel(r"gel stiffness $c_H$ [$\mu$]")
        if load.min() > 0 and load.max() / load.min() > 20:
            ax.set_yscale("log")
    ax.set_xlabel(r"chemical energy coefficient $k/2$ [$\mu$]")
    Kt = ds.attrs.get("K_mu")
    model = "" if Kt is None or not np.isfinite(Kt) else f"compressible K = {Kt:g}, "
    ax.set_title(title or (f"R_eq, {'gel' if axis == 'c_H' else 'pressure'}; {model}"
                           f"L = {ds.attrs.get('L_um', float('nan')):.0f} µm, "
                           f"γ_c = {ds.attrs.get('gamma_c', float('nan')):g}"), fontsize=10)
    return fig


def plot_fe_theta_profiles(results: Sequence, labels: Sequence[str], *, ax=None,
                           scaled: bool = False, title: str | None = None) -> Figure:
    """f_eθ(r) of several :class:`~spheroid.radial.equilibrium.EquilibriumResult` (Fig. 8C, D).

    ``scaled=True`` plots against r/R_eq instead of r [µm].
    """
    if ax is None:
        fig = Figure(figsize=(6.0, 4.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    for res, lab in zip(results, labels, strict=True):
        if not res.ok:
            continue
        x = res.r / res.R_eq if scaled else res.r
        ax.plot(x, res.fe_theta, label=f"{lab} (R_eq = {res.R_eq:.0f} µm)")
    ax.set_xlabel(r"$r/R_{eq}$ [-]" if scaled else r"radius $r$ [µm]")
    ax.set_ylabel(r"hoop elastic stretch $f_{e\theta}$ [-]")
    ax.set_ylim(0.0, 1.05)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_threshold_curve(k: Sequence[float], K: Sequence[float], *, ax=None,
                         numerical: dict | None = None) -> Figure:
    r"""The pressure threshold :math:`P^*(k, K)` against K for several k (log K axis).

    Lines: :func:`spheroid.radial.equilibrium.pressure_threshold`; dotted: the incompressible
    limit k/2. ``numerical`` = {k: (K values, P values)} adds markers (e.g. the
    shooting's sup of P_eq).
    """
    from ..radial.equilibrium import pressure_threshold

    if ax is None:
        fig = Figure(figsize=(6.0, 4.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    Ks = np.asarray(K, dtype=float)
    for i, kk in enumerate(k):
        color = f"C{i}"
        ax.plot(Ks, [pressure_threshold(float(kk), float(v)) for v in Ks], color=color,
                label=f"k = {kk:g}")
        ax.axhline(kk / 2, color=color, ls=":", lw=1.0)
        if numerical and kk in numerical:
            kn, pn = numerical[kk]
            ax.plot(kn, pn, "o", color=color, ms=4, mfc="none")
    ax.set_xscale("log")
    ax.set_xlabel(r"bulk modulus $K$ [$\mu$]")
    ax.set_ylabel(r"threshold pressure $P^*$ [$\mu$]")
    ax.set_title(r"$P^* = K(1-\sqrt{1-k/K})$ ($=K$ for $k \geq K$); dotted: $k/2$",
                 fontsize=10)
    ax.legend(fontsize=8)
    return fig
