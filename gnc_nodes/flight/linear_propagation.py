"""Exact discrete propagation of the linearised body-fixed hovering dynamics.

Shared by the navigation filter (:mod:`gnc_nodes.flight.hover_ekf`) and the
hovering guidance (:mod:`gnc_nodes.flight.hover_guidance`) so that both
predict with the same model.

Model (Broschart 2006 Eqs. 2.17-2.19), state x = [r; v] in the small-body-fixed
rotating frame [m, m/s], gravity linearised about r_ref:

    x_dot = A x + B (f0 + T),   B = [0; I3]
    A  = [[0, I], [d2U/dr2|ref + diag(w^2, w^2, 0), [[0, 2w, 0], [-2w, 0, 0], 0]]]   (2.18)
    f0 = dU/dr|ref - d2U/dr2|ref r_ref                                                (2.19)

with T the commanded thrust acceleration [m/s^2], piecewise constant
(:class:`gnc_nodes.models.thrust.ThrustSchedule`). Over a
step dt with constant T the solution is exact (Eq. 5.43 in augmented form, so
A need not be invertible):

    expm([[A, B], [0, 0]] dt) = [[Phi, Gamma], [0, I]],   x(t+dt) = Phi x + Gamma (f0 + T)

and white acceleration noise of spectral density q [m^2/s^3] is discretised
exactly with Van Loan's method (Van Loan 1978, "Computing integrals involving
the matrix exponential"). Discrete matrices are cached per distinct dt until
the next re-linearisation.
"""
import numpy as np

from gnc_nodes.models.thrust import ThrustSchedule

_ZERO3 = np.zeros(3)


def expm_small(m):
    """Matrix exponential of a small dense matrix: scaling and squaring with a degree-12 Taylor
    polynomial (Moler & Van Loan 2003, "Nineteen dubious ways", method 3).

    Scaled to ||m / 2^s||_1 <= 1/4, the truncation error is below 0.25^13 / 13! ~ 2e-17.
    Used instead of scipy.linalg.expm, which on this 2-core machine with multithreaded
    OpenBLAS costs ~5 ms per 9x9 call (thread start-up in its Pade kernel) against ~15 us
    here; the two agree to ~1e-14 (test_hover_ekf).
    """
    m = np.asarray(m, float)
    norm = float(np.abs(m).sum(axis=0).max())
    s = int(np.ceil(np.log2(norm / 0.25))) if norm > 0.25 else 0
    a = m * (0.5 ** s)
    eye = np.eye(m.shape[0])
    e = eye.copy()
    for k in range(12, 0, -1):
        e = eye + (a @ e) * (1.0 / k)
    for _ in range(s):
        e = e @ e
    return e


