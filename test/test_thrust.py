"""Piecewise-constant thrust: gnc_nodes.models.thrust (Burn, ThrustSchedule; ΔV of Broschart Eq. 5.39)."""
import numpy as np
import pytest

from gnc_nodes.models.thrust import Burn, ThrustSchedule

# Open loop (3, 0, 0); burn A (0, 4, 0) on [1, 5); burn B (0, 0, 12) on [3, 7), overlapping A on [3, 5).
OL = [3.0, 0.0, 0.0]
A = Burn(1.0, 4.0, np.array([0.0, 4.0, 0.0]))
B = Burn(3.0, 4.0, np.array([0.0, 0.0, 12.0]))


def test_burn_fields():
    assert A.end_s == 5.0 and A.acc is A[2]
    assert Burn(*A) == A


def test_delta_v_hand_computed_with_overlapping_burn():
    """|T| by piece: [0,1) 3, [1,3) |(3,4,0)| = 5, [3,5) |(3,4,12)| = 13, [5,7) |(3,0,12)| = sqrt(153),
    [7,10) 3: ΔV(0, 10) = 3 + 10 + 26 + 2 sqrt(153) + 9."""
    sched = ThrustSchedule(OL, [A, B])
    assert sched.delta_v(0.0, 10.0) == pytest.approx(48.0 + 2.0 * np.sqrt(153.0), rel=1e-15)
    # window cutting both burns: [2,3) 5, [3,5) 26, [5,6) sqrt(153)
    assert sched.delta_v(2.0, 6.0) == pytest.approx(31.0 + np.sqrt(153.0), rel=1e-15)
    # the overlap is not the sum of the separate burn norms
    assert sched.delta_v(3.0, 5.0) == pytest.approx(26.0, rel=1e-15)
    assert ThrustSchedule(OL, [B, A]).delta_v(0.0, 10.0) == sched.delta_v(0.0, 10.0)   # any order
    assert sched.delta_v(4.0, 4.0) == 0.0 and sched.delta_v(5.0, 4.0) == 0.0
    assert ThrustSchedule().delta_v(0.0, 100.0) == 0.0
    assert ThrustSchedule(OL).delta_v(0.0, 100.0) == pytest.approx(300.0, rel=1e-15)


def test_delta_v_matches_dense_quadrature():
    rng = np.random.default_rng(5)
    ol = rng.normal(size=3) * 1e-4
    burns = [Burn(float(t), float(d), rng.normal(size=3) * 1e-3)
             for t, d in zip(rng.uniform(-10.0, 60.0, 8), rng.uniform(0.0, 15.0, 8))]
    sched = ThrustSchedule(ol, burns)
    t0, t1, n = 0.0, 60.0, 600_000
    mid = t0 + (np.arange(n) + 0.5) * (t1 - t0) / n
    acc = np.tile(ol, (n, 1))
    for b in burns:
        acc[(mid >= b.start_s) & (mid < b.end_s)] += b.acc
    dense = np.linalg.norm(acc, axis=1).sum() * (t1 - t0) / n
    # midpoint rule: each of the <= 16 breaks misplaces at most one cell of width 1e-4 s
    t_max = np.linalg.norm(ol) + sum(np.linalg.norm(b.acc) for b in burns)
    assert abs(sched.delta_v(t0, t1) - dense) <= 16 * 1e-4 * t_max


def test_segments_split_at_burn_edges():
    """Segments cover [t0, t1] exactly and carry open loop + active burns (exact arithmetic)."""
    sched = ThrustSchedule([1.0, 0, 0], [Burn(2.0, 1.0, [0, 1.0, 0]), Burn(5.0, 0.0, [9.0, 9, 9])])
    segs = sched.segments(0.0, 4.0)
    assert [(a, b) for a, b, _ in segs] == [(0.0, 2.0), (2.0, 3.0), (3.0, 4.0)]
    np.testing.assert_array_equal(segs[1][2], [1.0, 1.0, 0.0])
    np.testing.assert_array_equal(sched.acc_at(3.0), [1.0, 0.0, 0.0])   # off at the end time
    assert sched.segments(2.5, 2.7)[0][:2] == (2.5, 2.7)
    assert sched.segments(3.0, 3.0) == []
    assert len(sched.burns) == 1                                          # zero-length burn dropped


def test_overlap_acc_breaks_and_next_break():
    sched = ThrustSchedule(OL, [A, B])
    assert sched.breaks.tolist() == [1.0, 3.0, 5.0, 7.0]
    expected = {0.5: [3, 0, 0], 1.0: [3, 4, 0], 3.0: [3, 4, 12], 4.9: [3, 4, 12], 5.0: [3, 0, 12],
                7.0: [3, 0, 0]}
    for t, acc in expected.items():
        np.testing.assert_array_equal(sched.acc_at(t), acc)
    assert [sched.next_break(t) for t in (0.0, 1.0, 6.0, 7.0)] == [1.0, 3.0, 7.0, np.inf]
    assert ThrustSchedule(OL).next_break(0.0) == np.inf
    segs = sched.segments(0.0, 10.0)
    assert [s[:2] for s in segs] == [(0.0, 1.0), (1.0, 3.0), (3.0, 5.0), (5.0, 7.0), (7.0, 10.0)]
    for ta, _, acc in segs:
        np.testing.assert_array_equal(acc, sched.acc_at(ta))
