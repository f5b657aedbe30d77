"""The result of a simulation: arrays, status, provenance, and export.

A :class:`Solution` holds the saved times ``t``, the radius ``R(t)``, the fields on the
ξ grid at the saved times, the dense radius trace of every time step, a status with a
message, and the parameters, load and solver options that produced it. It converts to an
:class:`xarray.Dataset` (dims ``time``, ``xi``; ``r = xi * R`` as a coordinate; units in
attributes) that saves to netCDF, and writes R(t) as CSV.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.status import OK_STATUSES, RunStatus

__all__ = ["Solution", "FIELD_INFO", "DIAGNOSTIC_INFO", "STATUSES", "variable_attrs",
           "LazyFields"]

#: status → meaning of the statuses a simulation can end with (the solver's part of
#: :class:`spheroid.RunStatus`). ``success`` and ``vanished`` are legitimate outcomes.
STATUSES = {s.value: s.meaning for s in RunStatus
            if s not in (RunStatus.INVALID, RunStatus.ERROR, RunStatus.CRASHED,
                         RunStatus.PENDING)}

#: CF-style units of a quantity in units of the shear modulus μ: the value is μ-scaled,
#: i.e. dimensionless; every such variable also carries ``units_note`` (see
#: :data:`spheroid.model.units.STRESS_UNIT_NOTE`) saying which scale it is in.
MU = "1"
_MU_NOTE = "in units of the tumour shear modulus mu (mu = 1), not Pa"
_MU_VOLUME_NOTE = "in units of mu um3 (shear modulus times cubic micrometre)"
_MU_POWER_NOTE = "in units of mu um3 day-1 (shear modulus times cubic micrometre per day)"

#: field name → (long name, CF units); stress-like fields have units "1" = units of μ
FIELD_INFO: dict[str, tuple[str, str]] = {
    "fe_r": ("radial elastic stretch f_er", "1"),
    "fe_theta": ("hoop elastic stretch f_etheta", "1"),
    "J_e": ("elastic volume ratio J_e = f_er f_etheta^2", "1"),
    "rho": ("density rho = 1/J_e (units of rho_0)", "1"),
    "sigma_rr": ("radial Cauchy stress sigma_rr (units of mu)", MU),
    "sigma_tt": ("hoop Cauchy stress sigma_thetatheta (units of mu)", MU),
    "sigma_N": ("normal stress average sigma_N = tr(sigma)/3 (units of mu)", MU),
    "p": ("pressure p (Lagrange multiplier; incompressible) or -sigma_N + I_1/3 "
          "(units of mu)", MU),
    "gamma": ("volumetric growth rate gamma", "day-1"),
    "v": ("radial velocity v", "um day-1"),
    "c": ("nutrient concentration c (units of c_0)", "1"),
    "W": ("strain energy density W (units of mu)", MU),
    "g_r": ("radial growth stretch F_g,rr", "1"),
    "g_theta": ("hoop growth stretch F_g,thetatheta", "1"),
    "J_g": ("growth volume ratio J_g = det F_g", "1"),
}
#: fields in units of μ (they get the ``units_note`` attribute)
MU_FIELDS = frozenset({"sigma_rr", "sigma_tt", "sigma_N", "p", "W"})

#: scalar diagnostic → (long name, CF units, note); energies in μ µm³, rates in μ µm³/day
DIAGNOSTIC_INFO: dict[str, tuple[str, str, str]] = {
    "E_w": ("elastic energy E_w = integral of W/J_e dV", "um3", _MU_VOLUME_NOTE),
    "E_c": ("chemical energy E_c = integral of rho k c^2/2 dV", "um3", _MU_VOLUME_NOTE),
    "E": ("total free energy E = E_w + E_c", "um3", _MU_VOLUME_NOTE),
    "dE_dt": ("rate of change of the free energy dE/dt", "um3 day-1", _MU_POWER_NOTE),
    "Q": ("growth coupling Q", "um3 day-1", _MU_POWER_NOTE),
    "D_rearrangement": ("rearrangement dissipation", "um3 day-1", _MU_POWER_NOTE),
    "D_uptake": ("nutrient uptake dissipation", "um3 day-1", _MU_POWER_NOTE),
    "D_diffusion": ("nutrient diffusion dissipation", "um3 day-1", _MU_POWER_NOTE),
    "influx": ("nutrient energy influx through the boundary", "um3 day-1", _MU_POWER_NOTE),
    "external_work": ("power of the external traction", "um3 day-1", _MU_POWER_NOTE),
    "energy_residual": ("residual of the energy identity dE/dt - (Q - D + influx + "
                        "external_work)", "um3 day-1", _MU_POWER_NOTE),
    "energy_residual_rel": ("energy identity residual relative to its largest term", "1",
                            ""),
    "force_residual": ("largest force-balance residual max |R div sigma|", MU, _MU_NOTE),
    "traction_error": ("boundary traction error |sigma_rr(R) + F_ext|", MU, _MU_NOTE),
}


def variable_attrs(name: str) -> dict[str, str]:
    """CF-style ``long_name`` and ``units`` (plus ``units_note`` for quantities in
    units of μ) of a saved field or diagnostic; an undeclared name gets
    ``units = "1"`` and a note that no unit is declared."""
    if name in FIELD_INFO:
        long, units = FIELD_INFO[name]
        attrs = {"long_name": long, "units": units}
        if name in MU_FIELDS:
            attrs["units_note"] = _MU_NOTE
        return attrs
    if name in DIAGNOSTIC_INFO:
        long, units, note = DIAGNOSTIC_INFO[name]
        attrs = {"long_name": long, "units": units}
        if note:
            attrs["units_note"] = note
        return attrs
    return {"long_name": name, "units": "1", "units_note": "no unit declared"}


class LazyFields(Mapping):
    """The fields of a :class:`Solution` (name → array of shape (n_t, N+1)), computed
    from the saved states by ``compute()`` on first access, once.

    A run whose caller reads only R(t) (a radius fit, a sweep of final radii) never
    pays for the fields. Read like a dict; pickles and copies as a plain dict of the
    computed arrays.
    """

    def __init__(self, compute: Callable[[], dict[str, np.ndarray]]):
        self._compute: Callable[[], dict[str, np.ndarray]] | None = compute
        self._data: dict[str, np.ndarray] | None = None

    def _get(self) -> dict[str, np.ndarray]:
        if self._data is None:
            self._data = dict(self._compute())
            self._compute = None
        return self._data

    def __getitem__(self, name: str) -> np.ndarray:
        return self._get()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __reduce__(self):
        return dict, (self._get(),)

    def __repr__(self) -> str:
        return repr(self._get())


@dataclass(frozen=True, eq=False)
class Solution:
    """A simulation result.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Saved times [day], non-decreasing: in the compressible model a load switch
        time appears twice, the state before and after the elastic jump
        (:attr:`switch_side`).
    xi : ndarray, shape (N+1,)
        Rescaled radius ξ = r/R.
    R : ndarray, shape (n_t,)
        Tumour radius at the saved times [µm].
    fields : dict[str, ndarray of shape (n_t, N+1)]
        Fields on the ξ grid (see :data:`FIELD_INFO`).
    status : str
        One of :data:`STATUSES`.
    message : str
        What happened; for a failure, when, where and what to change.
    model : str
        ``"incompressible"`` or ``"compressible"``.
    parameters, load, options
        What produced the solution.
    R0 : float
        Initial radius [µm].
    trace_t, trace_R : ndarray
        Time and radius after every time step (dense trace, includes t = 0).
    diagnostics : dict[str, ndarray of shape (n_t,)]
        Scalar diagnostics at the saved times (e.g. energy budget, force residual).
    stats : dict
        Solver statistics (steps, smallest and largest time step, wall time).
    growth : str
        Name of the growth law that gave γ and Γ_D.
    growth_parameters : dict[str, float]
        The law's parameters (all of them, defaults filled in).
    """

    t: np.ndarray
    xi: np.ndarray
    R: np.ndarray
    fields: dict[str, np.ndarray]
    status: str
    message: str
    model: str
    parameters: Any
    load: Any
    options: Any
    R0: float
    trace_t: np.ndarray
    trace_R: np.ndarray
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    growth: str = "paper"
    growth_parameters: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True for the legitimate outcomes ``success`` and ``vanished``."""
        return self.status in OK_STATUSES

    @property
    def r(self) -> np.ndarray:
        """Physical radius r = ξ R(t) [µm], shape (n_t, N+1)."""
        return self.xi[None, :] * self.R[:, None]

    def __getitem__(self, name: str) -> np.ndarray:
        """A field by name, e.g. ``sol["gamma"]``; ``"R"``, ``"t"`` and ``"r"`` too."""
        if name in ("R", "t", "r", "xi"):
            return getattr(self, name)
        try:
            return self.fields[name]
        except KeyError:
            if name in self.diagnostics:
                return self.diagnostics[name]
            raise KeyError(f"no field {name!r}; available: "
                           f"{', '.join(list(self.fields) + list(self.diagnostics))}") from None

    def checked(self) -> Solution:
        """``self``, or for a ``success``/``vanished`` solution whose radius went negative
        or non-finite (a numerical blow-up the step control did not catch) a copy with
        status ``breakdown``, a message saying when, and — following the runner's
        convention for failures — NaN in R, the fields and the diagnostics from the first
        bad saved time on, and the step trace cut before its first bad step. Never a
        result, and never a negative radius in an output."""
        if not self.ok:
            return self
        trace_R = np.asarray(self.trace_R, float)
        R = np.asarray(self.R, float)
        bad_trace = ~np.isfinite(trace_R) | (trace_R < 0)
        bad_saved = ~np.isfinite(R) | (R < 0)
        if not (bad_trace.any() or bad_saved.any()):
            return self
        from dataclasses import replace

        if bad_trace.any():
            k = int(np.argmax(bad_trace))
            when, value = float(self.trace_t[k]), float(trace_R[k])
        else:
            k = len(trace_R)
            i = int(np.argmax(bad_saved))
            when, value = float(self.t[i]), float(R[i])
        first = int(np.argmax(bad_saved)) if bad_saved.any() else \
            int(np.searchsorted(self.t, when, side="left"))

        def cut(a):
            a = np.array(a, dtype=float, copy=True)
            a[first:] = np.nan
            return a

        return replace(
            self, status="breakdown", R=cut(R),
            fields={n: cut(v) for n, v in self.fields.items()},
            diagnostics={n: cut(v) for n, v in self.diagnostics.items()},
            trace_t=np.asarray(self.trace_t)[:max(k, 1)], trace_R=trace_R[:max(k, 1)],
            message=(f"numerical blow-up: the radius became {value:.4g} um at t = {when:g} "
                     f"day although the solver reported {self.status!r}; this is not a "
                     "result (radii from then on are NaN). Reduce [solver] dt_max, or check "
                     "the load's units (stresses in units of mu). Solver message: "
                     f"{self.message}"))
    @property
    def switch_side(self) -> np.ndarray:
        """Per saved time: −1 for the state just before a load switch's elastic jump
        (R(T⁻)), +1 just after it (R(T⁺)), 0 elsewhere. A switch time of the
        compressible model appears twice in :attr:`t` (T⁻ row first)."""
        side = np.zeros(self.t.size, dtype=np.int8)
        dup = np.flatnonzero(np.diff(self.t) == 0.0)
        side[dup] = -1
        side[dup + 1] = 1
        return side

    def radius_at(self, times) -> np.ndarray:
        """R at arbitrary times [day] by linear interpolation of the per-step trace.

        At a load switch of the compressible model, where R jumps, the trace holds the
        switch time twice; there ``radius_at`` returns R(T⁺), the radius after the
        elastic jump (R is right-continuous), and interpolates on each side of the jump
        separately. Times beyond the end of the run (e.g. after the tumour vanished)
        give NaN.
        """
        times = np.asarray(times, dtype=float)
        tt = np.asarray(self.trace_t, dtype=float)
        RR = np.asarray(self.trace_R, dtype=float)
        if tt.size < 2:
            out = np.full(times.shape, RR[0] if RR.size else np.nan)
        else:
            i = np.clip(np.searchsorted(tt, times, side="right"), 1, tt.size - 1)
            t0, t1 = tt[i - 1], tt[i]
            with np.errstate(invalid="ignore", divide="ignore"):
                w = np.where(t1 > t0, (times - t0) / (t1 - t0), 1.0)
            w = np.clip(w, 0.0, 1.0)
            out = (1.0 - w) * RR[i - 1] + w * RR[i]
        out = np.where(times > tt[-1] + 1e-12, np.nan, out)
        return out

    def profile(self, name: str, time: float) -> np.ndarray:
        """The field ``name`` at the saved time nearest to ``time`` (at a load switch
        saved twice: the state after the jump, T⁺)."""
        d = np.abs(self.t - time)
        i = int(np.flatnonzero(d == d.min())[-1])
        return self[name][i]

    # ---------------------------------------------------------------- export
    def to_xarray(self):
        """Convert to an :class:`xarray.Dataset` (dims ``time``, ``xi``)."""
        import xarray as xr

        from ..core.version import __version__
        from ..model.units import STRESS_UNIT_NOTE

        data_vars = {
            "R": (("time",), self.R, {"long_name": "tumour radius", "units": "um"}),
        }
        for name, arr in self.fields.items():
            data_vars[name] = (("time", "xi"), arr, variable_attrs(name))
        for name, arr in self.diagnostics.items():
            data_vars[name] = (("time",), np.asarray(arr), variable_attrs(name))
        data_vars["switch_side"] = (("time",), self.switch_side, {
            "long_name": "-1: just before a load switch's elastic jump (T-), "
                         "+1: just after it (T+), 0: elsewhere", "units": "1"})
        data_vars["trace_R"] = (("step",), self.trace_R,
                                {"long_name": "radius after every time step", "units": "um"})
        coords = {
            "time": ("time", self.t, {"long_name": "time", "units": "day"}),
            "xi": ("xi", self.xi, {"long_name": "rescaled radius xi = r/R", "units": "1"}),
            "r": (("time", "xi"), self.r, {"long_name": "radius r = xi R", "units": "um"}),
            "trace_t": ("step", self.trace_t, {"long_name": "time of every step",
                                               "units": "day"}),
        }
        attrs = {
            "title": "spheroid simulation",
            "spheroid_version": __version__,
            "model": self.model,
            "status": self.status,
            "message": self.message,
            "R0_um": float(self.R0),
            "parameters": json.dumps(_jsonable(self.parameters)),
            "load": json.dumps(_jsonable(self.load)),
            "options": json.dumps(_jsonable(self.options)),
            "stats": json.dumps(_jsonable(self.stats)),
            "growth_law": self.growth,
            "growth_parameters": json.dumps(_jsonable(self.growth_parameters)),
            "units": "length um, time day, stress in units of the tumour shear modulus mu",
            "stress_units": STRESS_UNIT_NOTE,
            "Conventions": "CF-1.10",
            "sign_convention": "F_ext is compressive: sigma_rr(R) = -F_ext",
        }
        return xr.Dataset(data_vars, coords=coords, attrs=attrs)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the Dataset of :meth:`to_xarray` to a netCDF file; returns the path."""
        path = Path(path)
        self.to_xarray().to_netcdf(path)
        return path

    def to_csv(self, path: str | Path) -> Path:
        """Write R(t) at the saved times as CSV with header ``t,R`` (day, µm); a load
        switch of the compressible model gives two rows with the same t, R(T⁻) first."""
        path = Path(path)
        with path.open("w") as fh:
            fh.write("t,R\n")
            for ti, Ri in zip(self.t, self.R, strict=True):
                fh.write(f"{ti:.10g},{Ri:.10g}\n")
        return path


def _jsonable(obj: Any) -> Any:
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if hasattr(obj, "to_dict"):
        return _jsonable(obj.to_dict())
    if hasattr(obj, "__dataclass_fields__"):
        return _jsonable(asdict(obj))
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    return repr(obj)
