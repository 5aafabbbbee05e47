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

The coast (r, v, C_SRP, R, μ) is one case of :class:`HillParameterDynamics`: the Hill-frame
state [r, v] followed by any subset of (C_SRP, R, μ) (:data:`PARAMETER_NAMES`, in that order),
with a *general* gravity (any acceleration terms linear in μ, given at a nominal μ₀ and scaled
by μ/μ₀, so ∂a/∂μ = a_grav(μ₀)/μ₀: the point mass, or the spherical-harmonic field of
``SmallBody.hill_dynamics``) and a general SRP (any terms scaled by C_SRP, ∂a/∂C_SRP = the
unscaled SRP). :func:`parameter_dynamics_from_hill` splits a body's
:class:`~gnc_nodes.models.hill.HillFrameDynamics` into those parts; the Hill-frame onboard
filter (:class:`gnc_nodes.flight.hill_filters.HillFilter`) estimates its parameters with it.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from gnc_nodes.estimation.process_noise import snc_q
from gnc_nodes.models.harmonics import BodyFixedGravity
from gnc_nodes.models.hill import (AccelerationTerm, DegreeTwoGravity, HillFrameDynamics,
                                   PointMassGravity, SolarRadiationPressure)
from gnc_nodes.models.maneuver import ManeuverSlots, impulse_state_jump, impulse_transition
from gnc_nodes.models.srp import CannonballSRP

__all__ = ["STATE_DIM", "POSITION", "VELOCITY", "CSRP_INDEX", "RADIUS_INDEX", "MU_INDEX",
           "SLOTS", "STATE_NAMES", "PARAMETER_NAMES", "EstimatedPointMass", "ScaledTerm",
           "HillParameterDynamics", "parameter_dynamics_from_hill", "ManeuverSlotDynamics",
           "ParameterStateDynamics",
           "process_noise", "insert_maneuver", "null_maneuver_prior", "pack_state",
           "with_point_mass_gravity"]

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
#: The estimable parameters, in state order after [r, v] (also the nav_filter state names):
#: C_SRP [-], body radius R [m], body GM μ [m³/s²]. X[6:9] of the 13-element state.
PARAMETER_NAMES = ("c_srp", "radius", "mu")
#: The terms :func:`parameter_dynamics_from_hill` treats as gravity (linear in μ) and as SRP.
GRAVITY_TERMS = (PointMassGravity, DegreeTwoGravity, BodyFixedGravity)
SRP_TERMS = (SolarRadiationPressure, CannonballSRP)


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


class ScaledTerm(AccelerationTerm):
    """scale × Σ base terms, with ∂a/∂scale = Σ base accelerations (:meth:`scale_partial`).

    C_SRP × an SRP model (scale = C_SRP, the base at C_SRP = 1), or μ/μ₀ × a gravity field
    given at μ₀ (every term of a gravity field is linear in μ). scale = 1 gives the base's
    acceleration and partials unchanged, bit for bit; any sign of scale is accepted (an
    estimate may cross zero).
    """

    def __init__(self, base_terms, scale=1.0):
        self.base = tuple(base_terms)
        self.scale = float(scale)

    def scale_partial(self, t, r, v, orbit):
        """Σ base accelerations (k, 3) [m/s²]."""
        acc = self.base[0].acceleration(t, r, v, orbit)
        for term in self.base[1:]:
            acc = acc + term.acceleration(t, r, v, orbit)
        return acc

    def acceleration(self, t, r, v, orbit):
        return self.scale * self.scale_partial(t, r, v, orbit)

    def partials(self, t, r, v, orbit):
        jr, jv = None, None
        for term in self.base:
            a, b = term.partials(t, r, v, orbit)
            jr = a if jr is None else jr + a
            if b is not None:
                jv = b if jv is None else jv + b
        return self.scale * jr, (None if jv is None else self.scale * jv)


