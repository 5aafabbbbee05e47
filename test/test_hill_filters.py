"""HillFilter (gnc_nodes.flight.hill_filters) and FrameNavigator's Hill mode on the Vetrisano
(2016) Apophis single-spacecraft benchmark (notes §2.10, §2.13, §3.7).

The truth arc, sensor and measurements come from gnc_nodes.experiments.apophis_filters
(``_simulate_truth``: Ch. 3.12.3 start, 1 day, 10-min samples, SRP and a_w noise). Checks:

* per filter_type, FrameNavigator / HillFilter gives the same estimates as the library filter
  driven directly the way ``apophis_filters.run_single`` drives it (predict over each
  measurement interval with the body's HillFrameDynamics, update with RangeAnglesModel) —
  identical with one frame per interval, within 1e-4 m / 1e-7 m/s with 60-s frames;
* with measurements from the filter's own model (no biases, no centroid offset) the errors
  stay inside 3σ; with the benchmark's biased centroid sensor the RMS error is at the
  Table 12 level (the thesis's filters are not consistent there either: biases unmodelled);
* NaN / invalid / stale samples and gated outliers are rejected without touching the state
  and counted; thrust is integrated piecewise, not ignored;
* a recorded RangeAnglesArray decodes (mcap_ros2, the replay's path) to the same measurements.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from gnc_nodes.estimation import make_estimator, snc_q
from gnc_nodes.experiments.apophis_filters import Scenario, _simulate_truth
from gnc_nodes.flight.frame_navigation import (FrameNavigator, NavigatorConfig,
                                               measurements_from_batch)
from gnc_nodes.flight.hill_filters import RANGE_ANGLES, HillFilter, ThrustedHillDynamics
from gnc_nodes.flight.hover_ekf import Measurement
from gnc_nodes.flight.hover_filters import gate_probability
from gnc_nodes.models.body import make_body
from gnc_nodes.models.feature_camera import RangeAnglesModel
from gnc_nodes.models.hill import (APOPHIS, ConstantAcceleration,
                                   spacecraft_srp_acceleration_1au)
from gnc_nodes.models.thrust import Burn, ThrustSchedule

FILTERS = ("ekf", "ukf", "ehf", "uhf")
PSD = 4e-12   # [m²/s³] ≈ the truth's SRP noise (20 % of 2.2e-7 m/s² per 600 s step): σ² Δt
SIGMAS = (10.0, 1e-3)


@pytest.fixture(scope="module")
def body():
    return make_body("point_mass", gm_m3_s2=APOPHIS.mu_m3s2, semi_axes_m=APOPHIS.semi_axes_m,
                     spin_period_s=2.0 * math.pi / APOPHIS.spin_rate_rad_s, frame="hill",
                     orbit="apophis", srp_accel_1au_m_s2=spacecraft_srp_acceleration_1au())


@pytest.fixture(scope="module")
def arc(body):
    """One seeded benchmark arc: truth (K, 6), times (K,), centroid-sensor z (K, 3), model z,
    initial guess and sigma."""
    scenario = Scenario()
    rng = np.random.default_rng([0, 0])
    truth, times, z_sensor, impacted = _simulate_truth(scenario, rng)
    assert not impacted and len(times) == 145
    sigma0 = scenario.initial_sigma()
    x0 = truth[0] + sigma0 * rng.standard_normal(6)
    z_model = np.array([RangeAnglesModel(body.shape, body.spin_rate, t).h(x)
                        for t, x in zip(times, truth)])
    z_model += np.array([SIGMAS[0], SIGMAS[1], SIGMAS[1]]) * rng.standard_normal(z_model.shape)
    return SimpleNamespace(truth=truth, times=times, z_sensor=z_sensor, z_model=z_model,
                           x0=x0, sigma0=sigma0)


def _config(filter_type, arc):
    return NavigatorConfig(filter_type=filter_type, sensors=["feature_camera"],
                           accel_noise_psd=PSD, initial_state=list(arc.x0),
                           initial_sigma=list(arc.sigma0))


def _navigate(body, config, times, z, frame_s=None):
    """FrameNavigator over the arc: frame 0 holds the t = 0 sample; then frames of frame_s
    (default: the measurement interval), each sample in the frame that ends at or after it.
    Returns the estimates (x, P) at the measurement times and the navigator."""
    nav = FrameNavigator(config, body)
    samples = [Measurement(float(t), RANGE_ANGLES, zk, SIGMAS) for t, zk in zip(times, z)]
    nav.process_measurements(0, 0.0, 0.0, None, samples[:1])
    out = [(nav.filter.x, nav.filter.P)]
    step = frame_s or float(times[1] - times[0])
    t, k, i = 0.0, 1, 1
    while i < len(samples):
        t_end = min(t + step, float(times[-1]))
        batch = []
        while i < len(samples) and samples[i].t <= t_end + 1e-9:
            batch.append(samples[i])
            i += 1
        est = nav.process_measurements(k, t, t_end, (np.zeros(3), []), batch)
        if batch:
            assert batch[-1].t == est.t_s
            out.append((est.x, est.P))
        t, k = t_end, k + 1
    return np.array([x for x, _ in out]), np.array([P for _, P in out]), nav


def _direct(body, config, times, z):
    """The library estimator driven as apophis_filters.run_single drives it (with this
    filter's SNC Q, R from the advertised sigmas and the same gate)."""
    est = make_estimator(config.filter_type, np.asarray(config.initial_state, float),
                         np.diag(np.square(config.initial_sigma)), **config.estimator_options())
    R = np.diag([SIGMAS[0]**2, SIGMAS[1]**2, SIGMAS[1]**2])
    xs = []
    for k, t in enumerate(times):
        if k > 0:
            dt = t - times[k - 1]
            est.predict(body.hill_dynamics, times[k - 1], t,
                        snc_q(dt, math.sqrt(PSD), 3, "continuous"))
        est.update(z[k], RangeAnglesModel(body.shape, body.spin_rate, t), R,
                   gate_probability(config.gate_sigma))
        xs.append(est.x.copy())
    return np.array(xs)


@pytest.mark.parametrize("filter_type", FILTERS)
def test_hill_filter_equals_the_library_filter_driven_directly(body, arc, filter_type):
    """Benchmark measurements (biased centroid sensor), one frame per 10-min interval: the
    same predict / update sequence, so the estimates are identical (tolerance 1e-9 m,
    1e-12 m/s); RMS position error at the Table 12 level (18-23 m in the thesis)."""
    config = _config(filter_type, arc)
    xs, _, nav = _navigate(body, config, arc.times, arc.z_sensor)
    direct = _direct(body, config, arc.times, arc.z_sensor)
    np.testing.assert_allclose(xs[:, :3], direct[:, :3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(xs[:, 3:], direct[:, 3:], rtol=0, atol=1e-12)
    accepted, gated, invalid = nav.counts()[RANGE_ANGLES]
    assert accepted + gated == 145 and gated <= 2 and invalid == 0   # 5-σ gate, biased sensor
    rms = math.sqrt(np.mean(np.sum((xs[:, :3] - arc.truth[:, :3])**2, axis=1)))
    assert 3.0 < rms < 25.0


def test_shorter_frames_give_the_same_estimates(body, arc):
    """60-s frames (the graph's lockstep, ten predictions per interval), first 6 h: same
    estimates within 1e-4 m and 1e-7 m/s (integration restarts and SNC splitting only)."""
    config = _config("ukf", arc)
    times, z = arc.times[:37], arc.z_sensor[:37]
    xs, _, _ = _navigate(body, config, times, z, frame_s=60.0)
    direct = _direct(body, config, times, z)
    np.testing.assert_allclose(xs[:, :3], direct[:, :3], rtol=0, atol=1e-4)
    np.testing.assert_allclose(xs[:, 3:], direct[:, 3:], rtol=0, atol=1e-7)


@pytest.mark.parametrize("filter_type", FILTERS)
def test_errors_inside_three_sigma_with_the_filter_model(body, arc, filter_type):
    """Measurements from RangeAnglesModel itself plus white noise: after a 6-h convergence
    window every component of the error inside ±3σ at ≥ 97 % of the epochs and at the end,
    mean NEES < 10 (χ²(6) mean 6). The window matters: from a 1-km initial error the first
    updates can be overconfident (NEES ~ 50 in some seeds, decaying over hours)."""
    xs, Ps, _ = _navigate(body, _config(filter_type, arc), arc.times, arc.z_model)
    after = arc.times >= 6 * 3600.0
    err, Ps = (xs - arc.truth)[after], Ps[after]
    sd = np.sqrt(np.einsum("kii->ki", Ps))
    assert np.all(np.mean(np.abs(err) <= 3.0 * sd, axis=0) >= 0.97)
    nees = np.einsum("ki,ki->k", err, np.linalg.solve(Ps, err[..., None])[..., 0])
    assert nees.mean() < 10.0
    assert np.all(np.abs(err[-1]) <= 3.0 * sd[-1])


def _filter(body, arc, filter_type="ekf", gate_sigma=5.0):
    return HillFilter(filter_type, body.hill_dynamics, body.shape, body.spin_rate, arc.x0,
                      np.diag(arc.sigma0**2), PSD, gate_sigma=gate_sigma)


@pytest.mark.parametrize("filter_type", ("ekf", "uhf"))
def test_invalid_stale_and_gated_samples_are_rejected_and_counted(body, arc, filter_type):
    f = _filter(body, arc, filter_type)
    t1 = float(arc.times[1])
    bad = [Measurement(t1, RANGE_ANGLES, np.array([np.nan, 0.1, 0.2]), SIGMAS),
           Measurement(t1, RANGE_ANGLES, arc.z_model[1], (0.0, 1e-3)),        # sigma <= 0
           Measurement(t1, RANGE_ANGLES, arc.z_model[1], (10.0, np.nan))]
    x_before, P_before = f.x, f.P
    results = f.process_batch(bad)
    assert [r.reason for _, r in results] == ["invalid"] * 3
    assert f.t == 0.0 and np.array_equal(f.x, x_before) and np.array_equal(f.P, P_before)
    ok = f.update_range_angles(t1, arc.z_model[1], SIGMAS)
    assert ok.accepted and ok.dof == 3 and f.t == t1
    stale = f.update_range_angles(0.5 * t1, arc.z_model[1], SIGMAS)
    assert stale.reason == "stale" and not stale.accepted
    # a LIDAR outlier: 2 km added to the range
    t2 = float(arc.times[2])
    outlier = arc.z_model[2] + np.array([2000.0, 0.0, 0.0])
    f.predict_to(t2)
    x_before = f.x
    res = f.update_range_angles(t2, outlier, SIGMAS)
    assert res.reason == "gated" and res.nis > 25.0 and np.array_equal(f.x, x_before)
    assert f.stats.as_dict() == {"accepted": {RANGE_ANGLES: 1}, "gated": {RANGE_ANGLES: 1},
                                 "invalid": {RANGE_ANGLES: 4}, "consecutive_gated": 1}
    with pytest.raises(ValueError, match="not supported in the Hill frame"):
        f.process_batch([Measurement(t2, "altimeter", 100.0, 1.0, np.array([0.0, 0.0, -1.0]))])


def test_navigator_counts_and_batch_conversion(body, arc):
    """RangeAnglesArray -> measurements (valid = false becomes NaN) -> counted as invalid."""
    def sample(t, z, valid=True):
        return SimpleNamespace(time_s=t, range=z[0], azimuth=z[1], elevation=z[2], valid=valid,
                               range_sigma=SIGMAS[0], angle_sigma=SIGMAS[1])
    t1, t2 = float(arc.times[1]), float(arc.times[2])
    batch = SimpleNamespace(samples=[sample(t1, arc.z_model[1]),
                                     sample(t2, arc.z_model[2], valid=False)])
    ms = measurements_from_batch(RANGE_ANGLES, batch)
    assert [m.t for m in ms] == [t1, t2] and ms[0].sigma == SIGMAS
    assert np.array_equal(ms[0].value, arc.z_model[1]) and np.all(np.isnan(ms[1].value))
    nav = FrameNavigator(_config("ukf", arc), body)
    est = nav.process_frame(1, 0.0, t2, None, {"feature_camera": batch})
    assert [r.reason for _, r in est.results] == ["ok", "invalid"] and est.t_s == t2
    assert nav.counts() == {RANGE_ANGLES: (1, 0, 1)}


def test_navigator_rejects_sensors_of_the_other_frame(body, arc):
    with pytest.raises(ValueError, match="cannot be used with body.frame 'hill'"):
        FrameNavigator(NavigatorConfig(sensors=["lidar", "feature_camera"]), body)
    fixed = make_body("ellipsoid", semi_axes_m=(191.0, 135.0, 95.0))
    with pytest.raises(ValueError, match="cannot be used with body.frame 'body_fixed'"):
        FrameNavigator(NavigatorConfig(sensors=["feature_camera"]), fixed)


def test_thrust_is_integrated_piecewise(body, arc):
    """Open loop + a burn inside the interval: ThrustedHillDynamics equals integrating each
    piece with its ConstantAcceleration; the STM composes (checked by finite differences);
    a frame with thrust moves the estimate by the thrust's effect."""
    base = body.hill_dynamics
    open_loop = np.array([1e-7, -2e-7, 0.0])
    burn = Burn(100.0, 50.0, np.array([0.0, 1e-5, 2e-5]))
    dyn = ThrustedHillDynamics(base, ThrustSchedule(open_loop, [burn]))
    x0 = arc.truth[0]
    manual = base.with_terms(ConstantAcceleration(open_loop)).propagate(x0, 0.0, 100.0)
    manual = base.with_terms(ConstantAcceleration(open_loop + burn.acc)).propagate(manual, 100.0, 150.0)
    manual = base.with_terms(ConstantAcceleration(open_loop)).propagate(manual, 150.0, 600.0)
    np.testing.assert_allclose(dyn.propagate(x0, 0.0, 600.0), manual, rtol=0, atol=1e-9)
    x1, phi = dyn.propagate_stm(x0, 0.0, 600.0)
    np.testing.assert_allclose(x1, manual, rtol=0, atol=1e-9)
    np.testing.assert_allclose(dyn.propagate_many(np.vstack([x0, x0]), 0.0, 600.0),
                               np.vstack([manual, manual]), rtol=0, atol=1e-9)
    for j, h in enumerate([1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3]):
        e = np.zeros(6)
        e[j] = h
        fd = (dyn.propagate(x0 + e, 0.0, 600.0) - dyn.propagate(x0 - e, 0.0, 600.0)) / (2 * h)
        np.testing.assert_allclose(phi[:, j], fd, rtol=1e-5, atol=1e-9)
    coast, pushed = _filter(body, arc), _filter(body, arc)
    coast.begin_frame(0.0, 600.0, np.zeros(3))
    pushed.begin_frame(0.0, 600.0, open_loop, [burn])
    coast.predict_to(600.0)
    pushed.predict_to(600.0)
    dv = open_loop * 600.0 + burn.acc * 50.0
    np.testing.assert_allclose(pushed.x[3:] - coast.x[3:], dv, rtol=0, atol=1e-6)   # + Coriolis


def test_recorded_range_angles_decode_to_the_same_measurements(tmp_path, arc):
    """The bag path of the replay: a RangeAnglesArray recorded with the recorder's BagWriter
    (full ros2msg schema) decodes with mcap_ros2 into the measurements of the live message."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message

    from gnc_msgs.msg import RangeAngles, RangeAnglesArray
    from gnc_nodes.bag import BagWriter

    msg = RangeAnglesArray(frame=3, sensor="feature_camera")
    msg.header.frame_id = "hill"
    for t, z, valid in [(600.0, arc.z_model[1], True), (1200.0, [np.nan] * 3, False)]:
        msg.samples.append(RangeAngles(time_s=t, range=float(z[0]), azimuth=float(z[1]),
                                       elevation=float(z[2]), valid=valid,
                                       range_sigma=SIGMAS[0], angle_sigma=SIGMAS[1]))
    topic = "/sc1/feature_camera/measurements"
    writer = BagWriter(tmp_path)
    writer.add_topic(topic, "gnc_msgs/msg/RangeAnglesArray")
    writer.write(topic, serialize_message(msg), 1)
    writer.close()
    with open(writer.path, "rb") as f:
        decoded = [m.decoded_message for m in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert len(decoded) == 1 and decoded[0].frame == 3
    live = measurements_from_batch(RANGE_ANGLES, msg)
    replayed = measurements_from_batch(RANGE_ANGLES, decoded[0])
    for a, b in zip(live, replayed, strict=True):
        assert (a.t, a.sensor, a.sigma) == (b.t, b.sensor, b.sigma)
        np.testing.assert_array_equal(a.value, b.value)
