"""``spheroid run`` for a ``[geometry] kind = "axisymmetric"`` configuration.

Writes into the output folder (through a temporary folder, moved in at the end):

``radius.csv``     t [day], R [µm] = (3V/4π)^{1/3} (volume-equivalent radius)
``shape.csv``      t [day], extent_r, extent_z [µm] (the surface's largest r and z:
                   the semi-axes of an ellipsoid), aspect_ratio = extent_z/extent_r
``fields/``        ``fields.xdmf`` (one XDMF time series: the reference (r, z) section
                   as quadratic triangles, point data u, J_e, sigma_rr, sigma_tt,
                   sigma_N, gamma, c at every saved time, cell data region = 1 tumour,
                   2 gel; the current shape is the reference points + u, "Warp By
                   Vector" u in ParaView), and the same per time as
                   ``section_NNNN.vtu`` + ``fields.pvd``
``shape.png``      section outline over time and R(t), aspect ratio(t)
``fields.png``     J_e, σ_N, γ, c on the section at the last saved time
``config.toml``, ``summary.json``
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError, ParameterError
from ..core.version import __version__
from ..model.loads import Free, Gel, Pressure

__all__ = ["run_config", "model_from_config", "write_outputs"]

FIELDS = ("J_e", "sigma_rr", "sigma_tt", "sigma_N", "gamma", "c")


def model_from_config(config):
    """The :class:`~spheroid.axisym.AxisymmetricModel` of a validated run configuration."""
    try:
        import meshio  # noqa: F401
        import skfem  # noqa: F401
    except ImportError as exc:
        raise ConfigError(f"[geometry] kind = 'axisymmetric' needs the optional extra "
                          f"'axisym' ({exc.name} is not installed): "
                          "pip install \"spheroid[axisym]\"") from None
    from .solver import AxisymmetricModel

    g = config.geometry or {}
    if config.model not in ("compressible", "incompressible"):
        raise ConfigError(f"[geometry] kind = 'axisymmetric' solves model = 'compressible' "
                          f"or 'incompressible', not {config.model!r}")
    if not isinstance(config.load, (Free, Pressure, Gel)):
        raise ConfigError("[geometry] kind = 'axisymmetric' takes a single [load] (free, "
                          "pressure or gel), not a [[protocol]] or release/start times")
    if g.get("shape", "sphere") == "sphere":
        a = c = config.R0
    else:
        a, c = g["a"], g["c"]
    try:
        return AxisymmetricModel(config.parameters, config.load, a, c, h=g.get("h"),
                                 h_surface=g.get("h_surface"),
                                 gel_extent=g.get("gel_extent", 30.0),
                                 gel_K=g.get("gel_K", 100.0), wall_z=g.get("wall_z"),
                                 growth=config.growth,
                                 growth_parameters=config.growth_parameters)
    except ParameterError as exc:
        raise ConfigError(f"[geometry] {exc}") from None


def run_config(config, out, *, progress=None) -> dict:
    """Run an axisymmetric configuration and write its outputs into ``out``; returns the
    summary dict (``status``, ``message``, ``R_final_um``, ``files``, ...)."""
    model = model_from_config(config)
    dt = config.options.dt if config.options.dt is not None else config.options.dt_max
    step = {} if dt is None else {"dt": dt}  # unset: the axisymmetric solver's own default
    res = model.run(config.t_end, **step, output_interval=config.output_interval,
                    progress=progress if callable(progress) else None)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        tmpd = Path(tmp)
        files = write_outputs(model, res, tmpd)
        (tmpd / "config.toml").write_text(config.to_toml())
        summary = {
            "status": res.status,
            "message": res.message,
            "model": config.model,
            "geometry": dict(config.geometry or {}),
            "growth_law": model.law.name,
            "growth_parameters": dict(zip(model.law.parameter_names,
                                          model.theta.tolist(), strict=True)),
            "growth_law_dissipative": bool(model.law.dissipative),
            "ignored_parameters": list(model.law.ignored()),
            "R0_um": float(res.R[0]),
            "t_final_day": float(res.t[-1]),
            "R_final_um": float(res.R[-1]),
            "aspect_ratio_final": float(res.aspect_ratio[-1]),
            "n_steps": int(res.stats["steps"]),
            "wall_s": float(res.stats["wall_s"]),
            "mesh": {"h_um": model.h, "elements": res.stats["n_elements"],
                     "tumour_elements": res.stats["n_tumour_elements"],
                     "dofs": res.stats["n_dofs"]},
            "time_s": {k: float(res.stats[k]) for k in ("t_mech", "t_residual", "t_tangent",
                                                         "t_solve", "t_nutrient", "t_growth")},
            "newton_iterations": int(res.stats["newton_iterations"]),
            "factorizations": int(res.stats["factorizations"]),
            "step_retries": int(res.stats["retries"]),
            "spheroid_version": __version__,
            "files": ", ".join(files + ["config.toml", "summary.json"]),
        }
        (tmpd / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        out.mkdir(parents=True, exist_ok=True)
        for f in tmpd.iterdir():
            target = out / f.name
            if target.is_dir():
                shutil.rmtree(target)
            shutil.move(str(f), target)
    return summary


def write_outputs(model, res, folder: Path) -> list[str]:
    """radius.csv, shape.csv, fields/*.vtu + fields.pvd, shape.png, fields.png."""
    import meshio

    folder = Path(folder)
    with (folder / "radius.csv").open("w") as fh:
        fh.write("t,R\n")
        for t, R in zip(res.t, res.R, strict=True):
            fh.write(f"{t:.10g},{R:.10g}\n")
    with (folder / "shape.csv").open("w") as fh:
        fh.write("t,extent_r,extent_z,aspect_ratio\n")
        for t, er, ez, ar in zip(res.t, res.extent_r, res.extent_z, res.aspect_ratio,
                                 strict=True):
            fh.write(f"{t:.10g},{er:.10g},{ez:.10g},{ar:.10g}\n")
    fdir = folder / "fields"
    fdir.mkdir()
    nodes = model.p2_nodes()
    X = np.zeros((nodes["X"].shape[0], 3))
    X[:, :2] = nodes["X"]
    cells = [("triangle6", nodes["cells"])]
    region = np.where(np.isin(np.arange(model.mesh.t.shape[1]), model.tumour_el), 1, 2)
    entries = []
    with meshio.xdmf.TimeSeriesWriter(fdir / "fields.xdmf", data_format="XML") as writer:
        writer.write_points_cells(X, cells)
        for i, (t, snap) in enumerate(zip(res.t, res.snapshots, strict=True)):
            data = node_fields(model, snap)
            writer.write_data(float(t), point_data=data, cell_data={"region": [region]})
            name = f"section_{i:04d}.vtu"
            meshio.write(fdir / name, meshio.Mesh(X, cells, point_data=data,
                                                  cell_data={"region": [region]}))
            entries.append(f'    <DataSet timestep="{t:.10g}" part="0" file="{name}"/>')
    (fdir / "fields.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    files = ["radius.csv", "shape.csv", "fields/ (fields.xdmf time series; VTU series, "
             "fields.pvd)"]
    if res.snapshots:
        plot_shape(model, res).savefig(folder / "shape.png", dpi=110)
        plot_fields(model, res.snapshots[-1], res.t[-1]).savefig(folder / "fields.png",
                                                                  dpi=110)
        files += ["shape.png", "fields.png"]
    return files


def node_fields(model, snap) -> dict:
    """The saved fields of one snapshot at the P2 nodes of :meth:`~spheroid.axisym.
    AxisymmetricModel.p2_nodes`: ``u`` (3 components: u_r, u_z, 0) and ``c`` exact
    (they are quadratic), the others (lumped projections to the vertices) interpolated
    linearly along each edge; tumour-only fields are NaN in the gel."""
    nodes = model.p2_nodes()
    n = nodes["X"].shape[0]
    u3 = np.zeros((n, 3))
    u3[:, :2] = snap["u_nodes"]
    data = {"u": u3, "c": snap["c_nodes"]}
    ends = model.mesh.facets
    for name in FIELDS:
        if name == "c":
            continue
        v = np.empty(n)
        v[nodes["vertex"]] = snap[name]
        v[nodes["edge"]] = 0.5 * (snap[name][ends[0]] + snap[name][ends[1]])
        data[name] = v
    return data


def _outline(model, snap):
    nodes = model.surface_nodes()
    x = snap["points"][nodes]
    r = np.concatenate([x[:, 0], x[::-1, 0]])
    z = np.concatenate([x[:, 1], -x[::-1, 1]])
    return r, z


def plot_shape(model, res):
    """Outline of the (r, z) section at the saved times, R(t) and the aspect ratio."""
    from matplotlib import cm as mcm
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 3.6), layout="constrained")
    ax0, ax1, ax2 = fig.subplots(1, 3)
    cmap = mcm.get_cmap("viridis") if hasattr(mcm, "get_cmap") else None
    n = len(res.snapshots)
    for i, snap in enumerate(res.snapshots):
        r, z = _outline(model, snap)
        color = cmap(i / max(n - 1, 1)) if cmap else None
        ax0.plot(r, z, color=color, lw=1.2, label=f"t = {res.t[i]:g} d"
                 if i in (0, n - 1) else None)
    ax0.set_aspect("equal")
    ax0.set_xlabel("r [µm]")
    ax0.set_ylabel("z [µm]")
    ax0.set_title("section outline over time")
    ax0.legend(fontsize=8)
    ax1.plot(res.t, res.R, "o-", ms=3)
    ax1.set_xlabel("t [day]")
    ax1.set_ylabel(r"R = $(3V/4\pi)^{1/3}$ [µm]")
    ax2.plot(res.t, res.aspect_ratio, "o-", ms=3)
    ax2.set_xlabel("t [day]")
    ax2.set_ylabel("aspect ratio extent_z / extent_r")
    return fig


def plot_fields(model, snap, t):
    """J_e, σ_N, γ and c on the current tumour section (quarter section mirrored in z)."""
    from matplotlib.figure import Figure
    from matplotlib.tri import Triangulation

    fig = Figure(figsize=(8.0, 8.0), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    tri = model.mesh.t[:, model.tumour_el].T
    pts = snap["points"]
    labels = {"J_e": r"$J_e$", "sigma_N": r"$\sigma_N$ [$\mu$]",
              "gamma": r"$\gamma$ [1/day]", "c": r"$c$"}
    for ax, name in zip(axes, labels, strict=True):
        vals = snap[name]
        for sign in (1.0, -1.0):
            T = Triangulation(pts[:, 0], sign * pts[:, 1], tri)
            pc = ax.tripcolor(T, np.nan_to_num(vals), shading="gouraud",
                              vmin=np.nanmin(vals[tri]), vmax=np.nanmax(vals[tri]))
        fig.colorbar(pc, ax=ax)
        used = np.unique(tri)
        rmax, zmax = 1.05 * pts[used, 0].max(), 1.05 * pts[used, 1].max()
        ax.set_xlim(0.0, rmax)
        ax.set_ylim(-zmax, zmax)
        ax.set_aspect("equal")
        ax.set_title(f"{labels[name]} at t = {t:g} day")
        ax.set_xlabel("r [µm]")
        ax.set_ylabel("z [µm]")
    return fig
