"""``spheroid design CONFIG --out DIR``: rank candidate experiments by their expected
information gain about the parameters of interest.

The configuration is a fit configuration (its first stage defines the model, the
parameters and their priors) with a ``[design]`` table (keys :data:`DESIGN_KEYS`)::

    [design]
    posterior = "infer-out/posterior.nc"   # current knowledge; omit: the fit's prior
    interest = ["eta", "k"]                # default: every model parameter
    draws = 2000                           # M draws of the current knowledge
    noise = { kind = "relative", sigma = "posterior" }   # or sigma = 0.04
    days = [0, 1, 2, 4, 6, 8, 10, 12, 14]  # default observation days of a candidate
    R0 = 100.0                             # default initial radius [um]
    batch = 2                              # greedy batch: best pair (0: none)

    [[design.candidate]]
    name = "gel"                           # a list value makes one candidate per value
    load = { kind = "gel", c_H = [0.05, 0.1, 0.3, 1.0, 3.0] }
    [[design.candidate]]
    load = { kind = "gel", c_H = "c_H_1", release = [3.0, 6.0] }
    days = [0, 2, 4, 6, 8, 10, 12, 14]
    replicates = 3

A load is ``{kind = "free" | "gel" | "pressure", c_H | P_ext = value or the name of a
sampled or fixed parameter, release = T | apply = T}`` (``Protocol.release`` /
``Protocol.apply`` at day T). The observable is the radius (``observable = "radius"``;
more once the observables of :mod:`spheroid.model.observables` are routed through
:mod:`._observables`).

Every distinct simulated condition (load, R0) is simulated once per draw, on the union of
its candidates' days, on the sweep engine (``--workers``, ``--scheduler``, resumable from
``DIR/simulations.zarr``, progress); the EIGs follow from those simulations
(:mod:`.eig`). Outputs: ``design.json`` (ranking, EIG and its standard error, the EIG
about the parameters of interest, predicted interval ratios, the greedy batch),
``design.nc`` (predictive quantiles per candidate and day), ``eig.png``, ``bands.png``.
"""

from __future__ import annotations

import itertools
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from ..core.schema import only
from .design_observables import Experiment, ExperimentTask, run_points
from .eig import NOISE_KINDS, information_gain, loglik_matrix, synthetic_data

__all__ = ["DESIGN_KEYS", "CANDIDATE_KEYS", "Candidate", "run_design", "candidates_from"]

#: key of ``[design]`` -> (type, default, meaning)
DESIGN_KEYS: dict[str, tuple[str, Any, str]] = {
    "posterior": ("str", None, "posterior.nc of spheroid infer (relative to the "
                               "configuration file); omitted: the fit's prior"),
    "interest": ("list", None, "parameters of interest (default: every model parameter)"),
    "draws": ("int", 2000, "draws M of the current knowledge (one simulation per draw "
                           "per simulated condition)"),
    "seed": ("int", 0, "seed of the draws and of the synthetic data"),
    "noise": ("table", {"kind": "relative", "sigma": "posterior"},
              "kind = relative | absolute; sigma = number or \"posterior\" (the draw's "
              "sigma)"),
    "days": ("list", None, "default observation days of a candidate (default: those of "
                           "the fit's first curve)"),
    "R0": ("float", None, "default initial radius [um] (default: the first curve's)"),
    "replicates": ("int", 1, "default replicates per day"),
    "observable": ("str", "radius", "default observable: radius, or any registered one "
                   "(spheroid.model.observables)"),
    "batch": ("int", 2, "greedy batch size (0 or 1: no batch)"),
    "candidate": ("list", None, "[[design.candidate]] tables (keys CANDIDATE_KEYS)"),
}
CANDIDATE_KEYS = ("name", "load", "days", "replicates", "R0", "observable", "noise")


