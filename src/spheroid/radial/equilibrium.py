r"""Equilibrium radius of a spheroid with β = 0 (paper Sec. 5.2.3, Supplement E).

:func:`equilibrium_radius` covers both models: parameters with a bulk modulus K go to the
compressible shooting of :mod:`spheroid.radial.equilibrium_compressible` (threshold
:math:`P^* = K(1 - \sqrt{1 - k/K})`); the rest of this docstring is the incompressible
method.

For the incompressible model without rearrangement the growth rate vanishes everywhere at
equilibrium (γ ≡ 0). With :math:`x = f_{e\theta}^2` (so :math:`f_{er}^2 = x^{-2}`) and the
compressive traction :math:`F_{ext}` (:math:`\sigma_{rr}(R) = -F_{ext}`), the force balance
and γ = 0 give (Supplement Eqs. E.1, E.2)

.. math::

   p - \frac{1}{x^2} &= J(r) + F_{ext}, \qquad
       J(r) := \int_R^r \frac{2}{s}\Bigl(\frac{1}{x^2} - x\Bigr)\,ds \;(\le 0), \\
   W + p - \frac{I_1}{3} &= \frac{k}{2} c(R, r)^2,

with the quasi-steady nutrient :math:`c(R,r) = R\sinh(\sqrt{\gamma_c} r/L) /
(r\sinh(\sqrt{\gamma_c}R/L))` (:func:`spheroid.model.constitutive.steady_nutrient`). Eliminating p
gives the cubic of Supplement Eq. E.4,

.. math::

   H(x, r; R) = -\frac{1}{3}x^3 + A(r)\,x^2 - \frac{7}{6} = 0, \qquad
   A(r) = \frac{k}{2}c(R,r)^2 + \frac{3}{2} - F_{ext} - J(r).

We re-derived E.1–E.4 from :func:`~spheroid.model.constitutive.growth_rate_incompressible` and the
force balance and they agree with the Supplement. (Two printed slips, neither used here: the
Supplement's boundary condition "P − σ_rr = F_ext at r = R" should read
:math:`p - f_{er}^2 = F_{ext}`, i.e. σ_rr(R) = −F_ext; and in the main text's Eq. (EReq1_main)
and the boundary identity :math:`k/2 - (W + \sigma_{rr} - I_1/d) = F_{ext}` the symbol
:math:`\sigma_{rr}` stands for :math:`f_{er}^2`.)

The cubic has a positive root iff :math:`A^3 \ge 7/8`; it then has two, one on each side of
the fold :math:`x_* = 2A`. ``x = 1`` (stress free) is a root iff :math:`A = 3/2`.

Shooting (Supplement E): for a trial R, march :math:`r_j = j R/N` from :math:`r_N = R`
(:math:`J = 0`, c = 1) inwards, solving the cubic for :math:`x_j` at each node with
:math:`J(r_j)` from the nodes already computed (``quadrature="right"``: the paper's
right-endpoint rule, first order; ``"trapezoid"``: a predictor–corrector trapezoid rule,
second order, the default). On the last interval :math:`[0, r_1]`, where the factor
:math:`2/s` is singular, the integrand uses the paper's Taylor form
:math:`x \approx 1 + \tfrac12 x_{rr}s^2` with :math:`x_{rr} = 2(x_1 - 1)/r_1^2`, integrated
in closed form. The residual is the centre condition
:math:`\mathcal H(R) = H(1, 0; R) = \tfrac{k}{2}c(R,0)^2 - F_{ext}(R) - J(0)`: positive when
the trial R is below the equilibrium (the tissue would still grow), negative above. The
equilibrium radius is the root of :math:`\mathcal H`, bracketed on a logarithmic scan of R
and refined by bisection.

Root choice at a node (exposed as ``root=``): ``"smallest"`` (the paper) takes the
smallest positive root; ``"continuous"`` takes the positive root nearest the value at the
previous node (follows the branch). When no positive root exists the value of the
previous node is kept (the paper's rule); the number of such nodes is reported.

Analytic results (Sec. 5.2.3): at r = R, :math:`A = k/2 + 3/2 - F_{ext}` and
:math:`x(R) \le 1` needs :math:`F_{ext} \le k/2`; a constant pressure
:math:`P_{ext} > k/2` admits no equilibrium and the tumour shrinks to zero
(:func:`pressure_threshold`, :func:`admits_equilibrium`). Without a load
(:math:`F_{ext} = 0`) the centre condition cannot hold: free growth has no finite
equilibrium. A gel always admits one, with :math:`R_{eq} > R_0` (F_ext must be > 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit as _njit  # one shot ~100x faster; the Python kernel is the reference

from ..core.errors import ParameterError
from ..model import constitutive as cm
from ..model.loads import Free, Gel, Pressure
from ..model.parameters import Parameters

__all__ = [
    "ROOT_CHOICES",
    "QUADRATURES",
    "STATUSES",
    "EquilibriumResult",
    "pressure_threshold",
    "admits_equilibrium",
    "cubic_H",
    "cubic_roots",
    "shoot",
    "check_equilibrium_case",
    "equilibrium_radius",
]

ROOT_CHOICES = ("smallest", "continuous")
QUADRATURES = ("right", "trapezoid")
#: ``equilibrium``: R_eq found. ``free-growth``: no load, no finite equilibrium.
#: ``shrinks``: F_ext > k/2 at every R, the tumour shrinks to zero. ``not-found``: no sign
#: change of the residual in the scanned range. ``failed``: the shooting broke down.
STATUSES = ("equilibrium", "free-growth", "shrinks", "not-found", "failed")

_ROOT_CODE = {"smallest": 0, "continuous": 1}
_QUAD_CODE = {"right": 0, "trapezoid": 1}


# ----------------------------------------------------------------------------- analytic
def pressure_threshold(k: float, K: float | None = None) -> float:
    r"""Largest constant pressure that admits an equilibrium (β = 0) [μ].

    Incompressible (K None): :math:`P^* = k/2`, from the cubic at r = R (Supplement Eq.
    EqR:Pext_and_k): :math:`-[\tfrac12(2x + x^{-2} - 3) + \tfrac23(x^{-2} - x)] =
    F_{ext} - k/2` with a non-positive left side for :math:`x \in (0, 1]`.

    Compressible (bulk modulus K): :math:`P^* = K(1 - \sqrt{1 - k/K}) = k/2 + k^2/(8K) +
    O(K^{-2})` for k < K and :math:`P^* = K` for k ≥ K
    (:func:`spheroid.radial.equilibrium_compressible.threshold_closed_form`); → k/2 as K → ∞.
    """
    if isinstance(k, bool) or not isinstance(k, (int, float)) or not k > 0:
        raise ParameterError(f"'k' must be a number > 0, got {k!r}")
    if K is None:
        return 0.5 * float(k)
    if isinstance(K, bool) or not isinstance(K, (int, float)) or not K > 0:
        raise ParameterError(f"'K' (bulk modulus) must be a number > 0 or None, got {K!r}")
    from .equilibrium_compressible import threshold_closed_form

    return threshold_closed_form(float(k), float(K))


def admits_equilibrium(parameters: Parameters, load) -> tuple[bool, str]:
    """Whether a finite equilibrium radius exists for a constant load (β = 0).

    Incompressible parameters: the rule of Sec. 5.2.3 (P_ext < k/2). Compressible
    parameters (K set): P_ext < :func:`pressure_threshold` (k, K), which exceeds k/2.

    Returns
    -------
    (bool, str)
        The verdict and its reason (the status it implies when False:
        ``"free-growth"`` or ``"shrinks"``).
    """
    k = parameters.k
    if isinstance(load, Free) or (isinstance(load, Gel) and load.c_H == 0.0) \
            or (isinstance(load, Pressure) and load.P_ext == 0.0):
        return False, ("free-growth: without a load (F_ext = 0) the tissue at zero growth "
                       "always pushes outwards (the centre condition cannot hold); the "
                       "tumour grows without bound")
    if isinstance(load, Pressure):
        if parameters.K is None:
            Pc = pressure_threshold(k)
            rule = f"k/2 = {Pc:g}"
        else:
            Pc = pressure_threshold(k, parameters.K)
            rule = (f"the compressible threshold P* = {Pc:.6g} (k = {k:g}, K = "
                    f"{parameters.K:g}; k/2 = {k / 2:g} only as K -> infinity)")
        if not math.isfinite(Pc) or load.P_ext >= Pc:
            return False, (f"shrinks: constant pressure P_ext = {load.P_ext:g} >= {rule}; "
                           "no state with zero growth balances it, so the tumour shrinks "
                           "to zero (R_eq -> 0 as P_ext -> the threshold from below)")
        return True, f"pressure P_ext = {load.P_ext:g} < {rule}"
    if isinstance(load, Gel):
        return True, (f"gel c_H = {load.c_H:g} > 0: F_ext grows with R, an equilibrium "
                      "with R_eq > R_ref exists")
    raise ParameterError(f"load must be Free, Pressure or Gel, got {load!r}")


def cubic_H(x, A):
    r"""Supplement Eq. E.4, :math:`H = -x^3/3 + A x^2 - 7/6`."""
    return -x**3 / 3.0 + A * x * x - 7.0 / 6.0


@_njit(cache=True)
def _roots(A):
    """Positive roots (n, small, large) of -x^3/3 + A x^2 - 7/6 = 0, Newton-polished."""
    if A <= 0.0 or A * A * A < 0.875:
        return 0, math.nan, math.nan
    # x^3 - 3A x^2 + 7/2 = 0; x = A(1 + 2 cos((theta - 2 pi m)/3)),
    # cos(theta) = 1 - 7/(4 A^3); m = 1: smallest positive, m = 0: largest.
    cth = 1.0 - 7.0 / (4.0 * A * A * A)
    if cth < -1.0:
        cth = -1.0
    th = math.acos(cth)
    xs = A * (1.0 + 2.0 * math.cos((th - 2.0 * math.pi) / 3.0))
    xl = A * (1.0 + 2.0 * math.cos(th / 3.0))
    # the small root ~ sqrt(7/(6A)) loses digits to cancellation when A is large
    if xs <= 0.0 or xs < 1e-3 * A:
        xs = math.sqrt(7.0 / (6.0 * A))
    for _ in range(3):
        for_small = 3.0 * xs * xs - 6.0 * A * xs
        if for_small != 0.0:
            xs -= (xs * xs * xs - 3.0 * A * xs * xs + 3.5) / for_small
        for_large = 3.0 * xl * xl - 6.0 * A * xl
        if for_large != 0.0:
            xl -= (xl * xl * xl - 3.0 * A * xl * xl + 3.5) / for_large
    n = 1 if xs == xl else 2
    return n, xs, xl


def cubic_roots(A: float) -> tuple[float, ...]:
    """Positive real roots of H(x) = 0 (Supplement Eq. E.4) for coefficient A, ascending."""
    n, xs, xl = _roots(float(A))
    return () if n == 0 else ((xs,) if n == 1 else (xs, xl))


@_njit(cache=True)
def _choose(A, x_prev, mode):
    """Root at a node: returns (x, held, two_roots)."""
    n, xs, xl = _roots(A)
    if n == 0:
        return x_prev, True, False
    if mode == 0 or n == 1:
        return xs, False, n == 2
    if abs(xl - x_prev) < abs(xs - x_prev):
        return xl, False, True
    return xs, False, True


@_njit(cache=True)
def _integrand(x, r):
    return 2.0 / r * (1.0 / (x * x) - x)


@_njit(cache=True)
def _march(r, half_kc2, F_ext, mode, quad, x, J):
    """Inward shooting on nodes r[0..N]; fills x, J; returns residual and counters."""
    N = r.size - 1
    n_held = 0
    n_two = 0
    n_above = 0
    J[N] = 0.0
    xN, held, two = _choose(half_kc2[N] + 1.5 - F_ext, 1.0, mode)
    x[N] = xN
    if held:  # A(R) < (7/8)^(1/3): F_ext > k/2 + 0.54, the tissue cannot balance the load
        return -math.inf, N, 1, 0, 0
    n_two += 1 if two else 0
    for j in range(N - 1, 0, -1):
        dr = r[j + 1] - r[j]
        g1 = _integrand(x[j + 1], r[j + 1])
        Jj = J[j + 1] - dr * g1
        base = half_kc2[j] + 1.5 - F_ext
        xj, held, two = _choose(base - Jj, x[j + 1], mode)
        if quad == 1 and not held:
            for _ in range(2):  # trapezoid corrector
                Jj = J[j + 1] - 0.5 * dr * (g1 + _integrand(xj, r[j]))
                xj, held, two = _choose(base - Jj, x[j + 1], mode)
                if held:
                    break
        J[j] = Jj
        x[j] = xj
        if held:
            n_held += 1
        if two:
            n_two += 1
        if xj > 1.0:
            n_above += 1
    # last interval [0, r_1]: x = 1 + eps (s/r_1)^2, eps = x_1 - 1 (paper's Taylor form);
    # int_0^{r1} (2/s)(1/x^2 - x) ds = -log(1+eps) + 1/(1+eps) - 1 - eps (closed form)
    eps = x[1] - 1.0
    if 1.0 + eps <= 0.0:
        return math.nan, 1, n_held, n_two, n_above
    if abs(eps) < 1e-6:
        I0 = -3.0 * eps + 1.5 * eps * eps
    else:
        I0 = -math.log1p(eps) + 1.0 / (1.0 + eps) - 1.0 - eps
    J[0] = J[1] - I0
    x[0] = 1.0
    residual = half_kc2[0] - F_ext - J[0]
    return residual, -1, n_held, n_two, n_above


@dataclass(frozen=True)
class Shot:
    """One inward shot at a trial radius R (see :func:`shoot`)."""

    R: float
    residual: float
    r: np.ndarray
    x: np.ndarray
    J: np.ndarray
    c: np.ndarray
    F_ext: float
    n_held: int
    n_two_roots: int
    n_above_one: int
    broke_at: int


def shoot(parameters: Parameters, F_ext: float, R: float, N: int = 2000, *,
          root: str = "smallest", quadrature: str = "trapezoid") -> Shot:
    r"""March the cubic H(x, r; R) = 0 from r = R to r = 0 for a trial radius R [µm].

    Parameters
    ----------
    parameters : Parameters
        Uses k, γ_c and D = L².
    F_ext : float
        Compressive traction at R [μ] (for a gel, :math:`F_{ext}(R)`).
    R : float
        Trial radius [µm].
    N : int
        Shooting intervals, :math:`r_j = jR/N`.

    Returns
    -------
    Shot
        ``residual`` = :math:`\mathcal H(R) = H(1, 0; R)` (> 0: R below equilibrium);
        −inf when the cubic has no positive root at r = R (the load exceeds what the
        tissue can balance, the tumour shrinks), NaN if the march broke down at the
        centre (x_1 ≤ 0); ``broke_at`` is then the node index, else −1.
    """
    r = np.linspace(0.0, R, N + 1)
    c = cm.steady_nutrient(r, R, parameters.gamma_c, parameters.D)
    half_kc2 = np.ascontiguousarray(0.5 * parameters.k * c * c)
    x = np.full(N + 1, np.nan)
    J = np.full(N + 1, np.nan)
    res, broke, n_held, n_two, n_above = _march(r, half_kc2, float(F_ext), _ROOT_CODE[root],
                                                _QUAD_CODE[quadrature], x, J)
    return Shot(R=R, residual=float(res), r=r, x=x, J=J, c=c, F_ext=float(F_ext),
                n_held=int(n_held), n_two_roots=int(n_two), n_above_one=int(n_above),
                broke_at=int(broke))


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class EquilibriumResult:
    r"""Equilibrium of the β = 0 spheroid (incompressible or compressible model).

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    message : str
        What was found and, when none, why.
    R_eq : float or None
        Equilibrium radius [µm]; None when none exists.
    r : ndarray
        Shooting nodes :math:`r_j = jR_{eq}/N` [µm] (empty when none).
    fe_theta, fe_r, c, p, sigma_rr, sigma_tt : ndarray
        Profiles at the nodes: stretches, nutrient, pressure and Cauchy stresses [μ].
    F_ext : float or None
        Traction at R_eq [μ].
    residual : float or None
        Centre residual :math:`\mathcal H` of the shot at R_eq. The inward march amplifies
        a mismatch in R by ~N³ at the centre, so this is not small in absolute terms;
        ``bracket`` (the final bisection interval, µm) is the accuracy of R_eq.
    root, quadrature : str
        The root choice and quadrature used.
    root_choices : dict
        At the final shot: ``held`` (nodes with no admissible root, previous value kept),
        ``two_roots`` (nodes with two positive roots, the choice made by ``root``),
        ``above_one`` (nodes with :math:`f_{e\theta}^2 > 1 + 10^{-6}`), ``equilibria_found`` (sign
        changes of the residual in the scan; the smallest stable one is returned).
    N : int
        Shooting intervals.
    """

    status: str
    message: str
    R_eq: float | None
    r: np.ndarray
    fe_theta: np.ndarray
    fe_r: np.ndarray
    c: np.ndarray
    p: np.ndarray
    sigma_rr: np.ndarray
    sigma_tt: np.ndarray
    F_ext: float | None = None
    residual: float | None = None
    root: str = "smallest"
    quadrature: str = "trapezoid"
    root_choices: dict[str, int] = field(default_factory=dict)
    N: int = 0
    R_ref: float | None = None
    bracket: tuple[float, float] | None = None

    @property
    def ok(self) -> bool:
        return self.status == "equilibrium"

    @property
    def gamma(self) -> np.ndarray:
        """Growth rate at the nodes divided by η (should vanish) [1/day per η]."""
        if self.model == "compressible":
            return cm.growth_rate_compressible(self.c, self.fe_r, self.fe_theta, 1.0, self.k,
                                               self.K)
        return cm.growth_rate_incompressible(self.c, self.p, self.fe_r, self.fe_theta, 1.0,
                                             self.k)

    k: float = 0.0  #: chemical energy coefficient used [μ]
    #: ``"incompressible"`` or ``"compressible"``
    model: str = "incompressible"
    #: bulk modulus [μ] (compressible only)
    K: float | None = None
    #: elastic volume ratio J_e at the nodes (compressible; 1 for incompressible)
    J_e: np.ndarray = field(default_factory=lambda: np.empty(0))
    #: for a constant pressure: the largest P_ext with an equilibrium [μ]
    threshold_P_ext: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no profiles)."""
        d = {"R_eq": self.R_eq, "status": self.status, "message": self.message,
             "model": self.model, "F_ext": self.F_ext, "residual": self.residual,
             "N": self.N, "R_ref": self.R_ref,
             "bracket": None if self.bracket is None else list(self.bracket),
             "units": {"R_eq": "um", "F_ext": "mu"}}
        if self.model == "incompressible":
            d.update(root=self.root, quadrature=self.quadrature,
                     root_choices=dict(self.root_choices))
        if self.threshold_P_ext is not None:
            d["threshold_P_ext"] = self.threshold_P_ext
            d["units"]["threshold_P_ext"] = "mu"
        return d

    def profile_table(self) -> dict[str, np.ndarray]:
        """The profile as columns (r [µm], f_eθ, f_er, c, p, σ_rr, σ_θθ [μ]; compressible:
        also J_e; there p = −(σ_rr + 2σ_θθ)/3)."""
        cols = {"r": self.r, "fe_theta": self.fe_theta, "fe_r": self.fe_r, "c": self.c,
                "p": self.p, "sigma_rr": self.sigma_rr, "sigma_tt": self.sigma_tt}
        if self.model == "compressible":
            cols["J_e"] = self.J_e
        return cols


