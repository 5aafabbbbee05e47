"""The graph filter's burn slot and design smoother (Takahashi 2022 §2.2, App. D, §3.3, §6.1.2).

Notes ``takahashi_2022_autonomous_exploration.md`` §2.2 (the measured ΔV and burn time are a
priori state elements, not a measurement), §3.1 (the 13-element state), §3.3 (the iterated
smoother designs each burn), §7 item 4. The body is the graph's Bennu (4×4 harmonics of the
1474-face shape, solar tide, far-field SRP), flown from the E2 start (§5.5). Each check states
its tolerance.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import shape_path
from gnc_nodes.estimation.parameter_state import (PARAMETER_NAMES, ManeuverSlotDynamics,
                                                  parameter_dynamics_from_hill)
from gnc_nodes.estimation.smoother import iterated_smoother
from gnc_nodes.flight.frame_navigation import (FrameNavigator, NavigatorConfig,
                                               measurements_from_batch)
from gnc_nodes.flight.hill_filters import CENTROID, DELTA_V, DESIGN_IMAGE_LABEL
from gnc_nodes.flight.hover_ekf import Measurement
from gnc_nodes.models.centroid_camera import WIDE_CAMERA, CentroidCameraModel
from gnc_nodes.models.thrust import Burn, ThrustSchedule

X0 = np.array([-10000.0, 144.0, -76.4, -1.08e-2, -1.55e-3, -5.39e-5])   # E2 start (§5.5)
DT = 7200.0                                  # image interval and frame length [s]
SIGMA0 = np.array([31.6, 1.0, 1.0, 1.41e-4, 2e-4, 2e-4])               # Tab. 6.4 (cm/s read)


@pytest.fixture(scope="module")
def bennu():
    from gnc_nodes.models.body import make_body
    return make_body("polyhedron", shape_file=str(shape_path("bennu_1474.obj")), gm_m3_s2=5.2,
                     spin_period_s=15444.0, frame="hill", orbit="bennu",
                     srp_accel_1au_m_s2=1.01333e-7)


def _arc(bennu, rng, n_frames, burn_frame=1, acc=(3.05e-5, 4.9e-5, -2.03e-5), reading="ok",
         labels=None, burn_offset_s=600.0, tau_error_s=None):
    """Truth from the E2 start, one centroid image at each frame end, a 60-s burn commanded
    in ``burn_frame`` at 600 s into it and executed with acceleration ``acc`` (2 % off the
    command), and its ΔV reading (σ 0.1 mm/s; burn time σ 60 s, or off by tau_error_s): "ok",
    "nan" (invalid) or "none" (no meter). labels: {frame: label} of the images."""
    from gnc_nodes.models.hill import ControlledHillDynamics
    from gnc_nodes.truth.propagator import propagate
    cam = CentroidCameraModel(WIDE_CAMERA, 1000.0, position_index=0, radius_index=None,
                              state_dim=6, radius_m=bennu.mean_radius_m)
    truth = ControlledHillDynamics(bennu.hill_dynamics)
    acc = np.asarray(acc, float)
    x, frames = X0.copy(), []
    for k in range(n_frames):
        t0, t1 = k * DT, (k + 1) * DT
        burns, meas = [], []
        if k == burn_frame:
            cmd = Burn(t0 + burn_offset_s, 60.0, acc / 1.02)
            burns = [cmd]
            x = propagate(truth, t0, x, t1,
                          ThrustSchedule(None, [Burn(cmd.start_s, cmd.duration_s, acc)])).y1
            tau = cmd.start_s + 30.0 + (60.0 * rng.standard_normal() if tau_error_s is None
                                        else tau_error_s)
            value = [*(acc * 60.0 + 1e-4 * rng.standard_normal(3)), cmd.start_s, 60.0, tau, 60.0]
            if reading == "nan":
                value = [np.nan] * 7
            if reading != "none":
                meas.append(Measurement(cmd.end_s, DELTA_V, value, 1e-4))
        else:
            x = bennu.hill_dynamics.propagate(x, t0, t1)
        z = cam.simulate(x, rng)
        obs = SimpleNamespace(time_s=t1, valid=True, sigma_theta=cam.sigma_theta(x),
                              direction=SimpleNamespace(x=z[0], y=z[1], z=z[2]),
                              apparent_size=z[3], label=(labels or {}).get(k, ""))
        meas += measurements_from_batch(CENTROID, SimpleNamespace(samples=[obs]))
        frames.append((t0, t1, burns, meas, x.copy()))
    return frames


def _navigator(bennu, rng, **extra):
    return FrameNavigator(NavigatorConfig(
        filter_type=extra.pop("filter_type", "ekf"), sensors=["centroid_camera", "dv_meter"],
        accel_noise_psd=1e-13, initial_state=(X0 + SIGMA0 * rng.standard_normal(6)).tolist(),
        initial_sigma=SIGMA0.tolist(), estimate_parameters=list(PARAMETER_NAMES),
        parameter_sigma=[1e-2, 0.707, 0.0385 * bennu.gm],
        initial_parameters=[1.0, bennu.mean_radius_m, bennu.gm], **extra), bennu)


def _fly(nav, frames):
    return [nav.process_measurements(k + 1, t0, t1, (np.zeros(3), burns), meas)
            for k, (t0, t1, burns, meas, _) in enumerate(frames)]


def test_slot_dynamics_batch_and_jump(bennu):
    """ManeuverSlotDynamics on the 9-state coast: the batched flow of states with two
    different τ (one before, one inside the step) and one without a burn equals each state's
    own flow (1e-9 m, 1e-12 m/s: only the solve_ivp step sequence differs); the velocity
    jumps by ΔV at τ; the STM's ΔV and τ columns equal central differences (∂r/∂τ = −ΔV
    carried through the drift; 1e-5 relative with 1e-4 m/s and 1 s steps)."""
    coast = parameter_dynamics_from_hill(bennu.hill_dynamics, bennu.gm, PARAMETER_NAMES)
    dyn = ManeuverSlotDynamics(coast)
    assert dyn.n == 13 and dyn.slots.delta_v_index == 9 and dyn.slots.burn_time_index == 12
    x = np.concatenate([X0, [1.0, bennu.mean_radius_m, bennu.gm], [1e-3, 2e-3, -1e-3, 1800.0]])
    X = np.array([x, x + np.eye(13)[12] * 900.0, x - np.eye(13)[12] * 9000.0, x + 1e-4])
    batched = dyn.propagate_many(X, 0.0, DT)
    for xb, xi in zip(batched, X):
        own = dyn.propagate(xi, 0.0, DT)
        np.testing.assert_allclose(xb[:3], own[:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(xb[3:6], own[3:6], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(xb[6:], own[6:])
    x_minus = dyn.propagate(x, 0.0, 1800.0 - 1e-9)
    x_plus = dyn.propagate(x, 0.0, 1800.0 + 1e-9)
    np.testing.assert_allclose(x_plus[3:6] - x_minus[3:6], x[9:12], rtol=1e-6)
    _, phi = dyn.propagate_stm(x, 0.0, DT)
    for j, step in ((9, 1e-4), (10, 1e-4), (11, 1e-4), (12, 1.0)):
        d = np.eye(13)[j] * step
        fd = (dyn.propagate(x + d, 0.0, DT) - dyn.propagate(x - d, 0.0, DT)) / (2 * step)
        np.testing.assert_allclose(phi[:6, j], fd[:6], rtol=1e-5, atol=1e-5 * np.abs(fd[:6]).max())


@pytest.mark.parametrize("filter_type", ["ekf", "ukf"])
def test_metered_burn_enters_the_slot_before_the_filter_crosses_it(bennu, filter_type):
    """With maneuver_slot the state is [r, v, C_SRP, R, μ, ΔV, τ] (13, the thesis's Eq. 5.17);
    the reading of a burn executed 2 % off its command enters the slot as its a priori (the
    slot equals the reading and its σ after the frame: the burn is not a measurement update),
    and over 12 images every error of r, v and the parameters stays inside 3σ of the filter
    (measured max |e|/σ 1.92 for EKF and UKF)."""
    rng = np.random.default_rng(5)
    frames = _arc(bennu, rng, 12)
    nav = _navigator(bennu, rng, filter_type=filter_type, maneuver_slot=True)
    assert nav.state_names[9:] == ["dvx", "dvy", "dvz", "tau"] and nav.filter.n == 13
    truth_p = np.array([1.0, bennu.mean_radius_m, bennu.gm])
    reading = next(m for m in frames[1][3] if m.sensor == DELTA_V).value
    for k, (est, frame) in enumerate(zip(_fly(nav, frames), frames)):
        err = est.x[:9] - np.concatenate([frame[4], truth_p])
        sig = np.sqrt(np.diag(est.P))[:9]
        assert np.all(np.abs(err) <= 3 * sig), (k, err / sig)
        if k == 1:      # after the image at τ + 6540 s the slot is a posterior
            cmd = frame[2][0]
            slot_err = est.x[9:] - [*(cmd.acc * 1.02 * 60.0), cmd.start_s + 30.0]
            slot_sig = np.sqrt(np.diag(est.P))[9:]
            assert np.all(np.abs(slot_err) <= 3 * slot_sig), slot_err / slot_sig
            assert np.all(slot_sig <= np.array([1e-4] * 3 + [60.0]) * (1 + 1e-9))
    assert nav.counts()["delta_v"] == (1, 0, 0) and nav.filter.unmetered_burns == 0
    # the reading alone (no image after it): the slot is the reading and its covariance
    rng = np.random.default_rng(5)
    nav = _navigator(bennu, rng, filter_type=filter_type, maneuver_slot=True)
    _fly(nav, frames[:1])
    est = nav.process_measurements(2, DT, 2 * DT, (np.zeros(3), frames[1][2]),
                                   [m for m in frames[1][3] if m.sensor == DELTA_V])
    np.testing.assert_allclose(est.x[9:], [*reading[:3], reading[5]], rtol=1e-12)
    Ps = est.P[9:, 9:]
    np.testing.assert_allclose(np.diag(Ps), [1e-8] * 3 + [3600.0], rtol=1e-9)
    d = np.sqrt(np.diag(Ps))          # uncorrelated (the UKF's weighted sums leave ~1e-12)
    np.testing.assert_allclose(Ps / np.outer(d, d), np.eye(4), rtol=0, atol=1e-9)
    corr = est.P[9:, 6:9] / np.outer(d, np.sqrt(np.diag(est.P)[6:9]))
    np.testing.assert_allclose(corr, 0.0, atol=1e-9)    # r, v correlate through the jump only


@pytest.mark.parametrize("filter_type", ["ekf", "ukf"])
def test_burn_read_before_the_frame_start_jumps_at_once(bennu, filter_type):
    """A burn fitted at a frame start whose burn time is read 80 s early (τ̂ before the
    filter time): the jump is applied at once with the free drift of the late jump, and the
    filter stays consistent — every error inside 3σ and the position σ after the burn within
    10 % of the same run with τ read on time (a jump decided per sigma point made the UKF's
    covariance explode here: 8e6 m). Measured: σ ratio 1.00002, max |e|/σ 1.80 (EKF and UKF)."""
    sig = {}
    for err in (-80.0, 0.0):
        rng = np.random.default_rng(5)
        frames = _arc(bennu, rng, 6, burn_offset_s=0.0, tau_error_s=err - 30.0)
        nav = _navigator(bennu, rng, filter_type=filter_type, maneuver_slot=True)
        ests = _fly(nav, frames)
        assert nav.filter.burns_applied == 1
        for est, frame in zip(ests, frames):
            assert np.all(np.abs(est.x[:6] - frame[4]) <= 3 * np.sqrt(np.diag(est.P))[:6])
        sig[err] = np.sqrt(np.trace(ests[2].P[:3, :3]))
    assert sig[-80.0] == pytest.approx(sig[0.0], rel=0.1)


def test_unmetered_burn_is_flown_from_the_command(bennu):
    """A NaN reading is rejected and counted as invalid; the commanded burn still enters the
    slot (its commanded ΔV at the burn's mid-time with σ 1 mm/s, Takahashi §2.3's σ_ctrl), so
    the 2 % execution error stays inside the filter's 3σ, on the slot (after the next image)
    and on r, v (measured max |e|/σ 1.70); with no meter at all the same happens."""
    for reading in ("nan", "none"):
        rng = np.random.default_rng(8)
        frames = _arc(bennu, rng, 6, reading=reading)
        nav = _navigator(bennu, rng, maneuver_slot=True)
        ests = _fly(nav, frames)
        assert nav.filter.unmetered_burns == 1
        assert nav.counts()["delta_v"] == ((0, 0, 1) if reading == "nan" else (0, 0, 0))
        cmd = frames[1][2][0]
        slot_err = ests[1].x[9:] - [*(cmd.acc * 1.02 * 60.0), cmd.start_s + 30.0]
        slot_sig = np.sqrt(np.diag(ests[1].P))[9:]
        assert np.all(np.abs(slot_err) <= 3 * slot_sig), slot_err / slot_sig
        assert np.all(slot_sig <= np.array([1e-3] * 3 + [60.0]) * (1 + 1e-9))
        for est, frame in zip(ests, frames):
            err = est.x[:6] - frame[4]
            assert np.all(np.abs(err) <= 3 * np.sqrt(np.diag(est.P))[:6])


def test_burn_time_outlier_is_gated_and_the_burn_flown_from_the_command(bennu):
    """A reading whose burn time lies 20 σ_τ outside the metered burn window (a corrupted τ)
    is rejected by the gate (5σ + half the burn) and counted; the commanded burn enters the
    slot instead, so the state stays within 3σ of the truth."""
    rng = np.random.default_rng(8)
    frames = _arc(bennu, rng, 6, tau_error_s=1200.0)
    nav = _navigator(bennu, rng, maneuver_slot=True)
    ests = _fly(nav, frames)
    assert nav.counts()["delta_v"] == (0, 1, 0) and nav.filter.unmetered_burns == 1
    for est, frame in zip(ests, frames):
        assert np.all(np.abs(est.x[:6] - frame[4]) <= 3 * np.sqrt(np.diag(est.P))[:6])


def test_reading_of_a_burn_from_an_earlier_frame_is_stale(bennu):
    """A reading whose burn began before the frame (already in the slot from the command) is
    rejected as stale, so the burn is not applied twice."""
    rng = np.random.default_rng(3)
    frames = _arc(bennu, rng, 3)
    nav = _navigator(bennu, rng, maneuver_slot=True)
    _fly(nav, frames[:2])
    x_before = nav.filter.x
    late = Measurement(2 * DT + 10.0, DELTA_V, [1e-3, 0, 0, DT + 600.0, 60.0, DT + 630.0, 60.0],
                       1e-4)
    est = nav.process_measurements(3, 2 * DT, 3 * DT, (np.zeros(3), []), [late])
    assert nav.counts()["delta_v"] == (1, 0, 1)
    np.testing.assert_array_equal(x_before[9:], est.x[9:])


def test_design_image_replaces_the_state_by_the_smoother(bennu):
    """smoother_iterations: at the image labelled "tau-2dt" the filter's state becomes the
    last state of the iterated smoother over the arc since the burn (the state just after the
    jump at τ̂ as a priori, and the accepted images; equal to a direct iterated_smoother call on that arc to 1e-9 of
    σ; extended first pass); the other images do not run it; the smoothed state is inside 3σ
    of the truth; the configuration needs the slot."""
    rng = np.random.default_rng(21)
    frames = _arc(bennu, rng, 8, labels={7: DESIGN_IMAGE_LABEL})
    nav = _navigator(bennu, rng, maneuver_slot=True, smoother_iterations=6)
    f = nav.filter
    _fly(nav, frames[:7])
    assert f.smoother_runs == []
    t0, x0, P0, obs, _ = f._arc
    tau_read = next(m for m in frames[1][3] if m.sensor == DELTA_V).value[5]
    assert t0 == max(tau_read, frames[1][0]) and len(obs) == 6 and f.burns_applied == 1
    t_start, t_end, burns, meas, x_true = frames[7]
    est = nav.process_measurements(8, t_start, t_end, (np.zeros(3), burns), meas)
    run = f.smoother_runs[0]
    assert len(f.smoother_runs) == 1 and run["observations"] == 7 and run["iterations"] >= 2
    assert run["converged"] and run["skipped"] == ""
    direct = iterated_smoother(f._thrusted(ThrustSchedule()), x0, P0, t0, f._arc[3],
                               Q=f.process_noise, max_iterations=6, rtol=1e-4,
                               first_pass="extended")
    sig = np.sqrt(np.diag(est.P))
    np.testing.assert_allclose(est.x, direct.x_smoothed[-1], rtol=0, atol=1e-9 * sig.min())
    assert np.all(np.abs(est.x[:6] - x_true) <= 3 * sig[:6])
    with pytest.raises(ValueError, match="needs maneuver_slot"):
        _navigator(bennu, rng, smoother_iterations=6)


def test_unconverged_smoother_leaves_the_filter_estimate(bennu):
    """§3.3: the IKF iterates until the post-fit RMS converges; one that has not converged in
    its iterations (here: 2, with a relative tolerance of 1e-14) gives no solution, and the
    filter keeps its own state (bit for bit that of a filter without the smoother). One
    iteration can never converge (two RMS values are compared) and is refused."""
    frames = _arc(bennu, np.random.default_rng(21), 8, labels={7: DESIGN_IMAGE_LABEL})
    ests = {}
    for it in (0, 2):
        nav = _navigator(bennu, np.random.default_rng(4), maneuver_slot=True,
                         smoother_iterations=it, smoother_rtol=1e-14)
        ests[it] = _fly(nav, frames)[-1]
    run = nav.filter.smoother_runs[0]
    assert not run["converged"] and run["iterations"] == 2
    np.testing.assert_array_equal(ests[2].x, ests[0].x)
    np.testing.assert_array_equal(ests[2].P, ests[0].P)
    with pytest.raises(ValueError, match="can never converge"):
        _navigator(bennu, np.random.default_rng(4), maneuver_slot=True, smoother_iterations=1)
