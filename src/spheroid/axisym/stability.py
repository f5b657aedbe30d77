r"""Linear stability of the growing sphere to axisymmetric shape modes :math:`P_\ell`.

The base state is a radially symmetric run of the radial solver (a
:class:`spheroid.Solution`, compressible or incompressible model, free growth, the
paper's growth law):
at every material point of the stress-free initial sphere (radius :math:`R_0`, material
radius :math:`R`) it gives the growth stretches :math:`F_g = \mathrm{diag}(g_r, g_\theta,
g_\theta)`, the deformation gradient :math:`F = \mathrm{diag}(\partial r/\partial R,
r/R, r/R)` and the nutrient :math:`c_0(R, t)`.

**Perturbation.** In the local spherical basis :math:`(e_R, e_\Theta, e_\Phi)` of the
reference sphere, with :math:`P = P_\ell(\cos\Theta)`, the perturbation of the current
position, of the nutrient and of the growth tensor are

.. math::

   \delta\mathbf x = U(R,t)\,P\,\mathbf e_R + V(R,t)\,P_{,\Theta}\,\mathbf e_\Theta,
   \qquad \delta c = C(R,t)\,P, \qquad \delta\mathbf F_g(R,\Theta,t),

and :math:`\delta\mathbf F = \nabla_X\delta\mathbf x` has the components
:math:`\delta F_{RR} = U'P`, :math:`\delta F_{R\Theta} = (U - V)P_{,\Theta}/R`,
:math:`\delta F_{\Theta R} = V'P_{,\Theta}`, :math:`\delta F_{\Theta\Theta} = (UP +
VP_{,\Theta\Theta})/R`, :math:`\delta F_{\Phi\Phi} = (UP + V\cot\Theta\,P_{,\Theta})/R`
(the same five block components as the axisymmetric solver's tensors). Every field is a
combination of the four angular functions :math:`P, P_{,\Theta}, P_{,\Theta\Theta},
\cot\Theta\,P_{,\Theta}` ("channels") with radial coefficients; the base state is the
same at every Θ in this basis and the material is isotropic, so every pointwise
linearised relation acts channel by channel with Θ-independent coefficients, and the
angular integrals of the weak forms reduce to the 4×4 Gram matrix of the channels
(computed by Gauss–Legendre quadrature in cos Θ, exact for these polynomials).
(:math:`P_{,\Theta\Theta} + \cot\Theta P_{,\Theta} = -\ell(\ell+1)P` is where the
:math:`\ell(\ell+1)/R^2` terms come from.)

**Linearised equations** (the axisymmetric solver's equations, linearised about the
base state; the pointwise relations are differentiated numerically from the package's
own functions, :func:`.material.piola`, :func:`.material.tangent` and the growth law's
``rates`` through :func:`.solver.paper_law_inputs`):

* quasi-static equilibrium, traction-free surface:
  :math:`\int (\mathbb A:\delta\mathbf F + \mathbb B:\delta\mathbf F_g):\nabla_X\mathbf w
  \,dV = 0` for all test fields :math:`\mathbf w` of the same form, with
  :math:`\mathbb A = \partial\mathbf P/\partial\mathbf F`,
  :math:`\mathbb B = \partial\mathbf P/\partial\mathbf F_g` at the base state;
* growth, at every quadrature point: :math:`\delta\dot{\mathbf F}_g =
  \delta\tilde{\boldsymbol\Gamma}\,\mathbf F_g + \tilde{\boldsymbol\Gamma}\,\delta\mathbf
  F_g` with :math:`\delta\tilde{\boldsymbol\Gamma}` the derivative of
  :math:`\tilde{\boldsymbol\Gamma}(\mathbf F\mathbf F_g^{-1}, \det\mathbf F_g, c)` in
  (F, F_g, c);
* nutrient, pulled back to the reference sphere (c = 1 on R = R0, so C(R0) = 0):
  the linearisation of :math:`\int J_g[\dot c + (\gamma_c + \gamma)c]\phi + D J_g
  (\mathbf C^{-1}\nabla_X c)\cdot\nabla_X\phi\,dV = 0` in
  :math:`(J_g, \gamma, \mathbf C^{-1}, c)`.

The incompressible model (:math:`\mathbf P = \mu J_g\mathbf F\mathbf C_g^{-1} -
p\,\mathrm{cof}\,\mathbf F`, :func:`.material.piola_incompressible`) adds the pressure
perturbation :math:`\delta p = \Pi(R,t)P` (linear elements: Taylor–Hood in R) and the
linearised constraint :math:`\int q\,(\mathrm{cof}\,\mathbf F:\delta\mathbf F -
\delta J_g)\,dV = 0`; its growth law sees the isochoric F_e and the pressure, as in the
solver, and is differentiated in p too.

Quadratic (P2) elements in R for U, V, C; δF_g stored at the Gauss points; regularity
U(0) = V(0) = 0 (for ℓ = 1 this holds the centre, as the half-section solver does;
for ℓ = 0 there is no V). Time stepping as the axisymmetric solver: Heun for the growth
perturbation, BDF2 for the nutrient perturbation (backward Euler on the first step).

**Initial perturbation** (an imposed mode, as ``AxisymmetricModel(mode=(l, eps))``):
the stress-free initial body :math:`r = R_0(1 + \varepsilon P_\ell)` is described on the
reference sphere by a map :math:`\mathbf X = \hat{\mathbf X} + \varepsilon\mathbf
w(\hat{\mathbf X})` whose normal component on the sphere is :math:`R_0P_\ell`, and the
initial growth tensor :math:`\mathbf F_g = \mathbf I + \varepsilon\nabla\mathbf w`
(so F_e = I: the body is stress-free). The physics does not depend on how the interior
is labelled (dF_g/dt = Γ̃F_g depends on F_e only), so any such w gives the same
surface; ``initial="harmonic"`` (default) takes :math:`\mathbf w =
R_0^{1-\ell}\nabla(R^\ell P_\ell)/\ell`, ``"radial"`` :math:`\mathbf w =
R_0(R/R_0)^{\ell+1}P_\ell\,\mathbf e_R` (ℓ = 0: both are w = R e_R, a larger sphere).

**Output.** The surface's normal displacement :math:`\delta_\ell(t) = U(R_0, t)` per
unit ε, the relative amplitude :math:`a_\ell = \delta_\ell/R(t)` (R the base radius:
the amplitude of r_s/R − 1 that ``AxisymmetricModel.surface_modes`` measures) and its
growth rate :math:`\sigma_\ell(t) = d\ln|a_\ell|/dt` (relative to the base's own
growth :math:`\dot R/R`; the absolute rate is σ_ℓ + Ṙ/R).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ParameterError
from . import material as mat

__all__ = ["StabilityResult", "stability", "angular_gram", "radial_base"]

#: largest interval [day] between the base solution's saved times: the base is
#: interpolated linearly in time (l = 2, a_2 at day 10 against 0.02-day outputs:
#: 3e-4 at 0.05 day, 1e-3 at 0.1, 5e-3 at 0.25, 2 % at 1 day)
MAX_BASE_INTERVAL = 0.25

#: the four angular functions of a mode: P, P_Θ, P_ΘΘ, cot Θ P_Θ
CHANNELS = ("P", "P_theta", "P_thetatheta", "cot_P_theta")
_RR, _RT, _TR, _TT, _PP = range(5)          # block components (mat.COMPONENTS order)


def angular_gram(l: int) -> np.ndarray:
    r"""The 4×4 Gram matrix :math:`M_{st} = \int_0^\pi Y_s Y_t \sin\Theta\,d\Theta` of the
    channels :math:`Y = (P_\ell, P_{\ell,\Theta}, P_{\ell,\Theta\Theta}, \cot\Theta
    P_{\ell,\Theta})` (Gauss–Legendre in μ = cos Θ, exact: all products are polynomials
    in μ of degree ≤ 2ℓ)."""
    from numpy.polynomial import Legendre

    mu, w = np.polynomial.legendre.leggauss(l + 4)
    P = Legendre.basis(l)
    p, dp = P(mu), P.deriv()(mu)
    s = np.sqrt(1.0 - mu * mu)
    Y = np.stack([p, -s * dp, -l * (l + 1) * p + mu * dp, -mu * dp])
    return (Y * w) @ Y.T


@dataclass
class StabilityResult:
    """Linear response of the growing sphere to imposed Legendre modes.

    Attributes
    ----------
    t : ndarray (n_t,)
        Times [day].
    R : ndarray (n_t,)
        Base radius [µm] (the radial solution).
    amplitude : dict[int, ndarray]
        ℓ → normal surface displacement δ_ℓ(t) = U(R0, t) per unit ε [µm].
    fields : dict[int, dict]
        ℓ → the final radial fields (``R`` nodes, ``U``, ``V``, ``C``).
    """

    t: np.ndarray
    R: np.ndarray
    amplitude: dict
    fields: dict = field(default_factory=dict)

    def relative(self, l: int) -> np.ndarray:
        r"""Relative amplitude :math:`a_\ell = \delta_\ell/R` per unit ε."""
        return self.amplitude[l] / self.R

    def rate(self, l: int) -> np.ndarray:
        r"""Growth rate :math:`\sigma_\ell(t) = d\ln|a_\ell|/dt` [1/day] of the relative
        amplitude (relative to the base's growth)."""
        return np.gradient(np.log(np.abs(self.relative(l))), self.t)

    def mean_rate(self, l: int, t1: float, t2: float) -> float:
        r""":math:`\ln(a_\ell(t_2)/a_\ell(t_1))/(t_2 - t_1)` [1/day], as the nonlinear
        solver's imposed-mode rates are measured."""
        a = self.relative(l)
        i, j = int(np.argmin(abs(self.t - t1))), int(np.argmin(abs(self.t - t2)))
        return math.log(abs(a[j]) / abs(a[i])) / (self.t[j] - self.t[i])


# --------------------------------------------------------------------------- base
class radial_base:                                      # noqa: N801 (a function-like view)
    r"""The radial solution as functions of the material radius R ∈ [0, R0] and time.

    At a saved time the material radius of a point ξ = r/R_t is
    :math:`R = r/(f_{e\theta}g_\theta)` (the hoop stretch r/R = f_eθ g_θ); the fields are
    interpolated linearly in R and in t (at fixed R)."""

    def __init__(self, solution):
        self.names = ("fe_r", "fe_theta", "g_r", "g_theta", "c") + (
            ("p",) if solution.model == "incompressible" else ())
        for name in self.names:
            if name not in solution.fields:
                raise ParameterError(f"stability: the solution has no field {name!r}; "
                                     "it needs a radial run of the package's solvers")
        self.sol = solution
        self.R0 = float(solution.R0)
        self.t = np.asarray(solution.t, dtype=float)
        keep = np.concatenate([[True], np.diff(self.t) > 0])     # drop switch duplicates
        self.t = self.t[keep]
        f = {k: np.asarray(v)[keep] for k, v in solution.fields.items()}
        Rt = np.asarray(solution.R)[keep]
        r = solution.xi[None, :] * Rt[:, None]
        hoop = f["fe_theta"] * f["g_theta"]
        X = np.where(solution.xi[None, :] > 0, r / np.where(hoop > 0, hoop, 1.0), 0.0)
        X *= self.R0 / X[:, -1:]          # the surface is the material point R0
        self.X, self.f, self.Rt = X, f, Rt

    def at(self, t: float, R: np.ndarray) -> dict:
        """Base fields at time ``t`` and material radii ``R`` (any shape)."""
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2))
        s = (t - self.t[k]) / (self.t[k + 1] - self.t[k])
        out = {}
        for name in self.names:
            a = np.interp(R, self.X[k], self.f[name][k])
            b = np.interp(R, self.X[k + 1], self.f[name][k + 1])
            out[name] = (1 - s) * a + s * b
            if name == "c":
                out["c_dot"] = (b - a) / (self.t[k + 1] - self.t[k])
        out["R"] = (1 - s) * self.Rt[k] + s * self.Rt[k + 1]
        return out


