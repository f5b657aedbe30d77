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
from spheroid.core.errors import ConfigError  # noqa: E402
from spheroid.io.config import _GEOMETRY_KEYS, example_config_paths, load_config  # noqa: E402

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

    raw = dict(_cfg(), model="incompressible", parameter_set="table1-incompressible",
               growth={"law": "budday2015"})          # the law's own model refusal
    with pytest.raises(ConfigError, match="incompressible"):
        model_from_config(load_config(raw))
    raw["growth"] = {"law": "garcia2017"}              # plug-in laws run incompressible
    assert model_from_config(load_config(raw)) is not None
    raw = dict(_cfg(), load={"kind": "free", "removed_at": 1.0})
    with pytest.raises(ConfigError, match="protocol"):
        model_from_config(load_config(raw))


def test_spheroid_run_on_an_ellipsoid_writes_shape_fields_and_figures(tmp_path, capsys):
    import tomllib

    from spheroid.io.config import to_toml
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
    assert summary["step_retries"] == 0 and summary["factorizations"] >= 1


def test_bundled_axisymmetric_configs_load():
    names = [n for n in example_config_paths() if n.startswith("axisym-")]
    assert {"axisym-sphere-free", "axisym-sphere-gel", "axisym-oblate-free",
            "axisym-oblate-gel"} <= set(names)
    for n in names:
        cfg = load_config(example_config_paths()[n])
        assert cfg.geometry["kind"] == "axisymmetric"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["axisym-sphere-free", "axisym-sphere-gel",
                                  "axisym-sphere-gel-incompressible"])
def test_bundled_sphere_configs_agree_with_the_radial_solver(tmp_path, name):
    """Run as a user would: the bundled sphere configs over 10 days, R(t) within 1 % of
    the radial solver."""
    cfg = load_config(example_config_paths()[name])
    out = tmp_path / name
    assert main(["run", str(example_config_paths()[name]), "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader(Path(out / "radius.csv").open()))
    t = np.array([float(r["t"]) for r in rows])
    R = np.array([float(r["R"]) for r in rows])
    sol = simulate(cfg.parameters, cfg.load, cfg.R0, cfg.t_end, model=cfg.model)
    np.testing.assert_allclose(R, sol.radius_at(t), rtol=1e-2)


def _p2_volume_of_revolution(X, cells):
    """4 pi * integral of r over quadratic triangles with nodes X (triangle6 order): the
    volume of the body of revolution of both halves (degree-4 rule: exact here)."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTri

    q, w = get_quadrature(RefTri, 4)
    xi, eta = q
    l1, l2, l3 = 1 - xi - eta, xi, eta
    N = np.stack([l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), l3 * (2 * l3 - 1),
                  4 * l1 * l2, 4 * l2 * l3, 4 * l3 * l1])
    dxi = np.stack([-(4 * l1 - 1), 4 * l2 - 1, 0 * xi, 4 * (l1 - l2), 4 * l3, -4 * l3])
    deta = np.stack([-(4 * l1 - 1), 0 * xi, 4 * l3 - 1, -4 * l2, 4 * l2, 4 * (l1 - l3)])
    x = X[cells][..., :2]                                     # (ne, 6, 2)
    r = np.einsum("aq,ea->eq", N, x[..., 0])
    jac = (np.einsum("aq,ea->eq", dxi, x[..., 0]) * np.einsum("aq,ea->eq", deta, x[..., 1])
           - np.einsum("aq,ea->eq", deta, x[..., 0]) * np.einsum("aq,ea->eq", dxi, x[..., 1]))
    return 4 * np.pi * float(np.sum(r * np.abs(jac) * w))


@pytest.mark.parametrize("load", [{"kind": "free"}, {"kind": "gel", "c_H": 0.87}])
def test_the_xdmf_time_series_reads_back_and_gives_radius_csv(tmp_path, load):
    """As a user would: open fields/fields.xdmf with meshio, move the reference
    quadratic section by u at each time, and recompute the volume-equivalent radius of
    the tumour cells: it is radius.csv; the times are those of radius.csv."""
    import meshio

    from spheroid.io.config import to_toml
    path = tmp_path / "c.toml"
    path.write_text(to_toml(dict(_cfg(h=12.0), load=load)))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader((out / "radius.csv").open()))
    shape = list(csv.DictReader((out / "shape.csv").open()))
    with meshio.xdmf.TimeSeriesReader(out / "fields" / "fields.xdmf") as reader:
        points, cells = reader.read_points_cells()
        assert [c.type for c in cells] == ["triangle6"]
        assert reader.num_steps == len(rows) == 3
        for k in range(reader.num_steps):
            t, point_data, cell_data = reader.read_data(k)
            assert t == pytest.approx(float(rows[k]["t"]))
            assert set(point_data) >= {"u", "J_e", "sigma_N", "gamma", "c"}
            tumour = cells[0].data[cell_data["region"][0] == 1]
            current = points + point_data["u"]
            R = (3 * _p2_volume_of_revolution(current, tumour) / (4 * np.pi)) ** (1 / 3)
            assert R == pytest.approx(float(rows[k]["R"]), rel=1e-9)
            surf = np.unique(tumour)
            assert current[surf, 0].max() == pytest.approx(float(shape[k]["extent_r"]),
                                                           rel=1e-9)
            if k == 0:    # the points are the reference section: u = 0 at t = 0
                assert np.abs(point_data["u"]).max() == 0.0
                assert R == pytest.approx(50.0, rel=1e-4)
            assert np.isnan(point_data["c"]).any() == (load["kind"] == "gel")
    vtu = meshio.read(sorted((out / "fields").glob("section_*.vtu"))[-1])
    np.testing.assert_array_equal(vtu.points, points)
    np.testing.assert_array_equal(vtu.point_data["u"], point_data["u"])


def test_spheroid_run_of_the_incompressible_model(tmp_path):
    from spheroid.io.config import to_toml
    raw = dict(_cfg(h=12.0), model="incompressible", parameter_set="table1-incompressible")
    path = tmp_path / "inc.toml"
    path.write_text(to_toml(raw))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "success" and summary["model"] == "incompressible"
    cfg = load_config(raw)
    rows = list(csv.DictReader((out / "radius.csv").open()))
    t = np.array([float(r["t"]) for r in rows])
    R = np.array([float(r["R"]) for r in rows])
    sol = simulate(cfg.parameters, cfg.load, cfg.R0, cfg.t_end, model="incompressible")
    np.testing.assert_allclose(R, sol.radius_at(t), rtol=2e-3)
