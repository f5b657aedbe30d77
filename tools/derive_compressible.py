r"""Derive the velocity equations of the compressible model symbolically and write
``src/spheroid/radial/solvers/_compressible_coefficients.py``.

Run from the repository root::

    PYTHONPATH=src python tools/derive_compressible.py

The stresses come from :mod:`spheroid.model.constitutive` (called on SymPy symbols, so no
formula is re-typed here). On the rescaled grid ξ = r/R the force-balance residual is

.. math:: f = \frac{1}{R}\partial_\xi\sigma_{rr}
          + \frac{2}{\xi R}(\sigma_{rr}-\sigma_{\theta\theta}).

Its material derivative :math:`\frac{d}{dt} = \partial_t|_\xi + \tilde v\,\partial_\xi`
is taken with the evolution laws (paper Eqs. ``eq:fer_rescale``, ``eq:fet_rescale``)

.. math:: \frac{df_{er}}{dt} = \Bigl(\frac{v'}{R} - \frac{\gamma}{3} - \Gamma_{D,rr}\Bigr)f_{er},
   \quad \frac{df_{e\theta}}{dt} = \Bigl(\frac{v}{\xi R} - \frac{\gamma}{3}
   - \Gamma_{D,\theta\theta}\Bigr)f_{e\theta},

the commutation rule :math:`\frac{d}{dt}\partial_\xi u = \partial_\xi\frac{du}{dt}
- \tilde v'\,\partial_\xi u`, :math:`d\xi/dt = \tilde v = (v - \xi\dot R)/R` and
:math:`dR/dt = \dot R`. The result of ``d f/dt + β̃ f = 0`` is linear in
:math:`v, v', v''` (paper Eq. ``eq:solve_v_bulk``),

.. math:: a_1 v + a_2 v' + a_3 v'' + a_4 = 0,

and is independent of :math:`\dot R` (checked below). The traction condition
``d/dt(σ_rr + F_ext) + β̃ (σ_rr + F_ext) = 0`` at ξ = 1 with
:math:`dF_{ext}/dt = F_{ext}'(R)\,v(1)` gives (paper Eq. ``eq:solve_v_boundary``)

.. math:: a_5 v' + a_6 v / \xi = a_7 .

Derivatives are with respect to ξ throughout (so the a's differ from the paper's by
powers of R).
"""

from __future__ import annotations

import pathlib
import random

import sympy as sp

from spheroid.model import constitutive as cm

xi, R = sp.symbols("xi R", positive=True)
Rdot, K, beta, bt, Fext, dFext = sp.symbols(
    "R_dot K beta beta_tilde F_ext dF_ext", real=True)
fr = sp.Symbol("fe_r", positive=True)
dfr, d2fr = sp.symbols("dfe_r d2fe_r", real=True)
ft = sp.Symbol("fe_theta", positive=True)
dft, d2ft = sp.symbols("dfe_theta d2fe_theta", real=True)
g, dg, d2g = sp.symbols("gamma dgamma d2gamma", real=True)
v, dv, d2v, d3v = sp.symbols("v dv d2v d3v", real=True)

# jets: u -> (u, u', u'')
JETS = [(fr, dfr, d2fr), (ft, dft, d2ft), (g, dg, d2g), (v, dv, d2v)]


def Dxi(e):
    """Total ξ-derivative of a jet expression."""
    out = sp.diff(e, xi)
    for jet in JETS:
        for k in range(len(jet) - 1):
            out += sp.diff(e, jet[k]) * jet[k + 1]
    if e.has(d2v):
        out += sp.diff(e, d2v) * d3v
    return out


G_rr, G_tt = (sp.nsimplify(e, tolerance=1e-12) for e in cm.rearrangement_rates(fr, ft, beta))
P_r = (dv / R - g / 3 - G_rr) * fr  # d fe_r / dt
P_t = (v / (xi * R) - g / 3 - G_tt) * ft  # d fe_theta / dt
vt = (v - xi * Rdot) / R
dvt = (dv - Rdot) / R


def Dt(e):
    """Material derivative of an expression in (xi, R, fe_r, fe_theta and their
    first ξ-derivatives)."""
    rates = {fr: P_r, ft: P_t,
             dfr: Dxi(P_r) - dvt * dfr,
             dft: Dxi(P_t) - dvt * dft}
    out = sp.diff(e, xi) * vt + sp.diff(e, R) * Rdot
    for u, rate in rates.items():
        out += sp.diff(e, u) * rate
    return out


def exact(e):
    """Turn the float constants of the NumPy formulas (2.0/3.0, -5.0/3.0) into rationals."""
    return sp.nsimplify(e, tolerance=1e-12)


