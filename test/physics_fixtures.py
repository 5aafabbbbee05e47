"""Fixtures and helpers shared by the physics-core tests (test_shape, test_gravity,
test_rotating_frame, test_propagator, test_trajectory). No ROS imports.

Import the fixtures into a test module with ``from physics_fixtures import ...``.
"""
import os

import numpy as np
import pytest

_HERE = os.path.dirname(os.path.abspath(__file__))
SHAPES_DIR = os.path.normpath(os.path.join(_HERE, "..", "..", "shared", "data", "shapes"))
if not os.path.isdir(SHAPES_DIR):
    SHAPES_DIR = "/work/shared/data/shapes"


def shape_path(name):
    """Path of a shared shape file, or skip the test with a clear reason if it is missing."""
    path = os.path.join(SHAPES_DIR, name)
    if not os.path.isfile(path):
        pytest.skip(f"shape file {path} not available (shared/data/shapes not laid out)")
    return path


@pytest.fixture(scope="session")
def itokawa_1622():
    """Itokawa 1622-face mesh moved to its principal (body-fixed) frame."""
    from gnc_nodes.models.shape import Polyhedron
    return Polyhedron.from_obj(shape_path("itokawa_1622.obj")).principal_frame().polyhedron


@pytest.fixture
def rng():
    return np.random.default_rng(20060101)
