"""The hovering navigation problem for the estimators of :mod:`gnc_nodes.estimation`.

:class:`~gnc_nodes.flight.hover_ekf.HoverEKF` is the hovering EKF written out for speed. This
module poses the same problem in the estimation library's protocols
(:mod:`gnc_nodes.estimation.models`) so that any of its estimators (EKF, UKF, EHF, UHF;
Vetrisano 2016, notes §2.2–2.9) runs on it, with the same inputs and outputs as HoverEKF:

* :class:`FrameDynamics` — the flow HoverEKF propagates with: body-fixed rotating-frame
  dynamics, gravity linearised about the estimate once per lockstep frame, exact discrete
  solution with the frame's open-loop acceleration and burns (Broschart 2006 Eqs. 2.17–2.19,
  5.43; :class:`~gnc_nodes.flight.linear_propagation.LinearPropagator`), Van Loan process noise;
* :class:`AltimeterModel` — range along a body-fixed boresight to the onboard shape
  (Eqs. 2.40–2.42; :mod:`gnc_nodes.models.measurements`);
* :class:`OpticalModel` — the CM-to-spacecraft direction as 2-dof log-map coordinates in the
  tangent plane of the predicted direction (§2.4.3), HoverEKF's optical residual;
* :class:`HoverFilter` — a library estimator behind HoverEKF's interface (``begin_frame``,
  ``predict_to``, ``update_altimeter``, ``update_optical``, ``process_batch``, ``x``, ``P``,
  ``t``, ``stats``): the same validity checks, stale / predicted-miss rejections, χ² gate and
  per-sensor counters, so FrameNavigator, the NavEstimate message and replay see no difference.

Units: m, s, rad; body-fixed rotating frame; simulation seconds.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.special import erf

from gnc_nodes.estimation import MeasurementBase, make_estimator
from gnc_nodes.flight.hover_ekf import ALTIMETER, OPTICAL, FilterStats, HoverEKF, UpdateResult
from gnc_nodes.flight.linear_propagation import LinearPropagator
from gnc_nodes.models import measurements as meas
from gnc_nodes.models.thrust import Burn, ThrustSchedule

__all__ = ["FrameDynamics", "AltimeterModel", "OpticalModel", "HoverFilter", "gate_probability"]

_ZERO6 = np.zeros(6)
_ZERO66 = np.zeros((6, 6))


def gate_probability(gate_sigma: float):
    """The χ² gate probability of an n-σ gate, erf(n / √2), as HoverEKF's
    :func:`~gnc_nodes.flight.hover_ekf.gate_threshold` uses it; None (no gate) when it rounds
    to 1 (n ≳ 8.3), where HoverEKF's threshold chi2.ppf(1) is infinite."""
    p = float(erf(gate_sigma / math.sqrt(2.0)))
    return p if p < 1.0 else None


# ------------------------------------------------------------------------------ dynamics
class FrameDynamics:
    """DynamicsModel (n = 6) of one lockstep frame: the linearised flow of HoverEKF.

    propagator: a :class:`LinearPropagator` linearised about the frame's reference position;
    schedule: the frame's :class:`ThrustSchedule`. Propagation is split at the burn on/off
    times as :meth:`LinearPropagator.propagate` does. The flow is affine in the state
    (x1 = Phi x0 + c), so :meth:`propagate_many` maps all sigma points with one transition
    matrix: Y_i = phi(X_0) + Phi (X_i - X_0), exact for this model.
    """

    n = 6

    def __init__(self, propagator: LinearPropagator, schedule: ThrustSchedule):
        self.propagator = propagator
        self.schedule = schedule

    def propagate(self, x, t0: float, t1: float) -> np.ndarray:
        return self.propagator.propagate(np.asarray(x, float), t0, t1, self.schedule)

    def propagate_stm(self, x, t0: float, t1: float):
        x = np.asarray(x, float)
        phi_total = np.eye(6)
        for ta, tb, acc in self.schedule.segments(t0, t1):
            x = self.propagator.step(x, tb - ta, acc)
            phi_total = self.propagator.transition(tb - ta)[0] @ phi_total
        return x, phi_total

    def propagate_many(self, X, t0: float, t1: float) -> np.ndarray:
        X = np.asarray(X, float)
        y0, phi = self.propagate_stm(X[0], t0, t1)
        return y0 + (X - X[0]) @ phi.T

    def process_noise(self, t0: float, t1: float) -> np.ndarray:
        """Discrete process noise (6, 6) over [t0, t1]: HoverEKF's covariance propagation of a
        zero covariance, i.e. the per-segment Van Loan Qd carried through the later segments."""
        return self.propagator.propagate_cov(_ZERO6, _ZERO66, t0, t1, self.schedule)[1]


