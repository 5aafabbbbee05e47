"""Constant-thrust translation, phantom-target correction, free drop and way-point chaining.

Broschart (2006) Ch. VI (notes §5.1-5.3, §7 item 9). Frame: small-body-fixed rotating
frame; m, s, m/s, thrust T is an acceleration [m/s²] held constant in that frame.
``dynamics`` is a :class:`gnc_nodes.models.rotating_frame.RotatingBodyDynamics` (it gives
A of Eq. 2.18, f of Eq. 2.19, ∇U and ∂²U/∂r²).

Linear model about r_ref, state x = [r; ṙ]:

    ẋ = A x + B f,   B = [0; I],   f = T + ∇U|ref − ∂²U/∂r²|ref r_ref        (2.17-2.19)
    x(t) = Φ(t) x0 + Γ(t) f,   Φ = e^{At},  Γ = ∫₀ᵗ e^{Aτ} dτ B = A⁻¹(e^{At} − I) B   (5.42-5.43)

Φ and Γ come from one exponential of the augmented matrix [[A, B], [0, 0]] t, so A need not
be invertible (e.g. no gravity and no spin, where the result is plain kinematics).

* :func:`constant_thrust` — Eqs. 6.2-6.4: the constant T that takes (r0, ṙ0) to r_target in
  t_f in the model linearised at r0, and the predicted final velocity. Solved in the
  equivalent form r_f = Φ_r x0 + Γ_r f (Γ_r = top 3×3 of Γ) for f, then ṙ_f = Φ_v x0 + Γ_v f;
  with A invertible this is algebraically identical to the printed G = (e^{At_f} − I)⁻¹A form,
  which :func:`constant_thrust_eq62` evaluates literally (the tests compare the two).
* :func:`linearization_error` — Eq. 6.7: E(t) = [r; ṙ]_true − [r; ṙ]_linear, with the true
  solution written with the gravity-free matrix A₀ (Eq. 6.5, 6.6 — printed top-left block
  0₃ₓ₁ is an erratum for 0₃ₓ₃, notes §8) and the attraction ∇U evaluated along a given
  path (the linear path in the thesis) with the on-board gravity model: no integration
  of the nonlinear EOM. (Eqs. 6.5/6.7 print the integrand's ∇U at r_true(t); it is
  r_true(τ), the integration variable.) E is formed as [A₀ solution with ∇U along the path]
  − [linear solution], which is Eq. 6.7 term by term.
* :func:`phantom_target_translation` — Eq. 6.8: aim at r_phantom = r_target − E(t_f)(1:3);
  the final-velocity estimate is Eq. 6.3 for the phantom plus E(t_f)(4:6). ``iterations=1``
  is the thesis; more iterations re-evaluate E along the corrected path (lin + E), a Picard
  sweep of Eq. 6.5 whose fixed point is a nonlinear trajectory that hits r_target.
* :func:`free_drop_initial_state` — Eq. 6.1 (A and f at the touchdown point, T = 0), and
  :func:`free_drop_from_velocity` — the line of start positions for a given start velocity.
* :func:`plan_waypoints` / :func:`legs_schedule` — successive constant-thrust legs between
  way-points (§7.3 advice), each leg starting from the previous leg's predicted arrival
  state, as :class:`gnc_nodes.models.thrust.Burn` arcs of a ``ThrustSchedule``.

Quadrature of Eq. 6.5/6.7: on a uniform grid of ``n_steps`` intervals the attraction along
the path is interpolated by a cubic Hermite polynomial per interval (values ∇U and rates
∂²U/∂r² ṙ at the nodes) and the A₀ system is stepped exactly for that polynomial forcing
(augmented matrix exponential). The interpolation error is O(h⁴); for a 250 m, 1200 s leg
near Itokawa, 48 steps agree with 400 steps to 0.08 mm (24 steps: 1 mm).
"""
from __future__ import annotations

from typing import List, NamedTuple, Sequence

import numpy as np

from gnc_nodes.flight.linear_propagation import expm_small
from gnc_nodes.models.thrust import Burn, ThrustSchedule