s_rr = exact(cm.sigma_rr_compressible(fr, ft, K))
s_tt = exact(cm.sigma_tt_compressible(fr, ft, K))
f_res = Dxi(s_rr) / R + 2 * (s_rr - s_tt) / (xi * R)
E = sp.expand(Dt(f_res) + bt * f_res)

a3 = sp.diff(E, d2v)
a2 = sp.diff(E, dv)
a1 = sp.diff(E, v)
a4 = E.subs({v: 0, dv: 0, d2v: 0})

# independence of R_dot and linearity in v (numerical spot checks)
rng = random.Random(1)
for _ in range(5):
    pt = {s: rng.uniform(0.8, 1.2) for s in (xi, R, fr, ft, dfr, dft, g, dg, K, beta, bt,
                                            v, dv, d2v, Rdot)}
    assert abs(sp.diff(E, Rdot).subs(pt).evalf()) < 1e-10, "R_dot does not cancel"
    lin = (a1 * v + a2 * dv + a3 * d2v + a4 - E).subs(pt).evalf()
    assert abs(lin) < 1e-10, "not linear in v"

# boundary: d/dt(sigma_rr + F_ext) + bt (sigma_rr + F_ext) = 0 at xi = 1, R_dot = v
Eb = Dt(s_rr) + dFext * v + bt * (s_rr + Fext)
Eb = sp.expand(Eb.subs(Rdot, v).subs(xi, 1))
a5 = sp.diff(Eb, dv)
a6 = sp.diff(Eb, v)  # coefficient of v / xi at xi = 1
a7 = -Eb.subs({v: 0, dv: 0})

# partial derivatives of the stresses, for the discrete (method-of-lines) velocity solve
grads = [sp.diff(s_rr, fr), sp.diff(s_rr, ft), sp.diff(s_tt, fr), sp.diff(s_tt, ft)]

bulk_args = (xi, R, fr, ft, dfr, dft, g, dg, beta, K, bt)
bnd_args = (R, fr, ft, g, beta, K, bt, Fext, dFext)


def emit(name, args, exprs, outs, doc):
    reps, red = sp.cse(list(exprs), optimizations="basic")
    lines = [f"def {name}({', '.join(str(a) for a in args)}):", f'    """{doc}"""']
    for sym, e in reps:
        lines.append(f"    {sym} = {sp.pycode(e, fully_qualified_modules=False)}")
    for o, e in zip(outs, red, strict=True):
        lines.append(f"    {o} = {sp.pycode(e, fully_qualified_modules=False)}")
    lines.append(f"    return {', '.join(outs)}")
    return "\n".join(lines).replace("math.", "np.")


HEADER = '''# ruff: noqa: E501
"""GENERATED FILE - do not edit by hand.

Generated by ``tools/derive_compressible.py`` (run
``PYTHONPATH=src python tools/derive_compressible.py`` from the repository root) from the
stresses in :mod:`spheroid.model.constitutive` with SymPy {version}.

Coefficients of the velocity boundary-value problem of the compressible model on
ξ = r/R (derivatives with respect to ξ):

* bulk (paper Eq. ``eq:solve_v_bulk``): ``a1 v + a2 v' + a3 v'' + a4 = 0``;
* boundary ξ = 1 (paper Eq. ``eq:solve_v_boundary``): ``a5 v' + a6 v = a7``;
* ``stress_gradients``: ∂(σ_rr, σ_θθ)/∂(f_er, f_eθ) for the discrete velocity solve.
"""

import numpy as np  # noqa: F401

__all__ = ["bulk_coefficients", "boundary_coefficients", "stress_gradients"]

'''

src = HEADER.format(version=sp.__version__)
src += emit("bulk_coefficients", bulk_args, [a1, a2, a3, a4], ["a1", "a2", "a3", "a4"],
            "a1..a4 of d/dt(div sigma) + beta_tilde div sigma = 0 (times 1/R units).")
src += "\n\n\n"
src += emit("boundary_coefficients", bnd_args, [a5, a6, a7], ["a5", "a6", "a7"],
            "a5..a7 of d/dt(sigma_rr + F_ext) + beta_tilde (sigma_rr + F_ext) = 0 at xi = 1.")
src += "\n\n\n"
src += emit("stress_gradients", (fr, ft, K), grads,
            ["dsrr_dfr", "dsrr_dft", "dstt_dfr", "dstt_dft"],
            "Partial derivatives of (sigma_rr, sigma_tt) with respect to (fe_r, fe_theta).")
src += "\n"

OUT = (pathlib.Path(__file__).resolve().parents[1]
       / "src/spheroid/radial/solvers/_compressible_coefficients.py")

if __name__ == "__main__":
    OUT.write_text(src)
    print(f"wrote {OUT} ({len(src.splitlines())} lines)")
