"""Process-noise models and state augmentation for the estimators.

* :func:`snc_q` — state-noise compensation on [r, v] states for an unmodelled acceleration,
  in the two standard discretisations (Takahashi 2022 §5.13–5.16 / notes §3.2; Tapley,
  Schutz & Born 2004 §4.9);
* :func:`gauss_markov` — first-order Gauss–Markov (exponentially correlated) process,
  p_{k+1} = phi p_k + w_k, phi = exp(-dt/tau), var(w_k) = sigma^2 (1 - phi^2)
  (Moreno Villa 2018 Eq. 4.20, notes §4.2; Bierman 1977 ch. VI);
* :class:`AugmentedDynamics` and :func:`augmented_q` — a dynamics model extended with
  constant parameters and Gauss–Markov states, with the block STM.
"""
from __future__ import annotations

import numpy as np

__all__ = ["snc_q", "gauss_markov", "AugmentedDynamics", "augmented_q"]


def snc_q(dt: float, sigma_acc, dim: int = 3, model: str = "piecewise_constant") -> np.ndarray:
    """Discrete process noise (2 dim, 2 dim) of [r (dim), v (dim)] driven by a random acceleration.

    model="piecewise_constant" (default; Takahashi 2022 Eqs. 5.13–5.16, notes §3.2): the
    acceleration is a white *sequence*, constant over each step of dt [s], with 1-sigma
    sigma_acc [m/s^2] (scalar or per axis). Gamma = [dt^2/2 I; dt I] and
        Q = Gamma sigma^2 Gamma^T = sigma^2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]].
    model="continuous": continuous white-noise acceleration of power spectral density
    sigma_acc^2 [m^2/s^3] integrated exactly over dt (Tapley et al. 2004 SNC):
        Q = sigma^2 [[dt^3/3, dt^2/2], [dt^2/2, dt]].
    The first is filterpy's ``Q_discrete_white_noise``, the second its
    ``Q_continuous_white_noise``, both with order_by_dim=False.
    """
    var = np.broadcast_to(np.asarray(sigma_acc, float) ** 2, (dim,))
    dt = float(dt)
    if model == "piecewise_constant":
        blocks = (dt ** 4 / 4.0, dt ** 3 / 2.0, dt ** 2)
    elif model == "continuous":
        blocks = (dt ** 3 / 3.0, dt ** 2 / 2.0, dt)
    else:
        raise ValueError(f"unknown SNC model {model!r}; valid: 'piecewise_constant', 'continuous'")
    D = np.diag(var)
    return np.block([[blocks[0] * D, blocks[1] * D], [blocks[1] * D, blocks[2] * D]])


def gauss_markov(dt: float, tau, sigma):
    """Transition and driving-noise variance of a first-order Gauss–Markov process.

    tau: correlation time(s) [s] (np.inf gives a random constant); sigma: steady-state
    1-sigma(s) (units of the process). Returns (phi, q): phi = exp(-dt/tau),
    q = sigma^2 (1 - phi^2) (computed with expm1 so it stays accurate for dt << tau).
    Scalars in, scalars out; arrays broadcast.
    """
    tau = np.asarray(tau, float)
    sigma = np.asarray(sigma, float)
    if np.any(tau <= 0.0):
        raise ValueError("tau must be > 0")
    ratio = float(dt) / tau
    phi = np.exp(-ratio)
    q = sigma ** 2 * -np.expm1(-2.0 * ratio)
    if phi.ndim == 0 and q.ndim == 0:
        return float(phi), float(q)
    return np.broadcast_arrays(phi, q)


