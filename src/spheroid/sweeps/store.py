"""The on-disk results store of a sweep (Zarr), opened by xarray as one Dataset.

Layout (``xarray.open_zarr(store)``)::

    Dimensions:  point, time (and any other output dimension of the task)
    Coordinates: point (index), one coordinate per swept name (point,), time (time,)
    Data:        status (point) str     "pending" until the point is finished
                 message (point) str    what happened (failures: when, where, what to do)
                 attempts (point) int   how many times the point was started
                 wall_s (point) float   wall time of the finished attempt [s]
                 R (point, time) ...    the task's outputs, NaN where not (yet) computed
    Attributes:  design, config (JSON), task, spheroid_version, fingerprint, created

Why Zarr, written by the parent process only
--------------------------------------------
Zarr stores each chunk as its own object, so writing one finished point touches only the
chunks that hold it, and the store is readable (by xarray, by ``spheroid sweep --status``)
while the sweep runs. Every point owns one fixed slot (its index along ``point``), so a
point can never be stored twice: a recomputed point overwrites its own slot. Workers only
*return* results; the parent is the single writer, so no two processes ever
read-modify-write the same chunk (which Zarr does not make safe) and no locking or
distributed file system is needed when the workers run on a cluster.

Commit order: a point's outputs are written first and its ``status`` last. ``status`` is
the "done" marker read on resume, so a crash between the two leaves the point ``pending``
and it is recomputed, never half-recorded as finished.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import shutil
import time
import uuid
import warnings
from collections import Counter
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from ..core.status import OK_STATUSES as _OK
from ..core.status import RunStatus
from .design import Design

__all__ = ["ResultsStore", "PENDING", "OK_STATUSES", "open_results", "STORE_FORMAT"]

PENDING = RunStatus.PENDING.value
#: statuses that are legitimate outcomes (not failures)
OK_STATUSES = _OK
STORE_FORMAT = "spheroid-sweep/1"
_RESERVED = ("status", "message", "attempts", "wall_s")


def _require_zarr():
    try:
        import zarr
    except ImportError as exc:
        raise ConfigError("the sweep results store needs zarr; install it with "
                          "pip install 'spheroid[zarr]' (or pip install zarr)") from exc
    return zarr


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj
    if hasattr(obj, "to_dict"):
        return _jsonable(obj.to_dict())
    return repr(obj)


def fingerprint(design: Design, config: Any, task_name: str) -> dict[str, str]:
    """Hashes that identify a sweep: its design, its configuration and its task."""
    def h(x):
        return hashlib.sha256(json.dumps(_jsonable(x), sort_keys=True).encode()).hexdigest()
    if design.values.size > 10_000:  # large: hash the values' bytes, not a JSON copy
        values = np.ascontiguousarray(design.values, dtype="<f8")
        d = hashlib.sha256(json.dumps(list(design.names)).encode() + values.tobytes())
        return {"design": "bytes:" + d.hexdigest(), "config": h(config),
                "task": h(task_name)}
    return {"design": h({"names": design.names, "values": design.values.tolist()}),
            "config": h(config), "task": h(task_name)}


def _point_chunk(n_points: int, row_size: int) -> int:
    # ~1 MiB chunks of float64, at most 4096 points (a 10⁶-point sweep: ~250 chunks per
    # variable, not 4,000 files); the single writer can afford read-modify-write of a chunk
    return max(1, min(n_points, 4096, (1 << 17) // max(1, row_size)))


class ResultsStore:
    """A sweep's Zarr store: create, resume, record finished points, report status.

    Use :meth:`create_or_resume`; then :meth:`pending` gives the indices still to run and
    :meth:`write` records one finished point.
    """

    #: least seconds between two writes of the buffer to disk, and the most (see write)
    flush_seconds = 1.0
    max_flush_seconds = 5.0

    def __init__(self, path: str | Path):
        zarr = _require_zarr()
        self.path = Path(path)
        if not (self.path / "zarr.json").exists() and not (self.path / ".zgroup").exists():
            raise ConfigError(f"{self.path} is not a sweep results store (no Zarr group "
                              "there); give the --out directory of a sweep")
        self.group = zarr.open_group(str(self.path), mode="r+")
        if self.group.attrs.get("format") != STORE_FORMAT:
            raise ConfigError(f"{self.path} is a Zarr store but not a spheroid sweep store "
                              f"(attribute format = {self.group.attrs.get('format')!r})")
        self.n_points = int(self.group["point"].shape[0])
        self._arrays: dict[str, Any] = {}
        self._buffer: list[tuple[int, dict[str, Any], int]] = []
        self._interval = self.flush_seconds
        self._last_flush = time.monotonic()

    # ------------------------------------------------------------------ creation
    @classmethod
    def create_or_resume(cls, path: str | Path, design: Design, *, config: Any = None,
                         task_name: str = "", coords: Mapping[str, np.ndarray] | None = None,
                         outputs: Mapping[str, tuple[tuple[str, ...], Any]] | None = None,
                         version: str = "",
                         attrs: Mapping[str, str] | None = None,
                         variable_attrs: Mapping[str, Mapping[str, str]] | None = None
                         ) -> ResultsStore:
        """Open the store at ``path`` for ``design``, creating it if absent.

        An existing store must have been made by the same design, configuration and
        task; otherwise :class:`~spheroid.ConfigError` says which differs.

        Parameters
        ----------
        coords : mapping dim -> 1-D array, optional
            Coordinates of the task's output dimensions (e.g. the common ``time`` grid).
        outputs : mapping name -> (dims, dtype), optional
            Output variables known in advance (without the leading ``point`` dim);
            others are created when a result first contains them.
        variable_attrs : mapping name -> attrs, optional
            CF-style ``long_name``/``units`` of outputs, coordinates and swept names.
        """
        path = Path(path)
        fp = fingerprint(design, config, task_name)
        if path.exists() and not path.is_dir():
            raise ConfigError(f"results store {path} is a file; give a directory path "
                              "(e.g. sweep.zarr)")
        if path.exists() and any(path.iterdir()):
            store = cls(path)
            old = json.loads(store.group.attrs.get("fingerprint", "{}"))
            differ = [k for k in ("design", "task", "config") if old.get(k) != fp[k]]
            if differ:
                raise ConfigError(
                    f"{path} holds a different sweep (its {' and '.join(differ)} differ from "
                    "this one), so it cannot be resumed; give a new --out store, or delete "
                    f"{path} to start over")
            old_version = store.group.attrs.get("spheroid_version")
            if version and old_version != version:
                raise ConfigError(
                    f"{path} was made by spheroid {old_version}, this is {version}; a store "
                    "holds results of one version only: give a new --out store")
            return store
        cls._create(path, design, config, task_name, dict(coords or {}), dict(outputs or {}),
                    version, fp, dict(attrs or {}), dict(variable_attrs or {}))
        return cls(path)

    @staticmethod
    def _create(path, design, config, task_name, coords, outputs, version, fp, attrs,
                variable_attrs=None):
        _require_zarr()
        import xarray as xr

        n = len(design)
        if n == 0:
            raise ConfigError("the sweep design has no points")
        clash = sorted(set(design.names) & (set(outputs) | set(coords) | set(_RESERVED)))
        if clash:
            raise ConfigError(f"swept name(s) {clash} clash with outputs of the task; "
                              "rename the swept parameter")
        data_vars: dict[str, Any] = {
            "status": ("point", np.full(n, PENDING, dtype=object)),
            "message": ("point", np.full(n, "", dtype=object)),
            "attempts": ("point", np.zeros(n, dtype=np.int32)),
            "wall_s": ("point", np.full(n, np.nan)),
        }
        enc: dict[str, Any] = {}
        # the outputs (R on (point, time), profiles, ...) are created after the dataset
        # as empty Zarr arrays: no NaN-filled copy of the whole sweep is ever in memory
        big = {name: (("point",) + tuple(dims),
                      (n,) + tuple(len(coords[d]) for d in dims))
               for name, (dims, _dtype) in outputs.items()}
        c: dict[str, Any] = {"point": np.arange(n)}
        for j, name in enumerate(design.names):
            c[name] = ("point", design.values[:, j].copy())
        for dim, values in coords.items():
            c[dim] = np.asarray(values)
        ds = xr.Dataset(data_vars, coords=c)
        for name, var in ds.data_vars.items():
            row = int(np.prod(var.shape[1:])) if var.ndim > 1 else 1
            enc[name] = {"chunks": (_point_chunk(n, row),) + tuple(var.shape[1:])}
        ds["status"].attrs["description"] = (
            "pending (not finished yet), success and vanished (legitimate outcomes), "
            "solver failure statuses (breakdown, solve_failed, cfl_violated, ...; see "
            "spheroid.RunStatus), error "
            "(the task raised), crashed (the worker process died repeatedly)")
        ds.attrs.update({
            "format": STORE_FORMAT,
            "title": "spheroid sweep results",
            "design": _design_json(design),
            "design_kind": design.kind,
            "swept": json.dumps(list(design.names)),
            "config": json.dumps(_jsonable(config), sort_keys=True),
            "task": task_name,
            "spheroid_version": version,
            "fingerprint": json.dumps(fp, sort_keys=True),
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        })
        ds.attrs.update({str(k): str(v) for k, v in attrs.items()})
        for name, va in (variable_attrs or {}).items():
            if name in ds.variables:
                ds[name].attrs.update({str(k): str(v) for k, v in va.items()})
        ds["point"].attrs.setdefault("long_name", "index of the design point")
        for name in ("attempts", "wall_s"):
            ds[name].attrs.update({"attempts": {"long_name": "runs of the point", "units": "1"},
                                   "wall_s": {"long_name": "wall time of the point",
                                              "units": "s"}}[name])
        path.parent.mkdir(parents=True, exist_ok=True)
        # build the store beside its final place and rename it: a crash while creating
        # never leaves a half-made store that a rerun would take for a sweep to resume
        tmp = path.with_name(f".{path.name}.creating-{uuid.uuid4().hex[:8]}")
        try:
            _to_zarr(ds, tmp, mode="w", encoding=enc)
            coord_names = " ".join(design.names)
            for name, (dims, shape) in big.items():
                va = {str(k): str(v) for k, v in (variable_attrs or {}).get(name, {}).items()}
                _create_empty(tmp, name, dims, shape, coord_names, va)
            _consolidate(tmp)
            if path.exists():
                path.rmdir()  # an empty directory (checked by the caller)
            os.rename(tmp, path)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    # ------------------------------------------------------------------ reading
    def _array(self, name: str):
        arr = self._arrays.get(name)
        if arr is None:
            arr = self._arrays[name] = self.group[name]
        return arr

    def statuses(self) -> np.ndarray:
        """Status of every point (``"pending"`` if not finished)."""
        return np.asarray(self._array("status")[:], dtype=object)

    def pending(self, *, retry_failed: bool = False) -> np.ndarray:
        """Indices of the points still to run (and of the failed ones if asked)."""
        st = self.statuses()
        todo = st == PENDING
        if retry_failed:
            todo |= ~np.isin(st, list(OK_STATUSES))
        return np.flatnonzero(todo)

    def counts(self) -> dict[str, int]:
        """Number of points per status."""
        return dict(Counter(str(s) for s in self.statuses()))

    def failures(self) -> list[tuple[int, str, str]]:
        """``(index, status, message)`` of every finished point that failed."""
        st = self.statuses()
        bad = np.flatnonzero(~np.isin(st, list(OK_STATUSES) + [PENDING]))
        msg = self._array("message")
        return [(int(i), str(st[i]), str(msg[int(i)])) for i in bad]

    @property
    def attrs(self) -> dict[str, Any]:
        return dict(self.group.attrs)

    def design(self) -> Design:
        """The design, with its point values read from the coordinates."""
        d = json.loads(self.group.attrs["design"])
        names = tuple(d["names"])
        values = np.column_stack([np.asarray(self.group[n][:], dtype=float) for n in names])
        return Design(d["kind"], names, values.reshape(self.n_points, len(names)), d["spec"])

    # ------------------------------------------------------------------ writing
    def write(self, index: int, outcome: Mapping[str, Any], attempts: int) -> None:
        """Record the finished point ``index`` (buffered; see :meth:`flush`).

        Results are written to disk ``flush_seconds`` (1 s) after the last write, or
        later when writing is costly: not before 50 times the CPU time the last write
        took (at most ``max_flush_seconds``, 5 s), so that writing takes at most about
        2 % of the single parent's CPU (and always by :meth:`flush`, which
        the engine calls when a sweep ends or is interrupted). A Zarr write costs
        milliseconds per call whatever its size, so batching the points that finish
        within a second keeps the single writer far below the cost of a simulation. A
        hard kill of the parent loses at most the buffered points: they are still
        ``pending`` on disk and are recomputed on resume.
        """
        self._buffer.append((int(index), dict(outcome), int(attempts)))
        if time.monotonic() - self._last_flush >= self._interval:
            c0 = time.process_time()  # all threads: Zarr writes in its own
            self.flush()
            self._interval = min(self.max_flush_seconds, max(
                self.flush_seconds, 50.0 * (time.process_time() - c0)))

    def flush(self) -> None:
        """Write the buffered points: all outputs first, ``status`` last."""
        if not self._buffer:
            self._last_flush = time.monotonic()
            return
        buf, self._buffer = self._buffer, []
        columns: dict[str, tuple[list[int], list[Any]]] = {}
        for index, outcome, attempts in buf:
            for name, value in outcome.items():
                if name in _RESERVED or name.startswith("_"):
                    continue
                if self._output_array(name, value) is None:
                    continue
                col = columns.setdefault(name, ([], []))
                col[0].append(index)
                col[1].append(value)
            wall = outcome.get("wall_s")
            for name, value in (("message", str(outcome.get("message", ""))),
                                ("attempts", attempts),
                                ("wall_s", float(wall) if wall is not None else np.nan)):
                col = columns.setdefault(name, ([], []))
                col[0].append(index)
                col[1].append(value)
        for name, (idx, values) in columns.items():
            self._write_rows(name, idx, values)
        self._write_rows("status", [i for i, _, _ in buf],
                         [str(o.get("status", "success")) for _, o, _ in buf])
        self._last_flush = time.monotonic()

    def _write_rows(self, name: str, idx: list[int], values: list[Any]) -> None:
        arr = self._array(name)
        order = np.argsort(idx, kind="stable")
        rows = np.asarray(idx)[order]
        # a point finished twice in one batch (cannot happen via the engine) keeps its last
        keep = np.append(rows[1:] != rows[:-1], True)
        rows = rows[keep]
        vals = [values[i] for i in order[keep]]
        if name in ("status", "message"):
            data = np.array(vals, dtype=arr.dtype)
        elif arr.ndim == 1:
            data = np.array([_fit(v, ()) for v in vals], dtype=arr.dtype)
        else:
            data = np.stack([_fit(v, arr.shape[1:]) for v in vals]).astype(arr.dtype)
        arr.oindex[(rows,) + (slice(None),) * (arr.ndim - 1)] = data

    def _output_array(self, name: str, value: Any):
        if name in self._arrays:
            return self._arrays[name]
        if name in self.group:
            return self._array(name)
        if name in _RESERVED or name == "point" or name in json.loads(
                self.group.attrs.get("swept", "[]")):
            return None
        v = np.asarray(value)
        if v.dtype.kind not in "biuf" or v.ndim > 1:
            return None  # only numbers (scalars, 1-D arrays) are stored
        self._add_variable(name, v)
        return self._array(name)

    def _add_variable(self, name: str, v: np.ndarray) -> None:
        dims: tuple[str, ...] = ("point",)
        shape: tuple[int, ...] = (self.n_points,)
        if v.ndim == 1:
            dim = f"{name}_index"
            dims += (dim,)
            shape += (v.size,)
        swept = " ".join(json.loads(self.group.attrs.get("swept", "[]")))
        _create_empty(self.path, name, dims, shape, swept, {})
        _consolidate(self.path)
        zarr = _require_zarr()
        self.group = zarr.open_group(str(self.path), mode="r+")
        self._arrays.clear()


def _design_json(design: Design) -> str:
    """The design as JSON; the point values only for small designs (they are also the
    coordinates of the store, so a large design is not written twice)."""
    d = design.to_dict()
    if design.values.size > 10_000:
        d.pop("values")
    return json.dumps(d, sort_keys=True)


def _to_zarr(ds, path, **kw) -> None:
    # Consolidated metadata lets xarray open the store without its fallback warning;
    # zarr 3 warns that it is not (yet) in the v3 spec, which is no news to our users.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata")
        ds.to_zarr(str(path), consolidated=True, **kw)


def _create_empty(path, name: str, dims: tuple[str, ...], shape: tuple[int, ...],
                  coordinates: str, attrs: Mapping[str, str]) -> None:
    """An all-NaN float64 output array of the store, as xarray would write it, without
    data: Zarr leaves chunks that were never written out and reads them as the fill
    value, so creating R for 10⁶ points costs metadata only."""
    zarr = _require_zarr()
    group = zarr.open_group(str(path), mode="r+")
    row = int(np.prod(shape[1:])) if len(shape) > 1 else 1
    chunks = (_point_chunk(shape[0], row),) + tuple(shape[1:])
    attributes = {**attrs, **({"coordinates": coordinates} if coordinates else {})}
    if getattr(getattr(group, "metadata", None), "zarr_format", 2) >= 3:
        group.create_array(name, shape=shape, chunks=chunks, dtype="float64",
                           fill_value=np.nan, dimension_names=list(dims),
                           attributes=attributes)
    else:  # zarr-python 2 / format 2: xarray reads the dimensions from an attribute
        arr = group.create_dataset(name, shape=shape, chunks=chunks, dtype="float64",
                                   fill_value=np.nan)
        arr.attrs.update({**attributes, "_ARRAY_DIMENSIONS": list(dims)})


def _consolidate(path) -> None:
    zarr = _require_zarr()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata")
        zarr.consolidate_metadata(str(path))


def _fit(value: Any, shape: tuple[int, ...]) -> np.ndarray | float:
    """``value`` as an array of ``shape``: pad with NaN (a run that ended early) or cut."""
    v = np.asarray(value, dtype=float)
    if not shape:
        return float(v) if v.ndim == 0 else np.nan
    out = np.full(shape, np.nan)
    flat = v.reshape(-1)
    n = min(flat.size, out.size)
    out.reshape(-1)[:n] = flat[:n]
    return out


def open_results(store: str | Path):
    """The sweep store as an :class:`xarray.Dataset` (dims ``point``, ``time``, ...)."""
    _require_zarr()
    import xarray as xr

    return xr.open_zarr(str(store))
