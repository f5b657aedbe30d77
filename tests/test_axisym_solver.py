"""Verification of the axisymmetric finite-element solver: consistent tangent, exact
elastic solutions, the gel domain against the analytic gel traction, agreement with the
radial solver for a sphere, sphericity, and observed orders of convergence."""

import math

import numpy as np
import pytest

pytest.importorskip("skfem")

from spheroid import simulate  # noqa: E402
from spheroid.axisym import material as mat  # noqa: E402
from spheroid.axisym.mesh import section_mesh  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.core.errors import ParameterError, SolverError  # noqa: E402
from spheroid.model import constitutive as cm  # noqa: E402
from spheroid.model.loads import Free, Gel, Pressure  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402

P1 = parameter_set("table1-compressible").parameters      # K = 10, beta = 0
P2 = parameter_set("table2-compressible").parameters      # K = 30, beta = 0.08


def test_mesh_volume_and_tags():
    for a, c in ((50.0, 50.0), (60.0, 35.0)):
        sm = section_mesh(a, c, 8.0, gel_extent=4.0)
        from skfem import Basis, ElementTriP2
        b = Basis(sm.mesh, ElementTriP2(), intorder=4, elements=sm.tumour_elements)
        X = b.global_coordinates().view(np.ndarray)
        V = 4 * math.pi * float(np.sum(X[0] * b.dx))
        assert V == pytest.approx(4 / 3 * math.pi * a * a * c, rel=2e-5)
        assert {"axis", "equator", "surface", "outer"} <= set(sm.mesh.boundaries)
        assert len(sm.tumour_elements) + len(sm.gel_elements) == sm.mesh.t.shape[1]
    with pytest.raises(ParameterError, match="'h'"):
        section_mesh(50.0, 50.0, 40.0)


@pytest.mark.parametrize("load, wall", [(Pressure(0.4), 49.0), (Gel(0.8), None)])
def test_assembled_tangent_matches_finite_differences(load, wall):
    m = AxisymmetricModel(P1, load, 50.0, 40.0, h=15.0, wall_z=wall)
    rng = np.random.default_rng(0)
    te = m.tumour_el
    m.Fg[te, :, 0, 0] += 0.05 * rng.random(m.Fg[te].shape[:2])
    m.Fg[te, :, 0, 1] += 0.03 * rng.random(m.Fg[te].shape[:2])
    m.Fg[te, :, 2, 2] += 0.04
    u = np.zeros(m.ndof)
    u[m.free] = 0.5 * rng.standard_normal(m.free.size)
    u[m.fixed] = 0.0
    _, Kmat = m.residual(u)
    v = np.zeros(m.ndof)
    v[m.free] = rng.standard_normal(m.free.size)
    eps = 1e-6
    fd = (m.residual(u + eps * v, False)[0] - m.residual(u - eps * v, False)[0]) / (2 * eps)
    Kv = Kmat @ v
    assert np.max(np.abs(Kv - fd)[m.free]) < 1e-6 * np.max(np.abs(Kv))


@pytest.mark.parametrize("a, c", [(50.0, 50.0), (60.0, 35.0)])
def test_uniform_pressure_gives_the_homogeneous_elastic_solution(a, c):
    """Growth off: any ellipsoid under a follower pressure P is compressed uniformly,
    K(J - 1) = -P, with its shape (aspect ratio) unchanged."""
    P = 0.65
    # solved to round-off: the check is that the discrete space holds the exact solution
    m = AxisymmetricModel(P1, Pressure(P), a, c, h=10.0, newton_tol=1e-13)
    m.solve_equilibrium()
    q = m.quadrature_fields()
    J = 1.0 - P / P1.K
    np.testing.assert_allclose(q["J_e"], J, rtol=1e-10)
    np.testing.assert_allclose(q["sigma_rr"], -P, atol=1e-9)
    np.testing.assert_allclose(q["sigma_tt"], -P, atol=1e-9)
    er, ez = m.extents()
    assert er == pytest.approx(a * J ** (1 / 3), rel=1e-10)
    assert ez == pytest.approx(c * J ** (1 / 3), rel=1e-10)