def _empty(status, message, **kw) -> EquilibriumResult:
    e = np.empty(0)
    return EquilibriumResult(status=status, message=message, R_eq=None, r=e, fe_theta=e,
                             fe_r=e, c=e, p=e, sigma_rr=e, sigma_tt=e, **kw)


def _check_inputs(parameters, load, N, root, quadrature):
    if not isinstance(parameters, Parameters):
        raise ParameterError(f"'parameters' must be a spheroid.Parameters, got {parameters!r}")
    if parameters.beta != 0.0:
        raise ParameterError(
            f"the equilibrium solver assumes beta = 0 (no rearrangement), where gamma = 0 "
            f"everywhere at equilibrium; got beta = {parameters.beta}. Set beta = 0, or use "
            "the time-dependent solver (`spheroid run` to a long time) for beta > 0")
    if not isinstance(load, (Free, Gel, Pressure)):
        raise ParameterError(f"'load' must be Free, Gel or Pressure (a constant load), got "
                             f"{load!r}")
    if isinstance(N, bool) or not isinstance(N, int) or N < 8:
        raise ParameterError(f"'N' (shooting intervals) must be an integer >= 8, got {N!r}")
    if root not in ROOT_CHOICES:
        raise ParameterError(f"'root' = {root!r}; allowed: {', '.join(ROOT_CHOICES)}")
    if quadrature not in QUADRATURES:
        raise ParameterError(f"'quadrature' = {quadrature!r}; allowed: "
                             f"{', '.join(QUADRATURES)}")


