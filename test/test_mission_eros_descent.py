"""Mission: the detailed Eros descent through the node graph (Broschart 2006 §6.5; notes §5.5,
§6C item 22), scenario ``eros_descent``: a 40 min phantom-corrected constant-thrust leg from
2.25 km with a 3 m/s retrograde velocity to a way-point 156 m up, then a free drop; the run ends
at touchdown. 1474-vertex Eros (the thesis: 809 vertices), 2.67 g/cm³, 5.27 h, no execution
errors. The start velocity is the one the thesis's printed thrust implies (3.01 m/s, retrograde,
descending at 23.5°; test_translation.test_eros_start_velocity_from_the_printed_thrust), so the
solved thrust is not an independent check; the touchdown and way-point numbers are.

Reproduced within the notes' ±5 % (measured): touchdown normal speed 1.117 m/s (thesis 1.165),
tangential speed 1.182 m/s (1.230), way-point miss 11.07 m (11.39). Not reproduced: the free
drop lasts 233 s (206 s) and the touchdown miss is 32.6 m (20.65 m), checked only for its order;
both depend on where the free drop meets the surface, i.e. on the shape model. The horizontal
reading of the start velocity (−3 m/s along ẑ × r̂) gave 1.180 m/s normal but 2.12 m/s
tangential, 15.5 m and 10.0 m, and a 128-s drop.
"""
from __future__ import annotations

import pytest

from conftest import SCENARIOS

pytestmark = [pytest.mark.ros, pytest.mark.mission]


@pytest.fixture(scope="module")
def eros(tmp_path_factory):
    from conftest import shape_path
    from gnc_nodes.cli import run_scenario_file

    shape = shape_path("eros_1474.obj")
    out = tmp_path_factory.mktemp("eros") / "bag"
    _, summary = run_scenario_file(SCENARIOS / "eros_descent.yaml", [f"body.shape_file={shape}"],
                                   out=out, progress=False, wall_timeout_s=600)
    return summary


def test_touchdown_speeds_item22(eros):
    """Item 22: touchdown normal speed 1.165 m/s and tangential speed 1.230 m/s, each ± 5 % (notes'
    tolerance); the run ends at the touchdown, after the 2400 s leg and a free drop of a few
    minutes (thesis 206 s)."""
    assert eros["run_ok"], eros["failures"]
    td = eros["events"]["touchdown"]
    assert td is not None
    assert -td["normal_speed_m_s"] == pytest.approx(1.165, rel=0.05)
    assert td["tangential_speed_m_s"] == pytest.approx(1.230, rel=0.05)
    assert 2400.0 < td["time_s"] < 2400.0 + 300.0


def test_misses_item22(eros):
    """Way-point miss 11.39 m ± 5 % (item 22; the linearisation error the phantom correction
    leaves); the touchdown miss (thesis 20.65 m) only of the same order, 10–45 m, because it
    depends on the shape model (see the module docstring)."""
    leg = eros["translation"]["legs"][0]
    assert leg["miss_m"] == pytest.approx(11.39, rel=0.05)
    assert 10.0 < eros["events"]["touchdown"]["miss_distance_m"] < 45.0
