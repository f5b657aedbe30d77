"""Integration: TOML configs and the command line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import spheroid as sp
from spheroid.cli import main
from spheroid.io.config import example_config_paths, load_config

ISSUE_EXAMPLE = """
model = "incompressible"
[parameters]
eta = 0.8
k = 2.5
gamma_c = 0.8
D = 4225.0
beta = 0.0
[initial]
R0 = 50.0
[load]
kind = "gel"
c_H = 0.32
[time]
t_end = 25.0
output_interval = 1.0
[solver]
N = 30
"""


def test_issue_example_config(tmp_path):
    cfg = load_config(_write(tmp_path, ISSUE_EXAMPLE))
    assert cfg.model == "incompressible" and cfg.R0 == 50.0
    assert cfg.load == sp.Gel(0.32) and cfg.t_end == 25.0 and cfg.options.N == 30
    # the resolved config round-trips
    again = load_config(_write(tmp_path, cfg.to_toml(), "again.toml"))
    assert again == cfg


def test_parameter_set_fills_and_condition(tmp_path):
    cfg = load_config(_write(tmp_path, """
parameter_set = "table2-compressible"
[parameters]
beta = 0.0
[initial]
R0 = 100.0
[load]
condition = "5000Pa"
removed_at = 5.0
[time]
t_end = 8.0
"""))
    assert cfg.model == "compressible" and cfg.parameters.K == 30.0 and cfg.parameters.beta == 0
    assert isinstance(cfg.load, sp.Protocol)
    assert cfg.load.load_at(1.0) == sp.Pressure(0.65) and cfg.load.load_at(5.0) == sp.Free()


@pytest.mark.parametrize("edit, words", [
    (("[time]\nt_end = 25.0", "[time]\nt_end = -1.0"), ["t_end", "> 0"]),
    (("R0 = 50.0", "R0 = 0.0"), ["R0", "> 0"]),
    (('kind = "gel"', 'kind = "glue"'), ["kind", "glue", "'free'"]),
    (("eta = 0.8", "eta = -0.8"), ["eta", "out of range"]),
    (("eta = 0.8", "etta = 0.8"), ["etta", "did you mean 'eta'"]),
    (("c_H = 0.32", "c_H = 0.32\nP_ext = 1.0"), ["P_ext", "Valid: kind, c_H"]),
    (("beta = 0.0", "beta = 0.0\nK = 10.0"), ["'K'", "compressible"]),
    (('model = "incompressible"', 'model = "elastic"'), ["model", "elastic"]),
    (("[solver]\nN = 30", "[solver]\nN = 3"), ["'N'", ">= 8"]),
    (("[solver]\nN = 30", "[solver]\nn = 30"), ["'n'", "did you mean 'N'"]),
    (("[initial]", "[initials]"), ["initials"]),
])
def test_bad_config_names_key(tmp_path, edit, words):
    text = ISSUE_EXAMPLE.replace(*edit)
    assert text != ISSUE_EXAMPLE
    with pytest.raises(sp.ConfigError) as exc:
        load_config(_write(tmp_path, text))
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_compressible_requires_K(tmp_path):
    text = ISSUE_EXAMPLE.replace('"incompressible"', '"compressible"')
    with pytest.raises(sp.ConfigError, match="needs .*'K'"):
        load_config(_write(tmp_path, text))


def test_bundled_examples_load():
    names = example_config_paths()
    for required in ("default", "free", "gel-0.7", "gel-1", "gel-release", "pressure"):
        assert required in names
        load_config(names[required])


def test_cli_run_writes_outputs(tmp_path, capsys):
    cfg = _write(tmp_path, ISSUE_EXAMPLE.replace("t_end = 25.0", "t_end = 5.0"))
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    for f in ("radius.csv", "solution.nc", "solution.png", "config.toml", "summary.json"):
        assert (out / f).is_file(), f
    lines = (out / "radius.csv").read_text().splitlines()
    assert lines[0] == "t,R" and len(lines) == 7
    ds = xr.open_dataset(out / "solution.nc")
    for name in ("R", "fe_r", "fe_theta", "J_e", "rho", "sigma_rr", "sigma_tt", "sigma_N",
                 "p", "gamma", "v", "c", "W", "g_r", "g_theta", "J_g", "r",
                 "E_w", "E_c", "Q", "D_rearrangement", "influx", "energy_residual"):
        assert name in ds.variables, name
    assert ds.attrs["status"] == "success" and ds["R"].attrs["units"] == "um"
    np.testing.assert_allclose(ds["R"].values[0], 50.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "success"
    # the resolved config re-runs to the same result
    ds.close()
    cfg2 = load_config(out / "config.toml")
    s = sp.simulate(cfg2.parameters, cfg2.load, cfg2.R0, cfg2.t_end, options=cfg2.options)
    assert s.R[-1] == pytest.approx(summary["R_final_um"], rel=1e-9)


def test_cli_bad_config_writes_nothing(tmp_path, capsys):
    cfg = _write(tmp_path, ISSUE_EXAMPLE.replace("c_H = 0.32", "c_H = -1.0"))
    out = tmp_path / "never"
    assert main(["run", str(cfg), "--out", str(out)]) == 2
    assert not out.exists()
    assert not list(tmp_path.glob(".never*"))
    assert "c_H" in capsys.readouterr().err


def test_console_script_default_run(tmp_path):
    """`spheroid run` with no CONFIG: the bundled Table 1 free-growth case (30 days)."""
    out = tmp_path / "default"
    res = subprocess.run([sys.executable, "-m", "spheroid.cli", "run", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "success" in res.stdout
    R = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1)
    assert R[0, 0] == 0 and R[-1, 0] == 30 and R[0, 1] == 75.0
    assert 400 < R[-1, 1] < 470  # paper Fig 2A: the free spheroid reaches ~450 um


def _write(folder: Path, text: str, name: str = "run.toml") -> Path:
    p = folder / name
    p.write_text(text)
    return p
