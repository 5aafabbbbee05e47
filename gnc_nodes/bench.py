"""``gnc bench``: benchmarks (measurements, not pass/fail tests).

1. Gravity evaluations per second per model (bench/bench_gravity.py: point mass, ellipsoid,
   polyhedron 1622 and 16220 faces).
2. Real-time factor of the full node graph for N hours of GDTS hovering at Itokawa on the
   1622-face polyhedron with 2 Hz lidar, with the CPU time of each node process.
"""
from __future__ import annotations

import json
import runpy
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SHAPES = ROOT.parent / "shared" / "data" / "shapes"


def graph_benchmark(hours: float, shape_file: Path) -> dict:
    from gnc_nodes.cli import run_scenario_file

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_dir, summary = run_scenario_file(
            ROOT / "scenarios" / "itokawa_hover.yaml", [f"body.shape_file={shape_file}"],
            duration_s=hours * 3600.0, out=Path(tmp) / "bench", progress=True)
        wall = time.perf_counter() - t0
    return {"simulated_h": hours, "graph_wall_s": summary.get("wall_time_s"),
            "total_wall_s_incl_postprocessing": wall,
            "real_time_factor": summary.get("real_time_factor"),
            "node_cpu_s": summary.get("node_cpu_s"), "run_ok": summary.get("run_ok")}


def main(args) -> int:
    shape_dir = Path(args.shape).parent if args.shape else DEFAULT_SHAPES
    # the gravity benchmark has one home, bench/bench_gravity.py (also runnable on its own)
    argv, sys.argv = sys.argv, ["bench_gravity.py", "--shapes", str(shape_dir)]
    try:
        runpy.run_path(str(ROOT / "bench" / "bench_gravity.py"), run_name="__main__")
    finally:
        sys.argv = argv
    shape = Path(args.shape) if args.shape else DEFAULT_SHAPES / "itokawa_1622.obj"
    if not shape.is_file():
        print(f"graph benchmark skipped: {shape} not found (pass --shape)")
        return 0
    print(f"full graph: {args.hours:g} h of GDTS hovering at Itokawa (1622 faces), 2 Hz lidar")
    g = graph_benchmark(args.hours, shape)
    print(json.dumps(g, indent=2))
    return 0 if g["run_ok"] else 1
