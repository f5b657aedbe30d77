"""Global sensitivity (``spheroid sensitivity``): Sobol indices of the Ishigami function
against their analytic values, Morris screening, and the command on a fit config."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from spheroid.calibration.sensitivity import morris_screening, sobol_indices

pytest.importorskip("SALib")

A, B = 7.0, 0.1


def _ishigami(X):
    return (np.sin(X[:, 0]) + A * np.sin(X[:, 1]) ** 2
            + B * X[:, 2] ** 4 * np.sin(X[:, 0]))


def _ishigami_exact():
    """Analytic first and total indices (Ishigami & Homma 1990; Sobol' & Levitan 1999)."""
    pi = math.pi
    v1 = 0.5 * (1 + B * pi ** 4 / 5) ** 2
    v2 = A ** 2 / 8
    v13 = B ** 2 * pi ** 8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def test_sobol_indices_of_the_ishigami_function():
    names = ["x1", "x2", "x3"]
    bounds = [(-math.pi, math.pi)] * 3
    res = sobol_indices(_ishigami, names, bounds, samples=4096, resamples=100, seed=1)
    s1, st = _ishigami_exact()
    for key, exact in (("S1", s1), ("ST", st)):
        est, hw = res[key][0], res[key + "_conf"][0]
        # within the bootstrap interval (95 %: 1.96 sd) widened to 3 sd, plus 0.01
        assert np.all(np.abs(est - exact) < 1.53 * hw + 0.01), (key, est, exact, hw)
        assert np.all(hw < 0.05), (key, hw)
    # a wrong estimator (e.g. ST taken as S1) would fail: x3 acts only through x1
    assert res["ST"][0, 2] > 0.2 and abs(res["S1"][0, 2]) < 0.03


def test_the_indices_and_half_widths_are_salibs():
    """sobol_analyse evaluates SALib's estimators and bootstrap as matrix products: the
    same numbers as SALib's own sobol.analyze, output by output."""
    from SALib.analyze import sobol

    from spheroid.calibration.sensitivity import _problem, sobol_analyse, sobol_design

    names, bounds = ["x1", "x2", "x3"], [(-math.pi, math.pi)] * 3
    U = sobol_design(names, bounds, 256, seed=5)
    Y = np.column_stack([_ishigami(U), np.exp(U[:, 0]) + U[:, 1] * U[:, 2]])
    got = sobol_analyse(names, bounds, U, Y, resamples=50, level=0.9, seed=7)
    for j in range(Y.shape[1]):
        want = sobol.analyze(_problem(names, bounds), Y[:, j], calc_second_order=False,
                             num_resamples=50, conf_level=0.9, seed=8)
        for k in ("S1", "S1_conf", "ST", "ST_conf"):
            np.testing.assert_allclose(got[k][j], want[k], rtol=0, atol=1e-12)


def test_morris_ranks_the_ishigami_inputs():
    res = morris_screening(_ishigami, ["x1", "x2", "x3"], [(-math.pi, math.pi)] * 3,
                           trajectories=200, seed=2)
    mu = res["mu_star"][0]
    assert mu[1] > mu[0] > 0 and mu[2] > 0     # x2 strongest (alone), x3 via x1
    assert res["sigma"][0, 2] > 0.5 * mu[2]    # x3 acts only in interaction


def test_sensitivity_command_on_a_fit_config(tmp_path, capsys):
    from test_inference import _config

    from spheroid.cli import main
    from spheroid.io.config import to_toml

    cfg = _config(tmp_path, seed=3)
    cfg["sensitivity"] = {"samples": 64, "resamples": 50}
    (tmp_path / "s.toml").write_text(to_toml(cfg))
    code = main(["sensitivity", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
                 "--workers", "1", "--quiet"])
    assert code == 0, capsys.readouterr()
    s = json.loads((tmp_path / "o" / "sensitivity.json").read_text())
    assert s["runs"] == 64 * 4 and s["parameters"] == ["k", "c_H"]
    # the free curve depends on k only: of the rows A, AB_k, AB_c_H, B of each base row
    # it is run at A (AB_c_H reuses it) and at B (AB_k reuses it)
    assert s["curve_runs"] == {"simulated": 64 * 4 * 2 - 2 * 64, "of": 64 * 4 * 2}
    rows = {(r["curve"], r["t"]): r for r in s["indices"]}
    # the free curve does not depend on the gel stiffness; R(0) = R0 depends on nothing
    late_free = rows[("free", 6.0)]
    assert late_free["ST"]["c_H"] == pytest.approx(0.0, abs=1e-9)
    assert late_free["ST"]["k"] > 0.9
    assert rows[("gel", 6.0)]["ST"]["c_H"] > 0.2
    assert rows[("free", 0.0)]["ST"]["k"] is None
    assert (tmp_path / "o" / "sensitivity.png").stat().st_size > 1000
    # resumed: same command again simulates nothing new and gives the same numbers
    assert main(["sensitivity", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
                 "--workers", "1", "--quiet", "--no-figures"]) == 0
    s2 = json.loads((tmp_path / "o" / "sensitivity.json").read_text())
    assert s2["indices"] == s["indices"]
    # Morris: a trajectory's step in c_H leaves the free curve's run to be reused
    cfg["sensitivity"] = {"method": "morris", "samples": 8, "resamples": 20}
    (tmp_path / "m.toml").write_text(to_toml(cfg))
    assert main(["sensitivity", str(tmp_path / "m.toml"), "--out", str(tmp_path / "m"),
                 "--workers", "1", "--quiet", "--no-figures"]) == 0
    m = json.loads((tmp_path / "m" / "sensitivity.json").read_text())
    assert m["runs"] == 8 * 3 and m["curve_runs"]["simulated"] < m["curve_runs"]["of"]
    late = {(r["curve"], r["t"]): r for r in m["indices"]}[("free", 6.0)]
    assert late["mu_star"]["c_H"] == 0.0 and late["mu_star"]["k"] > 0


def test_a_curve_reuses_the_runs_of_rows_that_differ_only_in_other_inputs():
    from spheroid.calibration.sensitivity import reused_rows, sobol_design

    N, names = 8, ["a", "b", "c"]
    U = sobol_design(names, [(0.0, 1.0)] * 3, N, seed=4)      # rows A, AB_a, AB_b, AB_c, B
    src = reused_rows(U, names, [{"a", "b", "c"}, {"a", "b"}, {"c", "x"}, set()])
    rows = np.arange(len(U))
    assert src[:, 0].tolist() == rows.tolist()                 # depends on everything
    block = rows // 5 * 5                                      # the block's row A
    # without c: AB_c is A (the only row that does not change a or b)
    want = np.where(rows % 5 == 3, block, rows)
    assert src[:, 1].tolist() == want.tolist()
    # only c: AB_a and AB_b are A; B and AB_c share B's c ... and AB_c's c is B's
    want = np.where(np.isin(rows % 5, [1, 2]), block, np.where(rows % 5 == 4, block + 3, rows))
    assert src[:, 2].tolist() == want.tolist()
    assert set(src[:, 3].tolist()) == {0}                      # depends on none: one run
    # every reused row has exactly the inputs of the row it reuses
    for c, used in enumerate([{"a", "b"}, {"c"}]):
        cols = [j for j, n in enumerate(names) if n in used]
        assert np.array_equal(U[src[:, c + 1]][:, cols], U[:, cols])


def test_a_failed_curve_is_replaced_in_its_own_values_only():
    from types import SimpleNamespace

    from spheroid.calibration.sensitivity import _response

    exps = [SimpleNamespace(R0=10.0), SimpleNamespace(R0=20.0)]
    Y = np.array([[10.0, 20.0, 20.0, 40.0],
                  [10.0, 30.0, np.nan, np.nan],     # the second curve failed
                  [10.0, 0.0, 20.0, 60.0]])         # the first curve vanished
    lin, n = _response(Y, exps, [2, 2], "linear", 1e-3)
    assert n == 1
    assert lin[1].tolist() == [10.0, 30.0, 20.0, 50.0]   # mean of the successful runs
    assert lin[0].tolist() == Y[0].tolist() and lin[2].tolist() == Y[2].tolist()
    log, _ = _response(Y, exps, [2, 2], "log", 1e-3)
    # ln R, a vanished radius floored at vanish_fraction x R0 of its curve
    assert log[2, 1] == pytest.approx(math.log(1e-3 * 10.0))
    assert log[1, :2] == pytest.approx(np.log([10.0, 30.0]))
    assert log[1, 3] == pytest.approx(0.5 * (math.log(40.0) + math.log(60.0)))


def test_bad_output_and_solver_settings_are_refused():
    from spheroid import ConfigError
    from spheroid.calibration.sensitivity import _settings

    with pytest.raises(ConfigError, match="output must be 'log' or 'linear'"):
        _settings({"output": "square"})
    with pytest.raises(ConfigError, match="solver must be a table"):
        _settings({"solver": 25})
    assert _settings({"solver": {"N": 15}})["solver"] == {"N": 15}
    assert _settings({})["max_steps"] == 100_000
    with pytest.raises(ConfigError, match="max_steps must be an integer >= 2"):
        _settings({"max_steps": 0})
