"""Observables: registry, interpolation kernels, second-order convergence in N, and the
closed-form threshold radii of the steady nutrient profile of a non-growing sphere."""

from __future__ import annotations

import math
import sys
import types

import numpy as np
import pytest
from scipy.optimize import brentq

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model.observables import (
    Observable,
    get_observable,
    observables,
    profile_value,
    register_observable,
    threshold_radius,
)
from spheroid.radial.solvers.options import SolverOptions

BUILTINS = ("radius", "inhibited_radius", "inhibited_fraction", "necrotic_radius",
            "necrotic_fraction", "inhibited_radius_gamma", "inhibited_fraction_gamma",
            "c_at_xi", "gamma_at_xi", "sigma_rr_at_xi", "J_e_at_xi")


def test_builtins_are_registered_with_declared_parameters():
    names = observables()
    for n in BUILTINS:
        assert n in names
    assert get_observable("inhibited_fraction").parameter_names == ("c_i",)
    assert get_observable("necrotic_radius").parameter_names == ("c_n",)
    assert get_observable("radius").parameter_names == ()
    assert get_observable("radius").residual == "relative"
    assert get_observable("necrotic_fraction").residual == "absolute"
    assert get_observable("inhibited_fraction").bounds == (0.0, 1.0)
    d = get_observable("c_at_xi").to_dict()
    assert d["parameters"][0]["name"] == "xi" and d["unit"] == "1"


def test_unknown_observable_names_the_allowed_ones():
    with pytest.raises(ParameterError, match="unknown.*inhibited_fraction"):
        get_observable("inhibited_fractoin")


def test_out_of_range_parameter_and_threshold_order_are_refused():
    obs = get_observable("inhibited_fraction")
    with pytest.raises(ParameterError, match="c_i.*1.5"):
        obs.resolve({"c_i": 1.5})
    with pytest.raises(ParameterError, match="c_n = 0.6 must be below"):
        get_observable("necrotic_fraction").resolve({"c_i": 0.5, "c_n": 0.6})


def test_module_path_plugin_goes_through_the_growth_law_resolver():
    mod = types.ModuleType("my_obs_plugin")
    mod.RIM = Observable("rim_c", "1", "nutrient at the rim",
                         lambda sol, p: np.asarray(sol.fields["c"])[:, -1])
    sys.modules["my_obs_plugin"] = mod
    try:
        obs = get_observable("my_obs_plugin:RIM")
        assert obs.name == "rim_c" and "rim_c" in observables()
        with pytest.raises(ParameterError, match="has no attribute"):
            get_observable("my_obs_plugin:NOPE")
    finally:
        del sys.modules["my_obs_plugin"]
    with pytest.raises(ParameterError, match="already registered"):
        register_observable(Observable("radius", "um", "x", lambda s, p: s.R))


def test_threshold_kernel_edges_and_quadratic_crossing():
    xi = np.linspace(0.0, 1.0, 5)
    f = np.array([[0.0, 0.25, 0.5, 0.75, 1.0],      # crossing of 0.6 at xi = 0.6
                  [0.7, 0.8, 0.9, 0.95, 1.0],       # never below 0.6
                  [0.1, 0.2, 0.3, 0.4, 0.5],        # always below 0.6
                  [0.5, 0.7, 0.5, 0.8, 1.0]])       # not monotone: outermost crossing
    x = threshold_radius(xi, f, 0.6)
    assert x[0] == pytest.approx(0.6)
    assert x[1] == 0.0 and x[2] == 1.0
    assert 0.5 < x[3] < 0.75
    # exact for a quadratic field (the interpolant), also in the first cell (even ghost)
    fine = np.linspace(0.0, 1.0, 11)
    q = np.atleast_2d(0.2 + 0.8 * fine ** 2)
    assert threshold_radius(fine, q, 0.6)[0] == pytest.approx(math.sqrt(0.5), abs=1e-12)
    assert threshold_radius(fine, q, 0.201)[0] == pytest.approx(math.sqrt(0.001 / 0.8),
                                                                abs=1e-12)
    assert profile_value(fine, q, 0.33)[0] == pytest.approx(0.2 + 0.8 * 0.33 ** 2)
    assert np.isnan(threshold_radius(xi, np.array([[np.nan, 0, 0, 0, 1.0]]), 0.5))[0]
    assert profile_value(xi, f[:1], 0.6)[0] == pytest.approx(0.6)
    assert profile_value(xi, f[:1], 1.0)[0] == pytest.approx(1.0)