def test_gel_domain_reproduces_the_analytic_gel_traction():
    """A sphere grown isotropically by 30 % in volume (growth law off) inside the gel
    domain: the tumour is under the uniform pressure of the gel, which must be the
    analytic traction of a neo-Hookean gel, F_ext(R) = c_H/2 (5 - R0(R0^3 + 4R^3)/R^4)."""
    c_H = 0.87
    m = AxisymmetricModel(P1, Gel(c_H), 50.0, 50.0, h=7.0)
    m.Fg[m.tumour_el] = 1.3 ** (1 / 3) * np.eye(3)
    m.solve_equilibrium()
    q = m.quadrature_fields()
    F_an = cm.gel_traction(m.radius(), c_H, 50.0)
    assert -np.mean(q["sigma_N"]) == pytest.approx(F_an, rel=3e-3)
    assert np.std(q["sigma_N"]) < 0.02 * F_an


def _compare_with_radial(params, load, t_end, h, dt, tol_R, tol_prof):
    m = AxisymmetricModel(params, load, 50.0, 50.0, h=h)
    res = m.run(t_end, dt=dt, output_interval=t_end / 2, keep_snapshots=False)
    assert res.status == "success", res.message
    sol = simulate(params, load, 50.0, t_end, model="compressible", output_interval=t_end)
    R_rad = sol.radius_at(res.t)
    np.testing.assert_allclose(res.R, R_rad, rtol=tol_R)
    # a sphere stays a sphere
    np.testing.assert_allclose(res.aspect_ratio, 1.0, atol=2e-3)
    q = m.quadrature_fields()
    xi = q["rho"] / sol.R[-1]
    for name in ("J_e", "sigma_rr", "sigma_tt", "c"):
        ref = np.interp(xi, sol.xi, sol.profile(name, t_end))
        scale = max(np.ptp(sol.profile(name, t_end)), 1e-2)
        err = np.abs(q[name] - ref) / scale
        assert err.max() < tol_prof, (name, err.max())
        assert np.sqrt(np.mean(err ** 2)) < tol_prof / 3, (name, err)
    return res, sol


def test_free_growth_of_a_sphere_matches_the_radial_solver():
    _compare_with_radial(P1, Free(), 3.0, 10.0, 0.05, 5e-3, 0.1)


def test_growth_under_pressure_matches_the_radial_solver():
    _compare_with_radial(P1, Pressure(0.65), 2.0, 10.0, 0.05, 5e-3, 0.1)


def test_growth_with_rearrangement_matches_the_radial_solver():
    """beta > 0 exercises the tensor rearrangement beta dev(C_e) end to end."""
    _compare_with_radial(P2, Free(), 1.0, 10.0, 0.02, 5e-3, 0.15)


def test_growth_in_a_gel_matches_the_radial_solver():
    _compare_with_radial(P1, Gel(0.87), 2.0, 10.0, 0.05, 5e-3, 0.15)


@pytest.mark.slow
@pytest.mark.parametrize("load", [Free(), Gel(0.87), Pressure(0.65)])
def test_ten_days_within_one_percent_of_the_radial_solver(load):
    _compare_with_radial(P1, load, 10.0, 7.0, 0.05, 1e-2, 0.15 if isinstance(load, Gel) else 0.1)


def test_far_wall_changes_nothing_and_a_near_wall_flattens():
    free = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0)
    far = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, wall_z=500.0)
    near = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, wall_z=55.0)
    rf = free.run(2.0, dt=0.1, keep_snapshots=False)
    rw = far.run(2.0, dt=0.1, keep_snapshots=False)
    rn = near.run(2.0, dt=0.1, keep_snapshots=False)
    np.testing.assert_allclose(rw.R, rf.R, rtol=1e-12)
    assert rn.extent_z[-1] < 55.0 * 1.01
    assert rn.aspect_ratio[-1] < 0.95
    assert near.wall_force() > 0


def _observed_order(values, ratio=2.0):
    e1 = abs(values[0] - values[1])
    e2 = abs(values[1] - values[2])
    return math.log(e1 / e2) / math.log(ratio)


