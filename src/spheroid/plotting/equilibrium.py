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

__all__ = ["plot_phase_diagram", "plot_fe_theta_profiles"]


def plot_phase_diagram(ds: xr.Dataset, *, ax=None, title: str | None = None) -> Figure:
    """Heat map of log R_eq over (k/2, load) from :func:`spheroid.phase.phase_diagram`.

    Points without an equilibrium are left blank (white); for a pressure diagram the
    threshold line P_ext = k/2 is drawn.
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
        kk = np.linspace(kh.min(), kh.max(), 50)
        ax.plot(kk, kk, "r--", lw=1.5, label=r"$P_{ext} = k/2$ (no equilibrium above)")
        ax.set_ylim(load.min(), load.max())
        ax.legend(loc="upper left", fontsize=8)
        ax.set_ylabel(r"external pressure $P_{ext}$ [$\mu$]")
    else:
        ax.set_ylabel(r"gel stiffness $c_H$ [$\mu$]")
        if load.min() > 0 and load.max() / load.min() > 20:
            ax.set_yscale("log")
    ax.set_xlabel(r"chemical energy coefficient $k/2$ [$\mu$]")
    ax.set_title(title or (f"R_eq, {'gel' if axis == 'c_H' else 'pressure'}; "
                           f"L = {ds.attrs.get('L_um', float('nan')):.0f} µm, "
                           f"γ_c = {ds.attrs.get('gamma_c', float('nan')):g}"), fontsize=10)
    return fig


def plot_fe_theta_profiles(results: Sequence, labels: Sequence[str], *, ax=None,
                           scaled: bool = False, title: str | None = None) -> Figure:
    """f_eθ(r) of several :class:`~spheroid.equilibrium.EquilibriumResult` (Fig. 8C, D).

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
