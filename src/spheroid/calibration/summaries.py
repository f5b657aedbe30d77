"""The JSON form of the summaries that the calibration commands write (summary.json,
profile.json, design.json, sensitivity.json): NumPy values as plain numbers and
non-finite floats as ``null`` (JSON has no inf or NaN)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["json_default", "finite"]


def json_default(o):
    """``json.dumps`` default for NumPy scalars and arrays (and anything else as text)."""
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def finite(o):
    """The same structure with non-finite floats as None."""
    if isinstance(o, dict):
        return {k: finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o
