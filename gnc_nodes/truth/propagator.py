"""Truth propagation of the body-fixed two-body EOM (Eq. 2.14) with piecewise-constant thrust.

The thrust history is a :class:`~gnc_nodes.models.thrust.ThrustSchedule` (open
loop plus explicit burns, no callables): between two consecutive switch times the
thrust is constant, so each such interval is integrated separately
(``scipy.integrate.solve_ivp``, DOP853) and every on/off time is hit exactly. The
output knots (t, r, v, a) are the accepted integrator steps; they feed
:class:`gnc_nodes.models.trajectory.HermiteTrajectory`.
Units: s, m, m/s, m/s²; body-fixed rotating frame.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from gnc_nodes.models.thrust import ThrustSchedule

__all__ = ["Propagation", "propagate", "jacobi_at_end"]


class Propagation(NamedTuple):
    """Knots of one propagation (a switch time appears twice: left limit, then right)."""

    t: np.ndarray      # (K,) [s], non-decreasing
    r: np.ndarray      # (K, 3) [m]
    v: np.ndarray      # (K, 3) [m/s]
    a: np.ndarray      # (K, 3) [m/s²], r̈ including the thrust of the interval
    y1: np.ndarray     # (6,) final state [r, v] at t1


def propagate(dynamics, t0, y0, t1, schedule=None, rtol=1e-10, atol=1e-9, max_step=np.inf,
              *, burns=None, open_loop=None):
    """Integrate Eq. 2.14 from (t0, y0) to t1 with DOP853, one solve per constant-thrust interval.

    dynamics: :class:`~gnc_nodes.models.rotating_frame.RotatingBodyDynamics` or
    :class:`~gnc_nodes.models.hill.ControlledHillDynamics` (needs ``make_rhs(thrust)`` and
    vectorised ``acceleration(r, v, thrust, t=...)``); y0 (6,) [m, m/s];
    schedule: :class:`~gnc_nodes.models.thrust.ThrustSchedule` or None (no thrust); rtol,
    atol (scalar or (6,), [m, m/s]) and max_step [s] are passed to solve_ivp (atol = 1e-9
    is ≈ 1e-12 of a 1 km position and far below hovering speeds of mm/s; max_step bounds
    the knot spacing for the Hermite interpolation). Instead of ``schedule`` the keywords
    ``burns`` (:class:`~gnc_nodes.models.thrust.Burn` or (start_s, duration_s, acc), any
    order) / ``open_loop`` (3,) [m/s²] may be given.
    Returns :class:`Propagation` (knots_t, knots_r, knots_v, knots_a, y1).
    """
    t0, t1 = float(t0), float(t1)
    if not t1 >= t0:
        raise ValueError("t1 must be >= t0")
    y = np.asarray(y0, dtype=float).reshape(6).copy()
    if burns is not None or open_loop is not None:
        if schedule is not None:
            raise ValueError("give either schedule or burns/open_loop, not both")
        schedule = ThrustSchedule(open_loop, () if burns is None else burns)
    if schedule is None:
        schedule = ThrustSchedule()
    pieces = schedule.segments(t0, t1) if t1 > t0 else [(t0, t1, schedule.acc_at(t0))]
    ts, ys, accs = [], [], []
    for ta, tb, thrust in pieces:
        if tb > ta:
            sol = solve_ivp(dynamics.make_rhs(thrust), (ta, tb), y, method="DOP853",
                            rtol=rtol, atol=atol, max_step=max_step)
            if sol.status != 0:
                raise RuntimeError(f"integration failed on [{ta}, {tb}]: {sol.message}")
            t_seg, y_seg = sol.t, sol.y.T
            t_seg[-1] = tb                                  # exact switch time
        else:                                               # t0 == t1
            t_seg, y_seg = np.array([ta]), y[None, :]
        ts.append(t_seg)
        ys.append(y_seg)
        accs.append(dynamics.acceleration(y_seg[:, :3], y_seg[:, 3:], thrust, t=t_seg))
        y = y_seg[-1].copy()
    t = np.concatenate(ts)
    states = np.concatenate(ys)
    return Propagation(t, states[:, :3].copy(), states[:, 3:].copy(), np.concatenate(accs), y)


def jacobi_at_end(dynamics, result, schedule=None):
    """Jacobi constant J(t1) [m²/s²] (Eq. 2.15) with the thrust acting just before t1
    (the open loop alone for a zero-length propagation)."""
    schedule = ThrustSchedule() if schedule is None else schedule
    t = result.t
    t_prev = t[t < t[-1]][-1] if np.any(t < t[-1]) else t[-1]
    thrust = schedule.segments(t_prev, t[-1])[-1][2] if t_prev < t[-1] else schedule.open_loop_acc
    return float(dynamics.jacobi(result.y1[:3], result.y1[3:], thrust))


def coast_to_first_event(rhs, t0, y0, t1, events, rtol=1e-10, atol=1e-9, max_step=np.inf):
    """Integrate a coast arc (DOP853) from (t0, y0) until the first of ``events`` fires or t1.

    ``events``: solve_ivp event functions g(t, y) (direction/terminal as the caller sets).
    Returns (t (K,), y (K, 6), index of the event or None); the arc excludes t0 and ends
    exactly at the event time (or at t1). Shared by the closed-loop dead-band experiments
    and the sliding descent, whose burns start at detected boundary crossings.
    """
    sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol,
                    max_step=max_step, events=events)
    if sol.status == -1:
        raise RuntimeError(f"coast integration failed at t={t0}: {sol.message}")
    hit = [i for i, te in enumerate(sol.t_events) if len(te)]
    if not hit:
        return sol.t[1:], sol.y.T[1:], None
    k = min(hit, key=lambda i: sol.t_events[i][0])
    t_c, y_c = float(sol.t_events[k][0]), sol.y_events[k][0].copy()
    keep = sol.t < t_c
    return np.append(sol.t[keep][1:], t_c), np.vstack([sol.y.T[keep][1:], y_c]), k