# --------------------------------------------------------------------------- problem
def _diag(a, b):
    """Block tensors diag(a, b, b) of shape (..., 3, 3)."""
    out = np.zeros(np.shape(a) + (3, 3))
    out[..., 0, 0] = a
    out[..., 1, 1] = b
    out[..., 2, 2] = b
    return out


def _tensor(v5):
    """(..., 5) block components → (..., 3, 3)."""
    out = np.zeros(v5.shape[:-1] + (3, 3))
    for k, (i, j) in enumerate(mat.COMPONENTS):
        out[..., i, j] = v5[..., k]
    return out


def _banded_solve(A, b, order):
    """Solve A x = b for a matrix that is banded in the permutation ``order`` (LAPACK
    gbsv: no multi-threaded BLAS on these small systems)."""
    from scipy.linalg import solve_banded

    Ap = A[np.ix_(order, order)]
    i, j = np.nonzero(Ap)
    lo, up = int(max(0, (i - j).max())), int(max(0, (j - i).max()))
    n = len(order)
    ab = np.zeros((lo + up + 1, n))
    for d in range(-lo, up + 1):
        diag = np.diagonal(Ap, d)
        if d >= 0:
            ab[up - d, d:] = diag
        else:
            ab[up - d, :n + d] = diag
    x = np.empty(n)
    x[order] = solve_banded((lo, up), ab, b[order])
    return x