class HillParameterDynamics:
    """DynamicsModel (n = 6 + k) of [r, v, p] in a Hill frame, p ⊂ (C_SRP, R, μ) estimated.

    orbit: the frame's orbit (``state(t) -> OrbitState``); gravity_terms: acceleration terms
    linear in μ, evaluated at the nominal ``gravity_mu_m3s2`` μ₀ and scaled by μ/μ₀ (point
    mass, C20/C22, a spherical-harmonic field); srp_terms: SRP terms at C_SRP = 1, scaled by
    C_SRP; fixed_terms: everything without an estimated parameter (solar tide, thrust, ...).
    estimated: names from :data:`PARAMETER_NAMES`; the state holds them after [r, v] in
    PARAMETER_NAMES order whatever the order given. A parameter not estimated keeps its
    nominal value (C_SRP = 1, μ = μ₀). R has no dynamics (only the camera sees it).

    Variational equations of the 6 × n block Ψ = ∂(r, v)(t)/∂(r, v, p)(t0)::

        Ψ̇ = A Ψ + [0₆ₓ₆ | B],  B = [∂a/∂p] below three zero rows,
        ∂a/∂C_SRP = Σ SRP terms at C_SRP = 1,  ∂a/∂R = 0,  ∂a/∂μ = a_grav(μ₀)/μ₀,

    Φ = [Ψ; 0 I]. ``propagate_many`` integrates all states (each with its own parameters) in
    one solve_ivp call, as :meth:`HillFrameDynamics.propagate_many`. rtol / atol: DOP853.
    """

    def __init__(self, orbit, gravity_terms, gravity_mu_m3s2, srp_terms=(), fixed_terms=(),
                 estimated=PARAMETER_NAMES, rtol=1e-10, atol=1e-12):
        unknown = sorted(set(estimated) - set(PARAMETER_NAMES))
        if unknown:
            raise ValueError(f"unknown parameter(s) {unknown}; estimable: {list(PARAMETER_NAMES)}")
        self.estimated = tuple(p for p in PARAMETER_NAMES if p in estimated)
        self.gravity_terms, self.srp_terms = tuple(gravity_terms), tuple(srp_terms)
        if "mu" in self.estimated and not self.gravity_terms:
            raise ValueError("estimating mu needs at least one gravity term")
        if "c_srp" in self.estimated and not self.srp_terms:
            raise ValueError("estimating c_srp needs an SRP term in the dynamics")
        if not gravity_mu_m3s2 > 0:
            raise ValueError(f"gravity_mu_m3s2 must be > 0, got {gravity_mu_m3s2!r}")
        self.orbit = orbit
        self.mu0 = float(gravity_mu_m3s2)
        self.fixed_terms = tuple(fixed_terms)
        self.rtol, self.atol = float(rtol), float(atol)
        self.n = 6 + len(self.estimated)
        #: state index of each estimated parameter
        self.index = {p: 6 + i for i, p in enumerate(self.estimated)}
        self._core = HillFrameDynamics(orbit, self.fixed_terms, self.rtol, self.atol)

    def with_terms(self, *extra_terms) -> "HillParameterDynamics":
        """A copy with more fixed acceleration terms (e.g. a ConstantAcceleration thrust)."""
        return HillParameterDynamics(self.orbit, self.gravity_terms, self.mu0, self.srp_terms,
                                     self.fixed_terms + tuple(extra_terms), self.estimated,
                                     self.rtol, self.atol)

    # ------------------------------------------------------------------ parameters
    def _scales(self, X):
        """(C_SRP (k,), μ/μ₀ (k,)) of states X (k, n)."""
        one = np.ones(len(X))
        c = X[:, self.index["c_srp"]] if "c_srp" in self.index else one
        g = X[:, self.index["mu"]] / self.mu0 if "mu" in self.index else one
        return c, g

    def hill_dynamics(self, x) -> HillFrameDynamics:
        """The 6-state HillFrameDynamics with x's C_SRP and μ (e.g. what guidance targets)."""
        c, g = self._scales(np.asarray(x, float).reshape(1, self.n))
        terms = [ScaledTerm(self.gravity_terms, g[0])]
        if self.srp_terms:
            terms.append(ScaledTerm(self.srp_terms, c[0]))
        return HillFrameDynamics(self.orbit, terms + list(self.fixed_terms), self.rtol, self.atol)

    def _unit_accelerations(self, t, r, v, orbit):
        """(a_grav(μ₀) (k, 3), a_srp(C_SRP = 1) (k, 3)) [m/s²]."""
        ag = ScaledTerm(self.gravity_terms).scale_partial(t, r, v, orbit) \
            if self.gravity_terms else np.zeros_like(r)
        asrp = ScaledTerm(self.srp_terms).scale_partial(t, r, v, orbit) \
            if self.srp_terms else np.zeros_like(r)
        return ag, asrp

    def parameter_partials(self, t, X) -> np.ndarray:
        """∂a/∂p (k, 3, n − 6) [m/s² per unit of each estimated parameter], states X (k, n)."""
        X = np.atleast_2d(np.asarray(X, float))
        r, v = X[:, :3], X[:, 3:6]
        ag, asrp = self._unit_accelerations(t, r, v, self.orbit.state(t))
        cols = {"c_srp": asrp, "radius": np.zeros_like(r), "mu": ag / self.mu0}
        return np.stack([cols[p] for p in self.estimated], axis=2) if self.estimated \
            else np.zeros((len(X), 3, 0))

    # ------------------------------------------------------------------ right-hand side
    def acceleration(self, t, X) -> np.ndarray:
        """r̈ (k, 3) [m/s²] of states X (k, n), each with its own parameters."""
        X = np.atleast_2d(np.asarray(X, float))
        r, v = X[:, :3], X[:, 3:6]
        c, g = self._scales(X)
        ag, asrp = self._unit_accelerations(t, r, v, self.orbit.state(t))
        return self._core.acceleration(t, X[:, :6]) + g[:, None] * ag + c[:, None] * asrp

    def jacobian(self, t, x) -> np.ndarray:
        """Continuous-time A = ∂Ẋ/∂X (n, n) at one state x (n,)."""
        x = np.asarray(x, float).reshape(self.n)
        a = np.zeros((self.n, self.n))
        a[:6, :6] = self.hill_dynamics(x).jacobian(t, x[:6])
        a[3:6, 6:] = self.parameter_partials(t, x[None, :])[0]
        return a

    def _derivative(self, t, X):
        out = np.zeros_like(X)
        out[:, :3] = X[:, 3:6]
        out[:, 3:6] = self.acceleration(t, X)
        return out

    def _solve(self, fun, y0, t0, t1):
        sol = solve_ivp(fun, (float(t0), float(t1)), y0, method="DOP853", rtol=self.rtol,
                        atol=self.atol)
        if sol.status < 0:
            raise RuntimeError(f"Hill-frame parameter-state integration failed: {sol.message}")
        return sol.y[:, -1]

    # ------------------------------------------------------------------ DynamicsModel
    def propagate(self, x, t0, t1) -> np.ndarray:
        """X (n,) at t1 from X at t0 [s] (parameters constant)."""
        return self.propagate_many(np.asarray(x, float).reshape(1, self.n), t0, t1)[0]

    def propagate_many(self, X, t0, t1) -> np.ndarray:
        """(k, n) -> (k, n), all states stacked in one solve_ivp call."""
        X = np.array(X, float).reshape(-1, self.n)
        if t1 == t0:
            return X
        k = len(X)
        par = X[:, 6:]

        def fun(t, y):
            s = np.hstack([y.reshape(k, 6), par])
            return self._derivative(t, s)[:, :6].ravel()

        X[:, :6] = self._solve(fun, X[:, :6].ravel(), t0, t1).reshape(k, 6)
        return X

    def propagate_stm(self, x, t0, t1):
        """(X(t1) (n,), Φ(t1, t0) (n, n)) from the 6 + 6n variational equations."""
        x = np.asarray(x, float).reshape(self.n)
        if t1 == t0:
            return x.copy(), np.eye(self.n)
        dyn = self.hill_dynamics(x)
        n = self.n

        def fun(t, y):
            s = y[:6]
            psi = y[6:].reshape(6, n)
            dpsi = dyn.jacobian(t, s) @ psi
            if n > 6:
                dpsi[3:6, 6:] += self.parameter_partials(t, np.append(s, x[6:])[None, :])[0]
            return np.concatenate([dyn.derivative(t, s), dpsi.ravel()])

        psi0 = np.eye(6, n)
        y = self._solve(fun, np.concatenate([x[:6], psi0.ravel()]), t0, t1)
        out = x.copy()
        out[:6] = y[:6]
        phi = np.eye(n)
        phi[:6] = y[6:].reshape(6, n)
        return out, phi