__all__ = [
    "transfer_matrices", "linear_path", "constant_thrust", "constant_thrust_eq62",
    "velocity_for_thrust",
    "linearization_error", "phantom_target_translation", "free_drop_initial_state",
    "free_drop_from_velocity", "TranslationSolution", "PathError", "Leg", "plan_waypoints",
    "legs_schedule", "WaypointGuidance",
]

DEFAULT_STEPS = 48


# ----------------------------------------------------------------------------- linear model
def transfer_matrices(a, t):
    """(Φ (6, 6), Γ (6, 3)) of the linear model: x(t) = Φ x0 + Γ f (Eqs. 5.42-5.43).

    a: 6×6 system matrix (Eq. 2.18); t [s] (may be negative). Γ = ∫₀ᵗ e^{Aτ}dτ B from the
    exponential of [[A, B], [0, 0]] t, valid for singular A too.
    """
    m = np.zeros((9, 9))
    m[:6, :6] = a
    m[3:6, 6:9] = np.eye(3)
    e = expm_small(m * float(t))
    return e[:6, :6].copy(), e[:6, 6:9].copy()


def _model(dynamics, r_ref):
    r_ref = np.asarray(r_ref, float).reshape(3)
    return (np.asarray(dynamics.linear_system_matrix(r_ref), float),
            np.asarray(dynamics.forcing(r_ref), float))


def linear_path(dynamics, r_ref, x0, thrust, t_f, n_steps=DEFAULT_STEPS):
    """Nodes (times (n+1,), states (n+1, 6)) of the linear-model solution (Eq. 5.43) from x0
    with constant thrust, gravity linearised at r_ref; uniform steps of t_f / n_steps."""
    a, f0 = _model(dynamics, r_ref)
    return _linear_nodes(a, f0 + np.asarray(thrust, float), x0, t_f, n_steps)


def _linear_nodes(a, f, x0, t_f, n_steps):
    h = float(t_f) / n_steps
    phi, gam = transfer_matrices(a, h)
    drive = gam @ f
    xs = np.empty((n_steps + 1, 6))
    xs[0] = np.asarray(x0, float).reshape(6)
    for i in range(n_steps):
        xs[i + 1] = phi @ xs[i] + drive
    return np.linspace(0.0, float(t_f), n_steps + 1), xs


# ----------------------------------------------------------------------------- Eqs. 6.2-6.4
class TranslationSolution(NamedTuple):
    """A constant-thrust leg from (r0, ṙ0) to ``r_target`` in ``t_f`` (body-fixed frame).

    thrust (3,) [m/s²]; v_final (3,) [m/s] predicted arrival velocity (Eq. 6.3, plus
    E(t_f)(4:6) when corrected); r_aim (3,) the point the linear model is aimed at (= target
    for Eq. 6.2, the phantom of Eq. 6.8 otherwise); error (6,) the estimated E(t_f) of Eq.
    6.7 for the final thrust (zeros if uncorrected); iterations: phantom updates made;
    last_update_m: size of the last phantom update [m] (0 if none).
    """

    thrust: np.ndarray
    v_final: np.ndarray
    r_aim: np.ndarray
    r_target: np.ndarray
    r0: np.ndarray
    v0: np.ndarray
    t_f: float
    error: np.ndarray
    iterations: int
    last_update_m: float


def _solve_thrust(a, f0, x0, r_aim, t_f):
    phi, gam = transfer_matrices(a, t_f)
    f = np.linalg.solve(gam[:3], r_aim - phi[:3] @ x0)        # r(t_f) = Φ_r x0 + Γ_r f
    v_f = phi[3:] @ x0 + gam[3:] @ f                          # Eq. 6.3 (equivalent form)
    return f - f0, v_f                                        # Eq. 6.2: T = f − ∇U0 + ∂²U0 r0


def constant_thrust(dynamics, r0, v0, r_target, t_f):
    """Eqs. 6.2-6.4: constant thrust from (r0, v0) to r_target in t_f [s], gravity linearised
    at r0 (exact in the linear model). Returns :class:`TranslationSolution` (uncorrected)."""
    r0 = np.asarray(r0, float).reshape(3)
    v0 = np.asarray(v0, float).reshape(3)
    r_target = np.asarray(r_target, float).reshape(3)
    a, f0 = _model(dynamics, r0)
    thrust, v_f = _solve_thrust(a, f0, np.r_[r0, v0], r_target, float(t_f))
    return TranslationSolution(thrust, v_f, r_target.copy(), r_target.copy(), r0, v0, float(t_f),
                               np.zeros(6), 0, 0.0)


