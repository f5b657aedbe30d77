"""Profile likelihoods: the statistic, the interval against an exact identity, and the
three identifiability classes (algebraic models through the real Evaluator and search,
and the growth model itself)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import spheroid as sp
from spheroid import ConfigError
from spheroid.calibration import FitProblem, FreeParameter, LoadSpec, Target
from spheroid.calibration.objective import relative_error, relative_sum_of_squares, sum_of_squares
from spheroid.calibration.problem import point_key
from spheroid.calibration.profile import (
    IDENTIFIABLE,
    PRACTICAL,
    STRUCTURAL,
    chi2_threshold,
    profile_likelihood,
    statistic,
)
from spheroid.io.data import Curve

FIXED = dict(eta=1.0, k=1.0, gamma_c=1.0, L=50.0)  # unused by the algebraic models


def _toy_point(model, problem, x):
    """A record like evaluate_point's, with R(t) = model(t, *x) instead of a simulation."""
    t = problem.targets[0].curve.t
    Rd = problem.targets[0].curve.R
    vals = problem.values(x)
    Rm = np.asarray(model(t, **{k: vals[k] for k in ("a", "b") if k in vals}), dtype=float)
    rec = {"x": [float(v) for v in x], "key": point_key(x), "status": "success",
           "message": "", "wall_s": 0.0, "R": [Rm.tolist()], "R_dense": [Rm.tolist()]}
    if not np.all(np.isfinite(Rm)) or np.any(Rm <= 0):
        rec.update(status="invalid", ERR=math.inf, RSS=math.inf, RSS_rel=math.inf,
                   objective=math.inf, R=None, R_dense=None)
        return rec
    rec.update(ERR=relative_error(Rm, Rd), RSS=sum_of_squares(Rm, Rd),
               RSS_rel=relative_sum_of_squares(Rm, Rd), objective=relative_error(Rm, Rd))
    return rec


def _toy_problem(model, truth, bounds, t, noise, seed=0):
    rng = np.random.default_rng(seed)
    R = model(t, **truth) * (1.0 + noise * rng.standard_normal(t.size))
    curve = Curve("toy", "toy", t, R)
    free = [FreeParameter(nm, lo, hi, scale=sc) for nm, (lo, hi, sc) in bounds.items()]
    prob = FitProblem("incompressible", [Target(curve, LoadSpec("free", {}))], free,
                      FIXED, name="toy")
    return prob, functools.partial(_toy_point, model)


def _product(t, a, b):        # a and b enter only as a·b: a flat direction
    return 100.0 * np.exp(a * b * t)


def _line(t, a, b):           # linear in (a, b): the profile is known exactly
    return 100.0 + a * t + b * t ** 2


def _saturating(t, a, b):     # A(1 - exp(-t/tau)), a = A, b = tau; linear when tau >> t
    return 100.0 + a * (1.0 - np.exp(-t / b))


def test_statistic_hand_example():
    rec = {"RSS_rel": 0.02, "RSS": 50.0, "ERR": 0.4, "status": "success"}
    n = 10
    assert statistic(rec, n) == pytest.approx(10 * math.log(2 * math.pi * 0.002) + 10)
    assert statistic(rec, n, objective="least_squares") == pytest.approx(
        10 * math.log(2 * math.pi * 5.0) + 10)
    assert statistic(rec, n, "laplace") == pytest.approx(20 * math.log(0.08) + 20)
    assert statistic({"RSS_rel": math.inf}, n) == math.inf
    assert chi2_threshold(0.95) == pytest.approx(3.841459, rel=1e-6)
    with pytest.raises(ConfigError, match="noise"):
        statistic(rec, n, "cauchy")


