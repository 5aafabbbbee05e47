"""Iterated forward filter / backward smoother over an arc (Takahashi 2022 §6.1.2, notes §3.3, "IKF").

One iteration: a forward linearised Kalman pass about a *fixed* reference trajectory
(propagated from the epoch reference X*_0 with ``propagate_stm``), then a backward
Rauch–Tung–Striebel pass (equivalent to the Tapley–Schutz–Born smoother of Tapley et al.
2004 §4.15) that maps all the arc's information back to the epoch; the epoch reference is
moved to the smoothed epoch state and the arc is re-run, until the RMS of the whitened
post-fit residuals stops changing. The a priori (x0, P0) is kept fixed across iterations,
so with no process noise the converged epoch state is the batch least-squares solution
(notes §3.3).

First reference (``first_pass``): the thesis iterates from the arc's a priori ("fixed", the
default). When that a priori is far off (a μ error of a few σ propagated over a multi-day arc:
kilometres at 10 km from Bennu, where the centroid direction is no longer linear in the
error), the first linearised pass fits the arc about a wrong trajectory and the plain
Gauss-Newton iteration can diverge. ``first_pass="extended"`` makes the first iteration an
extended pass instead: each step's reference is the propagated *filtered* state of the step
before (the EKF's re-linearisation, §3.3: "re-linearizes after every update"), then RTS; the
later iterations are the fixed-reference ones from that smoothed epoch. It changes only the
starting point: the a priori is the same, so a converged result is the same solution.

Times in s; units and frames are the models'.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from gnc_nodes.estimation.filters import as_covariance, cholesky_lower, cholesky_solve

__all__ = ["Observation", "SmootherResult", "rts_smooth", "iterated_smoother",
           "design_smoother_problem", "DIVERGED_RESIDUAL_RMS"]

#: Whitened post-fit residual RMS above which a converged iteration is a diverged fit, not a
#: solution. A consistent fit has RMS ≈ 1: P(RMS > 3) for m ≥ 20 residuals is χ²_m > 9m,
#: below 1e-25. Measured, the largest design-smoother RMS of each run: E1 0.85–0.98 (seeds
#: 100–149), E2 0.92–1.09 (seeds 200–210, box-wing truth); a Gauss-Newton divergence (E1 seed
#: 128 before the extended first pass) stalled at 14 and met the RMS-change test.
DIVERGED_RESIDUAL_RMS = 3.0


@dataclass
class Observation:
    """One measurement of the arc: time t [s], value z (m,), its model and noise covariance R (m, m)."""
    t: float
    z: np.ndarray
    model: object
    R: np.ndarray


@dataclass
class SmootherResult:
    """Result of :func:`iterated_smoother`.

    times (N+1,): the epoch t0 then the observation times; x_smoothed (N+1, n) and
    P_smoothed (N+1, n, n): smoothed states and covariances (x_smoothed[0] is the epoch
    solution); x_filtered / P_filtered: the last forward pass; residual_rms: whitened
    post-fit residual RMS after each iteration (nonlinear models along the smoothed
    trajectory); postfit_residuals: the last iteration's residuals, one (m,) per observation;
    converged: the RMS change fell below the tolerance (see :meth:`usable`).
    """
    times: np.ndarray
    x_smoothed: np.ndarray
    P_smoothed: np.ndarray
    x_filtered: np.ndarray
    P_filtered: np.ndarray
    residual_rms: list = field(default_factory=list)
    postfit_residuals: list = field(default_factory=list)
    iterations: int = 0
    converged: bool = False

    def usable(self, max_residual_rms: float = DIVERGED_RESIDUAL_RMS) -> bool:
        """A solution to act on: converged, at a post-fit RMS a consistent fit can have (an
        iteration can also stall at a wrong solution; :data:`DIVERGED_RESIDUAL_RMS`)."""
        return bool(self.converged and self.residual_rms
                    and self.residual_rms[-1] <= max_residual_rms)

    @property
    def x_epoch(self) -> np.ndarray:
        return self.x_smoothed[0]

    @property
    def P_epoch(self) -> np.ndarray:
        return self.P_smoothed[0]


def rts_smooth(x_filt, P_filt, x_pred, P_pred, Phis):
    """Rauch–Tung–Striebel backward pass.

    x_filt (N+1, n), P_filt (N+1, n, n): filtered (posterior) estimates at steps 0..N;
    x_pred, P_pred: predicted (prior) estimates at the same steps (index 0 unused);
    Phis (N+1, n, n): Phis[k] = Phi(t_k, t_{k-1}) (index 0 unused). Returns (x_s, P_s).
    C_k = P_k Phi_{k+1}^T (P-_{k+1})^-1, x^s_k = x_k + C_k (x^s_{k+1} - x-_{k+1}),
    P^s_k = P_k + C_k (P^s_{k+1} - P-_{k+1}) C_k^T.
    """
    x_s = np.array(x_filt, float)
    P_s = np.array(P_filt, float)
    for k in range(len(x_s) - 2, -1, -1):
        C = cholesky_solve(cholesky_lower(P_pred[k + 1]), Phis[k + 1] @ P_filt[k]).T
        x_s[k] = x_filt[k] + C @ (x_s[k + 1] - x_pred[k + 1])
        P = P_filt[k] + C @ (P_s[k + 1] - P_pred[k + 1]) @ C.T
        P_s[k] = 0.5 * (P + P.T)
    return x_s, P_s


def iterated_smoother(dynamics, x0, P0, t0: float, observations: Sequence[Observation],
                      Q: Callable[[float, float], np.ndarray] | np.ndarray | None = None,
                      max_iterations: int = 10, rtol: float = 1e-6, atol: float = 1e-12,
                      x_ref0=None, first_pass: str = "fixed") -> SmootherResult:
    """Iterated linearised forward Kalman pass + RTS backward pass over one arc.

    dynamics: :class:`~gnc_nodes.estimation.models.DynamicsModel`; x0 (n,), P0 (n, n): a
    priori epoch state and covariance at t0; observations sorted by time (t >= t0).
    Q: process noise per step, an (n, n) matrix or ``Q(t_prev, t) -> (n, n)``; None = none.
    x_ref0: first epoch reference (default x0). first_pass: "fixed" (the first iteration is
    linearised about the trajectory propagated from x_ref0) or "extended" (about the
    propagated filtered state of each previous step; module docstring). Stops when
    |rms_i - rms_{i-1}| <= rtol rms_{i-1} + atol, after at most max_iterations.
    """
    if first_pass not in ("fixed", "extended"):
        raise ValueError(f"first_pass must be 'fixed' or 'extended', not {first_pass!r}")
    x0 = np.array(x0, float)
    n = x0.shape[0]
    P0 = as_covariance(P0, n, "P0")
    obs = list(observations)
    times = np.array([t0] + [o.t for o in obs], float)
    if np.any(np.diff(times) < 0.0):
        raise ValueError("observations must be sorted by time and not before t0")
    if Q is None:
        q_of = lambda a, b: np.zeros((n, n))  # noqa: E731
    elif callable(Q):
        q_of = Q
    else:
        Qm = as_covariance(Q, n, "Q")
        q_of = lambda a, b: Qm  # noqa: E731
    N = len(obs)
    x_ref_epoch = x0.copy() if x_ref0 is None else np.array(x_ref0, float)
    rms_history, converged, it = [], False, 0
    result = None
    for it in range(1, max_iterations + 1):
        # Reference and STMs: the trajectory from the epoch reference, or (extended first
        # pass) step by step from the filtered state, built inside the forward pass.
        extended = it == 1 and first_pass == "extended"
        X_ref = np.empty((N + 1, n))
        Phis = np.empty((N + 1, n, n))
        X_ref[0], Phis[0] = x_ref_epoch, np.eye(n)
        if not extended:
            for k in range(1, N + 1):
                X_ref[k], Phis[k] = dynamics.propagate_stm(X_ref[k - 1], times[k - 1], times[k])
        # Forward linearised Kalman pass on deviations dx = x - X_ref.
        dx_f = np.empty((N + 1, n))
        P_f = np.empty((N + 1, n, n))
        dx_p = np.empty((N + 1, n))
        P_p = np.empty((N + 1, n, n))
        dx_f[0], P_f[0] = x0 - x_ref_epoch, P0
        dx_p[0], P_p[0] = dx_f[0], P0
        for k in range(1, N + 1):
            o = obs[k - 1]
            if extended:        # reference = the propagated filtered state: zero deviation
                X_ref[k], Phis[k] = dynamics.propagate_stm(X_ref[k - 1] + dx_f[k - 1],
                                                           times[k - 1], times[k])
                dx_p[k] = 0.0
            else:
                dx_p[k] = Phis[k] @ dx_f[k - 1]
            P_pk = Phis[k] @ P_f[k - 1] @ Phis[k].T + q_of(times[k - 1], times[k])
            P_p[k] = 0.5 * (P_pk + P_pk.T)
            H = np.atleast_2d(np.asarray(o.model.jacobian(X_ref[k]), float))
            R = as_covariance(o.R, H.shape[0], "R")
            y = np.asarray(o.model.residual(np.asarray(o.z, float), o.model.h(X_ref[k])), float)
            PHt = P_p[k] @ H.T
            S = H @ PHt + R
            K = np.linalg.solve(S, PHt.T).T
            dx_f[k] = dx_p[k] + K @ (y - H @ dx_p[k])
            A = np.eye(n) - K @ H
            P_fk = A @ P_p[k] @ A.T + K @ R @ K.T
            P_f[k] = 0.5 * (P_fk + P_fk.T)
        dx_s, P_s = rts_smooth(dx_f, P_f, dx_p, P_p, Phis)
        x_s = X_ref + dx_s
        # Post-fit residuals of the nonlinear models along the smoothed trajectory, whitened.
        residuals, chi2_sum, m_sum = [], 0.0, 0
        for k, o in enumerate(obs, start=1):
            e = np.asarray(o.model.residual(np.asarray(o.z, float), o.model.h(x_s[k])), float)
            R = as_covariance(o.R, e.shape[0], "R")
            residuals.append(e)
            chi2_sum += float(e @ np.linalg.solve(R, e))
            m_sum += e.shape[0]
        rms = float(np.sqrt(chi2_sum / max(m_sum, 1)))
        x_f = X_ref + dx_f
        result = SmootherResult(times, x_s, P_s, x_f, P_f, rms_history, residuals, it, False)
        if rms_history and abs(rms - rms_history[-1]) <= rtol * rms_history[-1] + atol:
            rms_history.append(rms)
            converged = True
            break
        rms_history.append(rms)
        x_ref_epoch = x_s[0]
    result.iterations = it
    result.converged = converged
    result.residual_rms = rms_history
    return result


def design_smoother_problem(iterations: int, maneuver_slot: bool) -> str:
    """Why nav_filter's design-smoother settings cannot work ("" if they can): one iteration
    never converges (convergence compares two iterations' residual RMS), and the arc crosses
    the last burn, which only the filter's burn slot models."""
    if iterations == 1:
        return ("smoother_iterations = 1 can never converge (convergence compares the residual "
                "RMS of two iterations): use 0 (off) or >= 2")
    if iterations and not maneuver_slot:
        return ("smoother_iterations > 0 needs maneuver_slot: true (the design smoother's arc "
                "crosses the last burn, which only the slot models)")
    return ""