def _steady_sphere(N: int, R: float = 200.0, D: float = 2500.0, gamma_c: float = 1.0):
    """A non-growing sphere (eta = 0) run to its steady nutrient profile."""
    p = sp.Parameters(eta=0.0, k=1.0, gamma_c=gamma_c, D=D)
    return sp.simulate(p, sp.Free(), R, 25.0, options=SolverOptions(N=N, dt_max=0.05),
                       t_eval=[0.0, 25.0])


def _exact_xi(level: float, a: float) -> float:
    """Root of c(xi) = sinh(a xi) / (xi sinh a) = level (closed-form steady profile)."""
    def c(x):
        return math.sinh(a * x) / (x * math.sinh(a)) - level
    return brentq(c, 1e-12, 1.0, xtol=1e-15)


def test_steady_profile_thresholds_converge_at_second_order_to_the_closed_form():
    R, ell = 200.0, 50.0
    a = R / ell
    assert a / math.sinh(a) < 0.2  # both thresholds are crossed
    exact_i, exact_n = _exact_xi(0.5, a), _exact_xi(0.2, a)
    errs = []
    for N in (40, 80, 160):
        sol = _steady_sphere(N, R=R, D=ell ** 2)
        assert sol.status == "success" and sol.R[-1] == pytest.approx(R)
        phi = get_observable("inhibited_fraction").evaluate(sol, [25.0], {"c_i": 0.5})[0]
        Rn = get_observable("necrotic_radius").evaluate(sol, [25.0], {"c_n": 0.2})[0]
        c0 = get_observable("c_at_xi").evaluate(sol, [25.0], {"xi": 0.0})[0]
        errs.append((abs(phi - exact_i), abs(Rn / R - exact_n), abs(c0 - a / math.sinh(a))))
    errs = np.array(errs)
    assert errs[-1].max() < 5e-4
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(order > 1.8), order
    assert np.all(order < 3.0), order


def test_structure_observable_of_a_growing_tumour_is_second_order_in_N():
    """Observed order from a refinement series (no exact solution): the same fixed time
    step for every N, so the differences between levels are the spatial error."""
    p = sp.parameter_set("table1-incompressible").parameters
    vals = {"inhibited_fraction": [], "necrotic_radius": [], "gamma_at_xi": []}
    pars = {"c_i": 0.3, "c_n": 0.2, "xi": 0.5}
    for N in (20, 40, 80, 160):
        sol = sp.simulate(p, sp.Free(), 150.0, 6.0, options=SolverOptions(N=N, dt=0.01),
                          t_eval=[0.0, 6.0])
        assert sol.status == "success"
        for name in vals:
            vals[name].append(get_observable(name).evaluate(sol, [6.0], pars)[0])
    for name, v in vals.items():
        d = np.abs(np.diff(v))
        order = np.log2(d[:-1] / d[1:])
        # second order: R_n = xi_n R mixes the O(h^2) error of R with the faster one of
        # xi_n (c is super-convergent here), so its observed order approaches 2 from
        # below (1.79, 1.74; 1.93 at N = 320); phi converges faster than 2
        assert np.all(order > 1.7) and np.all(order < 4.5), (name, v, order)
        assert d[-1] < 2e-4 * max(1.0, abs(v[-1]))
    assert 0.0 < vals["inhibited_fraction"][-1] < 1.0 and vals["necrotic_radius"][-1] > 0


def test_evaluate_interpolates_in_time_and_is_nan_after_the_run():
    sol = _steady_sphere(20)
    obs = get_observable("radius")
    out = obs.evaluate(sol, [0.0, 12.5, 25.0, 30.0])
    assert out[:3] == pytest.approx([200.0] * 3)
    assert np.isnan(out[3])
