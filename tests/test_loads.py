"""Loads as plug-ins: the declaration, the shipped elastic capsule and its thin-shell
limit, and a load defined outside the package run through `spheroid run` and
`spheroid fit` by its import path."""

from __future__ import annotations

import json
import math
import sys
import textwrap

import numpy as np
import pytest

import spheroid as sp
from spheroid.cli import main
from spheroid.core.errors import ParameterError
from spheroid.model.constitutive import capsule_traction, capsule_traction_thin
from spheroid.model.loads import (
    LoadParameter,
    LoadPlugin,
    Protocol,
    load_kinds,
    load_plugin,
    make_load,
    register_load,
)

P = sp.parameter_set("table1-incompressible").parameters


def test_capsule_thin_shell_limit_is_first_order_in_h():
    """F(h)/F_thin(h) - 1 = O(h/R_c) at fixed stretch: the error falls tenfold per
    decade of h (Adkins-Rivlin thick shell against the membrane formula)."""
    R_c, mu = 100.0, 3.0
    for lam in (1.05, 1.3, 2.0):
        errs = [abs(capsule_traction(lam * R_c, mu, R_c, h)
                    / capsule_traction_thin(lam * R_c, mu, R_c, h) - 1.0)
                for h in (1.0, 0.1, 0.01)]
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        assert np.all((ratios > 9.0) & (ratios < 11.0)), (lam, errs)


def test_capsule_load_contact_derivative_and_energy():
    cap = make_load("capsule", mu_c=5.0, R_c=100.0, h=2.0)
    assert cap.kind == "capsule" and cap.mu_c == 5.0
    assert cap.traction(99.0) == 0.0 and cap.traction(100.0) == 0.0
    assert cap.traction(110.0) > 0.0
    d = 1e-4
    assert cap.traction_derivative(110.0) == pytest.approx(
        (cap.traction(110.0 + d) - cap.traction(110.0 - d)) / (2 * d), rel=1e-6)
    # the potential: dPi/dR = 4 pi R^2 F
    dE = (cap.energy(110.0 + 1e-3) - cap.energy(110.0 - 1e-3)) / 2e-3
    assert dE == pytest.approx(4 * math.pi * 110.0**2 * cap.traction(110.0), rel=1e-5)
    assert cap.to_dict() == {"kind": "capsule", "mu_c": 5.0, "R_c": 100.0, "h": 2.0}
    assert "capsule" in load_kinds()


def test_capsule_slows_growth_after_contact_in_both_models():
    cap = make_load("capsule", mu_c=20.0, R_c=150.0, h=5.0)
    for model, par, N in (
            ("incompressible", P, 40),
            ("compressible", sp.parameter_set("table1-compressible").parameters, 16)):
        free = sp.simulate(par, sp.Free(), 100.0, 12.0, model=model, output_interval=1.0,
                           options=sp.SolverOptions(N=N, mechanics="damped"))
        held = sp.simulate(par, cap, 100.0, 12.0, model=model, output_interval=1.0,
                           options=sp.SolverOptions(N=N, mechanics="damped"))
        assert held.ok, held.message
        before = free.R < 149.0
        assert np.allclose(held.R[before], free.R[before], rtol=1e-9)
        assert held.R[-1] < free.R[-1] - 10.0
        assert held.stats["backend"] == "numba"  # the plug-in compiled into the loop


def test_every_load_is_a_plugin_with_parameters():
    """The built-in loads are plug-ins of the same kind as the capsule: the kernels read
    nothing but ``plugin`` and ``theta``."""
    from spheroid.model.loads import CAPSULE, FREE, GEL, PRESSURE, SHIPPED_LOADS, Load

    gel = sp.Gel(0.3).resolve(50.0)
    cases = ((sp.Free(), FREE, ()), (sp.Pressure(2.0), PRESSURE, (2.0,)),
             (gel, GEL, (0.3, 50.0)),
             (make_load("capsule", mu_c=5.0), CAPSULE, (5.0, 100.0, 10.0)))
    for load, plugin, theta in cases:
        assert isinstance(load, Load) and load.plugin is plugin and plugin in SHIPPED_LOADS
        assert tuple(load.theta) == theta
    assert gel.traction(60.0) == pytest.approx(
        0.15 * (5.0 - 50.0 * (50.0**3 + 4 * 60.0**3) / 60.0**4), rel=1e-13)
    assert sp.Pressure(2.0).traction_derivative(60.0) == 0.0


