"""Touchdown detection against the small-body shape (Broschart 2006 §6.2, §6.5, §6.6.3).

The surface is described by a continuous *signed radial altitude*

    g(r) = |r| − R_s(r̂)      [m], < 0 inside, 0 on the surface, > 0 outside,

R_s(û) the distance from the centre to the (outermost) surface along û. Ellipsoid:
R_s = 1/sqrt(ûᵀEû) (Eq. 2.1, :meth:`Ellipsoid.radial_altitude`). Polyhedron: a ray cast
(Eqs. 2.41–2.42) inward along −û from a point outside the bounding sphere. g is a length,
so a root of g refined to ``tol_m`` is a touchdown point within ``tol_m`` of the surface.

Two ways to find the first contact:

* :func:`touchdown_event` — a terminal ``solve_ivp`` event on g (direction −1), to be passed
  to the integrator (root refined by solve_ivp to ~1e-12 relative in time);
* :func:`find_touchdown` — on propagated knots (t, r, v[, a]) (e.g. a
  :class:`~gnc_nodes.truth.propagator.Propagation`): the first knot inside, then bisection of
  g on the quintic (or cubic, without ``a``) Hermite interpolation of the bracketing interval
  down to |g| < tol_m (default 0.1 mm). A crossing *and* re-exit between two outside knots
  (a grazing touch shorter than one step) is not seen; bound the step (``max_step``) if that
  matters.

The touchdown velocity is the body-fixed velocity, i.e. relative to the rotating surface,
split along the outward surface normal at the contact point (v_n < 0 when moving into the
surface) and the tangent plane. Units: s, m, m/s; small-body-fixed rotating frame.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from gnc_nodes.models.shape import Ellipsoid
from gnc_nodes.models.trajectory import HermiteTrajectory

__all__ = ["Touchdown", "radial_altitude", "surface_normal_at", "touchdown_event",
           "touchdown_from_state", "find_touchdown"]


class Touchdown(NamedTuple):
    """First contact with the surface.

    t [s]; r (3,) [m] contact point (|g(r)| < tol); normal (3,) outward unit surface normal
    there; v (3,) [m/s] body-fixed velocity (relative to the rotating surface); v_normal
    [m/s] = v·n̂ (negative: into the surface); v_tangential [m/s] = |v − (v·n̂)n̂|; speed
    [m/s] = |v|; target (3,) [m] or None; miss_distance [m] = |r − target| (NaN without a
    target).
    """
    t: float
    r: np.ndarray
    normal: np.ndarray
    v: np.ndarray
    v_normal: float
    v_tangential: float
    speed: float
    target: Optional[np.ndarray]
    miss_distance: float


def _is_ellipsoid(shape):
    return isinstance(shape, Ellipsoid) or (hasattr(shape, "semi_axes")
                                            and hasattr(shape, "radial_altitude"))


def _bounding_radius(shape):
    if _is_ellipsoid(shape):
        return float(np.max(shape.semi_axes))
    return float(np.max(np.linalg.norm(np.asarray(shape.vertices, float), axis=1)))


def radial_altitude(shape, r):
    """Signed radial altitude g(r) = |r| − R_s(r̂) [m] (< 0 inside); r (3,) -> float, (N, 3) -> (N,).

    Ellipsoid: closed form. Polyhedron (``ray_cast``, ``vertices``): inward ray cast along −r̂
    from 1.5× the bounding radius; the first face hit is the outermost surface on that radial
    line (for a non-star-shaped body g jumps where the radial line re-enters).
    """
    r = np.asarray(r, float)
    single = r.ndim == 1
    p = np.atleast_2d(r)
    if _is_ellipsoid(shape):
        g = np.asarray(shape.radial_altitude(p), float)
    else:
        rn = np.linalg.norm(p, axis=1)
        u = p / rn[:, None]
        r_far = 1.5 * _bounding_radius(shape)
        rng, _ = shape.ray_cast(np.ascontiguousarray(r_far * u), np.ascontiguousarray(-u))
        g = rn - (r_far - np.asarray(rng, float))
    return float(g[0]) if single else g


def surface_normal_at(shape, r):
    """Outward unit surface normal at (or radially below/above) the point r (3,).

    Ellipsoid: Eρ/|Eρ| (Eq. 2.3) at the radial projection ρ of r onto the surface.
    Polyhedron: normal of the face hit by the inward radial ray (as :func:`radial_altitude`).
    """
    r = np.asarray(r, float).reshape(3)
    if _is_ellipsoid(shape):
        u = r / np.linalg.norm(r)
        rho = u / math.sqrt(float(u ** 2 @ (1.0 / shape.semi_axes ** 2)))
        return np.asarray(shape.surface_normal(rho), float)
    u = r / np.linalg.norm(r)
    r_far = 1.5 * _bounding_radius(shape)
    _, n = shape.ray_cast(r_far * u, -u)
    return np.asarray(n, float)


def touchdown_event(shape):
    """Terminal solve_ivp event ``ev(t, y)`` = g(y[:3]) with direction −1 (entering the shape)."""
    if _is_ellipsoid(shape):
        wx, wy, wz = (1.0 / np.asarray(shape.semi_axes, float) ** 2).tolist()

        def ev(t, y):                               # |r| − R_s(r̂) = |r|(1 − 1/sqrt(rᵀEr))
            x, yy, z = float(y[0]), float(y[1]), float(y[2])
            q = wx * x * x + wy * yy * yy + wz * z * z
            return math.sqrt(x * x + yy * yy + z * z) * (1.0 - 1.0 / math.sqrt(q))
    else:
        def ev(t, y):
            return radial_altitude(shape, np.asarray(y[:3], float))
    ev.terminal = True
    ev.direction = -1.0
    return ev


def touchdown_from_state(t, r, v, shape, target=None) -> Touchdown:
    """:class:`Touchdown` from a state (t [s], r (3,) [m], v (3,) [m/s]) on the surface."""
    r = np.array(r, float).reshape(3)
    v = np.array(v, float).reshape(3)
    n = surface_normal_at(shape, r)
    vn = float(v @ n)
    vt = float(np.linalg.norm(v - vn * n))
    tgt = None if target is None else np.array(target, float).reshape(3)
    miss = math.nan if tgt is None else float(np.linalg.norm(r - tgt))
    return Touchdown(float(t), r, n, v, vn, vt, float(np.linalg.norm(v)), tgt, miss)


def find_touchdown(t, r=None, v=None, shape=None, a=None, *, target=None, tol_m=1e-4,
                   max_iter=200) -> Optional[Touchdown]:
    """First surface contact along propagated knots, or None if every knot is outside.

    ``t`` may be a :class:`~gnc_nodes.truth.propagator.Propagation` (then r, v, a are taken
    from it) or knot times (K,) [s] with r, v (K, 3) [m, m/s] and optionally a (K, 3) [m/s²].
    Bisection of g (:func:`radial_altitude`) on the Hermite interpolant of the bracketing
    interval until |g| < tol_m [m] on the outside side (the interpolant's own error is that of
    the integrator, ~atol). target (3,): point for the miss distance.
    """
    if hasattr(t, "r") and hasattr(t, "v") and hasattr(t, "t"):
        prop = t
        t, r, v = prop.t, prop.r, prop.v
        a = getattr(prop, "a", None) if a is None else a
    if shape is None:
        raise ValueError("shape is required")
    t = np.asarray(t, float).reshape(-1)
    r = np.asarray(r, float).reshape(-1, 3)
    v = np.asarray(v, float).reshape(-1, 3)
    g = np.asarray(radial_altitude(shape, r), float)
    inside = np.flatnonzero(g <= 0.0)
    if len(inside) == 0:
        return None
    k = int(inside[0])
    if k == 0:
        return touchdown_from_state(t[0], r[0], v[0], shape, target)
    j = k - 1
    while j > 0 and t[j] == t[k]:                  # skip a duplicated switch knot
        j -= 1
    if t[j] == t[k]:
        return touchdown_from_state(t[k], r[k], v[k], shape, target)
    if a is not None:
        seg_a = np.asarray(a, float).reshape(-1, 3)[[j, k]]
    else:                                          # cubic Hermite of (r, v): its end accelerations
        h = t[k] - t[j]
        d = r[k] - r[j] - v[j] * h
        e = v[k] - v[j]
        c2 = (3.0 * d - e * h) / h ** 2
        c3 = (e * h - 2.0 * d) / h ** 3
        seg_a = np.stack([2.0 * c2, 2.0 * c2 + 6.0 * c3 * h])
    traj = HermiteTrajectory(t[[j, k]], r[[j, k]], v[[j, k]], seg_a)
    lo, hi = float(t[j]), float(t[k])              # g(lo) > 0 >= g(hi)
    p_lo, v_lo = r[j], v[j]
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        p, vel = traj.sample(mid)
        gm = radial_altitude(shape, p)
        if gm > 0.0:
            lo, p_lo, v_lo = mid, p, vel
            if gm < tol_m:
                break
        else:
            hi = mid
        if hi - lo <= 1e-12 * max(1.0, abs(hi)):
            break
    return touchdown_from_state(lo, p_lo, v_lo, shape, target)
