"""Plug-in growth laws in the axisymmetric solver: the principal-frame mapping of the
growth-law interface (exact in radial symmetry, traceless, coaxial), and runs of
registered laws on a sphere against the radial solver and closed forms."""

import csv
import json
import math

import numpy as np
import pytest

pytest.importorskip("skfem")
pytest.importorskip("meshio")

from spheroid import simulate  # noqa: E402
from spheroid.axisym import material as mat  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.cli import main  # noqa: E402
from spheroid.core.errors import ParameterError  # noqa: E402
from spheroid.io.config import to_toml  # noqa: E402
from spheroid.model import constitutive as cm  # noqa: E402
from spheroid.model.growth import GrowthLaw  # noqa: E402
from spheroid.model.growth.paper import paper_rates  # noqa: E402
from spheroid.model.loads import Free, Gel  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402
from spheroid.radial.solvers.options import SolverOptions  # noqa: E402

P1 = parameter_set("table1-compressible").parameters      # K = 10, beta = 0
P2 = parameter_set("table2-compressible").parameters      # K = 30, beta = 0.08
K = 10.0


def _radial_state_on_rays(fr, ft, phi):
    """F_e of a radially symmetric state seen at polar angle phi of the (r, z) plane:
    f_er along the position vector, f_et along the meridional tangent and the hoop."""
    e = np.stack([np.cos(phi), np.sin(phi)], axis=-1)        # position vector
    t = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
    Fe = np.zeros(fr.shape + (3, 3))
    Fe[..., :2, :2] = (fr[..., None, None] * e[..., :, None] * e[..., None, :]
                       + ft[..., None, None] * t[..., :, None] * t[..., None, :])
    Fe[..., 2, 2] = ft
    return Fe, e


def test_principal_state_is_the_radial_state_in_radial_symmetry():
    rng = np.random.default_rng(1)
    fr = 1.0 + 0.2 * rng.standard_normal(50)
    ft = 1.0 + 0.2 * rng.standard_normal(50)
    phi = rng.uniform(0.0, math.pi / 2, 50)
    Fe, e = _radial_state_on_rays(fr, ft, phi)
    fe_r, fe_t, s_rr, s_tt, N = mat.principal_radial_state(Fe, 1.0, K)
    np.testing.assert_allclose(fe_r, fr, rtol=1e-12)
    np.testing.assert_allclose(fe_t, ft, rtol=1e-14)
    np.testing.assert_allclose(s_rr, cm.sigma_rr_compressible(fr, ft, K), atol=1e-12)
    np.testing.assert_allclose(s_tt, cm.sigma_tt_compressible(fr, ft, K), atol=1e-12)
    # the chosen direction is the position vector (up to sign)
    np.testing.assert_allclose(np.abs(np.sum(N.T * e, axis=1)), 1.0, atol=1e-10)
    # the law's deviatoric rates in that frame give back the paper's tensor form
    G_rr, G_tt = cm.rearrangement_rates(fe_r, fe_t, 0.3)
    np.testing.assert_allclose(mat.principal_frame_tensor(N, G_rr, G_tt),
                               mat.rearrangement_tensor(Fe, 0.3), atol=1e-12)


