"""Solver options: an immutable, validated record shared by both models."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from ...core.errors import ParameterError

__all__ = ["SolverOptions", "SCHEMES", "SCHEME_DEFAULTS", "resolve_options", "scheme_of"]

#: time-stepping schemes
SCHEMES = {
    "imex2": "second-order IMEX Runge-Kutta ARS(2,2,2): explicit for the elastic stretches, "
    "R and nutrient advection/dilution, L-stable implicit for nutrient diffusion and uptake",
    "euler": "the paper's first-order scheme: forward Euler for the stretches and R, backward "
    "Euler for nutrient diffusion and uptake",
    "ros2": "compressible model only: the second-order Rosenbrock W-method ROS2, linearly "
    "implicit in the whole system (finite-difference Jacobian every step), so that the step "
    "is set by accuracy, not by the stiffness eta*K; compiled and reference paths",
}


@dataclass(frozen=True, kw_only=True)
class SolverOptions:
    """Discretisation and time-stepping options.

    ``N``, ``dt_max`` and ``rtol`` default to ``None``: the settings of the scheme that
    runs (:data:`SCHEME_DEFAULTS`, set by :func:`resolve_options` when the run starts; the
    Solution's ``options`` carry the values used). A value given is used as given. The
    incompressible model and the damped scheme keep N = 100, dt_max = 0.05 and no error
    control; the quasi-static compressible scheme (the compressible default) runs at
    N = 60, dt_max = 0.5, rtol = 1e-3 (rtol only with the default step: a ``dt_max``
    given keeps its steps without error control), which keeps R(t) within 1e-3 of a converged
    solution on the Table 1 and 2 cases, free, gel and pressure, K = 10 to 10⁴
    (measured: at most 7.7e-4, the Table 2 pressure case; docs/compressible.md).

    Parameters
    ----------
    N : int or None
        Number of grid intervals on ξ ∈ [0, 1] (the grid has N + 1 points); ≥ 8.
        ``None`` (default): 100 for the incompressible model and the damped compressible
        scheme, 60 for the quasi-static compressible scheme (:data:`SCHEME_DEFAULTS`).
    dt : float or None
        Fixed time step [day]. ``None`` (default) chooses the step automatically as
        ``min(dt_max, cfl * Δξ / max|ṽ|)`` at every step. A fixed step that violates the
        CFL bound ``cfl_max`` stops the run with status ``cfl_violated``.
    dt_max : float or None
        Largest automatic time step [day]. ``None`` (default): 0.05 for the incompressible
        model and the damped compressible scheme, 0.5 for the quasi-static scheme (whose
        steps the error control sets; :data:`SCHEME_DEFAULTS`).
    cfl : float
        Target advection Courant number of the automatic step, in (0, 1].
    cfl_max : float
        Courant number above which a fixed step is refused, in (0, 2].
    scheme : str
        Time integrator, one of :data:`SCHEMES`.
    vanish_fraction : float
        The run ends with status ``vanished`` when R < vanish_fraction · R0.
    max_steps : int
        Step budget; the run ends with status ``max_steps`` when it runs out.
    max_step_change : float
        Step control: the largest relative change of R and of the elastic stretches that
        one step may make, in (0, 1]. A larger automatic step is rejected and retried
        with a smaller dt (so a fast but legitimate change, e.g. a tumour vanishing under
        a huge pressure, is followed, and R never jumps through zero); when no step down
        to 1e-12 day passes, the run ends with ``breakdown``. A fixed ``dt`` that exceeds
        it ends the run with ``step_change_violated``. The default 0.1 never binds in ordinary
        runs (their steps change R by well under 1 %).
    rtol : float or None
        Error control of the automatic step (schemes ``"imex2"`` and ``"ros2"``), in
        (0, 0.1]. ``None`` (default): none for the incompressible model and the damped
        scheme; 1e-3 for the quasi-static scheme when ``dt_max`` and ``dt`` are unset too
        (with a ``dt_max`` or ``dt`` given it runs without error control, as before).
        Each step is also computed by a first-order scheme from the same first
        stage (``"imex2"``: IMEX Euler, one more implicit nutrient solve; ``"ros2"``: its
        embedded y_n + Δt·k₁). The largest relative difference of R and of the elastic
        stretches, and the largest absolute difference of c, between the two — an
        estimate of the first-order local error, C·Δt² — must be ≤ rtol, else the step is
        rejected and retried with Δt·max(0.2, 0.9·(rtol/err)^{1/2}); after an accepted
        step the next is at most Δt·min(2, 0.9·(rtol/err)^{1/2}). The second-order
        solution is kept, so the global error of R falls about linearly with rtol
        (Δt ∝ rtol^{1/2}, error ∝ Δt²). The steps are then small where the solution
        changes fast (the nutrient transient after t = 0 or a switch) and large
        elsewhere, within ``dt_max``, the CFL bound and 1.8× the stiffness bound (inside
        the explicit stability interval; the error control watches the rest). Without
        error control the step is the largest the bounds allow.
    beta_tilde : float or None
        Compressible model, damped scheme: damping rate β̃ [1/day] of the force-balance
        residual in the time-differentiated equilibrium (paper Sec. 4.2). ``None`` picks
        ``max(1/dt_ref, eta*K/2)`` with dt_ref = dt or dt_max (β̃·dt_ref ≥ 1;
        :func:`.compressible.default_beta_tilde`).
        With a fixed dt, β̃·dt > 2 is refused.
    centre : str
        Compressible model, damped scheme: ``"symmetry"`` (f_er = f_eθ at ξ = 0 with values from the
        evolution equations, default) or ``"paper"`` (f_er = f_eθ = 1 at ξ = 0).
    velocity : str
        Compressible model, damped scheme, velocity solve: ``"discrete"`` (default; v makes the
        discrete force balance and traction obey d/dt + β̃ = 0 exactly along the
        semi-discrete right-hand side) or ``"paper"`` (the continuum boundary-value
        problem a₁…a₇ of paper Eqs. ``eq:solve_v_bulk``/``eq:solve_v_boundary``,
        discretised by central differences).
    diagnostics : bool
        Compute the scalar diagnostics at the saved times (energy budget of
        :mod:`spheroid.radial.solvers.energy`; force-balance residual and traction error of the
        compressible model) into ``Solution.diagnostics``. Off by default in the API
        because it costs ~0.3 ms per saved time (more than the compiled simulation
        itself); ``spheroid run`` switches it on, so its ``solution.nc`` carries them.
    mechanics : str
        Compressible model, how the force balance is held: ``"quasistatic"`` (default;
        the discrete force balance is solved at every stage by Newton's method on a
        material grid, the growth stretches and the nutrient are the only evolving state,
        there is no β̃, and K adds no stiffness, so stiff tissue costs what soft tissue
        costs: :mod:`.quasistatic`; the response to the load at t = 0 and at every switch
        is the elastic equilibrium, saved twice at a switch; compiled only, whatever
        ``backend`` says) or ``"damped"`` (the paper's method, Sec. 4.2: the elastic
        stretches are evolved on the Eulerian ξ grid and the damped time-differentiated
        force balance d/dt(∇·σ) + β̃∇·σ = 0 gives the velocity, :mod:`.compressible`,
        with a compiled and a readable NumPy path). ``beta_tilde``, ``velocity``,
        ``centre``, ``switch_response`` and ``scheme="ros2"`` belong to the damped
        scheme; set with the quasi-static default they are refused.
    switch_response : str
        Compressible model, damped scheme, response to a load switch at t > 0: ``"elastic"``
        (default; the tissue jumps at once to the elastic equilibrium of the new load
        with the growth tensor frozen, solved by Newton's method on the discrete force
        balance, :mod:`.compressible_elastic`, applied by the one time loop at the
        switch; the switch time is saved twice, R(T⁻) then R(T⁺)) or ``"damped"`` (no
        jump: the damped force balance relaxes the traction over a time ~1/β̃).
    backend : str
        ``"auto"`` (default: the compiled Numba path, as ``"numba"``), ``"numpy"`` (the
        readable reference path) or ``"numba"`` (the whole time loop compiled:
        :mod:`.fast` for the incompressible model, :mod:`.fast_compressible` for the
        damped compressible scheme with ``velocity="discrete"``; its
        ``velocity="paper"`` solve runs the reference loop). Both paths agree to round-off.
        The quasi-static compressible default is compiled only.
    """

    N: int | None = None
    dt: float | None = None
    dt_max: float | None = None
    cfl: float = 0.5
    cfl_max: float = 1.0
    scheme: str = "imex2"
    vanish_fraction: float = 1e-3
    max_steps: int = 10_000_000
    max_step_change: float = 0.1
    rtol: float | None = None
    beta_tilde: float | None = None
    centre: str = "symmetry"
    velocity: str = "discrete"
    diagnostics: bool = False
    switch_response: str = "elastic"
    mechanics: str = "quasistatic"
    backend: str = "auto"

    def __post_init__(self) -> None:
        if self.N is not None and (isinstance(self.N, bool) or not isinstance(self.N, int)
                                   or self.N < 8):
            raise ParameterError(f"option 'N' (grid intervals) must be an integer >= 8 "
                                 f"(or unset: the scheme's default), got {self.N!r}")
        _positive("dt", self.dt, allow_none=True)
        _positive("dt_max", self.dt_max, allow_none=True)
        _positive("cfl", self.cfl, high=1.0)
        _positive("cfl_max", self.cfl_max, high=2.0)
        _positive("vanish_fraction", self.vanish_fraction, high=1.0)
        _positive("max_step_change", self.max_step_change, high=1.0)
        _positive("beta_tilde", self.beta_tilde, allow_none=True)
        _positive("rtol", self.rtol, high=0.1, allow_none=True)
        if self.rtol is not None and self.dt is not None:
            raise ParameterError(f"option 'rtol' = {self.rtol!r} controls the automatic "
                                 f"step; it cannot be combined with a fixed dt = {self.dt!r} "
                                 "(leave one of them unset)")
        if self.rtol is not None and self.scheme == "euler":
            raise ParameterError(f"option 'rtol' = {self.rtol!r} needs a second-order "
                                 "scheme with an embedded first-order one ('imex2' or "
                                 "'ros2'), not 'euler'")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) \
                or self.max_steps < 1:
            raise ParameterError(f"option 'max_steps' must be a positive integer, "
                                 f"got {self.max_steps!r}")
        if self.scheme not in SCHEMES:
            raise ParameterError(f"option 'scheme' = {self.scheme!r} is unknown; allowed: "
                                 f"{', '.join(SCHEMES)}")
        if self.centre not in ("symmetry", "paper"):
            raise ParameterError(f"option 'centre' = {self.centre!r} is unknown; allowed: "
                                 "'symmetry', 'paper'")
        if not isinstance(self.diagnostics, bool):
            raise ParameterError(f"option 'diagnostics' must be true or false, got "
                                 f"{self.diagnostics!r}")
        if self.velocity not in ("discrete", "paper"):
            raise ParameterError(f"option 'velocity' = {self.velocity!r} is unknown; allowed: "
                                 "'discrete', 'paper'")
        if self.switch_response not in ("elastic", "damped"):
            raise ParameterError(f"option 'switch_response' = {self.switch_response!r} is "
                                 "unknown; allowed: 'elastic', 'damped'")
        if self.mechanics not in ("damped", "quasistatic"):
            raise ParameterError(f"option 'mechanics' = {self.mechanics!r} is unknown; "
                                 "allowed: 'damped', 'quasistatic'")
        if self.backend not in ("auto", "numpy", "numba"):
            raise ParameterError(f"option 'backend' = {self.backend!r} is unknown; allowed: "
                                 "'auto', 'numpy', 'numba'")

    def replace(self, **changes: Any) -> SolverOptions:
        """A copy with some options changed (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(f"unknown solver option {sorted(unknown)[0]!r}; allowed: "
                                 f"{', '.join(f.name for f in fields(self))}")
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: what ``N``, ``dt_max`` and ``rtol`` left ``None`` mean, per scheme (:func:`scheme_of`).
#: The incompressible model and the damped compressible scheme: the grid and step of the
#: paper's accuracy (~1e-4), no error control. The quasi-static compressible scheme has
#: no stability bound on the step, and a fixed step would have to be ~0.1 day for 1e-3
#: (the nutrient transient after t = 0): its defaults are the error control and the
#: cheapest grid measured to stay within 1e-3 of a converged solution (the Table 2
#: pressure case, β > 0, needs N = 60; docs/compressible.md).
#: (The axisymmetric solver takes ``dt`` or ``dt_max`` as its step when set, else its own
#: default.)
SCHEME_DEFAULTS = {
    "incompressible": {"N": 100, "dt_max": 0.05, "rtol": None},
    "damped": {"N": 100, "dt_max": 0.05, "rtol": None},
    "quasistatic": {"N": 60, "dt_max": 0.5, "rtol": 1e-3},
}


def scheme_of(model: str, options: SolverOptions) -> str:
    """The key of :data:`SCHEME_DEFAULTS` of a run of ``model`` with ``options``:
    ``"incompressible"``, or the compressible model's ``options.mechanics``
    (``"quasistatic"`` or ``"damped"``)."""
    return options.mechanics if model == "compressible" else "incompressible"


def resolve_options(options: SolverOptions | None, model: str) -> SolverOptions:
    """``options`` (default ``SolverOptions()``) with ``N`` and ``dt_max`` set: the
    values given, else those of the scheme that runs (:data:`SCHEME_DEFAULTS`,
    :func:`scheme_of`). ``rtol`` comes with the default step: unset, it becomes the
    scheme's (error control on the quasi-static scheme) only when ``dt_max`` is unset too
    (a ``dt_max`` given means steps of that size, as before) and neither a fixed ``dt``
    nor the ``"euler"`` scheme excludes it. The one place where these defaults are
    decided; every caller that sizes arrays or steps from them resolves first. Resolving
    resolved options changes nothing."""
    options = SolverOptions() if options is None else options
    d = SCHEME_DEFAULTS[scheme_of(model, options)]
    rtol = options.rtol
    if rtol is None and options.dt_max is None and options.dt is None \
            and options.scheme != "euler":
        rtol = d["rtol"]
    if options.N is not None and options.dt_max is not None and rtol == options.rtol:
        return options
    return replace(options, N=d["N"] if options.N is None else options.N,
                   dt_max=d["dt_max"] if options.dt_max is None else options.dt_max,
                   rtol=rtol)


def _positive(name: str, value: Any, *, high: float = math.inf, allow_none: bool = False):
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not 0 < value <= high:
        raise ParameterError(f"option {name!r} must be a number in (0, {high}], got {value!r}")