def check_equilibrium_case(model: str, parameters: Parameters, load, R0: float | None,
                           growth: str = "paper") -> None:
    """Refuse a case the equilibrium method does not cover, saying what it assumes.

    The method (either model) assumes β = 0 (then γ = 0 everywhere at equilibrium) and
    one constant gel or pressure load; free growth has no finite equilibrium; a gel
    needs its stress-free radius; the growth law is the paper's. ``load=None`` checks
    the model and parameters only.
    Raises :class:`~spheroid.core.errors.ParameterError`.
    """
    from ..model.loads import Protocol

    if growth != "paper":
        raise ParameterError(
            f"growth law {growth!r}: the equilibrium method is derived for the paper's "
            "growth law (gamma = 0 gives its cubic / zero-growth manifold); use [growth] "
            "law = 'paper', or `spheroid run` to a long time for another law")
    if model not in ("incompressible", "compressible"):
        raise ParameterError(f"model = {model!r}; allowed: 'incompressible', 'compressible'")
    if (model == "compressible") != (parameters.K is not None):
        raise ParameterError(
            f"model = {model!r} with K = {parameters.K}: the compressible model needs the "
            "bulk modulus K, the incompressible model (J_e = 1) takes none")
    if parameters.beta != 0.0:
        raise ParameterError(
            f"beta = {parameters.beta}: the equilibrium method assumes beta = 0 (no "
            "rearrangement; then gamma = 0 everywhere at equilibrium). Set beta = 0, or "
            "run the time-dependent solver to a long time for beta > 0")
    if isinstance(load, Protocol):
        raise ParameterError("the load is a protocol that changes in time; the equilibrium "
                             "method needs one constant gel or pressure load")
    if isinstance(load, Free):
        thr = "k/2" if parameters.K is None else "K(1 - sqrt(1 - k/K))"
        raise ParameterError(
            "load 'free': free growth has no finite equilibrium (F_ext = 0 cannot balance "
            "the tissue at zero growth, the tumour grows without bound). The method "
            f"assumes a gel (c_H > 0) or a constant pressure (0 < P_ext < {thr})")
    if isinstance(load, Gel) and load.R_ref is None and R0 is None:
        raise ParameterError("a gel needs R0 (its stress-free radius, µm)")