def test_product_of_two_parameters_is_structurally_non_identifiable():
    t = np.linspace(0.0, 2.0, 9)
    # b's bounds let it compensate any a in a's bounds (a·b ≈ 1)
    bounds = {"a": (0.3, 3.0, "log"), "b": (0.01, 100.0, "log")}
    prob, fn = _toy_problem(_product, {"a": 2.0, "b": 0.5}, bounds, t, 0.01)
    res = profile_likelihood(prob, points=7, point_function=fn, fit_starts=2,
                             parameters=["a"])
    pr = res["a"]
    assert pr.classification == STRUCTURAL, (pr.rise, pr.profile)
    assert pr.lo_open and pr.hi_open
    assert (pr.lo, pr.hi) == (0.3, 3.0)
    # b was re-optimised along the valley a·b = const
    prods = [g * o["b"] for g, o in zip(pr.grid, pr.others, strict=True)]
    assert np.ptp(prods) < 1e-3 * np.mean(prods)
    d = res.to_dict()
    assert d["parameters"]["a"]["classification"] == STRUCTURAL
    assert "structurally non identifiable" in res.table()


def test_an_interval_set_by_the_bounds_of_another_parameter_says_so():
    # a·b ≈ 1 with b in [0.3, 3]: a is only "identified" on [1/3, 10/3] because b
    # cannot compensate beyond its bounds; the ends must name b
    t = np.linspace(0.0, 2.0, 9)
    bounds = {"a": (0.1, 10.0, "log"), "b": (0.3, 3.0, "log")}
    prob, fn = _toy_problem(_product, {"a": 2.0, "b": 0.5}, bounds, t, 0.01)
    res = profile_likelihood(prob, points=9, point_function=fn, parameters=["a"])
    pr = res["a"]
    assert not pr.lo_open and not pr.hi_open
    assert pr.limited_by == {"lo": ["b"], "hi": ["b"]}
    assert 0.2 < pr.lo < 0.5 and 2.5 < pr.hi < 5.0
    assert "b" in res.table()


def test_linear_model_interval_matches_the_exact_profile_identity():
    # relative residuals r = A θ - 1 with A = diag(1/y) X are linear in θ = (a, b), so
    # RSS_rel(θ_j) = RSS_min + (θ_j - θ̂_j)² / C_jj with C = (AᵀA)⁻¹, and the interval
    # ends solve n log(1 + (θ - θ̂)²/(C_jj RSS_min)) = Δ exactly.
    t = np.linspace(0.0, 3.0, 12)
    truth = {"a": 20.0, "b": 3.0}
    bounds = {"a": (-40.0, 80.0, "linear"), "b": (-20.0, 30.0, "linear")}
    prob, fn = _toy_problem(_line, truth, bounds, t, 0.02, seed=3)
    y = prob.targets[0].curve.R
    A = np.column_stack([t / y, t ** 2 / y])
    rhs = 1.0 - 100.0 / y
    theta, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    rss = float(np.sum((A @ theta - rhs) ** 2))
    C = np.linalg.inv(A.T @ A)
    n, delta = t.size, chi2_threshold(0.95)
    res = profile_likelihood(prob, points=25, refine=5, point_function=fn)
    for j, nm in enumerate(("a", "b")):
        half = math.sqrt(C[j, j] * rss * math.expm1(delta / n))
        pr = res[nm]
        assert pr.classification == IDENTIFIABLE
        assert pr.best == pytest.approx(theta[j], rel=1e-4, abs=1e-4)
        assert pr.lo == pytest.approx(theta[j] - half, abs=2e-3 * half)
        assert pr.hi == pytest.approx(theta[j] + half, abs=2e-3 * half)
        assert pr.lo < truth[nm] < pr.hi


def test_saturation_not_seen_in_the_data_is_practically_non_identifiable():
    # tau = 100 days >> the 2-day window: the data look linear, A and tau grow together
    t = np.linspace(0.0, 2.0, 10)
    bounds = {"a": (1.0, 1e5, "log"), "b": (0.05, 1e4, "log")}
    prob, fn = _toy_problem(_saturating, {"a": 1000.0, "b": 100.0}, bounds, t, 0.003,
                            seed=1)
    res = profile_likelihood(prob, points=9, point_function=fn, parameters=["b"],
                             fit_starts=4, starts=1)
    pr = res["b"]
    assert pr.classification == PRACTICAL
    assert pr.hi_open and not pr.lo_open
    assert pr.hi == 1e4 and 0.05 < pr.lo < 100.0


