"""Quintic Hermite interpolation of propagated knots (t, r, v, a).

On each knot interval [t_k, t_k+1] with h = t_k+1 − t_k > 0 the position is the
unique quintic that matches r, v and a at both ends; the velocity is its exact
derivative, so r and v are C¹/C⁰-consistent and continuous across knots, while
the acceleration may jump at repeated knot times (thrust switches).

Accuracy: for a C⁶ trajectory the interpolation error is
|r(t) − p(t)| ≤ h⁶ max|r⁽⁶⁾| · s³(1−s)³/720 ≤ h⁶ max|r⁽⁶⁾| / 46080 (s = (t − t_k)/h),
and O(h⁵) for the velocity, on top of the error of the knot data themselves
(integrator tolerance). With DOP853 steps of ≲ 1/100 of the local dynamical time
(1/ω, √(r³/μ)) the interpolation error is far below the integration error; bound
the step (``max_step`` of the propagator) if sparse knots are a concern.
"""
from __future__ import annotations

import numpy as np

__all__ = ["HermiteTrajectory"]


class HermiteTrajectory:
    """Piecewise quintic Hermite trajectory through knots.

    t (K,) non-decreasing [s] (equal consecutive times mark an acceleration
    discontinuity; the zero-length interval is skipped), r, v, a (K, 3) [m, m/s, m/s²].
    """

    def __init__(self, t, r, v, a):
        t = np.asarray(t, dtype=float).reshape(-1)
        r, v, a = (np.asarray(x, dtype=float).reshape(-1, 3) for x in (r, v, a))
        if not (len(t) == len(r) == len(v) == len(a)) or len(t) < 2:
            raise ValueError("need at least 2 knots with matching t, r, v, a lengths")
        dt = np.diff(t)
        if np.any(dt < 0) or not np.all(np.isfinite(t)):
            raise ValueError("knot times must be finite and non-decreasing")
        k = np.flatnonzero(dt > 0)                     # non-degenerate intervals
        if len(k) == 0:
            raise ValueError("all knot times are equal")
        self.t = t
        self._start = t[k]
        h = dt[k][:, None]
        p0, v0, a0 = r[k], v[k], a[k]
        p1, v1, a1 = r[k + 1], v[k + 1], a[k + 1]
        # p(s) = p0 + h v0 s + ½h² a0 s² + c3 s³ + c4 s⁴ + c5 s⁵, s ∈ [0, 1]
        d = p1 - p0 - h * v0 - 0.5 * h * h * a0
        dv = h * (v1 - v0) - h * h * a0
        da = h * h * (a1 - a0)
        self._h = h[:, 0]
        self._coef = np.stack([p0, h * v0, 0.5 * h * h * a0,
                               10.0 * d - 4.0 * dv + 0.5 * da,
                               -15.0 * d + 7.0 * dv - da,
                               6.0 * d - 3.0 * dv + 0.5 * da], axis=1)   # (M, 6, 3)

    @property
    def t_start(self):
        return float(self.t[0])

    @property
    def t_end(self):
        return float(self.t[-1])

    def sample(self, times):
        """Position (M, 3) [m] and velocity (M, 3) [m/s] at ``times`` (M,) (or a scalar).

        Raises ValueError for times outside [t[0], t[-1]].
        """
        tq = np.asarray(times, dtype=float)
        scalar = tq.ndim == 0
        tq = tq.reshape(-1)
        if tq.size and (np.min(tq) < self.t[0] or np.max(tq) > self.t[-1] or np.any(np.isnan(tq))):
            raise ValueError(f"sample times must lie in [{self.t[0]}, {self.t[-1]}]")
        j = np.clip(np.searchsorted(self._start, tq, side="right") - 1, 0, len(self._start) - 1)
        h = self._h[j]
        s = ((tq - self._start[j]) / h)[:, None]
        c = self._coef[j]
        pos = c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * (c[:, 3] + s * (c[:, 4] + s * c[:, 5]))))
        dps = c[:, 1] + s * (2.0 * c[:, 2] + s * (3.0 * c[:, 3] + s * (4.0 * c[:, 4] + s * 5.0 * c[:, 5])))
        vel = dps / h[:, None]
        return (pos[0], vel[0]) if scalar else (pos, vel)