def equilibrium_radius(parameters: Parameters, load, R0: float | None = None, *,
                       N: int = 2000, root: str = "smallest", quadrature: str = "trapezoid",
                       R_min: float | None = None, R_max: float = 2.0e4, n_scan: int = 80,
                       rtol: float = 1e-12, check_threshold: bool = True
                       ) -> EquilibriumResult:
    r"""Equilibrium radius and profiles by shooting and bisection (Supplement E).

    Parameters
    ----------
    parameters : Parameters
        β = 0; uses k, γ_c, D and, for the compressible model, K. K = None: the
        incompressible shooting of Supplement E (below); K set: the outward shooting of
        :mod:`spheroid.radial.equilibrium_compressible` (force balance, zero growth and the
        density-weighted quasi-steady nutrient; ``root`` and ``quadrature`` do not apply,
        the march is Heun's second-order rule).
    load : Gel or Pressure
        Constant load. A :class:`~spheroid.Gel` without ``R_ref`` is stress free at R0.
        :class:`~spheroid.Free` returns status ``free-growth``.
    R0 : float, optional
        Initial radius [µm]: the gel's stress-free radius when ``load.R_ref`` is unset.
    N : int
        Shooting intervals on [0, R] (independent of any time-solver grid).
    root : {"smallest", "continuous"}
        Root of the cubic at each node: the paper's smallest positive root, or the one
        nearest the previous node's value.
    quadrature : {"trapezoid", "right"}
        Rule for :math:`J(r) = \int_R^r (2/s)(x^{-2} - x)ds`: second-order trapezoid
        predictor–corrector, or the paper's first-order right-endpoint rule.
    R_min, R_max : float
        Scan range for R [µm]; default R_min is R_ref(1 + 1e-9) for a gel, 1e-3 µm for a
        pressure.
    n_scan : int
        Log-spaced scan points used to bracket sign changes of the residual.
    rtol : float
        Relative tolerance of the bisection on R.
    check_threshold : bool
        Return ``shrinks`` at once when :func:`admits_equilibrium` says P_ext is at or
        above the threshold (k/2, or :func:`pressure_threshold` (k, K)); set False to let
        the shooting find that out numerically.

    Returns
    -------
    EquilibriumResult
    """
    _check_inputs(parameters, load, N, root, quadrature)
    common = dict(root=root, quadrature=quadrature, N=N, k=parameters.k)
    if isinstance(load, Gel):
        if load.R_ref is None:
            if R0 is None:
                raise ParameterError("a Gel without R_ref needs 'R0' (the gel's stress-free "
                                     "radius, µm)")
            load = load.resolve(float(R0))
        common["R_ref"] = load.R_ref
    if parameters.K is not None:
        return _equilibrium_compressible(parameters, load, common, R_min, R_max, rtol,
                                         check_threshold)
    admits, why = admits_equilibrium(parameters, load)
    if not admits and (why.startswith("free-growth") or check_threshold):
        return _empty(why.split(":")[0], why, **common)
    if R_min is None:
        R_min = load.R_ref * (1.0 + 1e-9) if isinstance(load, Gel) else 1e-3
    if isinstance(load, Gel) and 2.5 * load.c_H > 0.5 * parameters.k:
        # x(R) <= 1 needs F_ext(R) <= k/2; F_ext increases with R: R_eq < R_F
        R_F = _gel_radius_at_traction(load, 0.5 * parameters.k)
        R_max = min(R_max, R_F)
    if not (0 < R_min < R_max):
        raise ParameterError(f"need 0 < R_min < R_max, got R_min = {R_min}, R_max = {R_max}")

    def residual(R):
        return shoot(parameters, load.traction(R), R, N, root=root,
                     quadrature=quadrature).residual

    Rs = np.geomspace(R_min, R_max, n_scan)
    res = np.array([residual(R) for R in Rs])
    finite = np.isfinite(res)
    if not finite.any():
        return _empty("failed", f"the shooting broke down at every trial R in "
                      f"[{R_min:g}, {R_max:g}] µm; try a larger N", **common)
    # stable equilibria: residual goes from + (grows) to - (shrinks) as R increases
    idx = [i for i in range(n_scan - 1) if finite[i] and finite[i + 1]
           and res[i] > 0 and res[i + 1] <= 0]
    if not idx:
        if (res[finite] < 0).all():
            return _empty("shrinks", f"the residual is negative for all R in "
                          f"[{R_min:g}, {R_max:g}] µm: the load exceeds what the tissue "
                          "can balance and the tumour shrinks", **common)
        if (res[finite] > 0).all():
            return _empty("not-found", f"no equilibrium with R <= R_max = {R_max:g} µm "
                          "(the residual stays positive: the tumour is still growing); "
                          "raise R_max", **common)
        return _empty("not-found", "the residual changes sign only from - to + (unstable) "
                      "or through a breakdown; no stable equilibrium bracketed", **common)
    i = idx[0]
    a, b = Rs[i], Rs[i + 1]
    ra = res[i]
    for _ in range(200):
        m = 0.5 * (a + b)
        rm = residual(m)
        if not np.isfinite(rm):
            return _empty("failed", f"the shooting broke down at R = {m:g} µm during "
                          "bisection; try a larger N", **common)
        if (rm > 0) == (ra > 0):
            a, ra = m, rm
        else:
            b = m
        if b - a <= rtol * b:
            break
    return _result(parameters, load, a, b, N, root, quadrature, len(idx), common)