def test_time_convergence_order_and_the_stability_limit():
    """Observed order ~1 for both schemes over dt = 0.2 .. 0.05 day: the nutrient's
    initial transient (rate gamma_c + pi^2 D/R0^2 ~ 30 /day) keeps the Heun/BDF2 scheme in
    its stiff regime at these steps; it is still several times more accurate."""
    R = {"euler": [], "heun": []}
    for scheme in R:
        for dt in (0.2, 0.1, 0.05):
            m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0, scheme=scheme,
                                  newton_tol=1e-8)   # differences of R: solve tightly
            R[scheme].append(m.run(2.0, dt=dt, keep_snapshots=False,
                                   start_halvings=0).R[-1])   # uniform steps
    order = _observed_order(R["euler"])
    assert 0.8 < order < 1.3, (R, order)
    assert 0.8 < _observed_order(R["heun"]) < 2.2
    assert abs(R["heun"][1] - R["heun"][2]) < 0.5 * abs(R["euler"][1] - R["euler"][2])
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0)
    with pytest.raises(ParameterError, match="stability limit"):
        m.run(1.0, dt=0.3)
    m.run(0.1, dt=0.1, keep_snapshots=False)
    with pytest.raises(SolverError, match="already"):
        m.run(0.1, dt=0.1)


@pytest.mark.slow
def test_mesh_convergence_of_the_radius():
    R = []
    for h in (20.0, 10.0, 5.0):
        m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=h, newton_tol=1e-8)
        R.append(m.run(2.0, dt=0.05, keep_snapshots=False).R[-1])
    order = _observed_order(R)
    print(f"mesh convergence: R(2 days) = {R} for h = 20, 10, 5 um: order {order:.2f}")
    assert order > 1.5, (R, order)


def test_plate_contact_penalty_converges():
    """Growth off, a sphere grown isotropically to 1.2x its volume between plates at
    z = +-52 um (free extent 53.1 um): the plate force converges like 1/k in the penalty
    k and the surface stays behind the plates."""
    force = []
    for penalty in (30.0, 300.0, 3000.0):
        m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=10.0, wall_z=52.0,
                              wall_penalty=penalty, newton_tol=1e-9)
        m.Fg[m.tumour_el] = 1.2 ** (1 / 3) * np.eye(3)
        m.solve_equilibrium()
        assert m.extents()[1] < 52.0 + 0.05
        force.append(m.wall_force())
    assert force[2] > 0
    ratio = (force[1] - force[0]) / (force[2] - force[1])
    assert ratio == pytest.approx(10.0, rel=0.2)


@pytest.mark.slow
def test_heun_is_more_than_first_order_after_the_nutrient_transient():
    """From a state past the initial nutrient transient (1 day at dt = 0.01), one more day
    at dt = 0.2 .. 0.025: Euler is first order, Heun/BDF2 clearly higher (measured
    1.41, 1.46 for successive pairs: pre-asymptotic, the nutrient's diffusive rate
    pi^2 D/R^2 ~ 12 /day still makes dt = 0.2 stiff)."""
    import copy

    base = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0, newton_tol=1e-8)
    base.run(1.0, dt=0.01, keep_snapshots=False)
    orders = {}
    for scheme in ("heun", "euler"):
        R = []
        for dt in (0.2, 0.1, 0.05, 0.025):
            m = copy.deepcopy(base)
            m.scheme = scheme
            m._u_prev = m._c_prev = None
            for i in range(round(1.0 / dt)):
                m.step(dt, i * dt)
            R.append(m.radius())
        orders[scheme] = [_observed_order(R[i:i + 3]) for i in range(2)]
    assert all(0.9 < o < 1.15 for o in orders["euler"]), orders
    assert all(o > 1.3 for o in orders["heun"]), orders


def test_a_failed_step_is_retried_with_a_smaller_step():
    """A step whose solve breaks down is undone and redone with half the step; a step
    that cannot be taken at any size ends the run as a reported breakdown."""
    ref = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0).run(
        1.0, dt=0.1, keep_snapshots=False, start_halvings=0)
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0)
    step, calls = m.step, []

    def flaky(dt, t):
        calls.append(dt)
        if len(calls) == 3:
            raise SolverError("injected failure")
        step(dt, t)

    m.step = flaky
    res = m.run(1.0, dt=0.1, keep_snapshots=False, start_halvings=0)
    assert res.status == "success" and res.stats["retries"] == 1
    assert calls[3] == pytest.approx(0.05)           # the retry used half the step
    assert max(calls[-3:]) == pytest.approx(0.1)     # and the step grew back
    assert res.R[-1] == pytest.approx(ref.R[-1], rel=1e-3)

    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0)

    def broken(dt, t):
        raise SolverError("injected failure")

    m.step = broken
    res = m.run(1.0, dt=0.1, keep_snapshots=False, max_halvings=3)
    assert res.status == "breakdown" and "retried 3 times" in res.message
    assert "injected failure" in res.message


