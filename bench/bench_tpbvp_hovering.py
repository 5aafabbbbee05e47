#!/usr/bin/env python3
"""Takahashi (2022) §2.4.3.2 TPBVP hovering at the TCO 2006 RH120 for 10 months (notes §5.2).

A TPBVP burn every 2 days back to the hover point (10 km, optionally 100 km, sunward) for
300 days, from rest. The thesis reports 3.368 m/s (10 km) and 4.869 m/s (100 km) with its
Horizons ephemeris and Earth's gravity gradient; that ephemeris is missing (notes §1.5, §8),
so this runs the TCO on a **circular 1 AU orbit** without the Earth term: expect the 10-km
case a few % below 3.368 (SRP floor 3.31 m/s minus the tide), and the 100-km case far below
4.869 (the Earth gravity gradient is what dominates there). Not a test.

Usage: python bench/bench_tpbvp_hovering.py [--distance-km 10] [--days 300]
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from gnc_nodes.flight import tpbvp as tp  # noqa: E402
from gnc_nodes.models import hill  # noqa: E402
from gnc_nodes.models.srp import CannonballSRP, cannonball_acceleration_1au  # noqa: E402

MU_SUN = 1.32712440018e20
TCO_MU = 8.7366e-6          # 8.7366e-15 km³/s² (notes A4) [m³/s²]
THESIS = {10.0: 3.368, 100.0: 4.869}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--distance-km", type=float, default=10.0)
    parser.add_argument("--days", type=float, default=300.0)
    parser.add_argument("--period-days", type=float, default=2.0)
    args = parser.parse_args()
    orbit = hill.KeplerOrbit(hill.AU_M, 0.0, MU_SUN)
    dyn = hill.HillFrameDynamics(orbit, [hill.SolarTide(MU_SUN), hill.PointMassGravity(TCO_MU),
                                         CannonballSRP(cannonball_acceleration_1au(50.0))])
    r_h = np.array([-1e3 * args.distance_km, 0.0, 0.0])
    period = args.period_days * 86400.0
    n_burns = int(round(args.days / args.period_days))
    x, t, total, iters = np.concatenate([r_h, np.zeros(3)]), 0.0, 0.0, 0
    start = time.perf_counter()
    for _ in range(n_burns):
        sol = tp.solve_tpbvp(dyn, x[:3], t, r_h, t + period, v_before_m_s=x[3:])
        total += sol.delta_v_norm_m_s
        iters += sol.iterations
        x = dyn.propagate(np.concatenate([x[:3], sol.departure_velocity_m_s]), t, t + period)
        t += period
    wall = time.perf_counter() - start
    srp_floor = cannonball_acceleration_1au(50.0) * args.days * 86400.0
    print(f"{args.distance_km:g} km, {n_burns} burns every {args.period_days:g} d over "
          f"{args.days:g} d: total ΔV {total:.4f} m/s (SRP integral {srp_floor:.4f} m/s)")
    if args.distance_km in THESIS and args.days == 300.0:
        ref = THESIS[args.distance_km]
        print(f"thesis {ref} m/s: {100 * (total / ref - 1):+.2f} %")
    print(f"final miss {np.linalg.norm(x[:3] - r_h):.2e} m, {iters} Newton corrections, "
          f"{wall:.1f} s wall")


if __name__ == "__main__":
    main()
