r"""Model comparison of growth laws on the same data (``spheroid compare-laws``).

Every growth law (:mod:`spheroid.model.growth`) is fitted to the same curves with the same
solver settings and search budget — the bundled configurations
``configs/fit/compare-GROUP-LAW.toml`` (written by ``tools/make_comparison_configs.py``):
GROUP ``gel`` is the Helmlinger et al. 1997 Fig 1A group (free, 0.7 % and 1 % gel,
n = 28), ``pressure`` the Montel et al. 2011 Fig 1b group (free, 500, 2000, 5000 Pa,
n = 44). Per group the laws are ranked by the small-sample Akaike criterion

.. math::

   \mathrm{AICc} = n\ln(\mathrm{RSS}/n) + 2m + \frac{2m(m+1)}{n-m-1}, \qquad
   \Delta_i = \mathrm{AICc}_i - \min_j \mathrm{AICc}_j, \qquad
   w_i = \frac{e^{-\Delta_i/2}}{\sum_j e^{-\Delta_j/2}}

(RSS in µm², m the number of fitted parameters, load parameters included; the Akaike
weight :math:`w_i` is the relative support of law i among the laws compared).

*Free-growth equilibrium.* With its best-fit parameters each law is also run under free
growth from the group's free-curve initial radius to ``t_long`` days (default 200). The
run is classified by the mean speed dR/dt over its last 20 %: ``"equilibrium"`` when
|dR/dt| < :data:`EQUILIBRIUM_SPEED` (0.1 µm/day), else ``"grows"`` or ``"shrinks"``
(or ``"vanished"``). A nutrient-limited law without a sink grows at a constant speed
(a proliferating rim of fixed thickness), one with a sink stops; the speed and the
relative rate are both reported.

Outputs in ``out``: ``GROUP/LAW/`` (the full ``spheroid fit`` output of each fit,
resumable), ``comparison.csv``, ``comparison.md`` (the table) and ``fits_GROUP.png``
(R(t) of every law against the data).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from .config import load_fit_config, paper_fit_names, paper_fit_path

__all__ = ["comparison_names", "run_comparison", "akaike_weights", "free_growth_fate",
           "GROUPS"]

GROUPS = ("gel", "pressure")
#: |dR/dt| [µm/day] over the last 20 % of the long free run below which a law is said to
#: have reached a finite free-growth equilibrium
EQUILIBRIUM_SPEED = 0.1


def comparison_names() -> dict[tuple[str, str], str]:
    """Bundled comparison configurations: ``{(group, law): config name}``."""
    out = {}
    for name in paper_fit_names():
        if name.startswith("compare-"):
            _, group, law = name.split("-", 2)
            out[(group, law)] = name
    return out


def akaike_weights(aicc: list[float]) -> tuple[list[float], list[float]]:
    """(ΔAICc, Akaike weights) of a list of AICc values (``inf`` or None: weight 0)."""
    vals = np.array([math.inf if a is None or not math.isfinite(a) else a for a in aicc])
    best = vals.min() if np.isfinite(vals).any() else math.inf
    if not math.isfinite(best):
        return [math.inf] * len(vals), [0.0] * len(vals)
    delta = vals - best
    w = np.where(np.isfinite(delta), np.exp(-0.5 * np.where(np.isfinite(delta), delta, 0)),
                 0.0)
    return delta.tolist(), (w / w.sum()).tolist()


def free_growth_fate(config, values: dict[str, float], R0: float, t_long: float = 200.0,
                     ) -> dict[str, Any]:
    """Run the fitted law under free growth to ``t_long`` days; classify its fate."""
    from ..model.loads import Free
    from ..radial.simulate import simulate
    from .stages import stage_problem

    problem = stage_problem(config, config.stages[0], {})
    params = problem.tumour_parameters(values)
    t = np.linspace(0.0, t_long, 51)
    sol = simulate(params, Free(), R0, t_long, model=config.model, options=config.options,
                   t_eval=t, output_interval=None, growth=config.growth,
                   growth_parameters=problem.growth_parameters(values))
    out: dict[str, Any] = {"status": sol.status, "t_long": t_long}
    if sol.status == "vanished":
        out.update(fate="vanished", R_end=0.0, rate_end=math.nan)
        return out
    if sol.status != "success":
        out.update(fate="failed", R_end=math.nan, rate_end=math.nan, message=sol.message)
        return out
    R = sol.radius_at(t)
    i0 = int(0.8 * (len(t) - 1))
    speed = (R[-1] - R[i0]) / (t[-1] - t[i0])
    rate = math.log(R[-1] / R[i0]) / (t[-1] - t[i0])
    out.update(R_end=float(R[-1]), rate_end=float(rate), speed_end=float(speed),
               fate="equilibrium" if abs(speed) < EQUILIBRIUM_SPEED else
               ("grows" if speed > 0 else "shrinks"))
    return out


def run_comparison(out: str | Path, *, groups=GROUPS, laws=None, workers: int | None = 1,
                   t_long: float = 200.0, progress: bool = False, figures: bool = True,
                   search: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Fit every (group, law) configuration, rank by AICc, write the table and figures.

    ``search`` overrides options of every configuration's multistart search (e.g.
    ``{"starts": 6, "max_nfev": 25}``: a larger budget, the same for every law).
    Re-running into the same ``out`` resumes every fit from its evaluation cache.
    Returns the table rows (dicts).
    """
    from .fit import run_fit

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = comparison_names()
    known_laws = sorted({law for _, law in names})
    laws = list(laws) if laws else known_laws
    for g in groups:
        if g not in GROUPS:
            raise ConfigError(f"comparison group {g!r} is unknown; allowed: "
                              f"{', '.join(GROUPS)}")
    for law in laws:
        if law not in known_laws:
            raise ConfigError(f"no bundled comparison configuration for law {law!r}; "
                              f"available: {', '.join(known_laws)}")
    rows: list[dict[str, Any]] = []
    curves: dict[str, list] = {g: [] for g in groups}
    for g in groups:
        group_rows = []
        for law in laws:
            cfg = load_fit_config(paper_fit_path(names[(g, law)]))
            if search:
                for st in cfg.stages:
                    st.search.update(search)
            summary = run_fit(cfg, out / g / law, workers=workers, progress=progress,
                              figures=False, check_default_solver=False)
            main = summary["stages"][0]
            R0 = cfg.stages[0].targets[0].initial_radius
            fate = free_growth_fate(cfg, summary["parameters"], R0, t_long)
            row = {"group": g, "law": law, "model": cfg.model, "n": main["n"],
                   "m": main["m"], "ERR": main["ERR"], "RSS_um2": main["RSS_um2"],
                   "AICc": main["AICc"], "evaluations": main["evaluations"],
                   "dissipative": summary["growth_law_dissipative"],
                   "free_growth": fate["fate"], "R_free_end_um": fate["R_end"],
                   "free_rate_end_per_day": fate["rate_end"],
                   "free_speed_end_um_per_day": fate.get("speed_end", math.nan),
                   "parameters": {k: summary["parameters"][k] for k in main["free"]}}
            group_rows.append(row)
            curves[g].append((law, cfg, summary))
        delta, w = akaike_weights([r["AICc"] for r in group_rows])
        for r, d, wi in zip(group_rows, delta, w, strict=True):
            r["dAICc"], r["weight"] = d, wi
        rows += group_rows
    _write_table(out, rows, t_long)
    if figures:
        for g in groups:
            _figure(out / f"fits_{g}.png", g, curves[g])
    return rows


