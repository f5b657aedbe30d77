"""Model comparison table: ΔAICc, Akaike weights, Δelpd with its se, Δlog Z, by hand."""

from __future__ import annotations

import json
import math

import pytest

from spheroid import ConfigError, DataError
from spheroid.calibration.compare import COLUMNS, compare_runs, format_table, read_run
from spheroid.cli import main


def _run(tmp_path, name, **kw):
    d = tmp_path / name
    d.mkdir()
    s = {"model": "incompressible", "n_data": 28, "n_params": 8, "ERR_best": 0.7,
         "AICc": 10.0, "elpd_loo": -100.0, "elpd_loo_se": 3.0, "log_evidence": None,
         "converged": True}
    s.update(kw)
    (d / "summary.json").write_text(json.dumps(s))
    return d


def test_table_by_hand(tmp_path):
    a = _run(tmp_path, "inc", AICc=10.0, elpd_loo=-100.0, elpd_loo_se=3.0,
             log_evidence=-110.0)
    b = _run(tmp_path, "comp", model="compressible", n_params=9, AICc=12.0,
             elpd_loo=-101.5, elpd_loo_se=4.0, log_evidence=-112.5, converged=False)
    rows = compare_runs([a, b])
    ra, rb = rows
    assert (ra["dAICc"], rb["dAICc"]) == (0.0, 2.0)
    # w = exp(-Δ/2)/Σ: 1/(1 + e^-1) and e^-1/(1 + e^-1)
    assert ra["akaike_weight"] == pytest.approx(1 / (1 + math.exp(-1)), rel=1e-12)
    assert ra["akaike_weight"] + rb["akaike_weight"] == pytest.approx(1.0)
    assert (ra["d_elpd"], rb["d_elpd"]) == (0.0, -1.5)
    # no posterior.nc: the unpaired standard error sqrt(3² + 4²) = 5, stated as such
    assert rb["d_elpd_se"] == pytest.approx(5.0) and rb["d_elpd_se_kind"] == "unpaired"
    assert ra["d_elpd_se_kind"] == "best"
    assert (ra["d_log_evidence"], rb["d_log_evidence"]) == (0.0, -2.5)
    assert rb["converged"] is False
    csv_text = format_table(rows, "csv")
    assert csv_text.splitlines()[0] == ",".join(COLUMNS)
    md = format_table(rows, "markdown")
    assert "| comp | compressible |" in md and "0.7311" in md


def test_fit_summaries_fill_the_aicc_columns_only(tmp_path):
    a = _run(tmp_path, "f1")
    b = _run(tmp_path, "f2")
    for d, aic in ((a, 5.0), (b, 3.0)):  # a `spheroid fit` summary: n, m, ERR, AICc
        (d / "summary.json").write_text(json.dumps({"model": "incompressible", "n": 28,
                                                    "m": 7, "ERR": 0.7, "AICc": aic}))
    rows = compare_runs([a, b])
    assert rows[0]["dAICc"] == 2.0 and rows[1]["dAICc"] == 0.0
    assert rows[0]["d_elpd"] is None and rows[0]["n_params"] == 7
    assert "elpd_loo" not in format_table(rows, "text")


def test_refusals_name_the_problem(tmp_path):
    a = _run(tmp_path, "a")
    b = _run(tmp_path, "b", n_data=44)
    with pytest.raises(DataError, match="different numbers of data points"):
        compare_runs([a, b])
    with pytest.raises(ConfigError, match="at least two"):
        compare_runs([a])
    with pytest.raises(DataError, match="no summary.json"):
        read_run(tmp_path / "missing")


def test_cli_compare_writes_the_table(tmp_path, capsys):
    a = _run(tmp_path, "inc", AICc=1.0)
    b = _run(tmp_path, "comp", AICc=4.0)
    out = tmp_path / "cmp.md"
    assert main(["compare", str(a), str(b), "--table-out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "dAICc" in printed and "comp" in printed
    assert out.read_text().startswith("| run |")
    assert main(["compare", str(a), str(b), "--table-out", str(tmp_path / "x.txt")]) == 2


def test_paired_standard_error_from_pointwise_loo(tmp_path):
    # two runs with posterior.nc: the se of Δelpd is the paired one of arviz.compare,
    # sqrt(n Var(elpd_a,i - elpd_b,i)), smaller than the unpaired sqrt(se_a² + se_b²)
    az = pytest.importorskip("arviz")
    import numpy as np

    rng = np.random.default_rng(0)
    n = 30
    base = rng.normal(-3.0, 1.0, n)                 # shared per-point difficulty
    runs = []
    for name, shift in (("a", 0.0), ("b", -0.05)):
        ll = base + shift + 0.02 * rng.standard_normal((2, 200, n))  # chains, draws, obs
        idata = az.from_dict(posterior={"theta": rng.standard_normal((2, 200))},
                             log_likelihood={"R": ll})
        loo = az.loo(idata, pointwise=True)
        d = _run(tmp_path, name, elpd_loo=float(loo.elpd_loo), elpd_loo_se=float(loo.se),
                 n_data=n)
        idata.to_netcdf(str(d / "posterior.nc"))
        runs.append((d, loo))
    rows = compare_runs([r[0] for r in runs])
    la, lb = (np.asarray(r[1].loo_i) for r in runs)
    paired = math.sqrt(n * np.var(la - lb))
    rb = rows[1]
    assert rb["d_elpd_se_kind"] == "paired"
    assert rb["d_elpd_se"] == pytest.approx(paired, rel=1e-6)
    assert rb["d_elpd_se"] < math.hypot(rows[0]["elpd_loo_se"], rb["elpd_loo_se"]) / 5
    assert rb["d_elpd"] == pytest.approx(float(np.sum(lb - la)), rel=1e-9)
