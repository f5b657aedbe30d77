"""`spheroid run` with a [geometry] table: validation, dispatch and the written outputs."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("skfem")
pytest.importorskip("meshio")

from spheroid import simulate  # noqa: E402
from spheroid.cli import main  # noqa: E402
from spheroid.config import _GEOMETRY_KEYS, example_config_paths, load_config  # noqa: E402
from spheroid.errors import ConfigError  # noqa: E402

BASE = {
    "model": "compressible",
    "parameter_set": "table1-compressible",
    "initial": {"R0": 50.0},
    "load": {"kind": "free"},
    "time": {"t_end": 1.0, "output_interval": 0.5},
    "solver": {"dt": 0.1},
}


def _cfg(**geometry):
    return {**BASE, "geometry": {"kind": "axisymmetric", **geometry}}


def test_geometry_table_is_validated_and_declared():
    assert {"kind", "shape", "a", "c", "h", "h_surface", "wall_z"} <= set(_GEOMETRY_KEYS)
    cfg = load_config(_cfg(shape="ellipsoid", a=60.0, c=40.0, h=10.0))
    assert cfg.geometry["shape"] == "ellipsoid" and cfg.geometry["a"] == 60.0
    raw = {k: v for k, v in _cfg(shape="ellipsoid", a=60.0, c=40.0).items() if k != "initial"}
    assert load_config(raw).R0 == pytest.approx((60.0 ** 2 * 40.0) ** (1 / 3))
    assert load_config(BASE).geometry is None
    assert load_config(cfg.to_dict()).geometry == cfg.geometry     # round trip
    for bad, match in (({"shape": "cube"}, "shape"), ({"shape": "ellipsoid", "a": 5.0}, "'c'"),
                       ({"h": -1.0}, "h"), ({"kind": "3d"}, "kind"), ({"hh": 1.0}, "hh"),
                       ({"a": 3.0}, "ellipsoid")):
        with pytest.raises(ConfigError, match=match):
            load_config(_cfg(**bad))


def test_axisymmetric_run_refuses_what_it_cannot_do(tmp_path):
    from spheroid.axisym.run import model_from_config

    raw = dict(_cfg(), model="incompressible", parameter_set="table1-incompressible")
    with pytest.raises(ConfigError, match="compressible"):
        model_from_config(load_config(raw))
    raw = dict(_cfg(), load={"kind": "free", "release_time": 1.0})
    with pytest.raises(ConfigError, match="protocol"):
        model_from_config(load_config(raw))


def test_spheroid_run_on_an_ellipsoid_writes_shape_fields_and_figures(tmp_path, capsys):
    import tomllib

    from spheroid.config import to_toml
    path = tmp_path / "oblate.toml"
    path.write_text(to_toml(_cfg(shape="ellipsoid", a=60.0, c=40.0, h=15.0)))
    assert tomllib.loads(path.read_text())["geometry"]["a"] == 60.0
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    assert "shape.csv" in capsys.readouterr().out
    rows = list(csv.DictReader((out / "shape.csv").open()))
    assert [float(r["t"]) for r in rows] == [0.0, 0.5, 1.0]
    assert float(rows[0]["extent_r"]) == pytest.approx(60.0)
    assert float(rows[0]["aspect_ratio"]) == pytest.approx(40.0 / 60.0)
    assert float(rows[-1]["extent_r"]) > 60.0
    radius = list(csv.DictReader((out / "radius.csv").open()))
    assert float(radius[0]["R"]) == pytest.approx((60.0 ** 2 * 40.0) ** (1 / 3), rel=1e-4)
    import meshio
    vtus = sorted((out / "fields").glob("section_*.vtu"))
    assert len(vtus) == 3 and (out / "fields" / "fields.pvd").is_file()
    mesh = meshio.read(vtus[-1])
    for name in ("u", "J_e", "sigma_N", "gamma", "c"):
        assert name in mesh.point_data
    assert np.nanmax(mesh.point_data["c"]) == pytest.approx(1.0)
    for f in ("shape.png", "fields.png", "config.toml", "summary.json"):
        assert (out / f).is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "success" and summary["mesh"]["dofs"] > 0


def test_bundled_axisymmetric_configs_load():
    names = [n for n in example_config_paths() if n.startswith("axisym-")]
    assert {"axisym-sphere-free", "axisym-sphere-gel", "axisym-oblate-free",
            "axisym-oblate-gel"} <= set(names)
    for n in names:
        cfg = load_config(example_config_paths()[n])
        assert cfg.geometry["kind"] == "axisymmetric"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["axisym-sphere-free", "axisym-sphere-gel"])
def test_bundled_sphere_configs_agree_with_the_radial_solver(tmp_path, name):
    """Run as a user would: the bundled sphere configs over 10 days, R(t) within 1 % of
    the radial solver."""
    cfg = load_config(example_config_paths()[name])
    out = tmp_path / name
    assert main(["run", str(example_config_paths()[name]), "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader(Path(out / "radius.csv").open()))
    t = np.array([float(r["t"]) for r in rows])
    R = np.array([float(r["R"]) for r in rows])
    sol = simulate(cfg.parameters, cfg.load, cfg.R0, cfg.t_end, model="compressible")
    np.testing.assert_allclose(R, sol.radius_at(t), rtol=1e-2)