def _gel_radius_at_traction(load: Gel, F: float) -> float:
    """Radius [µm] where the gel traction equals F (0 <= F < 5 c_H/2), by bisection."""
    a, b = load.R_ref, 2.0 * load.R_ref
    while load.traction(b) < F:
        b *= 2.0
    for _ in range(200):
        m = 0.5 * (a + b)
        if load.traction(m) < F:
            a = m
        else:
            b = m
        if b - a <= 1e-15 * b:
            break
    return b


def _result(parameters, load, a, b, N, root, quadrature, n_eq, common):
    R_eq = 0.5 * (a + b)
    F = load.traction(R_eq)
    s = shoot(parameters, F, R_eq, N, root=root, quadrature=quadrature)
    # The inward march amplifies a mismatch in R like (R/r)^3 near the centre (the
    # singular mode G ~ r^-3 of dG/dr = -3G/r); remove it to first order by blending the
    # profiles of the two bracketing shots with weights that cancel their residuals.
    sa = shoot(parameters, load.traction(a), a, N, root=root, quadrature=quadrature)
    sb = shoot(parameters, load.traction(b), b, N, root=root, quadrature=quadrature)
    if np.isfinite(sa.residual) and np.isfinite(sb.residual) \
            and sa.residual != sb.residual:
        w = sa.residual / (sa.residual - sb.residual)
        x = (1.0 - w) * sa.x + w * sb.x
        J = (1.0 - w) * sa.J + w * sb.J
        # put x back on the cubic (gamma = 0 exactly) for the blended J
        A = 0.5 * parameters.k * s.c**2 + 1.5 - F - J
        for j in range(1, N + 1):
            n, xs, xl = _roots(float(A[j]))
            if n:
                x[j] = xl if (n == 2 and abs(xl - x[j]) < abs(xs - x[j])) else xs
    else:
        x, J = s.x, s.J
    s = Shot(R=R_eq, residual=s.residual, r=s.r, x=x, J=J, c=s.c, F_ext=F, n_held=s.n_held,
             n_two_roots=s.n_two_roots, n_above_one=int((x > 1.0 + 1e-6).sum()),
             broke_at=s.broke_at)
    bracket = (a, b)
    fe_theta = np.sqrt(x)
    fe_r = cm.fe_r_incompressible(fe_theta)
    # sigma_rr(r) = -F_ext + int_r^R (2/s)(fe_r^2 - fe_theta^2) ds = -F_ext - J(r)
    sigma_rr = -F - s.J
    p = fe_r * fe_r - sigma_rr
    sigma_tt = cm.sigma_tt_incompressible(fe_theta, p)
    choices = {"held": s.n_held, "two_roots": s.n_two_roots, "above_one": s.n_above_one,
               "equilibria_found": n_eq}
    msg = (f"equilibrium R_eq = {R_eq:.6g} µm (F_ext = {F:.4g}); root choice "
           f"{root!r}: {s.n_two_roots} of {N + 1} nodes had two positive roots, "
           f"{s.n_held} had none (previous value kept)")
    if n_eq > 1:
        msg += f"; {n_eq} stable equilibria bracketed, the smallest returned"
    return EquilibriumResult(status="equilibrium", message=msg, R_eq=float(R_eq), r=s.r,
                             fe_theta=fe_theta, fe_r=fe_r, c=s.c, p=p, sigma_rr=sigma_rr,
                             sigma_tt=sigma_tt, F_ext=float(F), residual=s.residual,
                             root_choices=choices, bracket=(float(bracket[0]),
                                                            float(bracket[1])), **common)