def test_rerun_with_a_cache_simulates_nothing_and_gives_the_same_profile(tmp_path):
    t = np.linspace(0.0, 3.0, 8)
    bounds = {"a": (-40.0, 80.0, "linear"), "b": (-20.0, 30.0, "linear")}
    prob, fn = _toy_problem(_line, {"a": 20.0, "b": 3.0}, bounds, t, 0.02, seed=4)
    cache = tmp_path / "evaluations.jsonl"
    first = profile_likelihood(prob, points=7, point_function=fn, cache_path=cache)
    again = profile_likelihood(prob, points=7, point_function=fn, cache_path=cache)
    assert first.simulated > 0 and again.simulated == 0
    assert again.evaluations == first.evaluations
    for nm in ("a", "b"):
        assert again[nm].interval == first[nm].interval
        assert np.array_equal(again[nm].profile, first[nm].profile, equal_nan=True)


def test_bad_arguments_name_what_is_allowed():
    t = np.linspace(0.0, 2.0, 5)
    prob, fn = _toy_problem(_line, {"a": 1.0, "b": 1.0}, {"a": (0.0, 5.0, "linear")}, t,
                            0.0)
    with pytest.raises(ConfigError, match="not a free parameter"):
        profile_likelihood(prob, parameters=["zz"], point_function=fn)
    with pytest.raises(ConfigError, match="noise"):
        profile_likelihood(prob, noise="cauchy", point_function=fn)


def _growth_problem():
    """A free and a gel curve simulated from known parameters (1 % noise); L, c_H free."""
    fast = sp.SolverOptions(N=16, dt_max=0.25)
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0 ** 2)
    times = np.array([0.0, 2.0, 4.0, 6.0, 8.0, 10.0])
    rng = np.random.default_rng(5)
    curves = []
    for load, nm in ((sp.Free(), "free"), (sp.Gel(0.5), "gel")):
        s = sp.simulate(p, load, 50.0, 10.0, t_eval=times, options=fast,
                        output_interval=None)
        R = s.radius_at(times) * (1 + 0.01 * rng.standard_normal(times.size))
        R[0] = 50.0
        curves.append(Curve(nm, nm, times, R))
    return FitProblem("incompressible",
                      [Target(curves[0], LoadSpec("free", {})),
                       Target(curves[1], LoadSpec("gel", {"c_H": "c_H"}))],
                      [FreeParameter("L", 10.0, 300.0), FreeParameter("c_H", 0.01, 5.0)],
                      dict(eta=0.8, k=2.5, gamma_c=0.8, beta=0.0), options=fast)


@pytest.mark.slow
def test_growth_model_gel_stiffness_identified_on_synthetic_data():
    res = profile_likelihood(_growth_problem(), points=7, best=[65.0, 0.5])
    for nm, truth in (("L", 65.0), ("c_H", 0.5)):
        pr = res[nm]
        assert pr.classification == IDENTIFIABLE, (nm, pr.profile)
        assert pr.lo < truth < pr.hi


@pytest.mark.slow
def test_profile_on_worker_processes_equals_the_serial_one():
    prob = _growth_problem()
    serial = profile_likelihood(prob, points=5, best=[65.0, 0.5], workers=1).to_dict()
    pooled = profile_likelihood(prob, points=5, best=[65.0, 0.5], workers=2).to_dict()
    for d in (serial, pooled):
        d.pop("wall_s")
    assert pooled == serial


