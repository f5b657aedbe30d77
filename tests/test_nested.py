"""Nested sampling (``[inference] sampler = "nested"``): the evidence of an analytic case,
the prior transform, the end-to-end run with log Z in summary.json and Bayes factors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.stats import norm

from spheroid.calibration import Prior, inference_settings
from spheroid.calibration.compare import compare_runs

dynesty = pytest.importorskip("dynesty")
pytest.importorskip("arviz")


def test_prior_transform_is_the_inverse_cdf_of_every_prior():
    """CDF(ppf_u(q)) = q, the CDF integrated numerically from the prior's own density in
    the sampling coordinate (so transform and density cannot disagree)."""
    q = np.linspace(0.01, 0.99, 25)
    cases = [Prior("a", "scale", 0.1, 10.0, True), Prior("b", "scale", -1.0, 3.0, False),
             Prior("c", "uniform", 1.0, 100.0, True),
             Prior("d", "loguniform", 0.01, 1.0, False),
             Prior("e", "normal", 0.0, 5.0, False, {"mu": 1.0, "sigma": 1.0}),
             Prior("f", "lognormal", 0.1, 10.0, True, {"median": 1.0, "sigma": 0.5})]
    for p in cases:
        lo, hi = p.u_bounds
        grid = lo + (hi - lo) * np.linspace(0.0, 1.0, 1201) ** 2   # dense near lo

        dens = np.exp([p.logpdf(g) for g in grid])
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1])
                                               * np.diff(grid))])
        assert cdf[-1] == pytest.approx(1.0, abs=2e-3), p.name
        u = p.ppf_u(q)
        assert np.allclose(np.interp(u, grid, cdf), q, atol=2e-3), p.name


def test_evidence_of_a_gaussian_likelihood_under_a_uniform_prior():
    """Z = prod_j (Phi((b_j - m_j)/s) - Phi((a_j - m_j)/s)) / (b_j - a_j) for a normalised
    Gaussian likelihood N(u; m, s^2 I) and a prior uniform on the box [a, b] (in the
    sampling coordinate: linear for one parameter, log10 for the other)."""
    from spheroid.calibration.nested import run_nested_sampling

    priors = [Prior("x", "scale", -2.0, 3.0, False), Prior("y", "scale", 0.1, 100.0, True)]
    m = np.array([0.5, 1.9])         # y's mode sits near its upper bound: truncated mass
    s = 0.3

    def loglike(u):
        u = np.asarray(u)
        return float(-0.5 * np.sum((u - m) ** 2) / s ** 2 - math.log(2 * math.pi * s * s))

    run = run_nested_sampling(loglike, priors, nlive=300, dlogz=0.05, seed=1,
                              progress=False)
    exact = 0.0
    for p, mj in zip(priors, m, strict=True):
        a, b = p.u_bounds
        exact += math.log((norm.cdf((b - mj) / s) - norm.cdf((a - mj) / s)) / (b - a))
    assert run.converged, run.reason
    assert 0.01 < run.log_evidence_err < 0.3
    assert abs(run.log_evidence - exact) < 3 * run.log_evidence_err, (run.log_evidence, exact)
    # a wrong normalisation (e.g. a prior not normalised) would be off by log(5) or more
    assert abs(run.log_evidence - exact) < 0.5
    # the equal-weight draws are the posterior: mean and spread of x
    x = run.draws_u[:, 0]
    assert abs(np.mean(x) - m[0]) < 0.05 and abs(np.std(x) - s) < 0.05


def test_settings_accept_nested_and_refuse_bad_values():
    from spheroid import ConfigError

    st = inference_settings({"sampler": "nested", "nlive": 100, "dlogz": 0.5,
                             "nested_sample": "rslice"})
    assert (st.sampler, st.nlive, st.dlogz, st.nested_sample) == ("nested", 100, 0.5,
                                                                 "rslice")
    with pytest.raises(ConfigError, match="nlive"):
        inference_settings({"sampler": "nested", "nlive": 3})
    with pytest.raises(ConfigError, match="nested_sample"):
        inference_settings({"nested_sample": "hmc"})
    with pytest.raises(ConfigError, match="sampler"):
        inference_settings({"sampler": "multinest"})


def test_nested_run_writes_the_evidence_resumes_and_feeds_bayes_factors(tmp_path, capsys):
    from test_inference import TRUTH, _config

    from spheroid.cli import main
    from spheroid.io.config import to_toml

    cfg = _config(tmp_path, seed=3, inference={"sampler": "nested", "nlive": 40,
                                                "max_draws": 40, "nested_sample": "unif",
                                                "dlogz": 0.5})
    (tmp_path / "a.toml").write_text(to_toml(cfg))
    code = main(["infer", str(tmp_path / "a.toml"), "--out", str(tmp_path / "a"),
                 "--workers", "1", "--quiet"])
    assert code == 0, capsys.readouterr()
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["sampler"] == "nested" and s["converged"] is True
    assert math.isfinite(s["log_evidence"]) and 0 < s["log_evidence_err"] < 1
    for name, true in TRUTH.items():
        d = s["parameters"][name]
        assert d["q005"] < true < d["q995"], (name, d)
    # the same command again: read back from the finished state, same evidence
    assert main(["infer", str(tmp_path / "a.toml"), "--out", str(tmp_path / "a"),
                 "--workers", "1", "--quiet", "--no-figures"]) == 0
    s2 = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s2["log_evidence"] == s["log_evidence"] and s2["evaluations"] == s["evaluations"]
    # Bayes factor next to dAICc and d elpd: a made-up second run 2 nats worse
    other = dict(s, log_evidence=s["log_evidence"] - 2.0, log_evidence_err=0.1)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "summary.json").write_text(json.dumps(other))
    rows = compare_runs([tmp_path / "a", tmp_path / "b"])
    assert rows[1]["d_log_evidence"] == pytest.approx(-2.0)
    assert rows[1]["bayes_factor"] == pytest.approx(math.exp(-2.0))
    assert rows[1]["d_log_evidence_err"] == pytest.approx(
        math.hypot(s2["log_evidence_err"], 0.1))
    assert rows[0]["bayes_factor"] == 1.0
    for key in ("dAICc", "d_elpd"):
        assert rows[1][key] is not None
