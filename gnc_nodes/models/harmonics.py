"""Exterior spherical-harmonic gravity of a small body, and its coefficients from a polyhedron.

Field (Takahashi 2022 Eq. B.11, notes ``takahashi_2022_autonomous_exploration.md`` §1.3; the
(R/r)ⁿ factor that Eq. 2.4 drops restored), in the body-fixed frame::

    U = (μ/r) Σ_{n=0}^{N} Σ_{m=0}^{n} (R/r)ⁿ P̄_nm(sin φ) [C̄_nm cos mλ + S̄_nm sin mλ]

fully normalised (geodesy 4π convention, no Condon-Shortley phase):
P̄_nm = N̄_nm P_nm with N̄_nm = √((2 − δ_0m)(2n + 1)(n − m)!/(n + m)!), C̄_nm = C_nm / N̄_nm
(the thesis's N_nm of App. B is 1/N̄_nm). Valid outside the Brillouin (circumscribing)
sphere; inside it the series diverges and nothing here warns.

Evaluation. Cunningham's (1970) Cartesian solid harmonics V̄_nm + i W̄_nm =
(R/r)^{n+1} P̄_nm(sin φ) e^{imλ} by the normalised column recursion (Takahashi B.21-B.25;
Montenbruck & Gill 2000 §3.2.5 in normalised form): no trigonometric functions and no
singularity at the poles. The recursion is written here rather than taken from scipy because
``scipy.special.lpmv``/``lpmn`` are unnormalised (overflow past degree ~150), carry the
Condon-Shortley phase, and give no pole-free Cartesian derivatives. Derivatives use the exact
identities (∂x ± i∂y) and ∂z of the solid harmonics (Cunningham 1970; Montenbruck & Gill
Eq. 3.33), which turn ∂U/∂x_i into another harmonic series one degree higher: the gradient
and the Hessian are precomputed coefficient sets of degree N + 1 and N + 2, evaluated with
the same recursion (:func:`differentiate_coefficients`).

Coefficients of a constant-density polyhedron. C̄_nm = ∫ (r/R)ⁿ P̄_nm cos mλ dV / ((2n + 1) V)
(S̄ with sin), an integral of a *homogeneous polynomial* of degree n. As in Werner (1997),
"Spherical harmonic coefficients for the potential of a constant-density polyhedron",
Computers & Geosciences 23(10), it reduces to finite sums over the faces; here through the
divergence theorem with Euler's identity r·∇f = n f::

    ∫_V f dV = (1/(n + 3)) Σ_faces (n̂_f·r_f) ∫_face f dA

and each face integral is done by a collapsed (Duffy) Gauss-Legendre product rule that is
exact for polynomials of the degree involved, so the coefficients are exact to rounding for
the given mesh (no sampling or fitting). The mesh must be in the body frame with the origin
at the centre of mass (``Polyhedron.principal_frame()``), otherwise degree-1 terms appear.

:class:`SphericalHarmonicGravity` has the :class:`gnc_nodes.models.gravity.GravityModel`
interface (body frame). :class:`BodyFixedGravity` puts any body-frame gravity model into
:class:`gnc_nodes.models.hill.HillFrameDynamics` on a body that rotates relative to the Hill
frame (:func:`spin_about_hill_z`, or the pole/orbit rotation
:class:`gnc_nodes.models.orientation.PoleOrientation` of the real pole).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from gnc_nodes.models.constants import G as G_DEFAULT
from gnc_nodes.models.gravity import GravityModel
from gnc_nodes.models.hill import AccelerationTerm, body_rotation

__all__ = ["solid_harmonics", "differentiate_coefficients", "normalization_factor",
           "polyhedron_harmonic_coefficients", "brillouin_radius", "SphericalHarmonicGravity",
           "BodyFixedGravity", "spin_about_hill_z", "fixed_rotation"]


# ----------------------------------------------------------------------------- recursion
def normalization_factor(n, m):
    """N̄_nm = √((2 − δ_0m)(2n + 1)(n − m)!/(n + m)!) with P̄_nm = N̄_nm P_nm; C̄ = C / N̄."""
    return math.sqrt((1.0 if m == 0 else 2.0) * (2 * n + 1)
                     * math.exp(math.lgamma(n - m + 1) - math.lgamma(n + m + 1)))


@functools.lru_cache(maxsize=32)
def _recursion_coefficients(degree):
    """(a_nm, b_nm, f_m) of :func:`_column_recursion` up to ``degree`` (b = 0 where n < m + 2)."""
    a = np.zeros((degree + 1, degree + 1))
    b = np.zeros((degree + 1, degree + 1))
    f = np.zeros(degree + 1)
    for m in range(degree + 1):
        if m > 0:
            f[m] = math.sqrt(3.0) if m == 1 else math.sqrt((2 * m + 1) / (2.0 * m))
        for n in range(m + 1, degree + 1):
            a[n, m] = math.sqrt((2 * n - 1) * (2 * n + 1) / ((n - m) * (n + m)))
            if n >= m + 2:
                b[n, m] = math.sqrt((2 * n + 1) * (n + m - 1) * (n - m - 1)
                                    / ((2 * n - 3) * (n + m) * (n - m)))
    return a, b, f


def _column_recursion(x0, y0, z0, rho, v00, degree):
    """Normalised Cunningham recursion; x0, y0, z0, rho, v00 (k,) -> V̄, W̄ (k, N+1, N+1).

    Exterior: x0 = R x/r², ρ = R²/r², V̄00 = R/r gives (R/r)^{n+1} P̄_nm {cos, sin}(mλ).
    Interior: x0 = x/R, ρ = r²/R², V̄00 = 1 gives (r/R)ⁿ P̄_nm {cos, sin}(mλ).
    Sectoral: V̄_mm = f_m (x0 V̄ − y0 W̄)_{m−1,m−1}, f_1 = √3, f_m = √((2m+1)/(2m));
    column: V̄_nm = a_nm z0 V̄_{n−1,m} − b_nm ρ V̄_{n−2,m} with a_nm = √((2n−1)(2n+1)/((n−m)(n+m))),
    b_nm = √((2n+1)(n+m−1)(n−m−1)/((2n−3)(n+m)(n−m))) — the standard, stable forward
    column recursion of fully normalised functions.
    """
    k = len(x0)
    a_nm, b_nm, f_m = _recursion_coefficients(degree)
    v = np.zeros((k, degree + 1, degree + 1))
    w = np.zeros((k, degree + 1, degree + 1))
    v[:, 0, 0] = v00
    z0c, rhoc = z0[:, None], rho[:, None]
    # row by row: row n needs rows n−1 and n−2 only, so each row is a few array operations
    # over all its orders m < n at once, plus the sectoral term (same arithmetic as the column
    # form, ~5× fewer numpy calls for one point)
    for n in range(1, degree + 1):
        if n >= 2:
            v[:, n, :n] = a_nm[n, :n] * z0c * v[:, n - 1, :n] - b_nm[n, :n] * rhoc * v[:, n - 2, :n]
            w[:, n, :n] = a_nm[n, :n] * z0c * w[:, n - 1, :n] - b_nm[n, :n] * rhoc * w[:, n - 2, :n]
        else:
            v[:, 1, 0] = a_nm[1, 0] * z0 * v[:, 0, 0]
        vp, wp = v[:, n - 1, n - 1], w[:, n - 1, n - 1]
        v[:, n, n] = f_m[n] * (x0 * vp - y0 * wp)
        w[:, n, n] = f_m[n] * (x0 * wp + y0 * vp)
    return v, w


def solid_harmonics(points, degree, reference_radius, exterior=True):
    """Normalised solid harmonics at (k, 3) body-frame points [m] -> (V̄, W̄), each (k, N+1, N+1).

    exterior=True: (R/r)^{n+1} P̄_nm(sin φ) {cos, sin}(mλ); False: (r/R)ⁿ P̄_nm {cos, sin}(mλ).
    Entries with m > n are zero.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    big_r = float(reference_radius)
    r2 = x * x + y * y + z * z
    if exterior:
        s = big_r / r2
        return _column_recursion(s * x, s * y, s * z, big_r * s, np.sqrt(big_r * s), degree)
    s = 1.0 / big_r
    return _column_recursion(s * x, s * y, s * z, r2 * s * s, np.ones(len(p)), degree)


