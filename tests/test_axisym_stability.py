"""Linear stability of the growing sphere (spheroid.axisym.stability): identities of the
angular reduction, the l = 0 mode against the radial solver's own sensitivity to R0,
l = 1 as a translation, independence of the interior labelling and of the radial mesh,
and (slow) the imposed-mode growth rates of the nonlinear axisymmetric solver."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model.parameters import parameter_set

pytest.importorskip("skfem")

from spheroid.axisym.stability import angular_gram, radial_base, stability  # noqa: E402

P1 = parameter_set("table1-compressible").parameters
R0 = 50.0


@pytest.fixture(scope="module")
def base():
    return sp.simulate(P1, sp.Free(), R0, 4.0, output_interval=0.05)


@pytest.mark.parametrize("l", [0, 1, 2, 5])
def test_angular_gram_identities(l):
    M = angular_gram(l)
    L = l * (l + 1)
    norm = 2.0 / (2 * l + 1)
    assert M[0, 0] == pytest.approx(norm, rel=1e-12)
    assert M[1, 1] == pytest.approx(L * norm, rel=1e-12, abs=1e-14)
    # P_thth + cot P_th = -l(l+1) P
    s = np.array([0.0, 0.0, 1.0, 1.0])
    assert s @ M @ s == pytest.approx(L * L * norm, rel=1e-12, abs=1e-13)
    assert s @ M[:, 0] == pytest.approx(-L * norm, rel=1e-12, abs=1e-14)


def test_l0_is_the_radial_solvers_sensitivity_to_R0(base):
    """l = 0 (the initial sphere R0(1 + eps)) against the finite difference of the radial
    solver's R(t) in R0: the linearised problem reproduces dR/dR0."""
    h = 1e-3
    up = sp.simulate(P1, sp.Free(), R0 * (1 + h), 4.0, output_interval=1.0)
    dn = sp.simulate(P1, sp.Free(), R0 * (1 - h), 4.0, output_interval=1.0)
    dR = (up.R - dn.R) / (2 * h)                   # R0 dR/dR0 at days 0..4
    res = stability(base, 0, dt=0.025, N=8, output_interval=1.0)
    assert np.allclose(res.t, up.t)
    err = np.max(np.abs(res.amplitude[0] / dR - 1.0))
    assert err < 1.5e-3, err
    # the base itself is linearly stable to l = 0 in the relative sense (dR/dR0 < R/R0)
    assert np.all(res.rate(0)[1:] < 0)


def test_incompressible_l0_is_the_radial_solvers_sensitivity_to_R0():
    """The same for the incompressible model (mixed: pressure perturbation and the
    linearised constraint), against the radial incompressible solver."""
    PI = parameter_set("table1-incompressible").parameters
    h = 1e-3
    base_i = sp.simulate(PI, sp.Free(), R0, 3.0, output_interval=0.05)
    up = sp.simulate(PI, sp.Free(), R0 * (1 + h), 3.0, output_interval=1.0)
    dn = sp.simulate(PI, sp.Free(), R0 * (1 - h), 3.0, output_interval=1.0)
    res = stability(base_i, 0, dt=0.025, N=8, output_interval=1.0)
    err = np.max(np.abs(res.amplitude[0] / ((up.R - dn.R) / (2 * h)) - 1.0))
    assert err < 1.5e-3, err                       # 5.7e-4 measured to day 10 (N = 12)
    assert "Pi" in res.fields[0]


def test_l0_under_a_pressure_is_the_radial_solvers_sensitivity_to_R0():
    """A uniform (follower) pressure: its linearised surface term against the radial
    solver's dR/dR0 under the same pressure (2.1e-4 measured to day 10)."""
    h, load = 1e-3, sp.Pressure(0.65)
    base_p = sp.simulate(P1, load, R0, 3.0, output_interval=0.05)
    up = sp.simulate(P1, load, R0 * (1 + h), 3.0, output_interval=1.0)
    dn = sp.simulate(P1, load, R0 * (1 - h), 3.0, output_interval=1.0)
    res = stability(base_p, 0, dt=0.025, N=8, output_interval=1.0)
    err = np.max(np.abs(res.amplitude[0] / ((up.R - dn.R) / (2 * h)) - 1.0))
    assert err < 1.5e-3, err


