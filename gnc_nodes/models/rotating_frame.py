"""Two-body dynamics in the frame of a uniformly rotating small body (Broschart 2006 §2.3.1).

Frame: small-body-fixed, origin at the centre of mass, +z = spin axis (maximum
inertia), angular velocity ω = ω ẑ (notes §0). Positions [m], velocities [m/s],
thrust T is an acceleration [m/s²] held constant in this rotating frame.

    r̈ = ∇U − 2ω×ṙ − ω×(ω×r) + T                                  (Eq. 2.14)
    J  = ½|ṙ|² − ½ω²(x² + y²) − U − Tᵀr   (conserved for constant T, Eq. 2.15/4.3)
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["RotatingBodyDynamics", "ZVSSignature", "DEADBAND_DIMENSION", "required_deadband"]


class ZVSSignature(NamedTuple):
    """Eigen-structure of ∂²J/∂r² at a point (Table 4.1).

    eigenvalues (3,) sorted descending β1 ≥ β2 ≥ β3 [1/s²]; eigenvectors (3, 3) with
    column k the unit eigenvector ϑ̂_k, signed to point away from the body (ϑ̂_k·r ≥ 0);
    signs e.g. "+,+,-" ("0" for |β| ≤ tol · max|β|).
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    signs: str


#: Dead-band dimension each ZVS type needs (Table 4.1 with the design rule of §4.2 / §4.4):
#: the dead-band must restrict every direction of negative curvature of J.
DEADBAND_DIMENSION = {"+,+,+": 0, "+,+,-": 1, "+,-,-": 2, "-,-,-": 3}


def required_deadband(signature: ZVSSignature):
    """(dimension, axis) of the minimal dead-band for a ZVS signature (Table 4.1, §4.2).

    "+,+,-" -> (1, ϑ̂3): two planes normal to ϑ̂3 (Eq. 4.9, "hourglass");
    "+,-,-" -> (2, ϑ̂1): cylinder about ϑ̂1 (Eq. 4.10); "-,-,-" -> (3, None): sphere
    (Eq. 4.11); "+,+,+" -> (0, None): no motion possible, none needed.
    On a region border (an eigenvalue "0") the type is undefined: (None, None) — the
    thesis advises against hovering there (§4.1).
    """
    dim = DEADBAND_DIMENSION.get(signature.signs)
    if dim == 1:
        return 1, signature.eigenvectors[:, 2].copy()
    if dim == 2:
        return 2, signature.eigenvectors[:, 0].copy()
    return dim, None