def differentiate_coefficients(c_bar, s_bar, axis):
    """Coefficients (C̄', S̄') (N+2, N+2) with ∂/∂x_axis Σ C̄V̄ + S̄W̄ = (1/R) Σ C̄'V̄ + S̄'W̄.

    Exact identities of the exterior solid harmonics Y_nm = V_nm + i W_nm (unnormalised,
    Cunningham 1970; Montenbruck & Gill Eq. 3.33):
    R(∂x + i∂y) Y_nm = −Y_{n+1,m+1}, R(∂x − i∂y) Y_nm = (n−m+2)(n−m+1) Y_{n+1,m−1} (m ≥ 1),
    R ∂z Y_nm = −(n−m+1) Y_{n+1,m}; the m = 0 column follows from Y_n0 being real. The
    normalisation ratios N̄_nm/N̄_{n+1,m'} are written in closed form (no factorials).
    axis: 0, 1, 2 for x, y, z.
    """
    c_bar = np.asarray(c_bar, float)
    s_bar = np.asarray(s_bar, float)
    deg = c_bar.shape[0] - 1
    c_out = np.zeros((deg + 2, deg + 2))
    s_out = np.zeros((deg + 2, deg + 2))
    for n in range(deg + 1):
        for m in range(n + 1):
            c, s = c_bar[n, m], s_bar[n, m]
            if c == 0.0 and s == 0.0:
                continue
            if axis == 2:
                f = (n - m + 1) * math.sqrt((2 * n + 1) * (n + m + 1) / ((2 * n + 3) * (n - m + 1)))
                c_out[n + 1, m] -= f * c
                s_out[n + 1, m] -= f * s
                continue
            up = math.sqrt((1.0 if m == 0 else 2.0) * (2 * n + 1) * (n + m + 2) * (n + m + 1)
                           / (2.0 * (2 * n + 3)))                     # N̄_nm / N̄_{n+1,m+1}
            if m == 0:
                if axis == 0:
                    c_out[n + 1, 1] -= up * c                          # ∂x V_n0 = −V_{n+1,1}/R
                else:
                    s_out[n + 1, 1] -= up * c                          # ∂y V_n0 = −W_{n+1,1}/R
                continue
            kk = (n - m + 2) * (n - m + 1)
            down = 0.5 * kk * math.sqrt(2.0 * (2 * n + 1) / ((1.0 if m == 1 else 2.0)
                                                              * (2 * n + 3) * kk))
            half_up = 0.5 * up
            if axis == 0:   # ∂x V = ½(−V⁺ + k V⁻), ∂x W = ½(−W⁺ + k W⁻)
                c_out[n + 1, m + 1] -= half_up * c
                s_out[n + 1, m + 1] -= half_up * s
                c_out[n + 1, m - 1] += down * c
                if m > 1:
                    s_out[n + 1, m - 1] += down * s
            else:           # ∂y V = ½(−W⁺ − k W⁻), ∂y W = ½(V⁺ + k V⁻)
                s_out[n + 1, m + 1] -= half_up * c
                c_out[n + 1, m + 1] += half_up * s
                if m > 1:
                    s_out[n + 1, m - 1] -= down * c
                c_out[n + 1, m - 1] += down * s
    return c_out, s_out


