"""Fitting and inference on several observables: configuration, one simulation per
condition, replicates, per-observable residuals and noise scales, outputs, and the
information that structure data add (synthetic data from an independent discretisation)."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.calibration import problem as problem_module
from spheroid.calibration.config import load_fit_config
from spheroid.calibration.fit import run_fit, stage_problem
from spheroid.calibration.likelihood import NoiseModel
from spheroid.calibration.problem import FitProblem, FreeParameter, LoadSpec, Target, evaluate_point
from spheroid.core.errors import ConfigError
from spheroid.io.data.structure import Observations
from spheroid.model.observables import get_observable
from spheroid.radial.solvers.options import SolverOptions

TRUTH = dict(eta=0.5, k=3.0, gamma_c=0.8, L=60.0, c_i=0.5, c_n=0.25)
R0S = {"a": 100.0, "b": 180.0}


@functools.lru_cache(maxsize=4)
def _truth_solution(R0, times):
    """The truth by an independent discretisation: the NumPy reference loop, N = 100,
    dt_max = 0.01 (the fits use the compiled loop, N = 40, dt_max = 0.05)."""
    p = sp.Parameters(eta=TRUTH["eta"], k=TRUTH["k"], gamma_c=TRUTH["gamma_c"],
                      D=TRUTH["L"] ** 2)
    return sp.simulate(p, sp.Free(), R0, float(max(times)),
                       options=SolverOptions(N=100, dt_max=0.01, backend="numpy"),
                       t_eval=np.unique(np.concatenate([[0.0], np.asarray(times)])))


def _synthetic(seed=1, reps_R=3, reps_S=15, sd=0.03):
    """Radius daily (3 spheroids a day, 3 % relative noise); inhibited and necrotic
    fractions at 7 days (15 sections a day, absolute noise 0.03) — the design of the
    983b confocal data."""
    rng = np.random.default_rng(seed)
    tR = np.arange(1.0, 16.0)
    tS = np.array([3.0, 4, 5, 7, 10, 12, 14])
    out = []
    for cond, R0 in R0S.items():
        sol = _truth_solution(R0, tuple(np.concatenate([tR, tS]).tolist()))
        R = get_observable("radius").evaluate(sol, tR)
        t = np.repeat(tR, reps_R)
        out.append(Observations(f"{cond}/radius", cond, "radius", t,
                                np.repeat(R, reps_R) * (1 + sd * rng.standard_normal(t.size))))
        for name in ("inhibited_fraction", "necrotic_fraction"):
            v = get_observable(name).evaluate(sol, tS, TRUTH)
            t = np.repeat(tS, reps_S)
            y = np.clip(np.repeat(v, reps_S) + sd * rng.standard_normal(t.size), 0.0, 1.0)
            out.append(Observations(f"{cond}/{name}", cond, name, t, y))
    return out


def _problem(data, structure: bool) -> FitProblem:
    names = ["eta", "k", "gamma_c", "L"] + (["c_i", "c_n"] if structure else [])
    free = [FreeParameter(n, 0.01, 0.99, scale="linear") if n in ("c_i", "c_n")
            else FreeParameter(n, TRUTH[n] / 10, TRUTH[n] * 10) for n in names]
    targets = [Target(o, LoadSpec("free"), R0S[o.condition], observable=o.observable,
                      t_start=0.0) for o in data if structure or o.observable == "radius"]
    return FitProblem("incompressible", targets, free, {"beta": 0.0}, objective="profiled",
                      options=SolverOptions(N=40, dt_max=0.05))


def test_curves_of_one_condition_share_one_simulation(monkeypatch):
    data = _synthetic()
    pr = _problem(data, structure=True)
    calls = []
    real = problem_module.run_point

    def counting(spec, **kw):
        calls.append(spec.R0)
        return real(spec, **kw)

    monkeypatch.setattr(problem_module, "run_point", counting)
    x = [TRUTH[n] for n in pr.names]
    rec = evaluate_point(pr, x)
    assert rec["status"] == "success"
    assert sorted(calls) == [100.0, 180.0]          # six curves, two simulations
    # one model value per distinct time, expanded to every replicate
    assert [len(r) for r in rec["R"]] == [15, 7, 7, 15, 7, 7]
    m = pr.model_values(rec)
    assert m.shape == (pr.n,) and pr.n == 2 * (45 + 2 * 105)
    # the values are those of the observable on a direct simulation (other saved times,
    # hence other step sizes near them: agreement to the time-discretisation error)
    sol = sp.simulate(pr.tumour_parameters(pr.values(x)), sp.Free(), 100.0, 15.0,
                      options=pr.options, t_eval=np.arange(0.0, 16.0))
    phi = get_observable("inhibited_fraction").evaluate(sol, [3.0, 4, 5, 7, 10, 12, 14],
                                                        TRUTH)
    np.testing.assert_allclose(rec["R"][1], phi, rtol=0, atol=2e-4)
    # residuals: relative for R, absolute for the fractions; one sigma each in m2ll
    r_phi = m[pr.point_observables == "inhibited_fraction"] - \
        pr.data_values[pr.point_observables == "inhibited_fraction"]
    assert np.isfinite(rec["m2ll"]) and rec["objective"] == pytest.approx(0.5 * rec["m2ll"])
    assert rec["ERR"] > np.sum(np.abs(r_phi))


def _direct_record(pr: FitProblem, x) -> tuple[list, list, float]:
    """The model values and the profiled objective of ``x`` the plain way: per condition
    one public ``simulate`` with every field saved at the same times as the fit's
    simulation, each observable evaluated separately at the data and at the dense times,
    and −log L written out from its formula."""
    values = pr.values(x)
    params = pr.tumour_parameters(values)
    by_condition: dict[float, list[int]] = {}
    for i, t in enumerate(pr.targets):
        by_condition.setdefault(t.initial_radius_value(values), []).append(i)
    at, dense = [None] * len(pr.targets), [None] * len(pr.targets)
    for R0, idx in by_condition.items():
        ts = [pr.targets[i] for i in idx]
        t_eval = np.unique(np.concatenate([t.t_sim_unique for t in ts]
                                          + [t.dense_times() for t in ts]))
        sol = sp.simulate(params, sp.Free(), R0, float(t_eval[-1]), options=pr.options,
                          t_eval=t_eval)
        for i, t in zip(idx, ts, strict=True):
            if t.observable == "radius":
                at[i] = np.interp(t.t_sim_unique, sol.trace_t, sol.trace_R)
                dense[i] = np.interp(t.dense_times(), sol.trace_t, sol.trace_R)
            else:
                obs, p = get_observable(t.observable), t.observation_values(values)
                at[i] = obs.evaluate(sol, t.t_sim_unique, p)
                dense[i] = obs.evaluate(sol, t.dense_times(), p)
    m = np.concatenate([a[t.inverse] for a, t in zip(at, pr.targets, strict=True)])
    d = pr.data_values
    with np.errstate(divide="ignore", invalid="ignore"):  # d = 0 only where absolute
        r = np.where(pr.point_relative, (m - d) / d, m - d)
    obj = 0.0
    for name in pr.observables:
        rg = r[pr.point_observables == name]
        obj += 0.5 * rg.size * (math.log(2 * math.pi * np.sum(rg ** 2) / rg.size) + 1)
    return at, dense, obj


def test_objective_equals_the_plain_evaluation_to_1e12():
    """The fit's evaluation (one simulation per condition, fields computed once, when
    read; each observable evaluated once for data and dense times; integer σ groups)
    gives the objective, model values and dense curves of the plain evaluation to 1e-12."""
    pr = _problem(_synthetic(), structure=True)
    for x in ([TRUTH[n] for n in pr.names],
              [TRUTH[n] * (1.3 if n in ("k", "L") else 0.9) for n in pr.names]):
        rec = evaluate_point(pr, x)
        at, dense, obj = _direct_record(pr, x)
        assert rec["status"] == "success"
        assert rec["objective"] == pytest.approx(obj, rel=1e-12, abs=0)
        for got, want in zip(rec["R"], at, strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
        for got, want in zip(rec["R_dense"], dense, strict=True):
            np.testing.assert_allclose(got, np.round(want, 6), rtol=0, atol=1e-12)


def test_fields_are_computed_only_when_read(monkeypatch):
    """A radius-only fit never computes the saved fields; a structure fit computes them
    once per simulation; a pickled Solution carries them as a plain dict."""
    import pickle

    from spheroid.radial.solvers.fast import FastIncompressibleModel

    calls = []
    real = FastIncompressibleModel.output_fields_batch

    def counting(self, y_out, load_out):
        calls.append(len(y_out))
        return real(self, y_out, load_out)

    monkeypatch.setattr(FastIncompressibleModel, "output_fields_batch", counting)
    data = _synthetic()
    for structure, n_calls in ((False, 0), (True, 2)):
        calls.clear()
        pr = _problem(data, structure=structure)
        assert evaluate_point(pr, [TRUTH[n] for n in pr.names])["status"] == "success"
        assert len(calls) == n_calls
    sol = sp.simulate(pr.tumour_parameters(TRUTH), sp.Free(), 100.0, 2.0,
                      t_eval=[0.0, 1.0, 2.0])
    calls.clear()
    copy = pickle.loads(pickle.dumps(sol))
    assert len(calls) == 1 and isinstance(copy.fields, dict)
    np.testing.assert_array_equal(copy.fields["c"], sol.fields["c"])
    assert len(calls) == 1                     # computed once, kept


def test_threshold_order_violation_is_an_invalid_point():
    pr = _problem(_synthetic(), structure=True)
    rec = evaluate_point(pr, [TRUTH[n] if n != "c_n" else 0.7 for n in pr.names])
    assert rec["status"] == "invalid" and "c_n = 0.7 must be below" in rec["message"]
    assert math.isinf(rec["objective"])


def test_noise_model_has_one_scale_per_observable_and_absolute_fraction_residuals():
    y = np.array([100.0, 110.0, 0.5, 0.0])
    obs = np.array(["radius", "radius", "inhibited_fraction", "inhibited_fraction"])
    rel = np.array([True, True, False, False])
    nm = NoiseModel("gaussian", y, observables=obs, relative=rel)
    assert nm.parameter_names == ["sigma", "sigma_inhibited_fraction"]
    m = np.array([103.0, 110.0, 0.45, 0.1])
    ll = nm.pointwise(m, [0.05, 0.1])
    z = np.array([0.03 / 0.05, 0.0, -0.05 / 0.1, 0.1 / 0.1])
    expect = -0.5 * math.log(2 * math.pi) - 0.5 * z ** 2 - np.log([0.05, 0.05, 0.1, 0.1])
    expect[:2] -= np.log(y[:2])                     # density of R in 1/um
    np.testing.assert_allclose(ll, expect, rtol=1e-13)
    rep = nm.replicate(m, [0.05, 0.1], np.random.default_rng(0))
    assert rep.shape == (4,)
    # one observable only: exactly the radius model of before
    old = NoiseModel("laplace", y[:2])
    assert old.parameter_names == ["sigma"]


def _fisher_width99(pr) -> dict[str, float]:
    """99 % interval widths (on each parameter's search scale, log10 or linear) of the
    linearised posterior at the truth: (JᵀJ)⁻¹ of the noise-scaled residuals."""
    x0 = np.array([TRUTH[n] for n in pr.names])
    u0 = np.array([f.to_unit(v) for f, v in zip(pr.free, x0, strict=True)])
    rel = pr.point_relative

    def resid(u):
        x = [f.from_unit(v) for f, v in zip(pr.free, u, strict=True)]
        m = pr.model_values(evaluate_point(pr, x))
        d = pr.data_values
        return np.where(rel, (m - d) / np.where(rel, d, 1.0), m - d) / 0.03

    r0 = resid(u0)
    h = 1e-4
    J = np.column_stack([(resid(u0 + h * e) - r0) / h for e in np.eye(len(u0))])
    sd = np.sqrt(np.diag(np.linalg.inv(J.T @ J)))
    return dict(zip(pr.names, 2 * 2.5758 * sd, strict=True))


def test_structure_narrows_the_diffusion_length_at_least_threefold():
    """Synthetic data of the 983b design (made by the NumPy loop at N = 100): with the
    fractions the 99 % interval of L shrinks >= 3x and every tumour parameter's >= 2x
    (linearised posterior at the truth; the sampled posterior is in the slow test)."""
    data = _synthetic()
    w_R = _fisher_width99(_problem(data, structure=False))
    w_S = _fisher_width99(_problem(data, structure=True))
    ratio = {n: w_R[n] / w_S[n] for n in w_R}
    assert ratio["L"] >= 3.0, ratio
    assert all(v >= 2.0 for v in ratio.values()), ratio
    assert w_S["c_i"] < 0.1 and w_S["c_n"] < 0.1


LONG_HEADER = "time,observable,value,condition,replicate\n"


def _long_csv(tmp_path, data) -> str:
    lines = [LONG_HEADER]
    for o in data:
        for k, (t, v) in enumerate(zip(o.t, o.values, strict=True)):
            lines.append(f"{t:g},{o.observable},{v:.6g},{o.condition},s{k % 15}\n")
    lines.append("0.5,radius,0,a,x\n")        # a row that must be dropped and reported
    p = tmp_path / "synthetic.csv"
    p.write_text("".join(lines))
    return p.name


def _config(tmp_path, data, *, structure=True, search=None) -> dict:
    fname = _long_csv(tmp_path, data)
    curves = []
    for cond in R0S:
        curves.append({"file": fname, "format": "long", "condition": cond,
                       "R0": f"R0_{cond}", "t_start": 0.0})
        if structure:
            for obs in ("inhibited_fraction", "necrotic_fraction"):
                curves.append({"file": fname, "format": "long", "condition": cond,
                               "observable": obs, "R0": f"R0_{cond}", "t_start": 0.0})
    params = {"eta": {"low": 0.05, "high": 5.0}, "k": {"low": 0.3, "high": 30.0},
              "gamma_c": {"low": 0.08, "high": 8.0}, "L": {"low": 6.0, "high": 600.0}}
    if structure:
        params.update(c_i={"low": 0.2, "high": 0.9, "scale": "linear"},
                      c_n={"low": 0.01, "high": 0.4, "scale": "linear"})
    fixed = {"beta": 0.0, "R0_a": 100.0, "R0_b": 180.0}
    return {"name": "synthetic", "model": "incompressible", "objective": "profiled",
            "solver": {"N": 24, "dt_max": 0.1}, "fixed": fixed,
            "stage": [{"name": "joint", "parameters": params, "curves": curves,
                       "search": search or {"method": "grid", "points": 1}}]}


def test_config_reads_long_format_structure_and_reports_dropped_rows(tmp_path):
    raw = _config(tmp_path, _synthetic())
    cfg = load_fit_config(_write_toml(tmp_path, raw))   # file paths relative to the TOML
    pr = stage_problem(cfg, cfg.stages[0], {})
    assert pr.observables == ["radius", "inhibited_fraction", "necrotic_fraction"]
    assert "R0_a" in pr.fixed and "c_i" in pr.names
    (rep,) = cfg.data_report
    assert rep["rows_dropped"][0]["reason"] == "radius = 0 (no spheroid detected)"
    assert rep["rows_dropped"][0]["count"] == 1


def _write_toml(tmp_path, raw) -> str:
    from spheroid.io.config import to_toml

    p = tmp_path / "fit.toml"
    p.write_text(to_toml(raw))
    return str(p)


@pytest.mark.parametrize("change, match", [
    ({"observable": "inhibited_fraction", "R0": None}, "give its initial radius R0"),
    ({"observable": "necrotic_fraction", "observation": {"c_x": 0.1}},
     "has no parameter 'c_x'"),
    ({"observable": "necrotic_fractoin"}, "'necrotic_fractoin' is unknown.*did you mean"),
])
def test_config_errors_of_structure_curves(tmp_path, change, match):
    raw = _config(tmp_path, _synthetic(reps_S=2))
    curve = raw["stage"][0]["curves"][1]
    for k, v in change.items():
        if v is None:
            curve.pop(k, None)
        else:
            curve[k] = v
    with pytest.raises(ConfigError, match=match):
        load_fit_config(_write_toml(tmp_path, raw))


def test_observable_on_a_growth_curve_is_refused():
    raw = {"model": "incompressible", "fixed": {"beta": 0.0, "k": 1.0, "gamma_c": 1.0,
                                                 "L": 60.0},
           "stage": [{"parameters": {"eta": {"low": 0.1, "high": 1.0}},
                      "curves": [{"dataset": "helmlinger1997-fig1a", "condition": "free",
                                  "observable": "inhibited_fraction"}]}]}
    with pytest.raises(ConfigError, match="needs structure data"):
        load_fit_config(raw)


def test_fit_writes_every_observable(tmp_path):
    cfg = load_fit_config(_write_toml(tmp_path, _config(tmp_path, _synthetic(reps_S=3))))
    s = run_fit(cfg, tmp_path / "out", workers=1, progress=False,
                check_default_solver=False)
    assert s["observables"] == ["radius", "inhibited_fraction", "necrotic_fraction"]
    assert s["data_rows_dropped"][0]["rows_dropped"][0]["count"] == 1
    curves = s["stages"][0]["curves"]
    assert {c.get("observable", "radius") for c in curves} == set(s["observables"])
    saved = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert saved["observables"] == s["observables"]
    assert (tmp_path / "out" / "fit_joint.png").stat().st_size > 10_000


@pytest.mark.slow
def test_synthetic_posterior_recovers_the_truth_and_structure_narrows_L(tmp_path):
    """Sampled posteriors (emcee) of the synthetic 983b-design data, R only and
    R + phi + eta: converged, the truth inside every 99 % interval, and the 99 % interval
    of L (log10) >= 3x narrower with the structure."""
    from spheroid.calibration import run_inference

    data = _synthetic()
    widths = {}
    for structure in (False, True):
        raw = _config(tmp_path, data, structure=structure,
                      search={"method": "multistart", "starts": 0,
                              "init": [{n: v for n, v in TRUTH.items()}], "max_nfev": 20})
        raw["inference"] = {"noise": "gaussian", "init": "fit", "seed": 1,
                            "check_every": 100, "budget": {"wall_s": 1500}}
        cfg = load_fit_config(_write_toml(tmp_path, raw))
        s = run_inference(cfg, tmp_path / f"post{int(structure)}", workers=2,
                          progress=False, figures=structure)
        assert s["converged"], s["convergence"]
        for name, p in s["parameters"].items():
            if name in TRUTH:
                assert p["q005"] <= TRUTH[name] <= p["q995"], (name, p)
        L = s["parameters"]["L"]
        widths[structure] = math.log10(L["q995"]) - math.log10(L["q005"])
    assert widths[False] >= 3.0 * widths[True], widths


def test_nested_likelihood_expands_replicates_like_the_emcee_posterior():
    """Nested sampling and emcee see one likelihood: the model values at every data point
    (replicates expanded), so on replicated structure data their log-likelihoods at one
    point agree (the nested one concatenated the distinct times only)."""
    from spheroid.calibration.nested import StageLogLikelihood
    from spheroid.calibration.priors import Prior
    from spheroid.calibration.problem import evaluate_point

    pr = _problem(_synthetic(reps_R=2, reps_S=3), structure=True)
    noise = NoiseModel("gaussian", pr.data_values, observables=pr.point_observables,
                       relative=pr.point_relative)
    x = [TRUTH[n] for n in pr.names]
    sig = [0.03] * len(noise.parameter_names)
    priors = [Prior(n, "scale", 0.0, 100.0, False) for n in pr.names + noise.parameter_names]
    ll = StageLogLikelihood(pr, noise, priors, pr.m)([*x, *sig])
    Rm = pr.model_values(evaluate_point(pr, x))
    assert Rm.size == pr.data_values.size > sum(len(r) for r in evaluate_point(pr, x)["R"])
    assert ll == pytest.approx(noise.loglike(Rm, sig), rel=1e-12)


def test_a_second_cell_line_fits_with_only_the_file_names_changed(tmp_path):
    """A cell line the package has not seen (synthetic SYN7, tests/data/browning_syn, in
    the Browning format) loads and fits with the bundled 983b structure configuration:
    only each curve's ``dataset = ...`` replaced by ``file = ..., format = "browning"``,
    as the configuration's header says; the command is the same."""
    import shutil
    from pathlib import Path

    from spheroid.calibration.config import paper_fit_path
    from spheroid.cli import main

    fixture = Path(__file__).parent / "data" / "browning_syn"
    for f in ("incucyte_SYN7.csv", "confocal_SYN7.csv"):
        shutil.copy(fixture / f, tmp_path / f)
    text = paper_fit_path("browning983b-structure-paper").read_text(encoding="utf-8")
    for which in ("incucyte", "confocal"):
        old = f'dataset = "browning2021-983b-{which}"'
        assert old in text
        text = text.replace(old, f'file = "{which}_SYN7.csv"\nformat = "browning"')
    cfg = tmp_path / "syn7-structure-paper.toml"
    cfg.write_text(text, encoding="utf-8")
    out = tmp_path / "fit-syn7"
    assert main(["fit", str(cfg), "--out", str(out), "--maxiter", "1", "--workers", "1",
                 "--no-figures", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["observables"] == ["radius", "inhibited_fraction", "necrotic_fraction"]
    assert summary["n"] == 4 * 15 * 3 + 2 * 3 * 4 * 4      # every spheroid a data point
    dropped = json.dumps(summary["data_rows_dropped"])
    assert "day < 2" in dropped and "12" in dropped      # the forming aggregates, reported
    assert math.isfinite(summary["ERR"]) and set(summary["parameters"]) >= {"c_i", "c_n"}


def test_checkpoint_loads_are_those_of_protocol_load_at():
    """The loop's per-checkpoint loads (computed for all checkpoints at once) are those
    of Protocol.load_at, also with switches on and between output times."""
    from spheroid.model.loads import Gel, Pressure, Protocol
    from spheroid.radial.solvers.stepping import _loop_inputs

    gel = Gel(c_H=2.0, R_ref=100.0)
    prot = Protocol(((0.0, sp.Free()), (1.5, Pressure(P_ext=0.1)), (3.0, gel),
                     (4.25, sp.Free()))).resolve(100.0)
    t_out = np.array([0.0, 0.5, 1.5, 2.0, 3.7, 4.25, 5.0, 6.0])
    cp, out_set, loads, _, _, _, seg, out, is_out = _loop_inputs(prot, t_out)
    index = {id(ld): j for j, ld in enumerate(loads)}
    assert list(cp) == sorted(set(t_out) | {3.0})
    for k, tk in enumerate(cp):
        assert out[k] == index[id(prot.load_at(float(tk)))]
        assert seg[k] == (index[id(prot.load_at(float(cp[k - 1])))] if k else 0)
        assert is_out[k] == (float(tk) in out_set)


def test_inference_with_beta_noise_for_the_fractions(tmp_path):
    """``noise_by_observable``: the fractions get a Beta precision instead of a sigma,
    the summary says which noise each observable has, and the replicated fractions stay
    in [0, 1] (a short, unconverged run: the plumbing, not the posterior)."""
    import xarray as xr

    from spheroid.calibration import run_inference

    data = _synthetic(reps_R=1, reps_S=4)
    raw = _config(tmp_path, data, structure=True,
                  search={"method": "multistart", "starts": 0,
                          "init": [{n: v for n, v in TRUTH.items()}], "max_nfev": 5})
    raw["inference"] = {"noise_by_observable": {"inhibited_fraction": "beta",
                                                "necrotic_fraction": "beta"},
                        "seed": 1, "check_every": 2, "max_draws": 8,
                        "walkers": 32, "budget": {"evaluations": 400}}
    cfg = load_fit_config(_write_toml(tmp_path, raw))
    s = run_inference(cfg, tmp_path / "post", workers=1, progress=False, figures=False)
    assert {"kappa_inhibited_fraction", "kappa_necrotic_fraction", "sigma"} <= \
        set(s["parameters"])
    assert not any(n.startswith("sigma_") for n in s["parameters"])
    noise = {o["observable"]: (o["noise"], o["noise_scale"]) for o in s["observables"]}
    assert noise["necrotic_fraction"] == ("beta", "kappa_necrotic_fraction")
    assert noise["radius"] == ("gaussian", "sigma")
    with xr.open_dataset(tmp_path / "post" / "posterior.nc", group="posterior_predictive") \
            as pp:
        obs = pp["observable"].values if "observable" in pp.coords else None
        rep = pp["R"].values
    frac = np.isin(obs, ["inhibited_fraction", "necrotic_fraction"]) if obs is not None \
        else slice(None)
    assert np.all((rep[..., frac] >= 0) & (rep[..., frac] <= 1))