def velocity_for_thrust(dynamics, r0, r_target, thrust, t_f, phantom_iterations=0,
                        tol_m_s=1e-9, max_iterations=50):
    """The start velocity ṙ0 (3,) [m/s] for which the constant-thrust solution from r0 to
    r_target in t_f [s] is ``thrust`` (3,) [m/s²]: the inverse of :func:`constant_thrust`
    (phantom_iterations = 0) or of :func:`phantom_target_translation` with that many phantom
    iterations (the thrust a publication prints after its Eq. 6.8 correction).

    Eq. 5.43, r(t_f) = Φ_rr r0 + Φ_rv ṙ0 + Γ_r (T + f0), is linear in ṙ0 for a given aim point;
    with the correction the aim (the phantom target) depends on ṙ0, so the aim and ṙ0 are
    iterated to a fixed point (|Δṙ0| ≤ tol_m_s; the phantom moves by metres per m/s, so this
    contracts fast). Needs Φ_rv invertible (t_f > 0 away from resonances). Raises
    RuntimeError if it does not converge in max_iterations. Used to recover a start velocity
    a publication states only loosely from the thrust it prints (Broschart 2006 §6.5)."""
    r0 = np.asarray(r0, float).reshape(3)
    r_target = np.asarray(r_target, float).reshape(3)
    thrust = np.asarray(thrust, float).reshape(3)
    a, f0 = _model(dynamics, r0)
    phi, gam = transfer_matrices(a, float(t_f))

    def solve(aim):
        return np.linalg.solve(phi[:3, 3:], aim - phi[:3, :3] @ r0 - gam[:3] @ (thrust + f0))

    v0 = solve(r_target)
    if phantom_iterations <= 0:
        return v0
    for _ in range(int(max_iterations)):
        aim = phantom_target_translation(dynamics, r0, v0, r_target, t_f,
                                         iterations=phantom_iterations).r_aim
        v_new = solve(aim)
        if np.linalg.norm(v_new - v0) <= tol_m_s:
            return v_new
        v0 = v_new
    raise RuntimeError(f"velocity_for_thrust: no fixed point within {max_iterations} iterations")


def constant_thrust_eq62(dynamics, r0, v0, r_target, t_f):
    """Eqs. 6.2-6.4 exactly as printed (Matlab 1-based slices → 0-based here):

        G = (e^{A t_f} − I)⁻¹ A                                                  (6.4)
        ṙ(t_f) = G(1:3,4:6)⁻¹ (G(1:3,:) e^{A t_f} x0 − G(1:3,1:3) r(t_f))        (6.3)
        T = G(4:6,:) ([r(t_f); ṙ(t_f)] − e^{A t_f} x0) − ∇U|r0 + ∂²U/∂r²|r0 r0    (6.2)

    Needs A invertible (∂²J/∂r² invertible, §5.3.3). Returns (thrust (3,), v_final (3,)).
    """
    r0 = np.asarray(r0, float).reshape(3)
    x0 = np.r_[r0, np.asarray(v0, float).reshape(3)]
    r_f = np.asarray(r_target, float).reshape(3)
    a = np.asarray(dynamics.linear_system_matrix(r0), float)
    e_at = expm_small(a * float(t_f))
    g = np.linalg.solve(e_at - np.eye(6), a)
    v_f = np.linalg.solve(g[:3, 3:], g[:3, :] @ e_at @ x0 - g[:3, :3] @ r_f)
    grad, hess = dynamics.gravity.acceleration_and_gradient(r0)
    thrust = g[3:, :] @ (np.r_[r_f, v_f] - e_at @ x0) - grad + hess @ r0
    return thrust, v_f