class RotatingBodyDynamics:
    """Body-fixed EOM of Eq. 2.14 for a gravity model (see gnc_nodes.models.gravity).

    gravity: object with ``mu``, ``potential``, ``acceleration``, ``gradient_matrix``
    (U positive, acceleration = +∇U); spin_rate: ω [rad/s] about +z.
    """

    def __init__(self, gravity, spin_rate):
        self.gravity = gravity
        self.spin_rate = float(spin_rate)
        self.omega = np.array([0.0, 0.0, self.spin_rate])
        self._w2_diag = np.array([self.spin_rate**2, self.spin_rate**2, 0.0])

    def __repr__(self):
        return f"RotatingBodyDynamics({self.gravity!r}, spin_rate={self.spin_rate!r})"

    @property
    def mu(self):
        return self.gravity.mu

    # ------------------------------------------------------------------ EOM
    def acceleration(self, r, v, thrust_acc=None, t=None):
        """r̈ [m/s²] of Eq. 2.14; r, v, thrust_acc (3,) or (N, 3) (thrust broadcasts). The
        system is autonomous: t is accepted (the truth propagator passes it) and unused."""
        r = np.asarray(r, dtype=float)
        v = np.asarray(v, dtype=float)
        w = self.spin_rate
        acc = np.asarray(self.gravity.acceleration(r), dtype=float).copy()
        # −2ω×v = 2ω(v_y, −v_x, 0);  −ω×(ω×r) = ω²(x, y, 0)
        acc[..., 0] += 2.0 * w * v[..., 1] + w * w * r[..., 0]
        acc[..., 1] += -2.0 * w * v[..., 0] + w * w * r[..., 1]
        if thrust_acc is not None:
            acc += np.asarray(thrust_acc, dtype=float)
        return acc

    def make_rhs(self, thrust_acc=None):
        """Tight ``f(t, y) -> ẏ`` for y = [r, v] (6,) with constant thrust, for ODE solvers."""
        grav = self.gravity.acceleration
        w = self.spin_rate
        w2 = w * w
        tx, ty, tz = (0.0, 0.0, 0.0) if thrust_acc is None else \
            (float(c) for c in np.asarray(thrust_acc, dtype=float).reshape(3))

        def rhs(t, y):
            x, yy, _, vx, vy, vz = y.tolist()
            gx, gy, gz = grav(y[:3]).tolist()
            return np.array((vx, vy, vz,
                             gx + w2 * x + 2.0 * w * vy + tx,
                             gy + w2 * yy - 2.0 * w * vx + ty,
                             gz + tz))

        return rhs

    # ------------------------------------------------------------------ integrals
    def effective_potential(self, r):
        """V = U + ½ω²(x² + y²) [m²/s²] (Eq. 4.32)."""
        r = np.asarray(r, dtype=float)
        return self.gravity.potential(r) + 0.5 * self.spin_rate**2 * (r[..., 0]**2 + r[..., 1]**2)

    def jacobi(self, r, v, thrust_acc=None):
        """J = ½|v|² − ½ω²(x² + y²) − U − Tᵀr [m²/s²] (Eq. 2.15); (N,) or scalar."""
        r = np.asarray(r, dtype=float)
        v = np.asarray(v, dtype=float)
        j = 0.5 * np.sum(v * v, axis=-1) - self.effective_potential(r)
        if thrust_acc is not None:
            j = j - np.sum(np.asarray(thrust_acc, dtype=float) * r, axis=-1)
        return j

    def open_loop_thrust(self, r0):
        """T_OL = −∂V/∂r = −∇U(r0) − ω²(x0, y0, 0) [m/s²] making r0 an equilibrium (Eqs. 3.1, 4.7)."""
        r0 = np.asarray(r0, dtype=float)
        return -(self.gravity.acceleration(r0) + self._w2_diag * r0)

    def resonance_radius(self):
        """R_r = (μ/ω²)^(1/3) [m] (Eq. 2.16)."""
        return float(np.cbrt(self.gravity.mu / self.spin_rate**2))

    # ------------------------------------------------------------------ local structure
    def hessian_J(self, r):
        """∂²J/∂r² = −diag(ω², ω², 0) − ∂²U/∂r² [1/s²] (Eq. 4.33); (3, 3) or (N, 3, 3)."""
        return -np.diag(self._w2_diag) - self.gravity.gradient_matrix(r)

    def zvs_signature(self, r, tol=1e-12):
        """Eigenvalues (descending), eigenvectors and sign string of ∂²J/∂r² at r (3,) (Table 4.1)."""
        r = np.asarray(r, dtype=float).reshape(3)
        hess = self.hessian_J(r)
        vals, vecs = np.linalg.eigh(0.5 * (hess + hess.T))
        vals, vecs = vals[::-1], vecs[:, ::-1]
        flip = vecs.T @ r < 0.0
        vecs[:, flip] *= -1.0
        scale = tol * np.max(np.abs(vals))
        signs = ",".join("0" if abs(b) <= scale else ("+" if b > 0 else "-") for b in vals)
        return ZVSSignature(vals, vecs, signs)

    def linear_system_matrix(self, r0):
        """6×6 A of Eq. 2.18 for [δr; δṙ] about r0:
        [[0, I], [∂²U/∂r²|r0 + diag(ω², ω², 0), [[0, 2ω, 0], [−2ω, 0, 0], [0, 0, 0]]]]."""
        w = self.spin_rate
        a = np.zeros((6, 6))
        a[:3, 3:] = np.eye(3)
        a[3:, :3] = self.gravity.gradient_matrix(np.asarray(r0, dtype=float)) + np.diag(self._w2_diag)
        a[3, 4], a[4, 3] = 2.0 * w, -2.0 * w
        return a

    def forcing(self, r0, thrust_acc=None):
        """f = T + ∇U(r0) − ∂²U/∂r²|r0 r0 [m/s²] of Eq. 2.19 (so that r̈ ≈ A-rows · [r; ṙ] + f)."""
        r0 = np.asarray(r0, dtype=float)
        grad, hess = self.gravity.acceleration_and_gradient(r0)
        f = grad - hess @ r0
        if thrust_acc is not None:
            f = f + np.asarray(thrust_acc, dtype=float)
        return f