def with_point_mass_gravity(dynamics: HillFrameDynamics, mu_m3s2) -> HillFrameDynamics:
    """The same Hill-frame dynamics with its gravity terms (point mass, C20/C22, spherical
    harmonics) replaced by a point mass μ [m³/s²]: the filter's lower-fidelity body of
    Takahashi §6.2.1 (truth 5×5 harmonics, filter and guidance point mass)."""
    kept = [t for t in dynamics.terms if not isinstance(t, GRAVITY_TERMS)]
    if len(kept) == len(dynamics.terms):
        raise ValueError("the dynamics have no gravity term to replace by a point mass")
    return HillFrameDynamics(dynamics.orbit, [PointMassGravity(float(mu_m3s2)), *kept],
                             dynamics.rtol, dynamics.atol)


def parameter_dynamics_from_hill(dynamics: HillFrameDynamics, mu_m3s2, estimated,
                                 ) -> HillParameterDynamics:
    """:class:`HillParameterDynamics` of a body's uncontrolled Hill-frame dynamics.

    dynamics: e.g. ``SmallBody.hill_dynamics``; its point-mass, C20/C22 and body-fixed
    (spherical-harmonic) terms become the μ-scaled gravity at the body's μ₀ = ``mu_m3s2``
    [m³/s²] (``SmallBody.gm``), its SRP terms the C_SRP-scaled SRP, the rest (solar tide)
    fixed terms. ValueError if an estimated parameter has no term to act on.
    """
    grav = [t for t in dynamics.terms if isinstance(t, GRAVITY_TERMS)]
    srp = [t for t in dynamics.terms if isinstance(t, SRP_TERMS)]
    fixed = [t for t in dynamics.terms if not isinstance(t, GRAVITY_TERMS + SRP_TERMS)]
    if "c_srp" in estimated and not srp:
        raise ValueError("cannot estimate c_srp: the body's Hill dynamics has no SRP term "
                         "(set body.srp_accel_1au_m_s2 > 0)")
    return HillParameterDynamics(dynamics.orbit, grav, mu_m3s2, srp, fixed, estimated,
                                 dynamics.rtol, dynamics.atol)


