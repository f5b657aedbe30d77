r"""Phase diagrams of the equilibrium radius (paper Fig. 8A, B; Sec. 5.2.3).

:func:`phase_diagram` maps :func:`~spheroid.radial.equilibrium.equilibrium_radius` over a grid of
the chemical-energy coefficient k (the paper's axis is k/2) and the load strength — the gel
stiffness :math:`c_H` or the constant pressure :math:`P_{ext}` — and returns an
:class:`xarray.Dataset`. Each grid point is independent (:func:`phase_point`); the points
run through the sweep engine (:func:`spheroid.sweeps.map_points`), serially by default or
on local processes / a Dask cluster with ``executor=``. A point that fails is recorded with
status ``failed`` and its message, never raised.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from ..core.errors import ParameterError, SpheroidError
from ..model.loads import Gel, Pressure
from ..model.parameters import Parameters
from ..radial.equilibrium import STATUSES, equilibrium_radius, pressure_threshold

__all__ = ["LOAD_AXES", "phase_point", "phase_diagram", "status_names", "figure8",
           "FIGURE8_PARAMETERS", "threshold_figure"]

#: load axis name -> (load factory, units, long name)
LOAD_AXES = {
    "c_H": (lambda v: Gel(float(v)), "mu", "gel stiffness relative to the tumour, c_H"),
    "P_ext": (lambda v: Pressure(float(v)), "mu", "constant external pressure P_ext"),
}


def phase_point(parameters: Parameters, k: float, load_axis: str, value: float,
                R0: float, **options) -> tuple[float, str, str, float]:
    """One grid point: ``(R_eq or NaN, status, message, min f_etheta)``; never raises."""
    try:
        par = parameters.replace(k=float(k))
        load = LOAD_AXES[load_axis][0](value)
        res = equilibrium_radius(par, load, R0, **options)
    except SpheroidError as exc:
        return float("nan"), "failed", f"{type(exc).__name__}: {exc}", float("nan")
    except Exception as exc:  # a grid point that fails is recorded, not fatal
        return float("nan"), "failed", f"unexpected {type(exc).__name__}: {exc}", float("nan")
    R = float("nan") if res.R_eq is None else res.R_eq
    fe_min = float(res.fe_theta.min()) if res.fe_theta.size else float("nan")
    return R, res.status, res.message, fe_min


def _phase_item(item) -> tuple[float, str, str, float]:
    """:func:`phase_point` on one packed grid point (picklable, for the sweep engine)."""
    parameters, k, axis, value, R0, options = item
    return phase_point(parameters, k, axis, value, R0, **options)


def status_names() -> list[str]:
    """Status names in the order of their integer codes in a phase Dataset."""
    return list(STATUSES)


def phase_diagram(parameters: Parameters, k: Sequence[float], *, c_H: Sequence[float] | None
                  = None, P_ext: Sequence[float] | None = None, R0: float = 50.0,
                  progress: Callable[[int, int], None] | None = None,
                  executor="serial", workers: int | None = None,
                  scheduler: str | None = None, **options) -> xr.Dataset:
    r"""R_eq over a grid of k and c_H (gel) or k and P_ext (pressure).

    Parameters
    ----------
    parameters : Parameters
        β = 0, incompressible or compressible (K set); k is replaced by the grid values,
        the rest (γ_c, L, K) kept.
    k : sequence of float
        Chemical-energy coefficients (> 0); the paper plots k/2.
    c_H, P_ext : sequence of float
        Exactly one: gel stiffnesses or constant pressures [μ].
    R0 : float
        Gel stress-free radius [µm] (unused for a pressure).
    executor, workers, scheduler
        Where the grid points run (:func:`spheroid.sweeps.make_executor`): ``"serial"``
        (default), ``"process"`` (local cores) or ``"dask"`` (a scheduler address).
    **options
        Passed to :func:`~spheroid.radial.equilibrium.equilibrium_radius` (``N``, ``root``, ...).

    Returns
    -------
    xarray.Dataset
        Dims ``(k, c_H)`` or ``(k, P_ext)``, coordinate ``k_half`` = k/2; variables
        ``R_eq`` [µm] (NaN where none), ``status`` (int code, names in attribute
        ``flag_meanings``), ``message`` (str), ``fe_theta_min``; for a pressure also
        ``P_threshold`` along k (k/2, or the compressible :math:`P^*(k, K)`).
        Attributes ``model`` and ``K_mu`` (NaN when incompressible).
    """
    if (c_H is None) == (P_ext is None):
        raise ParameterError("give exactly one load axis: 'c_H' (gel) or 'P_ext' (pressure)")
    axis = "c_H" if c_H is not None else "P_ext"
    values = np.asarray(c_H if c_H is not None else P_ext, dtype=float)
    ks = np.asarray(k, dtype=float)
    if ks.ndim != 1 or values.ndim != 1 or ks.size == 0 or values.size == 0:
        raise ParameterError(f"'k' and '{axis}' must be non-empty 1-d lists")
    shape = (ks.size, values.size)
    R = np.full(shape, np.nan)
    code = np.zeros(shape, dtype=np.int8)
    msg = np.empty(shape, dtype=object)
    fe_min = np.full(shape, np.nan)
    from ..sweeps import map_points

    items = [(parameters, float(kk), axis, float(v), R0, options) for kk in ks
             for v in values]
    results = map_points(_phase_item, items, executor, workers=workers,
                         scheduler=scheduler, progress=progress, on_error="return")
    for n_ij, res in enumerate(results):
        i, j = divmod(n_ij, values.size)
        if isinstance(res, dict):  # the engine lost the point (its worker died)
            res = (float("nan"), "failed", f"{res['status']}: {res['message']}", float("nan"))
        R[i, j], st, msg[i, j], fe_min[i, j] = res
        code[i, j] = STATUSES.index(st)
    units, long = LOAD_AXES[axis][1], LOAD_AXES[axis][2]
    ds = xr.Dataset(
        {"R_eq": (("k", axis), R, {"units": "um", "long_name": "equilibrium radius"}),
         "status": (("k", axis), code, {
             "flag_values": np.arange(len(STATUSES), dtype=np.int8),
             "flag_meanings": " ".join(STATUSES),
             "long_name": "outcome of the shooting at each grid point"}),
         "message": (("k", axis), msg.astype(str), {"long_name": "what the solver found"}),
         "fe_theta_min": (("k", axis), fe_min, {"units": "1",
                                                "long_name": "min of f_etheta over r"})},
        coords={"k": ("k", ks, {"units": "mu", "long_name": "chemical energy coefficient k"}),
                "k_half": ("k", ks / 2, {"units": "mu", "long_name": "k/2"}),
                axis: (axis, values, {"units": units, "long_name": long})},
        attrs={"title": f"equilibrium radius over k and {axis} ({parameters.model}, "
               "beta = 0)", "model": parameters.model,
               "K_mu": float("nan") if parameters.K is None else float(parameters.K),
               "load": "gel" if axis == "c_H" else "pressure",
               "gamma_c": parameters.gamma_c, "L_um": parameters.L, "eta": parameters.eta,
               "R0_um": float(R0),
               "method": ("shooting + bisection, Supplement E" if parameters.K is None else
                          "outward shooting (spheroid.radial.equilibrium_compressible)"),
               **{f"option_{key}": str(val) for key, val in options.items()}})
    if axis == "P_ext":
        ds["P_threshold"] = ("k", np.array([pressure_threshold(kk, parameters.K)
                                            if kk > 0 else np.nan for kk in ks]),
                             {"units": "mu", "long_name": "largest P_ext with an "
                              "equilibrium (k/2, or K(1 - sqrt(1 - k/K)) compressible)"})
    return ds


#: Figure 8 setup: L = 65 µm, γ_c = 0.7 (paper Sec. 5.2.3); η does not enter (γ = 0).
FIGURE8_PARAMETERS = Parameters(eta=0.8, k=2.5, gamma_c=0.7, D=65.0**2, beta=0.0)
FIGURE8_K_HALF = tuple(float(v) for v in np.round(np.linspace(0.25, 4.0, 16), 4))
FIGURE8_C_H = tuple(float(v) for v in np.round(np.geomspace(0.02, 2.0, 16), 5))
FIGURE8_P_EXT = tuple(float(v) for v in np.round(np.linspace(0.1, 3.0, 16), 4))


def figure8(out, *, parameters: Parameters = FIGURE8_PARAMETERS,
            k_half: Sequence[float] = FIGURE8_K_HALF, c_H: Sequence[float] = FIGURE8_C_H,
            P_ext: Sequence[float] = FIGURE8_P_EXT, R0: float = 50.0,
            K: float | None = None, **options):
    """Regenerate Figure 8 A–D into directory ``out``; returns the written paths.

    A: R_eq over (k/2, c_H) for a gel stress-free at R0 = 50 µm; B: over (k/2, P_ext) with
    the threshold line (k/2); C, D: f_eθ(r) profiles at a few (k, c_H) and (k, P_ext).
    Data: ``figure8_gel.nc``, ``figure8_pressure.nc``, ``figure8_profiles.nc``.

    ``K`` set: the same layout for the compressible model with bulk modulus K (the
    threshold line is :math:`P^*(k, K)`; k/2 dotted); files are named ``figure8c_*``
    and ``N`` defaults to 400 (R_eq to ~1e-5 relative), plus
    :func:`threshold_figure` (``threshold_vs_K.png``).
    """
    from pathlib import Path

    from ..plotting.equilibrium import plot_fe_theta_profiles, plot_phase_diagram
    from ..radial.equilibrium import equilibrium_radius

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "figure8"
    if K is not None:
        parameters = parameters.replace(K=float(K))
        options.setdefault("N", 400)
        stem = "figure8c"
    ks = [2.0 * v for v in k_half]
    gel = phase_diagram(parameters, ks, c_H=c_H, R0=R0, **options)
    prs = phase_diagram(parameters, ks, P_ext=P_ext, R0=R0, **options)
    files = [out / f"{stem}_gel.nc", out / f"{stem}_pressure.nc"]
    gel.to_netcdf(files[0])
    prs.to_netcdf(files[1])
    for ds, name in ((gel, f"{stem}A_gel.png"), (prs, f"{stem}B_pressure.png")):
        plot_phase_diagram(ds).savefig(out / name, dpi=130)
        files.append(out / name)
    # C, D: profiles
    cases_C = [(k, 0.32) for k in (1.0, 2.5, 5.0)] + [(2.5, 1.0)]
    cases_D = [(k, 0.45) for k in (1.5, 2.5, 5.0)] + [(2.5, 1.0)]
    profiles = {}
    for tag, cases, make in (("C", cases_C, lambda v: Gel(v)),
                             ("D", cases_D, lambda v: Pressure(v))):
        res, labels = [], []
        axis = "c_H" if tag == "C" else "P_ext"
        for k, v in cases:
            r = equilibrium_radius(parameters.replace(k=k), make(v), R0, **options)
            res.append(r)
            labels.append(f"k/2 = {k / 2:g}, {axis} = {v:g}")
            if r.ok:
                profiles[f"{tag}_k{k:g}_{axis}{v:g}"] = r
        fig = plot_fe_theta_profiles(res, labels, scaled=True,
                                     title=f"Fig. 8{tag}: f_eθ at equilibrium "
                                     f"({'gel' if tag == 'C' else 'pressure'})")
        name = out / f"{stem}{tag}_profiles.png"
        fig.savefig(name, dpi=130)
        files.append(name)
    n = max(len(r.r) for r in profiles.values())
    dsP = xr.Dataset(coords={"node": np.arange(n)})
    for key, r in profiles.items():
        dsP[f"r_{key}"] = ("node", r.r, {"units": "um"})
        dsP[f"fe_theta_{key}"] = ("node", r.fe_theta, {"units": "1", "R_eq_um": r.R_eq})
    files.append(out / f"{stem}_profiles.nc")
    dsP.to_netcdf(files[-1])
    if K is not None:
        files += threshold_figure(out, parameters=parameters)
    return files


def threshold_figure(out, *, parameters: Parameters = FIGURE8_PARAMETERS,
                     k: Sequence[float] = (1.0, 2.5, 5.0),
                     K: Sequence[float] | None = None, check_K: Sequence[float] = (
                         0.5, 2.0, 5.0, 20.0, 100.0, 1000.0), N: int = 200):
    r"""The compressible pressure threshold :math:`P^*(k, K)` against K into ``out``.

    Lines: the closed form; markers: the largest :math:`P_{eq}(R)` found by the shooting
    (:func:`spheroid.radial.equilibrium_compressible.pressure_threshold_numerical`, R ≥ 0.01 µm)
    at ``check_K`` with γ_c, D of ``parameters``. Writes ``threshold_vs_K.png`` and
    ``threshold_vs_K.nc``; returns the paths.
    """
    from pathlib import Path

    from ..plotting.equilibrium import plot_threshold_curve
    from ..radial.equilibrium import pressure_threshold
    from ..radial.equilibrium_compressible import pressure_threshold_numerical

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    Ks = np.geomspace(0.3, 1.0e4, 200) if K is None else np.asarray(K, dtype=float)
    numerical = {}
    for kk in k:
        Pn = [pressure_threshold_numerical(parameters.replace(k=float(kk), K=float(v)), N)
              for v in check_K]
        numerical[kk] = (np.asarray(check_K, dtype=float), np.asarray(Pn))
    fig = plot_threshold_curve(k, Ks, numerical=numerical)
    png = out / "threshold_vs_K.png"
    fig.savefig(png, dpi=130)
    ds = xr.Dataset(
        {"P_threshold": (("k", "K"), np.array([[pressure_threshold(float(kk), float(v))
                                                 for v in Ks] for kk in k]),
                         {"units": "mu", "long_name": "K(1 - sqrt(1 - k/K)), K if k >= K"}),
         "P_threshold_shooting": (("k", "K_check"), np.array([numerical[kk][1] for kk in k]),
                                  {"units": "mu", "long_name": "max P_eq(R) by shooting"})},
        coords={"k": ("k", np.asarray(k, dtype=float), {"units": "mu"}),
                "K": ("K", Ks, {"units": "mu"}),
                "K_check": ("K_check", np.asarray(check_K, dtype=float), {"units": "mu"})},
        attrs={"gamma_c": parameters.gamma_c, "L_um": parameters.L, "N": N})
    nc = out / "threshold_vs_K.nc"
    ds.to_netcdf(nc)
    return [png, nc]
