"""Tests of the 13-element state X = [r, v, C_SRP, R, μ, ΔV, τ] (Takahashi 2022 Eq. 5.17).

Notes ``takahashi_2022_autonomous_exploration.md`` §3.1-§3.2, §2.2 (ΔV as an a priori state
element, App. D), §1.5 (TCO relative dynamics). Each check states its tolerance.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from gnc_nodes.estimation import EKF, snc_q
from gnc_nodes.estimation.parameter_state import (CSRP_INDEX, RADIUS_INDEX, SLOTS,
                                                  STATE_DIM, EstimatedPointMass,
                                                  ParameterStateDynamics, insert_maneuver,
                                                  null_maneuver_prior, pack_state, process_noise)
from gnc_nodes.models.centroid_camera import NARROW_CAMERA, CentroidCameraModel
from gnc_nodes.models.dv_meter import GATES_TCO, TCO_DV_METER, execute_burn
from gnc_nodes.models.hill import ConstantAcceleration, SolarTide
from gnc_nodes.models.small_bodies import MU_SUN_IAU_M3S2, TCO_2006_RH120

BODY = TCO_2006_RH120
SRP_1AU = BODY.spacecraft.cannonball_accel_1au_m_s2


def tco_dynamics(extra=()):
    return ParameterStateDynamics(BODY.orbit(), SRP_1AU, (SolarTide(MU_SUN_IAU_M3S2), *extra))


def fd_stm(dyn, x, t0, t1, steps):
    cols = []
    for j, h in enumerate(steps):
        d = np.zeros(STATE_DIM)
        d[j] = h
        cols.append((dyn.propagate(x + d, t0, t1) - dyn.propagate(x - d, t0, t1)) / (2 * h))
    return np.stack(cols, axis=1)


# Central-difference steps: 1 mm, 1 µm/s, 1e-4 in C_SRP, 1 mm in R, μ/10, 1 µm/s, 1 s.
STEPS = np.array([1e-3] * 3 + [1e-6] * 3 + [1e-4, 1e-3, 1e-6] + [1e-6] * 3 + [1.0])


@pytest.mark.parametrize("tau", [3600.0, -1e12], ids=["burn-inside", "coast"])
def test_stm_matches_finite_differences(tau):
    """Full 13×13 Φ (incl. ∂/∂C_SRP, ∂/∂μ, the ΔV/τ jump) vs central differences over 2 h at
    100 m, where μ acts most: every column agrees to 1e-7 of its largest entry (measured ~1e-9;
    the central-difference truncation and DOP853 at rtol 1e-10 set the floor)."""
    dyn = tco_dynamics()
    x = pack_state([-100.0, 3.0, -2.0], [-1e-2, 2e-4, 1e-4], 1.02, 2.4, 3 * BODY.mu_m3s2,
                   [3e-3, -2e-3, 1e-3], tau)
    x1, phi = dyn.propagate_stm(x, 0.0, 7200.0)
    np.testing.assert_allclose(x1, dyn.propagate(x, 0.0, 7200.0), rtol=0, atol=1e-9)
    fd = fd_stm(dyn, x, 0.0, 7200.0, STEPS)
    scale = np.maximum(np.abs(fd).max(axis=0), 1e-30)
    assert np.all(np.abs(phi - fd).max(axis=0) / scale < 1e-7)
    # Structure: parameters and slot constant; R has no dynamics (only the camera sees it).
    np.testing.assert_array_equal(phi[6:, 6:], np.eye(STATE_DIM - 6))
    np.testing.assert_array_equal(phi[:, RADIUS_INDEX], np.eye(STATE_DIM)[:, RADIUS_INDEX])
    assert abs(phi[3, CSRP_INDEX] - SRP_1AU * 7200.0) < 1e-3 * SRP_1AU * 7200.0
    if tau > 0:
        # Burn at 1 h of a 2-h arc: ∂v/∂ΔV ≈ I, ∂r/∂ΔV ≈ (1 h) I, ∂r/∂τ ≈ −ΔV.
        np.testing.assert_allclose(phi[3:6, SLOTS.delta_v], np.eye(3), atol=2e-3)
        np.testing.assert_allclose(phi[0:3, SLOTS.delta_v], 3600.0 * np.eye(3), atol=5.0)
        np.testing.assert_allclose(phi[0:3, SLOTS.burn_time_index], -x[SLOTS.delta_v], atol=1e-5)


def test_point_mass_mu_partial_and_negative_mu():
    """∂a/∂μ = a/μ, any sign of μ (an estimate may cross zero); Hessian vs differences (1e-8)."""
    r = np.array([[120.0, -40.0, 30.0]])
    for mu in (8.7e-6, -3.0e-5):
        term = EstimatedPointMass(mu)
        a = term.acceleration(0.0, r, None, None)
        np.testing.assert_allclose(term.mu_partial(0.0, r, None, None) * mu, a, rtol=1e-14)
        jac, jv = term.partials(0.0, r, None, None)
        assert jv is None
        fd = np.zeros((3, 3))
        for j in range(3):
            d = np.zeros((1, 3))
            d[0, j] = 1e-3
            fd[:, j] = ((term.acceleration(0.0, r + d, None, None)
                         - term.acceleration(0.0, r - d, None, None)) / 2e-3)[0]
        np.testing.assert_allclose(jac[0], fd, rtol=1e-8, atol=1e-8 * np.abs(fd).max())


def test_process_noise_and_insertion():
    """Q is the piecewise-constant SNC on (r, v) only; insertion replaces the slot, no cross terms."""
    q = process_noise(7200.0, 1e-8)
    np.testing.assert_array_equal(q[:6, :6], snc_q(7200.0, 1e-8))
    assert not q[6:].any() and not q[:, 6:].any()
    P = np.full((STATE_DIM, STATE_DIM), 0.5) + np.eye(STATE_DIM)
    x = np.arange(STATE_DIM, dtype=float)
    px, pP = null_maneuver_prior(-10.0)
    x2, P2 = insert_maneuver(x, P, px, pP)
    np.testing.assert_array_equal(x2[9:], px)
    np.testing.assert_array_equal(P2[9:, 9:], pP)
    assert not P2[9:, :9].any() and not P2[:9, 9:].any()
    np.testing.assert_array_equal(P2[:9, :9], P[:9, :9])
    np.testing.assert_array_equal(x, np.arange(STATE_DIM))      # inputs not modified


def _simulate_arc(rng, dyn, model, x_hat0, P0, sigma_snc, dt, n_steps, burn_step, dv_cmd):
    """One EKF run on truth = filter dynamics + piecewise-constant white acceleration (the SNC
    model of Q) and a Gates-perturbed burn measured by the TCO ΔV meter. Returns NEES per image."""
    x_true = rng.multivariate_normal(x_hat0, P0)
    ekf = EKF(x_hat0, P0)
    nees = []
    for k in range(n_steps):
        t0, t1 = k * dt, (k + 1) * dt
        if k == burn_step:
            tau_cmd = t0 + 0.5 * dt
            dv_exec, tau_exec = execute_burn(dv_cmd, tau_cmd, GATES_TCO, rng)
            x_true[SLOTS.delta_v], x_true[SLOTS.burn_time_index] = dv_exec, tau_exec
            reading = TCO_DV_METER.measure(dv_exec, tau_exec, rng)
            ekf.x, ekf.P = insert_maneuver(ekf.x, ekf.P, *reading.prior())
        u = ConstantAcceleration(sigma_snc * rng.standard_normal(3))
        truth_dyn = ParameterStateDynamics(dyn.orbit, dyn.srp_accel_1au, dyn.fixed_terms + (u,))
        x_true = truth_dyn.propagate(x_true, t0, t1)
        ekf.predict(dyn, t0, t1, process_noise(dt, sigma_snc))
        z = model.simulate(x_true, rng)
        ekf.update(z, model, model.noise_covariance(ekf.x))
        nees.append(ekf.nees(x_true))
    return np.array(nees)


def test_ekf_consistent_on_short_tco_arc():
    """Monte Carlo NEES of the 13-state EKF over one day at 1 km (TCO, 6° camera, burn at 11 h).

    N = 20 runs, 12 images 2 h apart; the truth is the filter dynamics driven by piecewise-
    constant white acceleration σ = 1e-8 m/s² (so Q is the right model). The run-averaged NEES
    at every image must lie inside the two-sided 99 % χ²(13 N)/N interval, and its grand mean
    inside the 99 % interval of χ²(13 N 12)/(N 12). Prior: Tab. 6.8 except σ_R = 5 % (the 50 %
    of Tab. 6.8 makes Y2 = R/r strongly nonlinear for a 20-run NEES check).
    """
    rng = np.random.default_rng(20221)
    dyn = tco_dynamics()
    model = CentroidCameraModel(NARROW_CAMERA)
    mu, radius = BODY.mu_m3s2, BODY.mean_radius_m
    slot_x, slot_P = null_maneuver_prior(-3600.0)
    x_hat0 = pack_state([-1000.0, 0, 0], [-1e-2, 0, 0], 1.0, radius, mu, slot_x[:3], slot_x[3])
    sig = np.array([31.0, 1.0, 1.0, 1.4e-4, 2e-4, 2e-4, 0.01, 0.05 * radius, 5 * mu])
    P0 = np.zeros((STATE_DIM, STATE_DIM))
    P0[:9, :9] = np.diag(sig**2)
    P0[9:, 9:] = slot_P
    n_runs, n_steps, dt = 20, 12, 7200.0
    nees = np.array([_simulate_arc(rng, dyn, model, x_hat0, P0, 1e-8, dt, n_steps, 5,
                                   np.array([1.1e-2, 3e-4, -2e-4])) for _ in range(n_runs)])
    mean = nees.mean(axis=0)
    lo, hi = chi2.ppf([0.005, 0.995], STATE_DIM * n_runs) / n_runs
    assert np.all((mean > lo) & (mean < hi)), (mean, lo, hi)
    dof = STATE_DIM * n_runs * n_steps
    glo, ghi = chi2.ppf([0.005, 0.995], dof) / (n_runs * n_steps)
    assert glo < mean.mean() < ghi
