"""Hovering control laws as pure classes (Broschart 2006 §3.4, §4.2, §4.4, §5.4.2; notes §2.7, §4).

Three laws, one duck-typed interface, all in the small-body-fixed rotating frame
(m, s, m/s²; thrust is acceleration):

* :class:`DeadbandHoverLaw` — a constant open loop plus any dead-band of
  :mod:`gnc_nodes.flight.deadbands` (1-D planes, 2-D cylinder, 3-D sphere, altimeter
  band), with fixed-duration reflection burns at outward crossings (Eq. 5.45).
  :meth:`DeadbandHoverLaw.for_zvs` picks the minimal dead-band from the ZVS type
  (Table 4.1 design rule) with full open-loop cancellation (Eq. 3.1).
* :class:`IATNSLaw` — Initial Acceleration Thrusting and Normal Sensing (§3.4.1): no open
  loop, altitude sensed along the surface normal through the hover point, dead-band
  thrust along ±â₀ (Eq. 3.9), ĉ = −sgn(h − h0) â₀. Refused where â₀ turns away from
  the body (near/beyond R_r off the spin axis), where the thesis says it fails.
* :class:`InertialHoverLaw` — inertial hovering (§3.4.2): the retrograde constant-latitude
  circle of Eqs. 3.10–3.11 (fixed in inertial space), gravity-cancellation thrust
  T(t) = −∂U/∂r at the reference (Eq. 3.12), and the 1-D dead-band of the thesis'
  simulations: planes normal to the (inertially fixed) initial direction r̂0, control
  along ±r̂0.

Interface used by a flight or truth loop:

    law.open_loop(t)              -> (3,) thrust between burns [m/s²]
    law.margin(t, r)              -> f_db − γ [m]; an outward zero crossing calls for a burn
    law.burn_at_crossing(t, r, v) -> Burn (fixed duration, Eq. 5.45) or None (moving inward)
    law.thrust(t, r, v)           -> continuous-sensing law T_OL + T_DB of Eqs. 3.5–3.7

The laws hold no state besides their set-up; they never integrate anything.
"""
from __future__ import annotations

import warnings

import numpy as np

from gnc_nodes.flight.deadbands import AltitudeDeadband, deadband_for_zvs, reflection_burn
from gnc_nodes.models import measurements as meas
from gnc_nodes.models.shape import Ellipsoid

__all__ = ["DeadbandHoverLaw", "IATNSLaw", "IATNSUnsafeError", "InertialHoverLaw",
           "normal_boresight"]

_ZERO3 = np.zeros(3)


