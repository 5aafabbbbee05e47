"""Mission: the detailed Eros descent through the node graph (Broschart 2006 §6.5; notes §5.5,
§6C item 22), scenario ``eros_descent``: a 40 min phantom-corrected constant-thrust leg from
2.25 km with 3 m/s retrograde velocity to a way-point 156 m up, then a free drop; the run ends
at touchdown. 1474-vertex Eros (the thesis: 809 vertices), 2.67 g/cm³, 5.27 h, no execution
errors.

Reproduced: the touchdown normal speed, 1.165 m/s in the thesis, within the notes' ±5 %
(1.180 m/s measured). Not reproduced, and not asserted beyond their order of magnitude: the
tangential touchdown speed (thesis 1.230, here 2.12 m/s — the same leg from the same nominal
start gives 2.12 m/s offline too, so it is the shape model / start-state reading, not the
graph), the way-point miss (11.39 m; here 15.5 m) and touchdown miss (20.65 m; here 10.0 m).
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


def test_touchdown_normal_speed_item22(eros):
    """Item 22: touchdown normal speed 1.165 m/s ± 5 % (notes' tolerance); the run ends at the
    touchdown, after the 2400 s leg and a free drop of about two minutes (thesis 206 s)."""
    assert eros["run_ok"], eros["failures"]
    td = eros["events"]["touchdown"]
    assert td is not None
    assert -td["normal_speed_m_s"] == pytest.approx(1.165, rel=0.05)
    assert 2400.0 < td["time_s"] < 2400.0 + 300.0


def test_misses_of_the_thesis_order(eros):
    """Way-point miss (thesis 11.39 m) and touchdown miss (thesis 20.65 m) of the same order:
    5–30 m and 3–45 m (the shape model differs, see the module docstring)."""
    leg = eros["translation"]["legs"][0]
    assert 5.0 < leg["miss_m"] < 30.0
    assert 3.0 < eros["events"]["touchdown"]["miss_distance_m"] < 45.0