def _equilibrium_compressible(parameters, load, common, R_min, R_max, rtol, check_threshold):
    """Compressible branch of :func:`equilibrium_radius`."""
    from .equilibrium_compressible import _profiles, solve_compressible

    if common["quadrature"] != "trapezoid" or common["root"] != "smallest":
        raise ParameterError("'root' and 'quadrature' choose the incompressible cubic's root "
                             "and quadrature; the compressible shooting has neither (leave "
                             "them at their defaults)")
    common = dict(common, model="compressible", K=float(parameters.K))
    threshold = None
    if isinstance(load, Pressure):
        threshold = pressure_threshold(parameters.k, parameters.K)
        common["threshold_P_ext"] = float(threshold)
    admits, why = admits_equilibrium(parameters, load)
    if not admits and (why.startswith("free-growth") or check_threshold):
        return _empty(why.split(":")[0], why, **common)
    if R_min is None:
        R_min = load.R_ref * (1.0 + 1e-9) if isinstance(load, Gel) else 1e-2
    if not (0 < R_min < R_max):
        raise ParameterError(f"need 0 < R_min < R_max, got R_min = {R_min}, R_max = {R_max}")
    status, msg, R_eq, shot, _ = solve_compressible(
        parameters, load, N=common["N"], R_min=R_min, R_max=R_max, rtol=rtol,
        threshold=threshold)
    if status != "equilibrium":
        return _empty(status, msg, **common)
    pr = _profiles(parameters, shot)
    F = load.traction(R_eq)
    msg = (f"equilibrium R_eq = {R_eq:.6g} µm (F_ext = {F:.4g}; compressible, K = "
           f"{parameters.K:g}; J_e from {pr['J_e'].min():.4g} to {pr['J_e'].max():.4g})")
    return EquilibriumResult(status="equilibrium", message=msg, R_eq=R_eq, r=shot.r,
                             fe_theta=pr["fe_theta"], fe_r=pr["fe_r"], c=shot.c, p=pr["p"],
                             sigma_rr=pr["sigma_rr"], sigma_tt=pr["sigma_tt"], F_ext=float(F),
                             residual=float(-pr["sigma_rr"][-1] - F), J_e=pr["J_e"],
                             bracket=(R_eq * (1 - rtol), R_eq * (1 + rtol)), **common)
