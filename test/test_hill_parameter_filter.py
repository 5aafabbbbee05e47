"""HillFilter estimating C_SRP, R and μ beside [r, v] (Takahashi 2022 §3.1 Eq. 5.17, §5.1).

Notes ``takahashi_2022_autonomous_exploration.md`` §2.1 (∂Y2/∂R = 1/r, Eq. 5.4), §3.1 (state
vector), §3.2 (SNC on r, v only). The dynamics are those of the graph's Bennu body
(``SmallBody.hill_dynamics``: 4×4 spherical harmonics of the 1474-face shape, solar tide,
far-field SRP along +x), split by :func:`parameter_dynamics_from_hill`. Each check states its
tolerance.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import shape_path
from gnc_nodes.estimation.parameter_state import (PARAMETER_NAMES, HillParameterDynamics,
                                                  parameter_dynamics_from_hill)
from gnc_nodes.flight.frame_navigation import (FrameNavigator, NavigatorConfig,
                                               measurements_from_batch)
from gnc_nodes.flight.hill_filters import (CENTROID, DELTA_V, CentroidTangentModel,
                                           ThrustedHillDynamics)
from gnc_nodes.flight.hover_ekf import Measurement
from gnc_nodes.models.centroid_camera import WIDE_CAMERA, CentroidCameraModel
from gnc_nodes.models.measurements import optical_direction
from gnc_nodes.models.thrust import Burn, ThrustSchedule

X0 = np.array([-10000.0, 144.0, -76.4, -1.08e-2, -1.55e-3, -5.39e-5])   # E2 start (§5.5)


@pytest.fixture(scope="module")
def bennu():
    from gnc_nodes.models.body import make_body
    return make_body("polyhedron", shape_file=str(shape_path("bennu_1474.obj")), gm_m3_s2=5.2,
                     spin_period_s=15444.0, frame="hill", orbit="bennu",
                     srp_accel_1au_m_s2=1.01333e-7)


def test_split_dynamics_scale_exactly(bennu):
    """At the nominal parameters the split dynamics give the body's own acceleration (1e-15
    relative: only the order of the sum differs); at C_SRP = 0.9, μ = 1.1 μ₀ they give
    kinematics + tide + 1.1 a_grav + 0.9 a_srp (1e-14), i.e. ∂a/∂μ = a_grav/μ₀ exactly."""
    dyn = bennu.hill_dynamics
    p = parameter_dynamics_from_hill(dyn, bennu.gm, PARAMETER_NAMES)
    assert p.n == 9 and p.index == {"c_srp": 6, "radius": 7, "mu": 8}
    x6 = np.array([[-1500.0, 400.0, 250.0, 1e-3, -2e-3, 5e-4]])
    nominal = np.hstack([x6, [[1.0, bennu.mean_radius_m, bennu.gm]]])
    a_body = dyn.acceleration(0.3e5, x6)
    np.testing.assert_allclose(p.acceleration(0.3e5, nominal), a_body, rtol=1e-15,
                               atol=1e-15 * np.abs(a_body).max())
    orbit = dyn.orbit.state(0.3e5)
    grav, tide, srp = (t.acceleration(0.3e5, x6[:, :3], x6[:, 3:], orbit) for t in dyn.terms)
    kin = dyn.acceleration(0.3e5, x6) - grav - tide - srp
    off = nominal.copy()
    off[0, 6], off[0, 8] = 0.9, 1.1 * bennu.gm
    expect = kin + tide + 1.1 * grav + 0.9 * srp
    np.testing.assert_allclose(p.acceleration(0.3e5, off), expect, rtol=0,
                               atol=1e-14 * np.abs(expect).max())
    dp = p.parameter_partials(0.3e5, off)[0]
    np.testing.assert_allclose(dp[:, 2], grav[0] / bennu.gm, rtol=1e-15)
    np.testing.assert_array_equal(dp[:, 1], 0.0)       # R has no dynamics
    np.testing.assert_allclose(dp[:, 0], srp[0], rtol=1e-15)


def _fd_stm(dyn, x, t0, t1, steps):
    cols = []
    for j, h in enumerate(steps):
        d = np.zeros(len(x))
        d[j] = h
        cols.append((dyn.propagate(x + d, t0, t1) - dyn.propagate(x - d, t0, t1)) / (2 * h))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("estimated", [PARAMETER_NAMES, ("mu",), ("c_srp", "radius")],
                         ids=["all", "mu", "c_srp+radius"])
def test_parameter_stm_columns_match_finite_differences(bennu, estimated):
    """Φ over 2 h at 1.5 km (where μ acts most inside the graph's range of use) with a 60-s
    burn inside, through ThrustedHillDynamics as the filter flies it: every column of Φ
    within 1e-7 of its largest entry of central differences (1 mm, 1 µm/s, 1e-3 in C_SRP,
    1 mm in R, 1e-3 μ₀; measured ≤ 3.3e-10; DOP853 at rtol 1e-10 sets the floor), and the
    STM's state equals ``propagate`` to 1e-8 m (measured 1.1e-9). Structure: the parameter rows are the identity
    and the R column is zero in (r, v)."""
    base = parameter_dynamics_from_hill(bennu.hill_dynamics, bennu.gm, estimated)
    dyn = ThrustedHillDynamics(base, ThrustSchedule(np.zeros(3),
                                                    [Burn(1800.0, 60.0, [2e-5, -1e-5, 5e-6])]))
    values = {"c_srp": 1.03, "radius": 245.0, "mu": 0.97 * bennu.gm}
    x = np.concatenate([[-1500.0, 400.0, 250.0, 1e-3, -2e-3, 5e-4],
                        [values[p] for p in base.estimated]])
    step = {"c_srp": 1e-3, "radius": 1e-3, "mu": 1e-3 * bennu.gm}
    steps = np.array([1e-3] * 3 + [1e-6] * 3 + [step[p] for p in base.estimated])
    x1, phi = dyn.propagate_stm(x, 0.0, 7200.0)
    np.testing.assert_allclose(x1, dyn.propagate(x, 0.0, 7200.0), rtol=0, atol=1e-8)
    fd = _fd_stm(dyn, x, 0.0, 7200.0, steps)
    scale = np.maximum(np.abs(fd).max(axis=0), 1e-30)
    worst = np.abs(phi - fd).max(axis=0) / scale
    assert np.all(worst < 1e-7), worst
    np.testing.assert_array_equal(phi[6:, 6:], np.eye(len(base.estimated)))
    np.testing.assert_array_equal(phi[6:, :6], 0.0)
    if "radius" in base.index:
        np.testing.assert_array_equal(phi[:6, base.index["radius"]], 0.0)


def test_centroid_model_with_the_radius_in_the_state():
    """CentroidTangentModel with R in the state: h uses the state's R, the Jacobian's size row
    has ∂Y2/∂R = 1/r (Eq. 5.4) and equals central differences (1e-7 relative, 1 mm steps);
    with R fixed the model is the 6-state one (same h, Jacobian padded with zeros)."""
    x = np.array([-9000.0, 300.0, -150.0, 1e-3, 0.0, 0.0, 1.01, 246.3, 5.1])
    u_ref = optical_direction(x[:3] + np.array([5.0, -3.0, 2.0]))
    m = CentroidTangentModel(u_ref, 244.8, radius_index=7, n=9)
    assert m.h(x)[2] == pytest.approx(246.3 / np.linalg.norm(x[:3]), rel=1e-15)
    J = m.jacobian(x)
    assert J.shape == (3, 9) and J[2, 7] == pytest.approx(1.0 / np.linalg.norm(x[:3]), rel=1e-15)
    fd = np.stack([(m.h(x + d) - m.h(x - d)) / 2e-3 for d in 1e-3 * np.eye(9)], axis=1)
    np.testing.assert_allclose(J, fd, rtol=1e-7, atol=1e-7 * np.abs(fd).max())
    six = CentroidTangentModel(u_ref, 246.3)
    np.testing.assert_array_equal(six.h(x[:6]), m.h(x))
    np.testing.assert_array_equal(six.jacobian(x[:6]), m.jacobian(x)[:, :6])


def _images(bennu, rng, n_images, dt, burn=None):
    """Truth arc of the body's own dynamics from the E2 start, an image every dt (60° camera),
    and, with ``burn`` = (Burn, executed acceleration), the executed burn and its ΔV reading."""
    from gnc_nodes.models.hill import ControlledHillDynamics
    from gnc_nodes.truth.propagator import propagate
    cam = CentroidCameraModel(WIDE_CAMERA, 1000.0, position_index=0, radius_index=None,
                              state_dim=6, radius_m=bennu.mean_radius_m)
    truth = ControlledHillDynamics(bennu.hill_dynamics)
    x, frames = X0.copy(), []
    for k in range(n_images):
        t0, t1 = k * dt, (k + 1) * dt
        burns, meas = [], []
        if burn is not None and k == 1:
            cmd, acc = burn
            burns = [cmd]
            x = propagate(truth, t0, x, t1, ThrustSchedule(None, [Burn(cmd.start_s, cmd.duration_s,
                                                                       acc)])).y1
            meas.append(Measurement(cmd.start_s + cmd.duration_s, DELTA_V,
                                    [*(acc * cmd.duration_s + 1e-4 * rng.standard_normal(3)),
                                     cmd.start_s, cmd.duration_s], 1e-4))
        else:
            x = bennu.hill_dynamics.propagate(x, t0, t1)
        z = cam.simulate(x, rng)
        obs = SimpleNamespace(time_s=t1, valid=True, sigma_theta=cam.sigma_theta(x),
                              direction=SimpleNamespace(x=z[0], y=z[1], z=z[2]),
                              apparent_size=z[3])
        meas += measurements_from_batch(CENTROID, SimpleNamespace(samples=[obs]))
        frames.append((t0, t1, burns, meas, x.copy()))
    return frames


def _fly(nav, frames):
    out = []
    for k, (t0, t1, burns, meas, _) in enumerate(frames):
        est = nav.process_measurements(k + 1, t0, t1, (np.zeros(3), burns), meas)
        out.append((est.x, est.P))
    return out


@pytest.mark.parametrize("filter_type", ["ekf", "ukf"])
def test_parameters_held_fixed_reproduce_the_six_state_filter(bennu, filter_type):
    """The 9-state filter with the parameters at their truth and a prior σ of 1e-9 of each
    nominal value gives the 6-state filter's [r, v] and covariance over 12 images 2 h apart
    with a measured burn (ΔV inserted at its end): [r, v] within 1e-6 of the 6-state 1σ and
    the (r, v) covariance within 1e-6 relative of its largest entry (measured: EKF 9e-10 and
    5e-12, UKF 3.1e-7 and 2e-10); the parameter σ stays at its prior to 1e-3 (the UKF's weighted sums carry
    variances of 1e-18 next to 1e3 m²: measured 1e-4). With no parameter listed the navigator
    publishes the six names only."""
    rng = np.random.default_rng(11)
    burn = (Burn(7200.0 + 600.0, 60.0, [1e-5, 2e-5, -1e-5]), np.array([1.02e-5, 2.03e-5, -0.99e-5]))
    frames = _images(bennu, rng, 12, 7200.0, burn)
    sigma0 = np.array([31.6, 1.0, 1.0, 1.41e-4, 2e-4, 2e-4])
    x_init = X0 + sigma0 * rng.standard_normal(6)
    common = dict(filter_type=filter_type, sensors=["centroid_camera", "dv_meter"],
                  accel_noise_psd=1e-13, initial_state=x_init.tolist(),
                  initial_sigma=sigma0.tolist())
    six = FrameNavigator(NavigatorConfig(**common), bennu)
    assert six.state_names == ["x", "y", "z", "vx", "vy", "vz"]
    nominal = [1.0, bennu.mean_radius_m, bennu.gm]
    nine = FrameNavigator(NavigatorConfig(**common, estimate_parameters=["mu", "c_srp", "radius"],
                                          initial_parameters=[nominal[2], nominal[0], nominal[1]],
                                          parameter_sigma=[1e-9 * nominal[2], 1e-9, 1e-9 * nominal[1]]),
                          bennu)
    assert nine.state_names == ["x", "y", "z", "vx", "vy", "vz", "c_srp", "radius", "mu"]
    for (x6, P6), (x9, P9) in zip(_fly(six, frames), _fly(nine, frames)):
        s6 = np.sqrt(np.diag(P6))
        assert np.all(np.abs(x9[:6] - x6) <= 1e-6 * s6), (x9[:6] - x6) / s6
        np.testing.assert_allclose(P9[:6, :6], P6, rtol=0, atol=1e-6 * np.abs(P6).max())
        np.testing.assert_allclose(np.sqrt(np.diag(P9)[6:]), 1e-9 * np.array(nominal), rtol=1e-3)
    assert nine.counts() == six.counts()


@pytest.mark.parametrize("filter_type", ["ekf", "ukf", "ehf", "uhf"])
def test_off_truth_parameters_are_estimated_inside_three_sigma(bennu, filter_type):
    """Three days of images every 2 h from the E2 start with a measured burn, the filter's
    C_SRP, R and μ started 2σ off the truth with σ ten times Tab. 6.4's (so the data, not the
    prior, must move them): every state error inside 3σ at every image (measured max
    |e|/σ 2.6, on r, v), and each parameter's σ lower at the end than at the start (measured
    final / prior σ: C_SRP 0.76, R 0.32, μ 0.47 for EKF and UKF; the H∞ variants, with
    their adaptive ρ, 0.76, 0.33, 0.47; the size R/r and the
    burn, whose metered ΔV fixes the range scale, separate R from the range; the drift between
    images sees μ and C_SRP)."""
    rng = np.random.default_rng(5)
    burn = (Burn(7200.0 + 600.0, 60.0, [3e-5, 5e-5, -2e-5]), np.array([3.05e-5, 4.9e-5, -2.03e-5]))
    frames = _images(bennu, rng, 36, 7200.0, burn)
    sigma0 = np.array([31.6, 1.0, 1.0, 1.41e-4, 2e-4, 2e-4])
    p_sigma = 10 * np.array([1e-2, 0.707, 0.0385 * bennu.gm])
    truth_p = np.array([1.0, bennu.mean_radius_m, bennu.gm])
    nav = FrameNavigator(NavigatorConfig(
        filter_type=filter_type, sensors=["centroid_camera", "dv_meter"], accel_noise_psd=1e-13,
        initial_state=(X0 + sigma0 * rng.standard_normal(6)).tolist(),
        initial_sigma=sigma0.tolist(), estimate_parameters=list(PARAMETER_NAMES),
        parameter_sigma=p_sigma.tolist(), initial_parameters=(truth_p + 2 * p_sigma).tolist()),
        bennu)
    for (x, P), frame in zip(_fly(nav, frames), frames):
        err = x - np.concatenate([frame[4], truth_p])
        assert np.all(np.abs(err) <= 3 * np.sqrt(np.diag(P))), err / np.sqrt(np.diag(P))
    assert np.all(np.sqrt(np.diag(P))[6:] < p_sigma)


def test_invalid_parameter_configurations_are_rejected(bennu):
    """Specific messages: unknown or repeated names, a sigma or start value missing, radius
    without the centroid camera, parameters in the body-fixed frame, c_srp without SRP."""
    base = dict(sensors=["centroid_camera"], initial_state=X0.tolist())
    cases = [
        (dict(estimate_parameters=["drag"], parameter_sigma=[1.0], initial_parameters=[1.0]),
         "expected distinct names from"),
        (dict(estimate_parameters=["mu", "mu"], parameter_sigma=[1, 1], initial_parameters=[5, 5]),
         "expected distinct names from"),
        (dict(estimate_parameters=["mu"], parameter_sigma=[], initial_parameters=[5.2]),
         "need one value per estimated parameter"),
        (dict(estimate_parameters=["mu"], parameter_sigma=[0.0], initial_parameters=[5.2]),
         "parameter_sigma must be > 0"),
        (dict(estimate_parameters=["radius"], parameter_sigma=[1.0], initial_parameters=[245.0],
              sensors=["dv_meter"]), "estimating radius needs the centroid kind"),
    ]
    for extra, message in cases:
        with pytest.raises(ValueError, match=message):
            FrameNavigator(NavigatorConfig(**{**base, **extra}), bennu)
    from gnc_nodes.models.body import make_body
    fixed = make_body("ellipsoid")
    with pytest.raises(ValueError, match="only with body.frame 'hill'"):
        FrameNavigator(NavigatorConfig(sensors=["lidar"], estimate_parameters=["mu"],
                                       parameter_sigma=[1.0], initial_parameters=[1.0]), fixed)
    no_srp = make_body("point_mass", gm_m3_s2=5.2, semi_axes_m=(246.0,) * 3,
                       spin_period_s=15444.0, frame="hill", orbit="bennu")
    with pytest.raises(ValueError, match="no SRP term"):
        FrameNavigator(NavigatorConfig(**base, estimate_parameters=["c_srp"],
                                       parameter_sigma=[0.01], initial_parameters=[1.0]), no_srp)
    with pytest.raises(ValueError, match="unknown parameter"):
        HillParameterDynamics(bennu.hill_dynamics.orbit, [], 1.0, estimated=["radius_m"])


def test_scenario_rejects_invalid_parameter_settings():
    """bennu_hover estimates all three with the Tab. 6.4 prior, start values drawn from it with
    the seed (reproducibly, within 5σ of the truth); invalid combinations are rejected at load
    with their path and a specific message."""
    from conftest import SCENARIOS
    from gnc_nodes.scenario import ScenarioError, expand, load_scenario
    shape_path("bennu_1474.obj")
    path = SCENARIOS / "bennu_hover.yaml"
    s, base = load_scenario(path)
    assert s.nodes.nav_filter.estimate_parameters == ["c_srp", "radius", "mu"]
    a, b = expand(s, base), expand(s, base)
    pa = a.node_params["nav_filter"]
    assert pa["initial_parameters"] == b.node_params["nav_filter"]["initial_parameters"]
    truth = a.info["parameter_truth"]
    assert truth == {"c_srp": 1.0, "radius": pytest.approx(244.8247, abs=1e-3), "mu": 5.2}
    z = (np.array(pa["initial_parameters"]) - [truth[p] for p in pa["estimate_parameters"]]) \
        / np.array(pa["parameter_sigma"])
    assert np.all(np.abs(z) < 5) and np.all(z != 0)
    cases = [
        (["nav_filter.parameter_sigma=[0.01]"], "nodes.nav_filter", "3 estimated parameters"),
        (["nav_filter.estimate_parameters=[mu, mu]", "nav_filter.parameter_sigma=[1, 1]"],
         "nodes.nav_filter", "lists a parameter twice"),
        (["nav_filter.estimate_parameters=[drag]", "nav_filter.parameter_sigma=[1]"],
         "nodes.nav_filter.estimate_parameters.0", "'c_srp', 'radius' or 'mu'"),
        (["nav_filter.parameter_sigma=[0.01, -1, 0.2]"], "nodes.nav_filter.parameter_sigma.1",
         "greater than 0"),
        (["nav_filter.initial_parameters=[1.0]"], "nodes.nav_filter", "or [] to draw them"),
        (["body.srp_accel_1au_m_s2=0"], "nodes.nav_filter.estimate_parameters",
         "set body.srp_accel_1au_m_s2 > 0"),
        (["nav_filter.sensors=[dv_meter]"], "nodes.nav_filter.estimate_parameters",
         "add centroid_camera to sensors"),
    ]
    for overrides, where, message in cases:
        with pytest.raises(ScenarioError) as exc:
            load_scenario(path, overrides)
        assert any(p.startswith(where) and message in p for p in exc.value.problems), \
            exc.value.problems


def test_point_mass_filter_body(bennu):
    """nav_filter gravity_model "point_mass" (Takahashi §6.2.1: the filter flies μ/r², the
    truth the harmonics): the filter's dynamics keep the solar tide and SRP objects and replace
    the 4×4 harmonic field by one point mass of the body's μ (exact); at the E2 start (10 km)
    the two accelerations differ by the field's non-central part only, < 1e-4 of μ/r²
    (measured 7.1e-5, the degree-2 terms ∝ (R/r)²; 2.6e-3 at 2 km); over 12 images the point-mass navigator stays within
    its own 3σ of the truth (the harmonics are below its process noise at 10 km); the gravity
    model is refused in the body-fixed frame and an unknown name anywhere."""
    from gnc_nodes.estimation.parameter_state import with_point_mass_gravity
    from gnc_nodes.models.harmonics import BodyFixedGravity
    from gnc_nodes.models.hill import PointMassGravity
    pm = with_point_mass_gravity(bennu.hill_dynamics, bennu.gm)
    grav = [t for t in pm.terms if isinstance(t, (PointMassGravity, BodyFixedGravity))]
    assert len(grav) == 1 and isinstance(grav[0], PointMassGravity) and grav[0].mu == bennu.gm
    rest = [t for t in bennu.hill_dynamics.terms if not isinstance(t, BodyFixedGravity)]
    assert list(pm.terms[1:]) == rest
    x = X0[None, :].copy()
    d = np.linalg.norm(pm.acceleration(0.0, x)[0] - bennu.hill_dynamics.acceleration(0.0, x)[0])
    assert d < 1e-4 * bennu.gm / np.linalg.norm(X0[:3]) ** 2
    rng = np.random.default_rng(5)
    frames = _images(bennu, rng, 12, 7200.0)
    sigma0 = np.array([31.6, 1.0, 1.0, 1.41e-4, 2e-4, 2e-4])
    nav = FrameNavigator(NavigatorConfig(filter_type="ekf", sensors=["centroid_camera"],
                                         accel_noise_psd=1e-13, gravity_model="point_mass",
                                         initial_state=(X0 + sigma0 * rng.standard_normal(6)).tolist(),
                                         initial_sigma=sigma0.tolist()), bennu)
    for (x_est, P), (_, _, _, _, x_true) in zip(_fly(nav, frames), frames):
        assert np.all(np.abs(x_est - x_true) <= 3 * np.sqrt(np.diag(P)))
    with pytest.raises(ValueError, match="gravity_model 'pointmass'"):
        FrameNavigator(NavigatorConfig(sensors=["centroid_camera"], gravity_model="pointmass"), bennu)