def test_compiled_plugin_load_agrees_with_the_reference_kernels():
    """A user's plug-in, compiled into the incompressible loop's free slot, against the
    NumPy kernels that call it as Python: the same run to round-off."""
    spring = LoadPlugin(
        "test-spring-compiled", traction=_spring,
        parameters=(LoadParameter("kappa", "mu", "spring stiffness", 1.0, (0.0, math.inf)),
                    LoadParameter("R_s", "um", "contact radius", 120.0, (1.0, math.inf))))
    prot = Protocol(((0.0, spring(kappa=2.0, R_s=90.0)), (6.0, sp.Gel(0.2)),
                     (9.0, sp.Free())))
    runs = [sp.simulate(P, prot, 80.0, 12.0, output_interval=3.0,
                        options=sp.SolverOptions(N=24, backend=b)) for b in ("numba", "numpy")]
    assert [r.stats["backend"] for r in runs] == ["numba", "numpy"]
    assert runs[0].ok, runs[0].message
    np.testing.assert_allclose(runs[0].R, runs[1].R, rtol=1e-12)
    np.testing.assert_allclose(runs[0].fields["p"], runs[1].fields["p"], rtol=1e-10,
                               atol=1e-12)
    free = sp.simulate(P, sp.Free(), 80.0, 12.0, output_interval=3.0,
                       options=sp.SolverOptions(N=24))
    assert runs[0].R[2] < free.R[2] - 1.0  # the spring held it


def test_bad_plugin_values_and_names_are_refused():
    with pytest.raises(ParameterError, match="mu_c"):
        make_load("capsule", mu_c=-1.0)
    with pytest.raises(ParameterError, match="no parameter 'radius'"):
        make_load("capsule", radius=3.0)
    with pytest.raises(ParameterError, match="unknown"):
        load_plugin("no-such-load")
    with pytest.raises(ParameterError, match="built-in"):
        LoadPlugin("gel", traction=lambda R, t, th: 0.0)


def test_capsule_is_compiled_into_the_quasi_static_kernels():
    """The same plug-in definition, compiled: the quasi-static run agrees with the damped
    scheme's readable kernels (to their discretisation difference) and the contact
    equilibrium holds to round-off at the end."""
    par = sp.parameter_set("table1-compressible").parameters
    cap = make_load("capsule", mu_c=20.0, R_c=150.0, h=5.0)
    qs = sp.simulate(par, cap, 100.0, 12.0, output_interval=4.0,
                     options=sp.SolverOptions(N=40, mechanics="quasistatic",
                                              diagnostics=True))
    assert qs.ok and qs.stats["backend"] == "numba", qs.message
    ref = sp.simulate(par, cap, 100.0, 12.0, output_interval=4.0,
                      options=sp.SolverOptions(N=40, mechanics="damped"))
    assert np.allclose(qs.R, ref.R, rtol=3e-3), (qs.R, ref.R)
    assert qs.R[-1] > 150.0 and qs.diagnostics["traction_error"][-1] < 1e-9


def _spring(R, t, theta):
    """A linear spring that engages at R_s: F = kappa (R - R_s)/R_s."""
    return theta[0] * (R - theta[1]) / theta[1] if R > theta[1] else 0.0


def test_registered_python_object_runs_in_a_protocol():
    spring = register_load(LoadPlugin(
        "test-spring", traction=_spring,
        parameters=(LoadParameter("kappa", "mu", "spring stiffness", 1.0, (0.0, math.inf)),
                    LoadParameter("R_s", "um", "contact radius", 120.0, (1.0, math.inf)))),
        replace=True)
    prot = Protocol(((0.0, spring(kappa=2.0, R_s=110.0)), (8.0, sp.Free())))
    sol = sp.simulate(P, prot, 100.0, 12.0, options=sp.SolverOptions(N=40))
    assert sol.ok, sol.message
    ref = sp.simulate(P, sp.Free(), 100.0, 12.0, options=sp.SolverOptions(N=40))
    assert sol.R[-1] < ref.R[-1]