class Candidate:
    """One candidate experiment: an :class:`Experiment`, replicates and noise."""

    def __init__(self, name: str, experiment: Experiment, replicates: int,
                 noise: dict[str, Any]):
        self.name, self.experiment, self.replicates, self.noise = (name, experiment,
                                                                   replicates, noise)

    def to_dict(self) -> dict[str, Any]:
        e = self.experiment
        return {"name": self.name, "load": e.load_dict, "R0": e.R0, "days": list(e.times),
                "replicates": self.replicates, "observable": e.observable,
                "noise": self.noise, "description": self.describe()}

    def describe(self) -> str:
        e = self.experiment
        return (f"{e.describe()}; {e.observable} on {len(e.times)} days to day "
                f"{e.times[-1]:g}" + (f", {self.replicates} replicates"
                                      if self.replicates > 1 else ""))


def _noise(table, default, where) -> dict[str, Any]:
    d = dict(default)
    if table is not None:
        if not isinstance(table, dict):
            raise ConfigError(f"{where} noise must be a table {{kind = ..., sigma = ...}}")
        only(table, ("kind", "sigma"), f"{where} noise")
        d.update(table)
    if d["kind"] not in NOISE_KINDS:
        raise ConfigError(f"{where} noise kind must be one of {', '.join(NOISE_KINDS)}, "
                          f"got {d['kind']!r}")
    s = d["sigma"]
    if s != "posterior" and not (isinstance(s, (int, float)) and not isinstance(s, bool)
                                 and s > 0):
        raise ConfigError(f"{where} noise sigma must be a positive number or "
                          f"\"posterior\", got {s!r}")
    return d


def candidates_from(table: dict[str, Any], default_days, default_R0) -> list[Candidate]:
    """The candidates of a ``[design]`` table (list values in ``load`` expand)."""
    raw = table.get("candidate")
    if not isinstance(raw, list) or not raw:
        raise ConfigError("[design] needs at least one [[design.candidate]] table")
    noise0 = _noise(table.get("noise"), DESIGN_KEYS["noise"][1], "[design]")
    out: list[Candidate] = []
    for i, c in enumerate(raw):
        where = f"[[design.candidate]] {i + 1}"
        if not isinstance(c, dict):
            raise ConfigError(f"{where} must be a table")
        only(c, CANDIDATE_KEYS, where)
        load = c.get("load")
        if not isinstance(load, dict):
            raise ConfigError(f"{where} needs load = {{kind = ..., ...}}")
        keys = [k for k, v in load.items() if isinstance(v, list)]
        combos = itertools.product(*[load[k] for k in keys]) if keys else [()]
        days = _first(c.get("days"), table.get("days"), default_days)
        R0 = _first(c.get("R0"), table.get("R0"), default_R0)
        reps = _first(c.get("replicates"), table.get("replicates"), 1)
        if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
            raise ConfigError(f"{where}: replicates must be an integer >= 1, got {reps!r}")
        obs = _first(c.get("observable"), table.get("observable"), "radius")
        noise = _noise(c.get("noise"), noise0, where)
        for vals in combos:
            ld = dict(load)
            ld.update(zip(keys, vals, strict=True))
            e = Experiment.make(ld, R0, days, obs, where)
            name = c.get("name")
            label = ", ".join(f"{k} = {v:g}" if not isinstance(v, str) else f"{k} = {v}"
                              for k, v in zip(keys, vals, strict=True))
            name = (f"{name}: {label}" if name and label else name) or e.describe()
            out.append(Candidate(name, e, reps, noise))
    names = [c.name for c in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"[design] candidates with the same name: {dup}; give each a "
                          "distinct name")
    return out


def _first(*values):
    return next(v for v in values if v is not None)


def _settings(table: dict[str, Any]) -> dict[str, Any]:
    only(table, DESIGN_KEYS, "[design]")
    s = {k: v[1] for k, v in DESIGN_KEYS.items()}
    s.update(table)
    for k, lo in (("draws", 10), ("seed", 0), ("batch", 0)):
        v = s[k]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ConfigError(f"[design] {k} must be an integer >= {lo}, got {v!r}")
    return s


