"""Shared fixtures: paths to the scenarios and to the shared shape models."""
from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SHAPES = REPO_ROOT.parent / "shared" / "data" / "shapes"
SCENARIOS = REPO_ROOT / "scenarios"


def shape_path(name: str) -> Path:
    path = SHAPES / name
    if not path.is_file():
        pytest.skip(f"shape model {path} not available (expected at ../shared/data/shapes)")
    return path


@pytest.fixture
def itokawa_obj() -> Path:
    return shape_path("itokawa_1622.obj")
