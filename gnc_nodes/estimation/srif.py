"""Square-root information filter (SRIF), batch-sequential, with exponentially correlated noise.

After Bierman (1977) and Tapley, Schutz & Born (2004), as used by Moreno Villa (2018) for
Didymos orbit determination (reference notes ``moreno_villa_2018_didymos_navigation.md``
§4.2, §4.4–4.6). The filter carries the information square root R (upper triangular,
R^T R = P^-1) and z = R (x - x_ref) about a reference state x_ref; every triangularisation
is a Householder QR (LAPACK geqrf through ``numpy.linalg.qr``).

* Time update, white noise (:meth:`SRIF.predict`): Q = G G^T, w ~ N(0, I); the array
  [[I, 0 | 0], [-R Phi^-1 G, R Phi^-1 | z]] over the columns [w, x_{k+1}] is triangularised
  and its lower-right block is the new R (Bierman ch. VI).
* Time update, exponentially correlated noise (:meth:`SRIF.predict_correlated`): the
  first-order Gauss–Markov states p_{k+1} = M p_k + w, M = exp(-dt/tau),
  R_w = 1/(sigma sqrt(1 - M^2)) (notes §4.4, Moreno Villa Eqs. 4.20–4.21, Bierman's
  colored-noise array). M is never inverted, so dt >> tau (M -> 0) is safe.
* Relinearisation (Eq. 4.23): before each time update the reference is reset to the
  current estimate (z = 0), so the nonlinear reference is propagated as in an EKF.
* Measurement update (:meth:`SRIF.update`, :meth:`SRIF.update_batch`): whitened residuals
  and partials y = L^-1 (z - h(x_ref)), H~ = L^-1 H with R_meas = L L^T (Eq. 6.10); all the
  measurements of a batch are stacked under [R | z] and triangularised at once (row order
  does not matter, Eq. 6.11); the batch may be iterated (relinearised about the new
  estimate), at most ``iterations`` times (Moreno Villa uses 3, notes §4.6).
* Solution x = x_ref + R^-1 z (Eq. 4.28 prints R z: notes §4.4 / errata #15), P = R^-1 R^-T.

The local/global block split of the thesis (Eq. 6.12) is an efficiency device for large
parameter sets; with at most a few tens of states the full array is triangularised.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gnc_nodes.estimation.filters import (Estimator, UpdateResult, as_covariance, cholesky_lower,
                                          checked_measurement, triangular_solve)
from gnc_nodes.estimation.process_noise import gauss_markov

__all__ = ["SRIF", "BatchResult", "noise_factor"]


def noise_factor(Q, rel_tol: float = 1e-14) -> np.ndarray:
    """G (n, r) with G G^T = Q, r = numerical rank of the PSD Q (eigen-decomposition)."""
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    if w.size == 0 or w[-1] <= 0.0:
        return np.zeros((Q.shape[0], 0))
    keep = w > rel_tol * w[-1]
    return V[:, keep] * np.sqrt(w[keep])


def _triangular(A) -> np.ndarray:
    """Upper-triangular R of the Householder QR of A (R^T R = A^T A)."""
    return np.linalg.qr(A, mode="r")


@dataclass
class BatchResult:
    """Outcome of :meth:`SRIF.update_batch`.

    results: one UpdateResult per measurement (NIS against the pre-batch estimate);
    iterations: relinearisations done; postfit_norm: |e| of the last triangularisation
    (whitened residual of the prior + measurement least-squares problem); n_used: number of
    measurements accepted into the batch.
    """
    results: list
    iterations: int
    postfit_norm: float
    n_used: int


class SRIF(Estimator):
    """Square-root information filter with the :class:`~gnc_nodes.estimation.filters.Estimator` interface.

    ``x`` and ``P`` are computed from (R, z, x_ref) on access (the SRIF has no direct state,
    notes §4.1); assigning them re-initialises the square root. ``R_info`` and ``z_info``
    give the information pair itself.
    """

    name = "srif"
    _R = None

    # -- state access ---------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        if self._R is None:
            return self._x_ref.copy()
        return self._x_ref + triangular_solve(self._R, self._z)

    @x.setter
    def x(self, value):
        self._x_ref = np.array(value, float).reshape(-1)
        self._z = np.zeros_like(self._x_ref)

    @property
    def P(self) -> np.ndarray:
        Rinv = triangular_solve(self._R, np.eye(self._R.shape[0]))
        return Rinv @ Rinv.T

    @P.setter
    def P(self, value):
        x_now = self.x
        L = cholesky_lower(0.5 * (value + value.T))
        self._R = _triangular(triangular_solve(L, np.eye(L.shape[0]), lower=True))
        self.x = x_now

    @property
    def R_info(self) -> np.ndarray:
        """Information square root R (n, n), R^T R = P^-1."""
        return self._R.copy()

    @property
    def z_info(self) -> np.ndarray:
        """z = R (x - x_ref) (zero right after a relinearisation)."""
        return self._z.copy()

    def _relinearise(self):
        """Moreno Villa Eq. 4.23: X_ref = X_hat, z = 0."""
        self.x = self.x

    # -- time update ----------------------------------------------------------------------
    def predict(self, dynamics, t0, t1, Q):
        """White-noise time update: x- = phi(x+), information of Phi x + G w, Q = G G^T."""
        Q = as_covariance(Q, self.n, "Q")
        self._relinearise()
        x1, Phi = dynamics.propagate_stm(self.x, t0, t1)
        R_tilde = np.linalg.solve(Phi.T, self._R.T).T          # R Phi^-1
        G = noise_factor(Q)
        r = G.shape[1]
        A = np.zeros((r + self.n, r + self.n + 1))
        A[:r, :r] = np.eye(r)
        A[r:, :r] = -R_tilde @ G
        A[r:, r:r + self.n] = R_tilde
        A[r:, -1] = self._z
        T = _triangular(A)
        self._R, z = T[r:r + self.n, r:r + self.n], T[r:r + self.n, -1]
        self._x_ref = np.asarray(x1, float).reshape(self.n)
        self._z = z

    def predict_correlated(self, dynamics, t0, t1, markov_index, tau, sigma, Q=None):
        """Time update with exponentially correlated (first-order Gauss–Markov) process noise.

        markov_index: indices of the Gauss–Markov states p in x; tau [s], sigma (steady-state
        1-sigma, units of p): one per index, or scalars. The dynamics' STM must have
        Phi[p, p] = diag(exp(-dt/tau)) and Phi[p, not p] = 0 (e.g.
        :class:`~gnc_nodes.estimation.process_noise.AugmentedDynamics`). Q (n, n), optional:
        extra white noise on the other states (its p rows/columns must be zero).
        Bierman's colored-noise array (notes §4.4, Moreno Villa Eq. 4.21), columns
        [p_k, w_y, p_{k+1}, y_{k+1} | z]:
            [-R_w M,          0,           R_w, 0     | 0]
            [0,               I,           0,   0     | 0]
            [R_p - R~_y Phi_yp, -R~_y G_y, 0,   R~_y  | z],   R~_y = R_y Phi_yy^-1.
        """
        n = self.n
        p = np.atleast_1d(np.asarray(markov_index, int))
        y = np.setdiff1d(np.arange(n), p)
        dt = float(t1 - t0)
        if dt <= 0.0:
            raise ValueError("predict_correlated needs t1 > t0")
        M, q = gauss_markov(dt, np.broadcast_to(tau, p.shape), np.broadcast_to(sigma, p.shape))
        M, q = np.atleast_1d(M), np.atleast_1d(q)
        if np.any(q <= 0.0):
            raise ValueError("Gauss-Markov driving noise must be > 0 (finite tau, sigma > 0)")
        Qy = np.zeros((len(y), len(y)))
        if Q is not None:
            Q = as_covariance(Q, n, "Q")
            if np.any(Q[p, :] != 0.0) or np.any(Q[:, p] != 0.0):
                raise ValueError("Q must be zero on the Gauss-Markov rows/columns (their noise is sigma, tau)")
            Qy = Q[np.ix_(y, y)]

        self._relinearise()
        x1, Phi = dynamics.propagate_stm(self.x, t0, t1)
        if not (np.allclose(Phi[np.ix_(p, p)], np.diag(M), rtol=1e-9, atol=1e-14)
                and np.allclose(Phi[np.ix_(p, y)], 0.0, atol=1e-14)):
            raise ValueError("dynamics STM does not match the Gauss-Markov states (Phi_pp = exp(-dt/tau), Phi_py = 0)")
        R_p, R_y = self._R[:, p], self._R[:, y]
        R_y_tilde = np.linalg.solve(Phi[np.ix_(y, y)].T, R_y.T).T
        Gy = noise_factor(Qy)
        n_p, r = len(p), Gy.shape[1]
        Rw = 1.0 / np.sqrt(q)
        A = np.zeros((n_p + r + n, n_p + r + n + 1))
        cp, cw, cp1, cy1 = slice(0, n_p), slice(n_p, n_p + r), slice(n_p + r, 2 * n_p + r), slice(2 * n_p + r, n_p + r + n)
        A[:n_p, cp] = -np.diag(Rw * M)
        A[:n_p, cp1] = np.diag(Rw)
        A[n_p:n_p + r, cw] = np.eye(r)
        A[n_p + r:, cp] = R_p - R_y_tilde @ Phi[np.ix_(y, p)]
        A[n_p + r:, cw] = -R_y_tilde @ Gy
        A[n_p + r:, cy1] = R_y_tilde
        A[n_p + r:, -1] = self._z
        T = _triangular(A)
        k = n_p + r
        R_new, z_new = T[k:k + n, k:k + n], T[k:k + n, -1]
        # Columns are ordered [p, y]; put them back in state order and re-triangularise.
        order = np.concatenate([p, y])
        R_state = np.empty_like(R_new)
        R_state[:, order] = R_new
        T2 = _triangular(np.column_stack([R_state, z_new]))
        self._R, self._z = T2[:n, :n], T2[:n, n]
        self._x_ref = np.asarray(x1, float).reshape(n)

    # -- measurement update ---------------------------------------------------------------
    def _innovate(self, z, model, R):
        x_hat = self.x
        H = np.atleast_2d(np.asarray(model.jacobian(x_hat), float))
        nu = np.asarray(model.residual(z, np.asarray(model.h(x_hat), float)), float)
        A = triangular_solve(self._R, H.T, transpose=True).T      # H R^-1
        return nu, 0.5 * (A @ A.T + (A @ A.T).T) + R, (H,)

    def _correct(self, nu, S_inv, R, ctx):
        (H,) = ctx
        self._relinearise()
        self._absorb([(H, nu, R)])

    def _absorb(self, rows):
        """Stack whitened measurement rows (H, residual about x_ref, R_meas) under [R | z]."""
        blocks = [np.column_stack([self._R, self._z])]
        for H, nu, R_meas in rows:
            L = cholesky_lower(R_meas)
            blocks.append(triangular_solve(L, np.column_stack([H, nu]), lower=True))
        T = _triangular(np.vstack(blocks))
        n = self.n
        self._R, self._z = T[:n, :n], T[:n, n]
        return float(abs(T[n, n])) if T.shape[0] > n else 0.0

    def update_batch(self, measurements, gate_probability: float | None = None,
                     iterations: int = 1, tol: float = 1e-10) -> BatchResult:
        """Batch measurement update: all of ``measurements`` ((z, model, R) triples) in one QR.

        Each measurement is gated on its own NIS against the pre-batch estimate (dof = m);
        rejected and invalid ones are left out and counted. iterations > 1 relinearises the
        accepted batch about the new estimate (Moreno Villa's "batch-like" mode, notes §4.4)
        until the correction is below tol (in sigma units, |R dx|) or the count is spent.
        """
        results, used = [], []
        for z, model, R in measurements:
            m, z, R, threshold = checked_measurement(z, model, R, gate_probability)
            if not np.all(np.isfinite(z)):
                results.append(self._reject("invalid", m))
                continue
            nu, S, _ = self._innovate(z, model, R)
            try:
                nis = float(nu @ np.linalg.solve(S, nu))
            except np.linalg.LinAlgError:
                nis = float("nan")
            if not np.isfinite(nis):
                results.append(self._reject("invalid", m, nu, S))
                continue
            if threshold is not None and nis > threshold:
                results.append(self._reject("gated", m, nu, S, nis))
                continue
            self.counts["accepted"] += 1
            results.append(UpdateResult(True, nis, m, nu, S))
            used.append((z, model, R))
        self._relinearise()
        if not used:
            return BatchResult(results, 0, 0.0, 0)
        R_prior, x_prior = self._R.copy(), self._x_ref.copy()
        x_lin, done, postfit = x_prior, 0, 0.0
        for done in range(1, max(1, int(iterations)) + 1):
            self._R, self._x_ref = R_prior, x_lin
            self._z = R_prior @ (x_prior - x_lin)
            rows = [(np.atleast_2d(np.asarray(model.jacobian(x_lin), float)),
                     np.asarray(model.residual(z, np.asarray(model.h(x_lin), float)), float), R)
                    for z, model, R in used]
            postfit = self._absorb(rows)
            step = triangular_solve(self._R, self._z)
            x_lin = x_lin + step
            if np.linalg.norm(self._z) <= tol:
                break
        self._relinearise()
        self.last_update = results[-1]
        return BatchResult(results, done, postfit, len(used))
