"""Calibration engine: objective, AICc, evaluation of points, searches, resume, CLI."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

import spheroid as sp
from spheroid import ConfigError
from spheroid.calibration import (
    Evaluator,
    FitProblem,
    FreeParameter,
    LoadSpec,
    Target,
    aicc,
    aicc_paper_printed,
    de_search,
    evaluate_point,
    grid_search,
    relative_error,
    sum_of_squares,
)
from spheroid.calibration.config import load_fit_config, paper_fit_names
from spheroid.calibration.fit import run_fit
from spheroid.io.data import Curve
from spheroid.model.loads import Free, Gel, Protocol

FAST = sp.SolverOptions(N=16, dt_max=0.25)
TRUE = dict(eta=0.8, k=2.5, gamma_c=0.8, L=65.0, beta=0.0)


# --------------------------------------------------------------------------- objective
def test_objective_hand_example():
    model, data = [10.0, 22.0, 27.0], [10.0, 20.0, 30.0]
    # |0|/10 + |2|/20 + |3|/30 = 0 + 0.1 + 0.1
    assert relative_error(model, data) == pytest.approx(0.2, rel=1e-14)
    assert sum_of_squares(model, data) == pytest.approx(13.0, rel=1e-14)
    assert relative_error([10.0, np.nan, 1.0], data) == math.inf
    assert sum_of_squares([np.inf, 1.0, 1.0], data) == math.inf


def test_aicc_hand_example():
    # n = 10, RSS = 10 (RSS/n = 1): 10 ln 1 + 2*2 + 2*2*3/(10-2-1) = 4 + 12/7
    assert aicc(10.0, 10, 2) == pytest.approx(4 + 12 / 7, rel=1e-14)
    # one more parameter at the same RSS costs 2 + 2*3*4/6 - 12/7
    assert aicc(10.0, 10, 3) - aicc(10.0, 10, 2) == pytest.approx(2 + 4 - 12 / 7)
    # printed formula of the paper, n ln(ERR/n + 2mn/(n-m-1)), by hand
    assert aicc_paper_printed(1.0, 10, 2) == pytest.approx(10 * math.log(0.1 + 40 / 7))
    with pytest.raises(ValueError, match="n > m"):
        aicc(1.0, 3, 2)


# --------------------------------------------------------------------------- helpers
def _synthetic(params, load, R0, times, noise=0.0, seed=0, name="syn"):
    s = sp.simulate(params, load, R0, float(times[-1]), t_eval=times, options=FAST,
                    output_interval=None)
    assert s.ok
    R = s.radius_at(times)
    rng = np.random.default_rng(seed)
    R = R * (1 + noise * rng.standard_normal(R.size))
    R[0] = R0
    return Curve(name, name, np.asarray(times) + 3.0, R)  # data start at day 3


def _problem(curves_loads, free, fixed, **kw):
    return FitProblem("incompressible", [Target(c, ld) for c, ld in curves_loads], free,
                      fixed, options=kw.pop("options", FAST), **kw)


# --------------------------------------------------------------------------- evaluation
def test_evaluate_point_matches_direct_simulation_and_time_shift():
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    times = np.array([0.0, 2.0, 5.0])
    c = _synthetic(p, Gel(0.5), 40.0, times, name="gel")
    prob = _problem([(c, LoadSpec("gel", {"c_H": "c_H"}))],
                    [FreeParameter("c_H", 0.01, 5.0)], TRUE)
    rec = evaluate_point(prob, [0.5])
    assert rec["status"] == "success"
    # the data were made with c_H = 0.5 from the first point (day 3 -> t_sim = 0)
    assert rec["ERR"] < 1e-9
    rec2 = evaluate_point(prob, [0.8])
    assert rec2["ERR"] > 1e-3
    assert rec2["ERR"] == pytest.approx(relative_error(rec2["R"][0], c.R))


def test_release_time_origin():
    c = Curve("r", "r", [4.0, 10.0, 40.0], [10.0, 20.0, 30.0])
    spec = LoadSpec("release", {"c_H": 0.5, "T": 26.0})
    exp = Target(c, spec, release_origin="experiment").make_load({})
    first = Target(c, spec, release_origin="first_point").make_load({})
    assert isinstance(exp, Protocol) and exp.switch_times == (22.0,)
    assert first.switch_times == (26.0,)
    assert isinstance(Target(c, LoadSpec("release", {"c_H": 0.5, "T": 2.0})).make_load({}),
                      Free)


def test_failed_simulations_count_as_infinitely_bad_and_do_not_crash():
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    c = _synthetic(p, Free(), 40.0, np.array([0.0, 2.0, 4.0]))
    # eta <= 0 is invalid for Parameters: status "invalid"
    prob = _problem([(c, LoadSpec("free"))],
                    [FreeParameter("eta", -1.0, 0.8, scale="linear")],
                    {k: v for k, v in TRUE.items() if k != "eta"})
    rec = evaluate_point(prob, [-1.0])
    assert rec["status"] == "invalid" and rec["ERR"] == math.inf and rec["R"] is None
    # a solver that runs out of steps: status from the solver
    tiny = _problem([(c, LoadSpec("free"))], [FreeParameter("eta", 0.1, 2.0)],
                    {k: v for k, v in TRUE.items() if k != "eta"},
                    options=sp.SolverOptions(N=16, dt_max=0.25, max_steps=2))
    rec = evaluate_point(tiny, [0.8])
    assert rec["status"] == "max_steps" and rec["objective"] == math.inf
    # a search over a range that is partly invalid finishes and records the failures
    with Evaluator(prob, None, workers=1) as ev:
        res = grid_search(ev, points=3, levels=0)
    assert res["failed"] == 2 and res["x"] == [0.8] and res["best"]["ERR"] < 1e-9


def test_resume_skips_finished_points(tmp_path):
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    c = _synthetic(p, Free(), 40.0, np.array([0.0, 3.0]))
    prob = _problem([(c, LoadSpec("free"))], [FreeParameter("eta", 0.2, 2.0)],
                    {k: v for k, v in TRUE.items() if k != "eta"})
    cache = tmp_path / "evaluations.jsonl"
    with Evaluator(prob, cache, workers=1) as ev:
        first = ev.evaluate([[0.5], [0.8], [1.2]])
    assert ev.n_new == 3
    with cache.open("a") as fh:
        fh.write('{"key": "1.5", "truncated')  # an interrupted write is ignored
    with Evaluator(prob, cache, workers=1) as ev2:
        again = ev2.evaluate([[0.5], [0.8], [1.2], [1.5]])
    assert ev2.n_new == 1 and ev2.n_cached == 3
    assert [r["ERR"] for r in again[:3]] == [r["ERR"] for r in first]
    # a different problem (other solver options) does not reuse the cache
    other = _problem([(c, LoadSpec("free"))], [FreeParameter("eta", 0.2, 2.0)],
                     {k: v for k, v in TRUE.items() if k != "eta"},
                     options=sp.SolverOptions(N=18, dt_max=0.25))
    with Evaluator(other, cache, workers=1) as ev3:
        ev3.evaluate([[0.5]])
    assert ev3.n_new == 1


def test_process_pool_gives_the_serial_results():
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    c = _synthetic(p, Free(), 40.0, np.array([0.0, 2.0]))
    prob = _problem([(c, LoadSpec("free"))], [FreeParameter("eta", 0.2, 2.0)],
                    {k: v for k, v in TRUE.items() if k != "eta"})
    pts = [[0.4], [0.6], [0.9], [1.3]]
    with Evaluator(prob, None, workers=1) as ev:
        serial = [r["ERR"] for r in ev.evaluate(pts)]
    with Evaluator(prob, None, workers=2) as ev:
        par = [r["ERR"] for r in ev.evaluate(pts)]
    assert par == serial


# --------------------------------------------------------------------------- recovery
def test_parameter_recovery_from_noisy_synthetic_data():
    """Data from known (eta, c_H) plus 0.5 % noise are fitted back to within 5 %."""
    true_eta, true_cH = 0.9, 0.4
    p = sp.Parameters(eta=true_eta, k=2.5, gamma_c=0.8, D=65.0**2)
    times = np.array([0.0, 2.0, 4.0, 7.0, 10.0])
    free_c = _synthetic(p, Free(), 40.0, times, noise=0.005, seed=1, name="free")
    gel_c = _synthetic(p, Gel(true_cH), 40.0, times, noise=0.005, seed=2, name="gel")
    prob = _problem([(free_c, LoadSpec("free")), (gel_c, LoadSpec("gel", {"c_H": "c_H"}))],
                    [FreeParameter("eta", 0.1, 5.0), FreeParameter("c_H", 0.01, 5.0)],
                    {k: v for k, v in TRUE.items() if k != "eta"})
    with Evaluator(prob, None, workers=1) as ev:
        res = de_search(ev, maxiter=4, popsize=4, seed=0, polish=True, polish_maxfev=40)
    eta, cH = res["x"]
    assert eta == pytest.approx(true_eta, rel=0.05)
    assert cH == pytest.approx(true_cH, rel=0.05)
    assert res["evaluations"] <= 4 * 2 * 5 + 40 + 1
    with Evaluator(prob, None, workers=1) as ev:
        at_true = ev.evaluate([[true_eta, true_cH]])[0]["ERR"]
    assert res["best"]["ERR"] <= at_true * 1.05  # as good as the truth, given the noise


# --------------------------------------------------------------------------- configs, CLI
def _user_config(tmp_path, curve_csv):
    cfg = tmp_path / "fit.toml"
    cfg.write_text(f"""