def _fmt(v, spec=".4g") -> str:
    if v is None:
        return "—"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else ("nan" if math.isnan(v) else "-inf")
    return format(v, spec)


def _write_table(out: Path, rows: list[dict], t_long: float) -> None:
    cols = ["group", "law", "model", "n", "m", "ERR", "RSS_um2", "AICc", "dAICc", "weight",
            "dissipative", "free_growth", "R_free_end_um", "free_rate_end_per_day",
            "free_speed_end_um_per_day", "evaluations"]
    with (out / "comparison.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols + ["parameters"])
        for r in rows:
            w.writerow([r[c] for c in cols] + [json.dumps(r["parameters"])])
    lines = [f"| group | law | model | n | m | ERR | AICc | ΔAICc | Akaike weight | "
             f"dissipative | free growth to {t_long:g} d |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fate = r["free_growth"]
        if fate in ("grows", "shrinks", "equilibrium"):
            fate += (f" (R = {_fmt(r['R_free_end_um'], '.0f')} µm, dR/dt = "
                     f"{_fmt(r['free_speed_end_um_per_day'], '.2g')} µm/day)")
        lines.append(f"| {r['group']} | {r['law']} | {r['model']} | {r['n']} | {r['m']} | "
                     f"{_fmt(r['ERR'])} | {_fmt(r['AICc'], '.2f')} | "
                     f"{_fmt(r['dAICc'], '.2f')} | {_fmt(r['weight'], '.3g')} | "
                     f"{'yes' if r['dissipative'] else 'no'} | {fate} |")
    (out / "comparison.md").write_text("\n".join(lines) + "\n")


def _figure(path: Path, group: str, fits) -> None:
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    from .problem import evaluate_point
    from .stages import stage_problem

    n = len(fits)
    cols = 3
    rows = -(-n // cols)
    fig = Figure(figsize=(4.2 * cols, 3.3 * rows))
    for i, (law, cfg, summary) in enumerate(fits):
        ax = fig.add_subplot(rows, cols, i + 1)
        problem = stage_problem(cfg, cfg.stages[0], {})
        x = [summary["parameters"][nm] for nm in problem.names]
        rec = evaluate_point(problem, x)
        for j, t in enumerate(problem.targets):
            c = f"C{j}"
            cu = t.curve
            ax.plot(cu.t, cu.R, "o", ms=3.5, color=c, label=cu.condition)
            if rec.get("R_dense"):
                ax.plot(t.dense_times() + cu.t0, rec["R_dense"][j], "-", color=c, lw=1.4)
        ax.set_title(f"{law}: ERR = {_fmt(rec['ERR'], '.3g')}", fontsize=9)
        ax.set_xlabel("t [day]")
        ax.set_ylabel("R [µm]")
        if i == 0:
            ax.legend(fontsize=7)
    fig.suptitle(f"{group} group: every growth law fitted with the same budget")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
