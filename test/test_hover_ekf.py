"""Hovering navigation EKF and the shared linear propagation (Broschart Eqs. 2.17-2.19, 5.43)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gnc_nodes.flight.hover_ekf import (ALTIMETER, OPTICAL, HoverEKF, Measurement, UpdateResult,
                                        gate_threshold)
from gnc_nodes.flight.linear_propagation import LinearPropagator
from gnc_nodes.models import measurements as meas
from gnc_nodes.models.gravity import EllipsoidGravity
from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
from gnc_nodes.models.shape import Ellipsoid
from gnc_nodes.models.thrust import Burn, ThrustSchedule

# Itokawa-sized ellipsoid (535 x 294 x 209 m full extents), rho = 1900 kg/m^3, P = 12.132 h.
AXES = (267.5, 147.0, 104.5)
SHAPE = Ellipsoid(*AXES)
GRAVITY = EllipsoidGravity(*AXES, 1900.0)
SPIN = 2.0 * np.pi / (12.132 * 3600.0)
DYN = RotatingBodyDynamics(GRAVITY, SPIN)
R0 = np.array([350.0, -100.0, 60.0])          # trailing-edge hover point, ZVS "+,+,-"
T_OL = DYN.open_loop_thrust(R0)
BORESIGHT = -R0 / np.linalg.norm(R0)
FRAME_S = 60.0
ALT_DT, OPT_DT = 0.5, 10.0                    # 2 Hz altimeter (§5.4.2), 0.1 Hz optical
SIG_H, SIG_O = 1.0, 1e-3                      # 1 m (§5.4.2), 1 mrad


def _hand_built_linear_model(r_ref):
    """A and f0 of Eqs. 2.18-2.19 written out from the gravity model (independent of rotating_frame)."""
    G = GRAVITY.gradient_matrix(r_ref)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = G + np.diag([SPIN ** 2, SPIN ** 2, 0.0])
    A[3, 4], A[4, 3] = 2 * SPIN, -2 * SPIN
    return A, GRAVITY.acceleration(r_ref) - G @ r_ref


def _integrate_truth(x0, t0, t1, schedule, t_eval):
    """Full nonlinear EOM (Eq. 2.14) with DOP853 (rtol 1e-11), split at burn on/off; states at t_eval."""
    out = np.empty((len(t_eval), 6))
    x = np.array(x0, float)
    for ta, tb, acc in schedule.segments(t0, t1):
        sol = solve_ivp(DYN.make_rhs(acc), (ta, tb), x, method="DOP853", rtol=1e-11,
                        atol=[1e-7] * 3 + [1e-10] * 3, dense_output=True)
        sel = (t_eval > ta) & (t_eval <= tb)
        if np.any(sel):
            out[sel] = sol.sol(t_eval[sel]).T
        x = sol.y[:, -1]
    return x, out


def _frame_measurements(rng, t0, x_truth_at):
    """Altimeter (2 Hz) and optical (0.1 Hz) samples in (t0, t0 + FRAME_S]; x_truth_at(times) -> (N, 6)."""
    ta = t0 + ALT_DT * np.arange(1, int(FRAME_S / ALT_DT) + 1)
    to = t0 + OPT_DT * np.arange(1, int(FRAME_S / OPT_DT) + 1)
    xa, xo = x_truth_at(ta), x_truth_at(to)
    h = meas.altimeter_range(SHAPE, xa[:, :3], BORESIGHT) + SIG_H * rng.standard_normal(len(ta))
    z = meas.perturb_direction(meas.optical_direction(xo[:, :3]), SIG_O, rng)
    return ([Measurement(t, ALTIMETER, hi, SIG_H, BORESIGHT) for t, hi in zip(ta, h)]
            + [Measurement(t, OPTICAL, zi, SIG_O) for t, zi in zip(to, z)])


def _make_ekf(x0, P0, q=1e-13, **kw):
    return HoverEKF(GRAVITY, SPIN, x0, P0, accel_noise_psd=q, lidar_sigma=SIG_H, optical_sigma=SIG_O,
                    shape=SHAPE, dynamics=DYN, **kw)


# ------------------------------------------------------------------ linear propagation
def test_linear_propagation_matches_tight_integration_of_linearised_eom():
    """Exact discrete solution vs DOP853 (rtol 1e-13) of x' = A x + B (f0 + T), Eqs. 2.18-2.19.

    60 s frame with open loop + two burns, linearised about a point 8 m from r0;
    A, f0 rebuilt here from the gravity model. Tolerance 1e-8 m / 1e-10 m/s
    (integrator tolerance level); sample() on a 0.5 s grid agrees as well.
    """
    r_ref = R0 + np.array([5.0, -3.0, 5.0])
    prop = LinearPropagator(DYN)
    prop.linearize(r_ref)
    A, f0 = _hand_built_linear_model(r_ref)
    np.testing.assert_allclose(prop.A, A, rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(prop.f0, f0, rtol=1e-12, atol=1e-20)
    sched = ThrustSchedule(T_OL, [Burn(12.3, 1.7, [2e-4, -1e-4, 3e-4]), Burn(40.0, 0.45, [-5e-4, 0, 0])])
    x0 = np.concatenate([r_ref + [1.0, 2.0, -1.5], [2e-3, -1e-3, 5e-4]])
    t_eval = 0.5 * np.arange(1, 121)
    ref = np.empty((len(t_eval), 6))
    x = x0.copy()
    for ta, tb, acc in sched.segments(0.0, 60.0):
        sol = solve_ivp(lambda t, y: A @ y + np.concatenate([np.zeros(3), f0 + acc]), (ta, tb), x,
                        method="DOP853", rtol=1e-13, atol=1e-14, dense_output=True)
        sel = (t_eval > ta) & (t_eval <= tb)
        if np.any(sel):
            ref[sel] = sol.sol(t_eval[sel]).T
        x = sol.y[:, -1]
    x_prop = prop.propagate(x0, 0.0, 60.0, sched)
    np.testing.assert_allclose(x_prop[:3], x[:3], atol=1e-8)
    np.testing.assert_allclose(x_prop[3:], x[3:], atol=1e-10)
    samples = prop.sample(x0, 0.0, t_eval, sched)
    np.testing.assert_allclose(samples[:, :3], ref[:, :3], atol=1e-8)
    np.testing.assert_allclose(samples[:, 3:], ref[:, 3:], atol=1e-10)


def test_linearised_frame_close_to_nonlinear_truth():
    """Linearising once per 60 s frame costs < 1 mm / 1e-5 m/s against the nonlinear EOM (Eq. 2.14)
    for a 10 m offset from the linearisation point and mm/s speeds (second-order gravity terms)."""
    sched = ThrustSchedule(T_OL, [Burn(20.0, 2.0, [0.0, 3e-4, 0.0])])
    x0 = np.concatenate([R0 + [6.0, -6.0, 5.0], [3e-3, 1e-3, -2e-3]])
    prop = LinearPropagator(DYN)
    prop.linearize(R0)
    x_true, _ = _integrate_truth(x0, 0.0, 60.0, sched, np.array([]))
    x_lin = prop.propagate(x0, 0.0, 60.0, sched)
    assert np.max(np.abs(x_lin[:3] - x_true[:3])) < 1e-3
    assert np.max(np.abs(x_lin[3:] - x_true[3:])) < 1e-5


def test_van_loan_process_noise_matches_lyapunov_integration():
    """Qd = int e^{As} B q B^T e^{A^T s} ds vs integrating P' = AP + PA^T + BqB^T from 0 over 0.5 s and
    60 s (DOP853 rtol 1e-12): relative tolerance 1e-8 of max|Qd|. Also q dt^3/3 on the position
    diagonal for short dt (double integrator limit, rel 1e-3)."""
    q = 1e-10
    prop = LinearPropagator(DYN, accel_noise_psd=q)
    prop.linearize(R0)
    A = prop.A
    BqB = np.zeros((6, 6))
    BqB[3:, 3:] = q * np.eye(3)
    for dt in (0.5, 60.0):
        sol = solve_ivp(lambda t, p: (A @ p.reshape(6, 6) + p.reshape(6, 6) @ A.T + BqB).ravel(),
                        (0.0, dt), np.zeros(36), method="DOP853", rtol=1e-12, atol=1e-30)
        ref = sol.y[:, -1].reshape(6, 6)
        qd = prop.process_noise(dt)
        np.testing.assert_allclose(qd, ref, atol=1e-8 * np.max(np.abs(ref)))
    qd = prop.process_noise(0.5)
    assert qd[0, 0] == pytest.approx(q * 0.5 ** 3 / 3, rel=1e-3)


# ------------------------------------------------------------------ filter
def _run_arc(seed, hours, ekf_kw=None, hook=None):
    """Simulate a hovering arc (open loop + known station-keeping burns every 5 min) through the EKF."""
    rng = np.random.default_rng(seed)
    P0 = np.diag([5.0 ** 2] * 3 + [1e-3 ** 2] * 3)
    x_true = np.concatenate([R0 + [3.0, -2.0, 2.0], [5e-4, -3e-4, 2e-4]])
    ekf = _make_ekf(x_true + rng.multivariate_normal(np.zeros(6), P0), P0, **(ekf_kw or {}))
    errs, sig, nis = [], [], {1: [], 2: []}
    n_frames = int(hours * 3600 / FRAME_S)
    for k in range(n_frames):
        t0 = k * FRAME_S
        burns = []
        if k % 5 == 2:            # known station-keeping burn from the estimate: dv = -v - (r - r0)/600 s
            dv = -ekf.x[3:] - (ekf.x[:3] - R0) / 600.0
            burns = [Burn(t0 + 17.3, 2.0, dv / 2.0)]
        sched = ThrustSchedule(T_OL, burns)
        ekf.begin_frame(t0, t0 + FRAME_S, T_OL, burns)
        x_prev = x_true

        def truth_at(times, x_prev=x_prev, sched=sched, t0=t0):
            return _integrate_truth(x_prev, t0, t0 + FRAME_S, sched, times)[1]

        x_true, _ = _integrate_truth(x_prev, t0, t0 + FRAME_S, sched, np.array([]))
        batch = _frame_measurements(rng, t0, truth_at)
        if hook is not None:
            batch = hook(k, batch)
        for _, res in ekf.process_batch(batch):
            if res.accepted:
                nis[res.dof].append(res.nis)
        ekf.predict_to(t0 + FRAME_S)
        errs.append(ekf.x - x_true)
        sig.append(np.sqrt(np.diag(ekf.P)))
    return ekf, np.array(errs), np.array(sig), nis


def test_ekf_consistency_on_hovering_arc():
    """4 h arc, 2 Hz altimeter sigma 1 m + 0.1 Hz optical sigma 1 mrad, exact ellipsoid truth.

    Pass criteria: after a 10 min convergence period, each state component's error lies inside
    +-3 sigma for >= 95 % of frame-end samples (Gaussian expectation 99.7 %); mean NIS within
    15 % of the dof (1 altimeter, 2 optical; sampling 1-sigma < 1 % and 2 %); converged position
    error RMS < 1 m and velocity < 0.1 mm/s (about 10x below the altimeter sigma, informative).
    """
    ekf, errs, sig, nis = _run_arc(seed=11, hours=4.0)
    e, s = errs[10:], sig[10:]
    inside = np.mean(np.abs(e) <= 3 * s, axis=0)
    assert np.all(inside >= 0.95), inside
    assert np.mean(nis[1]) == pytest.approx(1.0, rel=0.15)
    assert np.mean(nis[2]) == pytest.approx(2.0, rel=0.15)
    assert np.sqrt(np.mean(e[:, :3] ** 2)) < 1.0
    assert np.sqrt(np.mean(e[:, 3:] ** 2)) < 1e-4
    assert ekf.stats.gated[ALTIMETER] + ekf.stats.gated[OPTICAL] <= 2
    assert ekf.stats.invalid == {ALTIMETER: 0, OPTICAL: 0}


def test_nan_and_outlier_measurements_are_rejected_and_counted():
    """NaN range, NaN direction: rejected as 'invalid', x, P, t bit-identical. A 100-sigma altimeter
    outlier and a 100-sigma optical outlier: 'gated', counted, and the state equals a pure prediction
    to the measurement time (bit-identical)."""
    P0 = np.diag([1.0] * 3 + [1e-8] * 3)
    x0 = np.concatenate([R0, np.zeros(3)])
    ekf = _make_ekf(x0, P0)
    ekf.begin_frame(0.0, 60.0, T_OL, [])
    h_true = meas.altimeter_range(SHAPE, R0, BORESIGHT)
    assert ekf.update_altimeter(0.5, h_true + 0.3, BORESIGHT).accepted
    x, P, t = ekf.x, ekf.P, ekf.t
    for res in (ekf.update_altimeter(1.0, np.nan, BORESIGHT), ekf.update_optical(1.0, [np.nan, 0, 1.0]),
                ekf.update_altimeter(1.0, h_true, BORESIGHT, sigma=0.0)):
        assert res == UpdateResult(False, res.nis, res.dof, "invalid") and np.isnan(res.nis)
    np.testing.assert_array_equal(ekf.x, x)
    np.testing.assert_array_equal(ekf.P, P)
    assert ekf.t == t
    assert ekf.stats.invalid == {ALTIMETER: 2, OPTICAL: 1}

    twin = _make_ekf(x0, P0)
    twin.begin_frame(0.0, 60.0, T_OL, [])
    twin.update_altimeter(0.5, h_true + 0.3, BORESIGHT)
    twin.predict_to(1.5)                                # same time steps as the rejected updates
    twin.predict_to(2.0)
    res = ekf.update_altimeter(1.5, h_true + 100.0 * np.sqrt(1.0 + SIG_H ** 2), BORESIGHT)
    assert not res.accepted and res.reason == "gated" and res.nis > ekf.gate[1]
    u = meas.optical_direction(R0)
    e1 = meas.tangent_basis(u)[0]
    bad = np.cos(0.1) * u + np.sin(0.1) * e1            # 100 mrad = 100 sigma away
    res2 = ekf.update_optical(2.0, bad)
    assert not res2.accepted and res2.reason == "gated" and res2.dof == 2
    np.testing.assert_array_equal(ekf.x, twin.x)
    np.testing.assert_array_equal(ekf.P, twin.P)
    assert ekf.stats.gated == {ALTIMETER: 1, OPTICAL: 1}
    assert ekf.stats.accepted[ALTIMETER] == 1
    # Out-of-order measurement is rejected as stale without touching the state.
    assert ekf.update_altimeter(1.0, h_true, BORESIGHT).reason == "stale"
    np.testing.assert_array_equal(ekf.x, twin.x)


def test_outliers_inside_a_running_arc_do_not_disturb_the_estimate():
    """Every 20th frame one altimeter sample becomes NaN and one a 100-sigma outlier (2 h arc):
    all are rejected (counted exactly), none accepted, and the errors stay inside 3 sigma >= 95 %."""
    def corrupt(k, batch):
        if k % 20 == 5:
            alt = [i for i, m in enumerate(batch) if m.sensor == ALTIMETER]
            i, j = alt[10], alt[20]
            batch[i] = batch[i]._replace(value=np.nan)
            batch[j] = batch[j]._replace(value=batch[j].value + 100.0 * SIG_H)
        return batch
    ekf, errs, sig, _ = _run_arc(seed=5, hours=2.0, hook=corrupt)
    n_bad = len([k for k in range(120) if k % 20 == 5])
    assert ekf.stats.invalid[ALTIMETER] == n_bad
    assert ekf.stats.gated[ALTIMETER] == n_bad
    assert np.all(np.mean(np.abs(errs[10:]) <= 3 * sig[10:], axis=0) >= 0.95)


def test_filterpy_backend_gives_identical_updates():
    """The Joseph-form update equals filterpy.kalman.ExtendedKalmanFilter.update (same equations):
    state and covariance agree to 1e-12 relative after 60 s of mixed measurements."""
    rng = np.random.default_rng(3)
    P0 = np.diag([4.0] * 3 + [1e-6] * 3)
    x0 = np.concatenate([R0 + 1.0, [1e-4, 0, 0]])
    truth = np.concatenate([R0, np.zeros(3)])
    batch = _frame_measurements(rng, 0.0, lambda ts: np.tile(truth, (len(ts), 1)))
    out = []
    for backend in ("numpy", "filterpy"):
        ekf = _make_ekf(x0, P0, backend=backend)
        ekf.begin_frame(0.0, 60.0, T_OL, [])
        ekf.process_batch(batch)
        out.append((ekf.x, ekf.P))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-12)
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-9, atol=1e-12 * np.max(np.abs(out[0][1])))


def test_process_batch_order_is_deterministic():
    """Shuffled input gives bit-identical results (sort key: time, then sensor name)."""
    rng = np.random.default_rng(4)
    P0 = np.diag([4.0] * 3 + [1e-6] * 3)
    x0 = np.concatenate([R0 + 1.0, np.zeros(3)])
    truth = np.concatenate([R0, np.zeros(3)])
    batch = _frame_measurements(rng, 0.0, lambda ts: np.tile(truth, (len(ts), 1)))
    results = []
    for order in (batch, list(reversed(batch)), [batch[i] for i in rng.permutation(len(batch))]):
        ekf = _make_ekf(x0, P0)
        ekf.begin_frame(0.0, 60.0, T_OL, [])
        processed = ekf.process_batch(order)
        assert [m.t for m, _ in processed] == sorted(m.t for m in batch)
        results.append((ekf.x, ekf.P))
    for x, P in results[1:]:
        np.testing.assert_array_equal(x, results[0][0])
        np.testing.assert_array_equal(P, results[0][1])


def test_gate_thresholds():
    """n-sigma-equivalent chi-square gates: dof 1 gives n^2 exactly (1e-9); dof 2 at 5 sigma = 28.74."""
    assert gate_threshold(5.0, 1) == pytest.approx(25.0, rel=1e-9)
    assert gate_threshold(3.0, 1) == pytest.approx(9.0, rel=1e-9)
    assert gate_threshold(5.0, 2) == pytest.approx(28.74, abs=0.01)
    ekf = _make_ekf(np.concatenate([R0, np.zeros(3)]), np.eye(6), gate_chi2=16.0)
    assert ekf.gate == {1: 16.0, 2: 16.0}


def test_expm_small_matches_scipy():
    """expm_small (scaling and squaring + Taylor) vs scipy.linalg.expm on the augmented hovering
    matrices for dt = 0.5 s, 60 s and 1 h: relative tolerance 1e-12 of the largest entry."""
    from scipy.linalg import expm

    from gnc_nodes.flight.linear_propagation import expm_small
    A, _ = _hand_built_linear_model(R0)
    m = np.zeros((9, 9))
    m[:6, :6] = A
    m[3:6, 6:9] = np.eye(3)
    for dt in (0.5, 60.0, 3600.0):
        ref = expm(m * dt)
        np.testing.assert_allclose(expm_small(m * dt), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_ekf_with_polyhedron_onboard_shape_uses_cached_ray_cast():
    """Onboard and truth shape = 24x48 faceted ellipsoid (Polyhedron, ray_cast_cached with face
    hints): 30 min arc, all altimeter samples accepted, mean altimeter NIS within 15 % of 1 and
    final position error inside 3 sigma (same criteria as the ellipsoid arc)."""
    from gnc_nodes.models.shape import make_ellipsoid_mesh
    mesh = make_ellipsoid_mesh(*AXES, 24, 48)
    rng = np.random.default_rng(21)
    P0 = np.diag([3.0 ** 2] * 3 + [5e-4 ** 2] * 3)
    x_true = np.concatenate([R0, [2e-4, -1e-4, 1e-4]])
    ekf = HoverEKF(GRAVITY, SPIN, x_true + rng.multivariate_normal(np.zeros(6), P0), P0,
                   accel_noise_psd=1e-13, shape=mesh, dynamics=DYN)
    sched = ThrustSchedule(T_OL)
    nis = []
    for k in range(30):
        t0 = k * FRAME_S
        ekf.begin_frame(t0, t0 + FRAME_S, T_OL, [])
        ta = t0 + ALT_DT * np.arange(1, 121)
        x_prev = x_true
        x_true, xa = _integrate_truth(x_prev, t0, t0 + FRAME_S, sched, ta)
        h = meas.altimeter_range(mesh, xa[:, :3], BORESIGHT) + SIG_H * rng.standard_normal(len(ta))
        z = meas.perturb_direction(meas.optical_direction(xa[19::20, :3]), SIG_O, rng)
        batch = [Measurement(t, ALTIMETER, hi, SIG_H, BORESIGHT) for t, hi in zip(ta, h)]
        batch += [Measurement(t, OPTICAL, zi, SIG_O) for t, zi in zip(ta[19::20], z)]
        nis += [r.nis for m, r in ekf.process_batch(batch) if m.sensor == ALTIMETER]
        ekf.predict_to(t0 + FRAME_S)
    assert ekf.stats.accepted[ALTIMETER] == 30 * 120
    assert ekf._face_hint is not None
    assert np.mean(nis) == pytest.approx(1.0, rel=0.15)
    err = ekf.x - x_true
    assert np.all(np.abs(err) <= 3 * np.sqrt(np.diag(ekf.P)))