def test_batched_assembly_equals_scikit_fem_forms():
    """The residual and tangent of the time loop are assembled by batched element
    products on a fixed CSR pattern (100x faster than scikit-fem's BilinearForm here,
    benchmarks/axisym.py); for the same stress and tangent they equal scikit-fem's
    LinearForm / BilinearForm assembly of int P:grad(v) 2 pi R and int grad(v):A:grad(u)."""
    from skfem import BilinearForm, LinearForm, asm

    m = AxisymmetricModel(P1, Gel(0.8), 50.0, 45.0, h=12.0)    # volume terms only
    rng = np.random.default_rng(2)
    m.Fg[m.tumour_el] += 0.05 * rng.random(m.Fg[m.tumour_el].shape) * np.eye(3)
    u = np.zeros(m.ndof)
    u[m.free] = 0.3 * rng.standard_normal(m.free.size)
    F = m.deformation_gradient(u)
    P = np.moveaxis(mat.block_components(mat.piola(F, m.Fg, m.mu, m.Kb)), -1, 0)
    A = np.moveaxis(mat.tangent(F, m.Fg, m.mu, m.Kb), (-2, -1), (0, 1))

    def comps(w, x):
        g = w.grad
        return np.stack((g[0, 0], g[0, 1], g[1, 0], g[1, 1], w[0] / x[0]))

    @LinearForm
    def internal(v, w):
        return np.einsum("keq,keq->eq", w.P, comps(v, w.x)) * w.x[0]

    @BilinearForm
    def stiffness(du, v, w):
        return np.einsum("kleq,leq,keq->eq", w.A, comps(du, w.x), comps(v, w.x)) * w.x[0]

    res, K = m.residual(u)
    np.testing.assert_allclose(res, asm(internal, m.bu, P=P), atol=1e-10 * np.abs(res).max())
    Kf = asm(stiffness, m.bu, A=A).tocsr()
    assert abs(K - Kf).max() < 1e-10 * abs(Kf).max()


def test_an_imposed_legendre_mode_is_measured_back():
    for l in (2, 4, 6):
        m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, mode=(l, 0.01))
        a = m.surface_modes()
        assert a[l] == pytest.approx(0.01, rel=1e-4)
        assert max(abs(v) for k, v in a.items() if k != l) < 1e-12
    unperturbed = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0).surface_modes()
    assert max(abs(v) for v in unperturbed.values()) < 1e-12
    for bad in ((3, 0.01), (2, 0.3)):
        with pytest.raises(ParameterError, match="mode"):
            section_mesh(50.0, 50.0, 10.0, mode=bad)


@pytest.mark.slow
def test_imposed_modes_grow_at_mesh_independent_rates_faster_for_larger_l():
    """Free sphere, 1 % P_2 or P_4 perturbation: the amplitude grows, at a rate over
    days 4-10 that two meshes agree on (measured 0.128/0.126 and 0.229/0.233 /day for
    h = 10/6.25 um), and P_4 grows faster than P_2 (tools/axisym_modes.py)."""
    rates = {}
    for h in (10.0, 6.25):
        for l in (2, 4):
            m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=h, mode=(l, 0.01))
            m.solve_equilibrium(0.0)
            a = {}
            for k in range(100):
                m.step(0.1, 0.1 * k)
                if k + 1 in (40, 100):
                    a[k + 1] = m.surface_modes()[l]
            rates[h, l] = math.log(a[100] / a[40]) / 6.0
    for l in (2, 4):
        assert rates[10.0, l] > 0.05
        assert rates[10.0, l] == pytest.approx(rates[6.25, l], rel=0.05), rates
    assert rates[6.25, 4] > 1.5 * rates[6.25, 2], rates


