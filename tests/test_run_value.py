"""The run value: one frozen record of one simulation, its TOML round trip, paths into it,
and the same run giving the same bits through `spheroid run`, a one-point sweep and a
study."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

import spheroid as sp
from spheroid.core.errors import ConfigError
from spheroid.io.config import RunConfig, bundled_configs, path_of, run_path

#: a short, cheap run with everything a RunConfig holds set away from its defaults
RUN_TOML = """
model = "incompressible"
parameter_set = "table1-incompressible"
[parameters]
k = 2.4
[initial]
R0 = 60.0
[load]
kind = "gel"
c_H = 0.3
removed_at = 3.0
[time]
t_end = 5.0
output_interval = 0.5
[solver]
N = 16
[growth]
law = "garcia2017"
g0 = 0.04
"""


def _write(tmp_path, text=RUN_TOML, name="run.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", sorted(bundled_configs()["run"]))
def test_bundled_run_configs_round_trip_through_toml(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        config = RunConfig.from_toml(bundled_configs()["run"][name])
        again = RunConfig.from_toml(__import__("tomllib").loads(config.to_toml()))
    assert again == config


def test_a_full_record_round_trips(tmp_path):
    config = RunConfig.from_toml(_write(tmp_path))
    config = config.replace(times=(0.0, 1.0, 2.5, 5.0), profile_times=(5.0,),
                            fields=("c", "sigma_rr"))
    text = config.to_toml()
    assert "times = [0.0, 1.0, 2.5, 5.0]" in text and "[output]" in text
    again = RunConfig.from_toml(_write(tmp_path, text, "again.toml"))
    assert again == config
    assert again.growth == "garcia2017" and again.growth_parameters["g0"] == 0.04
    assert isinstance(again.load, sp.Protocol) and again.load.switch_times == (3.0,)


def test_paths_name_every_table_and_old_names_are_deprecated(tmp_path):
    config = RunConfig.from_toml(_write(tmp_path))
    law = config.growth_law.parameter_names
    assert run_path("parameters.k") == ("parameters", "k", False)
    assert run_path("k") == ("parameters", "k", True)
    assert path_of("release_time") == "load.removed_at"
    assert path_of("g0", law) == "growth.g0" and path_of("R0") == "initial.R0"
    new = config.with_values({"parameters.k": 3.0, "load.c_H": 0.5, "load.removed_at": 4.0,
                              "growth.g0": 0.02, "initial.R0": 70.0, "time.t_end": 6.0})
    assert new.parameters.k == 3.0 and new.growth_parameters["g0"] == 0.02
    assert new.R0 == 70.0 and new.t_end == 6.0
    assert new.load.steps[0][1].c_H == 0.5 and new.load.switch_times == (4.0,)
    with pytest.warns(DeprecationWarning, match="'k' -> 'parameters.k'"):
        old = config.with_values({"k": 3.0, "c_H": 0.5, "release_time": 4.0, "g0": 0.02,
                                  "R0": 70.0, "t_end": 6.0})
    assert old == new
    with pytest.raises(ConfigError, match="parameters.mu"):
        config.with_values({"parameters.mu": 1.0})
    with pytest.raises(ConfigError, match="table of the path"):
        config.with_values({"loads.c_H": 1.0})


def test_one_toml_run_gives_the_same_bits_through_run_sweep_and_study(tmp_path):
    """`spheroid run`, a one-point sweep and a study of the same TOML run."""
    from spheroid.analysis.studies import parameter_study
    from spheroid.cli import main
    from spheroid.sweeps import SimulationTask, from_list, run_sweep

    path = _write(tmp_path)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    with xr.open_dataset(tmp_path / "out" / "solution.nc") as ds:
        t_run, R_run = ds["time"].values.copy(), ds["R"].values.copy()
    config = RunConfig.from_toml(path)
    g0 = config.growth_parameters["g0"]
    # a sweep of one point, which sets the growth law's g0 to the value it already has
    task = SimulationTask.from_config(config, names=("growth.g0",))
    run_sweep(task, from_list({"growth.g0": [g0]}),
              tmp_path / "sweep.zarr", executor="serial", progress=False)
    with xr.open_zarr(tmp_path / "sweep.zarr") as store:
        t_sweep = store["time"].values.copy()
        R_sweep = store["R"].values[0].copy()
    # a study of one value
    study = parameter_study(config.parameters, "growth.g0", [g0],
                            config.load, config.R0, config.t_end, model=config.model,
                            options=config.options, output_interval=config.output_interval,
                            profile_times=(), fields=(), growth=config.growth,
                            growth_parameters=config.growth_parameters, workers=1)
    np.testing.assert_array_equal(t_sweep, t_run)
    np.testing.assert_array_equal(study["time"].values, t_run)
    assert np.all(np.isfinite(R_run)) and R_run[-1] != R_run[0]
    np.testing.assert_array_equal(R_sweep, R_run)
    np.testing.assert_array_equal(study["R"].values[0], R_run)
    # and through the record's own entry points
    np.testing.assert_array_equal(config.run().R, R_run)
    np.testing.assert_array_equal(config.sample().R, R_run)


# ------------------------------------------------------------------ one load schema
def _run(load: str):
    return RunConfig.from_toml(__import__("tomllib").loads(
        RUN_TOML.replace('kind = "gel"\nc_H = 0.3\nremoved_at = 3.0', load)))


@pytest.mark.parametrize("old, new", [("release_time = 3.0", "removed_at = 3.0"),
                                      ("start_time = 2.0", "applied_at = 2.0")])
def test_old_run_switch_keys_are_read_with_a_deprecation(old, new):
    with pytest.warns(DeprecationWarning, match=f"'{old.split()[0]}' is deprecated.*"
                      f"write '{new.split()[0]}'"):
        before = _run(f'kind = "gel"\nc_H = 0.3\n{old}')
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        after = _run(f'kind = "gel"\nc_H = 0.3\n{new}')
    assert before == after and isinstance(after.load, sp.Protocol)


def test_a_plugin_load_takes_its_declared_keys_and_the_switch_times():
    config = _run('kind = "capsule"\nmu_c = 3.0\nremoved_at = 2.0')
    assert config.load.steps[0][1].values["mu_c"] == 3.0
    assert config.load.switch_times == (2.0,)
    with pytest.raises(ConfigError, match="unknown key.*'c_H'"):
        _run('kind = "capsule"\nc_H = 3.0')


def _fit(load: str, top: str = ""):
    from spheroid.calibration.config import load_fit_config

    raw = __import__("tomllib").loads(f"""