class _Problem:
    """The linearised problem of one mode ℓ on a radial P2 mesh."""

    def __init__(self, base, parameters, l, N, grading, law, theta, tumour, h_fd=1e-6,
                 pressure=0.0):
        self.base, self.p, self.l = base, parameters, int(l)
        self.pressure = float(pressure)
        self.law, self.theta, self.tumour, self.h_fd = law, theta, tumour, h_fd
        R0 = base.R0
        s = np.linspace(0.0, 1.0, N + 1)
        Xv = R0 * (1.0 - (1.0 - s) ** grading)
        self.nodes = np.empty(2 * N + 1)
        self.nodes[0::2] = Xv
        self.nodes[1::2] = 0.5 * (Xv[:-1] + Xv[1:])
        gx, gw = np.polynomial.legendre.leggauss(4)
        hel = np.diff(Xv)
        self.Rq = 0.5 * (Xv[:-1, None] + Xv[1:, None]) + 0.5 * hel[:, None] * gx[None, :]
        self.wq = 0.5 * hel[:, None] * gw[None, :] * self.Rq ** 2
        Nb = np.stack([0.5 * gx * (gx - 1), 1 - gx * gx, 0.5 * gx * (gx + 1)], axis=-1)
        dNb = np.stack([gx - 0.5, -2 * gx, gx + 0.5], axis=-1)
        self.Nq = np.broadcast_to(Nb, (N, 4, 3))
        self.dNq = dNb[None] * (2.0 / hel)[:, None, None]
        self.conn = np.stack([2 * np.arange(N), 2 * np.arange(N) + 1,
                              2 * np.arange(N) + 2], axis=1)
        self.nn = 2 * N + 1
        self.M = angular_gram(self.l)
        self.with_v = self.l > 0
        # displacement-gradient channels of each local basis function (ne, 4, a, c, s)
        R = self.Rq[..., None]
        Dl = np.zeros((N, 4, 6, 5, 4))
        Dl[:, :, :3, _RR, 0] = self.dNq
        Dl[:, :, :3, _RT, 1] = self.Nq / R
        Dl[:, :, :3, _TT, 0] = self.Nq / R
        Dl[:, :, :3, _PP, 0] = self.Nq / R
        Dl[:, :, 3:, _RT, 1] = -self.Nq / R
        Dl[:, :, 3:, _TR, 1] = self.dNq
        Dl[:, :, 3:, _TT, 2] = self.Nq / R
        Dl[:, :, 3:, _PP, 3] = self.Nq / R
        self.Dl = Dl
        self._DM = None
        nd = 2 * self.nn
        self.ldofs = np.concatenate([self.conn, self.conn + self.nn], axis=1)  # (ne, 6)
        fixed = [0, self.nn] if self.with_v else [0]
        if not self.with_v:
            fixed += list(range(self.nn, nd))
        self.inc = parameters.K is None
        if self.inc:
            # incompressible: the pressure perturbation Pi(R) P_l, linear (P1) on the
            # element vertices (Taylor-Hood P2-P1 in R)
            self.Npq = np.broadcast_to(np.stack([0.5 * (1 - gx), 0.5 * (1 + gx)], axis=-1),
                                       (N, 4, 2))
            self.pconn = np.stack([np.arange(N), np.arange(N) + 1], axis=1)
            self.ldofs = np.concatenate([self.ldofs, self.pconn + nd], axis=1)
            nd += N + 1
        self.nd = nd
        self.free = np.setdiff1d(np.arange(nd), fixed)
        # free dofs in node order (U_i, V_i, U_i+1, ...): the stiffness is banded
        pos = np.concatenate([self.nodes, self.nodes, self.nodes[0::2]])[self.free]
        kind = np.concatenate([np.zeros(self.nn), np.ones(self.nn), 2 * np.ones(N + 1)])
        self.free_order = np.lexsort((kind[self.free], pos))
        self.cfree = np.arange(self.nn - 1)          # C(R0) = 0

    # ---- pointwise physics at the base state (Θ-independent in the local basis)
    def growth_tensor(self, F, Fg, c, p=None):
        from .solver import paper_law_inputs

        Fe = mat.elastic_part(F, Fg)
        J = mat.det(Fe)
        Jg = mat.det(Fg)
        if self.inc:           # the law sees the isochoric part (J_e = 1), as the solver
            Fe = Fe * (J ** (-1.0 / 3.0))[..., None, None]
            J = np.ones_like(J)
        I1 = mat.first_invariant(Fe)
        fe_r, fe_t, s_rr, s_tt, sN, G = paper_law_inputs(Fe, J, I1, self.p.beta,
                                                         K=self.p.K, p=p)
        gamma, _, _ = self.law.rates(c, J, Jg, fe_r, fe_t, s_rr, s_tt, I1 / 3.0 - sN,
                                     1.0 / J, self._xi, self._Rb, self.tumour, self.theta)
        G = G.copy()
        for i in range(3):
            G[..., i, i] += gamma / 3.0
        return mat.block_components(G)

    def piola(self, F, Fg, p=None):
        """First Piola stress (5 components) of the model at block tensors."""
        if not self.inc:
            return mat.block_components(mat.piola(F, Fg, 1.0, self.p.K))
        return mat.piola_incompressible(mat.block_components(F),
                                        mat.block_components(mat.inv(Fg)), mat.det(Fg),
                                        1.0, p)

    def coefficients(self, t):
        """Base state and the Jacobians at the Gauss points at time t."""
        self._t = t
        b = self.base.at(t, self.Rq)
        bn = self.base.at(t, self.nodes)
        self._Rb = b["R"]
        F = _diag(b["fe_r"] * b["g_r"], b["fe_theta"] * b["g_theta"])
        Fg = _diag(b["g_r"], b["g_theta"])
        self._xi = F[..., 1, 1] * self.Rq / b["R"]
        K, h = self.p.K, self.h_fd
        co = {"fR": F[..., 0, 0], "fT": F[..., 1, 1], "gR": Fg[..., 0, 0],
              "gT": Fg[..., 1, 1], "Jg": mat.det(Fg), "c_dot": b["c_dot"]}
        # c and dc/dR from the P2 interpolant of the nodal base values
        cn = bn["c"][self.conn]
        co["c"] = np.einsum("eqa,ea->eq", self.Nq, cn)
        co["dc"] = np.einsum("eqa,ea->eq", self.dNq, cn)
        c = co["c"]
        p0 = b["p"] if self.inc else None
        if self.inc:
            _, co["A"], co["cof"] = mat.piola_incompressible(
                mat.block_components(F), mat.block_components(mat.inv(Fg)), mat.det(Fg),
                1.0, p0, with_tangent=True)
            co["Q"] = -co["cof"]                               # dP/dp
            # dJ_g/dF_g (block cofactor of F_g)
            co["dJg"] = mat.cofactor_components(mat.block_components(Fg))[0]
        else:
            co["A"] = mat.tangent(F, Fg, 1.0, K)
        # central differences in the five components of F and of F_g, in c and (the
        # incompressible model) in p, in one batch: (+F_m, -F_m, +Fg_m, -Fg_m, +c, -c,
        # base[, +p, -p])
        H = np.zeros((5,) + F.shape)
        for m, (i, j) in enumerate(mat.COMPONENTS):
            H[m, ..., i, j] = h
        nb = 25 if self.inc else 23
        z = np.zeros((nb - 20,) + F.shape)
        Fs = np.concatenate([F + H, F - H, F + 0 * H, F + 0 * H, F + z])
        Gs = np.concatenate([Fg + 0 * H, Fg + 0 * H, Fg + H, Fg - H, Fg + z])
        dc = np.zeros(nb)
        dc[20], dc[21] = h, -h
        cs = c[None] + dc.reshape((nb,) + (1,) * c.ndim)
        ps = None
        if self.inc:
            dp = np.zeros(nb)
            dp[23], dp[24] = h, -h
            ps = p0[None] + dp.reshape((nb,) + (1,) * c.ndim)
        self._xi = np.broadcast_to(self._xi, cs.shape)
        self._Rb = np.broadcast_to(self._Rb, cs.shape)
        Gv = self.growth_tensor(Fs, Gs, cs, ps)                  # (nb, ne, 4, 5)
        Pv = self.piola(Fs[10:20], Gs[10:20], None if ps is None else ps[10:20])
        mv = lambda a: np.moveaxis(a, 0, -1)                     # noqa: E731
        co["JF"] = mv(Gv[0:5] - Gv[5:10]) / (2 * h)
        co["Jg_"] = mv(Gv[10:15] - Gv[15:20]) / (2 * h)
        co["B"] = mv(Pv[0:5] - Pv[5:10]) / (2 * h)
        co["Jc"] = (Gv[20] - Gv[21]) / (2 * h)
        co["Jp"] = (Gv[23] - Gv[24]) / (2 * h) if self.inc else None
        G0 = Gv[22]
        co["G0"] = G0
        co["gamma0"] = G0[..., 0] + G0[..., 3] + G0[..., 4]
        return co

    # ---- mechanics
    def mechanics(self, co, E):
        """(U, V) nodal values solving the linearised equilibrium for the growth
        perturbation E (ne, 4, 5, 4), and δF at the Gauss points."""
        M, w, D = self.M, self.wq, self.Dl
        if self._DM is None:
            self._DM = np.einsum("eqacs,st->eqact", D, M) * w[..., None, None, None]
        DM = self._DM
        AD = np.matmul(co["A"][:, :, None], D)                    # (e, q, b, c, t)
        Ke = np.einsum("eqact,eqbct->eab", DM, AD, optimize=True)
        BE = np.matmul(co["B"], E)                                # (e, q, c, t)
        fe = -np.einsum("eqact,eqct->ea", DM, BE, optimize=True)
        if self.pressure:
            # follower pressure -P cof(F) N on the surface R = R0: its linearisation
            # -P R0^2 int d(cof F)N . w dOmega with d(cof F)N = f_t((2U - l(l+1)V)P/R0,
            # -(U - V)P_th/R0) (F diagonal, N = e_R; only U(R0), V(R0) enter)
            L = self.l * (self.l + 1)
            fT = self.base.at(self._t, np.array([self.base.R0]))
            fT = float((fT["fe_theta"] * fT["g_theta"])[0])
            kp = self.pressure * self.base.R0 * fT * self.M[0, 0]
            Ke[-1, 2, 2] += 2.0 * kp
            if self.with_v:
                Ke[-1, 2, 5] -= L * kp
                Ke[-1, 5, 2] -= L * kp
                Ke[-1, 5, 5] += L * kp
        if self.inc:
            # pressure columns (dP/dp = -cof F) and the linearised constraint
            # int q (cof F : dF - dJ_g) dV = 0, tested with q = Pi_b P
            Kup = np.einsum("eqac,eqc,eqb->eab", DM[..., 0], co["Q"], self.Npq)
            dJg = np.einsum("eqc,eqcs->eqs", co["dJg"], E) @ M[:, 0]
            fp = np.einsum("eq,eq,eqb->eb", w, dJg, self.Npq)
            Ke = np.block([[Ke, Kup], [-np.swapaxes(Kup, 1, 2),
                                       np.zeros(Kup.shape[:1] + (2, 2))]])
            fe = np.concatenate([fe, fp], axis=1)
        nd = self.nd
        Kg = np.zeros((nd, nd))
        fg = np.zeros(nd)
        np.add.at(Kg, (self.ldofs[:, :, None], self.ldofs[:, None, :]), Ke)
        np.add.at(fg, self.ldofs, fe)
        u = np.zeros(nd)
        fr = self.free
        u[fr] = _banded_solve(Kg[np.ix_(fr, fr)], fg[fr], self.free_order)
        dF = np.einsum("eqacs,ea->eqcs", D, u[self.ldofs[:, :6]], optimize=True)
        if self.inc:
            self._dp = np.einsum("eqb,eb->eq", self.Npq, u[self.ldofs[:, 6:]])
        return u, dF

    def rates(self, co, E, dF, C):
        """δ(dF_g/dt) at the Gauss points (channels)."""
        Cq = np.einsum("eqa,ea->eq", self.Nq, C[self.conn])
        dG = np.matmul(co["JF"], dF) + np.matmul(co["Jg_"], E)
        dG[..., 0] += co["Jc"] * Cq[..., None]
        if self.inc:
            dG[..., 0] += co["Jp"] * self._dp[..., None]
        gcol = np.stack([co["gR"], co["gT"], co["gR"], co["gT"], co["gT"]], axis=-1)
        G0 = co["G0"]
        grow = np.stack([G0[..., 0], G0[..., 0], G0[..., 3], G0[..., 3], G0[..., 4]],
                        axis=-1)
        return dG * gcol[..., None] + grow[..., None] * E

    # ---- nutrient
    def nutrient_operators(self, co, E, dF):
        """Mass matrix, implicit operator and the explicit source of the linearised
        nutrient equation (M Ċ + A C = −f)."""
        M, w = self.M, self.wq
        N, dN, Rq = self.Nq, self.dNq, self.Rq
        Jg, fR, fT, c0, dc = co["Jg"], co["fR"], co["fT"], co["c"], co["dc"]
        p = self.p
        dgdc = co["Jc"][..., 0] + co["Jc"][..., 3] + co["Jc"][..., 4]
        m = w * Jg * M[0, 0]
        Me = np.einsum("eq,eqa,eqb->eab", m, N, N)
        kc = w * Jg * (p.gamma_c + co["gamma0"] + c0 * dgdc) * M[0, 0]
        kR = w * p.D * Jg / fR ** 2 * M[0, 0]
        kT = w * p.D * Jg / (fT ** 2 * Rq ** 2) * M[1, 1]
        Ae = (np.einsum("eq,eqa,eqb->eab", kc + kT, N, N)
              + np.einsum("eq,eqa,eqb->eab", kR, dN, dN))
        # explicit sources, per channel
        dJg = Jg[..., None] * (E[..., _RR, :] / co["gR"][..., None]
                               + (E[..., _TT, :] + E[..., _PP, :]) / co["gT"][..., None])
        dGx = np.matmul(co["JF"], dF) + np.matmul(co["Jg_"], E)
        dgam = dGx[..., 0, :] + dGx[..., 3, :] + dGx[..., 4, :]
        if self.inc:
            dgam[..., 0] += (co["Jp"][..., 0] + co["Jp"][..., 3] + co["Jp"][..., 4]) * self._dp
        q1 = (dJg * (co["c_dot"] + (p.gamma_c + co["gamma0"]) * c0)[..., None]
              + (Jg * c0)[..., None] * dgam)
        fluxR = p.D * (dJg * (dc / fR ** 2)[..., None]
                       - (2.0 * Jg * dc / fR ** 3)[..., None] * dF[..., _RR, :])
        fluxT = -p.D * (Jg * dc / (fT ** 2 * fR ** 2))[..., None] * (
            dF[..., _RT, :] * fR[..., None] + fT[..., None] * dF[..., _TR, :])
        fe = (np.einsum("eq,eqs,s,eqa->ea", w, q1, M[:, 0], N)
              + np.einsum("eq,eqs,s,eqa->ea", w, fluxR, M[:, 0], dN)
              + np.einsum("eq,eqs,s,eqa->ea", w / Rq, fluxT, M[:, 1], N))
        nn = self.nn
        Mg = np.zeros((nn, nn))
        Ag = np.zeros((nn, nn))
        fg = np.zeros(nn)
        ix = (self.conn[:, :, None], self.conn[:, None, :])
        np.add.at(Mg, ix, Me)
        np.add.at(Ag, ix, Ae)
        np.add.at(fg, self.conn, fe)
        return Mg, Ag, fg

    def nutrient_step(self, co, E, dF, C, dt, C_prev=None):
        """One implicit nutrient step: backward Euler from C, or BDF2 when the value one
        step earlier ``C_prev`` is given (as the solver)."""
        Mg, Ag, fg = self.nutrient_operators(co, E, dF)
        fr = self.cfree
        out = np.zeros(self.nn)
        if C_prev is None:
            lhs, rhs = Mg / dt + Ag, Mg @ C / dt - fg
        else:
            lhs, rhs = 1.5 * Mg / dt + Ag, Mg @ (2.0 * C - 0.5 * C_prev) / dt - fg
        out[fr] = _banded_solve(lhs[np.ix_(fr, fr)], rhs[fr], np.arange(len(fr)))
        return out

    def initial_growth(self, kind):
        """δF_g(0) = ∇w (channels at the Gauss points) and w's nodal (U, V)."""
        l, R0 = self.l, self.base.R0

        def w_of(R):
            rho = R / R0
            if l == 0:
                return R, np.ones_like(R), 0 * R, 0 * R
            if kind == "harmonic":
                U = R0 * rho ** (l - 1)
                dU = (l - 1) * rho ** (l - 2) if l > 1 else 0 * R
                return U, dU, U / l, dU / l
            if kind == "radial":
                return R0 * rho ** (l + 1), (l + 1) * rho ** l, 0 * R, 0 * R
            raise ParameterError(f"stability: initial = {kind!r} is not known; allowed: "
                                 "'harmonic', 'radial'")

        U, dU, V, dV = w_of(self.Rq)
        R = self.Rq
        E = np.zeros(R.shape + (5, 4))
        E[..., _RR, 0] = dU
        E[..., _RT, 1] = (U - V) / R
        E[..., _TR, 1] = dV
        E[..., _TT, 0] = U / R
        E[..., _TT, 2] = V / R
        E[..., _PP, 0] = U / R
        E[..., _PP, 3] = V / R
        Un, _, Vn, _ = w_of(self.nodes)
        return E, np.concatenate([Un, Vn])