def _knowledge(config, s, problem, priors):
    """(draws of the sampled parameters (M, ndim) as values, names, description)."""
    names = [p.name for p in priors]
    rng = np.random.default_rng(s["seed"])
    M = s["draws"]
    if s["posterior"]:
        import xarray as xr

        path = Path(s["posterior"])
        if not path.is_absolute() and config.source:
            path = Path(config.source).parent / path
        if not path.is_file():
            raise ConfigError(f"[design] posterior {str(path)!r} not found (the "
                              "posterior.nc of spheroid infer)")
        post = xr.open_dataset(path, group="posterior")
        missing = [n for n in problem.names if n not in post]
        if missing:
            raise ConfigError(f"[design] the posterior {path} lacks {missing}: it was not "
                              f"sampled from this configuration (needs {problem.names})")
        have = [n for n in names if n in post]
        X = np.column_stack([np.asarray(post[n]).ravel() for n in have])
        if len(X) < M:
            raise ConfigError(f"[design] draws = {M} but the posterior holds {len(X)} "
                              "draws; lower draws")
        X = X[rng.choice(len(X), M, replace=False)]
        return X, have, f"posterior {path.name} ({M} of its draws at random)"
    U = np.column_stack([p.sample_u(rng, M) for p in priors[:problem.m]])
    X = np.column_stack([p.from_u(U[:, j]) for j, p in enumerate(priors[:problem.m])])
    return X, problem.names, f"prior of the fit configuration ({M} draws)"


def simulated_conditions(cands) -> tuple[list[Experiment], dict[int, list[int]]]:
    """One simulated condition per distinct (load, R0, observable) of the candidates, on
    the union of their days: ``(experiments, cols)``, ``cols[i]`` the columns of the
    simulated outputs that candidate ``i`` observes. Candidates that differ only in days
    or replicates share a simulation; a candidate measuring another observable of the
    same condition gets its own."""
    groups: dict[tuple, list[int]] = {}
    for i, c in enumerate(cands):
        groups.setdefault(c.experiment.key() + (c.experiment.observable,), []).append(i)
    exps, cols = [], {}
    start = 0
    for idx in groups.values():
        days = sorted(set().union(*[cands[i].experiment.times for i in idx]))
        e0 = cands[idx[0]].experiment
        exps.append(Experiment(e0.load, e0.R0, tuple(days), e0.observable))
        for i in idx:
            cols[i] = [start + days.index(t) for t in cands[i].experiment.times]
        start += len(days)
    return exps, cols