class AugmentedDynamics:
    """A base dynamics model extended with constant parameters and Gauss–Markov states.

    State order: [base (n_b), constants (n_c), markov (n_m)]; n = n_b + n_c + n_m.
    Constants are carried unchanged (STM block I). Markov state j decays as
    p_j(t) = p_j(t0) exp(-(t - t0)/tau_j) (STM block diag(phi)). When
    ``acceleration_axes`` is given, markov state j is an acceleration [m/s^2] acting on the
    base position/velocity pair (position_index[j], velocity_index[j]); its effect over a
    step is added in the free-motion (constant-velocity) approximation, the same Gamma
    approximation Takahashi 2022 uses for SNC (notes §3.2):
        dv = p tau (1 - phi),   dr = p tau (dt - tau (1 - phi)).
    The base STM is used unchanged. The constants do not enter the base dynamics here; a
    model in which they do (gravity parameter, SRP coefficient) builds its own STM columns.

    Bierman's discrete colored-noise model (notes §4.4) corresponds to :func:`augmented_q`:
    the driving noise of step k enters the markov states only, and reaches r, v at step k+1.
    """

    def __init__(self, base, n_constants: int = 0, markov_tau=(), acceleration_axes=None):
        self.base = base
        self.n_base = int(base.n)
        self.n_constants = int(n_constants)
        self.markov_tau = np.atleast_1d(np.asarray(markov_tau, float))
        self.n_markov = self.markov_tau.shape[0]
        if np.any(self.markov_tau <= 0.0):
            raise ValueError("markov_tau must be > 0")
        self.n = self.n_base + self.n_constants + self.n_markov
        self.markov_slice = slice(self.n_base + self.n_constants, self.n)
        self.constant_slice = slice(self.n_base, self.n_base + self.n_constants)
        if acceleration_axes is None:
            self._pos = self._vel = None
        else:
            pos, vel = (np.asarray(a, int) for a in acceleration_axes)
            if pos.shape != (self.n_markov,) or vel.shape != (self.n_markov,):
                raise ValueError("acceleration_axes must be two index arrays of length n_markov")
            self._pos, self._vel = pos, vel

    def _blocks(self, dt):
        phi = np.exp(-dt / self.markov_tau)
        Gamma = np.zeros((self.n_base, self.n_markov))
        if self._pos is not None:
            one_minus = -np.expm1(-dt / self.markov_tau)
            cols = np.arange(self.n_markov)
            Gamma[self._vel, cols] = self.markov_tau * one_minus
            Gamma[self._pos, cols] = self.markov_tau * (dt - self.markov_tau * one_minus)
        return phi, Gamma

    def _split(self, X):
        return X[..., :self.n_base], X[..., self.n_base:self.markov_slice.start], X[..., self.markov_slice]

    def propagate(self, x, t0, t1):
        return self.propagate_many(np.asarray(x, float)[None, :], t0, t1)[0]

    def propagate_many(self, X, t0, t1):
        X = np.asarray(X, float)
        xb, c, p = self._split(X)
        phi, Gamma = self._blocks(t1 - t0)
        xb1 = np.asarray(self.base.propagate_many(xb, t0, t1), float) + p @ Gamma.T
        return np.concatenate([xb1, c, p * phi], axis=-1)

    def propagate_stm(self, x, t0, t1):
        x = np.asarray(x, float)
        xb, c, p = self._split(x)
        xb1, Phi_b = self.base.propagate_stm(xb, t0, t1)
        phi, Gamma = self._blocks(t1 - t0)
        Phi = np.eye(self.n)
        nb, ms = self.n_base, self.markov_slice
        Phi[:nb, :nb] = Phi_b
        Phi[:nb, ms] = Gamma
        Phi[ms, ms] = np.diag(phi)
        return np.concatenate([np.asarray(xb1, float) + Gamma @ p, c, phi * p]), Phi


def augmented_q(dynamics: AugmentedDynamics, dt: float, Q_base=None, markov_sigma=()) -> np.ndarray:
    """Process noise (n, n) for an :class:`AugmentedDynamics` over a step of dt [s].

    blkdiag(Q_base (n_b, n_b) or 0, 0 for the constants, diag(sigma_j^2 (1 - phi_j^2))) with
    phi_j = exp(-dt/tau_j) (:func:`gauss_markov`); markov_sigma are the steady-state 1-sigma.
    """
    Q = np.zeros((dynamics.n, dynamics.n))
    if Q_base is not None:
        Q[:dynamics.n_base, :dynamics.n_base] = Q_base
    if dynamics.n_markov:
        _, q = gauss_markov(dt, dynamics.markov_tau, np.broadcast_to(markov_sigma, (dynamics.n_markov,)))
        ms = dynamics.markov_slice
        Q[ms, ms] = np.diag(np.atleast_1d(q))
    return Q
