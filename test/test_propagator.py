"""Tests of gnc_nodes.truth.propagator (Eq. 2.14-2.15; notes §5 verification tests, §6C item 14)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gnc_nodes.models.constants import DAY, HOUR
from gnc_nodes.models.gravity import EllipsoidGravity, PolyhedronGravity
from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
from gnc_nodes.models.thrust import Burn, ThrustSchedule
from gnc_nodes.truth.propagator import jacobi_at_end, propagate

SPIN = 2.0 * np.pi / (12.132 * HOUR)                         # Itokawa (notes §1.6)


@pytest.fixture(scope="module")
def itokawa_ellipsoid():
    # Itokawa extents 535 × 294 × 209 m -> semi-axes 267.5 × 147 × 104.5 m; 1900 kg/m³.
    return RotatingBodyDynamics(EllipsoidGravity(267.5, 147.0, 104.5, 1900.0), SPIN)


def circular_state(dyn, radius, z=200.0):
    """Body-frame state of a prograde inertial circular orbit of the given radius."""
    r = np.array([radius, 0.0, z])
    v_inertial = np.array([0.0, np.sqrt(dyn.mu / np.linalg.norm(r)), 0.0])
    return np.r_[r, v_inertial - np.cross(dyn.omega, r)]


@pytest.mark.parametrize("thrust", [None, [2e-8, -1e-8, 3e-8]])
def test_jacobi_conserved_one_day(itokawa_ellipsoid, thrust):
    dyn = itokawa_ellipsoid
    profile = ThrustSchedule(thrust)
    res = propagate(dyn, 0.0, circular_state(dyn, 1500.0), DAY, profile)
    jac = dyn.jacobi(res.r, res.v, profile.open_loop_acc)
    assert np.min(np.linalg.norm(res.r, axis=1)) > 1000.0     # stays well clear of the body
    # Brief / notes §7 item 2: |ΔJ|/|J| < 1e-9 over one day (rtol 1e-10 gives ~1e-11).
    assert np.max(np.abs(jac - jac[0])) / abs(jac[0]) < 1e-9
    assert jacobi_at_end(dyn, res, profile) == pytest.approx(jac[-1], rel=1e-15)


def test_jacobi_conserved_polyhedron(itokawa_1622):
    dyn = RotatingBodyDynamics(PolyhedronGravity(itokawa_1622, 1900.0), SPIN)
    thrust = np.array([1e-8, 2e-8, -1e-8])
    res = propagate(dyn, 0.0, circular_state(dyn, 800.0, z=100.0), 2 * HOUR, ThrustSchedule(thrust))
    jac = dyn.jacobi(res.r, res.v, thrust)
    assert np.max(np.abs(jac - jac[0])) / abs(jac[0]) < 1e-9  # same criterion, polyhedron field


def test_sphere_angular_momentum(itokawa_ellipsoid):
    # Notes §5 (HoverSim verification 1): around a sphere the inertial angular momentum is
    # constant; in the body frame its z component and its magnitude stay fixed.
    dyn = RotatingBodyDynamics(EllipsoidGravity(200.0, 200.0, 200.0, 2000.0), SPIN)
    y0 = np.r_[700.0, -100.0, 300.0, 0.01, 0.05, -0.02]
    res = propagate(dyn, 0.0, y0, 6 * HOUR)
    h = np.cross(res.r, res.v + np.cross(dyn.omega, res.r))
    hn = np.linalg.norm(h, axis=1)
    assert np.max(np.abs(hn - hn[0])) / hn[0] < 1e-9          # integrator tolerance level
    assert np.max(np.abs(h[:, 2] - h[0, 2])) / hn[0] < 1e-9


def test_burn_switch_times_are_knots(itokawa_ellipsoid):
    dyn = itokawa_ellipsoid
    r0 = np.array([700.0, 0.0, 100.0])
    burns = [Burn(-50.0, 60.0, [1e-6, 0, 0]),                # started before t0
             Burn(600.0, 60.0, [0, 2e-5, 0]), Burn(1800.25, 0.5, [-1e-4, 0, 5e-5]),
             Burn(1800.75, 99.25, [0, 0, 1e-5]),              # back-to-back burns
             Burn(8000.0, 1000.0, [1, 1, 1])]                 # after t1: ignored
    profile = ThrustSchedule(dyn.open_loop_thrust(r0), burns)
    res = propagate(dyn, 0.0, np.r_[r0, 0.001, -0.002, 0.0005], 7200.0, profile)
    assert res.t[0] == 0.0 and res.t[-1] == 7200.0
    assert np.all(np.diff(res.t) >= 0)
    for ts in (10.0, 600.0, 660.0, 1800.25, 1800.75, 1900.0):
        k = np.flatnonzero(res.t == ts)                       # hit exactly, twice
        assert len(k) == 2 and k[1] == k[0] + 1
        np.testing.assert_array_equal(res.r[k[0]], res.r[k[1]])
        jump = res.a[k[1]] - res.a[k[0]]                      # right limit − left limit
        expected = profile.acc_at(ts) - profile.acc_at(ts - 1e-3)
        np.testing.assert_allclose(jump, expected, rtol=0, atol=1e-18)
    assert np.sum(np.diff(res.t) == 0) == 6                   # no other duplicates
    # Knot accelerations are the EOM evaluated at the knots.
    i = len(res.t) // 2
    thrust_i = profile.acc_at(res.t[i])
    np.testing.assert_allclose(res.a[i], dyn.acceleration(res.r[i], res.v[i], thrust_i), rtol=1e-14)


def test_final_state_matches_tight_reference(itokawa_ellipsoid):
    dyn = itokawa_ellipsoid
    y0 = circular_state(dyn, 1200.0)
    thrust = np.array([1e-7, 0.0, -5e-8])
    res = propagate(dyn, 0.0, y0, 6 * HOUR, ThrustSchedule(None, [Burn(3600.0, 3600.0, thrust)]))
    y = y0
    for ta, tb, th in ((0.0, 3600.0, None), (3600.0, 7200.0, thrust), (7200.0, 6 * HOUR, None)):
        y = solve_ivp(dyn.make_rhs(th), (ta, tb), y, method="DOP853", rtol=1e-13, atol=1e-12).y[:, -1]
    # rtol 1e-10 over 6 h: position within 1e-6 m, velocity within 1e-9 m/s.
    np.testing.assert_allclose(res.y1[:3], y[:3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.y1[3:], y[3:], rtol=0, atol=1e-9)


def test_hover_at_open_loop_equilibrium(itokawa_ellipsoid):
    # Notes §5 (HoverSim verification 2): open-loop thrust cancelling all forces keeps the
    # spacecraft at rest at r0.
    dyn = itokawa_ellipsoid
    for r0 in ([700.0, 0.0, 100.0], [-300.0, 250.0, 200.0]):
        r0 = np.array(r0)
        res = propagate(dyn, 0.0, np.r_[r0, 0, 0, 0], HOUR, ThrustSchedule(dyn.open_loop_thrust(r0)))
        assert np.max(np.abs(res.r - r0)) < 1e-9


def test_degenerate_inputs(itokawa_ellipsoid):
    dyn = itokawa_ellipsoid
    y0 = circular_state(dyn, 1500.0)
    res = propagate(dyn, 100.0, y0, 100.0)
    assert res.t.tolist() == [100.0] and np.array_equal(res.y1, y0)
    with pytest.raises(ValueError):
        propagate(dyn, 1.0, y0, 0.0)
    free = propagate(dyn, 0.0, y0, 100.0)
    for burn in (Burn(50.0, 0.0, [1, 0, 0]), Burn(50.0, -5.0, [1, 0, 0])):
        # zero-length and negative-length burns are dropped by the schedule: no effect
        res = propagate(dyn, 0.0, y0, 100.0, ThrustSchedule(None, [burn]))
        np.testing.assert_array_equal(res.t, free.t)
        np.testing.assert_array_equal(res.y1, free.y1)


def test_burns_keyword_interface(itokawa_ellipsoid):
    # Keyword convenience: burns (Burn or (start_s, duration_s, acc) tuples, any order) + open loop.
    dyn = itokawa_ellipsoid
    y0 = circular_state(dyn, 1500.0)
    ol = np.array([1e-8, 0.0, 0.0])
    objs = [Burn(500.0, 10.0, np.array([0, 1e-5, 0])), (100.0, 5.0, np.array([1e-5, 0, 0]))]
    a = propagate(dyn, 0.0, y0, 1000.0, burns=objs, open_loop=ol)
    b = propagate(dyn, 0.0, y0, 1000.0, ThrustSchedule(ol, [Burn(100.0, 5.0, [1e-5, 0, 0]),
                                                            Burn(500.0, 10.0, [0, 1e-5, 0])]))
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.y1, b.y1)
    assert np.sum(np.diff(a.t) == 0) == 4                    # 100, 105, 500, 510 are knots
    with pytest.raises(ValueError, match="either"):
        propagate(dyn, 0.0, y0, 1.0, ThrustSchedule(), burns=objs)
