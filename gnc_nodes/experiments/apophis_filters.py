"""Vetrisano (2016) Table 12: single spacecraft near Apophis, UKF vs EHF vs UHF (and EKF), 1 day.

Reference notes ``vetrisano_2016_filters_formation_ablation.md`` §2.10 ("Apophis single s/c"
and "UHF vs UKF" rows), §2.13 (Table 12), §7 item 18. Pure numpy/scipy; no ROS.

Truth (per run, seeded): the Hill-frame dynamics of :func:`gnc_nodes.models.hill.apophis_dynamics`
(point mass + C20/C22 on the spinning body + solar tide + SRP at the Ch. 3.12 spacecraft's
2.19e-7 m/s² at 1 AU, asteroid at perihelion at t = 0) plus, piecewise constant over each
measurement interval, the two random accelerations of §3.12: SRP uncertainty "20 % ...
introduced as random noise" (read: the SRP acceleration scaled by 1 + 0.2 ξ, ξ ~ N(0, 1)
drawn per interval) and a_w ~ N(0, (1e-9 m/s²)²) per axis. Measurements every
``measurement_interval_s`` (not stated for Ch. 3.12; 10 min as in Ch. 4, notes §3.7 "Rates"):
[LIDAR range to the surface point along the visible-feature centroid direction, centroid
azimuth, elevation] from :class:`gnc_nodes.models.feature_camera.CentroidLidarSensor` with
white noise and constant biases.

Filters: :mod:`gnc_nodes.estimation.filters` on the same dynamics without the random
accelerations, measurement model :class:`gnc_nodes.models.feature_camera.RangeAnglesModel`
(angles to the centre of mass, range to the surface along that line), R = diag(σ²) of the
nominal sensor noise, Q = 1e-24 I in km units per step (notes §2.10, formation row; "not
stated" for Ch. 3.12) = 1e-18 m², m²/s². The same truth and measurements feed every filter
of a run (common random numbers).

Readings that the thesis leaves open (each a field of :class:`Scenario`, so they can be varied):

* initial state: the thesis's own Ch. 3.12.3 state [0.4932, −5.1123, −1.3581] km, zero
  velocity ("arbitrarily set in order to avoid the spacecraft impacting onto the asteroid
  during filtering process of 1 day"), is the default. Table 13's SC1 (the Ch. 4 formation,
  requested in the brief) is ``initial_state="sc1"``; free-falling from 0.92 km it hits the
  ellipsoid after ≈ 6.5 h (test_hill free-drift test), so a 1-day run there ends at impact;
* initial guess error: per component, σ = 20 % of the nominal position component and
  1e-5 km/s per velocity component; P0 = diag(σ²); x̂0 = x0 + N(0, P0) per run;
* "dispersion of the initial states ... 50 % of the initial guess": the true initial state is
  the nominal one plus N(0, (0.5 σ)²) per run (``truth_dispersion_fraction``);
* biases: constant, +1 m on range and +0.5e-3 rad on both angles (Ch. 3.12.3);
* UHF/EHF: α∞ = 35, ρ_k = λ_min(info)/α∞ ("scaling parameter ρ = 35", notes §2.9); a fixed ρ
  is ``rho=``;
* RMS error of one run: sqrt of the mean over all posterior epochs (t = 0 included) of the
  squared position / velocity error norm; the table gives the mean over runs.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from gnc_nodes.estimation.filters import EHF, EKF, UHF, UKF
from gnc_nodes.experiments.parallel import imap_cases, resolve_jobs
from gnc_nodes.models.feature_camera import (TABLE12_ERRORS, CentroidLidarSensor, RangeAnglesModel,
                                             SensorErrors, apophis_ellipsoid)
from gnc_nodes.models.hill import (APOPHIS, AU_M, ConstantAcceleration, apophis_dynamics,
                                   body_rotation, spacecraft_srp_acceleration_1au)

__all__ = ["THESIS_TABLE12", "INITIAL_STATES_M", "MISMATCHED_TRUTH_ERRORS", "Scenario",
           "run_single", "run_monte_carlo", "format_table", "main"]

#: Table 12 (notes §2.13): RMS position [m], RMS velocity [mm/s], mean CPU per run [s] (MATLAB).
THESIS_TABLE12 = {"ukf": (23.49, 1.78, 362.0), "ehf": (18.62, 0.99, 302.0),
                  "uhf": (18.30, 0.83, 380.0)}

#: Initial Hill-frame states [m, m/s]: Ch. 3.12.3 text, and Table 13 SC1 (velocities 1e-9 km/s).
INITIAL_STATES_M = {
    "ch3.12": np.array([493.2, -5112.3, -1358.1, 0.0, 0.0, 0.0]),
    "sc1": np.array([32.3, -500.0, -774.0, 0.193e-6, -4.480e-6, -7.837e-6]),
}

#: Truth sensor errors of the "UHF vs UKF" row of notes §2.10 (Ch. 4.3): range 50 m with 10 m
#: bias, angles 2.6e-3 deg with 1e-3 deg bias, while R stays nominal (10 m, 2.6e-3 deg).
MISMATCHED_TRUTH_ERRORS = SensorErrors(50.0, 10.0, np.deg2rad(2.6e-3), np.deg2rad(1e-3))
MISMATCHED_FILTER_ERRORS = SensorErrors(10.0, 0.0, np.deg2rad(2.6e-3), 0.0)

_ESTIMATORS = {"ekf": EKF, "ukf": UKF, "ehf": EHF, "uhf": UHF}


@dataclass(frozen=True)
class Scenario:
    """Every setting of the Monte Carlo (SI units); see the module docstring for the readings."""

    initial_state: str = "ch3.12"
    duration_s: float = 86400.0
    measurement_interval_s: float = 600.0
    position_error_fraction: float = 0.2
    velocity_error_m_s: float = 1e-2
    truth_dispersion_fraction: float = 0.5
    truth_errors: SensorErrors = TABLE12_ERRORS
    filter_errors: SensorErrors = TABLE12_ERRORS
    process_noise_km: float = 1e-24
    srp_noise_fraction: float = 0.2
    accel_noise_m_s2: float = 1e-9
    feature_count: int = 1000
    mean_anomaly_at_epoch_rad: float = 0.0
    estimators: tuple = ("ukf", "ehf", "uhf", "ekf")
    alpha_inf: float = 35.0
    rho: float | None = None

    def initial_sigma(self):
        """(6,) 1σ of the initial guess error [m, m/s]."""
        x0 = INITIAL_STATES_M[self.initial_state]
        return np.concatenate([self.position_error_fraction * np.abs(x0[:3]),
                               np.full(3, self.velocity_error_m_s)])

    def process_noise(self):
        """Q (6, 6) per step in m², m²/s² (the km-unit value × 1e6)."""
        return np.eye(6) * self.process_noise_km * 1e6


def _make_estimator(name, x0, P0, scenario):
    cls = _ESTIMATORS[name]
    if name in ("ehf", "uhf"):
        return cls(x0, P0, alpha_inf=scenario.alpha_inf, rho=scenario.rho)
    return cls(x0, P0)


def _simulate_truth(scenario, rng):
    """True states (K, 6) at the measurement epochs, the epochs (K,), measurements (K, 3), impact flag."""
    ellipsoid = apophis_ellipsoid()
    dynamics = apophis_dynamics(scenario.mean_anomaly_at_epoch_rad)
    sensor = CentroidLidarSensor(ellipsoid, APOPHIS.spin_rate_rad_s, scenario.truth_errors,
                                 feature_count=scenario.feature_count, rng=rng)
    sigma0 = scenario.initial_sigma()
    x = INITIAL_STATES_M[scenario.initial_state] + scenario.truth_dispersion_fraction * sigma0 \
        * rng.standard_normal(6)
    n_steps = int(round(scenario.duration_s / scenario.measurement_interval_s))
    times = np.arange(n_steps + 1) * scenario.measurement_interval_s
    srp_1au = spacecraft_srp_acceleration_1au()
    states, measurements = [], []
    impacted = False
    for k, t in enumerate(times):
        r_body = body_rotation(APOPHIS.spin_rate_rad_s, t).T @ x[:3]
        if ellipsoid.shape_function(r_body) <= 0.0:
            impacted = True
            break
        states.append(x.copy())
        measurements.append(sensor.measure(t, x[:3], rng))
        if k == n_steps:
            break
        orbit = dynamics.orbit.state(t)
        noise = scenario.accel_noise_m_s2 * rng.standard_normal(3)
        noise[0] += scenario.srp_noise_fraction * rng.standard_normal() * srp_1au \
            * (AU_M / orbit.radius_m) ** 2
        x = dynamics.with_terms(ConstantAcceleration(noise)).propagate(x, t, times[k + 1])
    k_done = len(states)
    return np.array(states), times[:k_done], np.array(measurements), impacted


def run_single(scenario, seed, run_index):
    """One Monte Carlo run: returns {estimator: (rms position m, rms velocity m/s, cpu s)} and flags."""
    rng = np.random.default_rng([int(seed), int(run_index)])
    truth, times, measurements, impacted = _simulate_truth(scenario, rng)
    sigma0 = scenario.initial_sigma()
    x0_hat = truth[0] + sigma0 * rng.standard_normal(6)
    P0 = np.diag(sigma0**2)
    Q = scenario.process_noise()
    R = scenario.filter_errors.nominal_covariance()
    dynamics = apophis_dynamics(scenario.mean_anomaly_at_epoch_rad)
    ellipsoid = apophis_ellipsoid()
    results = {}
    for name in scenario.estimators:
        cpu0 = time.process_time()
        est = _make_estimator(name, x0_hat, P0, scenario)
        err = np.empty((len(times), 6))
        for k, t in enumerate(times):
            if k > 0:
                est.predict(dynamics, times[k - 1], t, Q)
            est.update(measurements[k], RangeAnglesModel(ellipsoid, APOPHIS.spin_rate_rad_s, t), R)
            err[k] = est.x - truth[k]
        cpu = time.process_time() - cpu0
        rms_pos = float(np.sqrt(np.mean(np.sum(err[:, :3]**2, axis=1))))
        rms_vel = float(np.sqrt(np.mean(np.sum(err[:, 3:]**2, axis=1))))
        results[name] = (rms_pos, rms_vel, cpu)
    return {"filters": results, "impacted": impacted, "end_time_s": float(times[-1])}


def _run_star(args):
    return run_single(*args)


def run_monte_carlo(scenario=Scenario(), runs=100, seed=0, jobs=None):
    """N runs in parallel (multiprocessing, ``jobs`` processes, default all cores).

    Returns a dict: runs, seed, impacted_runs, scenario (as a dict), and per estimator
    rms_position_m / rms_velocity_mm_s (mean over runs), their standard deviations, cpu_s
    (mean per run), the per-run values (``per_run``), and the thesis values with our/thesis
    ratios where Table 12 has the estimator.
    """
    tasks = [(scenario, seed, i) for i in range(int(runs))]
    outcomes = list(imap_cases(_run_star, tasks, resolve_jobs(jobs, len(tasks))))
    summary = {"runs": int(runs), "seed": int(seed),
               "impacted_runs": int(sum(o["impacted"] for o in outcomes)),
               "min_end_time_s": min(o["end_time_s"] for o in outcomes),
               "scenario": asdict(scenario), "estimators": {}}
    for name in scenario.estimators:
        per_run = np.array([o["filters"][name] for o in outcomes])
        entry = {"rms_position_m": float(per_run[:, 0].mean()),
                 "rms_velocity_mm_s": float(per_run[:, 1].mean() * 1e3),
                 "std_position_m": float(per_run[:, 0].std(ddof=1)) if runs > 1 else 0.0,
                 "std_velocity_mm_s": float(per_run[:, 1].std(ddof=1) * 1e3) if runs > 1 else 0.0,
                 "cpu_s": float(per_run[:, 2].mean()),
                 "per_run": per_run.tolist()}
        if name in THESIS_TABLE12:
            pos, vel, cpu = THESIS_TABLE12[name]
            entry.update(thesis_position_m=pos, thesis_velocity_mm_s=vel, thesis_cpu_s=cpu,
                         ratio_position=entry["rms_position_m"] / pos,
                         ratio_velocity=entry["rms_velocity_mm_s"] / vel)
        summary["estimators"][name] = entry
    return summary


def format_table(summary):
    """Text table of a :func:`run_monte_carlo` result, next to Table 12."""
    lines = [f"Apophis single s/c, {summary['runs']} runs, seed {summary['seed']}, "
             f"initial state {summary['scenario']['initial_state']}, "
             f"impacted runs {summary['impacted_runs']}",
             f"{'filter':6} {'RMS pos [m]':>12} {'thesis':>7} {'ratio':>6}   "
             f"{'RMS vel [mm/s]':>14} {'thesis':>7} {'ratio':>6}   {'CPU/run [s]':>11}"]
    for name, e in summary["estimators"].items():
        if "thesis_position_m" in e:
            tp = f"{e['thesis_position_m']:7.2f} {e['ratio_position']:6.2f}"
            tv = f"{e['thesis_velocity_mm_s']:7.2f} {e['ratio_velocity']:6.2f}"
        else:
            tp = tv = f"{'-':>7} {'-':>6}"
        lines.append(f"{name:6} {e['rms_position_m']:12.2f} {tp}   {e['rms_velocity_mm_s']:14.3f} {tv}   "
                     f"{e['cpu_s']:11.2f}")
    return "\n".join(lines)


def main(argv=None):
    """CLI: ``gnc reproduce apophis-filters [--runs N] [--seed S] [--jobs J] ...``.

    Prints the table of :func:`run_monte_carlo` (whose dict holds the numbers); returns the
    exit code 0.
    """
    parser = argparse.ArgumentParser(prog="gnc reproduce apophis-filters",
                                     description="Vetrisano (2016) Table 12 Monte Carlo (Apophis, 1 day)")
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=None, help="processes (default: all cores)")
    parser.add_argument("--initial-state", choices=sorted(INITIAL_STATES_M), default="ch3.12")
    parser.add_argument("--noise", choices=("table12", "mismatched"), default="table12",
                        help="truth/R sensor errors: Ch. 3.12.3 values, or the Ch. 4.3 mismatched R")
    parser.add_argument("--alpha-inf", type=float, default=35.0)
    parser.add_argument("--rho", type=float, default=None, help="fixed H-infinity rho instead of alpha_inf")
    parser.add_argument("--estimators", default="ukf,ehf,uhf,ekf")
    parser.add_argument("--interval", type=float, default=600.0, help="measurement interval [s]")
    args = parser.parse_args(argv)
    scenario = Scenario(initial_state=args.initial_state, alpha_inf=args.alpha_inf, rho=args.rho,
                        measurement_interval_s=args.interval,
                        estimators=tuple(s.strip().lower() for s in args.estimators.split(",") if s.strip()))
    if args.noise == "mismatched":
        scenario = replace(scenario, truth_errors=MISMATCHED_TRUTH_ERRORS,
                           filter_errors=MISMATCHED_FILTER_ERRORS)
    unknown = [e for e in scenario.estimators if e not in _ESTIMATORS]
    if unknown:
        parser.error(f"unknown estimator(s) {unknown}; choose from {sorted(_ESTIMATORS)}")
    summary = run_monte_carlo(scenario, args.runs, args.seed, args.jobs)
    print(format_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
