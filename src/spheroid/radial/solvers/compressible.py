r"""The compressible radially symmetric model (paper Secs. 4.1 and 4.2).

Unknowns on ξ = r/R ∈ [0, 1]: the elastic stretches :math:`f_{er}, f_{e\theta}`
(:math:`J_e = f_{er}f_{e\theta}^2`, density :math:`\rho = 1/J_e`), the nutrient c, the
growth stretches :math:`g_r, g_\theta` and the radius R. With the velocity v(ξ) [µm/day],
:math:`v' = \partial_\xi v` and :math:`\tilde v = (v - \xi\dot R)/R`
(paper Eqs. ``eq:fer_rescale`` – ``eq:nutrient``):

.. math::

   \partial_t f_{er} + \tilde v\,\partial_\xi f_{er}
      &= \Bigl(\frac{v'}{R} - \frac{\gamma}{3} - \Gamma_{D,rr}\Bigr) f_{er}, \qquad
   \partial_t f_{e\theta} + \tilde v\,\partial_\xi f_{e\theta}
      = \Bigl(\frac{v}{\xi R} - \frac{\gamma}{3} - \Gamma_{D,\theta\theta}\Bigr) f_{e\theta}, \\
   \gamma &= \eta c\bigl(\tfrac12 k\rho c^2 + K(J_e - 1) - J_e^{-1}W\bigr),
      \qquad \dot R = v(1), \\
   \rho(\partial_t c + \tilde v\,\partial_\xi c) &= -(\gamma_c + \gamma)\rho c
      + \frac{D}{R^2\xi^2}\partial_\xi(\xi^2\rho\,\partial_\xi c),
      \quad c(1) = 1,\ \partial_\xi c(0) = 0.

**Velocity.** The force balance :math:`\nabla\cdot\sigma = 0` is not imposed directly;
as in the paper its material derivative with damping,
:math:`\frac{d}{dt}(\nabla\cdot\sigma) + \tilde\beta\,\nabla\cdot\sigma = 0`, and the
same for the traction condition :math:`\sigma_{rr}(1) = -F_{ext}(R)` (with
:math:`dF_{ext}/dt = F_{ext}'(R)\dot R`) give a linear problem for v, v(0) = 0. Two
discretisations of it (option ``velocity``):

``"discrete"`` (default)
    Differentiate-after-discretising: v makes the *discrete* residuals
    :math:`f_i = \partial_\xi\sigma_{rr} + 2(\sigma_{rr}-\sigma_{\theta\theta})/\xi`
    (central differences, i = 1..N−1) and :math:`g = \sigma_{rr,N} + F_{ext}` obey
    :math:`\dot f_i = -\tilde\beta f_i`, :math:`\dot g = -\tilde\beta g` exactly along
    the semi-discrete right-hand side (the same upwind and difference operators as
    :meth:`CompressibleModel.rhs`). The chain rule uses the generated stress gradients;
    the matrix is pentadiagonal plus the column of v_N (from ṽ = (v − ξ v_N)/R), solved
    with :func:`scipy.linalg.solve_banded` and Sherman–Morrison. The force residual then
    stays at the time-stepping error level (~1e-7 μ) for any K.
``"paper"``
    Discretise-after-differentiating (paper Sec. 4.2): the continuum boundary-value
    problem :math:`a_1 v + a_2 v' + a_3 v'' + a_4 = 0`, :math:`a_5 v'(1) + a_6 v(1) = a_7`
    (paper Eqs. ``eq:solve_v_bulk``, ``eq:solve_v_boundary``; coefficients generated
    by ``tools/derive_compressible.py`` into :mod:`._compressible_coefficients`), central
    differences, one-sided at ξ = 1, banded solve. Its O(K h²) inconsistency with the
    discrete evolution drives the force residual, which only the damping holds back:
    fine for K ≈ 10, inaccurate at K ≥ 100 on practical grids.

**Stiffness.** The growth law couples γ to the volumetric stress, ∂γ/∂J_e ≈ ηcK, so
volumetric perturbations that the central-difference force balance does not see
(grid-scale, odd–even) relax at the rate :math:`\lambda = \eta K \max c\,\max J_e`.
The explicit part is stable only for λΔt ≲ 2; :meth:`CompressibleModel.max_time_step`
returns 1/max(λ, β̃), the automatic step honours it and a fixed step above twice that
is refused (K = 10 needs Δt ≤ 0.14 day, K = 10⁴ needs Δt ≤ 1.4·10⁻⁴ day). The
linearly implicit ``scheme="ros2"`` (:mod:`.compressible_stiff`, second order) has no
such bound: its step is set by accuracy.

**β̃ default.** ``beta_tilde = max(1/dt_ref, ηK/2)`` with ``dt_ref`` the fixed
step ``dt`` or ``dt_max``: the damping acts on the time scale of one step
(β̃·Δt ≤ 1, inside the stability interval of both explicit integrators) and is
much faster than growth (β̃ = 20 /day for the default dt_max = 0.05 day and K ≤ 57;
β̃ = ηK/2 for stiffer tissue, so that the damping keeps pace with the step).

**Centre.** ``centre="symmetry"`` (default): :math:`f_{er} = f_{e\theta}` at ξ = 0 with
the common value advanced by the evolution law there,
:math:`\dot f = (v'(0)/R - \gamma/3) f` (Γ_D vanishes for an isotropic stretch);
``centre="paper"``: :math:`f_{er} = f_{e\theta} = 1` at ξ = 0 (paper Eq.
``eq:bc_rescale``), which fixes :math:`J_e(0) = 1`.

**Pre-load at t = 0.** R0 is the radius of the unloaded, stress-free spheroid. If the
load at t = 0 presses on it (F_ext(R0) ≠ 0, e.g. a constant pressure), the tissue is
compressed elastically at once: the initial state is the exact uniform equilibrium
:math:`f_{er} = f_{e\theta} = J^{1/3}`, :math:`R(0) = J^{1/3}R_0` with
:math:`K(J - 1) = -F_{ext}(J^{1/3}R_0)` (for a pressure P: J = 1 − P/K), with
:math:`F_g = I`. At a load switch later in a protocol the tissue jumps to the elastic
equilibrium of the new load with the growth tensor frozen (Newton on the discrete force
balance, :func:`.compressible_elastic.elastic_equilibrium`, applied by the one time loop:
it pauses at the switch and :func:`.stepping.integrate` calls
:meth:`CompressibleModel.switch_response`); option
``switch_response="damped"`` relaxes it by the damped traction equation instead (time
scale 1/β̃).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import brentq

from ...core.errors import ParameterError
from ...model import constitutive as cm
from ...model.growth import growth_law, tumour_array
from ._compressible_coefficients import boundary_coefficients, bulk_coefficients, stress_gradients
from .grid import d_xi, make_grid, solve_band_plus_column, upwind2
from .options import SCHEME_DEFAULTS
from .stepping import REFERENCE_KERNELS, LoopKernels, relative_change, step_error

__all__ = ["CompressibleModel", "default_beta_tilde"]

VELOCITY_FAILURE = ("the velocity system (damped force balance) is singular or not "
                    "finite; J_e may be near 0, or reduce beta_tilde / dt")


def default_beta_tilde(options, parameters) -> float:
    """β̃ [1/day] used when ``options.beta_tilde`` is None: max(1/(dt or dt_max), ηK/2)."""
    if options.beta_tilde is not None:
        return float(options.beta_tilde)
    dt_ref = options.dt if options.dt is not None else options.dt_max \
        if options.dt_max is not None else SCHEME_DEFAULTS["damped"]["dt_max"]
    return max(1.0 / dt_ref, 0.5 * parameters.eta * parameters.K)


class CompressibleModel:
    """Semi-discretisation of the compressible model on a flat state vector.

    The state ``y`` is ``[fe_r, fe_theta, c, g_r, g_theta (N+1 each), R]``.

    Parameters
    ----------
    parameters : Parameters
        With the bulk modulus ``K`` set.
    N : int
        Grid intervals on ξ ∈ [0, 1].
    options : SolverOptions
        Uses ``beta_tilde``, ``centre``, ``dt`` and ``dt_max``.
    law : GrowthLaw or str, optional
        The growth law giving γ and Γ_D (default: the paper's), with its parameter array
        ``theta`` (:meth:`spheroid.model.growth.GrowthLaw.theta`).
    """

    name = "compressible"
    #: the response to a load switch is a Python solve the driver applies when the loop
    #: pauses at the switch (:data:`.stepping.JUMPS_DRIVER`; ``switch_response="elastic"``)
    driver_switch = True

    def __init__(self, parameters, N: int, options, law=None, theta=None):
        if parameters.K is None:
            raise ParameterError("the compressible model needs the bulk modulus 'K'")
        self.law = growth_law(law if law is not None else "paper")
        self.law.require_model(self.name)
        self.theta = self.law.theta() if theta is None else np.asarray(theta, dtype=float)
        self.tumour = tumour_array(parameters)
        if options.velocity == "paper" and self.law.name != "paper":
            raise ParameterError(
                f"option velocity='paper' solves the paper's continuum velocity problem, "
                f"whose coefficients hold for the paper's growth law only, not for growth "
                f"law {self.law.name!r}; use velocity='discrete' (the default)")
        self.p = parameters
        self.N = N
        self.xi = make_grid(N)
        self.h = 1.0 / N
        self.centre = options.centre
        self.beta_tilde = default_beta_tilde(options, parameters)
        self.scheme = options.scheme
        if options.dt is not None and self.beta_tilde * options.dt > 2.0 \
                and options.scheme != "ros2":
            raise ParameterError(
                f"option 'beta_tilde' = {self.beta_tilde:g} /day with the fixed step dt = "
                f"{options.dt:g} day gives beta_tilde*dt = {self.beta_tilde * options.dt:.3g} "
                "> 2: the damping of the force residual is unstable; use beta_tilde <= "
                f"{2.0 / options.dt:.3g} (or leave it unset)")
        n = N + 1
        names = ("fe_r", "fe_theta", "c", "g_r", "g_theta")
        self.slices = {nm: slice(i * n, (i + 1) * n) for i, nm in enumerate(names)}
        self.slices["R"] = slice(5 * n, 5 * n + 1)
        self.size = 5 * n + 1
        self.c_slice = self.slices["c"]
        self.inv_xi = np.zeros(n)
        self.inv_xi[1:] = 1.0 / self.xi[1:]
        self._failure: tuple[str, int] | None = None
        self.velocity = options.velocity
        self._vt_positive = np.zeros(n, dtype=bool)
        #: (state, W) of the last ROS2 Jacobian (:mod:`.compressible_stiff`), kept for a
        #: retry from the same state
        self._ros2_W: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ state
    def initial_state(self, R0: float, load) -> np.ndarray:
        """Uniform elastic equilibrium under the t = 0 load, c = 1, F_g = I (see module)."""
        J = self.preload_jacobian(R0, load)
        y = np.ones(self.size)
        s = J ** (1.0 / 3.0)
        y[self.slices["fe_r"]] = s
        y[self.slices["fe_theta"]] = s
        y[-1] = R0 * s
        return y

    def preload_jacobian(self, R0: float, load) -> float:
        r"""J of the instantaneous uniform compression: :math:`K(J-1) + F_{ext}(J^{1/3}R_0) = 0`."""
        K = self.p.K
        F0 = load.traction(R0)
        if F0 == 0.0:
            return 1.0

        def h(J):
            return K * (J - 1.0) + load.traction(R0 * J ** (1.0 / 3.0))

        if load.traction_derivative(R0) == 0.0:  # constant pressure: closed form
            J = 1.0 - F0 / K
        else:
            try:
                J = brentq(h, 1e-6, 10.0, xtol=1e-15, rtol=1e-14)
            except ValueError:
                J = -1.0
        if not J > 0.0:
            raise ParameterError(
                f"the load at t = 0 (F_ext(R0) = {F0:g} mu) compresses the tissue to "
                f"J_e <= 0 for K = {K:g}: no elastic pre-load equilibrium; use K > F_ext "
                "or a smaller pressure")
        return float(J)

    def switch_response(self, y: np.ndarray, load) -> tuple[np.ndarray, dict]:
        """The instantaneous elastic response of ``y`` to ``load`` with the growth tensor
        frozen (:func:`.compressible_elastic.elastic_equilibrium`), and its record:
        ``newton_iterations`` and the energy bookkeeping ``dE``, ``W_load``, ``D_jump``
        (:func:`.compressible_elastic.jump_energy`). Raises SolverError when there is no
        elastic equilibrium of ``load`` near ``y``."""
        from .compressible_elastic import elastic_equilibrium, jump_energy

        y_new, info = elastic_equilibrium(self, y, load)
        return y_new, {"newton_iterations": info["iterations"],
                       **jump_energy(self, y, y_new, load)}

    def max_time_step(self, y: np.ndarray, e: dict | None = None) -> float:
        r"""Stability bound of the explicit step [day]: 1/max(λ, β̃) with
        :math:`\lambda = \eta K\max c\,\max J_e` (see the module docstring); no bound
        (inf) for the linearly implicit ``scheme="ros2"`` (:mod:`.compressible_stiff`)."""
        if self.scheme == "ros2":
            return math.inf
        s = self.slices
        J = cm.elastic_jacobian(y[s["fe_r"]], y[s["fe_theta"]])
        lam = self.p.eta * self.p.K * max(float(np.max(y[self.c_slice])), 1e-12) \
            * float(np.max(J))
        return 1.0 / max(lam, self.beta_tilde)

    def radius(self, y: np.ndarray) -> float:
        return float(y[-1])

    # ------------------------------------------------------ time-loop interface
    def loop_kernels(self) -> LoopKernels:
        """The kernels of the time loop: the readable NumPy methods of this class."""
        return REFERENCE_KERNELS

    def step_change(self, y_old: np.ndarray, y_new: np.ndarray) -> float:
        """Largest relative change of R, f_er and f_eθ over a step (step control)."""
        st = slice(self.slices["fe_r"].start, self.slices["fe_theta"].stop)
        return max(relative_change(y_old[st], y_new[st]),
                   relative_change(y_old[-1:], y_new[-1:]))

    def step_error(self, y_a: np.ndarray, y_b: np.ndarray) -> float:
        """Error-control measure between two solutions of a step (option ``rtol``):
        :func:`.stepping.step_error`."""
        return step_error(self, y_a, y_b)

    def describe_breakdown(self, y_bad, evaluation_failed: bool, index: int):
        """(what, grid index) of a state that failed the breakdown screen."""
        if evaluation_failed:
            return VELOCITY_FAILURE, self.N
        self._failure = None
        return self.check(y_bad) or ("unknown failure", index)

    def constrain(self, y: np.ndarray) -> None:
        """Centre condition and c(1) = 1, in place."""
        i_r = self.slices["fe_r"].start
        i_t = self.slices["fe_theta"].start
        if self.centre == "paper":
            y[i_r] = y[i_t] = 1.0
        else:
            m = 0.5 * (y[i_r] + y[i_t])
            y[i_r] = y[i_t] = m
        y[self.c_slice.stop - 1] = 1.0

    # ------------------------------------------------------------- kinematics
    def stresses(self, fe_r, fe_theta):
        """(σ_rr, σ_θθ) [μ] from :mod:`spheroid.model.constitutive`."""
        K = self.p.K
        return (cm.sigma_rr_compressible(fe_r, fe_theta, K),
                cm.sigma_tt_compressible(fe_r, fe_theta, K))

    def force_residual(self, fe_r, fe_theta):
        r"""Discrete :math:`R\,\nabla\cdot\sigma = \partial_\xi\sigma_{rr}
        + 2(\sigma_{rr}-\sigma_{\theta\theta})/\xi` at the interior nodes i = 1..N−1
        (central differences; 0 at i = 0 and i = N, where the centre condition and the
        traction condition stand instead) [μ]."""
        s_rr, s_tt = self.stresses(fe_r, fe_theta)
        f = d_xi(s_rr, self.h) + 2.0 * (s_rr - s_tt) * self.inv_xi
        f[0] = 0.0
        f[-1] = 0.0
        return f

    def evaluate(self, y: np.ndarray, load) -> dict[str, np.ndarray | float]:
        """Stresses, growth rate and the velocity from the damped force balance."""
        s = self.slices
        fe_r = y[s["fe_r"]]
        fe_t = y[s["fe_theta"]]
        c = y[s["c"]]
        R = float(y[-1])
        h = self.h
        F_ext = load.traction(R)
        dF_ext = load.traction_derivative(R)
        gamma, G_rr, G_tt = self.rates(y)
        self._failure = None
        with np.errstate(all="ignore"):
            if self.velocity == "paper":
                v = self._velocity_paper(fe_r, fe_t, gamma, R, F_ext, dF_ext)
            else:
                v = self._velocity_discrete(fe_r, fe_t, gamma, G_rr, G_tt, R, F_ext,
                                            dF_ext)
        if not np.all(np.isfinite(v)):
            self._failure = (VELOCITY_FAILURE, self.N)
            v = np.full(self.N + 1, np.nan)
        dv = d_xi(v, h)
        dv[0] = (8.0 * v[1] - v[2]) / (6.0 * h)  # v odd about the centre
        R_dot = float(v[-1])
        q = v * self.inv_xi / R
        q[0] = dv[0] / R
        v_tilde = (v - self.xi * R_dot) / R
        return {"fe_r": fe_r, "fe_theta": fe_t, "c": c, "R": R, "F_ext": F_ext,
                "dF_ext": dF_ext, "gamma": gamma, "G_rr": G_rr, "G_tt": G_tt, "v": v,
                "dv": dv, "q": q,
                "R_dot": R_dot, "v_tilde": v_tilde}

    # --------------------------------------------------------- velocity solves
    def _velocity_paper(self, fe_r, fe_t, gamma, R, F_ext, dF_ext) -> np.ndarray:
        """Continuum velocity BVP a1 v + a2 v' + a3 v'' + a4 = 0, a5 v' + a6 v = a7
        (paper Eqs. ``eq:solve_v_bulk``/``eq:solve_v_boundary``), central differences,
        one-sided at ξ = 1; banded solve, (l, u) = (2, 1)."""
        par, h, N, bt = self.p, self.h, self.N, self.beta_tilde
        dfr = d_xi(fe_r, h)
        dft = d_xi(fe_t, h)
        dg = d_xi(gamma, h)
        i = slice(1, N)
        a1, a2, a3, a4 = bulk_coefficients(self.xi[i], R, fe_r[i], fe_t[i], dfr[i], dft[i],
                                           gamma[i], dg[i], par.beta, par.K, bt)
        a5, a6, a7 = boundary_coefficients(R, fe_r[-1], fe_t[-1], gamma[-1], par.beta, par.K,
                                           bt, F_ext, dF_ext)
        n = N  # unknowns v_1..v_N (v_0 = 0); ab[1 + row - col, col]
        ab = np.zeros((4, n))
        lo = a3 / (h * h) - a2 / (2.0 * h)
        ab[1, :n - 1] = a1 - 2.0 * a3 / (h * h)
        ab[0, 1:n] = a3 / (h * h) + a2 / (2.0 * h)
        ab[2, :n - 2] = lo[1:]
        rhs = np.empty(n)
        rhs[:n - 1] = -a4
        # a5 (3 v_N - 4 v_{N-1} + v_{N-2})/(2h) + a6 v_N = a7
        ab[1, n - 1] = 1.5 * a5 / h + a6
        ab[2, n - 2] = -2.0 * a5 / h
        ab[3, n - 3] = 0.5 * a5 / h
        rhs[n - 1] = a7
        v = np.zeros(N + 1)
        try:
            v[1:] = solve_banded((2, 1), ab, rhs, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            v[1:] = np.nan
        return v

    def rates(self, y: np.ndarray):
        """(γ, Γ_D,rr, Γ_D,θθ) of the growth law at state ``y`` [1/day]."""
        s = self.slices
        fe_r = y[s["fe_r"]]
        fe_t = y[s["fe_theta"]]
        g_r = y[s["g_r"]]
        g_t = y[s["g_theta"]]
        s_rr, s_tt = self.stresses(fe_r, fe_t)
        J = cm.elastic_jacobian(fe_r, fe_t)
        p = cm.first_invariant(fe_r, fe_t) / 3.0 - cm.normal_stress_average(s_rr, s_tt)
        return self.law.rates(y[s["c"]], J, g_r * g_t * g_t, fe_r, fe_t, s_rr, s_tt, p,
                              1.0 / J, self.xi, float(y[-1]), self.tumour, self.theta)

    def _velocity_discrete(self, fe_r, fe_t, gamma, G_rr, G_tt, R, F_ext,
                           dF_ext) -> np.ndarray:
        r"""Velocity that makes the *discrete* force balance obey
        :math:`\dot f_i + \tilde\beta f_i = 0` (i = 1..N−1) and the traction
        :math:`\dot g + \tilde\beta g = 0` exactly along the semi-discrete right-hand side.

        The rates of the stretches are affine in v:
        :math:`\dot f_{er} = f_{er}(D v)/R - \tilde v\,U(f_{er}) + s_r`,
        :math:`\dot f_{e\theta} = f_{e\theta}v/(\xi R) - \tilde v\,U(f_{e\theta}) + s_\theta`
        with the same difference operators D (central/one-sided) and U (second-order
        upwind, direction from the current ṽ) as :meth:`rhs`, and
        :math:`\tilde v = (v - \xi v_N)/R`. The chain rule with the stress gradients
        (generated, :func:`stress_gradients`) gives a pentadiagonal matrix plus the column
        of :math:`v_N`, solved by two banded solves (Sherman–Morrison). The upwind
        direction is iterated to consistency (at most 3 passes).
        """
        par, h, N, bt, xi = self.p, self.h, self.N, self.beta_tilde, self.xi
        n1 = N + 1
        Pr, Pt, Qr, Qt = stress_gradients(fe_r, fe_t, par.K)
        s_rr, s_tt = self.stresses(fe_r, fe_t)
        f_res = self.force_residual(fe_r, fe_t)[1:N]
        g_res = s_rr[-1] + F_ext
        sr = (-gamma / 3.0 - G_rr) * fe_r
        st = (-gamma / 3.0 - G_tt) * fe_t
        f0 = 0.5 * (fe_r[0] + fe_t[0])
        if self.centre == "paper":
            sr[0] = st[0] = 0.0
        else:
            sr[0] = st[0] = -gamma[0] / 3.0 * f0
        gs = Pr * sr + Pt * st                    # sigma_rr rate without v
        hs = (Pr - Qr) * sr + (Pt - Qt) * st      # sigma_s rate without v
        pos = self._vt_positive
        m_in = np.arange(1, N)           # interior nodes
        m_all = np.arange(1, N + 1)      # nodes carrying unknowns
        c2 = 1.0 / (2.0 * h * R)
        # d fe_r/dt from v' = D v (COO: node m, node n, value), v_0 = 0 dropped
        r_m = [m_in[1:], m_in, np.array([N, N, N])]
        r_n = [m_in[1:] - 1, m_in + 1, np.array([N, N - 1, N - 2])]
        r_v = [-fe_r[2:N] * c2, fe_r[1:N] * c2, fe_r[N] * c2 * np.array([3.0, -4.0, 1.0])]
        # d fe_theta/dt from v/(xi R)
        t_m = [m_all]
        t_n = [m_all]
        t_v = [fe_t[1:] * self.inv_xi[1:] / R]
        if self.centre != "paper":  # centre: d f/dt = (v'(0)/R) f + ..., v'(0) = (8v1 - v2)/6h
            cen = f0 / (6.0 * h * R) * np.array([8.0, -1.0])
            for lst_m, lst_n, lst_v in ((r_m, r_n, r_v), (t_m, t_n, t_v)):
                lst_m.append(np.array([0, 0]))
                lst_n.append(np.array([1, 2]))
                lst_v.append(cen)
        v = None
        for _ in range(3):
            sign = np.where(pos, 1.0, -1.0)
            Ur = upwind2(fe_r, sign, h)
            Ut = upwind2(fe_t, sign, h)
            # advection -U * v_tilde, v_tilde_m = (v_m - xi_m v_N)/R: diagonal + column v_N
            mm = np.concatenate(r_m + t_m + [m_in, m_in])
            nn = np.concatenate(r_n + t_n + [m_in, m_in])
            n_r = sum(a.size for a in r_m)
            n_t = sum(a.size for a in t_m)
            which = np.concatenate([np.zeros(n_r, bool), np.ones(n_t, bool),
                                    np.zeros(m_in.size, bool), np.ones(m_in.size, bool)])
            vals = np.concatenate(r_v + t_v + [-Ur[1:N] / R, -Ut[1:N] / R])
            # rate of sigma_rr and of sigma_s = sigma_rr - sigma_tt at node mm
            g_val = np.where(which, Pt[mm], Pr[mm]) * vals
            h_val = np.where(which, (Pt - Qt)[mm], (Pr - Qr)[mm]) * vals
            colr = Ur * xi / R   # coefficient of v_N in d fe_r/dt (0 at the ends)
            colt = Ut * xi / R
            gcol = Pr * colr + Pt * colt
            hcol = (Pr - Qr) * colr + (Pt - Qt) * colt
            # equations i = 1..N-1: (G_{i+1} - G_{i-1})/(2h) + (2/xi_i) H_i; equation N: G_N
            w = 2.0 * self.inv_xi
            eq, col, val = [], [], []
            up_ = (mm >= 2) & (mm <= N)
            eq.append(mm[up_] - 1)
            col.append(nn[up_])
            val.append(g_val[up_] / (2.0 * h))
            dn_ = mm <= N - 2
            eq.append(mm[dn_] + 1)
            col.append(nn[dn_])
            val.append(-g_val[dn_] / (2.0 * h))
            md_ = (mm >= 1) & (mm <= N - 1)
            eq.append(mm[md_])
            col.append(nn[md_])
            val.append(w[mm[md_]] * h_val[md_])
            bd_ = mm == N
            eq.append(mm[bd_])
            col.append(nn[bd_])
            val.append(g_val[bd_])
            eq.append(np.array([N]))
            col.append(np.array([N]))
            val.append(np.array([dF_ext]))
            eq = np.concatenate(eq) - 1   # equation row index 0..N-1
            col = np.concatenate(col) - 1  # unknown index 0..N-1 (node n -> n - 1)
            val = np.concatenate(val)
            ab = np.zeros((5, N))
            np.add.at(ab, (2 + eq - col, col), val)
            ucol = np.zeros(N)
            i = np.arange(1, N)
            ucol[:N - 1] = (gcol[i + 1] - gcol[i - 1]) / (2.0 * h) + w[i] * hcol[i]
            rhs = np.empty(N)
            rhs[:N - 1] = -((gs[2:] - gs[:-2]) / (2.0 * h) + w[1:N] * hs[1:N]) - bt * f_res
            rhs[N - 1] = -gs[N] - bt * g_res
            v_in = solve_band_plus_column(ab, ucol, rhs)
            if v_in is None:
                return np.full(n1, np.nan)
            v = np.concatenate([[0.0], v_in])
            new_pos = (v - xi * v[-1]) / R > 0.0
            if np.array_equal(new_pos, pos):
                break
            pos = new_pos
        self._vt_positive = pos
        return v

    def rhs(self, y: np.ndarray, load) -> tuple[np.ndarray, dict]:
        """Explicit part of dy/dt (everything but nutrient diffusion and uptake)."""
        s = self.slices
        e = self.evaluate(y, load)
        fe_r, fe_t, gamma, vt, R = e["fe_r"], e["fe_theta"], e["gamma"], e["v_tilde"], e["R"]
        G_rr, G_tt = e["G_rr"], e["G_tt"]
        dy = np.empty_like(y)
        h = self.h
        d_fr = (e["dv"] / R - gamma / 3.0 - G_rr) * fe_r - vt * upwind2(fe_r, vt, h)
        d_ft = (e["q"] - gamma / 3.0 - G_tt) * fe_t - vt * upwind2(fe_t, vt, h)
        if self.centre == "paper":
            d_fr[0] = d_ft[0] = 0.0
        else:  # isotropic centre: v/(xi R) = v'/R and Gamma_D = 0 there
            d_fr[0] = d_ft[0] = (e["q"][0] - gamma[0] / 3.0) * 0.5 * (fe_r[0] + fe_t[0])
        dy[s["fe_r"]] = d_fr
        dy[s["fe_theta"]] = d_ft
        c = e["c"]
        d_c = -vt * upwind2(c, vt, h) - gamma * c
        d_c[-1] = 0.0
        dy[s["c"]] = d_c
        g_r = y[s["g_r"]]
        g_t = y[s["g_theta"]]
        dy[s["g_r"]] = (gamma / 3.0 + G_rr) * g_r - vt * upwind2(g_r, vt, h)
        dy[s["g_theta"]] = (gamma / 3.0 + G_tt) * g_t - vt * upwind2(g_t, vt, h)
        dy[-1] = e["R_dot"]
        return dy, e

    def nutrient_coefficients(self, y: np.ndarray):
        """(ρ = 1/J_e, D/R², γ_c) of the implicit nutrient operator (paper Step 4)."""
        s = self.slices
        R = y[-1]
        rho = 1.0 / cm.elastic_jacobian(y[s["fe_r"]], y[s["fe_theta"]])
        return rho, self.p.D / (R * R), self.p.gamma_c

    # ---------------------------------------------------------------- checks
    def check(self, y: np.ndarray) -> tuple[str, int] | None:
        """First bad quantity as ``(name, grid index)``, or None."""
        if self._failure is not None:
            return self._failure
        s = self.slices
        for name in ("fe_r", "fe_theta", "c", "g_r", "g_theta"):
            arr = y[s[name]]
            bad = ~np.isfinite(arr)
            if bad.any():
                return f"{name} is not finite (velocity solve or stretches blew up)", \
                    int(np.argmax(bad))
        for name in ("fe_r", "fe_theta"):
            arr = y[s[name]]
            if (arr <= 0).any():
                return (f"{name} <= 0 (J_e <= 0); a fixed dt must stay below the stability "
                        f"bound 1/(eta K max c max J_e) = {self.max_time_step(y):.3g} day "
                        "(leave dt unset), and beta_tilde*dt <= 1"), int(np.argmax(arr <= 0))
        if not np.isfinite(y[-1]) or y[-1] <= 0:
            return "R is not finite or <= 0", self.N
        return None

    # ---------------------------------------------------------------- output
    def output_fields(self, y: np.ndarray, load) -> dict[str, np.ndarray]:
        """All saved fields of state ``y`` (same names as the incompressible model): one
        row of :meth:`output_fields_batch`.

        ``p`` is :math:`I_1/3 - \\sigma_N`, the quantity that plays the pressure's role in
        the incompressible model (paper, Remark of Sec. 2.5).
        """
        return {name: v[0] for name, v in self.output_fields_batch([y], [load]).items()}

    def output_fields_batch(self, y_out, load_out) -> dict[str, np.ndarray]:
        """:meth:`output_fields` of all saved states at once, shape (n_t, N+1) each.

        The pointwise formulas (stresses, J_e, W, the growth law's rates) run once on all
        saved times together; the velocity is solved per saved time, in time order (the
        upwind directions carry over, as they do in :meth:`output_fields`).
        """
        n = self.N + 1
        T = len(y_out)
        Y = np.array(y_out, dtype=float).reshape(T, self.size)
        s = self.slices
        fe_r, fe_t, c = Y[:, s["fe_r"]], Y[:, s["fe_theta"]], Y[:, s["c"]]
        g_r, g_t, R = Y[:, s["g_r"]], Y[:, s["g_theta"]], Y[:, -1]
        s_rr, s_tt = self.stresses(fe_r, fe_t)
        sigma_N = cm.normal_stress_average(s_rr, s_tt)
        J = cm.elastic_jacobian(fe_r, fe_t)
        p = cm.first_invariant(fe_r, fe_t) / 3.0 - sigma_N
        J_g = g_r * g_t * g_t
        flat = (T * n,)
        rates = self.law.rates(c.ravel(), J.ravel(), J_g.ravel(), fe_r.ravel(), fe_t.ravel(),
                               s_rr.ravel(), s_tt.ravel(), p.ravel(), (1.0 / J).ravel(),
                               np.tile(self.xi, T), np.repeat(R, n), self.tumour, self.theta)
        gamma, G_rr, G_tt = (np.broadcast_to(np.asarray(r, dtype=float), flat).reshape(T, n)
                             for r in rates)
        V = np.empty((T, n))
        for j, ld in enumerate(load_out):
            Rj = float(R[j])
            F_ext, dF_ext = ld.traction(Rj), ld.traction_derivative(Rj)
            with np.errstate(all="ignore"):
                if self.velocity == "paper":
                    v = self._velocity_paper(fe_r[j], fe_t[j], gamma[j], Rj, F_ext, dF_ext)
                else:
                    v = self._velocity_discrete(fe_r[j], fe_t[j], gamma[j], G_rr[j],
                                                G_tt[j], Rj, F_ext, dF_ext)
            V[j] = v if np.all(np.isfinite(v)) else np.nan
        return {"fe_r": fe_r.copy(), "fe_theta": fe_t.copy(), "J_e": J, "rho": 1.0 / J,
                "sigma_rr": s_rr, "sigma_tt": s_tt, "sigma_N": sigma_N,
                "p": cm.first_invariant(fe_r, fe_t) / 3.0 - sigma_N, "gamma": gamma.copy(),
                "v": V, "c": c.copy(), "W": cm.strain_energy_compressible(fe_r, fe_t, self.p.K),
                "g_r": g_r.copy(), "g_theta": g_t.copy(), "J_g": J_g}

    def output_diagnostics(self, y: np.ndarray, load) -> dict[str, float]:
        """Energy budget (:mod:`spheroid.radial.solvers.energy`) and the force-balance errors:
        ``force_residual`` = max_ξ |R ∇·σ| [μ], ``traction_error`` = |σ_rr(1) + F_ext| [μ]."""
        from .energy import energy_budget

        s = self.slices
        fe_r, fe_t = y[s["fe_r"]], y[s["fe_theta"]]
        out = energy_budget(self, y, load)
        s_rr, _ = self.stresses(fe_r, fe_t)
        out["force_residual"] = float(np.max(np.abs(self.force_residual(fe_r, fe_t))))
        out["traction_error"] = float(abs(s_rr[-1] + load.traction(float(y[-1]))))
        return out
