"""The 13-element navigation state of Takahashi (2022): X = [r, v, C_SRP, R, μ, ΔV_i, τ_i].

Notes ``takahashi_2022_autonomous_exploration.md`` §3.1 (Eq. 5.17), §3.2 (SNC, App. E),
§2.2 and §7 item 4 (the measured burn as an a priori state element, App. D). SI units::

    X[0:3]  r      position in the Hill frame [m]      (:mod:`gnc_nodes.models.hill` frame O)
    X[3:6]  v      velocity relative to that frame [m/s]
    X[6]    C_SRP  SRP scale [-]                       (constant, zero dynamics)
    X[7]    R      body mean radius [m]                (constant; only the camera sees it)
    X[8]    μ      body GM [m³/s²]                     (constant; may cross zero in a filter)
    X[9:12] ΔV_i   the last burn's velocity change [m/s]
    X[12]   τ_i    its time [s]

:class:`ParameterStateDynamics` is a :class:`~gnc_nodes.estimation.models.DynamicsModel` on this
state. Between burns it integrates the Hill-frame equations of
:class:`~gnc_nodes.models.hill.HillFrameDynamics` (frame kinematics plus the fixed terms, e.g.
the solar tide) with the state's own C_SRP × :class:`~gnc_nodes.models.srp.CannonballSRP` and
μ × point mass, together with the variational equations of the 6 × 9 block
∂(r, v)(t)/∂(r, v, C_SRP, R, μ)(t0)::

    Ψ̇ = A Ψ + [0₆ₓ₆ | B],   A = ∂f/∂(r, v) (HillFrameDynamics.jacobian),
    B = [∂a/∂C_SRP, ∂a/∂R = 0, ∂a/∂μ] below three zero rows,
    ∂a/∂C_SRP = CannonballSRP.scale_partial,  ∂a/∂μ = −r/|r|³ (:meth:`EstimatedPointMass.mu_partial`).

A burn at τ = X[12] with t0 ≤ τ < t1 is applied as the impulsive jump of
:mod:`gnc_nodes.models.maneuver` (v⁺ = v⁻ + ΔV, Φ(τ⁺, τ⁻) with ∂v/∂ΔV = I, ∂r/∂τ = −ΔV and the
exact Coriolis ∂v/∂τ), Φ(t1, t0) = Φ(t1, τ⁺) Φ(τ⁺, τ⁻) Φ(τ⁻, t0) (Eq. D.1).
:func:`~gnc_nodes.models.maneuver.propagate_with_impulse` composes the same product but embeds a
6 × 6 STM in the identity, which would drop the C_SRP and μ columns; hence the composition here
with its :func:`~gnc_nodes.models.maneuver.impulse_state_jump` and
:func:`~gnc_nodes.models.maneuver.impulse_transition`.

The measured burn is **not** a measurement update (notes §2.2): :func:`insert_maneuver`
replaces the (ΔV_i, τ_i) slot by the accelerometer reading
(:meth:`gnc_nodes.models.dv_meter.DvMeasurement.prior`) with its covariance and no
correlation to the rest, before the filter propagates across the burn (Takahashi swaps the slot
at τ − δt; the reading itself is taken during the burn, so a filter that crosses the burn on its
way to the image at τ + δt already has it). The old slot's information has by then been mapped
into r and v through P, so dropping it loses nothing the dynamics still need.

Process noise (:func:`process_noise`): SNC on (r, v) only, the piecewise-constant form of
:func:`gnc_nodes.estimation.process_noise.snc_q` (Γ = Δt [Δt/2 I; I; 0], Eqs. 5.13-5.16).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from gnc_nodes.estimation.process_noise import snc_q
from gnc_nodes.models.hill import AccelerationTerm, HillFrameDynamics
from gnc_nodes.models.maneuver import ManeuverSlots, impulse_state_jump, impulse_transition
from gnc_nodes.models.srp import CannonballSRP

__all__ = ["STATE_DIM", "POSITION", "VELOCITY", "CSRP_INDEX", "RADIUS_INDEX", "MU_INDEX",
           "SLOTS", "STATE_NAMES", "EstimatedPointMass", "ParameterStateDynamics",
           "process_noise", "insert_maneuver", "null_maneuver_prior", "pack_state"]

STATE_DIM = 13
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
CSRP_INDEX = 6
RADIUS_INDEX = 7          # = centroid_camera.THESIS_RADIUS_INDEX
MU_INDEX = 8
#: Where ΔV_i (9:12) and τ_i (12) sit, for :mod:`gnc_nodes.models.maneuver`.
SLOTS = ManeuverSlots(delta_v_index=9, burn_time_index=12)
STATE_NAMES = ("x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "c_srp", "radius_m",
               "mu_m3_s2", "dvx_m_s", "dvy_m_s", "dvz_m_s", "tau_s")
_N_SENS = 9               # columns of Ψ: r, v, C_SRP, R, μ


def pack_state(r_m, v_m_s, c_srp, radius_m, mu_m3s2, dv_m_s=(0.0, 0.0, 0.0), tau_s=-1e12):
    """X (13,) from its parts (default slot: a zero burn at τ = −1e12 s, long before any epoch,
    so never applied; filters need finite states)."""
    return np.concatenate([np.asarray(r_m, float).reshape(3), np.asarray(v_m_s, float).reshape(3),
                           [c_srp, radius_m, mu_m3s2], np.asarray(dv_m_s, float).reshape(3),
                           [tau_s]])


class EstimatedPointMass(AccelerationTerm):
    """−μ r/|r|³ for an *estimated* μ [m³/s²], with ∂a/∂μ for the filter's μ column.

    :class:`gnc_nodes.models.hill.PointMassGravity` refuses μ ≤ 0 (it wraps the truth-side
    gravity model); a filter with σ_μ = 5 μ (Tab. 6.8) carries estimates of either sign, so
    the term is written out here, where the μ partial belongs.
    """

    def __init__(self, mu_m3s2):
        self.mu = float(mu_m3s2)

    def mu_partial(self, t, r, v, orbit):
        """∂a/∂μ = −r/|r|³ (k, 3) [1/m²]."""
        rn2 = np.einsum("ij,ij->i", r, r)
        return -r / (rn2 * np.sqrt(rn2))[:, None]

    def acceleration(self, t, r, v, orbit):
        return self.mu * self.mu_partial(t, r, v, orbit)

    def partials(self, t, r, v, orbit):
        rn2 = np.einsum("ij,ij->i", r, r)
        k = self.mu / (rn2 * np.sqrt(rn2))
        rr = r[:, :, None] * r[:, None, :] / rn2[:, None, None]
        return k[:, None, None] * (3.0 * rr - np.eye(3)), None


class ParameterStateDynamics:
    """DynamicsModel (n = 13) of X = [r, v, C_SRP, R, μ, ΔV_i, τ_i] in a Hill frame.

    orbit: the frame's orbit (``state(t) -> OrbitState``, e.g. ``body.orbit()``);
    srp_accel_1au_m_s2: cannonball P0 (1 + ρ) A/M at 1 AU [m/s²], scaled by the state's C_SRP;
    fixed_terms: further :class:`~gnc_nodes.models.hill.AccelerationTerm` with no estimated
    parameter (solar tide, a third-body gravity gradient, ...); rtol / atol: DOP853 tolerances
    (atol in m, m/s and STM units). The flow of sigma points (``propagate_many``) loops over
    ``propagate``.
    """

    n = STATE_DIM
    slots = SLOTS

    def __init__(self, orbit, srp_accel_1au_m_s2, fixed_terms=(), rtol=1e-10, atol=1e-12):
        self.orbit = orbit
        self.srp_accel_1au = float(srp_accel_1au_m_s2)
        self.fixed_terms = tuple(fixed_terms)
        self.rtol, self.atol = float(rtol), float(atol)

    # ------------------------------------------------------------------ 6-state views
    def hill_dynamics(self, x) -> HillFrameDynamics:
        """The 6-state HillFrameDynamics with x's C_SRP and μ (what guidance targets with)."""
        x = np.asarray(x, float)
        return HillFrameDynamics(self.orbit, self._terms(x[CSRP_INDEX], x[MU_INDEX]),
                                 self.rtol, self.atol)

    def _terms(self, c_srp, mu):
        return (EstimatedPointMass(mu), CannonballSRP(self.srp_accel_1au, scale=c_srp),
                *self.fixed_terms)

    def jacobian(self, t, x) -> np.ndarray:
        """Continuous-time A = ∂Ẋ/∂X (13, 13) between burns (ΔV, τ columns zero)."""
        x = np.asarray(x, float)
        dyn = self.hill_dynamics(x)
        a = np.zeros((self.n, self.n))
        a[:6, :6] = dyn.jacobian(t, x[:6])
        a[3:6, 6:9] = self._parameter_partials(dyn, t, x[:6][None, :])[0]
        return a

    @staticmethod
    def _parameter_partials(dyn, t, x6):
        """(k, 3, 3): ∂a/∂(C_SRP, R, μ) for states (k, 6)."""
        orbit = dyn.orbit.state(t)
        r, v = x6[:, :3], x6[:, 3:]
        pm, srp = dyn.terms[0], dyn.terms[1]
        out = np.zeros((len(x6), 3, 3))
        out[:, :, 0] = srp.scale_partial(t, r, v, orbit)
        out[:, :, 2] = pm.mu_partial(t, r, v, orbit)
        return out

    # ------------------------------------------------------------------ coasts
    def _coast(self, x, t0, t1, with_stm):
        """Coast of X (13,) from t0 to t1 (no burn); returns (X1, Φ (13, 13) or None)."""
        x = np.asarray(x, float)
        if t1 == t0:
            return x.copy(), (np.eye(self.n) if with_stm else None)
        dyn = self.hill_dynamics(x)
        if not with_stm:
            out = x.copy()
            out[:6] = dyn.propagate(x[:6], t0, t1)
            return out, None

        def fun(t, y):
            s = y[:6]
            psi = y[6:].reshape(6, _N_SENS)
            jac = dyn.jacobian(t, s)
            dpsi = jac @ psi
            dpsi[3:6, 6:9] += self._parameter_partials(dyn, t, s[None, :])[0]
            return np.concatenate([dyn.derivative(t, s), dpsi.ravel()])

        psi0 = np.zeros((6, _N_SENS))
        psi0[:, :6] = np.eye(6)
        sol = solve_ivp(fun, (float(t0), float(t1)), np.concatenate([x[:6], psi0.ravel()]),
                        method="DOP853", rtol=self.rtol, atol=self.atol)
        if sol.status < 0:
            raise RuntimeError(f"13-state integration failed: {sol.message}")
        y = sol.y[:, -1]
        out = x.copy()
        out[:6] = y[:6]
        phi = np.eye(self.n)
        phi[:6, :_N_SENS] = y[6:].reshape(6, _N_SENS)
        return out, phi

    def _flow(self, x, t0, t1, with_stm):
        x = np.asarray(x, float).reshape(self.n)
        tau = float(x[SLOTS.burn_time_index])
        if not t0 <= tau < t1:
            return self._coast(x, t0, t1, with_stm)
        x_minus, phi_before = self._coast(x, t0, tau, with_stm)
        x_plus = impulse_state_jump(x_minus, SLOTS)
        x1, phi_after = self._coast(x_plus, tau, t1, with_stm)
        if not with_stm:
            return x1, None
        acc_v = self.hill_dynamics(x_plus).jacobian(tau, x_plus[:6])[3:6, 3:6]
        jump = impulse_transition(x_minus, SLOTS, accel_velocity_partial=acc_v)
        return x1, phi_after @ jump @ phi_before

    # ------------------------------------------------------------------ DynamicsModel
    def propagate(self, x, t0, t1) -> np.ndarray:
        """X (13,) at t1 from X at t0 [s], applying the slot's burn if t0 ≤ τ < t1."""
        return self._flow(x, t0, t1, False)[0]

    def propagate_stm(self, x, t0, t1):
        """(X(t1) (13,), Φ(t1, t0) (13, 13)), burn jump included (Eq. D.1)."""
        return self._flow(x, t0, t1, True)

    def propagate_many(self, X, t0, t1) -> np.ndarray:
        return np.array([self.propagate(x, t0, t1) for x in np.asarray(X, float)])