model = "incompressible"
parameter_set = "table1-incompressible"
{top}
[[stage]]
[stage.parameters]
T = {{ low = 20.0, high = 40.0, scale = "linear" }}
[[stage.curves]]
dataset = "helmlinger1997-fig1b"
condition = "gel-1%"
load = {load}
""")
    return load_fit_config(raw)


def test_old_fit_release_spelling_is_read_with_a_deprecation():
    with pytest.warns(DeprecationWarning, match='kind = "gel" with removed_at'):
        old = _fit('{ kind = "release", c_H = 0.87, T = "T" }')
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        new = _fit('{ kind = "gel", c_H = 0.87, removed_at = "T" }')
    (t_old,), (t_new,) = old.stages[0].targets, new.stages[0].targets
    for T in (5.0, 30.0, 500.0):  # before the curve, inside it, after it
        assert t_old.make_load({"T": T}) == t_new.make_load({"T": T})
    assert isinstance(t_new.make_load({"T": 30.0}), sp.Protocol)


def test_old_fit_release_origin_is_read_with_a_deprecation():
    load = '{ kind = "gel", c_H = 0.87, removed_at = "T" }'
    with pytest.warns(DeprecationWarning, match="write load_times = 'simulation'"):
        old = _fit(load, 'release_origin = "first_point"')
    new = _fit(load, 'load_times = "simulation"')
    assert old.stages[0].targets[0].release_origin == "first_point" == \
        new.stages[0].targets[0].release_origin
    with pytest.raises(ConfigError, match="load_times = 'day'"):
        _fit(load, 'load_times = "day"')


def test_old_sweep_names_are_read_with_a_deprecation(tmp_path):
    from spheroid.sweeps import SimulationTask

    config = RunConfig.from_toml(_write(tmp_path))
    with pytest.warns(DeprecationWarning, match="'c_H' -> 'load.c_H'.*'g0' -> 'growth.g0'"):
        old = SimulationTask.from_config(config, names=("c_H", "g0"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        new = SimulationTask.from_config(config, names=("load.c_H", "growth.g0"))
    assert old == new
    assert old.point_config({"c_H": 0.5, "g0": 0.02}) == \
        new.point_config({"load.c_H": 0.5, "growth.g0": 0.02})


def test_fit_parameters_may_be_written_as_run_paths():
    short = _fit('{ kind = "gel", c_H = 0.87, removed_at = "T" }', "[fixed]\nbeta = 0.0")
    raw_paths = _fit('{ kind = "gel", c_H = 0.87, removed_at = "T" }',
                     "[fixed]\nparameters.beta = 0.0")
    assert short.fixed == raw_paths.fixed and raw_paths.fixed["beta"] == 0.0
