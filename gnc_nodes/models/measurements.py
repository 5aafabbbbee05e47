"""Measurement models shared by the sensor simulators and the navigation filter.

One home for each model (Broschart 2006 §2.4, reference notes §3):

* single-beam altimeter: range along a fixed body-fixed boresight s_hat to the
  shape model (Eqs. 2.38-2.42) and its position Jacobian;
* optical navigation: unit vector from the body centre of mass to the
  spacecraft (§2.4.3, Eqs. 5.30-5.31), its Jacobian, a 2-dof tangent-plane
  residual for filter updates, and isotropic angular noise for simulation.

All vectors are in the small-body-fixed rotating frame, lengths in m, angles
in rad. The ray casting itself is the shape model's job
(:mod:`gnc_nodes.models.shape`); this module only calls it.
"""
import numpy as np

_I3 = np.eye(3)


# --------------------------------------------------------------------------- altimeter
def altimeter_range_normal(shape, r, boresight):
    """Altimeter range h [m] and surface normal n_hat at the hit point (Eqs. 2.38-2.42).

    shape: object with ``ray_cast(origins (N,3), directions (N,3)) -> (ranges, normals)``.
    r: spacecraft position [m], (3,) or (N, 3); boresight: unit s_hat (3,) or (N, 3),
    pointing toward the surface. Misses give NaN. Returns scalars/(3,) for a
    single (3,) position, else (N,) and (N, 3).
    """
    r = np.asarray(r, float)
    single = r.ndim == 1
    origins = np.atleast_2d(r)
    dirs = np.broadcast_to(np.asarray(boresight, float), origins.shape)
    ranges, normals = shape.ray_cast(origins, np.ascontiguousarray(dirs))
    ranges = np.asarray(ranges, float)
    normals = np.asarray(normals, float)
    if single:
        return float(ranges[0]), normals[0]
    return ranges, normals


def altimeter_range(shape, r, boresight):
    """Altimeter range h [m] along fixed body-fixed boresight s_hat (Eq. 2.40/2.42); NaN on a miss."""
    return altimeter_range_normal(shape, r, boresight)[0]


def altimeter_predict(shape, r, boresight, hint=None):
    """Fast single-ray prediction for the filter: ``(range [m], normal (3,), hint)``.

    Calls ``shape.ray_cast_cached(origin, direction, hint_face)`` (scalar Eq. 2.40 for
    the ellipsoid; local face cache for a polyhedron, Broschart §2.4.1), which equals
    ``shape.ray_cast``. ``hint`` is the face index to start from (None if unknown);
    the returned hint is None on a miss. NaN range on a miss.
    """
    h, n, face = shape.ray_cast_cached(r, boresight, hint)
    return float(h), np.asarray(n, float), (face if face is not None and face >= 0 else None)


def altimeter_jacobian(range_m, normal, boresight):
    """dh/dr = -n_hat / (n_hat . s_hat) [m/m], shape (3,) or (N, 3).

    From differentiating the facet-plane intersection n.(r + h s) = C
    (Eqs. 2.41-2.42); exact for a planar facet, first order for a curved
    surface. ``range_m`` is accepted for call symmetry and used only to flag a
    miss: NaN range gives a NaN Jacobian.
    """
    n = np.asarray(normal, float)
    s = np.asarray(boresight, float)
    ns = np.sum(n * s, axis=-1)
    jac = -n / ns[..., None]
    miss = np.isnan(np.asarray(range_m, float))
    return np.where(miss[..., None], np.nan, jac)


def altitude_rate(velocity, normal, boresight):
    """Altitude rate h_dot = -(v . n_hat) / (s_hat . n_hat) [m/s] (Eq. 2.46); broadcasts over (N, 3)."""
    v = np.asarray(velocity, float)
    n = np.asarray(normal, float)
    return -np.sum(v * n, axis=-1) / np.sum(np.asarray(boresight, float) * n, axis=-1)