name = "user"
model = "incompressible"
[solver]
N = 16
dt_max = 0.25
[fixed]
k = 2.5
gamma_c = 0.8
D = 4225.0
beta = 0.0
[paper]
parameters = {{ eta = 0.8 }}
[[stage]]
name = "fit"
[stage.parameters]
eta = {{ low = 0.3, high = 2.0 }}
[stage.search]
method = "grid"
grid = {{ points = 4, levels = 1, refine_points = 3 }}
[[stage.curves]]
file = "{curve_csv.name}"
kind = "diameter"
condition = "mine"
""")
    return cfg


def test_cli_fit_on_user_csv_and_resume(tmp_path, capsys):
    from spheroid.cli import main
    from spheroid.io.config import load_config

    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    times = np.array([0.0, 2.0, 4.0])
    s = sp.simulate(p, Free(), 40.0, 4.0, t_eval=times, options=FAST, output_interval=None)
    D = 2 * s.radius_at(times)
    csv = tmp_path / "mine.csv"
    csv.write_text("t,diameter\n" + "".join(f"{t},{d}\n" for t, d in zip(times, D,
                                                                           strict=True)))
    cfg = _user_config(tmp_path, csv)
    out = tmp_path / "out"
    assert main(["fit", str(cfg), "--out", str(out), "--workers", "1", "--quiet",
                 "--no-figures"]) == 0
    summ = json.loads((out / "summary.json").read_text())
    for key in ("ERR", "AICc", "n", "m", "parameters", "evaluations", "wall_s"):
        assert key in summ
    assert summ["n"] == 3 and summ["m"] == 1
    assert summ["parameters"]["eta"] == pytest.approx(0.8, rel=0.1)
    assert summ["stages"][0]["ERR_at_paper_parameters"] < 1e-9
    run = load_config(out / "best_parameters.toml")
    assert run.R0 == pytest.approx(40.0) and run.parameters.eta == summ["parameters"]["eta"]
    assert (out / "evaluations_fit.csv").read_text().count("\n") == summ["evaluations"] + 1
    # second run: everything comes from the cache
    assert main(["fit", str(cfg), "--out", str(out), "--workers", "1", "--quiet",
                 "--no-figures"]) == 0
    summ2 = json.loads((out / "summary.json").read_text())
    assert summ2["simulated"] == 0 and summ2["ERR"] == summ["ERR"]


def test_fit_figures_are_written(tmp_path):
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2)
    times = np.array([0.0, 2.0, 4.0])
    s = sp.simulate(p, Free(), 40.0, 4.0, t_eval=times, options=FAST, output_interval=None)
    csv = tmp_path / "mine.csv"
    csv.write_text("t,value\n" + "".join(f"{t},{2 * r}\n" for t, r in
                                          zip(times, s.radius_at(times), strict=True)))
    summ = run_fit(load_fit_config(_user_config(tmp_path, csv)), tmp_path / "o", workers=1,
                   progress=False, check_default_solver=False)
    assert (tmp_path / "o" / "fit_fit.png").stat().st_size > 1000
    assert summ["stages"][0]["near_optimal_count"] >= 1


def test_fit_config_errors(tmp_path):
    base = {"stage": [{"name": "a", "parameters": {"eta": {"low": 0.1, "high": 1.0}},
                       "curves": [{"dataset": "helmlinger1997-fig1a", "condition": "free"}]}],
            "fixed": {"k": 1.0, "gamma_c": 1.0, "L": 50.0}}
    load_fit_config(base)
    bad = json.loads(json.dumps(base))
    bad["modle"] = "x"
    with pytest.raises(ConfigError, match="did you mean 'model'"):
        load_fit_config(bad)
    bad = json.loads(json.dumps(base))
    bad["stage"][0]["curves"][0]["load"] = {"kind": "gel", "c_H": "c_H_x"}
    cfg = load_fit_config(bad)
    from spheroid.calibration.fit import stage_problem
    with pytest.raises(ConfigError, match="'c_H_x' is neither free nor fixed"):
        stage_problem(cfg, cfg.stages[0], {})
    bad = json.loads(json.dumps(base))
    bad["stage"][0]["curves"][0]["condition"] = "gel-2%"
    with pytest.raises(ConfigError, match="no condition 'gel-2%'"):
        load_fit_config(bad)
    bad = json.loads(json.dumps(base))
    bad["stage"][0]["parameters"]["eta"] = {"low": 0.0, "high": 1.0}
    with pytest.raises(ConfigError, match="log scale needs low > 0"):
        load_fit_config(bad)


@pytest.mark.parametrize("name", ["gel-incompressible", "gel-compressible",
                                  "release-incompressible", "release-compressible",
                                  "pressure-incompressible", "pressure-compressible"])
def test_bundled_paper_configs_parse(name):
    assert name in paper_fit_names()
    from spheroid.calibration.config import paper_fit_path
    cfg = load_fit_config(paper_fit_path(name))
    raw = tomllib.loads(paper_fit_path(name).read_text())
    n = sum(t.curve.n for t in cfg.stages[0].targets)
    if name.startswith("gel"):
        assert n == 28
    if name.startswith("pressure"):
        assert n == 44
    assert ("K" in {p.name for s in cfg.stages for p in s.free} or "K" in cfg.fixed) == \
        name.endswith("-compressible")
    assert "parameters" in raw["paper"]


@pytest.mark.parametrize("name", ["gel-incompressible", "gel-compressible",
                                  "release-incompressible", "release-compressible",
                                  "pressure-incompressible", "pressure-compressible"])
def test_bundled_paper_fit_runs_on_the_compiled_path(name, monkeypatch):
    """Every simulation a bundled fit evaluates goes through the compiled time loop."""
    import importlib

    from spheroid.calibration.config import paper_fit_path
    from spheroid.calibration.fit import stage_problem

    cfg = load_fit_config(paper_fit_path(name))
    ref = tomllib.loads(paper_fit_path(name).read_text())["paper"]["parameters"]
    used = []
    real = importlib.import_module("spheroid.radial.solvers.stepping").integrate

    def recording(model, *args, **kwargs):
        res = real(model, *args, **kwargs)
        used.append((model.name, res.backend))
        return res

    # the one time loop, as simulate() and the solvers' batch entry call it
    for module in ("spheroid.radial.simulate", "spheroid.radial.solvers.stepping"):
        monkeypatch.setattr(importlib.import_module(module), "integrate", recording)
    problem = stage_problem(cfg, cfg.stages[0], {})
    x = [ref.get(p.name, 0.5 * (p.low + p.high)) for p in problem.free]
    rec = evaluate_point(problem, x)
    assert rec["status"] == "success", rec["message"]
    model = "compressible" if name.endswith("-compressible") else "incompressible"
    assert len(used) >= len(problem.targets) and set(used) == {(model, "numba")}


def test_multistart_least_squares_recovers_exact_parameters():
    """Noise-free synthetic data: the trust-region search from a distant start lands on
    the true (eta, gamma_c) to 1e-4 relative."""
    from spheroid.calibration.search import multistart_search

    p = sp.Parameters(eta=0.9, k=2.5, gamma_c=0.6, D=65.0**2)
    times = np.array([0.0, 2.0, 4.0, 7.0, 10.0])
    c = _synthetic(p, Free(), 40.0, times, name="free")
    prob = _problem([(c, LoadSpec("free"))],
                    [FreeParameter("eta", 0.1, 5.0), FreeParameter("gamma_c", 0.1, 5.0)],
                    {k: v for k, v in TRUE.items() if k not in ("eta", "gamma_c")})
    with Evaluator(prob, None, workers=1) as ev:
        res = multistart_search(ev, starts=0, init=[[0.5, 1.5]], max_nfev=15,
                                polish=False)
    assert res["x"][0] == pytest.approx(0.9, rel=1e-4)
    assert res["x"][1] == pytest.approx(0.6, rel=1e-4)
    assert res["evaluations"] < 15 * 3 + 2


@pytest.mark.slow
@pytest.mark.parametrize("name, paper_err", [("gel-incompressible", 0.8318),
                                             ("pressure-incompressible", 0.4977)])
def test_paper_fit_reaches_table3(tmp_path, name, paper_err):
    """The bundled paper fits, run as a user would, are no worse than Table 3 by > 5 %.

    ~1 min each with the numba backend, much longer with numpy only."""
    from spheroid.cli import main

    out = tmp_path / name
    assert main(["fit", "--paper", name, "--out", str(out), "--quiet", "--no-figures"]) == 0
    summ = json.loads((out / "summary.json").read_text())
    assert summ["ERR"] <= 1.05 * paper_err
    assert summ["n"] == (28 if name.startswith("gel") else 44)
    if name.startswith("gel"):
        assert summ["parameters"]["beta"] < 0.05  # the paper's beta = 0