def test_principal_state_at_a_general_state_is_exact_in_the_hoop_and_traceless():
    rng = np.random.default_rng(2)
    Fe = np.zeros((40, 3, 3))
    Fe[:, :2, :2] = np.eye(2) + 0.25 * rng.standard_normal((40, 2, 2))
    Fe[:, 2, 2] = 1.0 + 0.2 * rng.standard_normal(40)
    fe_r, fe_t, s_rr, s_tt, N = mat.principal_radial_state(Fe, 1.0, K)
    sig = mat.cauchy(Fe, 1.0, K)
    np.testing.assert_allclose(s_tt, sig[:, 2, 2], atol=1e-12)
    np.testing.assert_allclose(fe_t, Fe[:, 2, 2], atol=1e-15)
    Ce = np.swapaxes(Fe, 1, 2) @ Fe
    lam = np.linalg.eigvalsh(Ce[:, :2, :2])
    # fe_r^2 is the in-plane principal value farther from the hoop value
    far = np.where(np.abs(lam[:, 0] - fe_t ** 2) >= np.abs(lam[:, 1] - fe_t ** 2),
                   lam[:, 0], lam[:, 1])
    np.testing.assert_allclose(fe_r ** 2, far, rtol=1e-12)
    # N is its eigenvector of C_e; s_rr the principal Cauchy stress of that value
    CN = np.einsum("nij,jn->in", Ce[:, :2, :2], N)
    np.testing.assert_allclose(CN, fe_r ** 2 * N, atol=1e-12)
    sig_in = np.linalg.eigvalsh(sig[:, :2, :2])
    assert np.all(np.min(np.abs(sig_in - s_rr[:, None]), axis=1) < 1e-12)
    # the deviatoric rate in the principal frame: traceless, symmetric, coaxial with C_e
    G_rr = rng.standard_normal(40)
    G = mat.principal_frame_tensor(N, G_rr, -0.5 * G_rr)
    np.testing.assert_allclose(np.trace(G, axis1=1, axis2=2), 0.0, atol=1e-14)
    np.testing.assert_allclose(G, np.swapaxes(G, 1, 2), atol=1e-15)
    np.testing.assert_allclose(G @ Ce, Ce @ G, atol=1e-12)
    # away from radial symmetry it is not the paper's beta dev(C_e): that is why the
    # paper's law keeps its own tensor form
    G_rr, G_tt = cm.rearrangement_rates(fe_r, fe_t, 0.3)
    assert np.max(np.abs(mat.principal_frame_tensor(N, G_rr, G_tt)
                         - mat.rearrangement_tensor(Fe, 0.3))) > 1e-2


def _radial(params, law, gp, t_end):
    return simulate(params, Free(), 50.0, t_end, model="compressible",
                    output_interval=t_end / 2, growth=law, growth_parameters=gp,
                    options=SolverOptions(backend="numpy"))


def _axisym(params, law, gp, t_end, dt, h=10.0):
    m = AxisymmetricModel(params, Free(), 50.0, 50.0, h=h, growth=law, growth_parameters=gp)
    res = m.run(t_end, dt=dt, output_interval=t_end / 2, keep_snapshots=False)
    assert res.status == "success", res.message
    return m, res


@pytest.mark.slow
def test_garcia_free_growth_is_exponential():
    """Isotropic growth at 3 g0 with g_sigma = 0 stays stress-free: R = R0 exp(g0 t)."""
    gp = {"g0": 0.05, "g_sigma": 0.0}
    m, res = _axisym(P1, "garcia2017", gp, 4.0, 0.2)
    np.testing.assert_allclose(res.R, 50.0 * np.exp(0.05 * res.t), rtol=1e-3)
    np.testing.assert_allclose(res.aspect_ratio, 1.0, atol=1e-6)
    np.testing.assert_allclose(m.gamma, 0.15, rtol=1e-12)
    sol = _radial(P1, "garcia2017", gp, 4.0)
    np.testing.assert_allclose(res.R, sol.radius_at(res.t), rtol=1e-3)


@pytest.mark.parametrize("params, law, gp, t_end, dt", [
    (P1, "yan2021", {}, 2.0, 0.05),
    pytest.param(P2, "greenspan", {}, 1.0, 0.02,  # beta > 0: the law's Gamma_D in the frame
                 marks=pytest.mark.slow),
    pytest.param(P1, "araujo2004", {}, 1.0, 0.05,  # reads sigma_rr - sigma_tt, anisotropic
                 marks=pytest.mark.slow),
    (P1, "garcia2017", {}, 2.0, 0.05),       # reads the hoop stress
])
def test_plugin_laws_on_a_sphere_match_the_radial_solver(params, law, gp, t_end, dt):
    m, res = _axisym(params, law, gp, t_end, dt)
    sol = _radial(params, law, gp, t_end)
    assert res.R[-1] > 1.05 * res.R[0]                   # something happened
    np.testing.assert_allclose(res.R, sol.radius_at(res.t), rtol=1e-2)
    assert np.max(np.abs(res.R / sol.radius_at(res.t) - 1.0)) < 2e-3
    np.testing.assert_allclose(res.aspect_ratio, 1.0, atol=2e-3)
    assert m.law.name == law


