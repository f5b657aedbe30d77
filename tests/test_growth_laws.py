"""The shipped growth laws as functions: hand values, closed forms, traceless Γ_D, the
same numbers under Numba, declared scope and metadata."""

from __future__ import annotations

import math
import types

import numba
import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model import constitutive as cm
from spheroid.model.growth import SHIPPED_LAWS, growth_law, growth_laws, tumour_array

TUMOUR_INC = tumour_array(sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0, beta=0.3))
TUMOUR_COMP = tumour_array(sp.Parameters(eta=0.7, k=2.5, gamma_c=1.3, D=8100.0, beta=0.1,
                                         K=10.0))


def _state(n=9, seed=0, compressible=True):
    """A random but admissible local state (arrays of length n)."""
    rng = np.random.default_rng(seed)
    fe_t = rng.uniform(0.8, 1.2, n)
    fe_r = rng.uniform(0.8, 1.2, n) if compressible else cm.fe_r_incompressible(fe_t)
    K = 10.0
    J_e = cm.elastic_jacobian(fe_r, fe_t)
    if compressible:
        srr = cm.sigma_rr_compressible(fe_r, fe_t, K)
        stt = cm.sigma_tt_compressible(fe_r, fe_t, K)
        p = cm.first_invariant(fe_r, fe_t) / 3.0 - cm.normal_stress_average(srr, stt)
    else:
        p = rng.uniform(-0.5, 1.5, n)
        srr = cm.sigma_rr_incompressible(fe_r, p)
        stt = cm.sigma_tt_incompressible(fe_t, p)
    return dict(c=rng.uniform(0.0, 1.0, n), J_e=J_e, J_g=rng.uniform(0.5, 3.0, n),
                fe_r=fe_r, fe_theta=fe_t, sigma_rr=srr, sigma_tt=stt, p=p, rho=1.0 / J_e,
                xi=np.linspace(0.0, 1.0, n), R=120.0)


def _call(law, st, tumour, **params):
    return law.rates(st["c"], st["J_e"], st["J_g"], st["fe_r"], st["fe_theta"],
                     st["sigma_rr"], st["sigma_tt"], st["p"], st["rho"], st["xi"], st["R"],
                     tumour, law.theta(params))


def test_all_shipped_laws_are_registered_with_complete_metadata():
    assert set(SHIPPED_LAWS) <= set(growth_laws())
    for name in SHIPPED_LAWS:
        law = growth_law(name)
        assert law.name == name and law.citation and law.description
        if name != "paper":
            assert law.assumptions, name  # every literature law says what was assumed
            assert not law.dissipative, name
        for par in law.parameters:
            assert par.unit and par.meaning
            lo, hi = par.bounds
            assert lo <= par.default <= hi
            assert par.scale != "log" or lo > 0, (name, par.name)
    assert growth_law("paper").dissipative


@pytest.mark.parametrize("name", SHIPPED_LAWS)
def test_rates_keep_the_shape_and_gamma_D_is_traceless(name):
    law = growth_law(name)
    tumour = TUMOUR_COMP
    g, G_rr, G_tt = _call(law, _state(), tumour)
    for a in (g, G_rr, G_tt):
        assert np.shape(a) == (9,)
        assert np.all(np.isfinite(a))
    np.testing.assert_allclose(G_rr + 2.0 * G_tt, 0.0, atol=1e-14)


def test_garcia2017_is_three_times_the_stretch_rate():
    law = growth_law("garcia2017")
    assert law.parameter_names == ("g0", "g_sigma")
    st = _state()
    g, G_rr, G_tt = _call(law, st, TUMOUR_INC, g0=0.05, g_sigma=0.4)
    np.testing.assert_allclose(g, 3.0 * (0.05 + 0.4 * st["sigma_tt"]), rtol=1e-15)
    assert np.all(G_rr == 0.0) and np.all(G_tt == 0.0)
    # hand value: sigma_tt = -0.25 -> gamma = 3 (0.05 - 0.1) = -0.15
    st1 = dict(st, sigma_tt=np.array([-0.25]))
    assert float(_call(law, st1, TUMOUR_INC, g0=0.05, g_sigma=0.4)[0][0]) == \
        pytest.approx(-0.15, abs=1e-15)
    assert set(law.ignored()) == {"eta", "k", "beta", "gamma_c", "D"}