# ----------------------------------------------------------------------------- Eq. 6.7
class PathError(NamedTuple):
    """Eq. 6.7 on the node grid: times (n+1,), linear (n+1, 6) the linear-model states,
    predicted (n+1, 6) the Eq. 6.5 states with ∇U taken along the supplied path,
    error (n+1, 6) = predicted − linear (E(t) of Eq. 6.7)."""

    times: np.ndarray
    linear: np.ndarray
    predicted: np.ndarray
    error: np.ndarray


class _A0Stepper:
    """Exact step of ẋ = A₀x + B p(s) for a cubic p on one interval of length h."""

    def __init__(self, spin_rate, h):
        w = float(spin_rate)
        m = np.zeros((18, 18))
        m[:3, 3:6] = np.eye(3)
        m[3, 0] = m[4, 1] = w * w                               # A₀ (Eq. 6.6, 0₃ₓ₃ corrected)
        m[3, 4], m[4, 3] = 2.0 * w, -2.0 * w
        m[3:6, 6:9] = np.eye(3)                                 # x' += B u0
        m[6:9, 9:12] = m[9:12, 12:15] = m[12:15, 15:18] = np.eye(3)   # u_k' = u_{k+1}
        e = expm_small(m * h)
        self.h = h
        self.phi = e[:6, :6].copy()
        self.gam = e[:6, 6:].copy()                             # (6, 12) on (u0, u1, u2, u3)

    def step(self, x, g0, g1, d0, d1):
        """x at the interval start, attraction (+thrust) g and its rate d at both ends."""
        h = self.h
        c2 = (3.0 * (g1 - g0) / h - 2.0 * d0 - d1) / h
        c3 = (2.0 * (g0 - g1) / h + d0 + d1) / (h * h)
        return self.phi @ x + self.gam @ np.concatenate([g0, d0, 2.0 * c2, 6.0 * c3])


def _predict_along(dynamics, x0, thrust, path, t_f):
    """States of Eq. 6.5 with ∇U taken along ``path`` (n+1, 6) on the uniform grid."""
    n = len(path) - 1
    stepper = _A0Stepper(dynamics.spin_rate, float(t_f) / n)
    grad, hess = dynamics.gravity.acceleration_and_gradient(path[:, :3])
    g = grad + np.asarray(thrust, float)
    d = np.einsum("nij,nj->ni", hess, path[:, 3:])            # d/dt ∇U = ∂²U/∂r² ṙ
    out = np.empty_like(path)
    out[0] = np.asarray(x0, float).reshape(6)
    for i in range(n):
        out[i + 1] = stepper.step(out[i], g[i], g[i + 1], d[i], d[i + 1])
    return out


def linearization_error(dynamics, r0, v0, thrust, t_f, path=None, n_steps=DEFAULT_STEPS):
    """E(t) of Eq. 6.7 for constant ``thrust`` from (r0, v0) over [0, t_f], gravity linearised
    at r0. ``path`` (n_steps+1, 6) is where ∇U of Eq. 6.5 is evaluated (default: the linear
    path itself, as in §6.3.1). Returns :class:`PathError`."""
    x0 = np.r_[np.asarray(r0, float).reshape(3), np.asarray(v0, float).reshape(3)]
    a, f0 = _model(dynamics, x0[:3])
    times, lin = _linear_nodes(a, f0 + np.asarray(thrust, float), x0, t_f, n_steps)
    path = lin if path is None else np.asarray(path, float)
    if path.shape != lin.shape:
        raise ValueError(f"path must have shape {lin.shape}, got {path.shape}")
    pred = _predict_along(dynamics, x0, thrust, path, t_f)
    return PathError(times, lin, pred, pred - lin)