class ManeuverSlotDynamics:
    """DynamicsModel (n = coast.n + 4): a coast state followed by one burn slot [ΔV (3), τ].

    coast: any DynamicsModel whose state starts with [r, v] (``propagate``,
    ``propagate_many``, ``propagate_stm`` and ``jacobian``; e.g. a
    :class:`HillParameterDynamics`, or the thrusted Hill dynamics of the onboard filter); the
    slot occupies X[m:m+3] (ΔV [m/s], the coast's velocity frame) and X[m+3] (τ [s]),
    m = coast.n (:attr:`slots`). A burn with t0 ≤ τ < t1 is applied as the impulsive jump of
    :mod:`gnc_nodes.models.maneuver` (v⁺ = v⁻ + ΔV; Φ(τ⁺, τ⁻) with ∂v/∂ΔV = I, ∂r/∂τ = −ΔV and
    the exact Coriolis ∂v/∂τ = −(∂a/∂v) ΔV), Φ(t1, t0) = Φ(t1, τ⁺) Φ(τ⁺, τ⁻) Φ(τ⁻, t0)
    (Eq. D.1); otherwise the slot is constant and Φ is the coast's, embedded.
    ``propagate_many`` groups the states by τ (sigma points share it except those displaced
    along τ), so the coast stays one batched call per group. fire=False: the slot is carried
    as constants and never applied (a filter that applies the jump itself, at its estimated
    τ, :meth:`gnc_nodes.flight.hill_filters.HillFilter.predict_to`).
    """

    def __init__(self, coast, fire=True):
        self.coast = coast
        self.fire = bool(fire)
        m = int(coast.n)
        self.n = m + 4
        self.slots = ManeuverSlots(delta_v_index=m, burn_time_index=m + 3)

    def _coast(self, x, t0, t1, with_stm):
        """Coast of X (n,) from t0 to t1 (no burn); returns (X1, Φ (n, n) or None)."""
        m = self.n - 4
        out = x.copy()
        if t1 == t0:
            return out, (np.eye(self.n) if with_stm else None)
        if not with_stm:
            out[:m] = self._coast_state(x[:m], t0, t1)
            return out, None
        out[:m], phi_m = self.coast.propagate_stm(x[:m], t0, t1)
        phi = np.eye(self.n)
        phi[:m, :m] = phi_m
        return out, phi

    def _coast_state(self, x_coast, t0, t1):
        return self.coast.propagate(x_coast, t0, t1)

    def _flow(self, x, t0, t1, with_stm):
        x = np.asarray(x, float).reshape(self.n)
        tau = float(x[self.slots.burn_time_index])
        if not (self.fire and t0 <= tau < t1):
            return self._coast(x, t0, t1, with_stm)
        x_minus, phi_before = self._coast(x, t0, tau, with_stm)
        x_plus = impulse_state_jump(x_minus, self.slots)
        x1, phi_after = self._coast(x_plus, tau, t1, with_stm)
        if not with_stm:
            return x1, None
        acc_v = self.coast.jacobian(tau, x_plus[:self.n - 4])[3:6, 3:6]
        jump = impulse_transition(x_minus, self.slots, accel_velocity_partial=acc_v)
        return x1, phi_after @ jump @ phi_before

    def jacobian(self, t, x) -> np.ndarray:
        """Continuous-time A = ∂Ẋ/∂X (n, n) between burns (slot columns zero)."""
        m = self.n - 4
        a = np.zeros((self.n, self.n))
        a[:m, :m] = self.coast.jacobian(t, np.asarray(x, float)[:m])
        return a

    def propagate(self, x, t0, t1) -> np.ndarray:
        """X (n,) at t1 from X at t0 [s], applying the slot's burn if t0 ≤ τ < t1."""
        return self._flow(x, t0, t1, False)[0]

    def propagate_stm(self, x, t0, t1):
        """(X(t1) (n,), Φ(t1, t0) (n, n)), burn jump included (Eq. D.1)."""
        return self._flow(x, t0, t1, True)

    def propagate_many(self, X, t0, t1) -> np.ndarray:
        """(k, n) -> (k, n): one batched coast per group of states with the same τ."""
        X = np.array(X, float).reshape(-1, self.n)
        m, k_tau = self.n - 4, self.slots.burn_time_index
        taus = X[:, k_tau]
        fires = (t0 <= taus) & (taus < t1) & self.fire
        out = X.copy()
        if not fires.any():
            out[:, :m] = self.coast.propagate_many(X[:, :m], t0, t1)
            return out
        out[~fires, :m] = self.coast.propagate_many(X[~fires, :m], t0, t1)
        for tau in np.unique(taus[fires]):
            g = np.flatnonzero(fires & (taus == tau))
            s = self.coast.propagate_many(X[g, :m], t0, tau)
            s[:, 3:6] += X[g][:, self.slots.delta_v]
            out[g, :m] = self.coast.propagate_many(s, tau, t1)
        return out