def test_budday2015_rate_and_refusal_of_the_incompressible_model():
    law = growth_law("budday2015")
    st = _state()
    g, G_rr, _ = _call(law, st, TUMOUR_COMP, G_w=2.0)
    np.testing.assert_allclose(g, 2.0 * (st["J_e"] - 1.0) / st["J_g"], rtol=1e-15)
    assert np.all(G_rr == 0.0)
    # dJ_g/dt = gamma J_g = G_w (J_e - 1): hand value J_e = 0.9, J_g = 2 -> dJ_g/dt = -0.2
    one = {k: np.array([v]) if k != "R" else v for k, v in
           dict(c=1.0, J_e=0.9, J_g=2.0, fe_r=1.0, fe_theta=1.0, sigma_rr=0.0,
                sigma_tt=0.0, p=0.0, rho=1.0, xi=0.5, R=1.0).items()}
    assert float(_call(law, one, TUMOUR_COMP, G_w=2.0)[0][0]) * 2.0 == \
        pytest.approx(-0.2, abs=1e-15)
    law.require_model("compressible")
    with pytest.raises(ParameterError, match="incompressible.*J_e - 1"):
        law.require_model("incompressible")


def test_araujo2004_volumetric_part_is_q_minus_h_and_anisotropy_follows_the_stress():
    law = growth_law("araujo2004")
    kw = dict(q0=1.2, h0=0.3, a_eta=0.4, a_zeta=0.2, sigma_ref=0.5)
    st = _state(compressible=False)
    g, G_rr, G_tt = _call(law, st, TUMOUR_INC, **kw)
    np.testing.assert_allclose(g, 1.2 * st["c"] - 0.3, rtol=1e-14, atol=1e-15)
    tau = np.tanh((st["sigma_rr"] - st["sigma_tt"]) / 0.5)
    q, h = 1.2 * st["c"], 0.3
    np.testing.assert_allclose(G_rr, 2.0 / 3.0 * (0.4 * q + 0.2 * h) * tau, rtol=1e-13,
                               atol=1e-15)
    # multipliers of the paper's Eq. eq:Arajo_gamma: Gamma_rr = q eta_r - h zeta_r
    eta_r, zeta_r = (1 + 2 * 0.4 * tau) / 3, (1 - 2 * 0.2 * tau) / 3
    np.testing.assert_allclose(G_rr + g / 3.0, q * eta_r - h * zeta_r, rtol=1e-13,
                               atol=1e-15)
    # rearrangement dissipation sigma_D:Gamma_D >= 0 with these multipliers
    assert np.all((st["sigma_rr"] - st["sigma_tt"]) * G_rr >= 0.0)
    # isotropic stress -> isotropic growth
    iso = dict(st, sigma_tt=st["sigma_rr"])
    _, G_rr0, _ = _call(law, iso, TUMOUR_INC, **kw)
    assert np.all(G_rr0 == 0.0)