# --------------------------------------------------------------------------- measurements
class AltimeterModel(MeasurementBase):
    """Altimeter range [m] along the body-fixed unit boresight s_hat to the onboard shape.

    h(x) = ray-cast range from x[:3] (Eq. 2.40; ``shape.ray_cast_cached`` through
    :func:`~gnc_nodes.models.measurements.altimeter_predict`, NaN on a miss); jacobian
    [-n/(n.s), 0] (Eqs. 2.41–2.42, :func:`~gnc_nodes.models.measurements.altimeter_jacobian`).
    ``hint``: face index to start the ray casts from (polyhedron), updated by each hit.
    """

    m = 1

    def __init__(self, shape, boresight, hint=None):
        self.shape = shape
        self.boresight = boresight
        self.hint = hint

    def predict(self, x):
        """(range [m], surface normal (3,)) from position x[:3]; NaN range on a miss."""
        h, n, hint = meas.altimeter_predict(self.shape, np.asarray(x, float)[:3], self.boresight,
                                            self.hint)
        if hint is not None:
            self.hint = hint
        return h, n

    def h(self, x):
        return np.array([self.predict(x)[0]])

    def h_many(self, X):
        return np.array([self.predict(x)[0] for x in np.asarray(X, float)]).reshape(-1, 1)

    def jacobian(self, x):
        h, n = self.predict(x)
        J = np.zeros((1, 6))
        J[0, :3] = meas.altimeter_jacobian(h, n, self.boresight)
        return J


class OpticalModel(MeasurementBase):
    """Direction CM -> spacecraft as log-map coordinates [rad] about a reference direction.

    The measured unit vector z becomes the 2-vector ``coordinates(z)``, its geodesic offset
    from u_ref resolved on the tangent basis E of u_ref
    (:func:`~gnc_nodes.models.measurements.optical_residual`); h(x) = coordinates(x[:3]/|x[:3]|).
    With u_ref the predicted direction (as HoverEKF takes it), h(x-) = 0, the innovation is
    HoverEKF's residual and the jacobian [E (I - u u^T)/|r|, 0] = [E/|r|, 0] is its H (§2.4.3).
    """

    m = 2

    def __init__(self, u_ref):
        self.u_ref = np.asarray(u_ref, float)
        self.basis = meas.tangent_basis(self.u_ref)

    def coordinates(self, direction) -> np.ndarray:
        return meas.optical_residual(np.asarray(direction, float), self.u_ref, self.basis)[0]

    def h(self, x):
        return self.coordinates(meas.optical_direction(np.asarray(x, float)[:3]))

    def h_many(self, X):
        return np.array([self.h(x) for x in np.asarray(X, float)]).reshape(-1, 2)

    def jacobian(self, x):
        J = np.zeros((2, 6))
        J[:, :3] = self.basis @ meas.optical_jacobian(np.asarray(x, float)[:3])
        return J


