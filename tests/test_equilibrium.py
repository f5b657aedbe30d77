"""Verification of the equilibrium solver (paper Sec. 5.2.3, Supplement E).

Tolerances against the time-dependent solver: the incompressible time solver is second
order in space (its long-time radius at N = 50 and N = 100 differ by ≈ 4× the N = 100 –
N = 200 difference), so its N = 100 error is ≈ |R_50 − R_100|/3. We require the shooting
R_eq to lie within 0.5 |R_50 − R_100| of R_100 (1.5× the estimated error) and within
0.1 |R_50 − R_100| of the Richardson extrapolation (4 R_100 − R_50)/3.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model import constitutive as cm
from spheroid.radial.equilibrium import (
    admits_equilibrium,
    cubic_H,
    cubic_roots,
    equilibrium_radius,
    pressure_threshold,
    shoot,
)
from spheroid.radial.solvers.options import SolverOptions

T1 = sp.parameter_set("table1-incompressible").parameters            # beta = 0 already
T2 = sp.parameter_set("table2-incompressible").parameters.replace(beta=0.0)


def _order(Ns, values, ref=None):
    """Observed order from successive differences (or errors against ref)."""
    v = np.asarray(values)
    e = np.abs(np.diff(v)) if ref is None else np.abs(v - ref)
    Ns = np.asarray(Ns[1:] if ref is None else Ns, dtype=float)
    return -np.polyfit(np.log(Ns), np.log(e), 1)[0]


# ------------------------------------------------------------------ cubic and derivation
@pytest.mark.parametrize("A", [0.9565, 1.0, 1.2, 1.5, 2.0, 5.0, 50.0, 1e4])
def test_cubic_roots_are_the_positive_real_roots(A):
    ref = np.roots([-1 / 3, A, 0.0, -7 / 6])
    ref = np.sort(ref[(abs(ref.imag) < 1e-9) & (ref.real > 0)].real)
    got = cubic_roots(A)
    assert len(got) == len(ref)
    np.testing.assert_allclose(got, ref, rtol=1e-10)
    for x in got:
        assert abs(cubic_H(x, A)) < 1e-10 * max(1.0, A * x * x)


def test_cubic_fold_and_stress_free_root():
    # positive roots exist iff A^3 >= 7/8; x = 1 is a root iff A = 3/2
    Af = (7 / 8) ** (1 / 3)
    assert cubic_roots(Af * (1 - 1e-9)) == ()
    assert len(cubic_roots(Af * (1 + 1e-6))) == 2
    assert cubic_roots(1.5)[0] == pytest.approx(1.0, abs=1e-13)


def test_paper_cubic_matches_force_balance_and_zero_growth():
    """H(x)/x^2 = gamma/(eta c) with p = f_er^2 + F_ext + J (Supplement E.1-E.4)."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        x, c, k, F, J = rng.uniform(0.2, 1.5), rng.uniform(0.01, 1), rng.uniform(0.5, 6), \
            rng.uniform(0, 2), -rng.uniform(0, 3)
        fe_t = math.sqrt(x)
        fe_r = cm.fe_r_incompressible(fe_t)
        p = fe_r**2 + F + J
        gamma = cm.growth_rate_incompressible(c, p, fe_r, fe_t, 1.3, k)
        A = 0.5 * k * c * c + 1.5 - F - J
        assert cubic_H(x, A) / x**2 == pytest.approx(gamma / (1.3 * c), rel=1e-10, abs=1e-12)


# ------------------------------------------------------------------ threshold
def test_pressure_threshold_and_admits():
    assert pressure_threshold(3.5) == 1.75
    with pytest.raises(ParameterError, match="'k'"):
        pressure_threshold(-1.0)
    assert admits_equilibrium(T2, sp.Pressure(1.7))[0]
    ok, why = admits_equilibrium(T2, sp.Pressure(1.8))
    assert not ok and why.startswith("shrinks")
    ok, why = admits_equilibrium(T2, sp.Free())
    assert not ok and why.startswith("free-growth")
    assert admits_equilibrium(T1, sp.Gel(5.0, 50.0))[0]


def test_pressure_just_below_and_above_k_half_numerically():
    Pc = pressure_threshold(T2.k)
    R = [equilibrium_radius(T2, sp.Pressure(Pc * (1 - d))).R_eq for d in (1e-1, 1e-2, 1e-3)]
    assert all(r is not None and r > 0 for r in R)
    assert R[0] > R[1] > R[2]          # R_eq -> 0 as P_ext -> k/2 from below
    assert R[2] < 10.0
    for d in (1e-3, 1e-1):             # above: the shooting itself finds no equilibrium
        res = equilibrium_radius(T2, sp.Pressure(Pc * (1 + d)), check_threshold=False)
        assert res.status == "shrinks" and res.R_eq is None
    assert equilibrium_radius(T2, sp.Pressure(2 * Pc)).status == "shrinks"


