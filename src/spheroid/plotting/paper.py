r"""The paper's result figures, one plain function per figure.

Each function takes the computed :class:`xarray.Dataset` (from
:mod:`spheroid.analysis.studies`, as assembled by :mod:`spheroid.analysis.reproduce`) and returns a
:class:`matplotlib.figure.Figure`. Line style follows the paper: **solid = incompressible,
dashed = compressible**; colour encodes the time or the swept value.

Two dataset layouts are used:

* *case datasets* (Figures 2-5, 9 reference): dim ``case`` with labels ``"CASE/MODEL"``
  (e.g. ``"gel-0.7%/compressible"``), see :func:`spheroid.analysis.studies.case_study`;
* *study datasets* (Figures 6, 7, 9, S3-S7): dim ``run`` with coordinates ``case(run)``
  and ``model(run)`` over a parameter study's dims ``value``, ``time``, ``profile_time``,
  ``xi`` (see :func:`spheroid.analysis.studies.parameter_study`).
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig9", "figS3", "figS4",
           "figS5", "figS6", "figS7", "fig_violins", "STYLE", "LABELS", "CASE_TITLES"]

#: model -> line style (the paper's convention)
STYLE = {"incompressible": "-", "compressible": "--"}

#: quantity -> axis label with units
LABELS = {
    "R": "radius R [µm]",
    "sigma_N": r"normal stress average $\sigma_N$ [μ]",
    "gamma": r"growth rate $\gamma$ [1/day]",
    "v": r"velocity $v$ [µm/day]",
    "J_e": r"elastic volume ratio $J_e$ [1]",
    "c": r"nutrient $c$ [$c_0$]",
    "xi": r"$\xi = r/R$ [1]",
    "time": "time t [day]",
}

#: case -> panel title
CASE_TITLES = {
    "free": "free growth",
    "gel-0.7%": "0.7 % gel",
    "gel-1%": "1 % gel",
    "free-table2": "free growth (Table 2)",
    "5000Pa": "5000 Pa",
}

#: swept parameter -> legend symbol
SYMBOLS = {"k": "k", "beta": r"\beta", "K": "K", "gamma_c": r"\gamma_c", "L": "L",
           "eta": r"\eta", "D": "D", "c_H": "c_H", "P_ext": "P_{ext}"}

STUDY_CASES = ("free", "gel-0.7%", "5000Pa")

plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 7,
                     "axes.labelsize": 9})


def _grid(nrows: int, ncols: int, title: str, height: float = 2.6) -> tuple[Figure, np.ndarray]:
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.3 * ncols, height * nrows),
                             squeeze=False, layout="constrained")
    fig.suptitle(title, fontsize=10)
    return fig, axes


def _letter(ax, i: int, text: str) -> None:
    ax.set_title(f"{chr(65 + i)}) {text}", loc="left")


def _colors(n: int, cmap: str = "viridis"):
    cm = plt.get_cmap(cmap)
    return [cm(x) for x in (np.linspace(0.0, 0.9, n) if n > 1 else [0.2])]


def _model_legend(ax, models: Sequence[str], loc: str = "best") -> None:
    from matplotlib.lines import Line2D

    old = ax.get_legend()
    if old is not None:
        ax.add_artist(old)  # keep the panel's own legend
    handles = [Line2D([], [], color="k", ls=STYLE[m], label=m) for m in models]
    ax.legend(handles=handles, loc=loc, fontsize=7, frameon=True, framealpha=0.8)


def _missing(ax, what: str) -> None:
    ax.text(0.5, 0.5, what, transform=ax.transAxes, ha="center", va="center", fontsize=8,
            color="0.4", wrap=True)


# ----------------------------------------------------------------------------------------
# case figures


def _case(ds: xr.Dataset, case: str, model: str) -> xr.Dataset | None:
    label = f"{case}/{model}"
    if "case" not in ds.dims or label not in list(ds["case"].values):
        return None
    return ds.sel(case=label)


def _models(ds: xr.Dataset) -> list[str]:
    key = "model"
    return [m for m in ("incompressible", "compressible") if m in set(ds[key].values)]


def _profiles_panel(ax, ds: xr.Dataset, case: str, field: str, times=None) -> bool:
    any_ = False
    pt = ds["profile_time"].values if times is None else np.asarray(times)
    cols = _colors(len(pt), "plasma")
    for model in ("incompressible", "compressible"):
        sub = _case(ds, case, model)
        if sub is None:
            continue
        for tp, col in zip(pt, cols, strict=False):
            y = sub[field].sel(profile_time=tp, method="nearest").values
            if not np.all(np.isnan(y)):
                ax.plot(ds["xi"], y, STYLE[model], color=col,
                        label=f"t = {tp:g} d" if model == "incompressible" else None)
                any_ = True
    ax.set_xlabel(LABELS["xi"])
    ax.set_ylabel(LABELS[field])
    ax.set_xlim(0, 1)
    return any_


def fig3(ds: xr.Dataset) -> Figure:
    """Figure 3: σ_N(ξ) at several times; A) free, B) 0.7 % gel, C) 1 % gel (Table 1)."""
    fig, axes = _grid(1, 3, r"Fig. 3: normal stress average $\sigma_N$ at different times")
    for i, case in enumerate(("free", "gel-0.7%", "gel-1%")):
        ax = axes[0, i]
        _profiles_panel(ax, ds, case, "sigma_N")
        ax.axhline(0, color="0.6", lw=0.6)
        _letter(ax, i, CASE_TITLES[case])
    axes[0, 0].legend(loc="upper right", frameon=False)
    _model_legend(axes[0, 2], _models(ds))
    return fig


def fig4(ds: xr.Dataset) -> Figure:
    """Figure 4: γ(ξ) at several times; A) free, B) 0.7 % gel (Table 1), C) free (Table 2),
    D) 5000 Pa (Table 2)."""
    fig, axes = _grid(1, 4, r"Fig. 4: volumetric growth rate $\gamma$ at different times")
    for i, case in enumerate(("free", "gel-0.7%", "free-table2", "5000Pa")):
        ax = axes[0, i]
        _profiles_panel(ax, ds, case, "gamma")
        ax.axhline(0, color="0.6", lw=0.6)
        _letter(ax, i, CASE_TITLES[case])
    axes[0, 0].legend(loc="upper right", frameon=False)
    _model_legend(axes[0, 3], _models(ds))
    return fig


def _data_errorbar(ax, curve, t_shift: float = 0.0, t_max: float | None = None,
                   color="k", label=None) -> None:
    t = np.asarray(curve.t) - t_shift
    keep = np.ones(t.size, bool) if t_max is None else (t <= t_max + 1e-9)
    R = np.asarray(curve.R)
    if curve.R_lower is not None and curve.R_upper is not None:
        lo = R - np.asarray(curve.R_lower)
        hi = np.asarray(curve.R_upper) - R
        ax.errorbar(t[keep], R[keep], yerr=[np.abs(lo[keep]), np.abs(hi[keep])], fmt="o",
                    ms=3, color=color, capsize=2, lw=0.8, label=label)
    else:
        ax.plot(t[keep], R[keep], "o", ms=3, color=color, label=label)


def fig5(ds: xr.Dataset, data: dict | None = None) -> Figure:
    """Figure 5: R(t) (A, B), γ (C, D), v (E, F), J_e (G, H) for free growth (left) and the
    0.7 % gel (right), T = 0..20 days, both models with the Table 1 parameters.

    ``data`` maps ``"free"``/``"gel-0.7%"`` to measured curves (Helmlinger et al. 1997,
    Fig 1A) drawn with error bars, time shifted so the first point is at t = 0 (the
    simulation starts from it)."""
    fig, axes = _grid(4, 2, "Fig. 5: incompressible (solid) vs compressible (dashed), "
                      "Table 1 best fits", height=2.2)
    for j, case in enumerate(("free", "gel-0.7%")):
        ax = axes[0, j]
        for model in ("incompressible", "compressible"):
            sub = _case(ds, case, model)
            if sub is not None:
                ax.plot(ds["time"], sub["R"], STYLE[model], color="C0", label=model)
        if data and data.get(case) is not None:
            _data_errorbar(ax, data[case], data[case].t0, float(ds["time"].max()),
                           label="Helmlinger et al. 1997")
        ax.set_xlabel(LABELS["time"])
        ax.set_ylabel(LABELS["R"])
        ax.legend(frameon=False, loc="upper left")
        _letter(ax, j, CASE_TITLES[case])
        for i, field in enumerate(("gamma", "v", "J_e"), start=1):
            ax = axes[i, j]
            _profiles_panel(ax, ds, case, field)
            _letter(ax, 2 * i + j, CASE_TITLES[case])
            if field == "gamma":
                ax.axhline(0, color="0.6", lw=0.6)
    axes[1, 0].legend(frameon=False, loc="upper left", ncol=2)
    return fig


def fig2(ds: xr.Dataset, data: dict | None = None) -> Figure:
    """Figure 2 with the paper's best-fit parameters (Tables 1, 2): A) Helmlinger gel
    confinement, B) gel release, C) Montel pressure; data with error bars when bundled.

    ``ds`` is a case dataset whose labels are ``"A:COND/MODEL"``, ``"B:COND/MODEL"``,
    ``"C:COND/MODEL"`` with a ``t0(case)`` variable (day of the first data point, where the
    simulation starts). ``data`` maps the same ``"A:COND"`` keys to curves."""
    fig, axes = _grid(1, 3, "Fig. 2: the paper's best-fit parameters against the data")
    titles = {"A": "Helmlinger 1997 Fig 1A (gels)", "B": "Helmlinger 1997 Fig 1B (release)",
              "C": "Montel 2011 Fig 1b (pressure)"}
    for i, panel in enumerate("ABC"):
        ax = axes[0, i]
        conds = []
        for lab in ds["case"].values:
            p, rest = str(lab).split(":", 1)
            cond = rest.rsplit("/", 1)[0]
            if p == panel and cond not in conds:
                conds.append(cond)
        palette = _colors(len(conds), "tab10" if len(conds) > 1 else "viridis")
        cols = dict(zip(conds, palette, strict=True))
        for lab in ds["case"].values:
            p, rest = str(lab).split(":", 1)
            if p != panel:
                continue
            cond, model = rest.rsplit("/", 1)
            sub = ds.sel(case=lab)
            t = ds["time"].values + float(sub["t0"])
            ax.plot(t, sub["R"], STYLE[model], color=cols[cond],
                    label=cond if model == "incompressible" else None)
        others = False
        for key, curve in (data or {}).items():
            p, cond = key.split(":", 1)
            if p == panel:
                # conditions without a Table 1/2 parameter (c_H of 0.3-0.9 % gels: fitted)
                _data_errorbar(ax, curve, color=cols.get(cond, "0.55"),
                               label=None if cond in cols or others else
                               "other gels (no c_H in Table 1)")
                others = others or cond not in cols
        ax.set_xlabel("time [day of the experiment]")
        ax.set_ylabel(LABELS["R"])
        ax.legend(frameon=False, loc="upper left")
        _letter(ax, i, titles[panel])
    _model_legend(axes[0, 2], _models(ds), loc="lower right")
    if not data:
        axes[0, 0].text(0.98, 0.02, "data module not available", transform=axes[0, 0].transAxes,
                        ha="right", va="bottom", fontsize=7, color="0.4")
    return fig


# ----------------------------------------------------------------------------------------
# study figures


def _run(ds: xr.Dataset, case: str, model: str) -> xr.Dataset | None:
    if ds is None or "run" not in ds.dims:
        return None
    hit = [i for i in range(ds.sizes["run"])
           if str(ds["case"].values[i]) == case and str(ds["model"].values[i]) == model]
    return ds.isel(run=hit[0]) if hit else None


def _sweep_label(ds: xr.Dataset, v: float) -> str:
    p = ds["value"].attrs.get("parameter", ds.attrs.get("parameter", "value"))
    return f"${SYMBOLS.get(p, p)} = {v:g}$"


def _radius_panel(ax, ds: xr.Dataset, case: str, reference: xr.Dataset | None = None,
                  models=("incompressible", "compressible")) -> None:
    vals = ds["value"].values
    cols = _colors(len(vals))
    for model in models:
        sub = _run(ds, case, model)
        if sub is None:
            continue
        for v, col in zip(vals, cols, strict=False):
            R = sub["R"].sel(value=v).values
            ax.plot(ds["time"], R, STYLE[model], color=col,
                    label=_sweep_label(ds, v) if model == models[-1] or
                    _run(ds, case, models[-1]) is None else None)
    if reference is not None:
        ref = _case(reference, case, "incompressible")
        if ref is not None:
            ax.plot(reference["time"], ref["R"], "-", color="k", lw=1.2,
                    label="incompressible (Table value)")
    ax.set_xlabel(LABELS["time"])
    ax.set_ylabel(LABELS["R"])
    ax.set_xlim(0, float(ds["time"].max()))


def _study_profile_panel(ax, ds: xr.Dataset, case: str, field: str,
                         models=("incompressible", "compressible"),
                         reference: xr.Dataset | None = None) -> bool:
    vals = ds["value"].values
    cols = _colors(len(vals))
    drawn = False
    for model in models:
        sub = _run(ds, case, model)
        if sub is None:
            continue
        for v, col in zip(vals, cols, strict=False):
            y = sub[field].sel(value=v).isel(profile_time=-1).values
            if not np.all(np.isnan(y)):
                ax.plot(ds["xi"], y, STYLE[model], color=col, label=_sweep_label(ds, v))
                drawn = True
    if reference is not None:
        ref = _case(reference, case, "incompressible")
        if ref is not None:
            ax.plot(reference["xi"], ref[field].isel(profile_time=-1), "-", color="k",
                    lw=1.2, label="incompressible")
    ax.set_xlabel(LABELS["xi"])
    ax.set_ylabel(LABELS[field])
    ax.set_xlim(0, 1)
    if not drawn:
        _missing(ax, f"no {'/'.join(models)} result")
    return drawn


def _dedupe_legend(ax, **kw) -> None:
    h, labels = ax.get_legend_handles_labels()
    seen = {}
    for hh, ll in zip(h, labels, strict=False):
        seen.setdefault(ll, hh)
    if seen:
        ax.legend(list(seen.values()), list(seen), frameon=False, **kw)


def _study_figure(ds: xr.Dataset, title: str, rows: Sequence[str],
                  reference: xr.Dataset | None = None) -> Figure:
    fig, axes = _grid(len(rows), 3, title, height=2.4)
    i = 0
    for r, row in enumerate(rows):
        for c, case in enumerate(STUDY_CASES):
            ax = axes[r, c]
            if row == "R":
                _radius_panel(ax, ds, case, reference)
            elif row == "J_e":
                _study_profile_panel(ax, ds, case, "J_e", models=("compressible",),
                                     reference=None)
            else:
                _study_profile_panel(ax, ds, case, row, reference=reference)
                if row in ("gamma", "sigma_N"):
                    ax.axhline(0, color="0.6", lw=0.6)
            when = "" if row == "R" else \
                f", T = {float(ds['profile_time'].values[-1]):g} d"
            _letter(ax, i, CASE_TITLES[case] + when)
            i += 1
        _dedupe_legend(axes[r, 0], loc="best")
    _model_legend(axes[0, 2], _models(ds))
    return fig


def fig6(ds: xr.Dataset) -> Figure:
    """Figure 6 (study of k): A-C) R(t) free / 0.7 % gel / 5000 Pa, both models;
    D-F) J_e(ξ) at T = 100 (compressible)."""
    return _study_figure(ds, "Fig. 6: chemical energy coefficient k", ("R", "J_e"))


def fig7(ds: xr.Dataset) -> Figure:
    """Figure 7 (study of β): A-C) R(t); D-F) γ(ξ) at T = 100; G-I) J_e(ξ) at T = 100
    (compressible)."""
    return _study_figure(ds, r"Fig. 7: tissue rearrangement rate $\beta$",
                         ("R", "gamma", "J_e"))


def fig9(ds: xr.Dataset, reference: xr.Dataset | None = None) -> Figure:
    """Figure 9 (study of K, compressible): A-C) R(t) with the incompressible result
    (black, solid) for reference; D-F) J_e(ξ) at T = 100."""
    return _study_figure(ds, "Fig. 9: bulk modulus K (compressible; black: incompressible)",
                         ("R", "J_e"), reference=reference)


def figS3(ds: xr.Dataset) -> Figure:
    """Figure S3 (study of β): σ_N(ξ) at T = 100, free / 0.7 % gel / 5000 Pa."""
    return _study_figure(ds, r"Fig. S3: $\beta$ study, $\sigma_N$ at T = 100", ("sigma_N",))


def figS4(ds: xr.Dataset) -> Figure:
    """Figure S4 (study of k): σ_N (A-C) and γ (D-F) at T = 100."""
    return _study_figure(ds, "Fig. S4: k study at T = 100", ("sigma_N", "gamma"))


def figS5(ds: xr.Dataset, reference: xr.Dataset | None = None) -> Figure:
    """Figure S5 (study of K): σ_N (A-C) and γ (D-F) at T = 100."""
    return _study_figure(ds, "Fig. S5: K study at T = 100 (black: incompressible)",
                         ("sigma_N", "gamma"), reference=reference)


def figS6(ds: xr.Dataset) -> Figure:
    """Figure S6 (study of γ_c): R(t), σ_N, γ and J_e at T = 100."""
    return _study_figure(ds, r"Fig. S6: nutrient uptake rate $\gamma_c$",
                         ("R", "sigma_N", "gamma", "J_e"))


def figS7(ds: xr.Dataset) -> Figure:
    """Figure S7 (study of L = √D): R(t), σ_N, γ and J_e at T = 100."""
    return _study_figure(ds, r"Fig. S7: nutrient diffusion length $L = \sqrt{D}$",
                         ("R", "sigma_N", "gamma", "J_e"))


def fig_violins(ensembles: dict, title: str) -> Figure:
    """Figures S1/S2: violins of the parameter sets within 10 % of the best ERR, blue =
    incompressible, red = compressible (one panel per parameter).

    ``ensembles`` maps model -> ``{"names": [...], "X": [[...], ...]}``."""
    names: list[str] = []
    for e in ensembles.values():
        names += [n for n in e["names"] if n not in names]
    fig, axes = plt.subplots(1, len(names), figsize=(min(13.0, 1.5 * len(names) + 1), 3.0),
                             squeeze=False, layout="constrained")
    fig.suptitle(title, fontsize=10)
    colours = {"incompressible": "tab:blue", "compressible": "tab:red"}
    for ax, name in zip(axes[0], names, strict=True):
        for pos, (model, e) in enumerate(ensembles.items(), start=1):
            if name not in e["names"] or not e["X"]:
                continue
            v = np.asarray(e["X"], float)[:, e["names"].index(name)]
            if np.ptp(v) > 0:
                parts = ax.violinplot(v, positions=[pos], showmedians=True)
                for b in parts["bodies"]:
                    b.set_facecolor(colours[model])
                    b.set_alpha(0.5)
            q1, med, q3 = np.percentile(v, [25, 50, 75])
            ax.plot([pos, pos], [q1, q3], color="k", lw=3, alpha=0.6)
            ax.plot([pos], [med], "o", color="w", mec=colours[model], ms=4)
        ax.set_xticks(range(1, len(ensembles) + 1),
                      [m[:6] + "." for m in ensembles], fontsize=7)
        ax.set_title(name, fontsize=9)
    n = ", ".join(f"{m}: {len(e['X'])} sets" for m, e in ensembles.items())
    axes[0, 0].set_ylabel(f"value ({n})", fontsize=7)
    return fig
