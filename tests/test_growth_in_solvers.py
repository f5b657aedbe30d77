"""The growth law is a slot of both models and both paths (NumPy reference, compiled).

* ``growth="paper"`` reproduces R(t) of the solvers from before the slot existed (stored
  in ``tests/data/paper_law_reference.json``, generated on main 642419d) to 1e-12 (the
  compressible cases are those of the paper's damped scheme, ``mechanics="damped"``);
* a law written in a test module (a constant rate) gives its closed form
  V(t) = V₀ e^{γt} on both paths, compiled by Numba without being written twice;
* a law whose source cannot be read (``exec``) still compiles (without the disk cache);
* the Solution records the law and its parameters.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model.growth import GrowthLaw, LawParameter
from spheroid.radial.solvers import _jit

REF = json.loads((Path(__file__).parent / "data" / "paper_law_reference.json").read_text())


def _ref_cases():
    t1i = sp.parameter_set("table1-incompressible").parameters
    t1c = sp.parameter_set("table1-compressible").parameters
    t2i = sp.parameter_set("table2-incompressible").parameters
    t2c = sp.parameter_set("table2-compressible").parameters
    return {
        "inc-free": (t1i, sp.Free(), 75.0, 10.0, "incompressible"),
        "inc-gel-release": (t1i, sp.Protocol.release(sp.Gel(c_H=0.32), 4.0), 50.0, 8.0,
                            "incompressible"),
        "inc-pressure-beta": (t2i, sp.Pressure(P_ext=0.65), 100.0, 6.0, "incompressible"),
        "comp-free": (t1c, sp.Free(), 75.0, 5.0, "compressible"),
        "comp-gel": (t1c, sp.Gel(c_H=0.34), 50.0, 4.0, "compressible"),
        "comp-pressure-beta": (t2c, sp.Pressure(P_ext=0.45), 100.0, 4.0, "compressible"),
    }


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("case", sorted(REF["cases"]))
def test_paper_law_reproduces_the_solvers_before_the_slot(case, backend):
    par, load, R0, t_end, model = _ref_cases()[case]
    sol = sp.simulate(par, load, R0, t_end, model=model, output_interval=1.0,
                      options=sp.SolverOptions(N=30, dt_max=0.05, backend=backend,
                                               mechanics="damped"),
                      growth="paper")
    ref = REF["cases"][case][backend]
    assert sol.stats["backend"] == backend
    assert sol.stats["n_steps"] == ref["n_steps"]
    np.testing.assert_allclose(sol.t, ref["t"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(sol.R, ref["R"], rtol=1e-12, atol=0)


def constant_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R, tumour,
                   theta):
    """γ = g0 everywhere, no rearrangement: V(t) = V0 exp(g0 t)."""
    g0 = theta[0]
    return g0 + 0.0 * c, 0.0 * c, 0.0 * c


CONSTANT = GrowthLaw(
    name="test-constant", rates=constant_rates,
    parameters=(LawParameter("g0", "1/day", "constant volumetric rate", 0.1, (-1.0, 1.0)),),
    citation="test double", uses=())


@pytest.mark.parametrize("model", ["incompressible", "compressible"])
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_user_law_from_a_module_runs_on_both_paths_with_its_closed_form(model, backend):
    par = sp.parameter_set(f"table1-{model}").parameters
    g0 = 0.12
    # the compressible NumPy path is the damped scheme's (the quasi-static default is
    # compiled only): numba runs the default, numpy the damped scheme
    damped = {"mechanics": "damped"} if (model, backend) == ("compressible", "numpy") else {}
    sol = sp.simulate(par, sp.Free(), 80.0, 6.0, model=model, output_interval=1.0,
                      options=sp.SolverOptions(N=20, dt_max=0.05, backend=backend, **damped),
                      growth=CONSTANT, growth_parameters={"g0": g0})
    assert sol.status == "success", sol.message
    assert sol.stats["backend"] == backend
    exact = 80.0 * np.exp(g0 * sol.t / 3.0)  # V ~ R^3 = V0 exp(g0 t)
    np.testing.assert_allclose(sol.R, exact, rtol=1e-6)
    np.testing.assert_allclose(sol["gamma"], g0, rtol=1e-12)
    assert sol.growth == "test-constant" and sol.growth_parameters == {"g0": g0}
    ds = sol.to_xarray()
    assert ds.attrs["growth_law"] == "test-constant"
    assert json.loads(ds.attrs["growth_parameters"]) == {"g0": g0}


def test_user_law_paths_agree_and_paper_default_recorded():
    par = sp.parameter_set("table1-incompressible").parameters
    pair = [sp.simulate(par, sp.Gel(0.32), 50.0, 3.0, growth=CONSTANT,
                        options=sp.SolverOptions(N=20, backend=b)) for b in ("numpy", "numba")]
    np.testing.assert_allclose(pair[1].R, pair[0].R, rtol=1e-10)
    np.testing.assert_allclose(pair[1].trace_R, pair[0].trace_R, rtol=1e-10)
    default = sp.simulate(par, sp.Free(), 50.0, 1.0, options=sp.SolverOptions(N=16))
    assert default.growth == "paper" and default.growth_parameters == {}


def _exec_law():
    ns: dict = {}
    exec("def rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R, "
         "tumour, theta):\n    return 0.05 + 0.0 * c, 0.0 * c, 0.0 * c\n", ns)
    return GrowthLaw(name="test-exec", rates=ns["rates"], uses=())


def test_law_without_readable_source_has_no_cache_key():
    from spheroid.radial.solvers import fast

    law = _exec_law()
    assert _jit._tree_digest(law.rates, {}) is None  # nothing to key a cache on
    assert _jit._tree_digest(fast._k_rhs, {"_rates": law.rates}) is None


@pytest.mark.slow
def test_law_without_readable_source_compiles_without_cache():
    """(slow: compiles the whole loop, ~15 s, every run)"""
    law = _exec_law()
    par = sp.parameter_set("table1-incompressible").parameters
    sol = sp.simulate(par, sp.Free(), 60.0, 2.0, growth=law,
                      options=sp.SolverOptions(N=16, backend="numba"))
    assert sol.stats["backend"] == "numba"
    np.testing.assert_allclose(sol.R, 60.0 * np.exp(0.05 * sol.t / 3.0), rtol=1e-6)


def test_cache_key_changes_with_the_law():
    """Two laws with different source get different compiled names (so a changed law is
    never served from a stale disk cache); the same law gets the same one."""
    from spheroid.model.growth.paper import paper_rates
    from spheroid.radial.solvers import fast

    k_paper = _jit._tree_digest(fast._k_rhs, {"_rates": paper_rates})
    k_const = _jit._tree_digest(fast._k_rhs, {"_rates": constant_rates})
    assert k_paper and k_const and k_paper != k_const
    assert _jit._tree_digest(fast._k_rhs, {"_rates": paper_rates}) == k_paper


def test_growth_arguments_are_validated():
    par = sp.parameter_set("table1-incompressible").parameters
    with pytest.raises(ParameterError, match="growth law 'nope' is unknown"):
        sp.simulate(par, sp.Free(), 50.0, 1.0, growth="nope")
    with pytest.raises(ParameterError, match="has no parameter 'x'"):
        sp.simulate(par, sp.Free(), 50.0, 1.0, growth=CONSTANT, growth_parameters={"x": 1})
    with pytest.raises(ParameterError, match="'g0' = 5"):
        sp.simulate(par, sp.Free(), 50.0, 1.0, growth=CONSTANT, growth_parameters={"g0": 5})
    only_comp = GrowthLaw(name="test-comp-only", rates=constant_rates,
                          models=("compressible",), refusal="it needs J_e", uses=())
    with pytest.raises(ParameterError, match="it needs J_e"):
        sp.simulate(par, sp.Free(), 50.0, 1.0, growth=only_comp)
    assert math.isfinite(sp.simulate(par, sp.Free(), 50.0, 1.0).R[-1])
