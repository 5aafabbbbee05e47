"""Piecewise-constant thrust: the one home of burns and thrust schedules.

A thrust history is a constant open-loop acceleration plus a list of burns,
each a constant acceleration on [start_s, start_s + duration_s). Guidance
plans it, the actuators execute it (:mod:`gnc_nodes.truth.thrusters`), the
truth propagator integrates it (:mod:`gnc_nodes.truth.propagator`) and the
filter and guidance predict with it (:mod:`gnc_nodes.flight.linear_propagation`).
Vectors in the small-body-fixed rotating frame; s, m/s^2.
"""
from typing import NamedTuple, Sequence

import numpy as np

__all__ = ["Burn", "ThrustSchedule"]

_ZERO3 = np.zeros(3)


class Burn(NamedTuple):
    """Burn: thrust acceleration ``acc`` [m/s^2, body-fixed] added to the open loop.

    Active on [start_s, start_s + duration_s); times in simulation seconds.
    """
    start_s: float
    duration_s: float
    acc: np.ndarray

    @property
    def end_s(self):
        return self.start_s + self.duration_s


class ThrustSchedule:
    """Piecewise-constant thrust acceleration [m/s^2], body-fixed frame.

    T(t) = open_loop_acc + sum of the burns active at t (right-continuous:
    a burn is on at its start time and off at its end time). Burns may be
    given in any order and may overlap (they add); burns of zero or negative
    duration are dropped. ``breaks`` holds the sorted unique on/off times.
    """

    def __init__(self, open_loop_acc=None, burns: Sequence[Burn] = ()):
        self.open_loop_acc = np.array(_ZERO3 if open_loop_acc is None else open_loop_acc, float)
        self.burns = [Burn(float(b[0]), float(b[1]), np.asarray(b[2], float))
                      for b in burns if b[1] > 0.0]
        edges = sorted({b.start_s for b in self.burns} | {b.end_s for b in self.burns})
        self.breaks = np.array(edges, float)
        self._n_breaks = len(edges)
        # seg_acc[i] is the thrust on [breaks[i-1], breaks[i]); seg_acc[0] before the first edge.
        mids = np.concatenate([[-np.inf], 0.5 * (self.breaks[:-1] + self.breaks[1:]), [np.inf]]) \
            if len(edges) else np.array([0.0])
        seg = np.tile(self.open_loop_acc, (len(mids), 1))
        for b in self.burns:
            seg[(mids >= b.start_s) & (mids < b.end_s)] += b.acc
        self.seg_acc = seg

    def acc_at(self, t):
        """Thrust acceleration (3,) in force at time t [s] (a view into the schedule: do not modify)."""
        return self.seg_acc[int(self.breaks.searchsorted(t, side="right")) if self._n_breaks else 0]

    def segments(self, t0, t1):
        """Constant-thrust pieces ``[(ta, tb, acc), ...]`` covering [t0, t1].

        The cuts are t0, the on/off times strictly inside (t0, t1) and t1; ``acc`` (3,)
        is the thrust on the piece (a view, as in :meth:`acc_at`). Empty if t1 <= t0.
        """
        if t1 <= t0:
            return []
        i0 = int(np.searchsorted(self.breaks, t0, side="right"))
        i1 = int(np.searchsorted(self.breaks, t1, side="left"))
        cuts = [t0, *self.breaks[i0:i1].tolist(), t1]
        return [(cuts[j], cuts[j + 1], self.seg_acc[i0 + j]) for j in range(len(cuts) - 1)]

    def next_break(self, t):
        """First on/off time strictly after t [s] (inf if none)."""
        if not self._n_breaks:
            return np.inf
        i = int(self.breaks.searchsorted(t, side="right"))
        return float(self.breaks[i]) if i < self._n_breaks else np.inf

    def delta_v(self, t0, t1):
        """[m/s] integral of |T(t)| dt over [t0, t1] (Broschart Eq. 5.39), open loop included.

        Exact for piecewise-constant thrust; overlapping burns add before the norm is taken.
        """
        total = 0.0
        for ta, tb, acc in self.segments(t0, t1):
            total += float(np.linalg.norm(acc)) * (tb - ta)
        return total


def command_thrust(cmd) -> tuple[np.ndarray, list[Burn]]:
    """A gnc_msgs/ThrustCommand (or the same message decoded from a bag) ->
    (open-loop acceleration (3,), burns) [m/s^2, body frame]. Only field names are used."""
    def vec(v):
        return np.array([v.x, v.y, v.z], dtype=float)
    burns = [Burn(b.start_time_s, b.duration_s, vec(b.acceleration)) for b in cmd.burns]
    return vec(cmd.open_loop_acceleration), burns