# ----------------------------------------------------------------------------- Eq. 6.8
def phantom_target_translation(dynamics, r0, v0, r_target, t_f, iterations=1, tol_m=0.0,
                               n_steps=DEFAULT_STEPS):
    """Constant thrust to r_target corrected by a phantom target (Eqs. 6.7-6.8).

    iterations = 0: plain Eq. 6.2; 1: the thesis (E along the linear path of the Eq. 6.2
    solution, r_phantom = r_target − E(t_f)(1:3), re-solve for the phantom); k > 1: E is
    re-evaluated along the corrected path (linear path of the current thrust + the last E)
    and the phantom updated, stopping early once the update is below tol_m [m]. Every step
    uses only the on-board model (gravity evaluations, no nonlinear integration).
    Returns :class:`TranslationSolution`.
    """
    r0 = np.asarray(r0, float).reshape(3)
    v0 = np.asarray(v0, float).reshape(3)
    r_target = np.asarray(r_target, float).reshape(3)
    t_f = float(t_f)
    x0 = np.r_[r0, v0]
    a, f0 = _model(dynamics, r0)
    aim = r_target.copy()
    thrust, v_lin = _solve_thrust(a, f0, x0, aim, t_f)
    err = np.zeros(6)
    update = 0.0
    done = 0
    _, lin = _linear_nodes(a, f0 + thrust, x0, t_f, n_steps)
    path = lin
    for k in range(int(iterations)):
        pred = _predict_along(dynamics, x0, thrust, path, t_f)
        e_nodes = pred - lin                                   # Eq. 6.7 along `path`
        new_aim = r_target - e_nodes[-1, :3]                   # Eq. 6.8
        update = float(np.linalg.norm(new_aim - aim))
        aim = new_aim
        thrust, v_lin = _solve_thrust(a, f0, x0, aim, t_f)
        err = e_nodes[-1].copy()
        done = k + 1
        _, lin = _linear_nodes(a, f0 + thrust, x0, t_f, n_steps)
        path = lin + e_nodes                                   # corrected path for the new thrust
        if update <= tol_m:
            break
    return TranslationSolution(thrust, v_lin + err[3:], aim, r_target, r0, v0, t_f, err, done,
                               update)


# ----------------------------------------------------------------------------- Eq. 6.1
def free_drop_initial_state(dynamics, r_touchdown, v_touchdown, t_f):
    """Eq. 6.1: the start state (6,) that free-falls (T = 0) to r_touchdown with v_touchdown
    after t_f [s], A and f evaluated at the touchdown point:

        [r0; ṙ0] = e^{−A t_f} ([r(t_f); ṙ(t_f)] − A⁻¹(e^{A t_f} − I)[0; ∇U|td − ∂²U/∂r²|td r_td])

    On a polyhedron surface ∂²U/∂r² jumps by 4πGρ n̂n̂ᵀ across the face; pass a point just
    outside if the exterior limit is wanted."""
    r_td = np.asarray(r_touchdown, float).reshape(3)
    a, f = _model(dynamics, r_td)
    phi, gam = transfer_matrices(a, float(t_f))
    x_f = np.r_[r_td, np.asarray(v_touchdown, float).reshape(3)]
    return np.linalg.solve(phi, x_f - gam @ f)


def free_drop_from_velocity(dynamics, r_touchdown, v0, t_f):
    """The free drop of Eq. 6.1 with the start velocity v0 given instead of the touchdown
    velocity (§6.2: a line of start positions parameterised by t_f). Returns (r0 (3,),
    v_touchdown (3,))."""
    r_td = np.asarray(r_touchdown, float).reshape(3)
    v0 = np.asarray(v0, float).reshape(3)
    a, f = _model(dynamics, r_td)
    phi, gam = transfer_matrices(a, float(t_f))
    r0 = np.linalg.solve(phi[:3, :3], r_td - phi[:3, 3:] @ v0 - gam[:3] @ f)
    v_td = phi[3:, :3] @ r0 + phi[3:, 3:] @ v0 + gam[3:] @ f
    return r0, v_td


# ----------------------------------------------------------------------------- way-points
class Leg(NamedTuple):
    """One constant-thrust arc: Burn(start_s, duration_s, thrust) plus its solution."""

    start_s: float
    duration_s: float
    thrust: np.ndarray
    solution: TranslationSolution

    @property
    def burn(self) -> Burn:
        return Burn(self.start_s, self.duration_s, self.thrust)


