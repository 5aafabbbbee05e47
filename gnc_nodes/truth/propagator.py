"""Truth propagation of the body-fixed two-body EOM (Eq. 2.14) with piecewise-constant thrust.

The thrust history is an explicit list of burns (no callables): between two
consecutive switch times the thrust is constant, so each such interval is
integrated separately (``scipy.integrate.solve_ivp``, DOP853) and every on/off
time is hit exactly. The output knots (t, r, v, a) are the accepted integrator
steps; they feed :class:`gnc_nodes.models.trajectory.HermiteTrajectory`.
Units: s, m, m/s, m/s²; body-fixed rotating frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Sequence, Tuple

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["Burn", "ThrustProfile", "Propagation", "propagate", "jacobi_at_end"]


class Burn(NamedTuple):
    """Constant thrust acceleration ``acc`` (3,) [m/s²] on [t_on, t_off) [s]."""

    t_on: float
    t_off: float
    acc: np.ndarray


@dataclass(frozen=True)
class ThrustProfile:
    """Piecewise-constant thrust: ``constant`` (3,) [m/s²] always on (e.g. open loop)
    plus ``burns`` (t_on, t_off, acc) sorted by t_on; overlapping burns add."""

    burns: Sequence[Tuple[float, float, Sequence[float]]] = ()
    constant: Sequence[float] = field(default=(0.0, 0.0, 0.0))

    def __post_init__(self):
        burns = tuple(Burn(float(a), float(b), np.asarray(c, dtype=float).reshape(3))
                      for a, b, c in self.burns)
        for b in burns:
            if not b.t_off >= b.t_on:
                raise ValueError(f"burn ends before it starts: {b}")
        if any(b2.t_on < b1.t_on for b1, b2 in zip(burns, burns[1:])):
            raise ValueError("burns must be sorted by t_on")
        object.__setattr__(self, "burns", burns)
        object.__setattr__(self, "constant", np.asarray(self.constant, dtype=float).reshape(3))

    @classmethod
    def from_burns(cls, burns=(), open_loop=(0.0, 0.0, 0.0)):
        """Profile from burns given as (t_on, t_off, acc) tuples or as objects with
        ``start_s``, ``duration_s``, ``acceleration`` (gnc_nodes.truth.thrusters.Burn),
        in any order, plus a constant open-loop acceleration (3,) [m/s²]."""
        triples = []
        for b in burns:
            if hasattr(b, "start_s"):
                triples.append((b.start_s, b.start_s + b.duration_s, b.acceleration))
            else:
                triples.append(tuple(b))
        return cls(burns=sorted(triples, key=lambda x: x[0]), constant=open_loop)

    def switch_times(self, t0, t1):
        """Sorted unique burn on/off times strictly inside (t0, t1) [s]."""
        ts = {t for b in self.burns for t in (b.t_on, b.t_off) if t0 < t < t1}
        return sorted(ts)

    def thrust_on(self, ta, tb):
        """Total thrust (3,) on the interval (ta, tb) containing no switch time."""
        mid = 0.5 * (ta + tb)
        acc = self.constant.copy()
        for b in self.burns:
            if b.t_on <= mid < b.t_off:
                acc += b.acc
        return acc


class Propagation(NamedTuple):
    """Knots of one propagation (a switch time appears twice: left limit, then right)."""

    t: np.ndarray      # (K,) [s], non-decreasing
    r: np.ndarray      # (K, 3) [m]
    v: np.ndarray      # (K, 3) [m/s]
    a: np.ndarray      # (K, 3) [m/s²], r̈ including the thrust of the interval
    y1: np.ndarray     # (6,) final state [r, v] at t1


def propagate(dynamics, t0, y0, t1, thrust_profile=None, rtol=1e-10, atol=1e-9, max_step=np.inf,
              *, burns=None, open_loop=None):
    """Integrate Eq. 2.14 from (t0, y0) to t1 with DOP853, one solve per constant-thrust interval.

    dynamics: :class:`~gnc_nodes.models.rotating_frame.RotatingBodyDynamics` (needs
    ``make_rhs(thrust)`` and vectorised ``acceleration(r, v, thrust)``); y0 (6,) [m, m/s];
    thrust_profile: :class:`ThrustProfile` or None (no thrust); rtol, atol (scalar or (6,),
    [m, m/s]) and max_step [s] are passed to solve_ivp (atol = 1e-9 is ≈ 1e-12 of a
    1 km position and far below hovering speeds of mm/s; max_step bounds the knot
    spacing for the Hermite interpolation). Instead of ``thrust_profile`` the keywords
    ``burns`` / ``open_loop`` may be given (see :meth:`ThrustProfile.from_burns`).
    Returns :class:`Propagation` (knots_t, knots_r, knots_v, knots_a, y1).
    """
    t0, t1 = float(t0), float(t1)
    if not t1 >= t0:
        raise ValueError("t1 must be >= t0")
    y = np.asarray(y0, dtype=float).reshape(6).copy()
    if burns is not None or open_loop is not None:
        if thrust_profile is not None:
            raise ValueError("give either thrust_profile or burns/open_loop, not both")
        thrust_profile = ThrustProfile.from_burns(() if burns is None else burns,
                                                  (0.0, 0.0, 0.0) if open_loop is None else open_loop)
    profile = ThrustProfile() if thrust_profile is None else thrust_profile
    edges = [t0, *profile.switch_times(t0, t1), t1]
    ts, ys, accs = [], [], []
    for ta, tb in zip(edges[:-1], edges[1:]):
        thrust = profile.thrust_on(ta, tb)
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
        accs.append(dynamics.acceleration(y_seg[:, :3], y_seg[:, 3:], thrust))
        y = y_seg[-1].copy()
    t = np.concatenate(ts)
    states = np.concatenate(ys)
    return Propagation(t, states[:, :3].copy(), states[:, 3:].copy(), np.concatenate(accs), y)


def jacobi_at_end(dynamics, result, thrust_profile=None):
    """Jacobi constant J(t1) [m²/s²] (Eq. 2.15) with the thrust acting just before t1."""
    profile = ThrustProfile() if thrust_profile is None else thrust_profile
    t = result.t
    t_prev = t[t < t[-1]][-1] if np.any(t < t[-1]) else t[-1]
    thrust = profile.thrust_on(t_prev, t[-1]) if t_prev < t[-1] else profile.constant
    return float(dynamics.jacobi(result.y1[:3], result.y1[3:], thrust))