def test_free_growth_has_no_equilibrium_and_bad_inputs():
    assert equilibrium_radius(T1, sp.Free()).status == "free-growth"
    assert equilibrium_radius(T1, sp.Gel(0.0), 50.0).status == "free-growth"
    with pytest.raises(ParameterError, match="beta = 0"):
        equilibrium_radius(T1.replace(beta=0.1), sp.Gel(0.3), 50.0)
    with pytest.raises(ParameterError, match="quadrature"):  # no cubic in the compressible model
        equilibrium_radius(T1.replace(K=10.0), sp.Gel(0.3), 50.0, quadrature="right")
    with pytest.raises(ParameterError, match="root"):
        equilibrium_radius(T1, sp.Gel(0.3), 50.0, root="largest")
    with pytest.raises(ParameterError, match="R0"):
        equilibrium_radius(T1, sp.Gel(0.3))


# ------------------------------------------------------------------ the equilibrium itself
def test_equilibrium_satisfies_zero_growth_and_force_balance():
    errs, Ns = [], (250, 500, 1000)
    for N in Ns:
        res = equilibrium_radius(T1, sp.Gel(0.32), 50.0, N=N)
        assert res.ok and res.root_choices["held"] == 0
        # gamma = 0 at every node (the cubic is gamma = 0 multiplied by x^2/(eta c))
        assert np.abs(res.gamma).max() < 1e-9
        # d sigma_rr/dr + (2/r)(sigma_rr - sigma_tt) = 0, central differences inside
        r, srr, stt = res.r, res.sigma_rr, res.sigma_tt
        h = r[1] - r[0]
        fb = (srr[2:] - srr[:-2]) / (2 * h) + 2 / r[1:-1] * (srr[1:-1] - stt[1:-1])
        errs.append(np.abs(fb[r[1:-1] >= 0.05 * r[-1]]).max())   # fixed r-window
        assert res.sigma_rr[-1] == pytest.approx(-res.F_ext, abs=1e-14)   # sigma_rr(R) = -F
        assert res.fe_theta[0] == 1.0 and 0 < res.fe_theta.min() <= 1.0 + 1e-6
    assert _order(Ns, errs, ref=0.0) > 1.8


def test_R_eq_converges_under_shooting_refinement():
    Ns = (250, 500, 1000, 2000)
    trap = [equilibrium_radius(T1, sp.Gel(0.32), 50.0, N=N).R_eq for N in Ns]
    right = [equilibrium_radius(T1, sp.Gel(0.32), 50.0, N=N, quadrature="right").R_eq
             for N in Ns]
    assert _order(Ns, trap) > 1.8          # predictor-corrector trapezoid: 2nd order
    assert 0.8 < _order(Ns, right) < 1.3   # the paper's right-endpoint rule: 1st order
    assert abs(trap[-1] - trap[-2]) < 1e-6 * trap[-1]


def test_monotone_in_load_and_k_and_gel_above_R0():
    cH = [0.05, 0.1, 0.32, 0.82, 2.0, 10.0]
    Rg = [equilibrium_radius(T1, sp.Gel(c), 50.0, N=800).R_eq for c in cH]
    assert np.all(np.diff(Rg) < 0)
    for R0 in (20.0, 50.0, 150.0):
        for c in (0.1, 1.0, 10.0):
            assert equilibrium_radius(T1, sp.Gel(c), R0, N=800).R_eq > R0
    P = [0.1, 0.35, 0.65, 1.0, 1.5]
    Rp = [equilibrium_radius(T2, sp.Pressure(v), N=800).R_eq for v in P]
    assert np.all(np.diff(Rp) < 0)
    ks = [1.0, 2.0, 3.5, 6.0]
    Rk_gel = [equilibrium_radius(T1.replace(k=k), sp.Gel(0.32), 50.0, N=800).R_eq for k in ks]
    Rk_p = [equilibrium_radius(T2.replace(k=k), sp.Pressure(0.45), N=800).R_eq for k in ks]
    assert np.all(np.diff(Rk_gel) > 0) and np.all(np.diff(Rk_p) > 0)


def test_root_choices_are_recorded_and_agree_on_the_physical_branch():
    a = equilibrium_radius(T2, sp.Pressure(0.45), root="smallest")
    b = equilibrium_radius(T2, sp.Pressure(0.45), root="continuous")
    assert a.R_eq == pytest.approx(b.R_eq, rel=1e-12)
    assert a.root_choices["two_roots"] == a.N        # both roots exist at every node r > 0
    # far from the equilibrium the march leaves the admissible set and the paper's
    # "keep the previous value" rule is used and counted
    off = shoot(T1, sp.Gel(10.0, 50.0).traction(52.0), 52.0, 2000)
    assert off.n_held > 0 and off.residual < 0