def run_design(config, out: str | Path, *, workers: int | None = None,
               scheduler=None, progress: bool = True, figures: bool = True,
               **overrides) -> dict[str, Any]:
    """Rank the ``[design]`` candidates of ``config`` by expected information gain and
    write the results to ``out`` (module docstring). Returns the design.json content."""
    from .infer import build_posterior
    from .infer_settings import inference_settings

    t0 = time.perf_counter()
    s = _settings(dict(config.design, **{k: v for k, v in overrides.items()
                                         if v is not None}))
    problem, _, priors = build_posterior(config, inference_settings(config.inference))
    first = problem.targets[0]
    cands = candidates_from(s, first.t_sim.tolist(), first.initial_radius)
    X, xnames, knowledge = _knowledge(config, s, problem, priors)
    by = {p.name: p for p in priors}
    interest = list(s["interest"] or problem.names)
    for n in interest:
        if n not in problem.names:
            raise ConfigError(f"[design] interest: {n!r} is not a model parameter of the "
                              f"first stage; parameters: {', '.join(problem.names)}")
    known = set(problem.names) | set(problem.fixed)
    for c in cands:
        for pn in c.experiment.parameter_names:
            if pn not in known:
                raise ConfigError(f"[design] candidate {c.name!r}: load parameter {pn!r} "
                                  f"is neither sampled nor fixed; known: {sorted(known)}")
        if c.noise["sigma"] == "posterior" and "sigma" not in xnames:
            raise ConfigError(f"[design] candidate {c.name!r}: noise sigma = "
                              "\"posterior\" needs a posterior with a sampled 'sigma'; give "
                              "a number (relative error, e.g. sigma = 0.04)")
    exps, cols = simulated_conditions(cands)
    task = ExperimentTask(problem, exps)
    mcols = [xnames.index(n) for n in problem.names]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if progress:
        print(f"[design] {config.name}: {len(cands)} candidates ({len(exps)} distinct "
              f"simulated conditions) x {len(X)} draws of the {knowledge}; interest: "
              f"{', '.join(interest)}", file=sys.stderr, flush=True)
    t_sim = time.perf_counter()
    Yall, ok = run_points(task, problem.names, X[:, mcols], out / "simulations.zarr",
                          workers=workers, scheduler=scheduler, progress=progress)
    t_sim = time.perf_counter() - t_sim
    Xok, Yok = X[ok], Yall[ok]
    if len(Xok) < 10:
        raise ConfigError(f"[design] only {len(Xok)} of {len(X)} draws simulated "
                          "successfully; see DIR/simulations.zarr (status, message)")
    U_int = np.column_stack([by[n].to_u(Xok[:, xnames.index(n)]) for n in interest])
    t_eig = time.perf_counter()
    results, Ls = [], {}
    for i, c in enumerate(cands):
        G = Yok[:, cols[i]]
        sig = (Xok[:, xnames.index("sigma")] if c.noise["sigma"] == "posterior"
               else np.full(len(G), float(c.noise["sigma"])))
        rng = np.random.default_rng([s["seed"], 1])   # common random numbers
        Y = synthetic_data(G, sig, c.noise["kind"], c.replicates, rng)
        L = loglik_matrix(Y, G, sig, c.noise["kind"], c.replicates)
        r = information_gain(L, U_int)
        q = np.quantile(Y.reshape(len(G), c.replicates, -1)[:, 0], [0.05, 0.5, 0.95],
                        axis=0)
        qm = np.quantile(G, [0.05, 0.5, 0.95], axis=0)
        r.update(candidate=c.to_dict(), predictive_q=q.tolist(), model_q=qm.tolist(),
                 width_ratio={n: v for n, v in zip(interest, r["width_ratio"],
                                                   strict=True)},
                 width_ratio_sd={n: v for n, v in zip(interest, r["width_ratio_sd"],
                                                      strict=True)})
        results.append(r)
        Ls[i] = (Y, G, sig)
        if progress:
            print(f"[design] {i + 1}/{len(cands)} {c.name}: EIG {r['eig']:.3f} +- "
                  f"{r['eig_se']:.3f} nats; about {', '.join(interest)} "
                  f"{r['eig_interest']:.3f} +- {r['eig_interest_se']:.3f}",
                  file=sys.stderr, flush=True)
    order = sorted(range(len(cands)), key=lambda i: -results[i]["eig_interest"])
    batch = _greedy(cands, Ls, order, U_int, s["batch"], interest) if s["batch"] > 1 \
        else None
    t_eig = time.perf_counter() - t_eig
    summary = {
        "name": config.name, "knowledge": knowledge, "interest": interest,
        "draws": int(len(X)), "draws_simulated": int(ok.sum()),
        "draws_failed": int((~ok).sum()),
        "failed_note": ("draws whose simulation failed or vanished are left out of every "
                        "candidate (the EIG is conditional on a successful experiment)")
        if (~ok).any() else None,
        "ranking": [results[i]["candidate"]["name"] for i in order],
        "ranked_by": "eig_interest (the information gain about the parameters of "
                     "interest; eig: about every sampled parameter)",
        "candidates": [dict(_clean(results[i]), rank=order.index(i) + 1)
                       for i in range(len(cands))],
        "batch": batch,
        "estimator": {
            "eig": "nested Monte Carlo with the M simulations reused across the inner "
                   "sum, the term k = m included (prior-contrastive estimator, Foster et "
                   "al. 2020): a lower bound in expectation, bias O(1/M), never above "
                   "log M; eig_se = sd of the M terms / sqrt(M)",
            "eig_interest": "importance-reweighted posteriors of the same draws (weights "
                            "p(y_m | theta_k)): 1/2 log det of today's over the updated "
                            "covariance of the parameters of interest (sampling "
                            "coordinates), averaged over m; exact for a linear-Gaussian "
                            "model; reliable while ess_median >~ 20",
            "width_ratio": "mean over the synthetic data sets of the updated 90 % "
                           "interval width / today's, per parameter of interest",
            "width_ratio_sd": "sd of that ratio over the synthetic data sets: the "
                              "scatter of the ratio one experiment gives (its standard "
                              "error as a mean is width_ratio_sd / sqrt(M))",
            "noise": "y = G + s eps, s = sigma G (relative) or sigma (absolute)",
        },
        "settings": {k: v for k, v in s.items() if k != "candidate"},
        "simulations": {"conditions": len(exps), "per_draw": len(exps),
                        "total": int(len(X) * len(exps)), "wall_s": t_sim},
        "eig_wall_s": t_eig, "wall_s": time.perf_counter() - t0,
        "source": config.source,
    }
    _write(out, summary, results, cands, figures, order)
    return summary


