"""Bayesian calibration: noise models, priors, settings, sampler, resume, Dask, outputs,
recovery of known parameters from synthetic data (``spheroid infer``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import spheroid as sp
from spheroid import ConfigError
from spheroid.calibration import (
    FitProblem,
    FreeParameter,
    LoadSpec,
    NoiseModel,
    Prior,
    Target,
    inference_settings,
    model_prior,
    noise_prior,
    run_inference,
)
from spheroid.calibration.config import load_fit_config
from spheroid.calibration.likelihood import half_widths
from spheroid.calibration.sampler import LogPosterior
from spheroid.calibration.search import Evaluator
from spheroid.io.data import Curve
from spheroid.model.loads import Free, Gel, Pressure

emcee = pytest.importorskip("emcee")
az = pytest.importorskip("arviz")

LOG2PI = math.log(2 * math.pi)
FAST = sp.SolverOptions(N=12, dt_max=0.25)
TRUTH = {"k": 2.5, "c_H": 0.5}
FIXED = {"eta": 0.8, "gamma_c": 0.8, "L": 65.0, "beta": 0.0}


# --------------------------------------------------------------------------- likelihood
R_DATA = np.array([10.0, 20.0])
R_MODEL = np.array([11.0, 18.0])          # relative residuals +0.1, -0.1


def test_gaussian_hand_example():
    nm = NoiseModel("gaussian", R_DATA)
    assert nm.parameter_names == ["sigma"]
    # r/sigma = +-1: each point -1/2 log 2pi - log 0.1 - 1/2 - log R_i
    expect = [-0.5 * LOG2PI - math.log(0.1) - 0.5 - math.log(R) for R in R_DATA]
    assert nm.pointwise(R_MODEL, [0.1]) == pytest.approx(expect, rel=1e-14)
    assert nm.loglike(R_MODEL, [0.1]) == pytest.approx(sum(expect), rel=1e-14)


def test_laplace_hand_example_and_its_maximum_is_the_err_minimum():
    nm = NoiseModel("laplace", R_DATA)
    expect = [-math.log(0.2) - 1.0 - math.log(R) for R in R_DATA]
    assert nm.pointwise(R_MODEL, [0.1]) == pytest.approx(expect, rel=1e-14)
    # maximum over sigma at sigma = ERR/n, value -n log(2 ERR/n) - n - sum log R_i:
    # a monotone decreasing function of ERR, so the likelihood maximum is the ERR minimum
    err = 0.2
    sig = np.linspace(0.02, 0.3, 2801)
    ll = [nm.loglike(R_MODEL, [s]) for s in sig]
    assert sig[int(np.argmax(ll))] == pytest.approx(err / 2, abs=1e-4)
    assert max(ll) == pytest.approx(-2 * math.log(2 * err / 2) - 2 - np.log(R_DATA).sum(),
                                    abs=1e-7)


def test_student_t_hand_example():
    nm = NoiseModel("student_t", R_DATA, nu=4.0)
    # nu = 4, z = 1: lgamma(5/2) - lgamma(2) - 1/2 log(4 pi) - log sigma - 5/2 log(1 + 1/4)
    lg = math.log(0.75 * math.sqrt(math.pi))
    expect = [lg - 0.5 * math.log(4 * math.pi) - math.log(0.1) - 2.5 * math.log(1.25)
              - math.log(R) for R in R_DATA]
    assert nm.pointwise(R_MODEL, [0.1]) == pytest.approx(expect, rel=1e-13)
    sampled = NoiseModel("student_t", R_DATA, nu="sampled")
    assert sampled.parameter_names == ["sigma", "nu"]
    assert sampled.loglike(R_MODEL, [0.1, 4.0]) == pytest.approx(sum(expect), rel=1e-13)


def test_error_bars_hand_example_and_missing_bars():
    c1 = Curve("a", "a", [0.0], [10.0], R_lower=[9.0], R_upper=[13.0])     # s = 2
    c2 = Curve("b", "b", [0.0], [20.0], R_lower=[20.0], R_upper=[20.0])    # no bar
    hw = half_widths([c1, c2])
    nm = NoiseModel("error_bars", R_DATA, hw)
    assert list(nm.has_bar) == [True, False]
    assert nm.parameter_names == ["sigma"]          # for the point without a bar
    e1 = -0.5 * LOG2PI - math.log(2.0) - 0.5 * (1.0 / 2.0) ** 2
    e2 = -0.5 * LOG2PI - math.log(0.1) - 0.5 - math.log(20.0)
    assert nm.pointwise(R_MODEL, [0.1]) == pytest.approx([e1, e2], rel=1e-14)
    # common inflation factor lambda = 2: s = 4
    nm2 = NoiseModel("error_bars", R_DATA[:1], hw[:1], inflation="sampled")
    assert nm2.parameter_names == ["inflation"]
    assert nm2.pointwise(R_MODEL[:1], [2.0])[0] == pytest.approx(
        -0.5 * LOG2PI - math.log(4.0) - 0.5 / 16, rel=1e-14)
    with pytest.raises(ConfigError, match="none of the data points has an error bar"):
        NoiseModel("error_bars", R_DATA, np.full(2, np.nan))


def test_failed_simulation_is_minus_infinity():
    nm = NoiseModel("gaussian", R_DATA)
    assert nm.loglike(None, [0.1]) == -math.inf
    assert nm.loglike([np.nan, 18.0], [0.1]) == -math.inf


# --------------------------------------------------------------------------- priors
def _integral(prior: Prior) -> float:
    from scipy.integrate import quad

    lo, hi = prior.u_bounds
    return quad(lambda u: math.exp(prior.logpdf(u)), lo, hi, limit=200)[0]


def test_default_priors_are_uniform_on_the_stated_scale():
    log = model_prior(FreeParameter("eta", 0.1, 10.0), {})
    assert log.log and log.u_bounds == pytest.approx((-1.0, 1.0))
    # flat in log10: density 1/2 per decade-unit; on the value 1/(theta ln 100)
    assert log.logpdf(0.3) == pytest.approx(math.log(0.5))
    assert log.logpdf_value(2.0) == pytest.approx(-math.log(2.0 * math.log(100.0)))
    assert log.logpdf(1.0001) == -math.inf and log.logpdf(-1.0001) == -math.inf
    lin = model_prior(FreeParameter("beta", 0.0, 0.5, scale="linear"), {})
    assert not lin.log and lin.logpdf(0.25) == pytest.approx(math.log(2.0))
    assert lin.logpdf(0.6) == -math.inf
    rng = np.random.default_rng(0)
    draws = 10 ** log.sample_u(rng, 20000)
    assert draws.min() >= 0.1 and draws.max() <= 10.0
    assert np.mean(draws < 1.0) == pytest.approx(0.5, abs=0.015)   # median = sqrt(lo hi)
    sig = noise_prior("sigma", {})
    assert (sig.low, sig.high, sig.log) == (1e-3, 1.0, True)
    for p in (log, lin, sig):
        assert _integral(p) == pytest.approx(1.0, rel=1e-6)


def test_prior_overrides_normal_lognormal_uniform():
    k = FreeParameter("k", 0.3, 30.0)                     # sampled in log10
    pn = model_prior(k, {"k": {"dist": "normal", "mu": 2.5, "sigma": 0.5}})
    # density on k is the truncated normal; in u = log10 k times k ln 10
    from scipy.stats import norm

    z = norm.cdf((30 - 2.5) / 0.5) - norm.cdf((0.3 - 2.5) / 0.5)
    expect = norm.logpdf(3.0, 2.5, 0.5) - math.log(z) + math.log(3.0 * math.log(10))
    assert pn.logpdf(math.log10(3.0)) == pytest.approx(expect, rel=1e-10)
    pl = model_prior(k, {"k": {"dist": "lognormal", "median": 2.5, "sigma": 0.3}})
    pu = model_prior(FreeParameter("L", 10.0, 300.0, scale="linear"),
                     {"L": {"dist": "uniform", "low": 30.0, "high": 120.0}})
    assert pu.logpdf(20.0) == -math.inf and pu.logpdf(50.0) == pytest.approx(-math.log(90))
    for p in (pn, pl, pu):
        assert _integral(p) == pytest.approx(1.0, rel=1e-6)
    d = pl.sample_u(np.random.default_rng(1), 20000)
    assert np.median(10 ** d) == pytest.approx(2.5, rel=0.02)
    with pytest.raises(ConfigError, match="needs mu"):
        model_prior(k, {"k": {"dist": "normal", "sigma": 1.0}})
    with pytest.raises(ConfigError, match="dist must be one of"):
        model_prior(k, {"k": {"dist": "cauchy"}})


def test_settings_are_validated():
    s = inference_settings({"noise": "laplace", "budget": {"evaluations": 100}})
    assert s.noise == "laplace" and s.max_evaluations == 100
    with pytest.raises(ConfigError, match="noise must be one of"):
        inference_settings({"noise": "poisson"})
    with pytest.raises(ConfigError, match="walkrs"):
        inference_settings({"walkrs": 10})
    with pytest.raises(ConfigError, match=r"unknown key in \[inference\] budget 'steps'"):
        inference_settings({"budget": {"steps": 10}})


def test_moves_default_to_differential_evolution_and_keep_stretch():
    from spheroid.calibration.sampler import _moves

    assert inference_settings({}).moves == "de"
    assert inference_settings({"moves": "stretch"}).moves == "stretch"
    with pytest.raises(ConfigError, match="moves must be one of"):
        inference_settings({"moves": "snooker"})
    de = _moves(emcee, "de")
    assert [type(m).__name__ for m, _ in de] == ["DEMove", "DESnookerMove"]
    assert [w for _, w in de] == [0.8, 0.2]
    assert type(_moves(emcee, "stretch")).__name__ == "StretchMove"


def test_missing_optional_dependency_says_how_to_install(monkeypatch):
    import sys

    from spheroid.calibration.sampler import import_emcee

    monkeypatch.setitem(sys.modules, "emcee", None)
    with pytest.raises(ConfigError, match=r"pip install 'spheroid\[infer\]'"):
        import_emcee()


# --------------------------------------------------------------------------- helpers
def _curve(load, R0, times, name, noise=0.02, seed=0, bars=True):
    s = sp.simulate(sp.Parameters(eta=0.8, k=TRUTH["k"], gamma_c=0.8, D=65.0 ** 2), load,
                    R0, float(times[-1]), t_eval=times, options=FAST, output_interval=None)
    rng = np.random.default_rng(seed)
    R = s.radius_at(times) * (1 + noise * rng.standard_normal(times.size))
    R[0] = R0
    kw = {"R_lower": R * (1 - noise), "R_upper": R * (1 + noise)} if bars else {}
    return Curve(name, name, times, R, **kw)


def _write_csv(path, c: Curve) -> None:
    with open(path, "w") as fh:
        fh.write("t,R,lower,upper\n")
        for row in zip(c.t, c.R, c.R_lower, c.R_upper, strict=True):
            fh.write(",".join(f"{v:.10g}" for v in row) + "\n")


def _config(tmp_path, seed=0, inference=None, noise_level=0.02):
    times = np.array([0.0, 2.0, 4.0, 6.0])
    free = _curve(Free(), 50.0, times, "free", noise_level, seed)
    gel = _curve(Gel(TRUTH["c_H"]), 50.0, times, "gel", noise_level, seed + 1000)
    _write_csv(tmp_path / "free.csv", free)
    _write_csv(tmp_path / "gel.csv", gel)
    inf = {"noise": "error_bars", "walkers": 12, "check_every": 20, "tau_factor": 10.0,
           "init": "prior", "seed": seed}
    inf.update(inference or {})
    return {"model": "incompressible", "solver": {"N": 12, "dt_max": 0.25},
            "fixed": FIXED,
            "stage": [{"name": "fit",
                       "parameters": {"k": {"low": 0.5, "high": 10.0},
                                      "c_H": {"low": 0.05, "high": 5.0}},
                       "search": {"method": "de", "maxiter": 4, "popsize": 4},
                       "curves": [{"file": str(tmp_path / "free.csv"), "condition": "free"},
                                  {"file": str(tmp_path / "gel.csv"), "condition": "gel",
                                   "load": {"kind": "gel", "c_H": "c_H"}}]}],
            "inference": inf}


# --------------------------------------------------------------------------- sampler
def test_vanished_or_failed_points_have_zero_posterior_and_do_not_crash():
    c = _curve(Pressure(0.3), 50.0, np.array([0.0, 4.0, 10.0]), "p")
    prob = FitProblem("incompressible", [Target(c, LoadSpec("pressure", {"P_ext": "P"}))],
                      [FreeParameter("P", 0.01, 5.0)], dict(FIXED, k=TRUTH["k"]),
                      options=FAST)
    nm = NoiseModel("gaussian", c.R)
    priors = [model_prior(prob.free[0], {}), noise_prior("sigma", {})]
    with Evaluator(prob, None, workers=1) as ev:
        lp = LogPosterior(ev, nm, priors)
        # P_ext = 4 > k/2 = 1.25: the tumour vanishes; P = 6 is outside the prior
        out = lp(np.array([[math.log10(0.3), -1.5], [math.log10(4.0), -1.5],
                           [math.log10(6.0), -1.5]]))
        recs = lp.evaluate(np.array([[math.log10(4.0), -1.5]]))
    assert np.isfinite(out[0]) and out[1] == -math.inf and out[2] == -math.inf
    assert recs[0]["status"] == "vanished"
    assert lp.n_failed == 1 and lp.n_calls == 3


class _Gaussian:
    """A standard normal log-density in 2-D (the sampler's analytic test case)."""

    ndim = 2

    def __call__(self, U):
        return -0.5 * np.sum(np.atleast_2d(U) ** 2, axis=1)


@pytest.mark.parametrize("moves", ["de", "stretch"])
def test_convergence_rule_on_an_analytic_posterior(tmp_path, moves):
    from spheroid.calibration.sampler import run_emcee

    rng = np.random.default_rng(0)
    run = run_emcee(_Gaussian(), lambda: 0.1 * rng.standard_normal((16, 2)), walkers=16,
                    seed=0, checkpoint=tmp_path / "g.npz", meta={}, check_every=50,
                    progress=False, moves=moves)
    assert run.converged, run.reason
    n = run.chain.shape[0]
    tau = emcee.autocorr.integrated_time(run.chain, tol=0)
    assert n >= 50 * np.max(tau) and n % 50 == 0
    d = run.draws().reshape(-1, 2)
    # N(0, 1): mean 0 and standard deviation 1 within the Monte Carlo error
    assert np.abs(d.mean(axis=0)).max() < 0.15
    assert np.std(d, axis=0) == pytest.approx([1.0, 1.0], abs=0.12)
    assert run.discard >= 2 * np.max(run.tau) - 1 and run.thin >= 1


def _chain(path):
    with np.load(path) as z:
        return z["chain"]


def test_interrupted_run_resumes_to_the_same_chain(tmp_path, monkeypatch):
    inf = {"check_every": 10, "budget": {"evaluations": 12 * 31}}
    cfg = load_fit_config(_config(tmp_path, inference=inf))
    ref = run_inference(cfg, tmp_path / "ref", workers=1, progress=False, figures=False)
    assert ref["converged"] is False and "budget" in ref["convergence"]
    assert ref["steps"] == 30
    calls = {"n": 0}
    orig = LogPosterior.__call__

    def interrupting(self, U):
        calls["n"] += 1
        if calls["n"] == 37:          # in the middle of the second chunk of 10 steps
            raise KeyboardInterrupt
        return orig(self, U)

    monkeypatch.setattr(LogPosterior, "__call__", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run_inference(cfg, tmp_path / "cut", workers=1, progress=False, figures=False)
    assert not (tmp_path / "cut" / "summary.json").exists()
    assert 0 < _chain(tmp_path / "cut" / "checkpoint.npz").shape[0] < 30
    monkeypatch.setattr(LogPosterior, "__call__", orig)
    res = run_inference(cfg, tmp_path / "cut", workers=1, progress=False, figures=False)
    assert res["resumed_from_step"] > 0
    np.testing.assert_array_equal(_chain(tmp_path / "cut" / "checkpoint.npz"),
                                  _chain(tmp_path / "ref" / "checkpoint.npz"))
    assert res["parameters"] == ref["parameters"]
    # a different configuration refuses to resume from this checkpoint
    other = load_fit_config(_config(tmp_path, inference=dict(inf, seed=5)))
    with pytest.raises(ConfigError, match="different configuration"):
        run_inference(other, tmp_path / "cut", workers=1, progress=False, figures=False)


def test_ctrl_c_in_the_likelihood_is_one_line_and_loses_at_most_a_step(tmp_path,
                                                                      monkeypatch, capfd):
    """A Ctrl-C inside the log-posterior: no emcee parameter dump, no traceback, one
    line and exit 130 from the command line; with the wall-time checkpoint (here every
    step) the chain is kept up to the interrupted step, and the rerun says where it
    resumed and ends on the uninterrupted chain."""
    import spheroid.calibration.sampler as sampler_module
    from spheroid.cli import main
    from spheroid.io.config import to_toml

    inf = {"check_every": 10, "budget": {"evaluations": 12 * 31}}
    raw = _config(tmp_path, inference=inf)
    cfg = load_fit_config(raw)
    ref = run_inference(cfg, tmp_path / "ref", workers=1, progress=False, figures=False)
    monkeypatch.setattr(sampler_module, "CHECKPOINT_SECONDS", 0.0)
    calls = {"n": 0}
    orig = LogPosterior.__call__

    def interrupting(self, U):
        calls["n"] += 1
        if calls["n"] == 37:
            raise KeyboardInterrupt
        return orig(self, U)

    monkeypatch.setattr(LogPosterior, "__call__", interrupting)
    toml = tmp_path / "infer.toml"
    toml.write_text(to_toml(raw))
    capfd.readouterr()
    rc = main(["infer", str(toml), "--out", str(tmp_path / "cut"), "--workers", "1",
               "--quiet", "--no-figures"])
    out, err = capfd.readouterr()
    assert rc == 130 and "emcee" not in out + err and "Traceback" not in out + err
    assert err.strip().splitlines() == [
        f"spheroid infer: interrupted; the finished work is kept in "
        f"{str(tmp_path / 'cut')!r}; run the same command again to resume"]
    steps = _chain(tmp_path / "cut" / "checkpoint.npz").shape[0]
    assert 10 < steps < 20   # saved by wall time, past the last check at step 10
    monkeypatch.setattr(LogPosterior, "__call__", orig)
    rc = main(["infer", str(toml), "--out", str(tmp_path / "cut"), "--workers", "1",
               "--quiet", "--no-figures"])
    out, err = capfd.readouterr()
    assert rc in (0, 3) and f"resumed from step {steps}" in err
    assert "corner.png" not in out and "posterior.nc, summary.json" in out
    np.testing.assert_array_equal(_chain(tmp_path / "cut" / "checkpoint.npz"),
                                  _chain(tmp_path / "ref" / "checkpoint.npz"))
    got = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert got["steps"] == ref["steps"] and got["resumed_from_step"] == steps


def test_one_worker_runs_serially_in_this_process(tmp_path, monkeypatch):
    """workers = 1 starts no worker processes: the sampler's half-ensemble chunking must
    not make the evaluator start a pool of its own."""
    import spheroid.sweeps as sweeps

    def no_pool(*args, **kwargs):
        raise AssertionError(f"a process pool was started: Mapper{args} {kwargs}")

    monkeypatch.setattr(sweeps, "Mapper", no_pool)
    inf = {"check_every": 5, "budget": {"evaluations": 12 * 6}}
    cfg = load_fit_config(_config(tmp_path, inference=inf))
    res = run_inference(cfg, tmp_path / "one", workers=1, progress=False, figures=False)
    assert res["steps"] == 5 and res["evaluations"] >= 12 * 5


def test_dask_run_is_identical_to_serial(tmp_path):
    pytest.importorskip("distributed")
    from spheroid.sweeps import Mapper

    inf = {"check_every": 5, "budget": {"evaluations": 12 * 11}}
    cfg = load_fit_config(_config(tmp_path, inference=inf))
    serial = run_inference(cfg, tmp_path / "serial", workers=1, progress=False,
                           figures=False)
    with Mapper("dask", workers=1) as m:
        dask = run_inference(cfg, tmp_path / "dask", executor=m, workers=2, progress=False,
                             figures=False)
    np.testing.assert_array_equal(_chain(tmp_path / "dask" / "checkpoint.npz"),
                                  _chain(tmp_path / "serial" / "checkpoint.npz"))
    assert dask["parameters"] == serial["parameters"]


# --------------------------------------------------------------------------- as a user
def test_cli_recovers_known_parameters_and_writes_readable_outputs(tmp_path, capsys):
    import tomllib

    import xarray as xr

    from spheroid.cli import main
    from spheroid.io.config import to_toml

    cfg = _config(tmp_path, seed=3)
    text = to_toml(cfg)
    assert tomllib.loads(text)["inference"]["noise"] == "error_bars"
    (tmp_path / "syn.toml").write_text(text)
    code = main(["infer", str(tmp_path / "syn.toml"), "--out", str(tmp_path / "out"),
                 "--workers", "1", "--quiet", "--profile"])
    assert code == 0, capsys.readouterr()
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["converged"] is True
    for name, true in TRUTH.items():
        d = s["parameters"][name]
        assert d["q025"] < true < d["q975"], (name, d)
        assert set(d) >= {"mean", "median", "q005", "q025", "q05", "q95", "q975", "q995",
                          "r_hat", "ess_bulk", "identifiability"}
        # profile likelihoods (--profile): both parameters are identifiable here
        assert d["identifiability"]["classification"] == "identifiable", (name, d)
    for key in ("model", "growth_law", "n_data", "n_params", "ERR_best", "AICc",
                "elpd_loo", "elpd_loo_se", "log_evidence", "converged", "sampler",
                "n_samples", "evaluations", "wall_s", "tau"):
        assert key in s, key
    assert s["n_data"] == 8 and s["n_params"] == 2 and math.isfinite(s["elpd_loo"])
    path = tmp_path / "out" / "posterior.nc"
    idata = az.from_netcdf(str(path))
    for group in ("posterior", "sample_stats", "log_likelihood", "posterior_predictive",
                  "observed_data"):
        assert group in idata.groups(), group
    post = xr.open_dataset(path, group="posterior")
    assert post["k"].dims == ("chain", "draw") and post.sizes["chain"] == 12
    assert float(post["k"].median()) == pytest.approx(s["parameters"]["k"]["median"])
    assert post.attrs["noise"] == "error_bars" and post.attrs["converged"] == 1
    obs = xr.open_dataset(path, group="observed_data")
    assert obs["R"].sizes["obs"] == 8 and list(obs["condition"].values[:1]) == ["free"]
    pp = xr.open_dataset(path, group="posterior_predictive")
    assert pp["R_model_dense"].dims == ("chain", "draw", "curve", "dense")
    assert json.loads((tmp_path / "out" / "profile.json").read_text())["parameters"]
    for fig in ("corner.png", "predictive.png", "profile.png"):
        assert (tmp_path / "out" / fig).stat().st_size > 1000
    assert not list(tmp_path.glob(".out.*"))     # no temporary folder left behind
    # the comparison table of finished runs (same data): a run against itself
    capsys.readouterr()
    assert main(["infer", "--compare", str(tmp_path / "out"), str(tmp_path / "out")]) == 0
    assert "elpd" in capsys.readouterr().out


@pytest.mark.slow
def test_calibration_90pc_intervals_cover_the_truth(tmp_path):
    """Over 20 synthetic datasets the 90 % intervals cover the truth in 80-98 % of the
    (dataset, parameter) pairs."""
    hits, pairs = 0, 0
    for seed in range(20):
        d = tmp_path / f"d{seed}"
        d.mkdir()
        cfg = load_fit_config(_config(d, seed=100 + seed,
                                      inference={"tau_factor": 20.0, "noise": "gaussian"}))
        s = run_inference(cfg, d / "out", workers=1, progress=False, figures=False)
        assert s["converged"]
        for name, true in TRUTH.items():
            p = s["parameters"][name]
            hits += p["q05"] < true < p["q95"]
            pairs += 1
    assert 0.80 <= hits / pairs <= 0.98, hits / pairs


def test_cli_says_when_the_budget_ran_out_before_convergence(tmp_path, capsys):
    from spheroid.cli import main
    from spheroid.cli.infer import NOT_CONVERGED_EXIT
    from spheroid.io.config import to_toml

    cfg = _config(tmp_path, inference={"check_every": 5, "budget": {"evaluations": 12 * 6}})
    (tmp_path / "short.toml").write_text(to_toml(cfg))
    code = main(["infer", str(tmp_path / "short.toml"), "--out", str(tmp_path / "out"),
                 "--workers", "1", "--quiet", "--no-figures"])
    err = capsys.readouterr().err
    assert code == NOT_CONVERGED_EXIT == 3
    assert "did not converge" in err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["converged"] is False


def test_a_growth_law_is_inferred_like_the_paper_law(tmp_path):
    """[growth] in an infer config: the law's own parameter is sampled and recovered."""
    from spheroid.calibration import run_inference

    times = np.array([0.0, 2.0, 4.0, 6.0])
    g0 = 0.05
    rng = np.random.default_rng(5)
    R = 50.0 * np.exp(g0 * times) * (1 + 0.02 * rng.standard_normal(times.size))
    R[0] = 50.0
    _write_csv(tmp_path / "free.csv", Curve("free", "free", times, R,
                                            R_lower=R * 0.98, R_upper=R * 1.02))
    raw = {"model": "incompressible", "solver": {"N": 12, "dt_max": 0.25},
           "fixed": {**FIXED, "k": 2.5},  # the law ignores k; a fit still states it
           "growth": {"law": "garcia2017", "g_sigma": 0.0},
           "stage": [{"name": "fit", "parameters": {"g0": {"low": 0.005, "high": 0.2}},
                      "search": {"method": "de", "maxiter": 4, "popsize": 4},
                      "curves": [{"file": str(tmp_path / "free.csv"), "condition": "free"}]}],
           "inference": {"noise": "error_bars", "walkers": 8, "check_every": 20,
                         "tau_factor": 10.0, "seed": 1}}
    s = run_inference(load_fit_config(raw), tmp_path / "out", workers=1, progress=False,
                      figures=False)
    assert s["growth_law"] == "garcia2017" and s["converged"] is True
    d = s["parameters"]["g0"]
    assert d["q005"] < g0 < d["q995"] and d["q995"] - d["q005"] < 0.02