# ----------------------------------------------------------------------------- polyhedron
def _triangle_rule(order):
    """Collapsed Gauss-Legendre rule on the unit triangle, exact for total degree ≤ order.

    Returns (b1, b2, b3, w) barycentric weights (q,) and weights summing to 1 (area-normalised).
    Duffy map: p = (1 − u) p0 + u[(1 − v) p1 + v p2], dA = 2A u du dv; a degree-d polynomial
    becomes degree d + 1 in u and d in v, so k = ⌈(order + 2)/2⌉ points per direction suffice.
    """
    k = (order + 3) // 2
    g, gw = np.polynomial.legendre.leggauss(k)
    g, gw = 0.5 * (g + 1.0), 0.5 * gw
    u, v = np.meshgrid(g, g, indexing="ij")
    wu, wv = np.meshgrid(gw, gw, indexing="ij")
    u, v, w = u.ravel(), v.ravel(), (2.0 * wu * wv * u).ravel()
    return 1.0 - u, u * (1.0 - v), u * v, w


def polyhedron_harmonic_coefficients(polyhedron, degree, reference_radius, chunk_points=20000):
    """Normalised (C̄, S̄) (N+1, N+1) of a constant-density polyhedron about its own origin.

    polyhedron: :class:`gnc_nodes.models.shape.Polyhedron` in the body frame, origin at the
    centre of mass; reference_radius R [m]. C̄00 = 1; C̄_nm = ∫ (r/R)ⁿ P̄_nm cos mλ dV/((2n+1)V)
    evaluated exactly (divergence theorem + exact face quadrature; module docstring, after
    Werner 1997). Cost: F · ⌈(N+3)/2⌉² points, each with the (N+1)² recursion.
    """
    poly = polyhedron
    b1, b2, b3, w = _triangle_rule(degree)
    verts = poly.vertices[poly.faces]                                  # (F, 3, 3)
    heights = poly.face_offsets                                        # n̂_f · r_f
    face_w = (poly.face_areas * heights)[:, None] * w[None, :]         # (F, q)
    pts = (b1[None, :, None] * verts[:, None, 0] + b2[None, :, None] * verts[:, None, 1]
           + b3[None, :, None] * verts[:, None, 2]).reshape(-1, 3)
    weights = face_w.ravel()
    c_sum = np.zeros((degree + 1, degree + 1))
    s_sum = np.zeros((degree + 1, degree + 1))
    for start in range(0, len(pts), chunk_points):
        sl = slice(start, start + chunk_points)
        v, wv = solid_harmonics(pts[sl], degree, reference_radius, exterior=False)
        c_sum += np.einsum("k,knm->nm", weights[sl], v)
        s_sum += np.einsum("k,knm->nm", weights[sl], wv)
    n = np.arange(degree + 1)[:, None]
    scale = 1.0 / ((n + 3.0) * (2.0 * n + 1.0) * poly.volume)
    tri = np.tril(np.ones((degree + 1, degree + 1)))
    return c_sum * scale * tri, s_sum * scale * tri