def test_profile_figure_has_one_panel_per_parameter_with_threshold_and_truth():
    from spheroid.plotting.profile import plot_profiles_likelihood

    t = np.linspace(0.0, 3.0, 8)
    bounds = {"a": (-40.0, 80.0, "linear"), "b": (-20.0, 30.0, "linear")}
    prob, fn = _toy_problem(_line, {"a": 20.0, "b": 3.0}, bounds, t, 0.02, seed=4)
    res = profile_likelihood(prob, points=5, point_function=fn)
    fig = plot_profiles_likelihood(res, truth={"a": 20.0, "b": 3.0})
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_xlabel() for ax in axes] == ["a", "b"]
    for ax in axes:  # the threshold Δ and the truth are drawn as straight lines
        ys = {tuple(ln.get_ydata()) for ln in ax.get_lines()}
        xs = {tuple(ln.get_xdata()) for ln in ax.get_lines()}
        assert (res.delta, res.delta) in ys
        assert any(x in xs for x in ((20.0, 20.0), (3.0, 3.0)))
    # the same figure from the JSON form (summary.json)
    assert len(plot_profiles_likelihood(res.to_dict()).axes) == 2


def test_a_profile_that_improves_on_the_fit_is_walked_again_from_the_better_point():
    """Started from a poor 'best fit' that a short polish cannot mend, a profile finds a
    better point; every profile is then walked again from it, so that each passes through
    the new minimum and each interval contains the reported best value. (Without the
    re-walk the profile of A stayed 9 above the minimum and its interval came out
    inverted, [387, 308] around a best value of 298.)"""
    t = np.linspace(0.0, 3.0, 12)
    bounds = {"a": (10.0, 3000.0, "log"), "b": (0.01, 100.0, "log")}
    prob, fn = _toy_problem(_saturating, {"a": 300.0, "b": 1.0}, bounds, t, 0.02, seed=3)
    res = profile_likelihood(prob, points=9, refine=2, point_function=fn,
                             best=[3000.0, 50.0], max_nfev=4, best_max_nfev=4)
    assert res.improved
    delta = chi2_threshold(0.95)
    for nm in ("a", "b"):
        pr = res[nm]
        assert pr.lo <= pr.best <= pr.hi, (nm, pr.lo, pr.best, pr.hi)
        assert np.nanmin(pr.profile) - res.best_statistic < 0.25 * delta
        assert pr.lo < {"a": 300.0, "b": 1.0}[nm] < pr.hi


def test_reduced_problems_keep_the_growth_law_of_the_problem():
    """A profile re-optimises the problem under its own growth law: the reduced problem
    at a parameter's best value reproduces the full problem's simulation there (a reduced
    problem that fell back to the paper's law would simulate another model)."""
    from spheroid.calibration.problem import evaluate_point
    from spheroid.calibration.profile import _reduced

    fast = sp.SolverOptions(N=12, dt_max=0.25)
    t = np.array([0.0, 3.0, 6.0])
    curve = Curve("c", "free", t, np.array([50.0, 80.0, 120.0]))
    law = sp.model.growth.growth_law("garcia2017")
    prob = FitProblem("incompressible", [Target(curve, LoadSpec("free", {}))],
                      [FreeParameter("g0", 0.05, 5.0), FreeParameter("L", 10.0, 300.0)],
                      dict(eta=0.8, k=2.5, gamma_c=0.8, beta=0.0,
                           g_sigma=law.parameters[1].default),
                      options=fast, growth="garcia2017")
    x = [0.7, 65.0]
    full = evaluate_point(prob, x)
    red = _reduced(prob, 0, x[0])
    assert red.growth == prob.growth and red.fingerprint() != _reduced(
        FitProblem(prob.model, prob.targets, prob.free, prob.fixed, options=fast), 0,
        x[0]).fingerprint()
    part = evaluate_point(red, x[1:])
    assert full["status"] == part["status"] == "success"
    assert np.allclose(part["R"][0], full["R"][0], rtol=1e-12)


