"""``spheroid design``: candidates from a [design] table, the ranking, outputs, resume
and refused input (the EIG estimator itself: test_design_eig.py)."""

from __future__ import annotations

import json

import pytest

from spheroid import ConfigError
from spheroid.calibration.design import candidates_from


def _design_config(tmp_path, **design):
    from test_inference import _config

    cfg = _config(tmp_path, seed=3)
    d = {"draws": 150, "noise": {"kind": "relative", "sigma": 0.03}, "batch": 2,
         "candidate": [{"name": "gel", "load": {"kind": "gel", "c_H": [0.05, 5.0]}},
                       {"name": "free", "load": {"kind": "free"}},
                       {"name": "release", "load": {"kind": "gel", "c_H": "c_H",
                                                    "release": 3.0},
                        "replicates": 2}]}
    d.update(design)
    cfg["design"] = d
    return cfg


def test_design_command_ranks_writes_and_resumes(tmp_path, capsys):
    import xarray as xr

    from spheroid.cli import main
    from spheroid.io.config import to_toml

    (tmp_path / "d.toml").write_text(to_toml(_design_config(tmp_path)))
    args = ["design", str(tmp_path / "d.toml"), "--out", str(tmp_path / "o"), "--workers",
            "1", "--quiet"]
    assert main(args) == 0, capsys.readouterr()
    s = json.loads((tmp_path / "o" / "design.json").read_text())
    assert len(s["candidates"]) == 4 and len(s["ranking"]) == 4
    by = {c["candidate"]["name"]: c for c in s["candidates"]}
    # a gel 100 x stiffer than the tumour stops growth: it tells little about k
    assert by["gel: c_H = 5"]["eig_interest"] < by["free"]["eig_interest"]
    assert s["ranking"][-1] == "gel: c_H = 5"
    for c in s["candidates"]:
        assert c["eig_se"] > 0 and c["eig"] <= c["log_M"] + 1e-9
        assert set(c["width_ratio"]) == {"k", "c_H"}
    assert len(s["batch"]["steps"]) == 2
    assert s["batch"]["steps"][1]["eig_interest"] > by[s["ranking"][0]]["eig_interest"]
    ds = xr.open_dataset(tmp_path / "o" / "design.nc")
    assert ds.sizes["candidate"] == 4 and "predictive" in ds
    for f in ("eig.png", "bands.png"):
        assert (tmp_path / "o" / f).stat().st_size > 1000
    # the same command again: the simulations are read from the store, same numbers
    assert main(args + ["--no-figures"]) == 0
    s2 = json.loads((tmp_path / "o" / "design.json").read_text())
    assert [c["eig"] for c in s2["candidates"]] == [c["eig"] for c in s["candidates"]]


def test_list_values_expand_and_bad_candidates_are_refused():
    cands = candidates_from({"candidate": [{"load": {"kind": "pressure",
                                                     "P_ext": [0.1, 0.2, 0.4]}}]},
                            [0.0, 2.0, 4.0], 50.0)
    assert len(cands) == 3 and cands[2].experiment.load_dict["P_ext"] == 0.4
    with pytest.raises(ConfigError, match="load kind"):
        candidates_from({"candidate": [{"load": {"kind": "capsule"}}]}, [0, 2], 50.0)
    with pytest.raises(ConfigError, match="needs 'c_H'"):
        candidates_from({"candidate": [{"load": {"kind": "gel"}}]}, [0, 2], 50.0)
    with pytest.raises(ConfigError, match=r"unknown key in \[\[design.candidate\]\] 1 'day'"):
        candidates_from({"candidate": [{"load": {"kind": "free"}, "day": [1]}]}, [0, 2],
                        50.0)
    with pytest.raises(ConfigError, match="replicates"):
        candidates_from({"candidate": [{"load": {"kind": "free"}, "replicates": 0}]},
                        [0, 2], 50.0)
    with pytest.raises(ConfigError, match="sigma"):
        candidates_from({"noise": {"sigma": -1}, "candidate": [{"load": {"kind": "free"}}]},
                        [0, 2], 50.0)


def test_a_prior_needs_a_stated_noise_level(tmp_path):
    from spheroid.calibration.config import load_fit_config
    from spheroid.calibration.design import run_design
    from spheroid.io.config import to_toml

    cfg = _design_config(tmp_path, noise={"kind": "relative", "sigma": "posterior"})
    (tmp_path / "d.toml").write_text(to_toml(cfg))
    with pytest.raises(ConfigError, match="give a number"):
        run_design(load_fit_config(tmp_path / "d.toml"), tmp_path / "o", workers=1,
                   progress=False)


def test_candidates_share_a_simulation_only_when_they_observe_the_same_quantity():
    from spheroid.calibration.design import simulated_conditions

    cands = candidates_from({"candidate": [
        {"name": "a", "load": {"kind": "free"}},
        {"name": "b", "load": {"kind": "free"}, "days": [0.0, 3.0], "replicates": 2},
        {"name": "c", "load": {"kind": "free"}, "observable": "inhibited_fraction",
         "noise": {"kind": "absolute", "sigma": 0.05}},
        {"load": {"kind": "gel", "c_H": 0.5}}]}, [0.0, 2.0, 6.0], 150.0)
    exps, cols = simulated_conditions(cands)
    assert [(dict(e.load)["kind"], e.observable, e.times) for e in exps] == [
        ("free", "radius", (0.0, 2.0, 3.0, 6.0)),       # days and replicates: shared
        ("free", "inhibited_fraction", (0.0, 2.0, 6.0)),
        ("gel", "radius", (0.0, 2.0, 6.0))]
    assert cols == {0: [0, 1, 3], 1: [0, 2], 2: [4, 5, 6], 3: [7, 8, 9]}


def test_a_candidate_may_measure_a_structure_observable():
    """The design's observable helper is the observables' registry: a structure
    observable with its threshold taken from the point's values, the radius from the
    trace; an unknown name is refused with the registered ones."""
    import numpy as np

    import spheroid as sp
    from spheroid.calibration.design_observables import observe
    from spheroid.model.observables import get_observable

    (c,) = candidates_from({"candidate": [{"load": {"kind": "free"},
                                           "observable": "necrotic_fraction",
                                           "noise": {"kind": "absolute", "sigma": 0.05}}]},
                           [2.0, 6.0], 150.0)
    e = c.experiment
    assert e.observable == "necrotic_fraction"
    par = sp.parameter_set("table1-incompressible").parameters
    sol = sp.simulate(par, sp.Free(), 150.0, 6.0, t_eval=list(e.times),
                      output_interval=None)
    got = observe(sol, e.observable, e.times, {"c_n": 0.6, "eta": 1.0})
    want = get_observable("necrotic_fraction").evaluate(sol, e.times, {"c_n": 0.6})
    np.testing.assert_array_equal(got, want)
    assert not np.array_equal(got, observe(sol, e.observable, e.times, {}))  # c_n used
    np.testing.assert_allclose(observe(sol, "radius", e.times), sol.radius_at(e.times))
    with pytest.raises(ConfigError, match="not available.*necrotic_fraction"):
        observe(sol, "necrosis", e.times)