# ----------------------------------------------------------------------------- field
class SphericalHarmonicGravity(GravityModel):
    """Exterior SH field (body frame) with the GravityModel interface (U positive, ∇U, ∂²U).

    mu [m³/s²], reference_radius R [m], c_bar/s_bar fully normalised (N+1, N+1) lower
    triangular (C̄00 = 1 includes the central term; set it to 0 for the perturbation only).
    Vectorised over points: one recursion to degree N (+1 for ∇U, +2 for ∂²U) per call.
    """

    def __init__(self, mu, reference_radius, c_bar, s_bar):
        self.mu = float(mu)
        self.reference_radius = float(reference_radius)
        c_bar = np.array(c_bar, dtype=float)
        s_bar = np.array(s_bar, dtype=float)
        if c_bar.ndim != 2 or c_bar.shape[0] != c_bar.shape[1] or s_bar.shape != c_bar.shape:
            raise ValueError("c_bar and s_bar must be square (N+1, N+1) arrays of equal shape")
        self.c_bar, self.s_bar = np.tril(c_bar), np.tril(s_bar)
        self.degree = c_bar.shape[0] - 1
        n2 = self.degree + 2
        grad = [differentiate_coefficients(self.c_bar, self.s_bar, i) for i in range(3)]
        self._grad_c = np.stack([_pad(g[0], n2) for g in grad])        # (3, N+3, N+3)
        self._grad_s = np.stack([_pad(g[1], n2) for g in grad])
        hc, hs = np.zeros((3, 3, n2 + 1, n2 + 1)), np.zeros((3, 3, n2 + 1, n2 + 1))
        for i in range(3):
            for j in range(i, 3):
                cij, sij = differentiate_coefficients(grad[i][0], grad[i][1], j)
                hc[i, j] = hc[j, i] = cij
                hs[i, j] = hs[j, i] = sij
        self._hess_c, self._hess_s = hc, hs

    @classmethod
    def from_polyhedron(cls, polyhedron, degree, reference_radius=None, mu=None, density=None,
                        G=G_DEFAULT):
        """Field of a constant-density polyhedron (:func:`polyhedron_harmonic_coefficients`).

        Give mu [m³/s²] or density [kg/m³] (μ = G ρ V). reference_radius defaults to the
        Brillouin radius (largest vertex distance from the origin) [m].
        """
        if (mu is None) == (density is None):
            raise ValueError("give exactly one of mu= or density=")
        if mu is None:
            mu = G * density * polyhedron.volume
        if reference_radius is None:
            reference_radius = brillouin_radius(polyhedron)
        c_bar, s_bar = polyhedron_harmonic_coefficients(polyhedron, degree, reference_radius)
        return cls(mu, reference_radius, c_bar, s_bar)

    def __repr__(self):
        return (f"SphericalHarmonicGravity(mu={self.mu!r}, reference_radius="
                f"{self.reference_radius!r}, degree={self.degree})")

    @classmethod
    def zonal(cls, mu, reference_radius, unnormalized_zonals, central=False):
        """Axisymmetric field from unnormalised zonal coefficients {n: C_n0} (C20 = −J2), e.g.
        the J2 + J3 model of Takahashi Eqs. (3.3)-(3.4); without ``central`` the point-mass
        term is left out (C̄00 = 0), the perturbation only."""
        degree = max(int(n) for n in unnormalized_zonals)
        c_bar = np.zeros((degree + 1, degree + 1))
        c_bar[0, 0] = 1.0 if central else 0.0
        for n, c_n0 in unnormalized_zonals.items():
            c_bar[int(n), 0] = float(c_n0) / normalization_factor(int(n), 0)
        return cls(mu, reference_radius, c_bar, np.zeros_like(c_bar))

    def truncated(self, degree):
        """The same field to a lower degree and order."""
        d = int(degree) + 1
        return SphericalHarmonicGravity(self.mu, self.reference_radius, self.c_bar[:d, :d],
                                        self.s_bar[:d, :d])

    def unnormalized(self):
        """(C, S) unnormalised: C_nm = N̄_nm C̄_nm (e.g. C20 = −J2)."""
        deg = self.degree
        f = np.array([[normalization_factor(n, m) if m <= n else 0.0 for m in range(deg + 1)]
                      for n in range(deg + 1)])
        return self.c_bar * f, self.s_bar * f

    def _evaluate(self, r, potential, acceleration, hessian):
        big_r = self.reference_radius
        top = self.degree + (2 if hessian else 1 if acceleration else 0)
        v, w = solid_harmonics(r, top, big_r, exterior=True)
        u = a = h = None
        d = self.degree + 1
        if potential:
            u = (self.mu / big_r) * (np.einsum("knm,nm->k", v[:, :d, :d], self.c_bar)
                                     + np.einsum("knm,nm->k", w[:, :d, :d], self.s_bar))
        if acceleration:
            d1 = d + 1
            a = (self.mu / big_r**2) * (np.einsum("knm,inm->ki", v[:, :d1, :d1], self._grad_c)
                                        + np.einsum("knm,inm->ki", w[:, :d1, :d1], self._grad_s))
        if hessian:
            h = (self.mu / big_r**3) * (np.einsum("knm,ijnm->kij", v, self._hess_c)
                                        + np.einsum("knm,ijnm->kij", w, self._hess_s))
        return u, a, h


