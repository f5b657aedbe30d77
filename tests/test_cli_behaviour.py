"""The command line as a user meets it: one error handler, output folders that are
checked first and never half-written or silently replaced, options that are honoured or
refused, units stated, the package conventions, figures that say what they show, and
the registry of the paper's figures."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_reproduce import check_reproduce_index

import spheroid as sp
from spheroid.cli import main
from spheroid.cli._output import MARKER, prepare_output

SMALL_RUN = """
model = "incompressible"
parameter_set = "table1-incompressible"
[initial]
R0 = 50.0
[load]
{load}
[time]
t_end = {t_end}
output_interval = {interval}
[solver]
N = 12
dt_max = 0.1
"""


def _cfg(tmp_path, load='kind = "free"', t_end=0.5, interval=0.25, name="run.toml"):
    path = tmp_path / name
    path.write_text(SMALL_RUN.format(load=load, t_end=t_end, interval=interval))
    return path


def _env():
    env = os.environ.copy()
    src = str(Path(sp.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")])
    return env


def _simulate_module():
    """The module spheroid.simulate (``import spheroid.radial.simulate as m`` gives the function
    ``spheroid.simulate``, as it always did)."""
    import importlib

    importlib.import_module("spheroid.radial.simulate")
    return sys.modules["spheroid.radial.simulate"]


def _one_error_line(err: str, command: str) -> None:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip() and "warning:" not in ln]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"spheroid {command}: error: "), err


# --------------------------------------------------------------------------- one handler
RUN_FILES = {"radius.csv", "solution.nc", "solution.png", "config.toml", "summary.json",
             MARKER}


@pytest.mark.parametrize("argv", [
    ["run", "{cfg}"],
    ["equilibrium", "equilibrium-gel-grid"],
    ["fit", "--paper", "gel-incompressible"],
    ["sweep", "{sweep}"],
    ["reproduce", "--only", "fig3"],
])
def test_unwritable_out_is_one_line_exit_2_in_every_command(tmp_path, capsys, argv):
    cfg = _cfg(tmp_path)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(cfg.read_text() + '[sweep]\ndesign = "list"\n[sweep.parameters]\n'
                     'k = [2.5]\n')
    argv = [a.format(cfg=cfg, sweep=sweep) for a in argv]
    for bad in ("/proc/x/out", str(cfg)):  # an unwritable place; an existing file
        assert main([*argv, "--out", bad]) == 2
        _one_error_line(capsys.readouterr().err, argv[0])
    assert not Path("/proc/x").exists()


def test_out_is_checked_before_any_computation(tmp_path, capsys, monkeypatch):
    simulate_module = _simulate_module()

    def boom(*a, **k):  # pragma: no cover - must not be reached
        raise AssertionError("simulated although --out is a file")

    monkeypatch.setattr(simulate_module, "simulate", boom)
    afile = tmp_path / "afile"
    afile.write_text("mine")
    assert main(["run", str(_cfg(tmp_path)), "--out", str(afile)]) == 2
    assert "existing file" in capsys.readouterr().err and afile.read_text() == "mine"


@pytest.mark.parametrize("text, words", [
    ("model = ", "not valid TOML"),
    ('parameter_set = "table1-incompressible"\n[initial]\nR0 = -1\n', "R0 (um) must be > 0"),
    (b"\xff\xfe not utf-8", "not a UTF-8 text file"),
])
def test_bad_files_are_one_line_errors(tmp_path, capsys, text, words):
    path = tmp_path / "bad.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    _one_error_line(err, "run")
    assert words in err and not (tmp_path / "o").exists()


def test_fit_params_file_with_bad_json_is_a_config_error(tmp_path, capsys):
    bad = tmp_path / "summary.json"
    bad.write_text("{not json")
    assert main(["fit", "--paper", "gel-incompressible", "--params", str(bad), "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    _one_error_line(err, "fit")
    assert "not valid JSON" in err


def test_interrupt_is_exit_130_with_a_line(tmp_path, capsys, monkeypatch):
    import spheroid.cli as cli

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "run_config", interrupted)
    out = tmp_path / "o"
    assert main(["run", str(_cfg(tmp_path)), "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists()  # `run` is not resumable: nothing is left behind


def test_internal_error_says_bug_and_where_the_traceback_is(tmp_path, capsys, monkeypatch):
    import spheroid.cli as cli

    def bug(*a, **k):
        raise TypeError("an internal slip")

    monkeypatch.setattr(cli, "run_config", bug)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert main(["run", str(_cfg(tmp_path)), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "internal error (a bug" in err and "Traceback" not in err
    written = Path(err.split("traceback written to ")[1].split(";")[0])
    assert "TypeError: an internal slip" in written.read_text()
    assert main(["--debug", "run", str(_cfg(tmp_path)), "--out", str(tmp_path / "o")]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_library_raises_spheroid_errors_for_user_conditions():
    from spheroid.calibration.objective import aicc, objective_value, relative_error

    with pytest.raises(sp.ParameterError, match="n > m"):
        aicc(1.0, 3, 2)
    with pytest.raises(sp.SpheroidError, match="unknown objective"):
        objective_value("nope", [1.0], [1.0])
    with pytest.raises(sp.DataError, match="differ in shape"):
        relative_error([1.0, 2.0], [1.0])


def test_equilibrium_domain_checks_live_in_the_library():
    from spheroid.radial.equilibrium import check_equilibrium_case as check

    p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0)
    check("incompressible", p, sp.Gel(0.3), 50.0)
    with pytest.raises(sp.ParameterError, match="beta = 0"):
        check("incompressible", p.replace(beta=0.1), sp.Gel(0.3), 50.0)
    with pytest.raises(sp.ParameterError, match="free growth has no finite"):
        check("incompressible", p, sp.Free(), 50.0)
    with pytest.raises(sp.ParameterError, match="protocol"):
        check("incompressible", p, sp.Protocol.release(sp.Gel(0.3), 2.0), 50.0)
    with pytest.raises(sp.ParameterError, match="R0"):
        check("incompressible", p, sp.Gel(0.3), None)
    src = (Path(sp.__file__).parent / "cli" / "equilibrium.py").read_text()
    assert "beta = 0 (no" not in src and "free growth has no finite" not in src


# --------------------------------------------------------------------------- output folders
def test_rerun_is_refused_and_overwrite_replaces(tmp_path, capsys):
    cfg, out = _cfg(tmp_path), tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} == RUN_FILES
    first = (out / "radius.csv").read_text()
    (out / "radius.csv").write_text("edited by hand")
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (out / "radius.csv").read_text() == "edited by hand"
    assert main(["run", str(cfg), "--out", str(out), "--quiet", "--overwrite"]) == 0
    assert (out / "radius.csv").read_text() == first
    assert json.loads((out / MARKER).read_text())["kind"] == "run"


def test_foreign_and_other_command_folders_are_refused(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my own file")
    for extra in ([], ["--overwrite"]):  # --overwrite never deletes unmarked folders
        assert main(["run", str(_cfg(tmp_path)), "--out", str(mine), *extra]) == 2
        assert "not written by spheroid" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "my own file"
    out = tmp_path / "run-out"
    assert main(["run", str(_cfg(tmp_path)), "--out", str(out), "--quiet"]) == 0
    with pytest.raises(sp.ConfigError, match="spheroid run`, not of `spheroid fit"):
        prepare_output(out, kind="fit")


def test_resumable_commands_resume_their_own_folder(tmp_path):
    with prepare_output(tmp_path / "f", kind="fit") as first:
        assert first.fresh and not first.resumed
        (first.path / "evaluations.jsonl").write_text("{}\n")
    with prepare_output(tmp_path / "f", kind="fit") as again:
        assert again.resumed and not again.fresh
    with pytest.raises(sp.ConfigError, match="spheroid fit`, not of `spheroid sweep"):
        prepare_output(tmp_path / "f", kind="sweep")
    with prepare_output(tmp_path / "f", kind="fit", overwrite=True) as fresh:
        assert fresh.fresh and not (fresh.path / "evaluations.jsonl").exists()


def test_failed_command_leaves_nothing(tmp_path, capsys, monkeypatch):
    simulate_module = _simulate_module()

    def fails(*a, **k):
        raise sp.SolverError("the solver refused")

    monkeypatch.setattr(simulate_module, "simulate", fails)
    out = tmp_path / "out"
    assert main(["run", str(_cfg(tmp_path)), "--out", str(out)]) == 2
    assert "the solver refused" in capsys.readouterr().err and not out.exists()


def test_one_row_csv_fit_fails_up_front_and_leaves_nothing(tmp_path, capsys):
    csv = tmp_path / "one.csv"
    csv.write_text("t,R\n0.0,50.0\n")
    cfg = tmp_path / "fit.toml"
    cfg.write_text(f"""
