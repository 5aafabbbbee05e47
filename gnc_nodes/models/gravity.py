"""Constant-density gravity fields of small bodies (Broschart 2006 App. B, notes §1.3-1.4).

Every model has the same interface, evaluated in the model's body-fixed frame:

* ``potential(r)``        U [m²/s²], **positive** (U = G∫ρ/|r−ξ| dV, Eq. 2.12);
* ``acceleration(r)``     ∇U [m/s²] (attraction = +∇U, notes §0);
* ``gradient_matrix(r)``  ∂²U/∂r² [1/s²] (symmetric Hessian);
* ``laplacian(r)``        ∇²U [1/s²] (0 outside, −4πGρ inside a constant-density body);
* attribute ``mu`` = GM [m³/s²].

``r`` is (3,) or (N, 3) [m]; results are scalar/(3,)/(3, 3) or (N,)/(N, 3)/(N, 3, 3).
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from gnc_nodes.models.vectors import as_points
from scipy.special import elliprd, elliprf

from gnc_nodes.models.constants import G as G_DEFAULT
from gnc_nodes.models.shape import Ellipsoid, Polyhedron

__all__ = ["GravityModel", "PointMassGravity", "EllipsoidGravity", "PolyhedronGravity",
           "make_gravity"]


class GravityModel(ABC):
    """Common interface; subclasses implement the (N, 3) kernels ``_evaluate``."""

    mu: float

    @abstractmethod
    def _evaluate(self, r, potential, acceleration, hessian):
        """r (N, 3) -> tuple (U (N,) | None, ∇U (N, 3) | None, ∂²U (N, 3, 3) | None)."""

    def evaluate(self, r, potential=False, acceleration=True, hessian=False):
        """Compute only the requested quantities in one pass; returns a 3-tuple
        (U, ∇U, ∂²U) with None for the ones not requested."""
        p, single = as_points(r)
        out = self._evaluate(p, potential, acceleration, hessian)
        return tuple(None if x is None else (x[0] if single else x) for x in out)

    def potential(self, r):
        """U(r) [m²/s²], positive."""
        return self.evaluate(r, True, False, False)[0]

    def acceleration(self, r):
        """∇U(r) [m/s²]."""
        return self.evaluate(r, False, True, False)[1]

    def gradient_matrix(self, r):
        """∂²U/∂r² [1/s²], (3, 3) or (N, 3, 3)."""
        return self.evaluate(r, False, False, True)[2]

    def acceleration_and_gradient(self, r):
        """(∇U, ∂²U/∂r²) in one pass."""
        return self.evaluate(r, False, True, True)[1:]

    def laplacian(self, r):
        """∇²U = trace of the gradient matrix [1/s²]."""
        return np.trace(self.gradient_matrix(r), axis1=-2, axis2=-1)


# ----------------------------------------------------------------------------- point mass
class PointMassGravity(GravityModel):
    """U = μ/|r|, ∇U = −μ r/|r|³, ∂²U = μ/|r|³ (3 r̂r̂ᵀ − I)."""

    def __init__(self, mu):
        if not mu > 0:
            raise ValueError("mu must be positive")
        self.mu = float(mu)

    def __repr__(self):
        return f"PointMassGravity(mu={self.mu!r})"

    def _evaluate(self, r, potential, acceleration, hessian):
        rn2 = np.einsum("ij,ij->i", r, r)
        rn = np.sqrt(rn2)
        u = self.mu / rn if potential else None
        a = -(self.mu / (rn2 * rn))[:, None] * r if acceleration else None
        hess = None
        if hessian:
            k = self.mu / (rn2 * rn)
            hess = k[:, None, None] * (3.0 * r[:, :, None] * r[:, None, :] / rn2[:, None, None]
                                       - np.eye(3))
        return u, a, hess

    def acceleration(self, r):
        """−μ r/|r|³ [m/s²]; scalar fast path for a single (3,) point."""
        r = np.asarray(r, dtype=float)
        if r.shape != (3,):
            return super().acceleration(r)
        x, y, z = r.tolist()
        r2 = x * x + y * y + z * z
        k = -self.mu / (r2 * math.sqrt(r2))
        return np.array((k * x, k * y, k * z))

    def laplacian(self, r):
        """0 away from the origin."""
        p, single = as_points(r)
        out = np.zeros(len(p))
        return out[0] if single else out


# ----------------------------------------------------------------------------- ellipsoid
class EllipsoidGravity(GravityModel):
    """Constant-density tri-axial ellipsoid, App. B.1 (Eqs. B.1-B.15).

    a, b, c: semi-axes along x, y, z [m]; density [kg/m³]; μ = 4/3 π G ρ a b c (B.2).
    Carlson integrals R_F, R_D = scipy.special.elliprf/elliprd (B.3-B.4). For
    exterior points λ > 0 is the root of Eq. B.5, found by Newton's method from
    the lower bound max(0, |r|² − max(a², b², c²)): the function is convex and
    decreasing there, so the iterates increase monotonically to the root. λ = 0
    inside. The exterior Hessian adds 3μ/√((a²+λ)(b²+λ)(c²+λ)) ζζᵀ/ζᵀζ (B.13-B.14).
    """

    def __init__(self, a, b, c, density, G=G_DEFAULT):
        self.shape = Ellipsoid(a, b, c)
        self.a, self.b, self.c = self.shape.a, self.shape.b, self.shape.c
        self.density = float(density)
        self.G = float(G)
        self.mu = self.G * self.density * self.shape.volume
        self._sq = self.shape.semi_axes**2

    def __repr__(self):
        return (f"EllipsoidGravity(a={self.a!r}, b={self.b!r}, c={self.c!r}, "
                f"density={self.density!r}, G={self.G!r})")

    def confocal_lambda(self, r):
        """λ(r) of Eq. B.5 [m²]: 0 inside or on the surface, else the positive root."""
        p, single = as_points(r)
        lam = self._lambda(p * p)
        return lam[0] if single else lam

    def _lambda(self, r2):
        sq = self._sq
        outside = r2 @ (1.0 / sq) > 1.0
        lam = np.zeros(len(r2))
        if not outside.any():
            return lam
        x2 = r2[outside]
        # Safe start below the root: f(λ) ≥ |r|²/(max a² + λ) − 1 ≥ 0 there.
        l = np.maximum(x2.sum(axis=1) - sq.max(), 0.0)
        for _ in range(60):
            q = x2 / (sq + l[:, None])
            f = q.sum(axis=1) - 1.0
            fp = (q / (sq + l[:, None])).sum(axis=1)          # −f'(λ) > 0
            step = f / fp
            l = l + step
            if np.all(step <= 1e-15 * (l + sq.max())):
                break
        lam[outside] = l
        return lam

    def _lambda_scalar(self, x2, y2, z2):
        """Scalar version of :meth:`_lambda` (plain floats, same iteration)."""
        a2, b2, c2 = self._sq.tolist()
        if x2 / a2 + y2 / b2 + z2 / c2 <= 1.0:
            return 0.0
        smax = max(a2, b2, c2)
        l = max(x2 + y2 + z2 - smax, 0.0)
        for _ in range(60):
            qa, qb, qc = x2 / (a2 + l), y2 / (b2 + l), z2 / (c2 + l)
            step = (qa + qb + qc - 1.0) / (qa / (a2 + l) + qb / (b2 + l) + qc / (c2 + l))
            l += step
            if step <= 1e-15 * (l + smax):
                break
        return l

    def acceleration(self, r):
        """∇U(r) [m/s²] (B.6-B.8); scalar fast path for a single (3,) point."""
        r = np.asarray(r, dtype=float)
        if r.shape != (3,):
            return super().acceleration(r)
        x, y, z = r.tolist()
        lam = self._lambda_scalar(x * x, y * y, z * z)
        a2, b2, c2 = self._sq.tolist()
        sa, sb, sc = a2 + lam, b2 + lam, c2 + lam
        mu = self.mu
        return np.array([-mu * x * elliprd(sb, sc, sa), -mu * y * elliprd(sc, sa, sb),
                         -mu * z * elliprd(sa, sb, sc)])

    def _evaluate(self, r, potential, acceleration, hessian):
        r2 = r * r
        lam = self._lambda(r2)
        s = self._sq + lam[:, None]                            # a²+λ, b²+λ, c²+λ  (N, 3)
        sa, sb, sc = s.T
        # R_D with the coordinate's own axis last (B.6-B.8): x: (b,c,a), y: (c,a,b), z: (a,b,c).
        rd = np.stack([elliprd(sb, sc, sa), elliprd(sc, sa, sb), elliprd(sa, sb, sc)], axis=1)
        mu = self.mu
        u = a = hess = None
        if potential:
            u = 0.5 * mu * (3.0 * elliprf(sa, sb, sc) - np.einsum("ij,ij->i", r2, rd))   # B.1
        if acceleration:
            a = -mu * r * rd                                                           # B.6-B.8
        if hessian:
            hess = np.zeros((len(r), 3, 3))
            idx = np.arange(3)
            hess[:, idx, idx] = -mu * rd                                               # B.9-B.12
            ext = lam > 0.0
            if ext.any():
                zeta = r[ext] / s[ext]                                                 # B.14
                k = 3.0 * mu / np.sqrt(np.prod(s[ext], axis=1)) / np.einsum("ij,ij->i", zeta, zeta)
                hess[ext] += k[:, None, None] * zeta[:, :, None] * zeta[:, None, :]    # B.13
        return u, a, hess


# ----------------------------------------------------------------------------- polyhedron
class PolyhedronGravity(GravityModel):
    """Constant-density polyhedron, Werner & Scheeres (1997), App. B.2 (Eqs. B.16-B.27).

    Sums run over the **unique** edges (E) and faces (F) of ``polyhedron`` (frame
    and units of its vertices, m). Valid inside and outside; undefined exactly on
    an edge (L_e → ∞). μ = G ρ V.

    Implementation (everything geometric precomputed; one pass of ≈25 numpy calls
    per point, vectorised over edges and faces; (N, 3) inputs loop over the points,
    whose cost is dominated by the O(E + F) array work anyway):

    * vertex distances d_v = |v − r| once; L_e = log1p(2 e / (d_1 + d_2 − e)) (B.24,
      well conditioned far away);
    * ω_f = 2 atan2(2A_f n̂_f·(r_f − r), den) (Eq. 2.7), using the exact identities
      ρ1·(ρ2×ρ3) = 2A_f n̂_f·ρ1 and ρ_i·ρ_j = (d_i² + d_j² − ℓ_ij²)/2;
    * E_e r_e = E_e v_e − E_e r and F_f r_f = n̂_f (n̂_f·ρ_f), so the edge sums
      reduce to one product L @ [E_e v_e | vec E_e | v_eᵀE_e v_e] (E × 13) and the face
      sums to products with n̂_f and vec F_f (E_e is symmetric, Werner & Scheeres).

    Round-off: relative error ≈ 1e-8 of ∇U at 10³ body radii, far smaller nearer in.
    """

    def __init__(self, polyhedron, density, G=G_DEFAULT):
        if not isinstance(polyhedron, Polyhedron):
            raise TypeError("polyhedron must be a gnc_nodes.models.shape.Polyhedron")
        self.polyhedron = polyhedron
        self.density = float(density)
        self.G = float(G)
        self.mu = self.G * self.density * polyhedron.volume
        self._g_rho = self.G * self.density

        P = polyhedron
        v = P.vertices
        e0, e1 = P.edges[:, 0], P.edges[:, 1]
        self._e0, self._e1 = np.ascontiguousarray(e0), np.ascontiguousarray(e1)
        self._edge_len = np.linalg.norm(v[e1] - v[e0], axis=1)
        na, nb = P.face_normals[P.edge_faces[:, 0]], P.face_normals[P.edge_faces[:, 1]]
        ea, eb = P.edge_normals[:, 0], P.edge_normals[:, 1]
        dyad_e = na[:, :, None] * ea[:, None, :] + nb[:, :, None] * eb[:, None, :]   # E_e (B.21)
        dyad_e = 0.5 * (dyad_e + dyad_e.transpose(0, 2, 1))   # symmetric in exact arithmetic
        self.edge_dyads = dyad_e
        pe = np.einsum("eij,ej->ei", dyad_e, v[e0])            # E_e v_e
        qe = np.einsum("ei,ei->e", v[e0], pe)                  # v_eᵀ E_e v_e
        self._edge_mat_t = np.ascontiguousarray(np.column_stack([pe, dyad_e.reshape(-1, 9), qe]).T)
        self._twice_edge_len = 2.0 * self._edge_len

        n = P.face_normals
        self.face_dyads = n[:, :, None] * n[:, None, :]        # F_f (B.25)
        self._face_n_t = np.ascontiguousarray(n.T)
        self._face_dyads_t = np.ascontiguousarray(self.face_dyads.reshape(-1, 9).T)
        self._face_c = P.face_offsets.copy()                   # n̂_f · r_f (any face vertex)
        self._vertices = np.ascontiguousarray(v)

    def __repr__(self):
        return f"PolyhedronGravity({self.polyhedron!r}, density={self.density!r}, G={self.G!r})"

    # Single point: the hot path of the propagator (1-D arrays only).
    def _point(self, r, potential, acceleration, hessian):
        rel = self._vertices - r
        d = np.sqrt(np.einsum("ij,ij->i", rel, rel))                    # |v − r|
        ds = d[self._e0] + d[self._e1]
        le = np.log1p(self._twice_edge_len / (ds - self._edge_len))    # L_e (B.24)
        height = self._face_c - r @ self._face_n_t                     # n̂_f·(r_f − r)
        omega = self.polyhedron._solid_angle_kernel(d, height)         # ω_f (Eq. 2.7)
        lm = self._edge_mat_t @ le                                      # Σ L Ev, Σ L E, Σ L vEv
        sum_lev, sum_le = lm[:3], lm[3:12].reshape(3, 3)
        wh = omega * height
        u = a = hess = None
        if potential:                                                   # B.16
            edge = lm[12] - 2.0 * r @ sum_lev + r @ sum_le @ r
            # einsum, not BLAS ddot: threaded OpenBLAS ddot (n > ~1e4) stalls for ms under load.
            u = 0.5 * self._g_rho * (edge - np.einsum("i,i->", wh, height))
        if acceleration:                                                # B.17
            a = self._g_rho * (sum_le @ r - sum_lev + self._face_n_t @ wh)
        if hessian:                                                     # B.18
            hess = self._g_rho * (sum_le - (self._face_dyads_t @ omega).reshape(3, 3))
        return u, a, hess

    def _evaluate(self, r, potential, acceleration, hessian):
        n = len(r)
        u = np.empty(n) if potential else None
        a = np.empty((n, 3)) if acceleration else None
        h = np.empty((n, 3, 3)) if hessian else None
        for i in range(n):
            ui, ai, hi = self._point(r[i], potential, acceleration, hessian)
            if potential:
                u[i] = ui
            if acceleration:
                a[i] = ai
            if hessian:
                h[i] = hi
        return u, a, h

    def acceleration(self, r):
        """∇U(r) [m/s²] (B.17); fast path for a single (3,) point."""
        r = np.asarray(r, dtype=float)
        if r.shape == (3,):
            return self._point(r, False, True, False)[1]
        return super().acceleration(r)

    def laplacian(self, r):
        """∇²U = −Gρ Σ_f ω_f (B.19): −4πGρ inside, 0 outside [1/s²]."""
        p, single = as_points(r)
        out = -self._g_rho * self.polyhedron.solid_angle_sum(p)
        return out[0] if single else out


# ----------------------------------------------------------------------------- factory
def make_gravity(model, **params):
    """Build a gravity model by name.

    * ``"point_mass"``: ``mu`` [m³/s²];
    * ``"ellipsoid"``: ``a, b, c`` [m], ``density`` [kg/m³], optional ``G``;
    * ``"polyhedron"``: ``polyhedron`` (a :class:`Polyhedron`) or ``obj_path``,
      ``density`` [kg/m³], optional ``G``; with ``obj_path`` the mesh is moved to
      its principal frame (notes §0) unless ``principal_axes=False``.
    """
    model = model.lower()
    if model == "point_mass":
        return PointMassGravity(**params)
    if model == "ellipsoid":
        return EllipsoidGravity(**params)
    if model == "polyhedron":
        params = dict(params)
        poly = params.pop("polyhedron", None)
        path = params.pop("obj_path", None)
        principal = params.pop("principal_axes", True)
        if (poly is None) == (path is None):
            raise ValueError("give exactly one of polyhedron= or obj_path=")
        if poly is None:
            poly = Polyhedron.from_obj(path)
            if principal:
                poly = poly.principal_frame().polyhedron
        return PolyhedronGravity(poly, **params)
    raise ValueError(f"unknown gravity model {model!r}; expected point_mass, ellipsoid or polyhedron")
