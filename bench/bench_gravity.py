#!/usr/bin/env python3
"""Benchmark of the gravity models: single-point ``acceleration`` (the propagator's hot path).

Usage: python bench/bench_gravity.py [--shapes DIR] [--repeat 7]
Prints evaluations per second and µs per evaluation (best of ``repeat`` runs) for the
point mass, the ellipsoid and the polyhedron (Itokawa 1622 and 16220 faces), plus the
full evaluation (U, ∇U, ∂²U), a 1000-point batch per point, and single-ray altimeter
casts on the meshes. Not a test.
"""
import argparse
import os
import sys
import timeit

import numpy as np

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from gnc_nodes.models.gravity import EllipsoidGravity, PointMassGravity, PolyhedronGravity  # noqa: E402
from gnc_nodes.models.shape import Polyhedron  # noqa: E402


def best_time(fn, number, repeat):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default_dir = os.path.normpath(os.path.join(here, "..", "..", "shared", "data", "shapes"))
    if not os.path.isdir(default_dir):
        default_dir = "/work/shared/data/shapes"
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shapes", default=default_dir, help="folder with itokawa_*.obj")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    rho = 1900.0
    models = [("point mass", PointMassGravity(2.2)),
              ("ellipsoid 267.5x147x104.5 m", EllipsoidGravity(267.5, 147.0, 104.5, rho))]
    for name in ("itokawa_1622.obj", "itokawa_16220.obj"):
        path = os.path.join(args.shapes, name)
        if os.path.isfile(path):
            poly = Polyhedron.from_obj(path).principal_frame().polyhedron
            models.append((f"polyhedron {len(poly.faces)} faces", PolyhedronGravity(poly, rho)))
        else:
            print(f"# skipped {name}: not found in {args.shapes}")

    r = np.array([600.0, 200.0, 100.0])
    batch = np.random.default_rng(0).normal(size=(1000, 3)) * 300.0 + [800.0, 0.0, 0.0]
    print(f"{'model':30s} {'accel evals/s':>14s} {'us/accel':>10s} {'us/U+a+H':>10s} {'us/pt batch':>12s}")
    for name, model in models:
        faces = len(model.polyhedron.faces) if hasattr(model, "polyhedron") else 0
        number = max(20, int(2e5 / (faces + 50)))          # ~0.1-0.2 s per timing run
        t_acc = best_time(lambda: model.acceleration(r), number, args.repeat)
        t_all = best_time(lambda: model.evaluate(r, True, True, True), number, args.repeat)
        t_batch = best_time(lambda: model.acceleration(batch), max(1, number // 200), args.repeat) / len(batch)
        print(f"{name:30s} {1.0 / t_acc:14.0f} {t_acc * 1e6:10.1f} {t_all * 1e6:10.1f} {t_batch * 1e6:12.2f}")

    # Altimeter ray casts on the same meshes (the filter's other per-measurement cost).
    s = -r / np.linalg.norm(r)
    print(f"\n{'ray cast (single ray)':30s} {'us brute':>10s} {'us cached+hint':>15s} {'us no hint':>11s}")
    for name, model in models:
        poly = getattr(model, "polyhedron", None)
        if poly is None:
            continue
        face = poly.ray_cast_cached(r, s)[2]
        t_brute = best_time(lambda: poly.ray_cast(r, s), 200, args.repeat)
        t_hint = best_time(lambda: poly.ray_cast_cached(r, s, face), 200, args.repeat)
        t_none = best_time(lambda: poly.ray_cast_cached(r, s, None), 200, args.repeat)
        print(f"{name:30s} {t_brute * 1e6:10.1f} {t_hint * 1e6:15.1f} {t_none * 1e6:11.1f}")


if __name__ == "__main__":
    main()
