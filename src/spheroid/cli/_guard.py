"""What a command promises about the folder it writes: the same configuration on resume,
and one line when it is interrupted.

* :func:`fit_fingerprint` / :func:`infer_fingerprint` describe everything of a fit
  configuration that decides its results (model, data, bounds, search, solver, growth
  law, for ``infer`` the sampler settings; not the budget, the workers or the figures).
  :func:`~spheroid.cli._output.prepare_output` stores the description in the folder's
  marker and refuses to resume a folder made by another configuration, naming what
  differs (:func:`differences`).
* :func:`interrupted` is the one message of Ctrl-C: the command's name and, when a
  folder was being written, what is kept there (:func:`note_interrupt`).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

__all__ = ["fit_fingerprint", "infer_fingerprint", "differences", "note_interrupt",
           "interrupted"]

#: [inference] settings that do not change the chain (a resume may raise the budget)
_NOT_FINGERPRINTED = ("budget", "max_draws", "tau_factor", "tau_rtol")


def _digest(values) -> str:
    import numpy as np

    blob = json.dumps([None if v is None else np.asarray(v, dtype=float).tolist()
                       for v in values]).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def fit_fingerprint(config) -> dict[str, Any]:
    """A JSON-able description of a :class:`~spheroid.calibration.config.FitConfig`'s
    results-deciding content (see the module docstring)."""
    stages = []
    for st in config.stages:
        curves = []
        for t in st.targets:
            c = t.curve
            curves.append({"name": c.name, "condition": c.condition, "n": c.n,
                           "data": _digest([c.t, c.R, c.R_lower, c.R_upper]),
                           "load": {"kind": t.load.kind, **dict(t.load.values)},
                           "R0": t.R0, "release_origin": t.release_origin})
        stages.append({"name": st.name,
                       "free": {p.name: {"low": p.low, "high": p.high, "scale": p.scale,
                                         "grid": None if p.grid is None else list(p.grid)}
                                for p in st.free},
                       "fixed": dict(st.fixed), "search": dict(st.search), "curves": curves})
    record = {"model": config.model, "objective": config.objective,
              "growth": config.growth, "near_optimal": config.near_optimal,
              "solver": config.options.to_dict(), "fixed": dict(config.fixed),
              "stages": stages}
    return json.loads(json.dumps(record, default=str))


def infer_fingerprint(config, settings: dict[str, Any]) -> dict[str, Any]:
    """:func:`fit_fingerprint` plus the sampler settings (``InferenceSettings.to_dict()``)
    that decide the chain."""
    record = fit_fingerprint(config)
    record["inference"] = json.loads(json.dumps(
        {k: v for k, v in settings.items() if k not in _NOT_FINGERPRINTED}, default=str))
    return record


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(d, list) and d and all(isinstance(v, dict) and "name" in v for v in d):
        for v in d:
            out.update(_flatten({k: x for k, x in v.items() if k != "name"},
                                f"{prefix}[{v['name']}]"))
    else:
        out[prefix] = d
    return out


def _short(v: Any) -> str:
    text = json.dumps(v) if not isinstance(v, str) else repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def differences(old: dict[str, Any], new: dict[str, Any], limit: int = 4) -> str:
    """The keys in which two fingerprints differ, as ``key: old -> new`` (at most
    ``limit``, then how many more)."""
    a, b = _flatten(old), _flatten(new)
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k, "<absent>") != b.get(k, "<absent>")]
    parts = [f"{k}: {_short(a.get(k, '<absent>'))} -> {_short(b.get(k, '<absent>'))}"
             for k in keys[:limit]]
    if len(keys) > limit:
        parts.append(f"and {len(keys) - limit} more")
    return "; ".join(parts)


_NOTE: dict[str, str] = {}


def note_interrupt(text: str) -> None:
    """What the interrupt message adds (e.g. where the finished work was kept); the
    first note (the innermost handler's) is kept."""
    if not text:
        _NOTE.clear()
        return
    _NOTE.setdefault("text", text)


def interrupted(command: str) -> str:
    """The one line printed when a command is interrupted."""
    note = _NOTE.pop("text", "")
    return f"spheroid {command}: interrupted" + (f"; {note}" if note else "")
