"""Every growth law in the solvers: closed forms, every supported load on both paths,
refusals, the energy budget along runs, and a user law through ``spheroid run``."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import spheroid as sp
from spheroid.cli import main
from spheroid.core.errors import ParameterError
from spheroid.model.growth import SHIPPED_LAWS, growth_law
from spheroid.radial.solvers.options import SolverOptions

INC = sp.parameter_set("table1-incompressible").parameters
COMP = sp.parameter_set("table1-compressible").parameters
LOADS = {"free": sp.Free(), "gel": sp.Gel(0.32), "pressure": sp.Pressure(0.3)}


def _sim(law, params, load, R0, T, model, backend, N=30, t_eval=None, **opts):
    par = INC if model == "incompressible" else COMP
    return sp.simulate(par, load, R0, T, model=model, growth=law, growth_parameters=params,
                       options=SolverOptions(N=N, backend=backend, **opts),
                       t_eval=t_eval, output_interval=None if t_eval is not None else 1.0)


# law, parameters, load, exact R(t)/R(0) as a function of t -- constant-rate closed forms.
# Compressible: only loads that keep J_e uniform and constant (free, constant pressure);
# a gel changes its traction as R changes, so J_e (and the volume J_e J_g) drifts.
CLOSED = [
    ("garcia2017", {"g0": 0.05, "g_sigma": 0.0}, "free", lambda t: np.exp(0.05 * t)),
    ("garcia2017", {"g0": 0.05, "g_sigma": 0.7}, "free", lambda t: np.exp(0.05 * t)),
    ("greenspan", {"lambda_M": 0.0, "lambda_A": 0.12, "lambda_N": 0.0}, "pressure",
     lambda t: np.exp(-0.04 * t)),
    ("yan2021", {"lambda_p": 0.0, "lambda_A": 0.12}, "gel", lambda t: np.exp(-0.04 * t)),
    ("yan2021", {"lambda_p": 0.0, "lambda_A": 0.12}, "pressure",
     lambda t: np.exp(-0.04 * t)),
    ("araujo2004", {"q0": 0.0, "h0": 0.12}, "free", lambda t: np.exp(-0.04 * t)),
]
CLOSED_CASES = [pytest.param(*c, m, marks=() if c[0] == "garcia2017" and
                             m == "incompressible" else pytest.mark.slow)
                for c in CLOSED for m in ("incompressible", "compressible")
                if not (m == "compressible" and c[2] == "gel")]


@pytest.mark.parametrize("law, params, load, exact, model", CLOSED_CASES)
def test_constant_rate_gives_exponential_volume(law, params, load, exact, model):
    """A constant γ gives V(t) = V(0) e^{γt}, R(t) = R(0) e^{γt/3} (to 1e-3). (Slow cases:
    the first run of a law compiles its kernels, ~20-50 s per law and model.)"""
    t = np.linspace(0.0, 10.0, 11)
    s = _sim(law, params, LOADS[load], 75.0, 10.0, model, "auto", t_eval=t)
    assert s.status == "success", s.message
    R = s.radius_at(t)
    np.testing.assert_allclose(R / R[0], exact(t), rtol=1e-3)


@pytest.mark.slow
def test_budday2015_under_pressure_closed_form():
    """Uniform compression K(J_e − 1) = −P: dJ_g/dt = −G_w P/K, R = R(0)(1 − G_w P t/K)^⅓."""
    G_w, P = 2.0, 0.3
    t = np.linspace(0.0, 5.0, 6)
    s = _sim("budday2015", {"G_w": G_w}, sp.Pressure(P), 75.0, 5.0, "compressible", "auto",
             t_eval=t)
    assert s.status == "success", s.message
    R = s.radius_at(t)
    np.testing.assert_allclose(R / R[0], (1.0 - G_w * P * t / COMP.K) ** (1.0 / 3.0),
                               rtol=1e-3)


def test_budday2015_is_refused_for_the_incompressible_model():
    with pytest.raises(ParameterError, match="J_e - 1"):
        _sim("budday2015", {}, sp.Free(), 75.0, 1.0, "incompressible", "auto")


CASES = [(law, model, load) for law in SHIPPED_LAWS for model in growth_law(law).models
         for load in LOADS]


@pytest.mark.slow
@pytest.mark.parametrize("law, model, load", CASES)
def test_every_law_runs_on_every_load_and_both_paths_agree(law, model, load):
    """Default parameters, a short run: success on the compiled and the reference path,
    the same R(t) to 1e-9 relative."""
    t = np.linspace(0.0, 2.0, 5)
    # the compressible model's two paths are those of the damped scheme
    runs = [_sim(law, {}, LOADS[load], 75.0, 2.0, model, backend, N=20, t_eval=t,
                 dt_max=0.05, mechanics="damped") for backend in ("numba", "numpy")]
    for s in runs:
        assert s.status == "success", (law, model, load, s.message)
    fast, ref = (s.radius_at(t) for s in runs)
    np.testing.assert_allclose(fast, ref, rtol=1e-9)


# parameters under which a non-dissipative law visibly creates energy: the defaults for
# garcia2017 (grows where the bracket is negative) and budday2015 (shrinks under pressure
# where it is positive); apoptosis only for the nutrient laws (a nutrient-rich tumour,
# bracket > 0, that shrinks)
BUDGET_PARAMS = {"paper": {}, "garcia2017": {}, "budday2015": {},
                 "araujo2004": {"q0": 0.0, "h0": 0.12}, "yan2021": {"lambda_p": 0.0},
                 "greenspan": {"lambda_M": 0.0, "lambda_N": 0.0}}


@pytest.mark.slow
@pytest.mark.parametrize("law", SHIPPED_LAWS)
def test_energy_budget_along_a_run_shows_where_non_dissipative_laws_fail(law):
    """The identity residual is small for every law (it is kinematics); energy created by
    growth (Q_generating > 0) appears for, and only for, the non-dissipative laws."""
    model = growth_law(law).models[-1]  # compressible where allowed
    s = _sim(law, BUDGET_PARAMS[law], sp.Pressure(0.3), 75.0, 2.0, model, "auto", N=40,
             diagnostics=True)
    assert s.status == "success", s.message
    d = s.diagnostics
    assert np.all(np.abs(d["energy_residual_rel"][1:]) < 5e-2)
    scale = np.max(np.abs(d["Q"])) + 1e-300
    if growth_law(law).dissipative:
        assert np.all(d["Q_generating"] <= 1e-12 * scale)
    else:
        assert np.max(d["Q_generating"]) > 1e-6 * scale, law
        i = int(np.argmax(d["Q_generating"]))
        assert 0.0 <= d["xi_Q_generating"][i] <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize("law", ["paper", "garcia2017", "yan2021"])
def test_energy_identity_converges_at_second_order_per_law(law):
    res = []
    for N in (20, 40, 80):
        s = _sim(law, {}, sp.Gel(0.32), 50.0, 2.0, "compressible", "auto", N=N,
                 diagnostics=True)
        s_out = s.diagnostics["energy_residual_rel"][-1]
        res.append(abs(s_out))
    orders = np.log2(np.array(res[:-1]) / np.array(res[1:]))
    assert np.all(orders > 1.7), (res, orders)


CONFIG = """
model = "{model}"
parameter_set = "table1-{model}"
[initial]
R0 = 75.0
[load]
kind = "{load}"
{load_key}
[time]
t_end = 10.0
output_interval = 1.0
[solver]
N = 30
{solver}
[growth]
{growth}
"""


def _run_cli(tmp_path, growth, model="incompressible", load="free", load_key="", name="o",
             solver="", extra=()):
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(CONFIG.format(model=model, load=load, load_key=load_key, growth=growth,
                                 solver=solver))
    out = tmp_path / name
    code = main(["run", str(cfg), "--out", str(out), "--quiet", *extra])
    return code, out


def test_spheroid_run_garcia_free_growth_is_exponential(tmp_path):
    code, out = _run_cli(tmp_path, 'law = "garcia2017"\ng0 = 0.05\ng_sigma = 0')
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["growth_law"] == "garcia2017"
    assert summary["growth_parameters"] == {"g0": 0.05, "g_sigma": 0.0}
    assert set(summary["ignored_parameters"]) == {"eta", "k", "beta", "gamma_c", "D"}
    data = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1)
    t, R = data[:, 0], data[:, 1]
    np.testing.assert_allclose(R, 75.0 * np.exp(0.05 * t), rtol=1e-3)


def test_user_law_runs_through_spheroid_run(tmp_path, monkeypatch, capsys):
    (tmp_path / "user_law_mod.py").write_text(
        "from spheroid.model.growth import GrowthLaw, LawParameter\n"
        "def rates(c, J_e, J_g, fe_r, fe_theta, srr, stt, p, rho, xi, R, tumour, theta):\n"
        "    g = theta[0] + 0.0 * c\n"
        "    return g, 0.0 * g, 0.0 * g\n"
        "LAW = GrowthLaw(name='user-constant', rates=rates, uses=(),\n"
        "                reads_nutrient=False,\n"
        "                parameters=(LawParameter('g', '1/day', 'rate', 0.1, (0.0, 1.0)),))\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("SPHEROID_ALLOW_IMPORT", raising=False)
    # a configuration does not run code unless that is allowed: refused, nothing imported
    code, out = _run_cli(tmp_path, 'law = "user_law_mod:LAW"\ng = 0.09',
                         solver='backend = "numpy"')
    err = capsys.readouterr().err
    assert code == 2 and "--allow-import" in err and "Traceback" not in err
    assert "user_law_mod" not in sys.modules and not out.exists()
    # the reference path: a throwaway law is not worth compiling in the default suite
    code, out = _run_cli(tmp_path, 'law = "user_law_mod:LAW"\ng = 0.09',
                         solver='backend = "numpy"', extra=["--allow-import"])
    assert code == 0
    assert "imported growth law 'LAW' from module 'user_law_mod'" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["growth_law"] == "user_law_mod:LAW" and summary["status"] == "success"
    data = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 1], 75.0 * np.exp(0.03 * data[:, 0]), rtol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("law", SHIPPED_LAWS)
@pytest.mark.parametrize("load, key", [("free", ""), ("gel", "c_H = 0.32"),
                                       ("pressure", "P_ext = 0.3")])
def test_each_law_with_defaults_through_the_cli(tmp_path, capsys, law, load, key):
    """Status success where the law applies; exit 2 with the reason (no traceback)
    where it does not (budday2015, incompressible)."""
    code, out = _run_cli(tmp_path, f'law = "{law}"', load=load, load_key=key)
    if "incompressible" in growth_law(law).models:
        assert code == 0, capsys.readouterr().err
        assert json.loads((out / "summary.json").read_text())["status"] == "success"
    else:
        assert code == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and "compressible" in err
        code, out = _run_cli(tmp_path, f'law = "{law}"', model="compressible", load=load,
                             load_key=key, name="c")
        assert code == 0
        assert json.loads((out / "summary.json").read_text())["status"] == "success"


def test_a_sweep_varies_the_configured_laws_parameters(tmp_path):
    """A sweep config's [growth] law is the task's law and its parameters are sweepable."""
    from spheroid.sweeps import SimulationTask

    cfg = tmp_path / "s.toml"
    cfg.write_text(CONFIG.format(model="incompressible", load="free", load_key="",
                                 solver="", growth='law = "garcia2017"\ng_sigma = 0.0')
                   + "[sweep]\ndesign = \"list\"\n[sweep.parameters]\ng0 = [0.02, 0.06]\n")
    task = SimulationTask.from_config(cfg, names=("g0",))
    assert task.growth == "garcia2017"
    t = task.time
    for g0 in (0.02, 0.06):
        out = task({"g0": g0})
        assert out["status"] == "success"
        np.testing.assert_allclose(out["R"], 75.0 * np.exp(g0 * t), rtol=1e-3)