def _pad(arr, size):
    out = np.zeros((size, size))
    out[:arr.shape[0], :arr.shape[1]] = arr
    return out


def brillouin_radius(polyhedron):
    """Radius of the smallest origin-centred sphere enclosing the mesh [m] (largest vertex norm)."""
    return float(np.sqrt(np.einsum("ij,ij->i", polyhedron.vertices, polyhedron.vertices).max()))


# ----------------------------------------------------------------------------- Hill-frame term
def spin_about_hill_z(spin_rate_rad_s, spin_angle_at_epoch_rad=0.0):
    """Rotation callable (t, orbit) -> R_HB (3, 3) of a body spinning about the Hill ẑ.

    Same convention as :func:`gnc_nodes.models.hill.body_rotation` (prograde spin at ω
    relative to the Hill frame) and :class:`gnc_nodes.models.hill.DegreeTwoGravity`.
    """
    return lambda t, orbit: body_rotation(spin_rate_rad_s, t, spin_angle_at_epoch_rad)


def fixed_rotation(rotation_hill_from_body):
    """Rotation callable (t, orbit) -> the constant R_HB (3, 3), for a body whose field is
    axisymmetric about its pole (spin irrelevant) or that does not turn in the Hill frame."""
    rot = np.array(rotation_hill_from_body, dtype=float)
    return lambda t, orbit: rot


class BodyFixedGravity(AccelerationTerm):
    """A body-frame gravity model (any GravityModel) as a Hill-frame acceleration term.

    rotation: callable (t, orbit) -> R_HB (3, 3) with r_Hill = R_HB r_body (e.g.
    :func:`spin_about_hill_z`, or a :class:`gnc_nodes.models.orientation.PoleOrientation`
    such as ``SmallBodyParameters.hill_from_body``'s). Acceleration
    R ∇U(Rᵀ r); partials ∂a/∂r = R ∂²U Rᵀ (gravity does not depend on velocity).
    """

    def __init__(self, gravity, rotation):
        self.gravity = gravity
        self.rotation = rotation
        self.mu = gravity.mu

    def acceleration(self, t, r, v, orbit):
        rot = np.asarray(self.rotation(t, orbit), float)
        acc = self.gravity.evaluate(np.asarray(r, float) @ rot, False, True, False)[1]
        return np.atleast_2d(acc) @ rot.T

    def partials(self, t, r, v, orbit):
        rot = np.asarray(self.rotation(t, orbit), float)
        hess = self.gravity.evaluate(np.asarray(r, float) @ rot, False, False, True)[2]
        hess = hess.reshape(-1, 3, 3)
        return np.einsum("ij,kjl,ml->kim", rot, hess, rot), None
