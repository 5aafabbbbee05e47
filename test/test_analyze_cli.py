"""`gnc analyze ...` commands through the gnc entry point."""
from __future__ import annotations

import json

from conftest import SCENARIOS
from gnc_nodes.cli import main


def test_hover_point_report(capsys):
    assert main(["analyze", "hover-point", "--scenario", str(SCENARIOS / "hover_demo.yaml"),
                 "--position", "350,-100,60"]) == 0
    out = capsys.readouterr().out
    assert "+,+,-" in out and "1-D" in out and "resonance radius" in out


def test_descent_covariance_map(tmp_path, capsys):
    """Coarse (90 deg) map; pattern of Broschart §6C item 21: max on the equator, min at a pole."""
    out = tmp_path / "cov"
    assert main(["analyze", "descent-covariance", "--scenario", str(SCENARIOS / "hover_demo.yaml"),
                 "--step", "90", "--out", str(out)]) == 0
    report = json.loads((out / "descent_covariance.json").read_text())
    for s in ("set_1", "set_2", "set_3"):
        st = report[s]
        assert st["max_at"][0] == 0.0 and abs(st["min_at"][0]) == 90.0
        assert st["min_sigma"] < st["avg_sigma"] < st["max_sigma"]
        assert (out / f"sigma_{s.replace('_', '')}.png").is_file()
