"""Shared fixtures: paths to the scenarios and to the shared shape models (../shared)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SHAPES = REPO_ROOT.parent / "shared" / "data" / "shapes"
SCENARIOS = REPO_ROOT / "scenarios"


def shape_path(name: str) -> Path:
    """Path of a shared shape file, or skip the test with a clear reason if it is missing."""
    path = SHAPES / name
    if not path.is_file():
        pytest.skip(f"shape model {path} not available (expected at ../shared/data/shapes)")
    return path


def fly_scenario(name: str, tmp_path_factory, overrides=(), *, wall_timeout_s: float = 600,
                 **kwargs):
    """Run shipped scenario ``scenarios/<name>.yaml`` through the real node graph (DDS) into a
    fresh temporary bag; returns (run_dir, summary, run) with ``run`` read back from the bag."""
    from gnc_nodes.analysis.bag_reader import read_run
    from gnc_nodes.cli import run_scenario_file
    out = tmp_path_factory.mktemp(name) / "bag"
    run_dir, summary = run_scenario_file(SCENARIOS / f"{name}.yaml", list(overrides), out=out,
                                         progress=False, wall_timeout_s=wall_timeout_s, **kwargs)
    return run_dir, summary, read_run(run_dir)


@pytest.fixture
def itokawa_obj() -> Path:
    return shape_path("itokawa_1622.obj")


@pytest.fixture(scope="session")
def itokawa_1622():
    """Itokawa 1622-face mesh moved to its principal (body-fixed) frame."""
    from gnc_nodes.models.shape import Polyhedron
    return Polyhedron.from_obj(str(shape_path("itokawa_1622.obj"))).principal_frame().polyhedron


@pytest.fixture
def rng():
    return np.random.default_rng(20060101)
