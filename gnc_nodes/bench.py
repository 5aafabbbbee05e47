"""``gnc bench``: benchmarks (measurements, not pass/fail tests).

1. Gravity evaluations per second per model (point mass, ellipsoid, polyhedron 1622 and
   16220 faces) at hovering distances of Itokawa.
2. Real-time factor of the full node graph for N hours of GDTS hovering at Itokawa on the
   1622-face polyhedron with 2 Hz lidar, with the CPU time of each node process.
"""
from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SHAPES = ROOT.parent / "shared" / "data" / "shapes"


def _per_eval_seconds(fn, points: np.ndarray, min_time_s: float = 0.5) -> float:
    fn(points[0])
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < min_time_s:
        for p in points:
            fn(p)
        n += len(points)
    return (time.perf_counter() - t0) / n


def gravity_benchmark(shape_dir: Path) -> list[dict]:
    from gnc_nodes.models.gravity import EllipsoidGravity, PointMassGravity, PolyhedronGravity
    from gnc_nodes.models.shape import Polyhedron

    rng = np.random.default_rng(0)
    dirs = rng.standard_normal((64, 3))
    points = 500.0 * dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    models = [("point_mass", PointMassGravity(2.2)),
              ("ellipsoid", EllipsoidGravity(267.5, 147.0, 104.5, 1900.0))]
    for name in ("itokawa_1622.obj", "itokawa_16220.obj"):
        path = shape_dir / name
        if path.is_file():
            poly = Polyhedron.from_obj(str(path)).principal_frame()[0]
            models.append((f"polyhedron ({len(poly.faces)} faces)",
                           PolyhedronGravity(poly, 1900.0)))
    rows = []
    for label, model in models:
        dt = _per_eval_seconds(model.acceleration, points)
        rows.append({"model": label, "us_per_eval": dt * 1e6, "evals_per_s": 1.0 / dt})
    return rows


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
    print("gravity: one acceleration evaluation, points at 500 m")
    rows = gravity_benchmark(shape_dir)
    for r in rows:
        print(f"  {r['model']:28s} {r['us_per_eval']:10.1f} us/eval  {r['evals_per_s']:12.0f} evals/s")
    shape = Path(args.shape) if args.shape else DEFAULT_SHAPES / "itokawa_1622.obj"
    if not shape.is_file():
        print(f"graph benchmark skipped: {shape} not found (pass --shape)")
        return 0
    print(f"full graph: {args.hours:g} h of GDTS hovering at Itokawa (1622 faces), 2 Hz lidar")
    g = graph_benchmark(args.hours, shape)
    print(json.dumps(g, indent=2))
    return 0 if g["run_ok"] else 1
