"""Two-point boundary-value transfers in the asteroid Hill frame (Takahashi 2022 §2.3).

Notes ``takahashi_2022_autonomous_exploration.md`` §4.1. Given a departure position r0 at t0
and a target r1 at t1, find the departure velocity v0 with r(t1; r0, v0) = r1 (Eq. 2.20):

* **Newton** on G(v0) = r_T(v0) − r1 with the numerically integrated STM block
  Φ_rv = ∂r_T/∂v0 (Eq. 2.21), :meth:`HillFrameDynamics.propagate_stm` of any dynamics
  (point mass, tide, SRP, harmonics, ...);
* **seed**: the closed-form Clohessy–Wiltshire solution with a constant forcing (Eqs. 2.23-2.24):
  v0 = Φ_rv⁻¹ (r1 − Φ_rr r0 − c'_r), c' = ∫ Φ(t1 − s) [0; a] ds;
* **continuation** when Newton from the CW seed does not converge: the homotopy

      r̈ = f_CW(x) + λ (f(t, x) − f_CW(x)),   λ: 0 → 1,

  where f_CW is the CW model with the seed forcing and f the full dynamics. At λ = 0 the CW
  seed is the exact solution; each stage's Newton starts from the previous stage's solution
  (extrapolated linearly in λ), which is the predictor of Eq. 2.22 with a finite difference.
  For the thesis's far-field case (f = CW + SRP + point mass, f_CW = CW + SRP) this is exactly
  its continuation in p = λμ. The thesis uses **20 equal steps** (§6.1.1); a stage whose
  Newton fails is retried with half the step (down to ``min_step``). The near-body variant
  (Lambert/Gooding seed, p = [n, C_SRP]) is not implemented.

Units SI (m, s), Hill frame of :mod:`gnc_nodes.models.hill` (x̂ Sun → asteroid, ẑ orbit
normal). The CW model uses the frame rate n = θ̇(t0) of the dynamics' orbit at departure
(the guidance's "n at the current Sun distance", notes §4.1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gnc_nodes.models.hill import AccelerationTerm

__all__ = ["cw_matrix", "cw_stm", "cw_forcing_response", "cw_transfer_velocity",
           "residual_acceleration", "HomotopyTerm", "TransferSolution",
           "TPBVPConvergenceError", "solve_tpbvp"]


# ----------------------------------------------------------------------------- Clohessy–Wiltshire
def cw_matrix(n_rad_s):
    """A (6, 6) of the circular Hill / CW equations ẍ = 2nẏ + 3n²x, ÿ = −2nẋ, z̈ = −n²z (Eq. 2.11, μ = 0)."""
    n = float(n_rad_s)
    a = np.zeros((6, 6))
    a[0:3, 3:6] = np.eye(3)
    a[3, 0], a[5, 2] = 3.0 * n * n, -n * n
    a[3, 4], a[4, 3] = 2.0 * n, -2.0 * n
    return a


def cw_stm(n_rad_s, dt_s):
    """Closed-form CW state transition matrix Φ(dt) (6, 6), state [r (m), v (m/s)]."""
    n, t = float(n_rad_s), float(dt_s)
    s, c = math.sin(n * t), math.cos(n * t)
    phi = np.zeros((6, 6))
    phi[0, :] = [4 - 3 * c, 0, 0, s / n, 2 * (1 - c) / n, 0]
    phi[1, :] = [6 * (s - n * t), 1, 0, -2 * (1 - c) / n, (4 * s - 3 * n * t) / n, 0]
    phi[2, :] = [0, 0, c, 0, 0, s / n]
    phi[3, :] = [3 * n * s, 0, 0, c, 2 * s, 0]
    phi[4, :] = [-6 * n * (1 - c), 0, 0, -2 * s, 4 * c - 3, 0]
    phi[5, :] = [0, 0, -n * s, 0, 0, c]
    return phi


def cw_forcing_response(n_rad_s, dt_s, accel_m_s2):
    """c' = ∫₀^dt Φ(dt − s) [0; a] ds (6,): the CW response to a constant acceleration a (3,).

    The particular solution of Eq. 2.23 (written there as Φ ∫ Φ⁻¹ dt' c), in closed form.
    """
    n, t = float(n_rad_s), float(dt_s)
    ax, ay, az = np.asarray(accel_m_s2, dtype=float).reshape(3)
    s, c = math.sin(n * t), math.cos(n * t)
    n2 = n * n
    # ∫₀^t of the velocity columns of Φ, applied to a.
    x = (1 - c) / n2 * ax + 2 * (n * t - s) / n2 * ay
    y = -2 * (n * t - s) / n2 * ax + (4 * (1 - c) / n2 - 1.5 * t * t) * ay
    z = (1 - c) / n2 * az
    vx = s / n * ax + 2 * (1 - c) / n * ay
    vy = -2 * (1 - c) / n * ax + (4 * s / n - 3 * t) * ay
    vz = s / n * az
    return np.array([x, y, z, vx, vy, vz])


def cw_transfer_velocity(r0_m, r1_m, dt_s, n_rad_s, accel_m_s2=(0.0, 0.0, 0.0)):
    """Departure velocity (3,) [m/s] of the CW transfer r0 → r1 in dt with constant forcing (Eq. 2.24).

    Raises ValueError when Φ_rv is singular (n dt a multiple of 2π for the out-of-plane axis,
    or the in-plane singular times), where the CW TPBVP has no unique solution.
    """
    phi = cw_stm(n_rad_s, dt_s)
    forced = cw_forcing_response(n_rad_s, dt_s, accel_m_s2)
    phi_rv = phi[0:3, 3:6]
    if np.linalg.cond(phi_rv) > 1e12:
        raise ValueError(f"CW transfer time {dt_s} s is singular for n = {n_rad_s} rad/s "
                         "(Φ_rv not invertible)")
    rhs = np.asarray(r1_m, float) - phi[0:3, 0:3] @ np.asarray(r0_m, float) - forced[0:3]
    return np.linalg.solve(phi_rv, rhs)


def residual_acceleration(dynamics, t_s, r_m, n_rad_s):
    """f(t, [r, 0]) − f_CW([r, 0]) (3,) [m/s²]: what the full model adds to CW at rest at r.

    For the thesis's guidance model this is SRP + point-mass gravity (+ the tide's nonlinearity).
    """
    r = np.asarray(r_m, float).reshape(1, 3)
    state = np.concatenate([r, np.zeros((1, 3))], axis=1)
    full = dynamics.acceleration(t_s, state)[0]
    return full - (cw_matrix(n_rad_s) @ state[0])[3:6]


class HomotopyTerm(AccelerationTerm):
    """Adds w (f_CW − f): with it, dynamics f becomes (1 − w) f + w f_CW (w = 1 − λ).

    base: the full dynamics (``acceleration(t, states)``, ``jacobian(t, states)``); n_rad_s the
    CW rate; seed_accel_m_s2 (3,) the constant forcing of f_CW; weight w ∈ [0, 1].
    """

    def __init__(self, base, n_rad_s, seed_accel_m_s2, weight):
        self.base = base
        self.a_cw = cw_matrix(n_rad_s)
        self.seed = np.asarray(seed_accel_m_s2, float).reshape(3)
        self.weight = float(weight)

    def _states(self, r, v):
        return np.concatenate([r, v], axis=1)

    def acceleration(self, t, r, v, orbit):
        states = self._states(r, v)
        f_cw = states @ self.a_cw[3:6].T + self.seed
        return self.weight * (f_cw - self.base.acceleration(t, states))

    def partials(self, t, r, v, orbit):
        jac = self.base.jacobian(t, self._states(r, v))
        d_dr = self.a_cw[3:6, 0:3] - jac[:, 3:6, 0:3]
        d_dv = self.a_cw[3:6, 3:6] - jac[:, 3:6, 3:6]
        return self.weight * d_dr, self.weight * d_dv


# ----------------------------------------------------------------------------- solver
@dataclass
class TransferSolution:
    """Result of :func:`solve_tpbvp` (SI).

    departure_velocity_m_s (3,): v0 solving Eq. 2.20; delta_v_m_s (3,): v0 − v_before (v0 when
    no v_before was given); converged; iterations: Newton corrections applied in total (all
    stages); continuation_steps: λ stages solved (0 for a direct solve); residual_m: |r_T − r1|
    of the returned v0; arrival_state (6,) at t1; seed_velocity_m_s: the CW seed; method:
    "direct" or "continuation"; message: why it failed (empty when converged).
    """

    departure_velocity_m_s: np.ndarray
    delta_v_m_s: np.ndarray
    converged: bool
    iterations: int
    continuation_steps: int
    residual_m: float
    arrival_state: np.ndarray
    seed_velocity_m_s: np.ndarray
    method: str
    message: str = ""
    residual_history_m: list = field(default_factory=list)

    @property
    def delta_v_norm_m_s(self):
        """|ΔV| [m/s]."""
        return float(np.linalg.norm(self.delta_v_m_s))


class TPBVPConvergenceError(RuntimeError):
    """The TPBVP did not converge; ``solution`` holds the last iterate and the reason."""

    def __init__(self, solution):
        self.solution = solution
        super().__init__(f"TPBVP did not converge ({solution.method}): {solution.message}")


def _newton(dynamics, r0, v_guess, t0, t1, r1, tol_m, max_iter, growth_limit):
    """Plain Newton on Eq. 2.21. Returns (v, corrections, converged, residual, x_end, history, message)."""
    v = np.array(v_guess, dtype=float)
    history = []
    x_end = np.full(6, np.nan)
    for k in range(max_iter + 1):
        try:
            x_end, phi = dynamics.propagate_stm(np.concatenate([r0, v]), t0, t1)
        except (RuntimeError, FloatingPointError, ValueError) as exc:
            return v, k, False, math.inf, x_end, history, f"propagation failed: {exc}"
        g = x_end[0:3] - r1
        res = float(np.linalg.norm(g))
        history.append(res)
        if not np.all(np.isfinite(x_end)) or not np.all(np.isfinite(phi)):
            return v, k, False, math.inf, x_end, history, "non-finite state or STM"
        if res < tol_m:
            return v, k, True, res, x_end, history, ""
        if res > growth_limit * max(history[0], tol_m):
            return v, k, False, res, x_end, history, (
                f"diverging: miss grew from {history[0]:.3g} m to {res:.3g} m")
        if k == max_iter:
            break
        try:
            v = v + np.linalg.solve(phi[0:3, 3:6], -g)
        except np.linalg.LinAlgError:
            return v, k, False, res, x_end, history, "singular Φ_rv"
    return v, max_iter, False, history[-1], x_end, history, (
        f"no convergence in {max_iter} Newton iterations (miss {history[-1]:.3g} m)")


def solve_tpbvp(dynamics, r0_m, t0_s, r1_m, t1_s, v_before_m_s=None, *, strategy="auto",
                continuation_steps=20, tol_m=1e-5, max_iter=10, growth_limit=1e3,
                stage_tol_m=1.0, min_step=1.0 / 1280.0, seed_acceleration_m_s2=None,
                raise_on_failure=True):
    """Departure velocity at (r0, t0) that reaches r1 at t1 under ``dynamics`` (§2.3).

    dynamics: :class:`gnc_nodes.models.hill.HillFrameDynamics` (any terms); r0_m, r1_m (3,) [m];
    t0_s < t1_s [s]; v_before_m_s (3,): velocity before the burn (ΔV = v0 − v_before).
    strategy: "direct" (Newton from the CW seed), "continuation" (λ stages from the CW problem),
    "auto" (direct, then continuation if direct fails). continuation_steps: equal λ stages (the
    thesis's 20). tol_m: target miss [m]. max_iter: Newton corrections per stage. growth_limit:
    a stage is abandoned when the miss exceeds this factor times its first miss. stage_tol_m:
    miss accepted at the intermediate λ stages [m] (they only have to stay on the branch; the
    final λ = 1 stage is solved to tol_m).
    seed_acceleration_m_s2 (3,): constant forcing of the CW seed; default the mean over r0 and r1
    of :func:`residual_acceleration` (SRP + gravity + ... at rest), which for the far-field case
    is ≈ the SRP forcing c of Eq. 2.23. Raises :class:`TPBVPConvergenceError` when nothing
    converges (``raise_on_failure=False`` returns the failed :class:`TransferSolution`).
    """
    if strategy not in ("auto", "direct", "continuation"):
        raise ValueError(f"strategy must be 'auto', 'direct' or 'continuation', not {strategy!r}")
    if not t1_s > t0_s:
        raise ValueError(f"transfer needs t1 > t0 (got t0 = {t0_s}, t1 = {t1_s})")
    if continuation_steps < 1:
        raise ValueError("continuation_steps must be >= 1")
    r0 = np.asarray(r0_m, float).reshape(3)
    r1 = np.asarray(r1_m, float).reshape(3)
    v_before = np.zeros(3) if v_before_m_s is None else np.asarray(v_before_m_s, float).reshape(3)
    dt = float(t1_s) - float(t0_s)
    n = dynamics.orbit.state(t0_s).anomaly_rate_rad_s
    if seed_acceleration_m_s2 is None:
        seed_acc = 0.5 * (residual_acceleration(dynamics, t0_s, r0, n)
                          + residual_acceleration(dynamics, t1_s, r1, n))
    else:
        seed_acc = np.asarray(seed_acceleration_m_s2, float).reshape(3)
    v_seed = cw_transfer_velocity(r0, r1, dt, n, seed_acc)

    def result(v, converged, iters, stages, res, x_end, method, message, history):
        sol = TransferSolution(
            departure_velocity_m_s=np.array(v), delta_v_m_s=np.array(v) - v_before,
            converged=converged, iterations=iters, continuation_steps=stages, residual_m=res,
            arrival_state=np.array(x_end), seed_velocity_m_s=v_seed.copy(), method=method,
            message=message, residual_history_m=history)
        if not converged and raise_on_failure:
            raise TPBVPConvergenceError(sol)
        return sol

    direct_msg = ""
    total_iters = 0
    if strategy in ("auto", "direct"):
        v, k, ok, res, x_end, hist, direct_msg = _newton(
            dynamics, r0, v_seed, t0_s, t1_s, r1, tol_m, max_iter, growth_limit)
        total_iters += k
        if ok or strategy == "direct":
            return result(v, ok, k, 0, res, x_end, "direct", direct_msg, hist)

    # Continuation in λ from the exact CW problem (λ = 0, solution v_seed) to the full one.
    lam, v, v_prev, lam_prev = 0.0, v_seed.copy(), None, None
    step = 1.0 / continuation_steps
    stages, history = 0, []
    res, x_end = math.inf, np.full(6, np.nan)
    while lam < 1.0:
        lam_next = min(1.0, lam + step)
        guess = v if v_prev is None else v + (v - v_prev) * (lam_next - lam) / (lam - lam_prev)
        stage_dyn = dynamics if lam_next == 1.0 else dynamics.with_terms(
            HomotopyTerm(dynamics, n, seed_acc, 1.0 - lam_next))
        stage_tol = tol_m if lam_next == 1.0 else max(tol_m, stage_tol_m)
        v_new, k, ok, res, x_end, hist, msg = _newton(
            stage_dyn, r0, guess, t0_s, t1_s, r1, stage_tol, max_iter, growth_limit)
        total_iters += k
        history.extend(hist)
        if ok:
            v_prev, lam_prev, v, lam = v, lam, v_new, lam_next
            stages += 1
            continue
        step *= 0.5
        if step < min_step:
            message = (f"continuation stalled at λ = {lam:.4g} (step {2 * step:.3g} failed: {msg})"
                       + (f"; direct Newton: {direct_msg}" if direct_msg else ""))
            return result(v, False, total_iters, stages, res, x_end, "continuation", message,
                          history)
    return result(v, True, total_iters, stages, res, x_end, "continuation", "", history)