def test_a_wide_finite_interval_is_labelled_weakly_determined_with_its_decades():
    """c_H(0.7 %) of the paper's gel fit: a finite interval [0.040, 2.14] is 1.73 decades
    wide -- identifiable, but weakly determined; the table says both."""
    from spheroid.calibration.profile import ParameterProfile, table_from_dict

    def prof(lo, hi, cls=IDENTIFIABLE, scale="log", low=0.01, high=5.0):
        return ParameterProfile("p", scale, low, high, 0.3, np.array([lo, hi]),
                                np.array([0.0, 0.0]), [{}, {}], 3.84, 3.84, lo, hi,
                                False, False, cls, 4.0)

    wide = prof(0.040, 2.14)
    assert wide.width_decades == pytest.approx(math.log10(2.14 / 0.040))
    assert wide.label == "identifiable, weakly determined"
    assert prof(0.2, 0.35).label == "identifiable, well determined"
    assert prof(0.1, 0.9).label == "identifiable, moderately determined"
    assert prof(0.0, 0.04, scale="linear", low=0.0, high=0.5).label == \
        "identifiable, well determined"            # 8 % of a linear range
    assert prof(0.1, 5.0, PRACTICAL).label == "practically non identifiable"
    d = {"level": 0.95, "parameters": {"c_H_07": wide.to_dict()}}
    text = table_from_dict(d)
    assert "1.73" in text and "identifiable, weakly determined" in text


def _profiled_toy(n_R=400, n_f=0, seed=3, sd=0.02):
    """The saturating model fitted with ``objective = "profiled"`` (one σ per observable,
    maximised) on ``n_R`` radii and, if ``n_f`` > 0, ``n_f`` values of a second
    observable (a fraction b/(1 + b)·(1 − e^(−t)) with absolute noise 0.05): an algebraic
    record as evaluate_point's, with ``m2ll`` and ``objective`` of the profiled
    statistic."""
    from spheroid.calibration.objective import profiled_gaussian, residuals
    from spheroid.io.data.structure import Observations

    rng = np.random.default_rng(seed)
    truth = {"a": 300.0, "b": 1.0}
    t = np.linspace(0.05, 3.0, n_R)

    def frac(t, a, b):
        return b / (1.0 + b) * (1.0 - np.exp(-t))

    curves = [Curve("toy", "toy", t, _saturating(t, **truth) * (1 + sd * rng.standard_normal(
        t.size)))]
    models = [_saturating]
    targets = [Target(curves[0], LoadSpec("free", {}))]
    if n_f:
        tf = np.linspace(0.5, 3.0, n_f)
        y = np.clip(frac(tf, **truth) + 0.05 * rng.standard_normal(tf.size), 0.0, 1.0)
        obs = Observations("toy/necrotic_fraction", "toy", "necrotic_fraction", tf, y)
        targets.append(Target(obs, LoadSpec("free", {}), 100.0,
                              observable="necrotic_fraction"))
        models.append(frac)
    free = [FreeParameter("a", 10.0, 3000.0, scale="log"),
            FreeParameter("b", 0.01, 100.0, scale="log")]
    prob = FitProblem("incompressible", targets, free, FIXED, objective="profiled",
                      name="toy-profiled")

    def point(problem, x):
        vals = problem.values(x)
        R = [np.asarray(f(np.asarray(tg.curve.t), vals["a"], vals["b"]), dtype=float)
             for f, tg in zip(models, problem.targets, strict=True)]
        rec = {"x": [float(v) for v in x], "key": point_key(x), "status": "success",
               "message": "", "wall_s": 0.0, "R": [r.tolist() for r in R],
               "R_dense": [r.tolist() for r in R]}
        Rm, Rd = np.concatenate(R), problem.data_values
        r = residuals(Rm, Rd, problem.point_relative)
        m2ll = profiled_gaussian(r, problem.point_groups)
        rec.update(ERR=float(np.sum(np.abs(r))), RSS=sum_of_squares(Rm, Rd),
                   RSS_rel=float(np.sum(r ** 2)), m2ll=m2ll, objective=0.5 * m2ll)
        return rec

    return prob, point