# ------------------------------------------------------------------ vs. the time solver
def _long_time(par, load, R0, T, N):
    s = sp.simulate(par, load, R0, T, output_interval=T / 10, options=SolverOptions(N=N))
    assert s.ok, s.message
    return s


def _check_against_time_solver(par, load, R0, T):
    eq = equilibrium_radius(par, load, R0)
    assert eq.ok
    s50, s100 = _long_time(par, load, R0, T, 50), _long_time(par, load, R0, T, 100)
    R50, R100 = s50.R[-1], s100.R[-1]
    spread = abs(R50 - R100)
    assert abs(s100.R[-1] - s100.R[-2]) < 0.05 * spread     # reached its long-time limit
    assert abs(eq.R_eq - R100) < 0.5 * spread
    assert abs(eq.R_eq - (4 * R100 - R50) / 3) < 0.1 * spread
    fe = {}
    for N, s in ((50, s50), (100, s100)):
        fe[N] = s.fields["fe_theta"][-1]
    fe50 = np.interp(s100.xi, s50.xi, fe[50])
    fe_eq = np.interp(s100.xi * eq.R_eq, eq.r, eq.fe_theta)
    assert np.abs(fe[100] - fe_eq).max() < 0.5 * np.abs(fe50 - fe[100]).max()
    return eq.R_eq, R50, R100


def test_gel_1pc_matches_long_time_limit():
    _check_against_time_solver(T1, sp.Gel(0.82), 50.0, 150.0)


@pytest.mark.slow
@pytest.mark.parametrize("par,load,R0,T", [
    (T1, sp.Gel(0.32), 50.0, 250.0),
    (T2, sp.Pressure(0.45), 100.0, 400.0),
    (T2, sp.Pressure(0.65), 100.0, 300.0),
    (T1.replace(k=1.0), sp.Gel(2.0), 50.0, 200.0),
])
def test_more_cases_match_long_time_limit(par, load, R0, T):
    _check_against_time_solver(par, load, R0, T)


@pytest.mark.slow
def test_time_solver_shrinks_above_threshold():
    Pc = pressure_threshold(T2.k)
    s = sp.simulate(T2, sp.Pressure(1.3 * Pc), 100.0, 400.0, output_interval=10.0,
                    options=SolverOptions(N=50))
    assert s.status == "vanished" or s.R[-1] < 0.2 * 100.0
    assert np.all(np.diff(s.R) <= 1e-12)


# ------------------------------------------------------------------ phase diagrams + CLI
def test_phase_diagram_dataset(tmp_path):
    from spheroid.analysis.phase import phase_diagram

    ds = phase_diagram(T2, [1.0, 3.5, 0.0], P_ext=[0.3, 0.6, 2.0], N=400)
    assert ds.R_eq.dims == ("k", "P_ext")
    st = ds.status.attrs["flag_meanings"].split()
    assert st[int(ds.status.sel(k=3.5, P_ext=2.0))] == "shrinks"          # 2.0 > 1.75
    assert st[int(ds.status.sel(k=3.5, P_ext=0.6))] == "equilibrium"
    assert st[int(ds.status.sel(k=0.0, P_ext=0.3))] == "failed"           # k = 0: recorded
    assert "k" in str(ds.message.sel(k=0.0, P_ext=0.3).values)
    np.testing.assert_allclose(ds.P_threshold[:2], ds.k[:2] / 2)
    ds.to_netcdf(tmp_path / "p.nc")


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


BASE = """model = "incompressible"
[parameters]
eta = 0.8
k = 2.5
gamma_c = 0.8
D = 4225.0
beta = {beta}
[initial]
R0 = 50.0
[load]
{load}
"""