def _clean(r: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in r.items() if k not in ("predictive_q", "model_q")}


def _greedy(cands, Ls, order, U_int, size, interest) -> dict[str, Any]:
    """Greedy batch: the best candidate, then the one adding most information to the
    chosen set (independent noise: the log-likelihoods add), up to ``size``."""
    chosen = [order[0]]
    steps = [{"candidates": [cands[order[0]].name]}]

    def L_of(i):
        Y, G, sig = Ls[i]
        c = cands[i]
        return loglik_matrix(Y, G, sig, c.noise["kind"], c.replicates)

    Lsum = L_of(order[0])
    while len(chosen) < min(size, len(cands)):
        best, best_r, best_L = None, None, None
        for i in range(len(cands)):
            if i in chosen:
                continue
            Li = Lsum + L_of(i)
            r = information_gain(Li, U_int)
            if best_r is None or r["eig_interest"] > best_r["eig_interest"]:
                best, best_r, best_L = i, r, Li
        chosen.append(best)
        Lsum = best_L
        steps.append({"candidates": [cands[j].name for j in chosen],
                      "eig": best_r["eig"], "eig_se": best_r["eig_se"],
                      "eig_interest": best_r["eig_interest"],
                      "eig_interest_se": best_r["eig_interest_se"],
                      "width_ratio": dict(zip(interest, best_r["width_ratio"],
                                              strict=True)),
                      "ess_median": best_r["ess_median"]})
    return {"method": "greedy: the best single candidate, then the candidate that adds "
                      "most eig_interest to the chosen set", "steps": steps}


