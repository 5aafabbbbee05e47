"""Tests of gnc_nodes.models.trajectory (quintic Hermite interpolation of propagator knots)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gnc_nodes.models.constants import DAY, HOUR
from gnc_nodes.models.gravity import EllipsoidGravity
from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
from gnc_nodes.models.trajectory import HermiteTrajectory
from gnc_nodes.models.thrust import Burn, ThrustSchedule
from gnc_nodes.truth.propagator import propagate


def quintic(t):
    c = np.array([[1.0, -2.0, 0.5], [0.3, 0.1, -0.2], [0.05, 0.0, 0.01],
                  [-0.01, 0.002, 0.0], [1e-3, -2e-4, 3e-4], [-1e-4, 1e-5, 2e-5]])
    powers = np.stack([t**k for k in range(6)], axis=-1)
    dpowers = np.stack([k * t ** max(k - 1, 0) for k in range(6)], axis=-1)
    d2powers = np.stack([k * (k - 1) * t ** max(k - 2, 0) for k in range(6)], axis=-1)
    return powers @ c, dpowers @ c, d2powers @ c


def test_reproduces_quintics_exactly(rng):
    t = np.sort(rng.uniform(0.0, 10.0, 8))
    tr = HermiteTrajectory(t, *quintic(t))
    tq = rng.uniform(t[0], t[-1], 100)
    p, v = tr.sample(tq)
    pe, ve, _ = quintic(tq)
    # A quintic is reproduced to rounding (rtol 1e-12 of the magnitude).
    np.testing.assert_allclose(p, pe, rtol=0, atol=1e-12 * np.abs(pe).max())
    np.testing.assert_allclose(v, ve, rtol=0, atol=1e-12 * np.abs(ve).max())
    p0, v0 = tr.sample(t[3])                                  # scalar time, at a knot
    assert p0.shape == (3,)
    np.testing.assert_allclose(p0, quintic(t[3])[0], rtol=1e-13)


def test_sixth_order_convergence():
    w = 1.3

    def knots(n):
        t = np.linspace(0.0, 6.0, n)
        s, c = np.sin(w * t), np.cos(w * t)
        return t, np.stack([s, c, s], 1), np.stack([w * c, -w * s, w * c], 1), \
            np.stack([-w * w * s, -w * w * c, -w * w * s], 1)

    tq = np.linspace(0.0, 6.0, 997)
    errs = []
    for n in (11, 21):
        p, _ = HermiteTrajectory(*knots(n)).sample(tq)
        errs.append(np.abs(p[:, 0] - np.sin(w * tq)).max())
        h = 6.0 / (n - 1)
        assert errs[-1] <= h**6 * w**6 / 46080 * 1.0001      # documented bound h⁶|r⁽⁶⁾|/46080
    assert errs[0] / errs[1] == pytest.approx(64.0, rel=0.1)  # O(h⁶)


def test_duplicate_knots_and_bounds():
    t = np.array([0.0, 1.0, 1.0, 2.0])
    r = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    v = np.array([[1.0, 0, 0]] * 4)
    a = np.array([[0.0, 0, 0], [0.0, 0, 0], [5.0, 0, 0], [0.0, 0, 0]])  # jump at t = 1
    tr = HermiteTrajectory(t, r, v, a)
    p, vel = tr.sample(np.array([0.0, 0.5, 1.0, 2.0]))
    np.testing.assert_allclose(p[[0, 2, 3], 0], [0.0, 1.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(vel[[0, 2, 3], 0], 1.0, atol=1e-15)
    for bad in (-1e-9, 2.0 + 1e-9, np.nan):
        with pytest.raises(ValueError):
            tr.sample(np.array([bad]))
    with pytest.raises(ValueError):
        HermiteTrajectory([1.0, 0.0], r[:2], v[:2], a[:2])  # decreasing times


def test_velocity_is_derivative_of_position(rng):
    t = np.sort(rng.uniform(0, 5, 12))
    tr = HermiteTrajectory(t, rng.normal(size=(12, 3)), rng.normal(size=(12, 3)), rng.normal(size=(12, 3)))
    tq = rng.uniform(t[0] + 1e-3, t[-1] - 1e-3, 50)
    tq = tq[np.min(np.abs(tq[:, None] - t[None, :]), axis=1) > 2e-5]  # stay off the knots
    h = 1e-6
    dp = (tr.sample(tq + h)[0] - tr.sample(tq - h)[0]) / (2 * h)
    np.testing.assert_allclose(tr.sample(tq)[1], dp, rtol=0, atol=1e-6)


@pytest.fixture(scope="module")
def dynamics():
    return RotatingBodyDynamics(EllipsoidGravity(267.5, 147.0, 104.5, 1900.0), 2 * np.pi / (12.132 * HOUR))


def reference(dyn, y0, edges, profile, tq):
    """DOP853 at rtol 1e-13 per constant-thrust interval, evaluated at tq (t_eval)."""
    y, out = y0, []
    for ta, tb in zip(edges[:-1], edges[1:]):
        m = (tq >= ta) & (tq < tb)
        sol = solve_ivp(dyn.make_rhs(profile.acc_at(ta)), (ta, tb), y, method="DOP853",
                        rtol=1e-13, atol=1e-12, t_eval=np.r_[tq[m], tb])
        out.append(sol.y[:, :-1].T)
        y = sol.y[:, -1]
    return np.concatenate(out)


def test_hermite_of_propagator_knots_matches_reference_with_burns(dynamics, rng):
    dyn = dynamics
    r0 = np.array([700.0, 0.0, 100.0])
    profile = ThrustSchedule(dyn.open_loop_thrust(r0),
                             [Burn(600.0, 60.0, [0, 2e-5, 0]), Burn(1800.25, 0.5, [-1e-4, 0, 5e-5]),
                              Burn(3000.0, 300.0, [0, 0, -1e-5])])
    y0 = np.r_[r0, 0.001, -0.002, 0.0005]
    res = propagate(dyn, 0.0, y0, 2 * HOUR, profile)
    tr = HermiteTrajectory(res.t, res.r, res.v, res.a)
    tq = np.sort(rng.uniform(0.0, 2 * HOUR, 200))
    ref = reference(dyn, y0, [0.0, 600.0, 660.0, 1800.25, 1800.75, 3000.0, 3300.0, 2 * HOUR], profile, tq)
    p, v = tr.sample(tq)
    # Knots up to ~2000 s apart: measured 4e-7 m / 7e-10 m/s; bound 1e-5 m and 1e-8 m/s.
    np.testing.assert_allclose(p, ref[:, :3], rtol=0, atol=1e-5)
    np.testing.assert_allclose(v, ref[:, 3:], rtol=0, atol=1e-8)


def test_hermite_orbit_with_bounded_knot_spacing(dynamics, rng):
    dyn = dynamics
    r = np.array([1500.0, 0.0, 200.0])
    y0 = np.r_[r, np.array([0, np.sqrt(dyn.mu / np.linalg.norm(r)), 0]) - np.cross(dyn.omega, r)]
    tq = np.sort(rng.uniform(0.0, DAY, 300))
    ref = reference(dyn, y0, [0.0, DAY], ThrustSchedule(), tq)
    for max_step, tol_r, tol_v in ((np.inf, 1e-3, 1e-6), (600.0, 1e-7, 1e-10)):
        res = propagate(dyn, 0.0, y0, DAY, max_step=max_step)
        p, v = HermiteTrajectory(*res[:4]).sample(tq)
        # Free DOP853 steps reach ~2800 s (≈0.4/ω): error 4e-5 m; max_step 600 s: 5e-9 m.
        np.testing.assert_allclose(p, ref[:, :3], rtol=0, atol=tol_r)
        np.testing.assert_allclose(v, ref[:, 3:], rtol=0, atol=tol_v)
