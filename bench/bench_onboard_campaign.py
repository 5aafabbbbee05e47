#!/usr/bin/env python3
"""Cost of the offline onboard campaign (gnc_nodes.experiments.onboard_campaign) at Bennu.

Flies the first rows of E1 (approach, 6° camera, 5-day smoother arcs) and E2 (Tab. 6.5 at
x = −10 km, 2-day arcs) and prints wall time per simulated day and where it goes (cProfile
cumulative time of the onboard parts: smoother, EKF prediction, event prediction + TPBVP
design, truth propagation). Not a test.

Usage: python bench/bench_onboard_campaign.py [--days 14] [--shape OBJ]
"""
import argparse
import cProfile
import os
import pstats
import sys

import yaml

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from gnc_nodes.experiments import bennu_campaigns as bc  # noqa: E402
from gnc_nodes.experiments.onboard_campaign import run_campaign  # noqa: E402

PARTS = {("smoother.py", "iterated_smoother"): "smoother (IKF)",
         ("filters.py", "predict"): "EKF prediction",
         ("command_table.py", "predict"): "event prediction (surface crossings)",
         ("tpbvp.py", "solve_tpbvp"): "TPBVP design",
         ("parameter_state.py", "propagate_stm"): "13-state STM flow (all users)",
         ("hill.py", "acceleration"): "Hill force-model evaluations (all users)"}


def profile(label, cfg):
    prof = cProfile.Profile()
    prof.enable()
    res = run_campaign(cfg)
    prof.disable()
    days = res.end_time_s / 86400.0
    print(f"{label}: {days:.1f} days, {len(res.burns)} burns, {res.wall_s:.1f} s wall, "
          f"{res.wall_s / days:.2f} s per simulated day ({86400.0 * days / res.wall_s:,.0f}x real time)")
    stats = pstats.Stats(prof).stats
    for (module, name), what in PARTS.items():
        cum = max((v[3] for (f, _, fn), v in stats.items()
                   if fn == name and os.path.basename(f) == module), default=0.0)
        print(f"  {what:38s} {cum:7.2f} s ({100 * cum / res.wall_s:4.0f} %)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=14.0)
    parser.add_argument("--shape", default=None)
    args = parser.parse_args()
    truth, onboard = bc.bennu_onboard_dynamics(args.shape)
    rows = {"rows": yaml.safe_load(bc.TABLES["e2"].read_text())["rows"][:3]}
    profile("E2 rows 1-3", bc.e2_config(truth, onboard, days=args.days, table=rows))
    profile("E1", bc.e1_config(truth, onboard, days=args.days))


if __name__ == "__main__":
    main()
