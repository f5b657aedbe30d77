r"""Meshes of the (r, z) quarter section of a spheroid (and of a surrounding gel).

The section of an ellipsoid of revolution with semi-axes ``a`` (along r) and ``c``
(along z) is the quarter ellipse :math:`r, z \ge 0,\ (r/a)^2 + (z/c)^2 \le 1`; the
mirror plane z = 0 and the axis r = 0 are symmetry boundaries. Points are laid on
concentric rings :math:`(r, z) = (a\rho\cos\phi, c\rho\sin\phi)` with ring spacing and
arc spacing ≈ h (in units of the larger semi-axis; optionally graded to h_surface at the
surface), triangulated by Delaunay (:class:`scipy.spatial.Delaunay`; the quarter
ellipse is convex), and wrapped as a quadratic :class:`skfem.MeshTri2` whose curved
edges lie on the ellipses. A gel is a band of further rings
:math:`1 < \rho \le \rho_{out}` whose spacing grows geometrically; the tumour–gel
interface ring is shared, so the mesh is conforming across it (checked).

Boundaries: ``axis`` (r = 0), ``equator`` (z = 0), ``surface`` (the tumour's outer
boundary, ρ = 1; with a gel it is the interface), ``outer`` (the gel's outer boundary).
Subdomains: ``tumour``, ``gel``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import Delaunay

from ..core.errors import ParameterError

__all__ = ["SectionMesh", "legendre", "section_mesh"]


@dataclass
class SectionMesh:
    """A triangulated quarter section and its tags.

    Attributes
    ----------
    mesh : skfem.MeshTri
        With boundaries ``axis``, ``equator``, ``surface`` (and ``outer``) and
        subdomains ``tumour`` (and ``gel``).
    a, c : float
        Semi-axes [µm] of the tumour along r and z.
    h : float
        Requested mesh size [µm].
    """

    mesh: object
    a: float
    c: float
    h: float

    @property
    def tumour_elements(self) -> np.ndarray:
        return self.mesh.subdomains["tumour"]

    @property
    def gel_elements(self) -> np.ndarray:
        return self.mesh.subdomains.get("gel", np.zeros(0, dtype=np.int64))


def _ring(rho: float, n_arc: int, half: bool = False) -> np.ndarray:
    """Points of one ring: the quarter φ ∈ [0, π/2] (n_arc arcs), or with ``half`` the
    half φ ∈ [−π/2, π/2] (2 n_arc arcs)."""
    if half:
        phi = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 2 * n_arc + 1)
    else:
        phi = np.linspace(0.0, 0.5 * math.pi, n_arc + 1)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi)])


def legendre(l: int, x):
    """The Legendre polynomial P_l(x)."""
    from numpy.polynomial import legendre as npleg

    coef = np.zeros(l + 1)
    coef[l] = 1.0
    return npleg.legval(x, coef)


def section_mesh(a: float, c: float, h: float, *, h_surface: float | None = None,
                 grading: float = 1.2, gel_extent: float | None = None,
                 gel_growth: float = 1.25, mode: tuple[int, float] | None = None,
                 half: bool = False) -> SectionMesh:
    r"""Mesh the quarter section of an ellipsoid (a along r, c along z) with size ≈ h.

    Parameters
    ----------
    a, c : float
        Semi-axes [µm], > 0.
    h : float
        Mesh size [µm] in the interior, 0 < h ≤ max(a, c)/2.
    h_surface : float, optional
        Mesh size at the surface [µm] (≤ h; default h: a uniform mesh). Growth and the
        nutrient gradient concentrate in the rim, so a finer rim pays off in long runs.
    grading : float
        Ratio of successive ring spacings from the surface inward (> 1).
    gel_extent : float, optional
        If given (> 1), add a gel band out to ρ = gel_extent (outer boundary the
        ellipse with semi-axes ``gel_extent·a``, ``gel_extent·c``).
    gel_growth : float
        Ratio of successive ring spacings in the gel (≥ 1).
    mode : (l, eps), optional
        Impose a Legendre mode on the shape: every node X moves to
        X·(1 + eps (|X|/L)^l P_l(cos θ)) (θ the polar angle from the z axis, L =
        max(a, c)), so the surface of a sphere becomes r = a(1 + eps P_l(cos θ)) and
        the map is smooth at the centre (|X|^l P_l is a polynomial). The mirror plane
        z = 0 of the quarter section admits only even l (odd l need ``half``);
        eps·(l + 1) < 0.5 keeps the map one-to-one.
    half : bool
        Mesh the half section r ≥ 0, −c ≤ z ≤ c (no mirror plane: the boundary
        ``equator`` is empty) instead of the quarter.
    """
    from skfem import MeshTri, MeshTri2

    for name, v in (("a", a), ("c", c), ("h", h)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or v <= 0:
            raise ParameterError(f"mesh: '{name}' must be a finite number > 0 (um), got {v!r}")
    L = max(a, c)
    if h > 0.5 * L:
        raise ParameterError(f"mesh: 'h' = {h} um is too coarse for semi-axes a = {a}, c = "
                             f"{c}; use h <= {0.5 * L:g} um")
    if h_surface is None:
        h_surface = h
    if not (isinstance(h_surface, (int, float)) and 0 < h_surface <= h):
        raise ParameterError(f"mesh: 'h_surface' must be a number in (0, h = {h}] (um), "
                             f"got {h_surface!r}")
    # ring radii (unit section): spacing h_surface/L at the surface, growing inward by
    # the factor `grading` up to h/L; uniform when h_surface = h
    d_in = 1.0 / max(2, math.ceil(L / h))
    d_out = d_in if h_surface == h else min(h_surface / L, d_in)
    radii, rho, d = [1.0], 1.0, d_out
    while True:
        rho -= d
        if rho < 0.5 * d:
            break
        radii.append(rho)
        d = min(d * grading, d_in)
    radii = np.array(radii[::-1])
    spacing = np.diff(np.concatenate([[0.0], radii]))
    spacing[:-1] = np.minimum(spacing[:-1], spacing[1:]) if len(spacing) > 1 else spacing[:-1]
    pts = [np.zeros((2, 1))]
    for rho, d in zip(radii, spacing, strict=True):
        pts.append(_ring(rho, max(2, math.ceil(0.5 * math.pi * rho / d)), half))
    d0 = d_out
    n_tumour_rings = len(radii)
    if gel_extent is not None:
        if not gel_extent > 1.0:
            raise ParameterError(f"mesh: 'gel_extent' must be > 1, got {gel_extent!r}")
        rho, d = 1.0, d0
        while rho < gel_extent - 1e-12:
            d *= gel_growth
            rho = min(rho + d, gel_extent)
            if gel_extent - rho < 0.3 * d:
                rho = gel_extent
            pts.append(_ring(rho, max(2, math.ceil(0.5 * math.pi * rho / d)), half))
    unit = np.concatenate(pts, axis=1)
    unit[:, np.abs(unit[0]) < 1e-14] *= np.array([[0.0], [1.0]])
    unit[:, np.abs(unit[1]) < 1e-14] *= np.array([[1.0], [0.0]])
    p = unit * np.array([[a], [c]])
    tri = Delaunay(p.T).simplices.T
    # drop degenerate triangles (collinear points on the straight boundaries)
    x, y = p[:, tri[0]], p[:, tri[1]]
    zz = p[:, tri[2]]
    area = 0.5 * ((y[0] - x[0]) * (zz[1] - x[1]) - (zz[0] - x[0]) * (y[1] - x[1]))
    keep = np.abs(area) > 1e-10 * h * h
    tri = tri[:, keep]
    area = area[keep]
    tri[:, area < 0] = tri[[0, 2, 1]][:, area < 0]
    rho_pts = np.hypot(unit[0], unit[1])
    rho_c = rho_pts[tri].mean(axis=0)
    tumour = np.nonzero(rho_c < 1.0)[0]
    gel = np.nonzero(rho_c >= 1.0)[0]
    if np.any(rho_pts[tri[:, tumour]].max(axis=0) > 1.0 + 1e-9) or \
            np.any(rho_pts[tri[:, gel]].min(axis=0) < 1.0 - 1e-9):
        raise RuntimeError("section_mesh: the triangulation is not conforming at the "
                           "tumour-gel interface (internal error)")
    mesh = MeshTri(p, tri)
    tol = 1e-9 * L
    f = mesh.facets
    fp = mesh.p[:, f]
    frho = np.hypot(unit[0][f], unit[1][f])
    bnd = mesh.boundary_facets()
    axis = bnd[np.all(np.abs(fp[0][:, bnd]) < tol, axis=0)]
    equator = bnd[np.all(np.abs(fp[1][:, bnd]) < tol, axis=0)]
    on_one = np.all(np.abs(frho - 1.0) < 1e-9, axis=0)
    # surface: facets on the interface ring that belong to a tumour element
    f2t = mesh.f2t
    is_t = np.zeros(mesh.t.shape[1], dtype=bool)
    is_t[tumour] = True
    cand = np.nonzero(on_one)[0]
    surface = cand[is_t[f2t[0, cand]] | ((f2t[1, cand] >= 0) & is_t[np.maximum(f2t[1, cand],
                                                                            0)])]
    boundaries = {"axis": axis, "equator": equator, "surface": surface}
    subdomains = {"tumour": tumour}
    if gel_extent is not None:
        outer = bnd[np.all(np.abs(frho[:, bnd] - gel_extent) < 1e-9, axis=0)]
        boundaries["outer"] = outer
        subdomains["gel"] = gel
    # quadratic (isoparametric) geometry: mid-edge nodes of the curved boundaries and of
    # the interface are moved onto the ellipses, so the section is exact to O(h^3)
    m2 = MeshTri2.from_mesh(MeshTri(p, tri))
    doflocs = m2.doflocs.copy()
    curved = [surface] + ([boundaries["outer"]] if gel_extent is not None else [])
    for facets in curved:
        D = m2.dofs.get_facet_dofs(facets).flatten()
        x = doflocs[:, D]
        rho = np.hypot(x[0] / a, x[1] / c)
        rho_target = np.where(np.abs(rho - 1.0) < 0.2, 1.0, gel_extent or 1.0)
        doflocs[:, D] = x * (rho_target / rho)
    if mode is not None:
        l, eps = mode
        if not (isinstance(l, (int, np.integer)) and l >= 2 and (half or l % 2 == 0)):
            raise ParameterError(f"mesh: the mode's degree l must be an integer >= 2, even "
                                 f"for the quarter section (its mirror plane z = 0 admits "
                                 f"only even modes; use half=True), got {l!r}")
        if not (isinstance(eps, (int, float)) and abs(eps) * (l + 1) < 0.5):
            raise ParameterError(f"mesh: the mode's amplitude eps must satisfy |eps|(l + 1) "
                                 f"< 0.5, got {eps!r} for l = {l}")
        rho = np.hypot(doflocs[0], doflocs[1])
        cos_t = np.divide(doflocs[1], rho, out=np.zeros_like(rho), where=rho > 0)
        doflocs = doflocs * (1.0 + eps * (rho / L) ** l * legendre(l, cos_t))
    mesh = replace(m2, doflocs=doflocs, _boundaries=boundaries, _subdomains=subdomains)
    del n_tumour_rings
    return SectionMesh(mesh=mesh, a=float(a), c=float(c), h=float(h))
