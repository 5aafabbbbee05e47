#!/usr/bin/env python3
"""Benchmark of offline replay and tuning over a 24 h hover_demo bag.

Usage: python bench/bench_replay.py [--bag RUN_DIR | --record OUT_DIR] [--repeat 3]
                                    [--configs 100] [--workers N] [--profile] [--no-tune]

Without ``--bag`` it records ``gnc run scenarios/hover_demo.yaml --duration 86400`` into
``--record`` (default bags/bench_replay_24h, reused if present; ~1-2 min). Prints:

* decode time of the replay inputs;
* offline replay throughput (measurement updates per second, best of ``repeat``) of the
  hovering EKF with the recorded configuration, single core (OPENBLAS_NUM_THREADS=1 is set
  before numpy is imported), and whether it reproduces the recorded estimates bit for bit;
* ``tune`` wall time for ``configs`` configurations (accel_noise_psd log grid x gate_sigma)
  on ``workers`` processes;
* with ``--profile``: the cProfile top functions of one replay.
Not a test.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy: single-core figures

import argparse  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from gnc_nodes.replay import (body_from_params, load_replay_inputs, offline_replay,  # noqa: E402
                              recorded_filter_config)
from gnc_nodes.tuning import tune  # noqa: E402


def record(out: Path) -> Path:
    from gnc_nodes.cli import run_scenario_file
    if (out / "run.mcap").is_file() and (out / "summary.json").is_file():
        print(f"using the recorded bag {out}")
        return out
    print(f"recording 24 h of hover_demo into {out} ...", flush=True)
    t = time.perf_counter()
    run_dir, summary = run_scenario_file(ROOT / "scenarios" / "hover_demo.yaml", duration_s=86400.0,
                                         out=out, progress=False)
    print(f"  recorded in {time.perf_counter() - t:.0f} s, run_ok {summary['run_ok']}")
    return Path(run_dir)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bag", default=None, help="recorded run folder (default: record one)")
    ap.add_argument("--record", default=str(ROOT / "bags" / "bench_replay_24h"),
                    help="where to record the 24 h bag when --bag is not given")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--configs", type=int, default=100, help="configurations for the tune benchmark")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--profile", action="store_true", help="cProfile one replay")
    ap.add_argument("--no-tune", action="store_true", help="skip the tune benchmark")
    args = ap.parse_args()

    bag = Path(args.bag) if args.bag else record(Path(args.record))
    t = time.perf_counter()
    inputs = load_replay_inputs(bag)
    t_load = time.perf_counter() - t
    config, body_params = recorded_filter_config(bag)
    body = body_from_params(body_params)
    print(f"bag {inputs.path}: {inputs.n_frames} frames, {inputs.n_measurements} measurements, "
          f"{(inputs.t_end[-1] - inputs.t_start[0]) / 3600:.1f} h; inputs decoded in {t_load:.2f} s")
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, cpu_count={os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.2f}")

    best, best_cpu, res = float("inf"), float("inf"), None
    for _ in range(max(1, args.repeat)):
        c0 = time.process_time()
        res = offline_replay(inputs, config, body)
        best_cpu = min(best_cpu, time.process_time() - c0)
        best = min(best, res.wall_time_s)
    same = np.array_equal(res.x, inputs.recorded.x) and np.array_equal(res.P, inputs.recorded.P)
    print(f"offline replay (recorded configuration, one core): {res.n_updates} updates in "
          f"{best:.2f} s wall = {res.n_updates / best:,.0f} updates/s "
          f"({1e6 * best / res.n_updates:.1f} us/update, {1e3 * best / inputs.n_frames:.2f} ms/frame); "
          f"CPU time {best_cpu:.2f} s = {res.n_updates / best_cpu:,.0f} updates per CPU-second; "
          f"bit-identical to the recorded estimates: {same}")

    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        offline_replay(inputs, config, body)
        prof.disable()
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(15)
        print(s.getvalue())

    if not args.no_tune:
        n_q = max(1, args.configs // 4)
        grid = {"accel_noise_psd": np.logspace(-14, -10, n_q).tolist(),
                "gate_sigma": [3.0, 4.0, 5.0, 6.0][: max(1, min(4, args.configs // n_q))]}
        n = len(grid["accel_noise_psd"]) * len(grid["gate_sigma"])
        t = time.perf_counter()
        result = tune(bag, grid=grid, workers=args.workers, include_base=False, inputs=inputs)
        wall = time.perf_counter() - t
        per = np.array([r["wall_s"] for r in result.rows])
        cpu = np.array([r["cpu_s"] for r in result.rows])
        print(f"tune: {n} configurations x {result.n_updates_per_config} updates on {result.workers} "
              f"worker(s): {wall:.1f} s wall ({wall / n:.2f} s/configuration; per-configuration "
              f"replay+score {per.mean():.2f} s wall mean, {cpu.mean():.2f} s CPU mean); "
              f"{n * result.n_updates_per_config / wall:,.0f} updates/s aggregate; load average "
              f"{os.getloadavg()[0]:.2f}")
        print(f"  CPU total {cpu.sum():.0f} s -> {cpu.sum() / result.workers + t_load:.0f} s wall "
              f"on {result.workers} otherwise idle cores")
        print(result.table(limit=5))


if __name__ == "__main__":
    main()
