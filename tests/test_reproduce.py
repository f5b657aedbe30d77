"""`spheroid reproduce` and the qualitative statements of the paper's Section 5, each checked
on freshly computed data (coarse grid N = 24, 100 days, one process).

The statements (and where the paper makes them):

* free growth continues without bound (Sec. 5.1.1, 5.2.3, Discussion);
* σ_N tensile in the core, compressive at the rim in free growth; compressive everywhere
  in a gel (Sec. 5.1.2, Fig. 3);
* γ → 0 uniformly in a gel with β = 0 (Sec. 5.1.2, Fig. 4B);
* γ < 0 in the core and > 0 at the rim under 5000 Pa with β > 0 (Fig. 4D, 7F);
* the equilibrium size increases with β and with k (gel and pressure; Sec. 5.2.1-5.2.2);
* small k (k = 1) shrinks the tumour under 5000 Pa but not in the gel (Sec. 5.2.1);
* larger γ_c inhibits and larger L promotes growth (Sec. 5.2.4);
* compressible: J_e > 1 in the core, < 1 at the rim in free growth (Sec. 5.2.2, Fig. 7G);
  smaller K gives larger tumours (Sec. 5.2.4, Fig. 9).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from spheroid.analysis.studies import (
    case_study,
    paper_base,
    paper_study,
    parameter_study,
    quick_options,
)
from spheroid.cli import main
from spheroid.core.errors import ParameterError

OPT = quick_options().replace(backend="numpy")


def _study(name, case, values, model="incompressible", t_end=100.0):
    return paper_study(name, model, case, values=values, options=OPT, t_end=t_end,
                       workers=1)


@pytest.fixture(scope="module")
def k_studies():
    return {case: _study("k", case, (1.0, 2.5, 4.0)) for case in ("free", "gel-0.7%",
                                                                   "5000Pa")}


@pytest.fixture(scope="module")
def beta_studies():
    return {case: _study("beta", case, (0.0, 0.06, 0.15)) for case in ("gel-0.7%", "5000Pa")}


@pytest.fixture(scope="module")
def profiles():
    cases = {}
    for case in ("free", "gel-0.7%", "gel-1%"):
        p, ld, R0 = paper_base(case, "incompressible")
        cases[case] = (p, ld, R0, "incompressible")
    return case_study(cases, 30.0, options=OPT, profile_times=(20.0,), workers=1)


# ----------------------------------------------------------------------------------------
# the command


def test_reproduce_quick_fig3_writes_promised_files_and_reuses_cache(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--only", "fig3", "--quick",
                 "--workers", "1", "--quiet"]) == 0
    index = json.loads((out / "index.json").read_text())
    assert set(index["figures"]) == {"fig3"}
    for f in ("fig3.png", "fig3.pdf", "fig3.nc"):
        assert (out / f).stat().st_size > 0
        assert f in index["figures"]["fig3"]["files"]
    cached = sorted((out / "data").glob("*.nc"))
    assert len(cached) == 1
    mtime = cached[0].stat().st_mtime_ns
    assert main(["reproduce", "--out", str(out), "--only", "fig3", "--quick",
                 "--workers", "1"]) == 0
    assert "1 cached, 0 to compute" in capsys.readouterr().err
    assert cached[0].stat().st_mtime_ns == mtime


def test_reproduce_rejects_unknown_figure(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig99"]) == 2
    assert "fig99" in capsys.readouterr().err


def check_reproduce_index(index, out, names) -> None:
    """Every requested figure was produced: files present and non-empty, none failed and
    none marked missing (every module a figure needs is part of the package)."""
    assert set(index["figures"]) == set(names)
    for name, entry in index["figures"].items():
        assert "error" not in entry, (name, entry.get("error"))
        assert "missing" not in entry, (name, entry.get("missing"))
        assert entry["files"], name
        for f in entry["files"]:
            assert (out / f).is_file() and (out / f).stat().st_size > 0, f


@pytest.mark.slow
def test_reproduce_quick_everything(tmp_path):
    """``spheroid reproduce --quick``: every figure is produced."""
    from spheroid.analysis.reproduce import figure_names

    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--quick", "--quiet"]) == 0
    index = json.loads((out / "index.json").read_text())
    check_reproduce_index(index, out, figure_names())


# ----------------------------------------------------------------------------------------
# the study functions


def test_parameter_study_layout_and_load_parameter():
    p, ld, R0 = paper_base("5000Pa", "incompressible")
    ds = parameter_study(p, "P_ext", (0.3, 0.65), ld, R0, 4.0, options=OPT,
                         profile_times=(2.0, 4.0), workers=1)
    assert ds["R"].dims == ("value", "time")
    assert ds["sigma_N"].dims == ("value", "profile_time", "xi")
    assert list(ds["value"].values) == [0.3, 0.65]
    assert list(ds["status"].values) == ["success", "success"]
    # σ_rr(R) = -P_ext: σ_N at the rim is more compressive under the larger pressure
    assert ds["sigma_N"].isel(value=1, profile_time=-1, xi=-1) < \
        ds["sigma_N"].isel(value=0, profile_time=-1, xi=-1)
    with pytest.raises(ParameterError, match="c_H"):
        parameter_study(p, "c_H", (0.3,), ld, R0, 1.0, options=OPT, workers=1)
    with pytest.raises(ParameterError, match="cannot sweep"):
        parameter_study(p, "mu", (0.3,), ld, R0, 1.0, options=OPT, workers=1)


# ----------------------------------------------------------------------------------------
# Section 5, statement by statement


def test_free_growth_continues_without_bound(k_studies):
    R = k_studies["free"]["R"]
    for v in R["value"].values:
        r = R.sel(value=v).values
        assert np.all(np.diff(r) > 0), f"k = {v}: R must increase throughout"
        # still growing at day 100 at a rate that is not small against the gel's
        rate_end = r[-1] - r[-2]
        assert rate_end > 0.5, f"k = {v}: dR/dt(100) = {rate_end} um/day"
    gel = k_studies["gel-0.7%"]["R"].sel(value=2.5).values
    assert abs(gel[-1] - gel[-2]) < 1e-2 * (R.sel(value=2.5).values[-1] -
                                            R.sel(value=2.5).values[-2])


def test_sigma_N_tensile_core_compressive_rim_free_and_compressive_in_gel(profiles):
    sN = profiles["sigma_N"].isel(profile_time=0)
    free = sN.sel(case="free").values
    assert free[0] > 0 > free[-1]
    for gel in ("gel-0.7%", "gel-1%"):
        assert sN.sel(case=gel).max() < 0, gel
    # stiffer gel: more compressive and more uniform
    g07, g1 = sN.sel(case="gel-0.7%").values, sN.sel(case="gel-1%").values
    assert g1.mean() < g07.mean()
    assert np.ptp(g1) < np.ptp(g07)


def test_gamma_vanishes_uniformly_in_gel_with_beta_zero(beta_studies):
    ds = beta_studies["gel-0.7%"]
    g = ds["gamma"].sel(value=0.0).isel(profile_time=-1).values
    assert np.max(np.abs(g)) < 1e-3  # 1/day; ~0.5/day at the start


def test_gamma_negative_core_positive_rim_with_beta_under_pressure(beta_studies):
    ds = beta_studies["5000Pa"]
    for beta in (0.06, 0.15):
        g = ds["gamma"].sel(value=beta).isel(profile_time=-1).values
        assert g[0] < 0 < g[-1], f"beta = {beta}"
    R = ds["R"].sel(value=0.06).values
    assert abs(R[-1] - R[-2]) < 1e-3 * R[-1]  # ... even at the equilibrium size


def test_equilibrium_size_increases_with_beta(beta_studies):
    for case, ds in beta_studies.items():
        R_end = ds["R"].isel(time=-1).values
        assert np.all(np.diff(R_end) > 0), (case, R_end)


def test_equilibrium_size_increases_with_k_and_small_k_shrinks_only_under_pressure(
        k_studies):
    for case in ("gel-0.7%", "5000Pa"):
        R_end = k_studies[case]["R"].isel(time=-1).values
        assert np.all(np.diff(R_end) > 0), (case, R_end)
    pr = k_studies["5000Pa"]["R"].sel(value=1.0).values
    assert pr[-1] < 0.05 * pr[0]  # k/2 = 0.5 < P_ext = 0.65: shrinks towards zero
    gel = k_studies["gel-0.7%"]["R"].sel(value=1.0).values
    assert gel[-1] > gel[0]  # the gel never shrinks the tumour below its initial size
    ok = k_studies["5000Pa"]["R"].sel(value=2.5).values  # k/2 > P_ext: finite size
    assert ok[-1] > ok[0]


def test_uptake_inhibits_and_diffusion_promotes_growth():
    gc = _study("gamma_c", "gel-0.7%", (0.4, 1.6), t_end=40.0)
    L = _study("L", "gel-0.7%", (40.0, 120.0), t_end=40.0)
    assert gc["R"].isel(time=-1, value=1) < gc["R"].isel(time=-1, value=0)
    assert L["R"].isel(time=-1, value=1) > L["R"].isel(time=-1, value=0)


def test_compressible_J_e_stretched_core_compressed_rim_in_free_growth():
    ds = _study("beta", "free", (0.0,), model="compressible", t_end=30.0)
    J = ds["J_e"].isel(value=0, profile_time=-1).values
    assert J[0] > 1 > J[-1]


def test_compressible_smaller_K_gives_larger_tumours():
    for case in ("gel-0.7%", "5000Pa"):
        ds = _study("K", case, (5.0, 30.0), model="compressible", t_end=60.0)
        R_end = ds["R"].isel(time=-1).values
        assert R_end[0] > R_end[1], (case, R_end)