PI = parameter_set("table1-incompressible").parameters


@pytest.mark.parametrize("law, gp, t_end, dt", [
    ("garcia2017", {"g0": 0.05, "g_sigma": 0.0}, 2.0, 0.2),   # R = R0 exp(g0 t)
    ("yan2021", {}, 1.0, 0.05),
    pytest.param("araujo2004", {}, 1.0, 0.05, marks=pytest.mark.slow),
])
def test_plugin_laws_run_with_the_incompressible_model(law, gp, t_end, dt):
    """The incompressible tissue (Taylor-Hood) with plug-in laws: the law sees the
    principal radial state of sigma = mu B_e - p I with the pressure p, as the radial
    incompressible solver passes it; a sphere follows the radial incompressible solver
    (measured 1.5e-6 garcia2017 exponential, 3.5e-4 yan2021 at 2 days, 2.1e-4
    araujo2004)."""
    m = AxisymmetricModel(PI, Free(), 50.0, 50.0, h=10.0, growth=law, growth_parameters=gp)
    assert m.incompressible and not m._paper_tensor
    res = m.run(t_end, dt=dt, output_interval=t_end / 2, keep_snapshots=False)
    assert res.status == "success", res.message
    sol = simulate(PI, Free(), 50.0, t_end, model="incompressible",
                   output_interval=t_end / 2, growth=law, growth_parameters=gp,
                   options=SolverOptions(backend="numpy"))
    assert res.R[-1] > 1.05 * res.R[0]
    assert np.max(np.abs(res.R / sol.radius_at(res.t) - 1.0)) < 1e-3
    np.testing.assert_allclose(res.aspect_ratio, 1.0, atol=1e-3)
    if gp.get("g_sigma") == 0.0:
        np.testing.assert_allclose(res.R, 50.0 * np.exp(0.05 * res.t), rtol=1e-4)


def test_the_incompressible_principal_state_is_that_of_mu_B_e_minus_p():
    rng = np.random.default_rng(3)
    Fe = np.zeros((30, 3, 3))
    Fe[:, :2, :2] = np.eye(2) + 0.2 * rng.standard_normal((30, 2, 2))
    Fe[:, 2, 2] = 1.0 + 0.1 * rng.standard_normal(30)
    Fe *= np.abs(mat.det(Fe))[:, None, None] ** (-1.0 / 3.0)       # isochoric
    p = rng.uniform(0.5, 2.0, 30)
    fe_r, fe_t, s_rr, s_tt, N = mat.principal_radial_state(Fe, 1.0, None, p=p)
    B = Fe @ np.swapaxes(Fe, 1, 2)
    sig = B - p[:, None, None] * np.eye(3)
    np.testing.assert_allclose(s_tt, sig[:, 2, 2], atol=1e-12)
    sig_in = np.linalg.eigvalsh(sig[:, :2, :2])
    assert np.all(np.min(np.abs(sig_in - s_rr[:, None]), axis=1) < 1e-12)
    np.testing.assert_allclose(s_rr, cm.sigma_rr_incompressible(fe_r, p), atol=1e-12)
    np.testing.assert_allclose(s_tt, cm.sigma_tt_incompressible(fe_t, p), atol=1e-12)


def test_paper_law_through_the_mapping_equals_its_tensor_form_for_a_sphere():
    """A copy of the paper's law that is not recognised as the paper's goes through the
    principal-frame mapping; for a sphere (beta > 0) it must give the same growth up to
    the discretisation (a discrete sphere is radially symmetric only to O(h^p), so the
    meridional and hoop stretches at a quadrature point differ slightly), and both agree
    with the radial solver."""
    copy = GrowthLaw(name="paper-copy", rates=lambda *a: paper_rates(*a),
                     uses=("eta", "k", "beta", "K"))
    m1, r1 = _axisym(P2, "paper", {}, 0.5, 0.02)
    m2, r2 = _axisym(P2, copy, {}, 0.5, 0.02)
    assert m1._paper_tensor and not m2._paper_tensor
    sol = _radial(P2, "paper", {}, 0.5)
    for r in (r1, r2):
        np.testing.assert_allclose(r.R, sol.radius_at(r.t), rtol=2e-3)
    np.testing.assert_allclose(r2.R, r1.R, rtol=1e-3)
    d = np.abs(m2.Fg - m1.Fg).max(axis=(2, 3))[m1.tumour_el]
    assert np.sqrt(np.mean(d ** 2)) < 3e-3 and d.max() < 2e-2     # 2.0e-3, 1.3e-2 measured