def test_yan2021_hill_inhibition_and_apoptosis():
    law = growth_law("yan2021")
    kw = dict(lambda_p=1.5, lambda_A=0.2, s0=0.4, n_hill=2.0)
    base = {k: np.array([v]) if k != "R" else v for k, v in
            dict(c=0.8, J_e=1.0, J_g=1.0, fe_r=1.0, fe_theta=1.0, sigma_rr=0.0,
                 sigma_tt=0.0, p=0.0, rho=1.0, xi=0.5, R=1.0).items()}

    def gamma(srr, stt):
        st = dict(base, sigma_rr=np.array([srr]), sigma_tt=np.array([stt]))
        return float(_call(law, st, TUMOUR_INC, **kw)[0][0])

    assert gamma(0.3, 0.3) == pytest.approx(1.5 * 0.8 - 0.2, abs=1e-15)  # tension: none
    assert gamma(-0.4, -0.4) == pytest.approx(1.5 * 0.8 / 2 - 0.2, abs=1e-15)  # s = s0
    assert gamma(-0.8, -0.8) == pytest.approx(1.5 * 0.8 / 5 - 0.2, abs=1e-15)  # (s/s0)^2=4
    # the rearrangement is the paper's at beta
    st = _state(compressible=False)
    _, G_rr, G_tt = _call(law, st, TUMOUR_INC, **kw)
    ref = cm.rearrangement_rates(st["fe_r"], st["fe_theta"], TUMOUR_INC[4])
    np.testing.assert_array_equal(G_rr, ref[0])
    np.testing.assert_array_equal(G_tt, ref[1])
    assert set(law.ignored()) == {"eta", "k"}


def test_greenspan_sinks():
    law = growth_law("greenspan")
    kw = dict(lambda_M=1.0, lambda_A=0.1, lambda_N=0.5, c_N=0.2, eps_N=1e-3)
    st = _state()
    st["c"] = np.array([1.0, 0.6, 0.2, 0.05, 0.0] + [0.5] * 4)
    g = _call(law, st, TUMOUR_INC, **kw)[0]
    np.testing.assert_allclose(g[:5], [0.9, 0.5, 0.2 - 0.1 - 0.25, 0.05 - 0.6, -0.6],
                               atol=1e-12)
    assert set(law.ignored()) == {"eta", "k"}


def _jit(func):
    """Compile a rates function and the package functions it calls (as the time loop
    does), to check that the laws are Numba-compatible plain arithmetic."""
    glb = dict(func.__globals__)
    for name in func.__code__.co_names:
        dep = glb.get(name)
        if isinstance(dep, types.FunctionType) and dep.__module__.startswith("spheroid"):
            glb[name] = _jit(dep)
    clone = types.FunctionType(func.__code__, glb, func.__name__, func.__defaults__)
    return numba.njit(error_model="numpy")(clone)


@pytest.mark.parametrize("name", SHIPPED_LAWS)
def test_rates_compile_with_numba_and_agree_with_numpy(name):
    law = growth_law(name)
    jitted = _jit(law.rates)
    st = _state(n=5, compressible=True)
    theta = law.theta()
    ref = _call(law, st, TUMOUR_COMP)
    for i in range(5):
        args = [float(st[k][i]) for k in ("c", "J_e", "J_g", "fe_r", "fe_theta", "sigma_rr",
                                          "sigma_tt", "p", "rho", "xi")]
        got = jitted(*args, st["R"], TUMOUR_COMP, theta)
        for a, b in zip(got, ref, strict=True):
            assert a == pytest.approx(float(b[i]), rel=1e-14, abs=1e-15)
    # and on whole arrays
    got = jitted(*[st[k] for k in ("c", "J_e", "J_g", "fe_r", "fe_theta", "sigma_rr",
                                   "sigma_tt", "p", "rho", "xi")], st["R"], TUMOUR_COMP,
                 theta)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-15)


