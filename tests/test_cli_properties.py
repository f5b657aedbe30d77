"""Property-based tests of the command line: mutated run, fit, equilibrium and sweep
configurations (dropped keys, wrong types, extreme and non-finite values, unknown keys)
end with exit code 0 or 2, never a traceback, never a partial output folder; a
successful run never writes a negative or NaN radius, a failed one never a negative one
(NaN after the failure). While another command holds an output folder, every command
refuses it in one line and changes nothing in it; CSV headers in any accepted spelling,
order and unit read the same curve, misspelt ones are refused naming file, line and the
accepted names.

The default suite runs a few examples on tiny problems (N = 12, t_end = 0.5 day);
``pytest -m slow`` runs many more.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spheroid.cli import main
from spheroid.io.config import to_toml

RUN_BASE = {
    "model": "incompressible",
    "parameter_set": "table1-incompressible",
    "parameters": {"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "D": 4225.0, "beta": 0.0},
    "initial": {"R0": 50.0},
    "load": {"kind": "gel", "c_H": 0.32, "removed_at": 0.3},
    "time": {"t_end": 0.5, "output_interval": 0.25},
    "solver": {"N": 12, "dt_max": 0.1},
    "growth": {"law": "paper"},
}

FIT_BASE = {
    "name": "prop",
    "model": "incompressible",
    "solver": {"N": 12, "dt_max": 0.5},
    "fixed": {"k": 2.5, "gamma_c": 0.8, "D": 4225.0, "beta": 0.0},
    "stage": [{
        "name": "fit",
        "parameters": {"eta": {"low": 0.6, "high": 1.0}},
        "search": {"method": "grid", "grid": {"points": 2, "levels": 1, "refine_points": 2}},
        "curves": [{"dataset": "helmlinger1997-fig1a", "condition": "free"}],
    }],
}

EQUILIBRIUM_BASE = {
    "model": "incompressible",
    "parameters": {"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "D": 4225.0, "beta": 0.0},
    "initial": {"R0": 50.0},
    "load": {"kind": "gel", "c_H": 0.32},
    "equilibrium": {"N": 200, "R_max": 2000.0},
}

SWEEP_BASE = {**RUN_BASE, "sweep": {"design": "list", "retries": 0,
                                    "parameters": {"parameters": {"k": [2.0, 3.0]}}}}

VALUES = [0, -1, 0.0, -1e300, 1e300, 1e-300, 1e30, math.nan, math.inf, -math.inf, 10**12,
          "text", True, [1.0, 2.0], {"unknown": 1.0}]
OPS = ("drop", "set", "unknown_key")
RUN_FILES = {"radius.csv", "solution.nc", "solution.png", "config.toml", "summary.json",
             ".spheroid"}
FIT_FILES = {"summary.json", "best_parameters.toml", "results.csv", ".spheroid"}


def _paths(d, prefix=()):
    for k, v in d.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                yield from _paths(x, prefix + (k, i))


def _parent(d, path):
    for key in path[:-1]:
        d = d[key]
    return d


def mutate(base: dict, mutations) -> dict:
    cfg = copy.deepcopy(base)
    for index, op, value in mutations:
        paths = list(_paths(cfg))
        if not paths:
            break
        path = paths[index % len(paths)]
        parent = _parent(cfg, path)
        if op == "drop":
            del parent[path[-1]]
        elif op == "set":
            parent[path[-1]] = copy.deepcopy(value)
        else:
            target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else parent
            target["not_a_key"] = copy.deepcopy(value)
    return cfg


mutations = st.lists(st.tuples(st.integers(0, 10**6), st.sampled_from(OPS),
                               st.sampled_from(VALUES)), min_size=1, max_size=3)


def _call(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(argv)
    return rc, err.getvalue()


def _check_radius(values, where) -> None:
    values = np.asarray(values, dtype=float)
    assert np.all(np.isfinite(values)), (where, values)
    assert np.all(values >= 0), (where, values)


def check_run(cfg: dict) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "run.toml"
        path.write_text(to_toml(cfg))
        out = tmp / "out"
        rc, err = _call(["run", str(path), "--out", str(out), "--quiet"])
        assert rc in (0, 2), (rc, err, cfg)
        assert "Traceback" not in err, err
        if not out.exists():
            assert rc == 2, (rc, err)
            return
        names = {p.name for p in out.iterdir()}
        assert names == RUN_FILES, ("partial output folder", names, err)
        summary = json.loads((out / "summary.json").read_text())
        assert (rc == 0) == (summary["status"] in ("success", "vanished")), (rc, summary)
        R = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1, ndmin=2)[:, 1]
        assert not np.any(R < 0), ("negative radius in a failed run's output", R)
        if rc == 0:
            import xarray as xr

            R = np.loadtxt(out / "radius.csv", delimiter=",", skiprows=1, ndmin=2)[:, 1]
            _check_radius(R, "radius.csv")
            with xr.open_dataset(out / "solution.nc") as ds:
                _check_radius(ds["R"].values, "solution.nc R")
                _check_radius(ds["trace_R"].values, "solution.nc trace_R")
                _check_radius(ds["r"].values, "solution.nc r")


def check_fit(cfg: dict) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "fit.toml"
        path.write_text(to_toml(cfg))
        out = tmp / "out"
        rc, err = _call(["fit", str(path), "--out", str(out), "--quiet", "--workers", "1",
                         "--no-figures"])
        assert rc in (0, 2), (rc, err, cfg)
        assert "Traceback" not in err, err
        if rc == 2:
            assert not out.exists(), ("partial output folder", sorted(out.iterdir()), err)
            return
        names = {p.name for p in out.iterdir()}
        assert FIT_FILES <= names, ("partial output folder", names)
        summary = json.loads((out / "summary.json").read_text())
        assert math.isfinite(summary["ERR"]) and summary["ERR"] >= 0


def _check_other(command: str, cfg: dict, extra=()) -> None:
    """exit 0 or 2, no traceback, and after exit 2 no folder left behind."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "cfg.toml"
        path.write_text(to_toml(cfg))
        out = tmp / "out"
        rc, err = _call([command, str(path), "--out", str(out), "--quiet", *extra])
        assert rc in (0, 2), (rc, err, cfg)
        assert "Traceback" not in err, err
        if rc == 2:
            assert not out.exists(), ("partial output folder", sorted(out.iterdir()), err)
        else:
            assert (out / ".spheroid").is_file()