def test_least_squares_descends_on_the_profiled_objective():
    """With one σ per observable maximised, least squares on residuals re-scaled by their
    RMS at every point saw a constant cost (n for one observable) and never left its
    start; with weights held per run and re-weighted between runs it reaches the
    statistic's minimum: for one observable that of plain relative least squares, for
    two the minimum of Σ n_g log RSS_g (checked against Nelder–Mead on it)."""
    from dataclasses import replace

    from scipy.optimize import minimize

    from spheroid.calibration.search import Evaluator, multistart_search

    prob, fn = _profiled_toy()
    got = {}
    for obj in ("relative", "profiled"):
        with Evaluator(replace(prob, objective=obj), None, workers=1, progress=False,
                       point_function=fn) as ev:
            multistart_search(ev, starts=0, max_nfev=50, polish=False, init=[[1000.0, 5.0]])
            got[obj] = min(ev.records(), key=lambda r: r["RSS_rel"])
    assert got["profiled"]["x"] == pytest.approx(got["relative"]["x"], rel=1e-6)
    assert got["profiled"]["x"][1] == pytest.approx(1.0, rel=0.1)

    prob2, fn2 = _profiled_toy(n_R=200, n_f=150)
    with Evaluator(prob2, None, workers=1, progress=False, point_function=fn2) as ev:
        multistart_search(ev, starts=0, max_nfev=50, polish=False, init=[[1000.0, 5.0]])
        best = min(ev.records(), key=lambda r: r["m2ll"])

    def m2ll(u):
        return fn2(prob2, [10.0 ** u[0], 10.0 ** u[1]])["m2ll"]

    ref = minimize(m2ll, np.log10(best["x"]), method="Nelder-Mead",
                   options={"xatol": 1e-9, "fatol": 1e-10, "maxfev": 4000})
    assert best["m2ll"] - ref.fun < 1e-3
    assert np.log10(best["x"]) == pytest.approx(ref.x, abs=1e-3)


def test_the_profile_at_its_own_best_value_is_the_minimum_on_many_points():
    """On 3000 radii (Δ = 3.84 is 1e-4 of −2 log L's scale), from a poor 'best fit', with
    the default budgets the re-fit of the best point converges, so every profile at its
    own best value lies within 0.05·Δ of the minimum over all profiles (a 983b profile
    with the old fixed budget of 20 and no converged re-fit lay 4–8 above it)."""
    prob, fn = _profiled_toy(n_R=3000)
    res = profile_likelihood(prob, points=7, refine=1, point_function=fn,
                             best=[3000.0, 50.0])
    delta = chi2_threshold(0.95)
    for nm in ("a", "b"):
        pr = res[nm]
        assert 0.0 <= pr.gap_at_best < 0.05 * delta, (nm, pr.gap_at_best)
        assert pr.classification == IDENTIFIABLE and pr.lo < pr.best < pr.hi
    assert res.to_dict()["parameters"]["a"]["gap_at_best"] == pytest.approx(
        res["a"].gap_at_best)
    assert res.settings["max_nfev"] == 20 and res.settings["best_max_nfev"] == 200
    assert "gap at best" in res.table()


def test_profile_table_of_a_fit_configuration(tmp_path):
    """``[profile]`` in a fit configuration: read and checked at load time."""
    import re

    from spheroid.calibration.config import load_fit_config, paper_fit_path

    bundled = paper_fit_path("browning983b-radius-paper")
    assert load_fit_config(bundled).profile["parameters"] == ["eta", "k", "gamma_c", "L"]
    text = re.sub(r"\[profile\].*?(?=\[inference\])", "", bundled.read_text(), flags=re.S)
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text + "\n[profile]\nmax_nfev = 80\npoints = 7\n"
                        "parameters = [\"L\"]\n")
    assert load_fit_config(cfg_path).profile == {"max_nfev": 80, "points": 7,
                                                 "parameters": ["L"]}
    for bad, match in (("max_nfev = 0", "max_nfev = 0 is not allowed"),
                       ("points = 1.5", "points = 1.5 is not allowed"),
                       ("nfev = 3", "unknown key 'nfev'; allowed: points, max_nfev")):
        cfg_path.write_text(text + f"\n[profile]\n{bad}\n")
        with pytest.raises(ConfigError, match=match):
            load_fit_config(cfg_path)