class ParameterStateDynamics(ManeuverSlotDynamics):
    """DynamicsModel (n = 13) of X = [r, v, C_SRP, R, μ, ΔV_i, τ_i] in a Hill frame.

    orbit: the frame's orbit (``state(t) -> OrbitState``, e.g. ``body.orbit()``);
    srp_accel_1au_m_s2: cannonball P0 (1 + ρ) A/M at 1 AU [m/s²], scaled by the state's C_SRP;
    fixed_terms: further :class:`~gnc_nodes.models.hill.AccelerationTerm` with no estimated
    parameter (solar tide, a third-body gravity gradient, ...); rtol / atol: DOP853 tolerances
    (atol in m, m/s and STM units). gravity: terms linear in μ at ``gravity_mu_m3s2`` μ₀
    (default: the point mass, :class:`EstimatedPointMass` at μ₀ = 1), scaled by the state's
    μ/μ₀. The coasts are those of :class:`HillParameterDynamics` with all three parameters,
    the burn slot that of :class:`ManeuverSlotDynamics` (at :data:`SLOTS`).
    """

    def __init__(self, orbit, srp_accel_1au_m_s2, fixed_terms=(), rtol=1e-10, atol=1e-12,
                 gravity=None, gravity_mu_m3s2=1.0):
        self.orbit = orbit
        self.srp_accel_1au = float(srp_accel_1au_m_s2)
        self.fixed_terms = tuple(fixed_terms)
        self.rtol, self.atol = float(rtol), float(atol)
        self.gravity = (EstimatedPointMass(1.0),) if gravity is None else tuple(gravity)
        self.coast_dynamics = HillParameterDynamics(
            orbit, self.gravity, 1.0 if gravity is None else gravity_mu_m3s2,
            (CannonballSRP(self.srp_accel_1au),), self.fixed_terms, PARAMETER_NAMES,
            self.rtol, self.atol)
        super().__init__(self.coast_dynamics)
        assert self.n == STATE_DIM and self.slots == SLOTS

    def hill_dynamics(self, x) -> HillFrameDynamics:
        """The 6-state HillFrameDynamics with x's C_SRP and μ (what guidance targets with)."""
        return self.coast_dynamics.hill_dynamics(np.asarray(x, float)[:9])

    def _coast_state(self, x_coast, t0, t1):
        # the 6-state flow at the state's C_SRP and μ (the campaigns' published numbers)
        out = np.array(x_coast, float)
        out[:6] = self.hill_dynamics(out).propagate(out[:6], t0, t1)
        return out