class DeadbandHoverLaw:
    """Constant open loop + dead-band with fixed-duration reflection burns (Eqs. 3.5–3.7, 5.45).

    deadband: a dead-band of :mod:`gnc_nodes.flight.deadbands` (``margin``, ``normal``);
    open_loop_acc (3,) [m/s²]: constant thrust between burns (T_OL of Eq. 3.1 for full
    cancellation, 0 for none); thrust_max: T_m [m/s²]; thrust_axis: fixed control axis
    (3,) (ĉ = ±axis, oriented outward, as GDTS ±v̂3 or IATNS ±â₀) or None for thrust
    along the dead-band normal ĉ = ∇f/|∇f| (Eq. 4.8: specular reflection, J unchanged in
    the impulsive limit); min_burn_s: floor on a burn's duration [s]; uncancelled_acc: the
    acceleration the open loop leaves uncancelled near r0, a0 + T_OL (3,) [m/s²], used to
    lengthen/shorten the reflection burn to 2|v_n|/(T_m − a·ĉ) (None: Eq. 5.45 as printed,
    right for full cancellation; see :func:`~gnc_nodes.flight.deadbands.reflection_burn`).
    """

    def __init__(self, deadband, open_loop_acc, thrust_max, thrust_axis=None, min_burn_s=0.0,
                 uncancelled_acc=None):
        if not thrust_max > 0.0:
            raise ValueError("thrust_max must be > 0")
        self.deadband = deadband
        self.open_loop_acc = np.array(open_loop_acc, float).reshape(3)
        self.thrust_max = float(thrust_max)
        self.thrust_axis = None if thrust_axis is None else \
            np.asarray(thrust_axis, float) / np.linalg.norm(thrust_axis)
        self.min_burn_s = float(min_burn_s)
        self.uncancelled_acc = None if uncancelled_acc is None else \
            np.array(uncancelled_acc, float).reshape(3)

    @classmethod
    def for_zvs(cls, dynamics, r0, gamma_m, k_thrust=80.0, min_burn_s=0.0):
        """Full open loop (Eq. 3.1) and the minimal geometric dead-band of the ZVS type at r0
        (1-D along ϑ̂3, 2-D about ϑ̂1, 3-D; §4.2), thrust along the dead-band normal,
        T_m = k_thrust ||a0|| (§6.6.1: k = 50–100)."""
        r0 = np.asarray(r0, float)
        t_ol = dynamics.open_loop_thrust(r0)
        return cls(deadband_for_zvs(dynamics, r0, gamma_m), t_ol,
                   k_thrust * float(np.linalg.norm(t_ol)), None, min_burn_s)

    # ------------------------------------------------------------------ interface
    def open_loop(self, t):
        """Thrust between burns [m/s²] (constant)."""
        return self.open_loop_acc

    def margin(self, t, r):
        """f_db(r) − γ [m] (≥ 0 outside)."""
        return float(self.deadband.margin(np.asarray(r, float)))

    def control_direction(self, r):
        """Outward control direction ĉ (3,) at r: the dead-band normal, or ±thrust_axis with
        ĉ·∇f > 0 (0 if the axis is tangent to the dead-band surface)."""
        n = np.asarray(self.deadband.normal(np.asarray(r, float)), float)
        if self.thrust_axis is None:
            return n
        return np.sign(n @ self.thrust_axis) * self.thrust_axis

    def burn_at_crossing(self, t, r, v):
        """Fixed-duration burn for an outward crossing at (t, r, v) (Eq. 5.45), or None if the
        velocity already points back inside along ĉ (nothing to reflect)."""
        c_hat = self.control_direction(r)
        if not float(np.asarray(v, float) @ c_hat) > 0.0:
            return None
        return reflection_burn(t, v, c_hat, self.thrust_max, self.min_burn_s, self.uncancelled_acc)

    def thrust(self, t, r, v=None):
        """Continuous-sensing law (Eqs. 3.5–3.7): T_OL − T_m ĉ while f_db ≥ γ, else T_OL."""
        if self.margin(t, r) >= 0.0:
            return self.open_loop(t) - self.thrust_max * self.control_direction(r)
        return self.open_loop(t)


class IATNSUnsafeError(ValueError):
    """IATNS requested where the nominal acceleration points away from the body (§3.4.1)."""


def normal_boresight(shape, r0):
    """Boresight ŝ = −n̂ of the surface normal through r0 (IATNS "normal sensing", §3.4.1).

    The sub-point is the surface point nearest r0 (its normal passes through r0). Ellipsoid:
    exact, p_i = a_i² x_i / (a_i² + t) with Σ a_i² x_i² / (a_i² + t)² = 1, t > 0 (Newton from
    t = 0, monotone for this convex, decreasing function), ŝ ∝ −(x_i / (a_i² + t)).
    Other shapes: the direction of minimum altimeter range from r0, i.e. toward the nearest
    surface point (Nelder–Mead over the tangent plane of −r̂0); it is −n̂ of the facet hit when
    that point lies inside a facet, the generalised normal at an edge or vertex. r0 must lie
    outside the shape.
    """
    r0 = np.asarray(r0, float).reshape(3)
    if isinstance(shape, Ellipsoid):
        a2 = shape.semi_axes ** 2
        if np.sum(r0 ** 2 / a2) <= 1.0:
            raise ValueError("r0 is inside the body")
        w = a2 * r0 ** 2
        t = 0.0
        for _ in range(200):
            d = a2 + t
            f = np.sum(w / d ** 2) - 1.0
            step = f / (2.0 * np.sum(w / d ** 3))
            t += step
            if abs(step) <= 1e-15 * (t + a2.max()):
                break
        s = -r0 / (a2 + t)
        return s / np.linalg.norm(s)
    from scipy.optimize import minimize
    u0 = -r0 / np.linalg.norm(r0)
    basis = meas.tangent_basis(u0)
    h_start = meas.altimeter_range(shape, r0, u0)
    if not np.isfinite(h_start):
        raise ValueError("no surface below r0 along -r0 (inside the body, or a miss)")

    def direction(p):
        s = u0 + p @ basis
        return s / np.linalg.norm(s)

    def rng(p):
        h = meas.altimeter_range(shape, r0, direction(p))
        return h if np.isfinite(h) else 10.0 * h_start

    res = minimize(rng, np.zeros(2), method="Nelder-Mead",
                   options={"xatol": 1e-10, "fatol": 1e-9 * h_start, "maxiter": 4000})
    return direction(res.x)


