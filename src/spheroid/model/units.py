r"""Units of the package and checks that a load is on the scale the model expects.

The model is non-dimensionalised as in the paper (Supplement A): length in µm, time in
days, nutrient in units of its boundary value :math:`c_0`, and **every stress in units of
the tumour shear modulus** :math:`\mu` (so μ = 1): σ, p, W, the pressure load
:math:`P_{ext}`, the gel stiffness :math:`c_H` and the coefficients k and K.

The paper's pressure experiments (Montel et al. 2011: 500, 2000, 5000 Pa of osmotic
pressure) are **not** converted from pascals: the pressure of each condition is a fitted
value in units of μ (Table 2: 500 Pa → P_ext = 0.35, 2000 Pa → 0.45, 5000 Pa → 0.65), and
the gel stiffness of each agarose concentration is a fitted c_H (Table 1). Use them by
name, e.g. ``parameter_set = "table2-incompressible"`` with ``[load] condition =
"2000Pa"`` (see :func:`spheroid.parameter_set` and ``spheroid info NAME``).

:func:`load_scale_warnings` flags loads far outside the range of those fits — most often
a value typed in Pa.
"""

from __future__ import annotations

import warnings

from ..core.errors import SpheroidWarning

__all__ = ["STRESS_UNIT", "STRESS_UNIT_NOTE", "FAR_FACTOR", "load_scale_warnings",
           "warn_load_scale"]

#: CF-friendly unit string of every stress-like quantity (units of μ, the shear modulus)
STRESS_UNIT = "mu"
#: the explanation written next to :data:`STRESS_UNIT` in outputs
STRESS_UNIT_NOTE = ("stresses, pressures, energy densities and the coefficients k, K, c_H "
                    "are in units of the tumour shear modulus mu (mu = 1; not pascals). "
                    "The paper's pressure levels are fitted values per condition: "
                    "500 Pa -> P_ext = 0.35, 2000 Pa -> 0.45, 5000 Pa -> 0.65 (Table 2).")
#: a load more than this factor above the scale of the paper's fits gets a warning
FAR_FACTOR = 10.0
#: the largest gel stiffness c_H of the paper's figures (Figure 8: 0.02 .. 2) times 2.5
_C_H_SCALE = 5.0


def load_scale_warnings(parameters, load) -> list[str]:
    r"""Messages for loads far outside the range of the paper's fits.

    A pressure is flagged when :math:`P_{ext} > 10\max(1, k/2)` (the paper's fits have
    P_ext ≤ 0.65 μ; above k/2 no equilibrium exists and the tumour shrinks), a gel when
    :math:`c_H > 10 \cdot 5` (the paper's gels have c_H ≤ 0.87, Figure 8 up to 2). Such
    values are legal — the model is solved for them — but are usually a pressure or a
    stiffness typed in Pa.

    Parameters
    ----------
    parameters : Parameters
    load : Free, Pressure, Gel or Protocol

    Returns
    -------
    list of str
        Empty when the load is on the expected scale.
    """
    from .loads import Gel, Pressure, Protocol

    steps = [ld for _, ld in load.steps] if isinstance(load, Protocol) else [load]
    k_half = 0.5 * float(parameters.k)
    scale = max(1.0, k_half)
    out = []
    for ld in steps:
        if isinstance(ld, Pressure) and ld.P_ext > FAR_FACTOR * scale:
            out.append(
                f"P_ext = {ld.P_ext:g} is far above the range of the paper's fits (P_ext <= "
                f"0.65; k/2 = {k_half:g}): P_ext is in units of the tumour shear modulus mu, "
                "not Pa. For the paper's 500/2000/5000 Pa experiments use parameter_set = "
                "\"table2-incompressible\" and [load] condition = \"2000Pa\" (P_ext = 0.45)")
        if isinstance(ld, Gel) and ld.c_H > FAR_FACTOR * _C_H_SCALE:
            out.append(
                f"c_H = {ld.c_H:g} is far above the range of the paper's fits (c_H <= 0.87): "
                "c_H is the gel stiffness in units of the tumour shear modulus mu, not Pa. "
                "For the paper's gels use parameter_set = \"table1-incompressible\" and "
                "[load] condition = \"gel-0.7%\" or \"gel-1%\"")
    return out


def warn_load_scale(parameters, load, *, stacklevel: int = 2) -> list[str]:
    """Issue a :class:`~spheroid.SpheroidWarning` per message of :func:`load_scale_warnings`."""
    msgs = load_scale_warnings(parameters, load)
    for m in msgs:
        warnings.warn(m, SpheroidWarning, stacklevel=stacklevel + 1)
    return msgs