def process_noise(dt_s, sigma_acc_m_s2, n=STATE_DIM) -> np.ndarray:
    """Q (n, n) of SNC on (r, v) (piecewise-constant acceleration, σ [m/s²]); zero elsewhere.

    Takahashi's end-to-end σ_snc = 1e-11 km/s² = 1e-8 m/s² (Tab. 6.7).
    """
    q = np.zeros((n, n))
    q[:6, :6] = snc_q(abs(float(dt_s)), sigma_acc_m_s2)
    return q


def insert_maneuver(x, P, prior_x, prior_P):
    """(X, P) with the (ΔV_i, τ_i) slot replaced by an a priori (4,), (4, 4) (notes §2.2).

    prior_x, prior_P: e.g. ``DvMeasurement.prior()`` of :mod:`gnc_nodes.models.dv_meter`. The
    slot's cross-covariances are zeroed: the reading is independent of everything the filter
    knows. Returns copies.
    """
    x = np.array(x, float)
    P = np.array(P, float)
    s = slice(SLOTS.delta_v_index, SLOTS.burn_time_index + 1)
    x[s] = np.asarray(prior_x, float).reshape(4)
    P[s, :] = 0.0
    P[:, s] = 0.0
    P[s, s] = np.asarray(prior_P, float).reshape(4, 4)
    return x, P


def null_maneuver_prior(t_s, sigma_dv_m_s=1e-4, sigma_tau_s=60.0):
    """A priori of the slot before any burn: ΔV = 0 at τ = t_s (put it before the start).

    The slot must hold something with a positive variance so P stays invertible; a burn before
    the start of the arc is never applied, so these values do not act on the dynamics.
    """
    return (np.array([0.0, 0.0, 0.0, float(t_s)]),
            np.diag([sigma_dv_m_s**2] * 3 + [sigma_tau_s**2]))