def check_equilibrium(cfg: dict) -> None:
    _check_other("equilibrium", cfg)


def check_sweep(cfg: dict) -> None:
    _check_other("sweep", cfg, ("--executor", "serial"))


_FAST = settings(max_examples=12, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.too_slow])
_MANY = settings(max_examples=300, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow])


def test_base_configs_are_valid_and_succeed():
    """The unmutated configurations run (so every failure below is the mutation's)."""
    check_run(RUN_BASE)
    check_fit(FIT_BASE)
    check_equilibrium(EQUILIBRIUM_BASE)
    check_sweep(SWEEP_BASE)


@settings(_FAST, max_examples=4)
@given(mutations)
def test_mutated_equilibrium_config(muts):
    check_equilibrium(mutate(EQUILIBRIUM_BASE, muts))


@settings(_FAST, max_examples=4)
@given(mutations)
def test_mutated_sweep_config(muts):
    check_sweep(mutate(SWEEP_BASE, muts))


@_FAST
@given(mutations)
def test_mutated_run_config(muts):
    check_run(mutate(RUN_BASE, muts))


@settings(_FAST, max_examples=5)
@given(mutations)
def test_mutated_fit_config(muts):
    check_fit(mutate(FIT_BASE, muts))


@pytest.mark.slow
@_MANY
@given(mutations)
def test_mutated_run_config_many(muts):
    check_run(mutate(RUN_BASE, muts))


@pytest.mark.slow
@settings(_MANY, max_examples=60)
@given(mutations)
def test_mutated_fit_config_many(muts):
    check_fit(mutate(FIT_BASE, muts))


@pytest.mark.slow
@settings(_MANY, max_examples=100)
@given(mutations)
def test_mutated_equilibrium_config_many(muts):
    check_equilibrium(mutate(EQUILIBRIUM_BASE, muts))


@pytest.mark.slow
@settings(_MANY, max_examples=100)
@given(mutations)
def test_mutated_sweep_config_many(muts):
    check_sweep(mutate(SWEEP_BASE, muts))


# ------------------------------------------------------------------ concurrent writers
def _snapshot(folder: Path) -> dict[str, str]:
    import hashlib

    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _write(tmp: Path, name: str, table: dict) -> Path:
    p = tmp / name
    p.write_text(to_toml(table))
    return p


def _argv(kind: str, tmp: Path, out: Path) -> list[str]:
    if kind == "run":
        return ["run", str(_write(tmp, "run.toml", RUN_BASE)), "--out", str(out), "--quiet"]
    if kind in ("fit", "infer"):
        return [kind, str(_write(tmp, "fit.toml", FIT_BASE)), "--out", str(out), "--quiet",
                "--workers", "1", "--no-figures"]
    if kind == "sweep":
        return ["sweep", str(_write(tmp, "sweep.toml", SWEEP_BASE)), "--out", str(out),
                "--quiet", "--executor", "serial"]
    if kind == "equilibrium":
        return ["equilibrium", str(_write(tmp, "eq.toml", EQUILIBRIUM_BASE)), "--out",
                str(out), "--quiet"]
    if kind == "reproduce":
        return ["reproduce", "--out", str(out), "--only", "fig5", "--quick", "--quiet"]
    return ["compare-laws", "--out", str(out), "--groups", "gel", "--laws", "paper",
            "--quiet", "--no-figures"]


KINDS = ("run", "fit", "infer", "sweep", "equilibrium", "reproduce", "compare-laws")


@settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck))
@given(kind=st.sampled_from(KINDS), earlier=st.sampled_from([None, "winner", "user"]),
       overwrite=st.booleans())