class LinearPropagator:
    """Exact discrete solution of the linearised EOM (Eqs. 2.18-2.19, 5.43) with Van Loan process noise.

    dynamics: object with ``linear_system_matrix(r0) -> (6, 6)`` and
    ``forcing(r0, T) -> (3,)`` (:class:`gnc_nodes.models.rotating_frame.RotatingBodyDynamics`).
    accel_noise_psd: q [m^2/s^3], continuous white acceleration noise on each axis.
    """

    _KEY_SCALE = 1e9            # dt cache key resolution: 1 ns
    _CACHE_MAX = 512

    def __init__(self, dynamics, accel_noise_psd=0.0):
        self.dynamics = dynamics
        self.q = float(accel_noise_psd)
        self.A = None
        self.f0 = None
        self.r_ref = None
        self._cache = {}
        self._qcache = {}
        self._last_dt, self._last = None, None     # last hot-path step: dt -> (Phi, Gamma, Qd, T, Gamma (f0 + T))

    def linearize(self, r_ref):
        """Linearise gravity about r_ref [m] (body-fixed); clears the dt caches."""
        self.r_ref = np.array(r_ref, float)
        self.A = np.asarray(self.dynamics.linear_system_matrix(self.r_ref), float)
        self.f0 = np.asarray(self.dynamics.forcing(self.r_ref, _ZERO3), float)
        self._cache.clear()
        self._qcache.clear()
        self._last_dt, self._last = None, None

    # ------------------------------------------------------------------ discrete matrices
    def transition(self, dt, cache=True):
        """(Phi (6, 6), Gamma (6, 3)) for a step dt [s]: x+ = Phi x + Gamma (f0 + T)."""
        key = int(round(dt * self._KEY_SCALE))
        out = self._cache.get(key)
        if out is None:
            m = np.zeros((9, 9))
            m[:6, :6] = self.A
            m[3:6, 6:9] = np.eye(3)
            e = expm_small(m * dt)
            out = (np.ascontiguousarray(e[:6, :6]), np.ascontiguousarray(e[:6, 6:9]))
            if cache:
                if len(self._cache) >= self._CACHE_MAX:
                    self._cache.clear()
                self._cache[key] = out
        return out

    def process_noise(self, dt):
        """Qd (6, 6) = int_0^dt e^{A s} B q B^T e^{A^T s} ds (Van Loan), cached per dt."""
        key = int(round(dt * self._KEY_SCALE))
        qd = self._qcache.get(key)
        if qd is None:
            m = np.zeros((12, 12))
            m[:6, :6] = -self.A
            m[3:6, 9:12] = self.q * np.eye(3)
            m[6:, 6:] = self.A.T
            e = expm_small(m * dt)
            qd = e[6:, 6:].T @ e[:6, 6:]
            qd = 0.5 * (qd + qd.T)
            if len(self._qcache) >= self._CACHE_MAX:
                self._qcache.clear()
            self._qcache[key] = qd
        return qd

    # ------------------------------------------------------------------ propagation
    def step(self, x, dt, acc, cache=True):
        """Mean after dt [s] with constant thrust acceleration acc (3,)."""
        phi, gam = self.transition(dt, cache)
        return phi @ x + gam @ (self.f0 + acc)

    def propagate(self, x, t0, t1, schedule: ThrustSchedule, cache=True):
        """Mean from t0 to t1 [s], split at the schedule's burn on/off times."""
        for ta, tb, acc in schedule.segments(t0, t1):
            x = self.step(x, tb - ta, acc, cache)
        return x

    def propagate_cov(self, x, P, t0, t1, schedule: ThrustSchedule):
        """Mean and covariance from t0 to t1 [s]: P+ = Phi P Phi^T + Qd per constant-thrust piece."""
        # ndarray.dot: the same bits as @ for these small products, at half the call overhead
        if schedule.next_break(t0) >= t1:                    # hot path: no burn edge inside
            dt = t1 - t0
            acc = schedule.acc_at(t0)
            if dt == self._last_dt:                          # e.g. the altimeter's fixed period
                phi, gam, qd, acc_last, drive = self._last
                if acc is not acc_last and acc.tolist() != acc_last.tolist():
                    drive = gam.dot(self.f0 + acc)
                    self._last = (phi, gam, qd, acc, drive)
            else:
                phi, gam = self.transition(dt)
                qd = self.process_noise(dt) if self.q > 0.0 else None
                drive = gam.dot(self.f0 + acc)               # Gamma (f0 + T): same bits every step
                self._last_dt, self._last = dt, (phi, gam, qd, acc, drive)
            P = phi.dot(P).dot(phi.T)
            if qd is not None:
                P += qd
            return phi.dot(x) + drive, P
        for ta, tb, acc in schedule.segments(t0, t1):
            dt = tb - ta
            phi, gam = self.transition(dt)
            x = phi.dot(x) + gam.dot(self.f0 + acc)
            P = phi.dot(P).dot(phi.T)
            if self.q > 0.0:
                P = P + self.process_noise(dt)
        return x, P

    def sample(self, x0, t0, times, schedule: ThrustSchedule):
        """States (N, 6) at sorted times >= t0 [s], starting from x0 at t0.

        Steps through the union of the sample times and the burn on/off times,
        so a uniform grid reuses one cached transition matrix.
        """
        times = np.asarray(times, float)
        out = np.empty((len(times), 6))
        x = np.asarray(x0, float)
        t = float(t0)
        for i, ti in enumerate(times):
            while True:
                tb = min(schedule.next_break(t), ti)
                if tb > t:
                    x = self.step(x, tb - t, schedule.acc_at(t))
                    t = tb
                if t >= ti:
                    break
            out[i] = x
        return out
