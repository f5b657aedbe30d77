"""Unit tests: parameters, named sets, loads."""

import math

import pytest

import spheroid as sp
from spheroid.model import constitutive as cm


def test_parameters_validated_and_frozen():
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0)
    assert p.beta == 0.0 and p.K is None and p.model == "incompressible"
    assert p.L == pytest.approx(65.0)
    with pytest.raises(AttributeError):
        p.eta = 1.0  # type: ignore[misc]
    assert p.replace(L=70.0).D == pytest.approx(4900.0)
    assert p.replace(K=10.0).model == "compressible"


@pytest.mark.parametrize("bad, word", [
    (dict(eta=-1.0), "eta"), (dict(k=0.0), "'k'"), (dict(D=math.nan), "finite"),
    (dict(beta=-0.1), "beta"), (dict(K=0.0), "'K'"), (dict(gamma_c="x"), "number"),
])
def test_bad_parameters_name_the_field(bad, word):
    base = dict(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0)
    base.update(bad)
    with pytest.raises(sp.ParameterError, match=word):
        sp.Parameters(**base)


def test_unknown_parameter_suggests():
    p = sp.parameter_set("table1-incompressible").parameters
    with pytest.raises(sp.ParameterError, match="did you mean 'gamma_c'"):
        p.replace(gama_c=1.0)


def test_named_sets_match_paper_tables():
    t1 = sp.parameter_set("table1-incompressible")
    assert t1.parameters.to_dict() == dict(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0, beta=0.0,
                                           K=None)
    assert t1.load("gel-0.7%").c_H == 0.32 and t1.load("gel-1%").c_H == 0.82
    t1c = sp.parameter_set("table1-compressible")
    assert t1c.parameters.K == 10.0 and t1c.parameters.D == 8100.0
    assert t1c.load("gel-1%").c_H == 0.87
    t2 = sp.parameter_set("table2-compressible")
    assert t2.parameters.beta == 0.08 and t2.parameters.K == 30.0
    assert [t2.load(c).P_ext for c in ("500Pa", "2000Pa", "5000Pa")] == [0.35, 0.45, 0.65]
    assert "Table 2" in t2.citation


def test_unknown_set_lists_valid_names():
    with pytest.raises(sp.ParameterError) as exc:
        sp.parameter_set("table1-incompresible")
    msg = str(exc.value)
    assert "did you mean 'table1-incompressible'" in msg
    for name in sp.parameter_sets():
        assert name in msg


def test_gel_traction_formula():
    g = sp.Gel(c_H=0.32, R_ref=50.0)
    assert g.traction(50.0) == pytest.approx(0.0, abs=1e-15)
    R = 80.0
    expected = 0.16 * (5 - 50.0 * (50.0**3 + 4 * R**3) / R**4)
    assert g.traction(R) == pytest.approx(expected)
    # derivative against a central difference
    h = 1e-4
    fd = (g.traction(R + h) - g.traction(R - h)) / (2 * h)
    assert g.traction_derivative(R) == pytest.approx(fd, rel=1e-7)
    # compressive for growth beyond R_ref, approaching 5 c_H / 2
    assert 0 < g.traction(R) < g.traction(1e6) < 2.5 * 0.32 + 1e-9
    assert sp.Gel(0.3).resolve(42.0).R_ref == 42.0


def test_protocol():
    pr = sp.Protocol.release(sp.Gel(0.32), 26.0)
    assert pr.load_at(25.99).kind == "gel" and pr.load_at(26.0).kind == "free"
    assert pr.switch_times == (26.0,)
    with pytest.raises(sp.ParameterError, match="increase"):
        sp.Protocol(((0.0, sp.Free()), (5.0, sp.Gel(0.1)), (5.0, sp.Free())))
    with pytest.raises(sp.ParameterError, match="t = 0"):
        sp.Protocol(((1.0, sp.Free()),))
    with pytest.raises(sp.ParameterError, match="P_ext"):
        sp.Pressure(-1.0)


def test_constitutive_identities():
    # incompressible stresses are the compressible deviatoric part plus -p
    fe_t = 0.9
    fe_r = cm.fe_r_incompressible(fe_t)
    assert cm.elastic_jacobian(fe_r, fe_t) == pytest.approx(1.0)
    s_rr = cm.sigma_rr_compressible(fe_r, fe_t, K=7.0)
    s_tt = cm.sigma_tt_compressible(fe_r, fe_t, K=7.0)
    # tr(sigma_D) = 0 so sigma_N = K(J-1) = 0 at J = 1
    assert cm.normal_stress_average(s_rr, s_tt) == pytest.approx(0.0, abs=1e-14)
    assert s_rr - s_tt == pytest.approx(fe_r**2 - fe_t**2)
    # W = 0 in the stress-free state, > 0 otherwise
    assert cm.strain_energy_compressible(1.0, 1.0, 5.0) == 0.0
    assert cm.strain_energy_incompressible(fe_r, fe_t) > 0
    # rearrangement dissipation >= 0
    for fr, ft in [(1.2, 0.9), (0.8, 1.1), (1.0, 1.0)]:
        srr, stt = cm.sigma_rr_compressible(fr, ft, 3.0), cm.sigma_tt_compressible(fr, ft, 3.0)
        assert cm.rearrangement_dissipation(srr, stt, fr, ft, 0.1) >= 0
    # growth law in the stress-free state (p = I1/3 = 1, W = 0) with c = 1: gamma = eta k/2
    assert cm.growth_rate_incompressible(1.0, 1.0, 1.0, 1.0, 0.8, 2.5) == pytest.approx(1.0)
    # and the compressible law agrees there (sigma_N = 0, rho = 1)
    assert cm.growth_rate_compressible(1.0, 1.0, 1.0, 0.8, 2.5, 10.0) == pytest.approx(1.0)