def test_import_path_registers_a_user_law(tmp_path, monkeypatch):
    (tmp_path / "my_laws_for_test.py").write_text(
        "from spheroid.model.growth import GrowthLaw, LawParameter\n"
        "def rates(c, J_e, J_g, fe_r, fe_theta, srr, stt, p, rho, xi, R, tumour, theta):\n"
        "    g = theta[0] + 0.0 * c\n"
        "    return g, 0.0 * g, 0.0 * g\n"
        "LAW = GrowthLaw(name='const-user', rates=rates,\n"
        "                parameters=(LawParameter('g', '1/day', 'rate', 0.1),))\n"
        "def make():\n"
        "    return LAW\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("SPHEROID_ALLOW_IMPORT", "my_laws_for_test")
    law = growth_law("my_laws_for_test:LAW")
    assert law.name == "const-user" and "const-user" in growth_laws()
    assert growth_law("my_laws_for_test:make") is law
    with pytest.raises(ParameterError, match="has no attribute 'NOPE'"):
        growth_law("my_laws_for_test:NOPE")
    with pytest.raises(ParameterError, match="does not run code unless you allow it"):
        growth_law("no_such_module_xyz:LAW")
    monkeypatch.setenv("SPHEROID_ALLOW_IMPORT", "1")
    with pytest.raises(ParameterError, match="cannot import module"):
        growth_law("no_such_module_xyz:LAW")
    with pytest.raises(ParameterError, match="not a spheroid.model.growth.GrowthLaw"):
        growth_law("math:pi")
    assert math.isfinite(law.theta()[0])


def test_installed_entry_points_register_laws_and_a_broken_one_is_skipped(monkeypatch):
    """A package registers a law through the ``spheroid.growth_laws`` entry-point group;
    a plug-in that fails to load warns and does not hide the others."""
    import importlib.metadata as md

    from spheroid.model.growth import GrowthLaw, base

    def rates(c, J_e, J_g, fe_r, fe_theta, srr, stt, p, rho, xi, R, tumour, theta):
        return 0.0 * c, 0.0 * c, 0.0 * c

    class EP:
        def __init__(self, name, value, obj):
            self.name, self.value, self._obj = name, value, obj

        def load(self):
            if isinstance(self._obj, Exception):
                raise self._obj
            return self._obj

    eps = [EP("ep-law", "pkg:make", lambda: GrowthLaw(name="ep-law", rates=rates)),
           EP("broken", "pkg:nope", ImportError("no module named pkg"))]
    monkeypatch.setattr(md, "entry_points",
                        lambda group=None: eps if group == base.ENTRY_POINT_GROUP else [])
    monkeypatch.setattr(base._LAWS, "loaded", False)
    monkeypatch.setattr(base._LAWS, "entries", dict(base._LAWS.entries))
    with pytest.warns(UserWarning, match="'broken'.*skipped"):
        names = growth_laws()
    assert "ep-law" in names and "broken" not in names
    assert growth_law("ep-law").name == "ep-law"


def test_yan2021_defaults_to_michaelis_menten_as_the_paper_describes_it():
    law = growth_law("yan2021")
    assert law.defaults()["n_hill"] == 1.0
    base = {k: np.array([v]) if k != "R" else v for k, v in
            dict(c=0.8, J_e=1.0, J_g=1.0, fe_r=1.0, fe_theta=1.0, sigma_rr=-0.8,
                 sigma_tt=-0.8, p=0.0, rho=1.0, xi=0.5, R=1.0).items()}
    g = float(_call(law, base, TUMOUR_INC, lambda_p=1.5, lambda_A=0.2, s0=0.4)[0][0])
    assert g == pytest.approx(1.5 * 0.8 / 3 - 0.2, abs=1e-15)   # 1/(1 + s/s0), s/s0 = 2


def test_budday2015_critical_stretch_variant():
    law = growth_law("budday2015")
    assert law.defaults() == {"G_w": 1.0, "J_crit": 1.0, "one_sided": 0.0}
    st = _state()
    J = st["J_e"]
    sym = _call(law, st, TUMOUR_COMP, G_w=2.0)[0]
    np.testing.assert_allclose(sym, 2.0 * (J - 1.0) / st["J_g"], rtol=0, atol=1e-15)
    thr = _call(law, st, TUMOUR_COMP, G_w=2.0, J_crit=1.05, one_sided=1.0)[0]
    np.testing.assert_allclose(thr, 2.0 * np.maximum(J - 1.05, 0.0) / st["J_g"], rtol=0,
                               atol=1e-15)
    assert (J < 1.05).any() and (J > 1.05).any()   # both sides are exercised