USER_MODULE = '''
"""A user's own load, in a file outside the package."""
import math
from spheroid.model.loads import LoadParameter, LoadPlugin


def stiff_ring(R, t, theta):
    # zero until R_s, then a traction growing like (R/R_s)^3 - 1
    if R <= theta[1]:
        return 0.0
    return theta[0] * ((R / theta[1]) ** 3 - 1.0)


RING = LoadPlugin(
    "user-ring", traction=stiff_ring, description="a user's ring",
    parameters=(LoadParameter("kappa", "mu", "ring stiffness", 0.5, (0.0, 50.0), "log"),
                LoadParameter("R_s", "um", "contact radius", 90.0, (1.0, math.inf))))
'''


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    mod = tmp_path / "user_loads_mod.py"
    mod.write_text(USER_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    # no import allowed yet in this process (the policy of spheroid.core.plugins); an allowed
    # import extends the allow list of the process, restored after the test
    monkeypatch.setenv("SPHEROID_ALLOW_IMPORT", "")
    monkeypatch.delitem(sys.modules, "user_loads_mod", raising=False)
    return "user_loads_mod:RING"


def test_user_load_runs_through_spheroid_run(tmp_path, user_module):
    cfg = tmp_path / "run.toml"
    cfg.write_text(textwrap.dedent(f"""
        model = "incompressible"
        [parameters]
        eta = 0.8
        k = 2.5
        gamma_c = 0.8
        D = 4225.0
        [initial]
        R0 = 75.0
        [load]
        kind = "{user_module}"
        kappa = 0.8
        R_s = 90.0
        [time]
        t_end = 10.0
        output_interval = 2.0
        """))
    out = tmp_path / "out"
    # a configuration names Python code: it runs only when that is allowed
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 2
    assert main(["run", str(cfg), "--out", str(out), "--quiet", "--allow-import"]) == 0
    rows = (out / "radius.csv").read_text().splitlines()[1:]
    R_end = float(rows[-1].split(",")[1])
    free = sp.simulate(P, sp.Free(), 75.0, 10.0, options=sp.SolverOptions())
    assert R_end < free.R[-1] - 1.0
    # the written configuration names the load by its import path and reloads
    assert user_module in (out / "config.toml").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary


def test_user_load_runs_through_spheroid_fit(tmp_path, user_module):
    """A curve simulated under the user's load at kappa = 0.8; the fit of kappa finds it."""
    import importlib

    importlib.import_module("user_loads_mod")  # the user's script imports the module
    load = load_plugin(user_module)(kappa=0.8, R_s=90.0)
    t = np.arange(0.0, 11.0, 2.0)
    sol = sp.simulate(P, load, 75.0, 10.0, t_eval=t, options=sp.SolverOptions(N=40))
    csv = tmp_path / "ring.csv"
    csv.write_text("t,R\n" + "\n".join(f"{a:g},{b:.6f}" for a, b in zip(t, sol.R,
                                                                          strict=True)))
    cfg = tmp_path / "fit.toml"
    cfg.write_text(textwrap.dedent(f"""
        name = "ring"
        model = "incompressible"
        [fixed]
        eta = 0.8
        k = 2.5
        gamma_c = 0.8
        D = 4225.0
        [solver]
        N = 40
        [[stage]]
        name = "fit"
        [stage.parameters]
        kappa = {{ low = 0.1, high = 5.0 }}
        [stage.search]
        method = "grid"
        points = 9
        levels = 2
        [[stage.curves]]
        file = "{csv.name}"
        condition = "ring"
        load = {{ kind = "{user_module}", kappa = "kappa", R_s = 90.0 }}
        """))
    out = tmp_path / "fout"
    code = main(["fit", str(cfg), "--out", str(out), "--workers", "1", "--quiet",
                 "--allow-import"])
    assert code == 0
    import tomllib

    best = tomllib.loads((out / "best_parameters.toml").read_text())
    flat = {k: v for tbl in best.values() if isinstance(tbl, dict) for k, v in tbl.items()}
    flat.update({k: v for k, v in best.items() if not isinstance(v, dict)})
    assert flat["kappa"] == pytest.approx(0.8, rel=0.02)


def test_entry_point_plugin_is_found(monkeypatch, user_module):
    """A load registered by an installed package's entry point ``spheroid.loads``."""
    import importlib.metadata as md

    import spheroid.model.loads as sc
    from spheroid.core.plugins import import_plugin

    class EP:
        name, value = "ring", user_module

        def load(self):
            # an installed entry point is imported without the import-path policy
            return import_plugin(user_module, kind="load", allow_import=True)

    def fake(group=None, **kw):
        return [EP()] if group == sc.LOAD_ENTRY_POINT_GROUP else []

    monkeypatch.setattr(md, "entry_points", fake)
    monkeypatch.setattr(sc._LOADS, "loaded", False)
    monkeypatch.setattr(sc._LOADS, "entries", dict(sc._LOADS.entries))
    assert "user-ring" in load_kinds()
    assert make_load("user-ring", kappa=1.0).traction(100.0) > 0.0


def test_spheroid_info_lists_the_loads(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "loads ([load] kind = NAME" in out and "capsule:" in out and "mu_c=10" in out