@pytest.mark.slow
def test_mapped_and_tensor_paper_law_converge_together_under_mesh_refinement():
    """The local difference of F_g between the two paths is a discretisation effect: it
    falls under refinement (measured RMS 2.0e-3, 7.6e-4, 4.6e-4 at h = 10, 7, 5 um)."""
    copy = GrowthLaw(name="paper-copy", rates=lambda *a: paper_rates(*a),
                     uses=("eta", "k", "beta", "K"))
    rms = []
    for h in (10.0, 7.0, 5.0):
        m1, _ = _axisym(P2, "paper", {}, 0.5, 0.02, h=h)
        m2, _ = _axisym(P2, copy, {}, 0.5, 0.02, h=h)
        d = np.abs(m2.Fg - m1.Fg).max(axis=(2, 3))[m1.tumour_el]
        rms.append(np.sqrt(np.mean(d ** 2)))
    assert rms[0] > 1.5 * rms[1] > 1.5 * 1.2 * rms[2], rms


def test_law_models_and_parameters_are_honoured():
    only_inc = GrowthLaw(name="inc-only", rates=paper_rates, models=("incompressible",),
                         refusal="test refusal")
    with pytest.raises(ParameterError, match="test refusal"):
        AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0, growth=only_inc)
    with pytest.raises(ParameterError, match="'g00'"):
        AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0, growth="garcia2017",
                          growth_parameters={"g00": 0.1})
    m = AxisymmetricModel(P1, Gel(0.87), 50.0, 50.0, h=15.0, growth="budday2015",
                          growth_parameters={"G_w": 2.0})
    assert m.theta.tolist() == [2.0, 1.0, 0.0]   # G_w; J_crit, one_sided at defaults
    assert m.max_time_step() == math.inf            # budday does not read eta
    assert AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0).max_time_step() \
        == pytest.approx(2.0 / (P1.eta * P1.K))


def test_a_law_returning_nan_is_reported_as_a_breakdown_naming_the_law():
    def nan_after_half_a_day(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi,
                             R, tumour, theta):
        gamma = 0.3 + 0.0 * c
        with np.errstate(divide="ignore"):
            gamma = gamma / (J_g < 1.1)                   # inf once J_g reaches 1.1
        return gamma, 0.0 * c, 0.0 * c

    law = GrowthLaw(name="blows-up", rates=nan_after_half_a_day, uses=())
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0, growth=law)
    res = m.run(1.0, dt=0.1, output_interval=0.5, keep_snapshots=False)
    assert res.status == "breakdown"
    assert "'blows-up'" in res.message and "non-finite" in res.message
    assert "t = 0.3" in res.message                   # J_g = e^{0.3 t} passes 1.1 there


def test_spheroid_run_with_a_growth_table(tmp_path):
    cfg = {"model": "compressible", "parameter_set": "table1-compressible",
           "initial": {"R0": 50.0}, "load": {"kind": "free"},
           "time": {"t_end": 1.0, "output_interval": 0.5}, "solver": {"dt": 0.1},
           "geometry": {"kind": "axisymmetric", "shape": "sphere", "h": 15.0},
           "growth": {"law": "garcia2017", "g0": 0.05, "g_sigma": 0.0}}
    path = tmp_path / "garcia.toml"
    path.write_text(to_toml(cfg))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader((out / "radius.csv").open()))
    t = np.array([float(r["t"]) for r in rows])
    R = np.array([float(r["R"]) for r in rows])
    np.testing.assert_allclose(R, 50.0 * np.exp(0.05 * t), rtol=1e-3)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["growth_law"] == "garcia2017"
    assert summary["growth_parameters"] == {"g0": 0.05, "g_sigma": 0.0}
    assert "eta" in summary["ignored_parameters"]
