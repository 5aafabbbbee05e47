#!/usr/bin/env python3
"""Benchmark of the estimators: cost of one predict + update against filterpy's own filters.

Usage: python bench/bench_estimators.py [--steps 200] [--repeat 5] [--alpha 1e-3]
Two problems, the same for every filter: 3-D constant-velocity motion (6 states) and the
same augmented with 4 constant parameters and 3 Gauss–Markov accelerations (13 states),
both with an exact analytic STM, observed by range + azimuth + elevation from the origin
(nonlinear, angles wrapped). Prints µs per predict+update (best of ``repeat`` runs of
``steps`` steps) for EKF, EHF, SRIF (ratio to filterpy ExtendedKalmanFilter) and UKF, UHF
(ratio to filterpy UnscentedKalmanFilter with MerweScaledSigmaPoints, same alpha, beta,
kappa), and whether filterpy's UKF survives the thesis tuning alpha = 1e-3. Not a test.
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from filterpy.kalman import ExtendedKalmanFilter, MerweScaledSigmaPoints, UnscentedKalmanFilter  # noqa: E402

from gnc_nodes.estimation import (AugmentedDynamics, LinearDynamics, MeasurementBase,  # noqa: E402
                                  augmented_q, make_estimator, snc_q)


class RangeAzEl(MeasurementBase):
    """Range [m], azimuth, elevation [rad] of x[:3] from the origin."""
    m = 3

    def h_many(self, X):
        d = np.asarray(X, float)[..., :3]
        r = np.linalg.norm(d, axis=-1)
        return np.stack([r, np.arctan2(d[..., 1], d[..., 0]), np.arcsin(d[..., 2] / r)], axis=-1)

    def h(self, x):
        return self.h_many(np.asarray(x, float)[None])[0]

    def jacobian(self, x):
        d = np.asarray(x, float)[:3]
        r2 = d @ d
        rho2 = d[0] ** 2 + d[1] ** 2
        rho = np.sqrt(rho2)
        J = np.zeros((3, len(x)))
        J[0, :3] = d / np.sqrt(r2)
        J[1, :3] = [-d[1] / rho2, d[0] / rho2, 0.0]
        J[2, :3] = [-d[0] * d[2] / (r2 * rho), -d[1] * d[2] / (r2 * rho), rho / r2]
        return J

    def residual(self, z, z_hat):
        e = np.asarray(z, float) - np.asarray(z_hat, float)
        e[..., 1:] = (e[..., 1:] + np.pi) % (2.0 * np.pi) - np.pi
        return e


def cv_transition(dt):
    F = np.eye(6)
    F[:3, 3:] = dt * np.eye(3)
    return F


def make_problem(n_states, dt):
    """(dynamics, x0, P0, Q) for the 6- or 13-state problem."""
    cv = LinearDynamics(cv_transition)
    x0 = np.array([800.0, 500.0, 300.0, 0.05, -0.3, 0.1])
    p0 = [30.0 ** 2] * 3 + [0.02 ** 2] * 3
    Q = snc_q(dt, 1e-6)
    if n_states == 6:
        return cv, x0, np.diag(p0), Q
    dyn = AugmentedDynamics(cv, n_constants=4, markov_tau=[3600.0] * 3, acceleration_axes=([0, 1, 2], [3, 4, 5]))
    x0 = np.concatenate([x0, [1.0, 0.0, 0.0, 0.0], np.zeros(3)])
    P0 = np.diag(p0 + [1.0] * 4 + [1e-10] * 3)
    return dyn, x0, P0, augmented_q(dyn, dt, Q, [1e-5] * 3)


def measurements(dyn, x0, steps, dt, R, seed=0):
    rng = np.random.default_rng(seed)
    meas, x, zs = RangeAzEl(), x0.copy(), []
    for k in range(steps):
        x = dyn.propagate(x, k * dt, (k + 1) * dt)
        zs.append(meas.h(x) + np.sqrt(np.diag(R)) * rng.standard_normal(3))
    return zs


def time_ours(name, problem, zs, dt, R, repeat, **options):
    dyn, x0, P0, Q = problem
    meas, best = RangeAzEl(), np.inf
    for _ in range(repeat):
        f = make_estimator(name, x0, P0, **options)
        t = time.perf_counter()
        for k, z in enumerate(zs):
            f.predict(dyn, k * dt, (k + 1) * dt, Q)
            f.update(z, meas, R)
        best = min(best, (time.perf_counter() - t) / len(zs))
    return best


def time_filterpy_ekf(problem, zs, dt, R, repeat):
    dyn, x0, P0, Q = problem
    meas, best = RangeAzEl(), np.inf
    for _ in range(repeat):
        f = ExtendedKalmanFilter(len(x0), 3)
        f.x, f.P, f.Q = x0.copy(), P0.copy(), Q
        t = time.perf_counter()
        for k, z in enumerate(zs):
            f.F = dyn.propagate_stm(f.x, k * dt, (k + 1) * dt)[1]     # filterpy predicts x = F x
            f.predict()
            f.update(z, meas.jacobian, meas.h, R=R, residual=meas.residual)
        best = min(best, (time.perf_counter() - t) / len(zs))
    return best


def time_filterpy_ukf(problem, zs, dt, R, repeat, alpha, beta, kappa):
    """Best time per step, or (None, reason) when filterpy's UKF breaks down."""
    dyn, x0, P0, Q = problem
    n, meas, best = len(x0), RangeAzEl(), np.inf
    for _ in range(repeat):
        points = MerweScaledSigmaPoints(n, alpha, beta, kappa, subtract=np.subtract)
        f = UnscentedKalmanFilter(n, 3, dt, meas.h, lambda x, step: dyn.propagate(x, 0.0, step), points,
                                  residual_z=meas.residual)
        f.x, f.P, f.Q, f.R = x0.copy(), P0.copy(), Q, R
        t = time.perf_counter()
        try:
            for z in zs:
                f.predict()
                f.update(z)
        except np.linalg.LinAlgError as exc:
            return None, f"LinAlgError ({exc})"
        if not np.all(np.isfinite(f.P)) or np.linalg.eigvalsh(0.5 * (f.P + f.P.T))[0] <= 0.0:
            return None, "P lost positive-definiteness"
        best = min(best, (time.perf_counter() - t) / len(zs))
    return best, "ok"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--alpha", type=float, default=1e-3, help="UT alpha (thesis: 1e-3)")
    args = ap.parse_args()
    dt, beta = 60.0, 2.0
    R = np.diag([1.0, 1e-3 ** 2, 1e-3 ** 2])
    print(f"{'states':>6s} {'filter':>6s} {'us/step':>9s} {'filterpy us':>12s} {'ratio':>7s}  reference")
    for n_states in (6, 13):
        problem = make_problem(n_states, dt)
        zs = measurements(problem[0], problem[1], args.steps, dt, R)
        kappa = 3.0 - n_states
        t_ekf = time_filterpy_ekf(problem, zs, dt, R, args.repeat)
        t_ukf, status = time_filterpy_ukf(problem, zs, dt, R, args.repeat, args.alpha, beta, kappa)
        ukf_ref = f"filterpy UKF alpha={args.alpha:g}"
        if t_ukf is None:
            # filterpy cannot run the thesis tuning; time it at alpha = 0.5 (cost does not depend on alpha)
            t_ukf, _ = time_filterpy_ukf(problem, zs, dt, R, args.repeat, 0.5, beta, kappa)
            ukf_ref = f"filterpy UKF alpha=0.5 (at alpha={args.alpha:g}: {status})"
        rows = [("ekf", {}, t_ekf, "filterpy EKF"), ("ehf", {}, t_ekf, "filterpy EKF"),
                ("srif", {}, t_ekf, "filterpy EKF"),
                ("ukf", {"alpha": args.alpha}, t_ukf, ukf_ref), ("uhf", {"alpha": args.alpha}, t_ukf, ukf_ref)]
        for name, options, t_ref, ref in rows:
            t = time_ours(name, problem, zs, dt, R, args.repeat, **options)
            ref_us = f"{t_ref * 1e6:12.1f}" if t_ref else f"{'n/a':>12s}"
            ratio = f"{t / t_ref:7.2f}" if t_ref else f"{'n/a':>7s}"
            print(f"{n_states:6d} {name:>6s} {t * 1e6:9.1f} {ref_us} {ratio}  {ref}")


if __name__ == "__main__":
    main()