@pytest.mark.slow
@pytest.mark.parametrize("load", [Gel(0.87), Pressure(0.65)])
def test_thirty_days_within_1e3_of_the_radial_solver(load):
    """Gel and pressure: the sphere stays within 1e-3 of the radial solver to day 30 at
    the default mesh (the free sphere does not: its shape instability, below)."""
    m = AxisymmetricModel(P1, load, 50.0, 50.0)
    res = m.run(30.0, dt=0.1, output_interval=1.0, keep_snapshots=False)
    assert res.status == "success", res.message
    sol = simulate(P1, load, 50.0, 30.0, model="compressible", output_interval=1.0)
    np.testing.assert_allclose(res.R, sol.radius_at(res.t), rtol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("wall, t_end", [(None, 30.0), (60.0, 9.0)])
def test_the_finest_mesh_runs_as_far_as_the_coarse_ones(wall, t_end):
    """No breakdown on refinement: the free sphere at h = 5 um, dt = 0.1 stopped at day
    28.6 before the line search and the step retries; between plates every mesh
    reaches day 9 (and stops at day 9.6-9.7: the Lagrangian mesh, docs)."""
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=5.0, wall_z=wall)
    res = m.run(t_end, dt=0.1, output_interval=t_end / 3, keep_snapshots=False)
    assert res.status == "success", res.message
    assert res.t[-1] == t_end


# ---------------------------------------------------------------- incompressible model
PI = parameter_set("table1-incompressible").parameters      # K = None


def test_incompressible_pressure_gives_the_homogeneous_solution():
    """Growth off, follower pressure P on an ellipsoid: no deformation at all and
    p = mu + P, sigma = -P I (sigma = B_e - p I)."""
    m = AxisymmetricModel(PI, Pressure(0.65), 50.0, 40.0, h=10.0, newton_tol=1e-13)
    m.solve_equilibrium()
    assert np.abs(m.u).max() < 1e-10
    np.testing.assert_allclose(m.pres, 1.65, rtol=1e-10)
    q = m.quadrature_fields()
    np.testing.assert_allclose(q["sigma_rr"], -0.65, atol=1e-9)
    np.testing.assert_allclose(q["sigma_tt"], -0.65, atol=1e-9)


def test_incompressible_mixed_jacobian_matches_finite_differences():
    m = AxisymmetricModel(PI, Pressure(0.4), 50.0, 40.0, h=15.0, wall_z=45.0)
    rng = np.random.default_rng(5)
    te = m.tumour_el
    m.Fg[te, :, 0, 0] += 0.05 * rng.random(m.Fg[te].shape[:2])
    m.Fg[te, :, 0, 1] += 0.03 * rng.random(m.Fg[te].shape[:2])
    m.Fg[te, :, 2, 2] += 0.04
    z = np.concatenate([np.zeros(m.ndof), 1.0 + 0.1 * rng.standard_normal(m.npres)])
    z[m.free] = 0.5 * rng.standard_normal(m.free.size)
    _, K = m.residual(z)
    v = np.zeros_like(z)
    v[m._free_z] = rng.standard_normal(m._free_z.size)
    eps = 1e-6
    fd = (m.residual(z + eps * v, False)[0] - m.residual(z - eps * v, False)[0]) / (2 * eps)
    Kv = K @ v
    assert np.max(np.abs(Kv - fd)[m._free_z]) < 1e-6 * np.max(np.abs(Kv))
    # without the follower pressure the saddle-point Jacobian is symmetric (an energy)
    g = AxisymmetricModel(PI, Gel(0.8), 50.0, 40.0, h=15.0)
    g.Fg[g.tumour_el, :, 0, 1] += 0.03 * rng.random(g.Fg[g.tumour_el].shape[:2])
    zg = np.concatenate([np.zeros(g.ndof), 1.0 + 0.1 * rng.standard_normal(g.npres)])
    zg[g.free] = 0.3 * rng.standard_normal(g.free.size)
    _, Kg = g.residual(zg)
    assert abs(Kg - Kg.T).max() < 1e-10 * abs(Kg).max()