def process_noise(dt_s, sigma_acc_m_s2, n=STATE_DIM) -> np.ndarray:
    """Q (n, n) of SNC on (r, v) (piecewise-constant acceleration, σ [m/s²]); zero elsewhere.

    Takahashi's end-to-end σ_snc = 1e-11 km/s² = 1e-8 m/s² (Tab. 6.7).
    """
    q = np.zeros((n, n))
    q[:6, :6] = snc_q(abs(float(dt_s)), sigma_acc_m_s2)
    return q


def insert_maneuver(x, P, prior_x, prior_P, slots=SLOTS):
    """(X, P) with the (ΔV_i, τ_i) slot replaced by an a priori (4,), (4, 4) (notes §2.2).

    prior_x, prior_P: e.g. ``DvMeasurement.prior()`` of :mod:`gnc_nodes.models.dv_meter`. The
    slot's cross-covariances are zeroed: the reading is independent of everything the filter
    knows. slots: where ΔV and τ sit (contiguous, τ after ΔV; default the 13-element state's).
    Returns copies.
    """
    x = np.array(x, float)
    P = np.array(P, float)
    s = slice(slots.delta_v_index, slots.burn_time_index + 1)
    if slots.burn_time_index != slots.delta_v_index + 3:
        raise ValueError(f"insert_maneuver needs τ right after ΔV, got {slots}")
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