name = "one-row"
model = "incompressible"
[fixed]
k = 2.5
gamma_c = 0.8
D = 4225.0
[[stage]]
name = "fit"
[stage.parameters]
eta = {{ low = 0.3, high = 2.0 }}
[[stage.curves]]
file = "{csv.name}"
condition = "mine"
""")
    out = tmp_path / "out"
    assert main(["fit", str(cfg), "--out", str(out), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    _one_error_line(err, "fit")
    assert "span no time" in err and "two or more times" in err
    assert not out.exists()


def test_all_points_failing_names_the_cause():
    from spheroid.calibration import search

    class Ev:
        label = "x:fit"
        n_evaluations = 2

        def records(self):
            return [{"objective": float("inf"), "status": "breakdown",
                     "message": "fe_theta <= 0 at t = 0.1"}] * 2

    with pytest.raises(sp.SolverError, match="2 points: breakdown: fe_theta <= 0"):
        search._finish(Ev(), "de", 0.0)


# --------------------------------------------------------------------------- options
MULTISTART_STAGE = """
name = "s"
model = "incompressible"
[fixed]
k = 2.5
gamma_c = 0.8
D = 4225.0
[[stage]]
name = "fit"
[stage.parameters]
eta = { low = 0.3, high = 2.0 }
[stage.search]
method = "multistart"
multistart = { starts = 2, max_nfev = 3 }
[[stage.curves]]
dataset = "helmlinger1997-fig1a"
condition = "free"
"""


def test_search_override_applies_to_a_stage_configured_otherwise():
    import tomllib

    from spheroid.calibration.config import load_fit_config

    raw = tomllib.loads(MULTISTART_STAGE)
    with pytest.warns(sp.SpheroidWarning, match="--search de replaces the configured "
                      "method 'multistart'"):
        cfg = load_fit_config(raw, method="de")
    assert cfg.stages[0].search["method"] == "de"
    assert "starts" not in cfg.stages[0].search
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_fit_config(raw, method="multistart").stages[0].search["starts"] == 2


def test_maxiter_without_a_de_stage_is_refused(tmp_path, capsys):
    cfg = tmp_path / "fit.toml"
    cfg.write_text(MULTISTART_STAGE)
    assert main(["fit", str(cfg), "--maxiter", "3", "--out", str(tmp_path / "o")]) == 2
    assert "--maxiter applies to differential-evolution" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("load, t_end, interval, words", [
    ('kind = "free"', 0.5, 10.0, "output_interval = 10 day is longer than t_end"),
    ('kind = "gel"\nc_H = 0.3\nremoved_at = 50.0', 0.5, 0.25, "switch at t = 50"),
])
def test_questionable_values_warn(tmp_path, capsys, load, t_end, interval, words):
    cfg = _cfg(tmp_path, load=load, t_end=t_end, interval=interval)
    with pytest.warns(sp.SpheroidWarning, match=words.split(" day")[0].replace("(", r"\(")):
        sp.load_config(cfg)
    assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "spheroid: warning:" in err and words in err


# --------------------------------------------------------------------------- units
def test_far_load_warns_which_units_are_expected(tmp_path):
    p = sp.parameter_set("table2-incompressible").parameters
    msgs = sp.load_scale_warnings(p, sp.Pressure(2000.0))
    assert len(msgs) == 1 and "units of the tumour shear modulus mu, not Pa" in msgs[0]
    assert 'condition = "2000Pa"' in msgs[0]
    assert sp.load_scale_warnings(p, sp.Pressure(0.65)) == []
    assert sp.load_scale_warnings(p, sp.Pressure(1.5)) == []  # near k/2: a real study
    assert "c_H" in sp.load_scale_warnings(p, sp.Gel(2000.0))[0]
    assert sp.load_scale_warnings(p, sp.Protocol.release(sp.Pressure(5000.0), 1.0))
    cfg = _cfg(tmp_path, load='kind = "pressure"\nP_ext = 2000.0')
    with pytest.warns(sp.SpheroidWarning, match="not Pa"):
        sp.load_config(cfg)


def test_info_states_units_and_lists_kinds_separately(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "units of the tumour shear modulus mu" in out and "not Pa" in out
    assert 'condition = "2000Pa"' in out
    assert "2000Pa: pressure P_ext = 0.45" in out and "gel-1%: gel c_H = 0.82" in out
    sections = {h: out.index(h) for h in ("run configs", "equilibrium configs",
                                          "fit configs", "datasets")}
    run_part = out[sections["run configs"]:sections["equilibrium configs"]]
    eq_part = out[sections["equilibrium configs"]:sections["fit configs"]]
    assert "gel-1 " in run_part and "equilibrium-gel-grid" not in run_part
    assert "equilibrium-gel-grid" in eq_part
    assert "helmlinger1997-fig1a" in out[sections["datasets"]:]


def test_info_name_prints_values_units_and_citation(capsys):
    assert main(["info", "table2-incompressible"]) == 0
    out = capsys.readouterr().out
    assert "eta      = 1.2" in out and "[1/(day*mu)]" in out and "[um^2/day]" in out
    assert "Table 2" in out and "Montel" in out
    assert "5000Pa" in out and "P_ext = 0.65" in out
    assert main(["info", "helmlinger1997-fig1a"]) == 0
    assert "Helmlinger" in capsys.readouterr().out
    assert main(["info", "garcia2017"]) == 0
    out = capsys.readouterr().out
    assert "citation: Garcia" in out and "g0" in out and "[1/day]" in out
    assert main(["info", "table9"]) == 2


def test_solution_netcdf_has_cf_units_and_long_names_on_every_variable(tmp_path):
    import xarray as xr

    out = tmp_path / "o"
    assert main(["run", str(_cfg(tmp_path)), "--out", str(out), "--quiet"]) == 0
    with xr.open_dataset(out / "solution.nc") as ds:
        names = list(ds.data_vars) + list(ds.coords)
        assert "E_w" in names and "energy_residual" in names and "sigma_rr" in names
        for name in names:
            attrs = ds[name].attrs
            assert attrs.get("long_name") and "units" in attrs, name
            assert attrs["units"] != "mu", name
        assert ds["sigma_N"].attrs["units"] == "1"
        assert "shear modulus mu" in ds["sigma_N"].attrs["units_note"]
        assert ds["E_w"].attrs["units"] == "um3" and "mu" in ds["E_w"].attrs["units_note"]
        assert "Pa" in ds.attrs["stress_units"] and "0.45" in ds.attrs["stress_units"]


def test_sweep_store_has_units_of_radius_time_and_swept_names(tmp_path):
    import xarray as xr

    from spheroid.sweeps import SimulationTask, from_list, run_sweep

    task = SimulationTask(model="incompressible",
                          parameters=sp.parameter_set("table1-incompressible").parameters,
                          R0=50.0, load=sp.Pressure(0.3), t_end=0.5, output_interval=0.25,
                          options=sp.SolverOptions(N=12, dt_max=0.1))
    store = tmp_path / "s.zarr"
    run_sweep(task, from_list({"P_ext": [0.2, 0.4]}), store, executor="serial",
              progress=False)
    ds = xr.open_zarr(store)
    assert ds["R"].attrs["units"] == "um" and ds["time"].attrs["units"] == "day"
    assert ds["P_ext"].attrs["units"] == "1" and "mu" in ds["P_ext"].attrs["units_note"]
    for name in list(ds.data_vars) + list(ds.coords):
        if ds[name].dtype.kind in "fi" and name != "point":
            assert "units" in ds[name].attrs, name


# --------------------------------------------------------------------------- conventions
def test_python_dash_m_spheroid_version():
    res = subprocess.run([sys.executable, "-m", "spheroid", "--version"], env=_env(),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.strip() == f"spheroid {sp.__version__}"


def test_import_and_version_do_not_load_heavy_modules():
    """``import spheroid`` and building the whole command line import none of the heavy
    dependencies (the start-up time they cost is measured in the note, not here)."""
    code = ("import sys, spheroid, spheroid.cli; spheroid.cli.build_parser(); "
            "heavy = ('numpy', 'xarray', 'scipy', 'matplotlib', 'numba', 'dask', 'zarr', "
            "'netCDF4'); print([m for m in heavy if m in sys.modules])")
    res = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
    # the lazy names still resolve, and the function is not shadowed by its module
    import spheroid.radial.simulate  # noqa: F401

    assert callable(sp.simulate) and sp.Gel(0.3).c_H == 0.3


def test_run_accepts_a_bundled_name(tmp_path, capsys, monkeypatch):
    from spheroid.io.config import bundled_configs, resolve_config

    assert resolve_config("gel-1") == bundled_configs()["run"]["gel-1"]
    with pytest.raises(sp.ConfigError, match="equilibrium configuration"):
        resolve_config("equilibrium-gel-grid")
    with pytest.raises(sp.ConfigError, match="did you mean 'gel-1'"):
        resolve_config("gel1")
    # run the bundled config itself, shortened through the library's loader
    import spheroid.io.config as config_module

    real = config_module.load_config

    def shortened(source, **kw):
        raw = config_module.read_toml(source)
        raw["time"] = {"t_end": 0.5, "output_interval": 0.25}
        raw["solver"] = {"N": 12, "dt_max": 0.1}
        return real(raw, **kw)

    monkeypatch.setattr(config_module, "load_config", shortened)
    out = tmp_path / "g"
    assert main(["run", "gel-1", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["load"] == {"kind": "gel", "c_H": 0.82}


# --------------------------------------------------------------------------- figures
def _titles(fig) -> str:
    return " ".join([fig._suptitle.get_text() if fig._suptitle else ""] +
                    [ax.get_title() for ax in fig.axes])


def test_solution_figure_names_model_load_set_and_R0_and_marks_switches():
    from spheroid.plotting import plot_solution

    p = sp.parameter_set("table1-incompressible").parameters
    load = sp.Protocol.release(sp.Gel(0.82), 0.3)
    sol = sp.simulate(p, load, 50.0, 0.5, options=sp.SolverOptions(N=12, dt_max=0.1),
                      output_interval=0.25)
    fig = plot_solution(sol, parameter_set="table1-incompressible")
    title = fig._suptitle.get_text()
    for words in ("incompressible model", "gel c_H = 0.82", "free at t = 0.3 d",
                  "table1-incompressible", "R0 = 50 um"):
        assert words in title, (words, title)
    xs = [line.get_xdata()[0] for line in fig.axes[0].get_lines()
          if line.get_label() == "load switch"]
    assert xs == [0.3]
    assert "FAILED" not in _titles(fig)


def test_failed_solution_figure_says_it_failed():
    import dataclasses

    from spheroid.plotting import plot_solution

    p = sp.parameter_set("table1-incompressible").parameters
    sol = sp.simulate(p, sp.Free(), 50.0, 0.5, options=sp.SolverOptions(N=12, dt_max=0.1),
                      output_interval=0.25)
    failed = dataclasses.replace(sol, status="breakdown",
                                 message="fe_theta <= 0 at t = 0.3 day near xi = 1")
    fig = plot_solution(failed)
    title = fig._suptitle.get_text()
    assert title.startswith("FAILED (breakdown)") and "fe_theta <= 0" in title
    assert "explicit parameters" in title


# --------------------------------------------------------------------------- reproduce
def test_every_paper_figure_is_one_registered_spec():
    from spheroid.analysis import reproduce as rp

    assert rp.figure_names() == list(rp.FIGURE_SPECS)
    assert {"fig2", "fig8", "figS1", "table3"} <= set(rp.FIGURE_SPECS)
    for name, spec in rp.FIGURE_SPECS.items():
        assert spec.name == name and spec.caption and spec.description
        assert "Olaranont" in spec.citation and callable(spec.plan) and callable(spec.draw)
    with pytest.raises(sp.ParameterError, match="already registered"):
        rp.register_figure(rp.FIGURE_SPECS["fig3"])


def test_a_new_figure_touches_one_place(tmp_path, monkeypatch):
    from spheroid.analysis import reproduce as rp

    def draw(inp):
        from matplotlib.figure import Figure

        fig = Figure()
        fig.add_subplot().plot([0, 1], [0, 1])
        return fig, None

    spec = rp.FigureSpec(name="figX", description="a test figure", caption="X",
                         citation="Olaranont et al., nowhere", plan=lambda ctx: {},
                         draw=draw)
    monkeypatch.setitem(rp.FIGURE_SPECS, "figX", spec)
    index = rp.reproduce(tmp_path, only=["figX"], progress=False, formats=("png",))
    assert index["figures"]["figX"]["files"] == ["figX.png"]
    assert index["figures"]["figX"]["citation"] == "Olaranont et al., nowhere"
    check_reproduce_index(index, tmp_path, ["figX"])


def test_reproduce_check_fails_when_every_figure_is_missing(tmp_path, monkeypatch):
    """The check used by the end-to-end reproduce test cannot pass on an index whose
    figures are all marked missing."""
    from spheroid.analysis import reproduce as rp

    def missing(inp):
        raise rp.Missing("module not available")

    specs = {n: rp.FigureSpec(name=n, description=s.description, caption=s.caption,
                              citation=s.citation, plan=lambda ctx: {}, draw=missing)
             for n, s in rp.FIGURE_SPECS.items()}
    monkeypatch.setattr(rp, "FIGURE_SPECS", specs)
    index = rp.reproduce(tmp_path, progress=False)
    assert all("missing" in e for e in index["figures"].values())
    with pytest.raises(AssertionError):
        check_reproduce_index(index, tmp_path, rp.figure_names())


def test_test_doubles_are_not_in_the_product():
    import spheroid.sweeps as sweeps
    import spheroid.sweeps.tasks as tasks

    assert not hasattr(sweeps, "SyntheticTask") and not hasattr(tasks, "SyntheticTask")
    src = Path(tasks.__file__).read_text()
    assert "SIGKILL" not in src and "os.kill" not in src


def test_radius_outputs_are_finite_and_non_negative(tmp_path):
    out = tmp_path / "o"
    assert main(["run", str(_cfg(tmp_path)), "--out", str(out), "--quiet"]) == 0
    R = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1)[:, 1]
    assert np.all(np.isfinite(R)) and np.all(R > 0)


def test_folders_written_before_markers_are_recognised(tmp_path):
    from spheroid.cli._output import folder_kind

    old_fit = tmp_path / "old-fit"
    old_fit.mkdir()
    (old_fit / "evaluations.jsonl").write_text("{}\n")
    assert folder_kind(old_fit) == "fit"
    with prepare_output(old_fit, kind="fit") as folder:
        assert folder.resumed
    old_run = tmp_path / "old-run"
    old_run.mkdir()
    (old_run / "solution.nc").write_text("x")
    (old_run / "summary.json").write_text("{}")
    with pytest.raises(sp.ConfigError, match="earlier `spheroid run`"):
        prepare_output(old_run, kind="run")


def test_a_blown_up_solution_is_never_a_result():
    import dataclasses

    p = sp.parameter_set("table1-incompressible").parameters
    sol = sp.simulate(p, sp.Free(), 50.0, 0.5, options=sp.SolverOptions(N=12, dt_max=0.1),
                      output_interval=0.25)
    assert sol.checked() is sol
    R, trace = sol.R.copy(), sol.trace_R.copy()
    R[-1], trace[-1] = -2.05e5, -2.05e5
    broken = dataclasses.replace(sol, status="vanished", R=R, trace_R=trace).checked()
    assert broken.status == "breakdown" and "numerical blow-up" in broken.message
    assert "-2.05e+05 um at t = 0.5 day" in broken.message
    assert np.isnan(broken.R[-1]) and np.all(broken.R[:-1] == sol.R[:-1])
    assert np.all(np.isnan(broken.fields["c"][-1])) and np.all(broken.trace_R >= 0)
    assert len(broken.trace_R) == len(sol.trace_R) - 1


def test_pressure_typed_in_pa_warns_and_never_writes_a_negative_radius(tmp_path, capsys):
    cfg = tmp_path / "pa.toml"
    cfg.write_text(SMALL_RUN.format(load='kind = "pressure"\nP_ext = 2000.0', t_end=0.5,
                                    interval=0.25).replace("table1", "table2")
                   .replace("R0 = 50.0", "R0 = 100.0"))
    out = tmp_path / "o"
    rc = main(["run", str(cfg), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc in (0, 2) and "Traceback" not in err
    assert "units of the tumour shear modulus mu, not Pa" in err
    summary = json.loads((out / "summary.json").read_text())
    R = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1, ndmin=2)[:, 1]
    assert not np.any(R < 0)  # NaN after a failure, never a negative radius
    if rc == 0:
        assert summary["status"] in ("success", "vanished") and np.all(R >= 0)
    else:
        assert summary["status"] not in ("success", "vanished")


@pytest.mark.parametrize("edit, words", [
    ("R0 = 50.0", "R0 (um) = 1e+300 is too large"),
    ("R0 = 50.0", "R0 (um) = 1e-300 is too small"),
    ("t_end = 0.5", "saved times is more than"),
    ("N = 12", "grid intervals is more than"),
])
def test_runs_that_cannot_finish_are_refused_up_front(tmp_path, capsys, edit, words):
    value = {"R0 (um) = 1e+300 is too large": "R0 = 1e300",
             "R0 (um) = 1e-300 is too small": "R0 = 1e-300",
             "saved times is more than": "t_end = 1e9",
             "grid intervals is more than": "N = 1000000"}[words]
    cfg = _cfg(tmp_path)
    cfg.write_text(cfg.read_text().replace(edit, value))
    assert main(["run", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert words in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_a_closed_pipe_is_not_an_error(capsys, monkeypatch):
    import spheroid.cli as cli

    def reader_left(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(cli, "_cmd_info", reader_left)
    assert main(["info"]) == 141
    assert capsys.readouterr().err == ""


def test_resumable_folder_is_kept_when_interrupted_and_removed_when_refused(tmp_path):
    for exc, kept in ((KeyboardInterrupt, True), (OSError, True), (sp.SolverError, False)):
        path = tmp_path / exc.__name__
        with pytest.raises(exc), prepare_output(path, kind="fit") as out:
            (out.path / "evaluations.jsonl").write_text("{}\n")
            raise exc("stop")
        assert path.exists() == kept, exc
        with pytest.raises(exc), prepare_output(tmp_path / f"run-{exc.__name__}",
                                                kind="run"):
            raise exc("stop")
        assert not (tmp_path / f"run-{exc.__name__}").exists()


@pytest.mark.parametrize("old, new, words", [
    ('kind = "free"', "kind = [1.0, 2.0]", "kind = [1.0, 2.0] is unknown"),
    ('kind = "free"', "condition = [1.0]", "'condition' must be a string"),
])
def test_wrong_typed_values_are_config_errors(tmp_path, capsys, old, new, words):
    cfg = _cfg(tmp_path)
    cfg.write_text(cfg.read_text().replace(old, new))
    assert main(["run", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    _one_error_line(err, "run")
    assert words in err


def test_wrong_typed_search_method_and_design_are_config_errors():
    import tomllib

    from spheroid.calibration.config import load_fit_config
    from spheroid.sweeps import design_from_config

    raw = tomllib.loads(MULTISTART_STAGE.replace('method = "multistart"', "method = [1]"))
    with pytest.raises(sp.ConfigError, match="method must be one of"):
        load_fit_config(raw)
    with pytest.raises(sp.ConfigError, match=r"design = \['grid'\] is unknown"):
        design_from_config({"design": ["grid"], "parameters": {"k": [1.0]}})


def test_swept_growth_law_parameters_carry_units():
    from spheroid.sweeps import SimulationTask

    task = SimulationTask(model="incompressible",
                          parameters=sp.parameter_set("table1-incompressible").parameters,
                          R0=50.0, load=sp.Free(), t_end=0.5, output_interval=0.25,
                          options=sp.SolverOptions(N=12, dt_max=0.1), growth="garcia2017")
    attrs = task.output_attrs
    assert attrs["g0"]["units"] == "day-1" and "garcia2017" in attrs["g0"]["long_name"]
    assert attrs["g_sigma"]["units"] == "day-1" and "mu" in attrs["g_sigma"]["units_note"]


@pytest.mark.parametrize("option, words", [
    ("N = 1e300", "N = 1e+300 is out of range"),
    ("N = 2.5", "N = 2.5 is not a finite integer"),
    ('root = 3', "root = 3 is not a string"),
])
def test_equilibrium_options_are_checked(tmp_path, capsys, option, words):
    cfg = tmp_path / "eq.toml"
    cfg.write_text(SMALL_RUN.format(load='kind = "gel"\nc_H = 0.32', t_end=1.0, interval=1.0)
                   + f"[equilibrium]\n{option}\n")
    assert main(["equilibrium", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    _one_error_line(err, "equilibrium")
    assert words in err and not (tmp_path / "o").exists()


def test_fit_stage_name_must_be_a_string():
    import tomllib

    from spheroid.calibration.config import load_fit_config

    raw = tomllib.loads(MULTISTART_STAGE.replace('name = "fit"', "name = 0"))
    with pytest.raises(sp.ConfigError, match="'name' must be a non-empty string"):
        load_fit_config(raw)


@pytest.mark.parametrize("options, words", [
    ("points = 0", "points must be an integer in [1, 10000], got 0"),
    ("points = 2.5", "points must be an integer"),
    ("levels = -1", "levels must be an integer in [0, 100]"),
])
def test_fit_search_options_are_checked_before_searching(options, words):
    import tomllib

    from spheroid.calibration.config import load_fit_config

    text = MULTISTART_STAGE.replace('method = "multistart"\nmultistart = { starts = 2, '
                                    'max_nfev = 3 }', f'method = "grid"\ngrid = {{ {options} }}')
    assert "grid = {" in text
    with pytest.raises(sp.ConfigError, match=re.escape(words)):
        load_fit_config(tomllib.loads(text))