def _write(out: Path, summary, results, cands, figures: bool, order) -> None:
    import xarray as xr

    from .summaries import finite

    nd = max(len(c.experiment.times) for c in cands)

    def pad(a):
        a = np.asarray(a, dtype=float)
        o = np.full((3, nd), np.nan)
        o[:, :a.shape[1]] = a
        return o

    with tempfile.TemporaryDirectory(dir=out, prefix=".design.") as tmp:
        tmpd = Path(tmp)
        (tmpd / "design.json").write_text(json.dumps(finite(summary), indent=2,
                                                     allow_nan=False) + "\n")
        days = np.full((len(cands), nd), np.nan)
        for i, c in enumerate(cands):
            days[i, :len(c.experiment.times)] = c.experiment.times
        ds = xr.Dataset(
            {"eig": ("candidate", [r["eig"] for r in results]),
             "eig_se": ("candidate", [r["eig_se"] for r in results]),
             "eig_interest": ("candidate", [r["eig_interest"] for r in results]),
             "eig_interest_se": ("candidate", [r["eig_interest_se"] for r in results]),
             "rank": ("candidate", [order.index(i) + 1 for i in range(len(cands))]),
             "day": (("candidate", "time"), days),
             "model": (("candidate", "quantile", "time"),
                       np.stack([pad(r["model_q"]) for r in results])),
             "predictive": (("candidate", "quantile", "time"),
                            np.stack([pad(r["predictive_q"]) for r in results]))},
            coords={"candidate": [c.name for c in cands], "quantile": [0.05, 0.5, 0.95]},
            attrs={"knowledge": summary["knowledge"],
                   "interest": ",".join(summary["interest"])})
        ds["eig"].attrs.update(units="nat", long_name="expected information gain about "
                               "every sampled parameter")
        ds["eig_interest"].attrs.update(units="nat", long_name="expected information gain "
                                        "about the parameters of interest")
        ds["model"].attrs.update(long_name="quantiles of the simulated observable over "
                                 "the draws")
        ds["predictive"].attrs.update(long_name="quantiles of the synthetic data (model + "
                                      "noise)")
        ds.to_netcdf(tmpd / "design.nc")
        if figures:
            import matplotlib
            matplotlib.use("Agg", force=False)
            import matplotlib.pyplot as plt

            fig = eig_figure(summary, results, cands, order)
            fig.savefig(tmpd / "eig.png", dpi=100)
            plt.close(fig)
            fig = bands_figure(summary, results, cands, order)
            fig.savefig(tmpd / "bands.png", dpi=100)
            plt.close(fig)
        for f in tmpd.iterdir():
            shutil.move(str(f), out / f.name)


def eig_figure(summary, results, cands, order):
    """EIG about the parameters of interest (bars, ± 2 standard errors) and about every
    parameter (dots), best candidate on top."""
    import matplotlib.pyplot as plt

    n = len(cands)
    fig, ax = plt.subplots(figsize=(7.5, 0.32 * n + 1.4))
    y = np.arange(n)[::-1]
    ei = [results[i]["eig_interest"] for i in order]
    es = [2 * results[i]["eig_interest_se"] for i in order]
    ax.barh(y, ei, xerr=es, color="C0", alpha=0.7, capsize=2,
            label=f"about {', '.join(summary['interest'])} (± 2 se)")
    ax.errorbar([results[i]["eig"] for i in order], y,
                xerr=[2 * results[i]["eig_se"] for i in order], fmt="o", color="C1",
                ms=3, capsize=2, label="about every sampled parameter")
    ax.set_yticks(y)
    ax.set_yticklabels([cands[i].name for i in order], fontsize=7)
    ax.set_xlabel("expected information gain [nat]")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"{summary['name']}: candidates from the {summary['knowledge']}",
                 fontsize=8)
    fig.tight_layout()
    return fig


def bands_figure(summary, results, cands, order):
    """Predictive 90 % bands (model spread, and with noise) of the two best and the two
    worst candidates."""
    import matplotlib.pyplot as plt

    pick = list(dict.fromkeys(order[:2] + order[-2:]))
    fig, axes = plt.subplots(1, len(pick), figsize=(3.3 * len(pick), 3.0), squeeze=False,
                             sharey=True)
    for ax, i in zip(axes[0], pick, strict=True):
        c, r = cands[i], results[i]
        t = np.array(c.experiment.times)
        qm, qp = np.array(r["model_q"]), np.array(r["predictive_q"])
        ax.fill_between(t, qp[0], qp[2], color="C1", alpha=0.2, lw=0,
                        label="90 % with noise")
        ax.fill_between(t, qm[0], qm[2], color="C0", alpha=0.4, lw=0,
                        label="90 % model spread")
        ax.plot(t, qm[1], color="C0", lw=1.2)
        ax.set_title(f"#{order.index(i) + 1} {c.name}\nEIG {r['eig_interest']:.2f} nat",
                     fontsize=7)
        ax.set_xlabel("t [day]")
    axes[0][0].set_ylabel(f"{cands[pick[0]].experiment.observable} [um]")
    axes[0][0].legend(fontsize=6, loc="upper left")
    fig.tight_layout()
    return fig


def _nan_to_none(v):
    return None if v is None or not math.isfinite(v) else v