def test_l1_is_a_translation(base):
    """l = 1 is a translation of the body. With the centre held and the initial body
    labelled by w = R0 (R/R0)^2 P_1 e_R (not a rigid map), the exact solution is the
    base deformation of the translated sphere: U(R0, t) = R0 dr/dR(0, t)."""
    res = stability(base, 1, dt=0.025, N=8, initial="radial", output_interval=1.0)
    b = radial_base(base)
    centre = np.array([b.at(t, np.zeros(1))["fe_r"][0] * b.at(t, np.zeros(1))["g_r"][0]
                       for t in res.t])
    err = np.max(np.abs(res.amplitude[1] / (R0 * centre) - 1.0))
    assert err < 3e-3, err


def test_labelling_and_radial_mesh_do_not_change_the_l2_growth(base):
    a = stability(base, 2, dt=0.05, N=6, output_interval=1.0)
    b = stability(base, 2, dt=0.05, N=6, initial="radial", output_interval=1.0)
    c = stability(base, 2, dt=0.05, N=12, output_interval=1.0)
    assert np.max(np.abs(b.amplitude[2] / a.amplitude[2] - 1)) < 2e-4
    assert np.max(np.abs(c.amplitude[2] / a.amplitude[2] - 1)) < 2e-4
    # it grows relative to the base (the rate rises to 0.128/day over days 4-10)
    assert 0.05 < a.mean_rate(2, 2, 4) < 0.13


def test_refusals(base):
    with pytest.raises(ParameterError, match="l must be >= 0"):
        stability(base, -1)
    with pytest.raises(ParameterError, match="t_end"):
        stability(base, 2, t_end=100.0)
    with pytest.raises(ParameterError, match="initial"):
        stability(base, 2, t_end=0.1, initial="bogus")
    coarse = sp.simulate(P1, sp.Free(), R0, 2.0, output_interval=1.0)
    with pytest.raises(ParameterError, match="output_interval"):
        stability(coarse, 2)
    gel = sp.simulate(P1, sp.Gel(c_H=0.87), R0, 0.2, output_interval=0.1)
    with pytest.raises(ParameterError, match="not the solution's load"):
        stability(gel, 2)


@pytest.mark.slow
@pytest.mark.parametrize("pset, l, half", [
    ("table1-compressible", 2, False), ("table1-compressible", 3, True),
    ("table1-compressible", 4, False),
    ("table1-incompressible", 2, False), ("table1-incompressible", 4, False),
    ("table1-compressible", -2, False), ("table1-incompressible", -4, False)])
def test_linear_rates_agree_with_the_nonlinear_solvers_imposed_modes(pset, l, half):
    """The nonlinear axisymmetric solver from r = R0(1 + 0.01 P_l), h = 10 um, against
    the linear analysis: growth rate of a_l over days 4-10 within 3 %, and a_l(t)/eps
    within 5 % at every day (both models; l < 0: the same |l| under a pressure 0.65)."""
    from spheroid.axisym.solver import AxisymmetricModel

    params = parameter_set(pset).parameters
    load = sp.Pressure(0.65) if l < 0 else sp.Free()
    l = abs(l)
    eps = 0.01
    m = AxisymmetricModel(params, load, R0, R0, h=10.0, mode=(l, eps), half=half)
    m.solve_equilibrium(0.0)
    t, amps, dt = 0.0, [m.surface_modes()[l]], 0.1
    for k in range(100):
        m.step(dt, t)
        t = (k + 1) * dt
        if (k + 1) % 10 == 0:
            amps.append(m.surface_modes()[l])
    amps = np.array(amps)
    base = sp.simulate(params, load, R0, 10.0, output_interval=0.05)
    lin = stability(base, l, dt=0.025, N=16, output_interval=1.0)
    rate_nl = math.log(amps[10] / amps[4]) / 6.0
    rate_lin = lin.mean_rate(l, 4.0, 10.0)
    assert rate_nl == pytest.approx(rate_lin, rel=0.03)
    assert np.max(np.abs(amps / eps / lin.relative(l) - 1)) < 0.05