def plan_waypoints(dynamics, r0, v0, waypoints: Sequence, durations_s: Sequence[float],
                   t_start_s=0.0, iterations=1, n_steps=DEFAULT_STEPS) -> List[Leg]:
    """Chain constant-thrust legs through ``waypoints`` ((K, 3) [m]) with leg durations
    ``durations_s`` (K,) [s], starting at t_start_s [s] from (r0, v0). Leg k starts at the
    previous way-point with the previous leg's predicted arrival velocity (Eq. 6.3 + E(4:6)),
    each gravity-linearised at its own start and phantom-corrected with ``iterations``.
    Returns the legs; :func:`legs_schedule` turns them into a ThrustSchedule."""
    waypoints = np.asarray(waypoints, float).reshape(-1, 3)
    durations_s = [float(d) for d in durations_s]
    if len(durations_s) != len(waypoints):
        raise ValueError("need one duration per way-point")
    if any(d <= 0 for d in durations_s):
        raise ValueError("leg durations must be > 0")
    legs = []
    r, v, t = np.asarray(r0, float).reshape(3), np.asarray(v0, float).reshape(3), float(t_start_s)
    for wp, dur in zip(waypoints, durations_s):
        sol = phantom_target_translation(dynamics, r, v, wp, dur, iterations=iterations,
                                         n_steps=n_steps)
        legs.append(Leg(t, dur, sol.thrust, sol))
        r, v, t = wp.copy(), sol.v_final, t + dur
    return legs


def legs_schedule(legs: Sequence[Leg], open_loop_acc=None) -> ThrustSchedule:
    """ThrustSchedule whose burns are the legs' constant-thrust arcs (open loop default 0)."""
    return ThrustSchedule(open_loop_acc, [leg.burn for leg in legs])


class WaypointGuidance:
    """Frame planner for chained constant-thrust legs (§6.3; §7.3: "chain short constant-thrust
    legs between way-points and re-solve with the latest state estimate").

    dynamics: on-board :class:`~gnc_nodes.models.rotating_frame.RotatingBodyDynamics`;
    waypoints (K, 3) [m]; durations_s (K,) [s]; t_start_s [s] start of the first leg;
    iterations: phantom-target iterations per leg (1 = the thesis, Eq. 6.8). Each leg is solved
    when the first frame inside it is planned, from the estimate at that frame's start and for
    the leg's remaining time; after the last leg the thrust is zero (coast / free drop).
    """

    def __init__(self, dynamics, waypoints, durations_s, t_start_s=0.0, iterations=1,
                 n_steps=DEFAULT_STEPS):
        self.dynamics = dynamics
        self.waypoints = np.asarray(waypoints, float).reshape(-1, 3)
        self.durations = np.asarray(durations_s, float).reshape(-1)
        if len(self.durations) != len(self.waypoints) or not len(self.waypoints):
            raise ValueError("need one leg duration per way-point (at least one way-point)")
        if np.any(self.durations <= 0):
            raise ValueError("leg durations must be > 0")
        self.leg_start = float(t_start_s) + np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        self.leg_end = self.leg_start + self.durations
        self.iterations = int(iterations)
        self.n_steps = int(n_steps)
        self.solutions: dict[int, TranslationSolution] = {}

    def plan_frame(self, t_start, t_end, x_est) -> List[Burn]:
        """Constant-thrust arcs [Burn] over [t_start, t_end] [s] from the estimate x_est (6,)
        at t_start. A leg not yet solved is solved now, from x_est, for its remaining time; it
        must therefore start at t_start or earlier (ValueError otherwise: leg boundaries fall
        on frame boundaries, which the scenario validation enforces)."""
        burns: List[Burn] = []
        x = np.asarray(x_est, float).reshape(6)
        for i in range(len(self.waypoints)):
            lo, hi = max(self.leg_start[i], t_start), min(self.leg_end[i], t_end)
            if hi - lo <= 1e-9:
                continue
            if i not in self.solutions:
                if lo > t_start + 1e-6:
                    raise ValueError(f"leg {i} starts inside a frame (t = {lo:.3f} s): leg "
                                     "boundaries must fall on frame boundaries")
                self.solutions[i] = phantom_target_translation(
                    self.dynamics, x[:3], x[3:], self.waypoints[i], self.leg_end[i] - t_start,
                    iterations=self.iterations, n_steps=self.n_steps)
            burns.append(Burn(float(lo), float(hi - lo), self.solutions[i].thrust))
        return burns
