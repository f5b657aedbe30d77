"""spheroid fit says when a best value is on a search bound, names the search spread for
what it is, and adds profile-likelihood intervals with --profile."""

from __future__ import annotations

import json

import numpy as np
import pytest

import spheroid as sp
from spheroid.calibration import FreeParameter
from spheroid.cli import main
from spheroid.model.loads import Free

FAST = sp.SolverOptions(N=16, dt_max=0.25)


def test_at_bound_on_the_parameter_scale():
    p = FreeParameter("eta", 0.1, 10.0)           # log: range 2 decades, 1 % = 0.02
    assert p.at_bound(0.1) == "low"
    assert p.at_bound(0.1 * 10 ** 0.019) == "low"
    assert p.at_bound(0.1 * 10 ** 0.021) is None
    assert p.at_bound(9.999) == "high"           # the gamma_c
    assert p.at_bound(1.0) is None
    q = FreeParameter("beta", 0.0, 0.5, scale="linear")   # 1 % = 0.005
    assert q.at_bound(0.0) == "low" and q.at_bound(0.004) == "low"
    assert q.at_bound(0.006) is None and q.at_bound(0.496) == "high"


def _config(tmp_path, high: float):
    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0 ** 2)
    times = np.array([0.0, 2.0, 4.0, 6.0])
    s = sp.simulate(p, Free(), 40.0, 6.0, t_eval=times, options=FAST, output_interval=None)
    csv = tmp_path / "mine.csv"
    R = s.radius_at(times) * (1 + 0.02 * np.array([0.0, 1.0, -0.5, 0.8]))  # "noise"
    csv.write_text("t,radius\n" + "".join(f"{t},{r}\n" for t, r in
                                          zip(times, R, strict=True)))
    cfg = tmp_path / "fit.toml"
    cfg.write_text(f"""
name = "user"
[solver]
N = 16
dt_max = 0.25
[fixed]
k = 2.5
gamma_c = 0.8
L = 65.0
beta = 0.0
[[stage]]
name = "fit"
[stage.parameters]
eta = {{ low = 0.1, high = {high} }}
[stage.search]
method = "grid"
grid = {{ points = 5, levels = 2, refine_points = 3 }}
[[stage.curves]]
file = "mine.csv"
condition = "mine"
""")
    return cfg


def test_fit_warns_about_a_value_on_its_bound(tmp_path, capsys):
    # truth eta = 0.8 lies above the upper bound 0.5: the best fit must sit on it
    out = tmp_path / "o"
    assert main(["fit", str(_config(tmp_path, 0.5)), "--out", str(out), "--workers", "1",
                 "--quiet", "--no-figures"]) == 0
    printed = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["at_bound"] == {"eta": "high"}
    assert s["stages"][0]["at_bound"] == {"eta": "high"}
    assert len(s["warnings"]) == 1 and "eta" in s["warnings"][0]
    assert "warning:" in printed and "eta" in printed and "upper search bound" in printed
    # the spread of the search is named as such, never as a range of the parameter
    assert "near_optimal_ranges" not in s["stages"][0]
    assert "not a confidence interval" in s["stages"][0]["search_spread_note"]
    assert "search spread" in printed


def test_fit_inside_the_bounds_has_no_warning_and_profile_adds_intervals(tmp_path,
                                                                        capsys):
    out = tmp_path / "o"
    assert main(["fit", str(_config(tmp_path, 5.0)), "--out", str(out), "--workers", "1",
                 "--quiet", "--profile", "--profile-points", "5"]) == 0
    printed = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert s["warnings"] == [] and s["at_bound"] == {"eta": None}
    ident = s["identifiability"]["parameters"]["eta"]
    assert ident["classification"] == "identifiable"
    lo, hi = ident["interval"]
    assert lo < 0.8 < hi and lo > 0.2 and hi < 3.0
    # the profile is of the Gaussian likelihood: its maximum (re-optimised from the ERR
    # minimum of the fit) lies inside the interval, the grid fit of ERR close to it
    assert lo < ident["best"] < hi
    assert s["identifiability"]["best"]["eta"] == pytest.approx(ident["best"])
    assert ident["best"] == pytest.approx(s["parameters"]["eta"], rel=0.2)  # coarse grid
    assert "identifiable" in printed
    assert (out / "profile_fit.png").stat().st_size > 1000
    assert (out / "fit_fit.png").stat().st_size > 1000