@pytest.mark.parametrize("load", [Free(), Pressure(0.65), Gel(0.87)])
def test_incompressible_sphere_matches_the_radial_incompressible_solver(load):
    """Taylor-Hood P2-P1 tumour: the sphere's R(t) against the radial incompressible
    solver (the paper's fitted model) over 2 days, and it stays a sphere."""
    m = AxisymmetricModel(PI, load, 50.0, 50.0, h=10.0)
    res = m.run(2.0, dt=0.05, output_interval=1.0, keep_snapshots=False)
    assert res.status == "success", res.message
    sol = simulate(PI, load, 50.0, 2.0, model="incompressible", output_interval=1.0)
    np.testing.assert_allclose(res.R, sol.radius_at(res.t), rtol=1e-3)
    np.testing.assert_allclose(res.aspect_ratio, 1.0, atol=2e-3)
    # the constraint holds weakly (tested against the P1 pressures): on average to the
    # solver tolerance, pointwise to the discretisation error (4 % at h = 10 um)
    F5 = m._F5(m.u)[m.tumour_el]
    detF = (F5[..., 0] * F5[..., 3] - F5[..., 1] * F5[..., 2]) * F5[..., 4]
    Jg = mat.det(m.Fg[m.tumour_el])
    w = m.w[m.tumour_el]
    assert abs(np.sum((detF - Jg) * w)) < 1e-5 * np.sum(Jg * w)     # newton_tol
    assert np.abs(m.quadrature_fields()["J_e"] - 1.0).max() < 0.06


def test_incompressible_constraint_stays_tight_over_a_week():
    """Without the kappa stabilisation J_e drifted inside elements (|J_e - 1| = 0.9 at
    day 5, h = 10 um) and the run broke down at day 5-6; with it J_e stays within 1 %
    and R within 1e-3 of the radial incompressible solver."""
    m = AxisymmetricModel(PI, Free(), 50.0, 50.0, h=10.0)
    res = m.run(7.0, dt=0.1, output_interval=7.0, keep_snapshots=False)
    assert res.status == "success", res.message
    assert np.abs(m.quadrature_fields()["J_e"] - 1.0).max() < 0.01
    sol = simulate(PI, Free(), 50.0, 7.0, model="incompressible", output_interval=7.0)
    assert res.R[-1] == pytest.approx(sol.R[-1], rel=1e-3)


def test_the_half_section_is_the_same_body_and_admits_odd_modes():
    """half=True meshes -c <= z <= c (no mirror plane): a sphere has the quarter
    section's volume and grows identically; an imposed P_3 is measured back."""
    q = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0)
    hm = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, half=True)
    assert hm.radius() == pytest.approx(q.radius(), rel=1e-12)
    assert hm.extents() == pytest.approx(q.extents(), rel=1e-12)
    rq = q.run(1.0, dt=0.1, keep_snapshots=False)
    rh = hm.run(1.0, dt=0.1, keep_snapshots=False)
    np.testing.assert_allclose(rh.R, rq.R, rtol=1e-7)
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, half=True, mode=(3, 0.01))
    a = m.surface_modes()
    assert a[3] == pytest.approx(0.01, rel=1e-4)
    assert max(abs(v) for k, v in a.items() if k != 3) < 1e-12
    with pytest.raises(ParameterError, match="quarter"):
        AxisymmetricModel(P1, Free(), 50.0, 50.0, h=12.0, half=True, wall_z=60.0)


@pytest.mark.slow
def test_an_odd_mode_grows_at_a_mesh_independent_rate():
    """P_3 on the half section: its growth rate over days 4-10 agrees on two meshes
    (measured 0.193/0.192 /day for h = 10/6.25 um; tools/axisym_modes.py --half)."""
    rates = []
    for h in (10.0, 6.25):
        m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=h, half=True, mode=(3, 0.01))
        m.solve_equilibrium(0.0)
        a = {}
        for k in range(100):
            m.step(0.1, 0.1 * k)
            if k + 1 in (40, 100):
                a[k + 1] = m.surface_modes()[3]
        rates.append(math.log(a[100] / a[40]) / 6.0)
    assert rates[0] > 0.05
    assert rates[0] == pytest.approx(rates[1], rel=0.05), rates


def test_a_degenerate_tangent_is_a_reported_breakdown_not_a_crash():
    """A tangent that cannot be factorised (here: an element whose growth tensor has
    collapsed) is a SolverError naming what failed, which the time loop retries or
    reports, instead of SuperLU's RuntimeError escaping from run()."""
    m = AxisymmetricModel(P1, Free(), 50.0, 50.0, h=15.0)
    m.Fg[0] = 0.0
    with np.errstate(all="ignore"), pytest.raises(SolverError, match="tangent stiffness"):
        m._factorize(m.u)