def test_cli_one_case_and_grid(tmp_path, capsys):
    from spheroid.cli.equilibrium import main

    cfg = _write(tmp_path, BASE.format(beta=0.0, load='kind = "gel"\nc_H = 0.32')
                 + "[equilibrium]\nN = 500\n")
    assert main(["equilibrium", str(cfg), "--out", str(tmp_path / "one")]) == 0
    out = json.loads((tmp_path / "one" / "equilibrium.json").read_text())
    assert out["status"] == "equilibrium" and 197 < out["R_eq"] < 198
    rows = (tmp_path / "one" / "profile.csv").read_text().splitlines()
    assert rows[0].startswith("r_um,fe_theta") and len(rows) == 502

    cfg = _write(tmp_path, BASE.format(beta=0.0, load='kind = "pressure"\nP_ext = 2.0'))
    assert main(["equilibrium", str(cfg), "--out", str(tmp_path / "none")]) == 0
    out = json.loads((tmp_path / "none" / "equilibrium.json").read_text())
    assert out["R_eq"] is None and out["status"] == "shrinks"

    grid = BASE.format(beta=0.0, load='kind = "gel"\nc_H = 0.32') + \
        "[equilibrium]\nN = 300\n[grid]\nk_half = [0.5, 1.25]\nc_H = [0.3, 1.0]\n"
    assert main(["equilibrium", str(_write(tmp_path, grid)), "--out",
                 str(tmp_path / "grid")]) == 0
    import xarray as xr
    ds = xr.open_dataset(tmp_path / "grid" / "phase.nc")
    assert ds.R_eq.shape == (2, 2) and bool((ds.R_eq > 50).all())
    assert (tmp_path / "grid" / "phase.png").stat().st_size > 1000
    assert json.loads((tmp_path / "grid" / "phase.json").read_text())["counts"]["equilibrium"] == 4


@pytest.mark.parametrize("beta,load,model,match", [
    (0.1, 'kind = "gel"\nc_H = 0.32', "incompressible", "beta = 0"),
    (0.0, 'kind = "free"', "incompressible", "free growth has no finite equilibrium"),
    (0.1, 'kind = "gel"\nc_H = 0.32', "compressible", "beta = 0"),
])
def test_cli_bad_input_says_what_the_method_assumes(tmp_path, capsys, beta, load, model, match):
    from spheroid.cli.equilibrium import main

    text = BASE.format(beta=beta, load=load).replace('"incompressible"', f'"{model}"')
    if model == "compressible":
        text = text.replace(f"beta = {beta}", f"beta = {beta}\nK = 10.0")
    assert main(["equilibrium", str(_write(tmp_path, text)), "--out", str(tmp_path)]) == 2
    assert match in capsys.readouterr().err


def test_cli_compressible_one_case_writes_R_eq_status_and_threshold(tmp_path):
    from spheroid.cli.equilibrium import main
    from spheroid.radial.equilibrium import pressure_threshold

    text = BASE.format(beta=0.0, load='kind = "pressure"\nP_ext = 1.3').replace(
        '"incompressible"', '"compressible"').replace("beta = 0.0", "beta = 0.0\nK = 10.0")
    text += "[equilibrium]\nN = 200\n"
    assert main(["equilibrium", str(_write(tmp_path, text)), "--out",
                 str(tmp_path / "c")]) == 0
    out = json.loads((tmp_path / "c" / "equilibrium.json").read_text())
    # P_ext = 1.3 > k/2 = 1.25 but below the compressible threshold: an equilibrium
    assert out["status"] == "equilibrium" and out["model"] == "compressible"
    assert out["R_eq"] > 0
    assert out["threshold_P_ext"] == pytest.approx(pressure_threshold(2.5, 10.0))
    header = (tmp_path / "c" / "profile.csv").read_text().splitlines()[0]
    assert header.startswith("r_um,fe_theta") and header.endswith("J_e")
    gel = text.replace('kind = "pressure"\nP_ext = 1.3', 'kind = "gel"\nc_H = 0.32')
    assert main(["equilibrium", str(_write(tmp_path, gel)), "--out",
                 str(tmp_path / "g")]) == 0
    out = json.loads((tmp_path / "g" / "equilibrium.json").read_text())
    assert out["status"] == "equilibrium" and out["R_eq"] > 50.0
    assert "threshold_P_ext" not in out


def test_figure8_command_writes_data_and_figures(tmp_path):
    from spheroid.analysis.phase import figure8

    files = figure8(tmp_path, k_half=(0.5, 2.0), c_H=(0.1, 1.0), P_ext=(0.5, 3.0), N=200)
    names = {f.name for f in files}
    assert {"figure8_gel.nc", "figure8_pressure.nc", "figure8A_gel.png",
            "figure8B_pressure.png", "figure8C_profiles.png", "figure8D_profiles.png",
            "figure8_profiles.nc"} <= names
    import xarray as xr
    ds = xr.open_dataset(tmp_path / "figure8_pressure.nc")
    st = ds.status.attrs["flag_meanings"].split()
    # P_ext = 3 is above k/2 for both k/2 = 0.5 and 2: no equilibrium there
    assert all(st[int(v)] == "shrinks" for v in ds.status.sel(P_ext=3.0).values)
    assert ds.attrs["gamma_c"] == 0.7 and ds.attrs["L_um"] == 65.0