def test_a_second_writer_is_refused_and_the_first_keeps_everything(kind, earlier,
                                                                   overwrite):
    """While another command holds the folder, every command refuses it in one line
    (naming the other's pid) and changes nothing in it, even with --overwrite."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        out = tmp / "same"
        if earlier is not None:  # what the first writer has written so far
            out.mkdir()
            (out / ("summary.json" if earlier == "winner" else "notes.txt")).write_text("{}")
            if earlier == "winner":
                (out / ".spheroid").write_text(json.dumps({"kind": kind}))
        before = _snapshot(out)
        from spheroid.cli._lock import acquire, lock_path

        with acquire(out):
            rc, err = _call(_argv(kind, tmp, out) + (["--overwrite"] if overwrite and
                                                     kind != "compare-laws" else []))
        assert rc == 2, err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and "being written by another spheroid command" in lines[0]
        assert f"pid {os.getpid()}" in lines[0] and "Traceback" not in err
        assert _snapshot(out) == before
        assert not lock_path(out).exists()  # released by its owner


# ------------------------------------------------------------------ column headers
ALIASES = {"t": ["t", "time", "day", "Time", "T"],
           "radius": ["radius", "r", "R", "Radius"],
           "diameter": ["diameter", "d", "D", "Diameter"],
           "err": ["err", "sd", "SEM", "std", "error"]}
STYLES = ["{}", "{}_{}", "{} ({})", "{} [{}]", "{}/{}"]
UNIT = {"um": 1.0, "µm": 1.0, "mm": 1000.0}
TUNIT = {"day": 1.0, "d": 1.0, "h": 1 / 24}


def _cell(name, style, unit):
    return name if style == "{}" or unit is None else style.format(name, unit)


@st.composite
def headers(draw):
    value = draw(st.sampled_from(["radius", "diameter"]))
    tu = draw(st.sampled_from(list(TUNIT)))
    lu = draw(st.sampled_from(list(UNIT)))
    t_style, v_style, e_style = (draw(st.sampled_from(STYLES)) for _ in range(3))
    cells = [_cell(draw(st.sampled_from(ALIASES["t"])), t_style, tu),
             _cell(draw(st.sampled_from(ALIASES[value])), v_style, lu),
             _cell(draw(st.sampled_from(ALIASES["err"])), e_style, lu)]
    order = draw(st.permutations([0, 1, 2]))
    t_scale = TUNIT[tu] if t_style != "{}" else 1.0
    half = 0.5 if value == "diameter" else 1.0
    l_scale = (UNIT[lu] if v_style != "{}" else 1.0) * half
    e_scale = (UNIT[lu] if e_style != "{}" else 1.0) * half
    typo = draw(st.sampled_from([None, None, "swap", "junk"]))
    if typo == "swap":  # a misspelt header: two letters of one name swapped
        j = draw(st.integers(0, 2))
        w = cells[j]
        if len(w) > 3:
            cells[j] = w[0] + w[2] + w[1] + w[3:]
    elif typo == "junk":
        cells[draw(st.integers(0, 2))] = draw(st.text("xyzqk_", min_size=2, max_size=6))
    return cells, list(order), (t_scale, l_scale, e_scale), typo


@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(spec=headers())
def test_column_headers_are_read_by_name_or_refused_listing_the_accepted_names(spec):
    """Any accepted spelling, order and unit reads the same curve in µm and days; a
    misspelt or unknown header is refused with the file, the line and the accepted
    names - through load_csv and through `spheroid fit`, which writes nothing then."""
    import tempfile
    import warnings

    from spheroid import DataError
    from spheroid.io.data import load_csv

    cells, order, (ts, ls, es), typo = spec
    rows = np.array([[0.0, 100.0, 5.0], [2.0, 130.0, 6.0], [4.0, 170.0, 8.0]])
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        csv = tmp / "data.csv"
        header = ",".join(cells[i] for i in order)
        body = [",".join(f"{r[i]:g}" for i in order) for r in rows]
        csv.write_text("# a user's file\n" + "\n".join([header] + body) + "\n")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                curve = load_csv(csv)
        except DataError as exc:
            msg = str(exc)
            assert typo is not None, msg
            assert f"{csv}, line 2" in msg and ("accepted" in msg or "unit" in msg), msg
            cfg = copy.deepcopy(FIT_BASE)
            cfg["stage"][0]["curves"] = [{"file": str(csv), "condition": "mine"}]
            out = tmp / "out"
            rc, err = _call(["fit", str(_write(tmp, "f.toml", cfg)), "--out", str(out)])
            assert rc == 2 and "Traceback" not in err and "data.csv, line 2" in err, err
            assert len(err.strip().splitlines()) == 1 and not out.exists()
            return
        np.testing.assert_allclose(curve.t, rows[:, 0] * ts)
        np.testing.assert_allclose(curve.R, rows[:, 1] * ls)
        np.testing.assert_allclose(curve.R_upper - curve.R, rows[:, 2] * es)