class IATNSLaw(DeadbandHoverLaw):
    """IATNS body-fixed hovering (§3.4.1): no open loop, altimeter dead-band along the surface
    normal through r0, thrust T_DB = +T_m sgn(h − h0) â₀ (ĉ = −sgn(h − h0) â₀).

    â₀ = (∂U/∂r − ω×ω×r0)/||…|| (Eq. 3.9) = direction of the nominal acceleration a0 (Eq. 5.2).
    dynamics: :class:`~gnc_nodes.models.rotating_frame.RotatingBodyDynamics`; shape: onboard
    shape (ray casts); gamma_m: half width [m]; T_m = k_thrust ||a0||; boresight: override
    of the normal-sensing direction (default :func:`normal_boresight`).

    The law only works while â₀ points toward the body (â₀·n̂ < 0 at the sub-point): then the
    spacecraft falls onto the lower boundary and bounces. Near and beyond the resonance
    radius (off the spin axis) the centrifugal term turns â₀ by 180° and the same thrust
    rule pushes the spacecraft away — "fails catastrophically" (§3.4.1). There the
    constructor raises :class:`IATNSUnsafeError` (``strict=False``: warns and builds it, to
    demonstrate the failure). Inside the limit but beyond R_r (near the spin axis) it warns.
    """

    def __init__(self, dynamics, shape, r0, gamma_m, k_thrust=80.0, boresight=None,
                 min_burn_s=0.0, strict=True):
        r0 = np.array(r0, float).reshape(3)
        a0 = np.asarray(dynamics.acceleration(r0, _ZERO3, _ZERO3), float)      # ∂V/∂r (Eq. 5.2)
        a0_norm = float(np.linalg.norm(a0))
        if not a0_norm > 0.0:
            raise IATNSUnsafeError("nominal acceleration is zero at r0 (equilibrium): â₀ undefined")
        a0_hat = a0 / a0_norm                                                    # Eq. 3.9
        s_hat = normal_boresight(shape, r0) if boresight is None else \
            np.asarray(boresight, float) / np.linalg.norm(boresight)
        h0, n0 = meas.altimeter_range_normal(shape, r0, s_hat)
        if not np.isfinite(h0):
            raise ValueError("IATNS boresight from r0 misses the shape")
        rr = dynamics.resonance_radius()
        chi = float(np.linalg.norm(r0)) / rr
        self.r0, self.a0, self.a0_norm, self.a0_hat = r0, a0, a0_norm, a0_hat
        self.s_hat, self.h0, self.surface_normal = s_hat, float(h0), np.asarray(n0, float)
        self.a0_dot_normal = float(a0_hat @ self.surface_normal)
        self.chi = chi
        if not self.a0_dot_normal < 0.0:
            msg = (f"IATNS fails at r0 = {r0.tolist()} m (|r0|/R_r = {chi:.3f}): the nominal "
                   f"acceleration points away from the body (â₀·n̂ = {self.a0_dot_normal:+.3f}); "
                   "beyond the resonance radius the centrifugal term wins and thrust along ±â₀ "
                   "drives the spacecraft off (Broschart §3.4.1). Use GDTS w/OL or inertial hovering.")
            if strict:
                raise IATNSUnsafeError(msg)
            warnings.warn(msg, stacklevel=2)
        elif chi >= 1.0:
            warnings.warn(f"IATNS beyond the resonance radius (|r0|/R_r = {chi:.3f}) works only "
                          f"near the spin axis (â₀·n̂ = {self.a0_dot_normal:+.3f}; §3.4.1)",
                          stacklevel=2)
        super().__init__(AltitudeDeadband(shape, s_hat, h0, gamma_m), _ZERO3,
                         k_thrust * a0_norm, thrust_axis=a0_hat, min_burn_s=min_burn_s,
                         uncancelled_acc=a0)

    def control_direction(self, r):
        """ĉ = −sgn(h − h0) â₀ exactly as in §3.4.1 (T_DB = +T_m sgn(h − h0) â₀). Where â₀ points
        away from the body this rule thrusts the wrong way: the failure beyond R_r."""
        h, _ = self.deadband.altitude_normal(np.asarray(r, float))
        return -np.sign(h - self.h0) * self.a0_hat


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class InertialHoverLaw:
    """Inertial hovering (§3.4.2): hold a point fixed in inertial space while the body turns.

    Reference (body frame), with r0 the body-fixed position at t0 and θ = ω (t − t0):

        r0I(t) = Rz(−θ) r0,   ṙ0I(t) = −ω ẑ × r0I(t)

    i.e. Eqs. 3.10–3.11 (retrograde, constant latitude φ0, period = rotation period). As
    printed, Eq. 3.10 has y = −cos φ0 sin(ωt + λ0), which puts the start at longitude −λ0
    although the text calls λ0 the initial longitude; parameterising by r0 gives the same
    path with the longitude λ0 − ωt. Thrust T(t) = −∂U/∂r|r0I(t) (Eq. 3.12) makes it an exact
    solution of Eq. 2.14.

    Radial control (the always-unstable, roughly radial mode, §3.4.2): planes at ±γ normal
    to the initial direction û = r̂0, fixed in inertial space ("control direction constant and
    parallel to the direction of the initial hovering point"), i.e. f = |(R(t) r − r0)·û| with
    R(t) = Rz(θ) body → inertial. A crossing reflects the inertial velocity component along
    ±û with a fixed-duration burn of T_m = k_thrust ||∂U/∂r(r0)|| (Eq. 5.45).

    The thesis describes the same dead-band also as confining the motion to "the plane through
    r0 spanned by ẑ and r0 × ẑ", whose normal is the horizontal part of r0 rather than r0; the
    two agree on the equator, where all its simulations were run (Fig. 3.13). The control
    direction "constant and parallel to the direction of the initial hovering point" is used.
    """

    def __init__(self, dynamics, r0, gamma_m, k_thrust=80.0, t0=0.0, min_burn_s=0.0):
        self.dynamics = dynamics
        self.gravity = dynamics.gravity
        self.omega = float(dynamics.spin_rate)
        self.r0 = np.array(r0, float).reshape(3)
        self.t0 = float(t0)
        self.axis = self.r0 / np.linalg.norm(self.r0)
        self.gamma = float(gamma_m)
        g0 = float(np.linalg.norm(self.gravity.acceleration(self.r0)))
        self.thrust_max = float(k_thrust) * g0
        self.min_burn_s = float(min_burn_s)

    def body_to_inertial(self, t):
        """R(t) = Rz(ω (t − t0)): body-fixed components -> inertial (pole) frame (equal at t0)."""
        return _rot_z(self.omega * (t - self.t0))

    def reference(self, t):
        """(r0I(t), ṙ0I(t)) in the body frame (Eqs. 3.10–3.11)."""
        r = self.body_to_inertial(t).T @ self.r0
        return r, -self.omega * np.array([-r[1], r[0], 0.0])

    def open_loop(self, t):
        """T(t) = −∂U/∂r at r0I(t) [m/s²] (Eq. 3.12)."""
        return -np.asarray(self.gravity.acceleration(self.reference(t)[0]), float)

    def inertial_state(self, t, r, v):
        """(position, velocity) in the inertial frame: R r, R (v + ω ẑ × r)."""
        rot = self.body_to_inertial(t)
        r = np.asarray(r, float)
        v = np.asarray(v, float)
        return rot @ r, rot @ (v + self.omega * np.array([-r[1], r[0], 0.0]))

    def deviation(self, t, r):
        """Inertial displacement R(t) r − r0 from the fixed hovering point [m]."""
        return self.body_to_inertial(t) @ np.asarray(r, float) - self.r0

    def margin(self, t, r):
        """|(R r − r0)·û| − γ [m]."""
        return abs(float(self.deviation(t, r) @ self.axis)) - self.gamma

    def control_direction(self, t, r):
        """Outward ĉ in body components: Rᵀ sgn((R r − r0)·û) û."""
        side = np.sign(self.deviation(t, r) @ self.axis)
        return self.body_to_inertial(t).T @ (side * self.axis)

    def burn_at_crossing(self, t, r, v):
        """Burn reflecting the inertial velocity along ĉ (Eq. 5.45), None if moving inward."""
        c_hat = self.control_direction(t, r)
        r = np.asarray(r, float)
        v_inertial_body = np.asarray(v, float) + self.omega * np.array([-r[1], r[0], 0.0])
        if not float(v_inertial_body @ c_hat) > 0.0:
            return None
        return reflection_burn(t, v_inertial_body, c_hat, self.thrust_max, self.min_burn_s)

    def thrust(self, t, r, v=None):
        """Continuous-sensing law: T(t) − T_m ĉ while outside the planes, else T(t)."""
        if self.margin(t, r) >= 0.0:
            return self.open_loop(t) - self.thrust_max * self.control_direction(t, r)
        return self.open_loop(t)