# -------------------------------------------------------------------------------- filter
class LibraryFilter:
    """What the nav_filter filters built on :mod:`gnc_nodes.estimation` share: state access,
    the time update through ``self.dynamics`` with ``self.process_noise(t0, t1)``, and one
    measurement update with gating and the per-kind bookkeeping of ``self.stats``
    (:class:`~gnc_nodes.flight.hover_ekf.FilterStats`). Subclasses set ``estimator``,
    ``dynamics``, ``stats``, ``gate_probability`` and ``_t``.
    """

    last_innovation = None
    last_S = None

    @property
    def x(self):
        """State estimate (n,) [m, m/s, then any estimated parameters] at time ``t`` (copy)."""
        return self.estimator.x.copy()

    @property
    def P(self):
        """State covariance (n, n) at time ``t`` (copy)."""
        return self.estimator.P.copy()

    @property
    def t(self):
        """Filter time [s]."""
        return self._t

    def predict_to(self, t):
        """Propagate the estimator to time t [s] (no-op if t <= current time)."""
        if t <= self._t:
            return
        self.estimator.predict(self.dynamics, self._t, t, self.process_noise(self._t, t))
        self._t = float(t)

    def _reject(self, kind, dof, reason):
        """Count a measurement of ``kind`` as invalid; the state is not touched."""
        self.stats.invalid[kind] += 1
        return UpdateResult(False, np.nan, dof, reason)

    def _update(self, kind, z, model, R) -> UpdateResult:
        """Gated update with measurement z, model and noise R (scalar variance or matrix)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            res = self.estimator.update(z, model, R, self.gate_probability)
        self.last_innovation, self.last_S = res.innovation, res.S
        if res.accepted:
            self.stats.accepted[kind] += 1
            self.stats.consecutive_gated = 0
            return UpdateResult(True, res.nis, res.dof, "ok")
        if res.reason == "gated":
            self.stats.gated[kind] += 1
            self.stats.consecutive_gated += 1
            return UpdateResult(False, res.nis, res.dof, "gated")
        return self._reject(kind, res.dof, "invalid")


class HoverFilter(LibraryFilter):
    """A :mod:`gnc_nodes.estimation` estimator on x = [r; v] with HoverEKF's interface.

    filter_type: "ekf", "ukf", "ehf" or "uhf" (:func:`~gnc_nodes.estimation.make_estimator`);
    dynamics: :class:`~gnc_nodes.models.rotating_frame.RotatingBodyDynamics`; x0 (6,), P0
    (6, 6); accel_noise_psd q [m^2/s^3]; shape: onboard shape for the altimeter;
    gate_sigma: n-σ-equivalent χ² gate (as HoverEKF); lidar_sigma [m], optical_sigma [rad]:
    defaults when a measurement has no sigma; ``options``: the estimator's keyword arguments
    (UKF/UHF ``alpha``, ``beta``, ``kappa``; EHF/UHF ``alpha_inf``, ``rho``).

    Update outcomes are HoverEKF's :class:`~gnc_nodes.flight.hover_ekf.UpdateResult`:
    "ok", "gated" (NIS above the gate; NIS reported), "invalid" (bad input, or an innovation
    covariance that is not positive-definite, e.g. a sigma point whose beam misses the
    shape), "predicted_miss", "stale"; counted per sensor in ``stats`` like HoverEKF's.
    """

    def __init__(self, filter_type: str, dynamics, x0, P0, accel_noise_psd, shape=None,
                 gate_sigma=5.0, t0=0.0, lidar_sigma=1.0, optical_sigma=1e-3, **options):
        self.estimator = make_estimator(filter_type, np.asarray(x0, float).reshape(6),
                                        np.asarray(P0, float).reshape(6, 6), **options)
        self.filter_type = self.estimator.name
        self.shape = shape
        self.lidar_sigma = float(lidar_sigma)
        self.optical_sigma = float(optical_sigma)
        self.gate_probability = gate_probability(gate_sigma)
        self.prop = LinearPropagator(dynamics, accel_noise_psd)
        self._t = float(t0)
        self.stats = FilterStats()
        self.frame = (self._t, self._t)
        self._face_hint = None
        self.prop.linearize(self.estimator.x[:3])
        self.dynamics = FrameDynamics(self.prop, ThrustSchedule())

    # ------------------------------------------------------------------ time update
    def begin_frame(self, t_start, t_end, open_loop_acc, burns: Sequence[Burn] = ()):
        """As :meth:`HoverEKF.begin_frame`: propagate to t_start with the previous frame's
        model, re-linearise gravity about the estimate, install the frame's thrust."""
        if t_start > self._t:
            self.predict_to(t_start)
        self.frame = (float(t_start), float(t_end))
        self.prop.linearize(self.estimator.x[:3])
        self.dynamics = FrameDynamics(self.prop, ThrustSchedule(open_loop_acc, burns))

    def process_noise(self, t0: float, t1: float) -> np.ndarray:
        """Q (6, 6) of the frame's linearised model over [t0, t1]."""
        return self.dynamics.process_noise(t0, t1)

    # ------------------------------------------------------------------ measurement update
    process_batch = HoverEKF.process_batch      # time order, ties by sensor name; dispatch

    def update_altimeter(self, t, range_m, boresight, sigma=None) -> UpdateResult:
        """Fuse one altimeter range [m] at time t [s] along body-fixed unit boresight s_hat
        (checks and rejections as :meth:`HoverEKF.update_altimeter`)."""
        if self.shape is None:
            raise ValueError("HoverFilter needs an onboard shape for altimeter updates")
        sigma = self.lidar_sigma if sigma is None else sigma
        s = np.asarray(boresight if boresight is not None else np.nan, float)
        if not (s.shape == (3,) and math.isfinite(range_m) and math.isfinite(t) and sigma > 0.0
                and np.all(np.isfinite(s))):
            return self._reject(ALTIMETER, 1, "invalid")
        if t < self._t:
            return self._reject(ALTIMETER, 1, "stale")
        self.predict_to(t)
        model = AltimeterModel(self.shape, s, self._face_hint)
        h_pred, _ = model.predict(self.estimator.x)
        if not math.isfinite(h_pred):
            self._face_hint = None
            return self._reject(ALTIMETER, 1, "predicted_miss")
        self._face_hint = model.hint
        result = self._update(ALTIMETER, [float(range_m)], model, sigma * sigma)
        self._face_hint = model.hint
        return result

    def update_optical(self, t, direction, sigma=None) -> UpdateResult:
        """Fuse one optical unit vector (body CM -> spacecraft, body-fixed) at time t [s]:
        2-dof update in the tangent plane of the predicted direction (§2.4.3)."""
        sigma = self.optical_sigma if sigma is None else sigma
        z = np.asarray(direction, float)
        zn = float(np.sqrt(z.dot(z))) if z.shape == (3,) else np.nan
        if not (math.isfinite(zn) and zn > 0.0 and math.isfinite(t) and sigma > 0.0):
            return self._reject(OPTICAL, 2, "invalid")
        if t < self._t:
            return self._reject(OPTICAL, 2, "stale")
        self.predict_to(t)
        model = OpticalModel(meas.optical_direction(self.estimator.x[:3]))
        return self._update(OPTICAL, model.coordinates(z / zn), model, sigma * sigma)