def stability(solution, l=(2, 3, 4), *, t_end: float | None = None, dt: float = 0.02,
              N: int = 32, grading: float = 1.5, initial: str = "harmonic",
              output_interval: float = 0.1) -> StabilityResult:
    r"""Linear growth of imposed Legendre modes :math:`P_\ell` of the growing sphere.

    Parameters
    ----------
    solution : Solution
        The radially symmetric base state: a free-growth run of the radial solver
        (compressible or incompressible model) with the paper's growth law, saved
        densely (e.g. ``output_interval`` = 0.05 day: the base is interpolated
        linearly in time).
    l : int or sequence of int
        The modes (ℓ ≥ 0).
    t_end : float, optional
        End time [day] (default: the solution's last time).
    dt : float
        Time step [day] of the perturbation (Heun / BDF2).
    N : int
        Number of quadratic elements in the material radius (graded towards the rim by
        R = R0(1 − (1 − s)^grading)).
    initial : {"harmonic", "radial"}
        The labelling of the initial perturbation (see the module docstring; the
        result does not depend on it, up to the discretisation).
    output_interval : float
        Interval [day] of the recorded amplitudes.

    Returns
    -------
    StabilityResult
    """
    from ..model.growth import growth_law, tumour_array
    from ..model.growth.paper import paper_rates
    from ..model.loads import Free, Pressure

    if getattr(solution, "model", None) not in ("compressible", "incompressible"):
        raise ParameterError("stability: the base solution must be a spheroid.Solution "
                             "of the compressible or the incompressible model")
    if isinstance(solution.load, Pressure):
        pressure = float(solution.load.P_ext)
    elif isinstance(solution.load, Free):
        pressure = 0.0
    else:
        raise ParameterError(f"stability: free growth and a uniform pressure are "
                             f"linearised, not the solution's load {solution.load!r}")
    law = growth_law(solution.growth)
    if law.rates is not paper_rates:
        raise ParameterError(f"stability: only the paper's growth law is linearised, not "
                             f"{solution.growth!r}")
    ls = [int(l)] if np.ndim(l) == 0 else [int(v) for v in l]
    if any(v < 0 for v in ls):
        raise ParameterError(f"stability: l must be >= 0, got {ls}")
    if not (isinstance(N, int) and N >= 2):
        raise ParameterError(f"stability: N (radial elements) must be an int >= 2, got {N!r}")
    if not (dt > 0):
        raise ParameterError(f"stability: dt must be > 0, got {dt!r}")
    base = radial_base(solution)
    gap = float(np.max(np.diff(base.t))) if len(base.t) > 1 else math.inf
    if gap > MAX_BASE_INTERVAL:
        raise ParameterError(
            f"stability: the base solution is saved every {gap:g} day at most; it is "
            f"interpolated linearly in time, so save it at least every "
            f"{MAX_BASE_INTERVAL:g} day (simulate(..., output_interval=0.05))")
    t_end = float(base.t[-1] if t_end is None else t_end)
    if not (0 < t_end <= base.t[-1] + 1e-12):
        raise ParameterError(f"stability: t_end = {t_end} must be in (0, "
                             f"{base.t[-1]:g}] (the solution's time span)")
    theta = law.theta(solution.growth_parameters or None)
    tumour = tumour_array(solution.parameters)
    n_steps = max(1, round(t_end / dt))
    dt = t_end / n_steps
    every = max(1, round(output_interval / dt))
    times = [0.0]
    amps = {}
    fields = {}
    for ll in ls:
        pb = _Problem(base, solution.parameters, ll, N, grading, law, theta, tumour,
                      pressure=pressure)
        E, _ = pb.initial_growth(initial)
        C = np.zeros(pb.nn)
        co = pb.coefficients(0.0)
        u, dF = pb.mechanics(co, E)
        rec = [u[pb.nn - 1]]
        tt = [0.0]
        C_prev = None
        for k in range(n_steps):
            t1 = (k + 1) * dt
            r0 = pb.rates(co, E, dF, C)
            Es = E + dt * r0
            co1 = pb.coefficients(t1)
            us, dFs = pb.mechanics(co1, Es)
            Cs = pb.nutrient_step(co1, Es, dFs, C, dt)
            r1 = pb.rates(co1, Es, dFs, Cs)
            E = E + 0.5 * dt * (r0 + r1)
            u, dF = pb.mechanics(co1, E)
            C, C_prev = pb.nutrient_step(co1, E, dF, C, dt, C_prev), C
            co = co1
            if (k + 1) % every == 0 or k + 1 == n_steps:
                rec.append(u[pb.nn - 1])
                tt.append(t1)
        amps[ll] = np.array(rec)
        times = tt
        fields[ll] = {"R": pb.nodes.copy(), "U": u[:pb.nn].copy(),
                      "V": u[pb.nn:2 * pb.nn].copy(), "C": C.copy()}
        if pb.inc:
            fields[ll]["Pi"] = u[2 * pb.nn:].copy()
    t = np.array(times)
    Rb = np.array([base.at(tk, np.array([base.R0]))["R"] for tk in t])
    return StabilityResult(t=t, R=Rb, amplitude=amps, fields=fields)
