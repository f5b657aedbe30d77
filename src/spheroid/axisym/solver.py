r"""Axisymmetric (r, z) finite-element solver of the growth-elasticity framework.

Lagrangian formulation on the initial configuration (quarter section r ≥ 0, z ≥ 0 of
the body; axis and mirror plane are symmetry boundaries), compressible model:

* **Kinematics.** Displacement u = (u_r, u_z) in quadratic (P2) triangles
  (:mod:`scikit-fem <skfem>`); :math:`\mathbf F = \mathbf I + \nabla_X\mathbf u` with
  the hoop stretch :math:`F_{\theta\theta} = 1 + u_r/R`; the growth tensor
  :math:`\mathbf F_g` is stored at every quadrature point (components rr, rz, zr, zz,
  θθ), :math:`\mathbf F_e = \mathbf F\mathbf F_g^{-1}`.
* **Equilibrium** (paper Eq. ``eq:mech_equil``), quasi-static, by Newton's method with
  the consistent tangent of :mod:`.material`:
  :math:`\int J_g\mathbf P_e\mathbf F_g^{-T}:\nabla_X\delta\mathbf u\,2\pi R\,dA
  = \delta W_{ext}`.
* **Loads.** Free; a follower pressure :math:`-P\mathbf n` on the current surface;
  a gel (a surrounding neo-Hookean domain of shear modulus :math:`c_H` and bulk
  modulus ``gel_K``·c_H, stress-free at t = 0, traction-free far boundary); optional
  rigid frictionless plates at :math:`z = \pm z_w` (penalty contact).
* **Nutrient** (paper Eq. ``eq:c_evol``) on the current configuration, pulled back:
  material time derivative, backward Euler, c = 1 on the tumour surface,
  :math:`\int J_g[(c - c^n)/\Delta t + (\gamma_c + \gamma)c]\phi
  + D J_g\,\mathbf C^{-1}\nabla_X c\cdot\nabla_X\phi = 0` (ρJ = J_g).
* **Growth** (paper Eqs. ``eq:Fg_evol``, ``eq:Gamma_decomp``, ``eq:gamma_D``):
  :math:`\dot{\mathbf F}_g = \tilde{\boldsymbol\Gamma}\mathbf F_g`,
  :math:`\tilde{\boldsymbol\Gamma} = \tfrac13\gamma\mathbf I
  + \beta\,\mathrm{dev}(\mathbf F_e^T\mathbf F_e)` for the paper's law, γ from the
  growth-law interface (:func:`spheroid.model.growth.growth_law`); any other registered law
  gives γ and its (Γ_D,rr, Γ_D,θθ) at the principal radial state and is applied in that
  principal frame (:meth:`AxisymmetricModel.growth_rates`); updated by exact
  exponentials of the rate.

One step (:meth:`AxisymmetricModel.step`): Heun predictor–corrector for F_g with BDF2
for the nutrient (second order), or the first-order explicit update.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..core.errors import ParameterError, SolverError
from ..model.constitutive import (
    normal_stress_average,
    sigma_rr_compressible,
    sigma_rr_incompressible,
    sigma_tt_compressible,
    sigma_tt_incompressible,
)
from ..model.loads import Free, Gel, Pressure
from ..model.parameters import Parameters
from . import material as mat
from .mesh import SectionMesh, section_mesh

__all__ = ["AxisymmetricModel", "AxisymmetricResult", "equivalent_radial_stretches",
           "paper_law_inputs"]


def equivalent_radial_stretches(J, I1, hoop_sq):
    r"""Radial stretches :math:`(f_{er}, f_{e\theta})` with the same invariants
    :math:`J_e = f_{er}f_{e\theta}^2` and :math:`I_1 = f_{er}^2 + 2f_{e\theta}^2`.

    :math:`s = f_{e\theta}^2` solves :math:`2s^3 - I_1 s^2 + J_e^2 = 0` (two positive
    roots, on either side of :math:`I_1/3`); the root on the side of the actual hoop
    stretch squared ``hoop_sq`` is taken, so that in radial symmetry the true stretches
    are returned. Used to evaluate a growth law (whose interface is written in the radial
    stretches) at a general axisymmetric state; exact for laws that depend on the state
    only through the invariants (the paper's law).
    """
    J = np.asarray(J, dtype=float)
    I1 = np.asarray(I1, dtype=float)
    # depressed cubic y^3 + p y + q = 0 with s = y + I1/6
    p = -I1 * I1 / 12.0
    q = -I1 ** 3 / 108.0 + 0.5 * J * J
    m = 2.0 * np.sqrt(-p / 3.0)
    arg = np.clip(3.0 * q / (p * m), -1.0, 1.0)
    th = np.arccos(arg) / 3.0
    s_big = m * np.cos(th) + I1 / 6.0
    s_mid = m * np.cos(th - 2.0 * math.pi / 3.0) + I1 / 6.0
    s = np.where(hoop_sq >= I1 / 3.0, s_big, s_mid)
    fe_t = np.sqrt(s)
    return J / s, fe_t


def paper_law_inputs(Fe, J, I1, beta, *, K=None, p=None):
    r"""The state the paper's growth law sees at general axisymmetric points, and its
    rearrangement rate: ``(fe_r, fe_theta, sigma_rr, sigma_tt, sigma_N, Gamma_D)``.

    The stretches are the equivalent radial ones (same :math:`J_e` and :math:`I_1`,
    :func:`equivalent_radial_stretches`; exact for this law, whose γ depends on the state
    only through :math:`(c, J_e, I_1)`), the stresses those of
    :mod:`spheroid.model.constitutive` (compressible with bulk modulus ``K``, or incompressible
    with the pressure ``p``), and :math:`\tilde\Gamma_D = \beta\,\mathrm{dev}\,\mathbf C_e`
    (:func:`.material.rearrangement_tensor`)."""
    fe_r, fe_t = equivalent_radial_stretches(J, I1, Fe[..., 2, 2] ** 2)
    if p is not None:
        s_rr = sigma_rr_incompressible(fe_r, p)
        s_tt = sigma_tt_incompressible(fe_t, p)
    else:
        s_rr = sigma_rr_compressible(fe_r, fe_t, K)
        s_tt = sigma_tt_compressible(fe_r, fe_t, K)
    return (fe_r, fe_t, s_rr, s_tt, normal_stress_average(s_rr, s_tt),
            mat.rearrangement_tensor(Fe, beta))


class SparsityPattern:
    """The CSR structure of a matrix assembled from element matrices, computed once.

    ``dofs`` (n_local, n_elements) are the global indices of each element's basis
    functions; :meth:`assemble` sums element matrices ``(n_elements, n_local,
    n_local)`` into a CSR matrix on that fixed structure (one ``bincount``; no COO
    sorting per assembly). Several groups of elements (cells, boundary facets) can share
    one pattern: pass their dof arrays side by side and their element matrices stacked
    in the same order.
    """

    def __init__(self, dofs: np.ndarray, n: int):
        nl, ne = dofs.shape
        rows = np.broadcast_to(dofs.T[:, :, None], (ne, nl, nl)).ravel()
        cols = np.broadcast_to(dofs.T[:, None, :], (ne, nl, nl)).ravel()
        # entries of excluded dofs (index < 0, e.g. Dirichlet ones) are dropped
        keep = (rows >= 0) & (cols >= 0)
        self._keep = None if keep.all() else keep
        key, self._slot = np.unique(rows[keep].astype(np.int64) * n + cols[keep],
                                    return_inverse=True)
        r = key // n
        self.indices = (key % n).astype(np.int32)
        self.indptr = np.searchsorted(r, np.arange(n + 1)).astype(np.int32)
        self.n = n
        self.nnz = key.size

    def symmetric_band(self):
        """Prepare :meth:`solve_spd`: a reverse Cuthill–McKee numbering of the pattern
        and the place of each upper-triangle entry in LAPACK's banded storage."""
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        S = sp.csr_matrix((np.ones(self.nnz), self.indices, self.indptr),
                          shape=(self.n, self.n))
        perm = reverse_cuthill_mckee(S, symmetric_mode=True)
        where = np.empty(self.n, dtype=np.int64)
        where[perm] = np.arange(self.n)
        r = where[np.repeat(np.arange(self.n), np.diff(self.indptr))]
        c = where[self.indices]
        up = r <= c
        self._band_u = int(np.max(c[up] - r[up]))
        self._band_entries = np.nonzero(up)[0]
        self._band_pos = ((self._band_u + r[up] - c[up]) * self.n + c[up])
        self._perm = perm
        return self

    def solve_spd(self, Ke: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Solve A x = b for the assembled symmetric positive definite A by banded
        Cholesky (LAPACK pbsv) in the numbering of :meth:`symmetric_band`."""
        from scipy.linalg import solveh_banded

        w = Ke.ravel() if self._keep is None else Ke.ravel()[self._keep]
        data = np.bincount(self._slot, weights=w, minlength=self.nnz)
        ab = np.zeros((self._band_u + 1) * self.n)
        ab[self._band_pos] = data[self._band_entries]
        x = np.empty(self.n)
        x[self._perm] = solveh_banded(ab.reshape(self._band_u + 1, self.n), b[self._perm],
                                      check_finite=False)
        return x

    def assemble(self, Ke: np.ndarray) -> sp.csr_matrix:
        w = Ke.ravel() if self._keep is None else Ke.ravel()[self._keep]
        data = np.bincount(self._slot, weights=w, minlength=self.nnz)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


@dataclass
class AxisymmetricResult:
    """Saved output of an axisymmetric run.

    ``t`` [day], ``R`` volume-equivalent radius (3V/4π)^{1/3} [µm], ``extent_r`` and
    ``extent_z`` the surface's largest r and z [µm] (semi-axes of an ellipsoid),
    ``snapshots`` the nodal fields at each saved time (see
    :meth:`AxisymmetricModel.snapshot`), ``stats`` step counts and timings.
    """

    t: np.ndarray
    R: np.ndarray
    extent_r: np.ndarray
    extent_z: np.ndarray
    snapshots: list
    status: str = "success"
    message: str = ""
    stats: dict = field(default_factory=dict)

    @property
    def aspect_ratio(self) -> np.ndarray:
        """extent_z / extent_r (1 for a sphere, < 1 oblate, > 1 prolate)."""
        return self.extent_z / self.extent_r


class AxisymmetricModel:
    """The axisymmetric compressible growth model on a quarter-section mesh.

    Parameters
    ----------
    parameters : Parameters
        Tumour parameters; ``K`` (bulk modulus, units of μ) is required.
    load : Free, Pressure or Gel
        A gel is meshed (``gel_extent``, ``gel_K``) and stress-free at t = 0.
    a, c : float
        Initial semi-axes along r and z [µm] (a = c: sphere).
    h : float, optional
        Mesh size [µm] (default max(a, c)/8).
    h_surface : float, optional
        Mesh size at the surface [µm] (≤ h; default h), graded inward by 1.2 per ring.
    gel_extent : float
        Outer boundary of the gel domain in units of the tumour size (default 30). The
        radial model's gel is unbounded; a traction-free boundary at B softens the gel
        by a relative amount ~ (λ³ − 1)(R0/B)³ (λ = R/R0), which grows as the tumour
        grows: at B = 10 R0 the gel sphere drifted 2.3e-3 from the radial solver by
        day 10, at B = 30 R0 6.5e-5 (docs/axisymmetric.md).
    gel_K : float
        Gel bulk modulus in units of its shear modulus c_H (default 100, Poisson ratio
        0.495: nearly incompressible like the analytic gel of the radial model; larger
        values lock the quadratic triangles — see docs/axisymmetric.md).
    wall_z : float, optional
        Rigid frictionless plates at z = ±wall_z [µm] (penalty contact).
    growth : str or GrowthLaw
        Growth law (:func:`spheroid.model.growth.growth_law`; default the paper's). Any law that
        applies to the compressible model; see :meth:`growth_rates` for how its
        radial-symmetry interface is evaluated at a general (r, z) state.
    growth_parameters : mapping, optional
        The law's own parameters (defaults for those omitted), as ``[growth]`` gives them.
    scheme : {"heun", "euler"}
        Time integration of growth and nutrient (see :meth:`step`).
    newton_tol : float
        Newton's method stops when the correction is below newton_tol × max(a, c) in
        every component (default 1e-5: R changes by 6e-7 against 1e-6, 20 % fewer
        residual evaluations).
    max_newton : int
        Iterations per equilibrium solve before the step is reported as failed.
    refactor_ratio : float
        The tangent's factorisation is reused across iterations and steps until an
        iteration contracts the correction by less than this factor (default 0.25).
    mode : (l, eps), optional
        An imposed Legendre mode of the initial shape (see
        :func:`~spheroid.axisym.mesh.section_mesh`; odd l need ``half``);
        :meth:`surface_modes` measures it.
    half : bool
        Solve on the half section −c ≤ z ≤ c instead of the quarter (no mirror plane,
        so odd modes are admitted; twice the elements). The rigid translation along z is
        removed by holding the centre's u_z = 0. Not with plates.
    kappa : float
        Incompressible model only: stabilisation of the mixed formulation [μ]. The
        constraint det F = J_g holds only against the P1 pressures, so J_e may vary
        inside elements, and with growth evaluated pointwise that variation grows
        (|J_e − 1| reached 0.9 by day 5 at h = 10 µm, then a breakdown). The stress
        and the growth law see the pressure p − κ(J_e − 1) (a bulk term κ/2 (J_e − 1)²
        on top of the exact constraint of the P1 averages): it vanishes as J_e → 1,
        and gives the local feedback of the compressible model (γ rises where the
        tissue is dilated) at the rate ηcκ. Default 10.
    """

    def __init__(self, parameters: Parameters, load, a: float, c: float, *,
                 h: float | None = None, h_surface: float | None = None,
                 gel_extent: float = 30.0, gel_K: float = 100.0,
                 wall_z: float | None = None, wall_penalty: float = 100.0,
                 growth="paper", growth_parameters=None, scheme: str = "heun",
                 newton_tol: float = 1e-5, max_newton: int = 25,
                 refactor_ratio: float = 0.25, mode: tuple[int, float] | None = None,
                 kappa: float = 10.0, half: bool = False):
        from skfem import Basis, ElementTriP2, ElementVector, FacetBasis

        from ..model.growth import growth_law, tumour_array

        if not isinstance(parameters, Parameters):
            raise ParameterError("'parameters' must be a spheroid.Parameters")
        # K given: the compressible model; K None: the incompressible one (mixed
        # displacement-pressure, Taylor-Hood P2-P1 on the tumour)
        self.incompressible = parameters.K is None
        if not isinstance(load, (Free, Pressure, Gel)):
            raise ParameterError(f"axisymmetric solver: load {load!r} is not supported; "
                                 "allowed: Free, Pressure, Gel (no load protocols)")
        if isinstance(load, Gel) and load.R_ref is not None:
            raise ParameterError("axisymmetric solver: the gel is stress-free at t = 0; "
                                 f"R_ref = {load.R_ref} is not supported (leave it unset)")
        from ..model.growth.paper import paper_rates

        law = growth_law(growth)
        law.require_model("incompressible" if self.incompressible else "compressible")
        self.law = law
        self.theta = law.theta(growth_parameters)
        # the paper's own law keeps its tensor rearrangement beta dev(C_e); every other
        # law is evaluated in the principal frame (material.principal_radial_state)
        self._paper_tensor = law.rates is paper_rates
        self.tumour = tumour_array(parameters)
        self.p = parameters
        self.load = load
        self.semi_a, self.semi_c = float(a), float(c)
        L = max(self.semi_a, self.semi_c)
        self.h = float(h) if h is not None else L / 8.0
        self.gel = isinstance(load, Gel)
        self.sm: SectionMesh = section_mesh(self.semi_a, self.semi_c, self.h,
                                            h_surface=h_surface,
                                            gel_extent=gel_extent if self.gel else None,
                                            mode=mode, half=half)
        mesh = self.sm.mesh
        self.mesh = mesh
        self.newton_tol = newton_tol
        self.kappa = float(kappa)
        self.max_newton = max_newton
        self.refactor_ratio = float(refactor_ratio)
        self.L = L

        # --- mechanics
        self.ev = ElementVector(ElementTriP2())
        bu = Basis(mesh, self.ev, intorder=4)
        self.bu = bu
        X = bu.global_coordinates().view(np.ndarray)
        self.Xr = X[0]
        nb = bu.Nbfun
        nel, nq = bu.dx.shape
        B = np.zeros((nel, nq, 5, nb))
        for i in range(nb):
            f = bu.basis[i][0]
            B[:, :, 0, i] = f.grad[0, 0]
            B[:, :, 1, i] = f.grad[0, 1]
            B[:, :, 2, i] = f.grad[1, 0]
            B[:, :, 3, i] = f.grad[1, 1]
            B[:, :, 4, i] = np.asarray(f)[0] / self.Xr
        self.B = B
        # the same operator as one sparse matrix: u -> the five components of grad u
        # (and u_r/R) at every quadrature point, rows (element, point, component)
        rows = np.arange(nel * nq * 5).reshape(nel, nq, 5)
        self._Bop = sp.csr_matrix(
            (B.ravel(), (np.broadcast_to(rows[..., None], B.shape).ravel(),
                         np.broadcast_to(bu.element_dofs.T[:, None, None, :], B.shape).ravel())),
            shape=(nel * nq * 5, bu.N))
        self._BopT = self._Bop.T.tocsr()
        self._Bt = np.ascontiguousarray(B.transpose(0, 3, 1, 2).reshape(nel, nb, nq * 5))
        self.w = bu.dx * self.Xr
        self.edofs = bu.element_dofs
        self.ndof = bu.N
        self.tumour_el = np.sort(self.sm.tumour_elements)
        mu = np.ones(nel)
        K = np.full(nel, 0.0 if self.incompressible else float(parameters.K))
        if self.gel:
            gel_el = self.sm.gel_elements
            mu[gel_el] = load.c_H
            K[gel_el] = gel_K * load.c_H
        self.mu = np.repeat(mu[:, None], nq, axis=1)
        self.Kb = np.repeat(K[:, None], nq, axis=1)
        self.Fg = np.broadcast_to(np.eye(3), (nel, nq, 3, 3)).copy()
        self.half = bool(half)
        if self.half and wall_z is not None:
            raise ParameterError("axisymmetric solver: plates (wall_z) need the quarter "
                                 "section (half=False)")
        fixed = [bu.get_dofs("axis").all("u^1"), bu.get_dofs("equator").all("u^2")]
        if self.half:      # no mirror plane: hold the centre against translation along z
            centre = int(np.argmin(np.hypot(mesh.p[0], mesh.p[1])))
            fixed.append(np.array([bu.nodal_dofs[1, centre]]))
        self.fixed = np.unique(np.concatenate(fixed))
        self.free = np.setdiff1d(np.arange(self.ndof), self.fixed)
        self.u = np.zeros(self.ndof)
        # incompressible tumour: pressure p (P1 on the tumour's vertices), sigma = B_e - pI
        self.npres = 0
        self.pres = np.zeros(0)
        if self.incompressible:
            from skfem import ElementTriP1

            bp = Basis(mesh, ElementTriP1(), intorder=4, elements=self.tumour_el)
            used, local = np.unique(bp.element_dofs, return_inverse=True)
            self._pdofs = local.reshape(bp.element_dofs.shape)            # (3, ne_t)
            self._phip = np.stack([np.asarray(bp.basis[i][0]) for i in range(3)],
                                  axis=-1)                                  # (ne_t, nq, 3)
            self._pvertices = used
            self.npres = used.size
            self.pres = np.ones(self.npres)      # p = mu at rest (sigma = B_e - p I = 0)
        self._free_z = np.concatenate([self.free, self.ndof + np.arange(self.npres)])
        self._t = 0.0
        self._u_prev = None
        self._dt_prev = None
        self._c_prev = None
        self._c_prev_dt = None
        if scheme not in ("heun", "euler"):
            raise ParameterError(f"'scheme' = {scheme!r} is unknown; allowed: 'heun' "
                                 "(second order), 'euler' (first order)")
        self.scheme = scheme
        self.P_ext = float(load.P_ext) if isinstance(load, Pressure) else 0.0
        self.fb = None
        if self.P_ext != 0.0 or wall_z is not None:
            self.fb = FacetBasis(mesh, self.ev, facets=mesh.boundaries["surface"], intorder=4)
        # one CSR structure for the cells and the loaded surface facets
        dofs = self.edofs if self.fb is None else np.hstack([self.edofs,
                                                             self.fb.element_dofs])
        self._pattern = SparsityPattern(dofs, self.ndof)
        self.wall_z = None if wall_z is None else float(wall_z)
        # penalty relative to the tissue's stiffness (incompressible: as for K = 10 mu)
        K_ref = 10.0 if self.incompressible else parameters.K
        self.wall_k = wall_penalty * (K_ref + 1.0) / self.h
        if self.wall_z is not None and self.wall_z <= 0:
            raise ParameterError(f"'wall_z' must be > 0 (um), got {wall_z!r}")

        # --- nutrient (scalar P2 on the tumour elements)
        bc = Basis(mesh, ElementTriP2(), intorder=4, elements=self.tumour_el)
        self.bc = bc
        assert np.array_equal(bc.tind, self.tumour_el)
        nbc = bc.Nbfun
        self.phi = np.stack([np.asarray(bc.basis[i][0]) for i in range(nbc)], axis=-1)  # (ne,nq,nb)
        self.dphi = np.stack([np.moveaxis(bc.basis[i][0].grad, 0, -1) for i in range(nbc)],
                             axis=-1)  # (ne, nq, 2, nb)
        self.wc = bc.dx * self.Xr[self.tumour_el]
        self.cdofs = bc.element_dofs
        used = np.unique(self.cdofs)
        surf = bc.get_dofs("surface").all()
        self.c_free = np.setdiff1d(used, surf)
        self.c = np.ones(bc.N)
        # the system for the free nutrient dofs only (c = 1 on the surface moves to the
        # right-hand side)
        index = np.full(bc.N, -1)
        index[self.c_free] = np.arange(self.c_free.size)
        self._c_index = index[self.cdofs]                      # (nb, ne)
        self._c_fixed = (self._c_index < 0).T.astype(float)    # (ne, nb)
        self._cpattern = SparsityPattern(self._c_index, self.c_free.size).symmetric_band()
        self._phiT = np.ascontiguousarray(self.phi.transpose(0, 2, 1))     # (ne, nb, nq)
        ne_c, nq_c, _, _ = self.dphi.shape
        self._dphi_flat = np.ascontiguousarray(self.dphi.reshape(ne_c, nq_c * 2, nbc))
        self.gamma = np.zeros(self.wc.shape)
        self._lu = None
        self._xq = None
        self._fg_fixed = None
        # the solver's state (u, F_g) changes only in solve_equilibrium, the growth
        # update and a retry's restore, which bump this counter; the local state derived
        # from it is computed once per state (tumour_state, the paper law's stresses)
        self._version = 0
        self._cache = {}
        self.stats = {"newton_iterations": 0, "factorizations": 0, "residuals": 0,
                      "t_mech": 0.0, "t_residual": 0.0, "t_tangent": 0.0, "t_solve": 0.0,
                      "t_nutrient": 0.0, "t_growth": 0.0, "steps": 0, "retries": 0}

    def __getstate__(self):
        # the LU factorisation (SuperLU) cannot be copied or pickled: a copy refactorises
        state = self.__dict__.copy()
        state["_lu"] = None
        return state

    # ------------------------------------------------------------------ kinematics
    def deformation_gradient(self, u: np.ndarray | None = None) -> np.ndarray:
        """F at the quadrature points, shape (nel, nq, 3, 3)."""
        F5 = self._F5(self.u if u is None else u)
        F = np.zeros(F5.shape[:2] + (3, 3))
        for k, (i, j) in enumerate(mat.COMPONENTS):
            F[..., i, j] = F5[..., k]
        return F

    _EYE5 = np.array([1.0, 0.0, 0.0, 1.0, 1.0])

    def _F5(self, u: np.ndarray) -> np.ndarray:
        """The components (:data:`.material.COMPONENTS`) of F, shape (nel, nq, 5)."""
        return (self._Bop @ u).reshape(self.w.shape + (5,)) + self._EYE5

    @staticmethod
    def _fg_inverse(Fg):
        """Components of F_g^{-1} and det F_g."""
        Fg5 = mat.block_components(Fg)
        d2 = Fg5[..., 0] * Fg5[..., 3] - Fg5[..., 1] * Fg5[..., 2]
        Fgi5 = np.stack([Fg5[..., 3] / d2, -Fg5[..., 1] / d2, -Fg5[..., 2] / d2,
                         Fg5[..., 0] / d2, 1.0 / Fg5[..., 4]], axis=-1)
        return Fgi5, d2 * Fg5[..., 4]

    def _piola5(self, F5: np.ndarray) -> np.ndarray:
        # F_g is fixed during one equilibrium solve: its inverse is computed once there
        Fgi5, Jg = self._fg_fixed if self._fg_fixed is not None else \
            self._fg_inverse(self.Fg)
        return mat.piola_components(F5, Fgi5, Jg, self.mu, self.Kb)

    def residual(self, u: np.ndarray, with_tangent: bool = True, F5=None):
        r"""Residual (internal minus external virtual work) and, optionally, its
        Jacobian (CSR) at ``u`` (``F5``: :meth:`_F5` of the displacement if known).

        Incompressible model: ``u`` is the displacement followed by the pressure
        (length ndof + npres) and the residual gains the constraint rows
        :math:`-\int(\det\mathbf F - J_g)\,q\,R\,dA` (Taylor–Hood P2–P1; the
        Jacobian is symmetric, with the blocks −∫ cof F : ∇δu q R dA)."""
        z, u = u, u[:self.ndof]
        F5 = self._F5(u) if F5 is None else F5
        Pk = self._piola5(F5)
        if self.incompressible:
            te = self.tumour_el
            pq = np.einsum("eqa,ae->eq", self._phip, z[self.ndof:][self._pdofs])
            Fgi5, Jg = self._fg_fixed if self._fg_fixed is not None else \
                self._fg_inverse(self.Fg)
            Ft = F5[te]
            detF = (Ft[..., 0] * Ft[..., 3] - Ft[..., 1] * Ft[..., 2]) * Ft[..., 4]
            # stabilisation: the stress sees p - kappa (J_e - 1) (see ``kappa``)
            p_eff = pq - self.kappa * (detF / Jg[te] - 1.0)
            out = mat.piola_incompressible(Ft, Fgi5[te], Jg[te], self.mu[te], p_eff,
                                           with_tangent)
            if with_tangent:
                Pk[te], A_inc, cof = out
                A_inc = A_inc + (self.kappa / Jg[te])[..., None, None] * (
                    cof[..., :, None] * cof[..., None, :])
            else:
                Pk[te] = out
                cof = mat.cofactor_components(Ft)[0]
            wt = self.w[te]
            rp = -np.einsum("eqa,eq->ae", self._phip, (detF - Jg[te]) * wt)
            res_p = np.bincount(self._pdofs.ravel(), weights=rp.ravel(),
                                minlength=self.npres)
        res = self._BopT @ (Pk * self.w[..., None]).ravel()
        Kmat = None
        if with_tangent:
            A = mat.tangent(self.deformation_gradient(u), self.Fg, self.mu, self.Kb)
            if self.incompressible:
                A[te] = A_inc
            ne, nq, _, nb = self.B.shape
            AB = np.matmul(A * self.w[..., None, None], self.B).reshape(ne, nq * 5, nb)
            Ke = np.matmul(self._Bt, AB)
        if self.fb is not None:
            r2, K2 = self._surface_terms(u, with_tangent)
            res = res + r2
            if with_tangent:
                Ke = np.concatenate([Ke, K2])
        if with_tangent:
            Kmat = self._pattern.assemble(Ke)
        if self.incompressible:
            res = np.concatenate([res, res_p])
            if with_tangent:
                Kup_e = -np.einsum("eqk,eqka,eqb->eab", cof * wt[..., None], self.B[te],
                                   self._phip)                  # (ne_t, nb_u, 3)
                rows = np.broadcast_to(self.edofs[:, te].T[:, :, None], Kup_e.shape)
                cols = np.broadcast_to(self._pdofs.T[:, None, :], Kup_e.shape)
                Kup = sp.csr_matrix((Kup_e.ravel(), (rows.ravel(), cols.ravel())),
                                    shape=(self.ndof, self.npres))
                Kmat = sp.bmat([[Kmat, Kup], [Kup.T, None]], format="csr")
        return res, Kmat

    def _surface_terms(self, u, with_tangent):
        """Follower pressure −P n on the current surface and wall-contact penalty."""
        fb = self.fb
        nb = fb.Nbfun
        ul = u[fb.element_dofs]  # (nb, nf)
        val = np.stack([np.asarray(fb.basis[i][0]) for i in range(nb)])       # (nb, 2, nf, nq)
        grd = np.stack([fb.basis[i][0].grad for i in range(nb)])        # (nb, 2, 2, nf, nq)
        U = np.einsum("anfq,af->nfq", val, ul)
        G = np.einsum("aijfq,af->ijfq", grd, ul)
        N = np.asarray(fb.normals)
        X = fb.global_coordinates().view(np.ndarray)
        dx = fb.dx
        r_cur = X[0] + U[0]
        fe = np.zeros((nb, dx.shape[0]))
        Ke = np.zeros((dx.shape[0], nb, nb))
        if self.P_ext != 0.0:
            F00, F01, F10, F11 = 1 + G[0, 0], G[0, 1], G[1, 0], 1 + G[1, 1]
            cn0 = F11 * N[0] - F10 * N[1]
            cn1 = -F01 * N[0] + F00 * N[1]
            P = self.P_ext
            # residual += -f_ext = +P ∫ (cof F N)·φ r
            fe += P * np.einsum("afq,fq->af", val[:, 0] * cn0 + val[:, 1] * cn1, r_cur * dx)
            if with_tangent:
                # d(cof F N) for phi_b: cof(grad phi_b) N
                gb = grd  # (nb, 2, 2, nf, nq)
                dcn0 = gb[:, 1, 1] * N[0] - gb[:, 1, 0] * N[1]
                dcn1 = -gb[:, 0, 1] * N[0] + gb[:, 0, 0] * N[1]
                Ke += P * (np.einsum("afq,bfq,fq->fab", val[:, 0], dcn0, r_cur * dx)
                           + np.einsum("afq,bfq,fq->fab", val[:, 1], dcn1, r_cur * dx)
                           + np.einsum("afq,bfq,fq->fab", val[:, 0] * cn0 + val[:, 1] * cn1,
                                       val[:, 0], dx))
        if self.wall_z is not None:
            gap = X[1] + U[1] - self.wall_z
            act = gap > 0
            pen = self.wall_k * np.where(act, gap, 0.0)
            fe += np.einsum("afq,fq->af", val[:, 1], pen * X[0] * dx)
            if with_tangent:
                Ke += self.wall_k * np.einsum("afq,bfq,fq->fab", val[:, 1], val[:, 1],
                                              np.where(act, 1.0, 0.0) * X[0] * dx)
        res = np.bincount(fb.element_dofs.ravel(), weights=fe.ravel(), minlength=self.ndof)
        return res, (Ke if with_tangent else None)

    def wall_force(self) -> float:
        """Total force of the plate z = wall_z on the body (≥ 0, pushing down) [μ µm²]."""
        if self.wall_z is None:
            return 0.0
        fb = self.fb
        nb = fb.Nbfun
        ul = self.u[fb.element_dofs]
        val = np.stack([np.asarray(fb.basis[i][0]) for i in range(nb)])
        U = np.einsum("anfq,af->nfq", val, ul)
        X = fb.global_coordinates().view(np.ndarray)
        gap = X[1] + U[1] - self.wall_z
        return float(2 * math.pi * np.sum(self.wall_k * np.maximum(gap, 0) * X[0] * fb.dx))

    def _factorize(self, u: np.ndarray) -> None:
        """LU factorisation of the tangent's free block at ``u`` (kept and reused by
        :meth:`solve_equilibrium` while Newton's iterations contract fast)."""
        t0 = time.perf_counter()
        res, Kmat = self.residual(u)
        t1 = time.perf_counter()
        Kff = Kmat[self._free_z][:, self._free_z].tocsc()
        if not np.all(np.isfinite(Kff.data)):
            self._breakdown("the tangent stiffness is not finite (a degenerate element)",
                            self._t)
        try:
            self._lu = splu(Kff)
        except RuntimeError as exc:          # SuperLU: "Factor is exactly singular"
            self._breakdown(f"the tangent stiffness cannot be factorised ({exc})", self._t)
        self.stats["t_tangent"] += t1 - t0
        self.stats["t_solve"] += time.perf_counter() - t1
        self.stats["factorizations"] += 1

    def _free_residual(self, u: np.ndarray) -> np.ndarray | None:
        """The residual's free components at ``u``, or None where an element is
        inverted (det F ≤ 0 at a quadrature point)."""
        t0 = time.perf_counter()
        res = None
        with np.errstate(all="ignore"):      # a non-finite result is handled by the caller
            F5 = self._F5(u[:self.ndof])
            if np.all((F5[..., 0] * F5[..., 3] - F5[..., 1] * F5[..., 2]) * F5[..., 4] > 0):
                res = self.residual(u, with_tangent=False, F5=F5)[0][self._free_z]
        self.stats["t_residual"] += time.perf_counter() - t0
        self.stats["residuals"] += 1
        return res

    def solve_equilibrium(self, t: float = 0.0, guess: np.ndarray | None = None) -> int:
        r"""Newton's method for u with the current F_g; returns the iteration count.

        Each iteration solves with the LU factorisation of the consistent tangent
        (:meth:`residual`) taken at an earlier iterate, possibly of an earlier step
        (a chord / modified Newton step); the factorisation is renewed whenever an
        iteration contracts the correction by less than ``refactor_ratio`` or fails
        the line search. The line search halves the step until every element keeps
        det F > 0 and the residual norm decreases (Armijo, 1e-4); if it fails with a
        fresh factorisation, or after ``max_newton`` iterations, a
        :class:`~spheroid.core.errors.SolverError` says when and what to change (the time
        loop of :meth:`run` then retries the step with a smaller Δt). Converged when
        the correction is below ``newton_tol`` × L in every component.
        """
        t0 = time.perf_counter()
        self._fg_fixed = self._fg_inverse(self.Fg)
        try:
            return self._newton(t, guess, t0)
        finally:
            self._fg_fixed = None

    def _newton(self, t, guess, t0):
        u = np.concatenate([self.u if guess is None else guess, self.pres])
        free = self._free_z
        tol = self.newton_tol * self.L
        res = self._free_residual(u)
        if guess is not None and (res is None or not np.all(np.isfinite(res))):
            u = np.concatenate([self.u, self.pres])   # the extrapolated guess is unusable
            res = self._free_residual(u)
        if res is None or not np.all(np.isfinite(res)):
            self._breakdown("an element is inverted or the residual is not finite "
                            "at the first Newton iterate", t)
        fresh = False
        prev = math.inf                  # the previous correction (none yet)
        it = nonmonotone = 0
        du_max = math.inf
        while True:
            if self._lu is None:
                self._factorize(u)
                fresh = True
            ts = time.perf_counter()
            du = self._lu.solve(-res)
            self.stats["t_solve"] += time.perf_counter() - ts
            it += 1
            norm0 = np.linalg.norm(res)
            du_max = float(np.max(np.abs(du)))
            alpha, accepted, admissible = 1.0, False, None
            for _ in range(10):
                trial = u.copy()
                trial[free] += alpha * du
                r_trial = self._free_residual(trial)
                if r_trial is not None and np.all(np.isfinite(r_trial)):
                    if np.linalg.norm(r_trial) <= (1.0 - 1e-4 * alpha) * norm0 \
                            or alpha * du_max < tol:
                        accepted = True
                        break
                    if admissible is None:
                        admissible = (alpha, trial, r_trial)
                alpha *= 0.5
            if not accepted or (alpha < 1.0 and not fresh):
                if not fresh:
                    self._lu = None      # stale tangent: renew and redo this iteration
                    continue
                if admissible is None or nonmonotone >= 5:
                    self._breakdown(f"the line search failed (Newton iteration {it}, "
                                    f"|du| = {du_max:.3g} um)", t)
                # the residual norm is not smooth where the plate contact changes: take
                # the longest step that keeps every element valid (at most five times)
                alpha, trial, r_trial = admissible
                nonmonotone += 1
            u = trial
            res = r_trial
            step = alpha * du_max
            rho = step / prev if it > 1 else math.inf   # contraction of the iteration
            if step < tol or (rho < 0.5 and step * rho / (1.0 - rho) < 0.1 * tol):
                break
            if it >= self.max_newton:
                self._breakdown(f"Newton did not converge in {self.max_newton} iterations "
                                f"(last |du| = {step:.3g} um)", t)
            if step > self.refactor_ratio * prev:
                self._lu = None          # slow contraction: renew the tangent
            fresh = False
            prev = step
        self.u, self.pres = u[:self.ndof], u[self.ndof:]
        self._version += 1
        self.stats["newton_iterations"] += it
        self.stats["t_mech"] += time.perf_counter() - t0
        return it

    def _breakdown(self, what: str, t: float):
        raise SolverError(f"axisymmetric solver: {what} at t = {t:g} day; reduce [solver] "
                          "dt or refine [geometry] h")

    # ------------------------------------------------------------------ local state
    def _cached(self, key, compute):
        hit = self._cache.get(key)
        if hit is not None and hit[0] == self._version:
            return hit[1]
        value = compute()
        self._cache[key] = (self._version, value)
        return value

    def tumour_state(self):
        """F, F_e, J_e, I1 at the tumour quadrature points (ne, nq, ...), computed once
        per solver state (the arrays are shared: do not modify them)."""
        return self._cached("tumour_state", self._tumour_state)

    def _tumour_state(self):
        te = self.tumour_el
        F5 = self._F5(self.u)[te]
        Fgi5, _ = self._fg_inverse(self.Fg[te])
        f00, f01, f10, f11, f22 = (F5[..., i] for i in range(5))
        g00, g01, g10, g11, g22 = (Fgi5[..., i] for i in range(5))
        Fe5 = np.stack([f00 * g00 + f01 * g10, f00 * g01 + f01 * g11,
                        f10 * g00 + f11 * g10, f10 * g01 + f11 * g11, f22 * g22], axis=-1)
        F = np.zeros(F5.shape[:2] + (3, 3))
        Fe = np.zeros_like(F)
        for k, (i, j) in enumerate(mat.COMPONENTS):
            F[..., i, j] = F5[..., k]
            Fe[..., i, j] = Fe5[..., k]
        J = (Fe5[..., 0] * Fe5[..., 3] - Fe5[..., 1] * Fe5[..., 2]) * Fe5[..., 4]
        return F, Fe, J, np.sum(Fe5 * Fe5, axis=-1)

    def pressure_at_quadrature(self) -> np.ndarray:
        """The incompressible tumour's pressure at its quadrature points (ne_t, nq):
        the P1 field p minus the stabilisation κ(J_e − 1) (see ``kappa``)."""
        F, Fe, J, I1 = self.tumour_state()
        return (np.einsum("eqa,ae->eq", self._phip, self.pres[self._pdofs])
                - self.kappa * (J - 1.0))

    def c_at_quadrature(self) -> np.ndarray:
        return np.einsum("eqa,ae->eq", self.phi, self.c[self.cdofs])

    def growth_rates(self):
        r"""(γ, Γ̃) at the tumour quadrature points from the current state.

        The paper's law: γ from its rates at the equivalent radial state (same J_e and
        I_1: exact, its γ depends on nothing else) and
        :math:`\tilde\Gamma_D = \beta\,\mathrm{dev}\,\mathbf C_e`
        (:func:`.material.rearrangement_tensor`). Any other law: its rates at the
        principal radial state (:func:`.material.principal_radial_state`: hoop values
        exact, the in-plane principal value differing most from the hoop one as the
        radial one), with the true J_e, ρ = 1/J_e, p = I_1/3 − σ_N, ξ = |x|/R, R the
        volume-equivalent radius; its (Γ_D,rr, Γ_D,θθ) applied in that principal frame
        (:func:`.material.principal_frame_tensor`). Both are exact in radial symmetry.
        """
        F, Fe, J, I1 = self.tumour_state()
        c = self.c_at_quadrature()
        if self.incompressible:
            # the model's J_e = 1: the law sees the isochoric part J_e^{-1/3} F_e (the
            # discrete constraint holds only weakly; a pointwise J_e != 1 fed into
            # I_1 would lower gamma where the tissue is dilated, a positive feedback)
            Fe = Fe * (J ** (-1.0 / 3.0))[..., None, None]
            I1 = I1 * J ** (-2.0 / 3.0)
            J = np.ones_like(J)
        if not self._paper_tensor:
            return self._plugin_rates(Fe, J, I1, c)
        fe_r, fe_t, s_rr, s_tt, sN, Jg, xi, Req, G_D = self._cached(
            "paper_state", lambda: self._paper_state(Fe, J, I1))
        gamma, _, _ = self.law.rates(c, J, Jg, fe_r, fe_t, s_rr, s_tt, I1 / 3.0 - sN,
                                     1.0 / J, xi, Req, self.tumour, self.theta)
        G = G_D.copy()
        for i in range(3):
            G[..., i, i] += gamma / 3.0
        return gamma, G

    def _paper_state(self, Fe, J, I1):
        """The c-independent inputs of the paper's law and its Γ̃_D = β dev C_e."""
        pq = self.pressure_at_quadrature() if self.incompressible else None
        fe_r, fe_t, s_rr, s_tt, sN, G_D = paper_law_inputs(Fe, J, I1, self.p.beta,
                                                           K=self.p.K, p=pq)
        x = self.current_quadrature_points()[:, self.tumour_el]
        Req = self.radius()
        xi = np.hypot(x[0], x[1]) / Req
        return (fe_r, fe_t, s_rr, s_tt, sN, mat.det(self.Fg[self.tumour_el]), xi, Req,
                G_D)

    def _plugin_rates(self, Fe, J, I1, c):
        te = self.tumour_el
        if self.incompressible:
            # sigma = mu B_e - p I (isochoric F_e, J_e = 1); the law's p is the pressure,
            # as the radial incompressible solver passes it
            pq = self.pressure_at_quadrature()
            fe_r, fe_t, s_rr, s_tt, N = mat.principal_radial_state(Fe, self.mu[te], None,
                                                                   p=pq)
            sN = I1 / 3.0 - pq
        else:
            fe_r, fe_t, s_rr, s_tt, N = mat.principal_radial_state(Fe, self.mu[te],
                                                                   self.Kb[te])
            sN = mat.mean_stress(J, self.Kb[te])    # tr(sigma)/3 (all three principal values)
        x = self.current_quadrature_points()[:, te]
        Req = self.radius()
        xi = np.hypot(x[0], x[1]) / Req
        gamma, G_rr, G_tt = self.law.rates(c, J, mat.det(self.Fg[te]), fe_r, fe_t, s_rr,
                                           s_tt, I1 / 3.0 - sN, 1.0 / J, xi, Req,
                                           self.tumour, self.theta)
        gamma = np.broadcast_to(np.asarray(gamma, dtype=float), J.shape).copy()
        G_rr = np.broadcast_to(np.asarray(G_rr, dtype=float), J.shape)
        G_tt = np.broadcast_to(np.asarray(G_tt, dtype=float), J.shape)
        bad = ~(np.isfinite(gamma) & np.isfinite(G_rr) & np.isfinite(G_tt))
        if np.any(bad):
            i = np.unravel_index(np.argmax(bad), bad.shape)
            raise SolverError(
                f"axisymmetric solver: growth law {self.law.name!r} returned a non-finite "
                f"rate at {int(bad.sum())} quadrature point(s) near t = {self._t:g} day, "
                f"e.g. at (r, z) = ({x[0][i]:.4g}, {x[1][i]:.4g}) um with c = {c[i]:.4g}, "
                f"J_e = {J[i]:.4g}, fe_r = {fe_r[i]:.4g}, fe_theta = {fe_t[i]:.4g}, "
                f"sigma_rr = {s_rr[i]:.4g}, sigma_tt = {s_tt[i]:.4g}; check the law's "
                "[growth] parameters or reduce [solver] dt")
        G = mat.principal_frame_tensor(N, G_rr, G_tt)
        for i in range(3):
            G[..., i, i] += gamma / 3.0
        return gamma, G

    def current_quadrature_points(self) -> np.ndarray:
        """Current (r, z) of the quadrature points, shape (2, nel, nq)."""
        if self._xq is None:
            val = np.stack([np.asarray(self.bu.basis[i][0]) for i in range(self.bu.Nbfun)])
            self._uval = val
            self._xq = self.bu.global_coordinates().view(np.ndarray)
        return self._xq + np.einsum("aneq,ae->neq", self._uval, self.u[self.edofs])

    # ------------------------------------------------------------------ nutrient
    def solve_nutrient(self, dt: float, c_prev: np.ndarray | None = None) -> None:
        r"""One implicit step of the nutrient on the current configuration: backward
        Euler from ``self.c``, or BDF2 when the value one step earlier ``c_prev`` is
        given, :math:`\dot c \approx (3c^{n+1} - 4c^n + c^{n-1})/(2\Delta t)`. The
        growth rate in the uptake term is ``self.gamma``."""
        t0 = time.perf_counter()
        p = self.p
        F, _, _, _ = self.tumour_state()
        Jg = mat.det(self.Fg[self.tumour_el])
        F2 = F[..., :2, :2]
        d2 = F2[..., 0, 0] * F2[..., 1, 1] - F2[..., 0, 1] * F2[..., 1, 0]
        Fi = np.empty_like(F2)
        Fi[..., 0, 0] = F2[..., 1, 1] / d2
        Fi[..., 1, 1] = F2[..., 0, 0] / d2
        Fi[..., 0, 1] = -F2[..., 0, 1] / d2
        Fi[..., 1, 0] = -F2[..., 1, 0] / d2
        Cinv = np.einsum("eqij,eqkj->eqik", Fi, Fi)   # F^-1 F^-T
        wm = self.wc * Jg
        a0 = 1.0 if c_prev is None else 1.5
        mass_w = wm * (a0 / dt + p.gamma_c + self.gamma)
        ne, nq, nb = self.phi.shape
        Me = np.matmul(self._phiT * mass_w[:, None, :], self.phi)
        CdP = np.matmul((p.D * wm)[..., None, None] * Cinv, self.dphi)   # (ne, nq, 2, nb)
        Se = np.matmul(self._dphi_flat.transpose(0, 2, 1), CdP.reshape(ne, nq * 2, nb))
        Ae = Me + Se
        c_old_q = self.c_at_quadrature()
        if c_prev is not None:
            c_prev_q = np.einsum("eqa,ae->eq", self.phi, c_prev[self.cdofs])
            c_old_q = 2.0 * c_old_q - 0.5 * c_prev_q
        # element right-hand sides, minus the columns of the surface dofs (c = 1)
        rhs_e = (np.matmul(self._phiT, (c_old_q * wm / dt)[..., None])[..., 0]
                 - np.matmul(Ae, self._c_fixed[..., None])[..., 0])          # (ne, nb)
        idx = self._c_index.T
        ok = idx >= 0
        rhs = np.bincount(idx[ok], weights=rhs_e[ok], minlength=self.c_free.size)
        c_new = np.ones(self.bc.N)
        try:
            c_new[self.c_free] = self._cpattern.solve_spd(Ae, rhs)
        except np.linalg.LinAlgError:
            c_new[:] = np.nan
        if not np.all(np.isfinite(c_new)):
            self._breakdown("the nutrient system is not positive definite (distorted "
                            "elements?)", self._t)
        self.c = c_new
        self.stats["t_nutrient"] += time.perf_counter() - t0

    # ------------------------------------------------------------------ step & outputs
    def step(self, dt: float, t: float) -> None:
        r"""Advance by dt.

        ``scheme="heun"`` (default, second order): rates :math:`\tilde\Gamma^n` →
        predictor :math:`\mathbf F_g^* = e^{\Delta t\tilde\Gamma^n}\mathbf F_g^n`,
        equilibrium, backward-Euler nutrient c* → rates :math:`\tilde\Gamma^*` →
        corrector :math:`\mathbf F_g^{n+1} = e^{\Delta t(\tilde\Gamma^n +
        \tilde\Gamma^*)/2}\mathbf F_g^n`, equilibrium, γ at the new state, BDF2 nutrient
        (backward Euler on the first step). ``scheme="euler"`` (first order): rates at
        t_n, one growth update, equilibrium, backward-Euler nutrient.
        """
        te = self.tumour_el
        self._t = t
        t0 = time.perf_counter()
        gamma, G = self.growth_rates()
        self.gamma = gamma
        Fg_n = self.Fg[te].copy()
        self._grow(G, dt, Fg_n)
        self.stats["t_growth"] += time.perf_counter() - t0
        # linear extrapolation of u from the last two steps as Newton's first guess
        guess = None
        if self._u_prev is not None and self._dt_prev is not None:
            guess = self.u + (dt / self._dt_prev) * (self.u - self._u_prev)
        u_old = self.u.copy()
        self.solve_equilibrium(t + dt, guess)
        if self.scheme == "euler":
            self._u_prev, self._dt_prev = u_old, dt
            self.solve_nutrient(dt)
            self.stats["steps"] += 1
            return
        c_n = self.c.copy()
        self.solve_nutrient(dt)                      # predictor c*
        t0 = time.perf_counter()
        _, G_star = self.growth_rates()
        self._grow(0.5 * (G + G_star), dt, Fg_n)
        self.stats["t_growth"] += time.perf_counter() - t0
        self.solve_equilibrium(t + dt)
        self._u_prev, self._dt_prev = u_old, dt
        t0 = time.perf_counter()
        self.gamma, _ = self.growth_rates()          # γ at t_{n+1} (c from the predictor)
        self.stats["t_growth"] += time.perf_counter() - t0
        self.c = c_n
        c_prev = (self._c_prev if self._c_prev_dt is not None
                  and abs(self._c_prev_dt - dt) <= 1e-12 * dt else None)
        self.solve_nutrient(dt, c_prev)
        self._c_prev, self._c_prev_dt = c_n, dt
        self.stats["steps"] += 1

    def _grow(self, G, dt, Fg_n) -> None:
        """F_g = exp(Δt Γ̃) F_g^n on the tumour (a SolverError if it is not finite)."""
        with np.errstate(over="ignore", invalid="ignore"):
            Fg = np.matmul(mat.growth_increment(G, dt), Fg_n)
        if not np.all(np.isfinite(Fg)):
            self._breakdown("the growth update is not finite (rates too large for the "
                            "step)", self._t)
        self.Fg[self.tumour_el] = Fg
        self._version += 1

    def volume(self) -> float:
        r"""Current tumour volume :math:`V = 2\cdot 2\pi\int J\,R\,dA` [µm³] (both halves)."""
        F5 = self._F5(self.u)[self.tumour_el]
        J = (F5[..., 0] * F5[..., 3] - F5[..., 1] * F5[..., 2]) * F5[..., 4]
        # 2 pi R dA over the section; the quarter section is half the body
        return float((2.0 if self.half else 4.0) * math.pi * np.sum(J * self.w[self.tumour_el]))

    def radius(self) -> float:
        """Volume-equivalent radius (3V/4π)^{1/3} [µm]."""
        return (3.0 * self.volume() / (4.0 * math.pi)) ** (1.0 / 3.0)

    def surface_nodes(self) -> np.ndarray:
        """Vertex indices of the tumour surface, ordered from the equator to the axis."""
        f = self.mesh.facets[:, self.mesh.boundaries["surface"]]
        nodes = np.unique(f)
        p = self.bu.doflocs[:, self.bu.nodal_dofs[0, nodes]]
        order = np.argsort(np.arctan2(p[1] / self.semi_c, p[0] / self.semi_a))
        return nodes[order]

    def surface_modes(self, l_max: int = 8) -> dict:
        r"""Legendre amplitudes of the current surface: the least-squares fit of
        :math:`r_s(\theta)/R - 1 = \sum_l a_l P_l(\cos\theta)` over the surface vertices
        (θ from the z axis, R the volume-equivalent radius, l ≤ ``l_max``; the quarter
        section's mirror plane admits only even l). Returns {l: a_l} for l = 2, 4, …
        (quarter) or l = 1, 2, 3, … (half section; a_1 is a shift along z)."""
        from .mesh import legendre

        x = self.current_points()[:, self.surface_nodes()]
        rho = np.hypot(x[0], x[1])
        ls = list(range(0, l_max + 1, 1 if self.half else 2))
        A = np.stack([legendre(ll, x[1] / rho) for ll in ls], axis=1)
        coef = np.linalg.lstsq(A, rho / self.radius() - 1.0, rcond=None)[0]
        return {ll: float(a) for ll, a in zip(ls[1:], coef[1:], strict=True)}

    def current_points(self) -> np.ndarray:
        """Current vertex coordinates (2, n_vertices) [µm]."""
        nd = self.bu.nodal_dofs
        return self.bu.doflocs[:, nd[0]] + self.u[nd]

    def extents(self) -> tuple[float, float]:
        """Largest current r and z of the tumour surface [µm] (half section: half the
        z extent, max z − min z)."""
        x = self.current_points()[:, self.surface_nodes()]
        ez = 0.5 * (x[1].max() - x[1].min()) if self.half else x[1].max()
        return float(x[0].max()), float(ez)

    def quadrature_fields(self) -> dict:
        """Fields at the tumour quadrature points: ``rho`` (current distance from the
        centre), ``J_e``, ``sigma_rr`` (along the position vector), ``sigma_tt`` (hoop),
        ``sigma_N``, ``c``, ``gamma``."""
        F, Fe, J, I1 = self.tumour_state()
        if self.incompressible:     # sigma = J_e^-1 P_e F_e^T = mu B_e / J_e - p I
            s = (self.mu[self.tumour_el] / J)[..., None, None] * np.matmul(
                Fe, np.swapaxes(Fe, -1, -2))
            for i in range(3):
                s[..., i, i] -= self.pressure_at_quadrature()
        else:
            s = mat.cauchy(Fe, self.mu[self.tumour_el], self.Kb[self.tumour_el])
        x = self.current_quadrature_points()[:, self.tumour_el]
        rho = np.hypot(x[0], x[1])
        er = x / rho
        s_rr = (er[0] * er[0] * s[..., 0, 0] + er[0] * er[1] * (s[..., 0, 1] + s[..., 1, 0])
                + er[1] * er[1] * s[..., 1, 1])
        return {"rho": rho, "J_e": J, "sigma_rr": s_rr, "sigma_tt": s[..., 2, 2],
                "sigma_N": (s[..., 0, 0] + s[..., 1, 1] + s[..., 2, 2]) / 3.0,
                "c": self.c_at_quadrature(), "gamma": self.gamma}

    def snapshot(self) -> dict:
        """Nodal fields on the mesh vertices (lumped L2 projection of the quadrature
        values; gel vertices get NaN for tumour-only fields)."""
        q = self.quadrature_fields()
        nv = self.bu.nodal_dofs.shape[1]
        bc = self.bc
        # lumped L2 projection with the (positive) P1 hat functions
        from skfem import Basis, ElementTriP1
        b1 = Basis(self.mesh, ElementTriP1(), intorder=4, elements=self.tumour_el)
        phi1 = np.stack([np.asarray(b1.basis[i][0]) for i in range(3)])  # (3, ne, nq)
        dofs = b1.element_dofs
        den = np.bincount(dofs.ravel(), weights=np.einsum("aeq,eq->ae", phi1,
                                                          bc.dx).ravel(), minlength=nv)
        out = {"u": self.u[self.bu.nodal_dofs].T.copy()}
        for name in ("J_e", "sigma_rr", "sigma_tt", "sigma_N", "c", "gamma"):
            num = np.bincount(dofs.ravel(), weights=np.einsum("aeq,eq->ae", phi1,
                                                              q[name] * bc.dx).ravel(),
                              minlength=nv)
            with np.errstate(invalid="ignore", divide="ignore"):
                out[name] = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
        # the nutrient is a P2 field: its vertex values are exact nodal values
        out["c"] = np.where(den > 0, self.c[bc.nodal_dofs[0]], np.nan)
        out["points"] = self.current_points().T.copy()
        # the quadratic fields at every P2 node (vertices and edge nodes)
        nodes = self.p2_nodes()
        out["u_nodes"] = self.u[nodes["u_dofs"]]
        c2 = np.full(nodes["X"].shape[0], np.nan)
        used = np.unique(self.cdofs)
        c2[used] = self.c[used]
        out["c_nodes"] = c2
        return out

    def p2_nodes(self) -> dict:
        """The quadratic (P2) nodes of the whole section, for output.

        ``X`` (N, 2) reference coordinates [µm] (the edge nodes of the curved
        boundaries lie on the ellipses); ``cells`` (n_elements, 6) the nodes of each
        triangle in VTK/meshio ``triangle6`` order (three vertices, then the edge nodes
        of 0–1, 1–2, 2–0: scikit-fem's order, checked in the tests); ``u_dofs`` (N, 2)
        the displacement dofs (u_r, u_z) of each node; ``vertex`` (n_vertices,) the node
        of each mesh vertex and ``edge`` (n_edges,) that of each edge, whose end
        vertices are ``mesh.facets``.
        """
        if getattr(self, "_p2", None) is None:
            from skfem import Basis, ElementTriP2

            b = Basis(self.mesh, ElementTriP2(), intorder=1)
            u_dofs = np.empty((b.N, 2), dtype=np.int64)
            u_dofs[b.nodal_dofs[0]] = self.bu.nodal_dofs.T
            u_dofs[b.facet_dofs[0]] = self.bu.facet_dofs.T
            self._p2 = {"X": b.doflocs.T.copy(), "cells": b.element_dofs.T.copy(),
                        "u_dofs": u_dofs, "vertex": b.nodal_dofs[0].copy(),
                        "edge": b.facet_dofs[0].copy()}
        return self._p2

    def max_time_step(self) -> float:
        r"""Stability limit of the explicit growth update, :math:`2/(\eta K)` [day]: the
        growth law's volumetric feedback :math:`\partial\gamma/\partial J_e \approx
        \eta c K` (c ≤ 1) is integrated explicitly (Euler and Heun are stable for
        :math:`\lambda\Delta t \le 2`). This is the paper's law's feedback rate; for a
        law that does not read η (``"eta"`` not in its ``uses``) there is no a-priori
        limit (``inf``), and a step that is too large shows up
        as a reported breakdown (Newton failure, J_e ≤ 0)."""
        if not self._paper_tensor and "eta" not in self.law.uses:
            return math.inf
        # incompressible: the stabilisation's feedback rate eta c kappa (see ``kappa``)
        stiff = self.kappa if self.incompressible else self.p.K
        return math.inf if stiff <= 0 else 2.0 / (self.p.eta * stiff)

    # ------------------------------------------------------------------ time loop
    def _state(self):
        return (self.Fg.copy(), self.u.copy(), self.pres.copy(), self.c.copy(),
                self.gamma.copy(),
                self._u_prev, self._dt_prev, self._c_prev, self._c_prev_dt,
                self.stats["steps"])

    def _restore(self, state) -> None:
        (self.Fg, self.u, self.pres, self.c, self.gamma, self._u_prev, self._dt_prev,
         self._c_prev,
         self._c_prev_dt, self.stats["steps"]) = state
        self._version += 1
        self._lu = None

    def run(self, t_end: float, *, dt: float = 0.05, output_interval: float | None = None,
            progress=None, keep_snapshots: bool = True, start_halvings: int = 5,
            max_halvings: int = 8) -> AxisymmetricResult:
        """Integrate to ``t_end`` [day] with steps ≤ ``dt`` that land on the save times.

        The first step is ``dt``·2^-start_halvings and the step doubles every step up
        to ``dt`` (the nutrient's initial transient is fast: with dt = 0.1 day this
        ramp of five extra steps takes the error of R at day 1 from 1.5e-3 to 5e-4).
        A step whose equilibrium or nutrient solve breaks down is undone and retried
        with half the step (up to ``max_halvings`` times in a row); after four good
        steps the step doubles again up to ``dt``. ``stats["retries"]`` counts the
        retries. A run that cannot continue even at ``dt``·2^-max_halvings stops with
        ``status = "breakdown"`` and the message of the last failure.
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ParameterError(f"'dt' must be a number of days > 0, got {dt!r}")
        if self.stats["steps"] > 0:
            raise SolverError("this AxisymmetricModel has already been advanced; run() "
                              "starts at t = 0, so create a new model for a new run")
        dt_stable = self.max_time_step()
        if dt > dt_stable:
            raise ParameterError(
                f"'dt' = {dt:g} day is above the stability limit {dt_stable:.3g} day of the "
                f"explicit growth update (2/(eta K) with K = "
                f"{self.kappa if self.incompressible else self.p.K:g}"
                f"{' (the stabilisation kappa)' if self.incompressible else ''}: the growth "
                "law feeds back on the volumetric stress at the rate eta c K); use "
                f"[solver] dt <= {dt_stable:.3g}")
        if output_interval is None:
            output_interval = t_end
        n_out = max(1, int(round(t_end / output_interval)))
        t_save = np.linspace(0.0, t_end, n_out + 1)
        wall0 = time.perf_counter()
        self.solve_equilibrium(0.0)      # pre-load (pressure) at t = 0
        t = 0.0
        ts, Rs, ers, ezs, snaps = [], [], [], [], []

        def save():
            ts.append(t)
            Rs.append(self.radius())
            er, ez = self.extents()
            ers.append(er)
            ezs.append(ez)
            if keep_snapshots:
                snaps.append(self.snapshot())

        save()
        status, message = "success", f"reached t = {t_end:g} day"
        # the first step is dt / 2^start_halvings and doubles every step up to dt: the
        # nutrient starts at c = 1 and relaxes at the rate gamma_c + pi^2 D/R0^2 (~30 /day
        # for Table 1), far faster than growth
        h_try, good, ramp = dt * 0.5 ** start_halvings, 0, start_halvings > 0
        h_min = dt * 0.5 ** max_halvings
        try:
            for k in range(n_out):
                t_next = float(t_save[k + 1])
                n = 0
                while t_next - t > 1e-9 * max(1.0, t_next):
                    if n == 0:      # equal steps <= h_try that land on the save time
                        n = max(1, math.ceil((t_next - t) / h_try - 1e-9))
                        h = (t_next - t) / n
                    state = self._state()
                    try:
                        self.step(h, t)
                    except SolverError as exc:
                        self._restore(state)
                        self.stats["retries"] += 1
                        h_try, good, n, ramp = 0.5 * h, 0, 0, False
                        if h_try < h_min:
                            raise SolverError(
                                f"{exc} (the step was retried {max_halvings} times, down to "
                                f"dt = {h:.3g} day)") from None
                        continue
                    t = t_next if n == 1 else t + h
                    n -= 1
                    good += 1
                    if h_try < dt and (good >= 4 or ramp):   # grow the step (back)
                        h_try, good, n = min(dt, 2.0 * h_try), 0, 0
                        ramp = ramp and h_try < dt
                    if progress is not None:
                        progress(t, t_end)
                t = t_next
                save()
        except SolverError as exc:
            status, message = "breakdown", str(exc)
        self.stats["wall_s"] = time.perf_counter() - wall0
        self.stats["n_dofs"] = int(self.ndof)
        self.stats["n_elements"] = int(self.mesh.t.shape[1])
        self.stats["n_tumour_elements"] = int(len(self.tumour_el))
        return AxisymmetricResult(t=np.array(ts), R=np.array(Rs), extent_r=np.array(ers),
                                  extent_z=np.array(ezs), snapshots=snaps, status=status,
                                  message=message, stats=dict(self.stats))