# --------------------------------------------------------------------------- optical
def optical_direction(r):
    """Unit vector o_hat = r / |r| from the body CM to the spacecraft (§2.4.3); (3,) or (N, 3)."""
    r = np.asarray(r, float)
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def optical_jacobian(r):
    """d o_hat / d r = (I - o o^T) / |r| [1/m], (3, 3) or (N, 3, 3)."""
    r = np.asarray(r, float)
    rn = np.linalg.norm(r, axis=-1)
    u = r / rn[..., None]
    return (_I3 - u[..., :, None] * u[..., None, :]) / rn[..., None, None]


def tangent_basis(u):
    """Two unit vectors orthogonal to unit u (rows e1, e2 with e1 x e2 = u); (2, 3) or (N, 2, 3).

    e1 is built from the coordinate axis least aligned with u, so the basis is
    well conditioned for any direction.
    """
    u = np.asarray(u, float)
    if u.ndim == 1:
        return _tangent_basis_single(u)
    axis = np.zeros_like(u)
    axis[np.arange(len(u)), np.argmin(np.abs(u), axis=1)] = 1.0
    e1 = np.cross(axis, u)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(u, e1)
    return np.stack([e1, e2], axis=1)


def _tangent_basis_single(u):
    """Same construction as :func:`tangent_basis` for one (3,) vector, in Python floats."""
    ux, uy, uz = u.tolist()
    ax, ay, az = abs(ux), abs(uy), abs(uz)
    if ax <= ay and ax <= az:          # axis x: e1 = x_hat cross u
        e1 = (0.0, -uz, uy)
    elif ay <= az:                     # axis y: e1 = y_hat cross u
        e1 = (uz, 0.0, -ux)
    else:                              # axis z: e1 = z_hat cross u
        e1 = (-uy, ux, 0.0)
    inv = 1.0 / (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]) ** 0.5
    e1x, e1y, e1z = e1[0] * inv, e1[1] * inv, e1[2] * inv
    return np.array(((e1x, e1y, e1z),
                     (uy * e1z - uz * e1y, uz * e1x - ux * e1z, ux * e1y - uy * e1x)))


def optical_residual(z, u_pred, basis=None):
    """2-dof tangent-plane residual [rad] of measured unit vector z about predicted u_pred.

    Log-map coordinates: the geodesic angle from u_pred to z resolved on the
    tangent basis (e1, e2) of u_pred, so a measurement generated by
    :func:`perturb_direction` has residual exactly (sigma n1, sigma n2) in
    that basis. Returns ``(residual (2,), basis (2, 3))``; the matching
    Jacobian w.r.t. position is ``basis / |r|`` (= basis @ optical_jacobian).
    """
    if basis is None:
        basis = tangent_basis(u_pred)
    p = basis @ z
    p0, p1 = p.tolist()
    sin_a = (p0 * p0 + p1 * p1) ** 0.5
    if sin_a > 0.0:
        p *= np.arctan2(sin_a, float(u_pred @ z)) / sin_a
    return p, basis


def perturb_direction(u, sigma, rng):
    """Unit vector(s) rotated from u by isotropic angular noise, 1-sigma ``sigma`` [rad] per axis.

    Draws delta = sigma (n1 e1 + n2 e2), n ~ N(0, 1), in the tangent plane of
    u and applies the exact rotation exp(delta) on the sphere:
    z = cos|delta| u + sin|delta| delta/|delta|. u: (3,) or (N, 3);
    rng: numpy Generator.
    """
    u = np.asarray(u, float)
    uu = optical_direction(np.atleast_2d(u))
    basis = tangent_basis(uu)                         # (N, 2, 3)
    n = rng.standard_normal((len(uu), 2)) * sigma
    delta = np.einsum("ni,nij->nj", n, basis)
    ang = np.linalg.norm(delta, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        sinc = np.where(ang > 0.0, np.sin(ang) / ang, 1.0)
    z = np.cos(ang) * uu + sinc * delta
    return z[0] if u.ndim == 1 else z
