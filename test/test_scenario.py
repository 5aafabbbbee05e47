"""Scenario validation: every problem reported with its path, before anything starts."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import SCENARIOS
from gnc_nodes.scenario import ScenarioError, apply_overrides, expand, load_scenario


def _write(tmp_path, data) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _demo() -> dict:
    return yaml.safe_load((SCENARIOS / "hover_demo.yaml").read_text())


def test_shipped_scenarios_are_valid():
    names = sorted(p.name for p in SCENARIOS.glob("*.yaml"))
    assert {"hover_demo.yaml", "itokawa_hover.yaml", "oblate_hover.yaml",
            "itokawa_sliding_descent.yaml", "itokawa_translation.yaml"} <= set(names)
    for name in names:
        scenario, base = load_scenario(SCENARIOS / name)
        info = expand(scenario, base).info
        if info["guidance_mode"] == "gdts_hover":
            assert info["zvs_type"] == "+,+,-"  # a 1-D dead-band bounds only +,+,- (Table 4.1)


def _translation() -> dict:
    data = yaml.safe_load((SCENARIOS / "itokawa_translation.yaml").read_text())
    data["body"] = {"model": "ellipsoid", "semi_axes_m": [267.5, 147.0, 104.5]}  # no shape file
    return data


def test_translation_legs_are_checked(tmp_path):
    """Leg durations must match the way-points and fall on frame boundaries; way-points outside."""
    data = _translation()
    data["nodes"]["guidance"]["leg_durations_s"] = [1200.0, 1230.0, 60.0]
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, data))
    text = str(err.value)
    assert "nodes.guidance.leg_durations_s: 3 durations for 2 way-points" in text
    assert "nodes.guidance.leg_durations_s.1: 1230.0 s is not a multiple of frame_length_s" in text
    data = _translation()
    data["nodes"]["guidance"]["waypoints_m"][1] = [10.0, 0.0, 0.0]
    scenario, base = load_scenario(_write(tmp_path, data))
    with pytest.raises(ScenarioError, match=r"waypoints_m.1: inside the body"):
        expand(scenario, base)
    data = _demo()
    data["nodes"]["guidance"]["waypoints_m"] = [[400.0, 0.0, 0.0]]
    with pytest.raises(ScenarioError, match="only for mode 'translation'"):
        load_scenario(_write(tmp_path, data))


def test_deadband_sides_only_for_the_sliding_descent(tmp_path):
    """A one-sided band is a sliding-descent option (Broschart §6.6.1); hovering rejects it."""
    data = _demo()
    data["nodes"]["guidance"]["deadband_sides"] = "lower"
    with pytest.raises(ScenarioError, match=r"deadband_sides: only for mode 'sliding_descent'"):
        load_scenario(_write(tmp_path, data))
    data["nodes"]["guidance"]["deadband_sides"] = "upper"
    with pytest.raises(ScenarioError, match=r"deadband_sides: Input should be 'lower' or 'both'"):
        load_scenario(_write(tmp_path, data))
    data["nodes"]["guidance"].pop("deadband_sides")   # the stored copy of a run reloads
    scenario, _ = load_scenario(_write(tmp_path, data))
    stored = scenario.model_dump(by_alias=True, exclude_none=True)
    assert "deadband_sides" not in stored["nodes"]["guidance"]
    load_scenario(_write(tmp_path, stored))


def test_every_problem_is_reported_with_its_path(tmp_path):
    data = _demo()
    data["nodes"]["lidar"]["rate_hz"] = 0
    data["nodes"]["lidar"]["colour"] = "red"
    data["nodes"]["guidance"]["thrust_to_gravity_ratio"] = 500
    data["frame_length_s"] = -1
    data["body"]["semi_axes_m"] = [1, 2]
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, data))
    problems = "\n".join(err.value.problems)
    assert "nodes.lidar.rate_hz: Input should be greater than 0" in problems
    assert "nodes.lidar.colour: Extra inputs are not permitted" in problems
    assert "nodes.guidance.thrust_to_gravity_ratio: Input should be less than or equal to 100" in problems
    assert "frame_length_s: Input should be greater than 0" in problems
    assert "body.semi_axes_m: List should have at least 3 items" in problems
    assert len(err.value.problems) == 5


def test_semantic_problems(tmp_path):
    data = _demo()
    data["body"]["model"] = "polyhedron"
    data["body"]["shape_file"] = "no/such/file.obj"
    data["nodes"]["nav_filter"]["sensors"] = ["lidar", "navcam"]
    del data["nodes"]["navcam"]
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, data))
    problems = "\n".join(err.value.problems)
    assert "body.shape_file: file not found" in problems
    assert "nodes.nav_filter.sensors: 'navcam' is not a node of this scenario" in problems


def test_hover_point_inside_the_body_is_rejected(tmp_path):
    data = _demo()
    data["nodes"]["guidance"]["hover_point_m"] = [10.0, 0.0, 0.0]
    scenario, base = load_scenario(_write(tmp_path, data))
    with pytest.raises(ScenarioError, match="hover_point_m: inside the body"):
        expand(scenario, base)


def test_overrides_reach_node_parameters_and_are_validated():
    data = apply_overrides(_demo(), ["lidar.sigma_m=2.5", "body.density_kg_m3=2000", "seed=9"])
    assert data["nodes"]["lidar"]["sigma_m"] == 2.5
    assert data["body"]["density_kg_m3"] == 2000 and data["seed"] == 9
    with pytest.raises(ScenarioError, match="nodes.navcam.rate_hz"):
        load_scenario(SCENARIOS / "hover_demo.yaml", ["navcam.rate_hz=-3"])
    scenario, base = load_scenario(SCENARIOS / "hover_demo.yaml", ["lidar.sigma_m=2.5"])
    assert expand(scenario, base).node_params["lidar"]["sigma_m"] == 2.5


def test_gnc_run_rejects_an_invalid_scenario_before_starting(tmp_path):
    data = _demo()
    data["nodes"]["navcam"]["sigma_rad"] = -1
    out = tmp_path / "never"
    proc = subprocess.run([sys.executable, "-m", "gnc_nodes.cli", "run", _write(tmp_path, data),
                           "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "nodes.navcam.sigma_rad: Input should be greater than or equal to 0" in proc.stderr
    assert not out.exists()  # nothing was started or written


@pytest.mark.parametrize("name", sorted(p.name for p in SCENARIOS.glob("*.yaml")))
def test_gnc_validate_accepts_every_shipped_scenario(name, capsys):
    """`gnc validate` exits 0 and names the guidance mode for every mode's scenario."""
    from gnc_nodes.cli import main
    assert main(["validate", str(SCENARIOS / name)]) == 0
    out = capsys.readouterr().out
    assert ": valid (" in out
    mode = yaml.safe_load((SCENARIOS / name).read_text())["nodes"]["guidance"].get("mode", "gdts_hover")
    assert mode in out


def test_body_gm_sets_the_density_of_ellipsoid_and_polyhedron():
    """body.gm_m3_s2 > 0 is the body's μ for every model (it used to be silently ignored by the
    constant-density ellipsoid and polyhedron): μ equal to 1e-12 relative, and the far-field
    acceleration of the 2.5-m TCO sphere (A4: μ = 8.7366e-6 m³/s²) is μ/r² at 1 km to 1e-9."""
    from gnc_nodes.models.body import make_body
    tco = make_body("ellipsoid", semi_axes_m=(2.5, 2.5, 2.5), gm_m3_s2=8.7366e-6, spin_period_s=165.0)
    assert tco.gravity.mu == pytest.approx(8.7366e-6, rel=1e-12)
    acc = tco.gravity.acceleration(np.array([[1000.0, 0.0, 0.0]]))[0]
    assert acc[0] == pytest.approx(-8.7366e-6 / 1e6, rel=1e-9)
    ellipsoid = make_body("ellipsoid", semi_axes_m=(300.0, 180.0, 170.0), gm_m3_s2=2.0)
    assert ellipsoid.gravity.mu == pytest.approx(2.0, rel=1e-12)


def test_point_mass_filter_gravity_needs_the_hill_frame(tmp_path):
    """nav_filter.gravity_model 'point_mass' is a Hill-frame option: rejected at load, with
    the parameter's path, for a body-fixed scenario."""
    data = _demo()
    data["nodes"]["nav_filter"]["gravity_model"] = "point_mass"
    with pytest.raises(ScenarioError, match="nav_filter.gravity_model: 'point_mass' needs body.frame"):
        load_scenario(_write(tmp_path, data))


def _command_table_scenario(tmp_path, rows) -> dict:
    """bennu_close_hover_toi.yaml on an ellipsoid (no shape file), its table in tmp_path."""
    data = yaml.safe_load((SCENARIOS / "bennu_close_hover_toi.yaml").read_text())
    data["body"].update(model="ellipsoid", semi_axes_m=[252.0, 246.0, 228.0], shape_file="")
    for key in ("pole_longitude_deg", "pole_latitude_deg"):   # a pole needs the polyhedron
        data["body"].pop(key)
    (tmp_path / "tables").mkdir(exist_ok=True)
    (tmp_path / "tables" / "t.yaml").write_text(yaml.safe_dump({"rows": rows}))
    data["nodes"]["guidance"]["command_table"] = "tables/t.yaml"
    return data


HOVER_ROW = {"event": {"type": "coordinate", "axis": "x", "value_m": -10000.0},
             "maneuver": {"type": "hover", "point_m": [-10000.0, 0.0, 0.0], "duration_s": 86400.0}}


def test_command_table_resolved_beside_the_scenario_and_wired(tmp_path):
    """The table path is relative to the scenario file (like body.shape_file); guidance gets it
    absolute with lock window Δt_image + 2δt = 7200 + 3600 s (§6.1.2), and the camera takes
    guidance's image requests."""
    path = _write(tmp_path, _command_table_scenario(tmp_path, [HOVER_ROW]))
    scenario, base = load_scenario(path)
    ex = expand(scenario, base)
    g = ex.node_params["guidance"]
    assert g["command_table"] == str((tmp_path / "tables" / "t.yaml").resolve())
    assert g["lock_window_s"] == 10800.0 and g["delta_t_s"] == 1800.0
    assert ex.node_params["centroid_camera"]["image_requests"] is True
    assert ex.info["command_table_rows"] == 1


def test_invalid_command_table_rejected_with_its_paths(tmp_path):
    """Every problem of the table, with its path inside the table, under the scenario key."""
    bad = [dict(HOVER_ROW, repetitions=0),
           {"event": {"type": "plane", "normal": [0, 0, 0], "point_m": [0, 0, 0]},
            "maneuver": {"type": "toi"}},
           {"event": {"type": "time", "after_previous_burn_s": 10.0},
            "maneuver": {"type": "policy", "policy": "rl"}}]
    with pytest.raises(ScenarioError) as exc:
        load_scenario(_write(tmp_path, _command_table_scenario(tmp_path, bad)))
    text = str(exc.value)
    assert "nodes.guidance.command_table: t.yaml: rows.0.repetitions: Input should be greater" in text
    assert "nodes.guidance.command_table: t.yaml: rows.1.event.plane.normal: Value error" in text
    assert len(exc.value.problems) == 2        # pydantic stops before the cross-row checks
    with pytest.raises(ScenarioError, match=r"rows.2.maneuver: policy rows need a decision policy"):
        load_scenario(_write(tmp_path, _command_table_scenario(tmp_path, [HOVER_ROW, bad[0] | {
            "repetitions": 1}, bad[2]])))


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["nodes"]["guidance"].update(command_table="missing.yaml"),
     "nodes.guidance.command_table: file not found"),
    (lambda d: d["nodes"].pop("centroid_camera") and d["nodes"]["nav_filter"].update(
        sensors=["dv_meter"]), "nodes.centroid_camera: mode 'command_table' requests its images"),
    (lambda d: d["nodes"]["guidance"].update(mode="tpbvp_hover"),
     "nodes.guidance.command_table: only for mode 'command_table'"),
    (lambda d: d["nodes"]["guidance"].update(lock_window_s=3600.0),
     "nodes.guidance.lock_window_s: 3600.0 s must exceed 2 delta_t_s"),
])
def test_command_table_scenario_rules(tmp_path, edit, message):
    data = _command_table_scenario(tmp_path, [HOVER_ROW])
    edit(data)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_write(tmp_path, data))


def test_nodes_wait_for_a_tick_longer_than_the_master_waits_for_an_ack():
    """A slow frame (a TPBVP continuation, a design smoother) must be reported by truth_sim,
    which names the node it waits for: every other lockstep node's tick timeout is the
    master's ack timeout + 60 s; the recorder (not lockstep) and truth_sim get none."""
    s, base = load_scenario(SCENARIOS / "hover_demo.yaml", ["truth_sim.ack_timeout_s=300"])
    params = expand(s, base).node_params
    assert params["truth_sim"]["ack_timeout_s"] == 300.0
    assert "tick_timeout_s" not in params["truth_sim"] and "tick_timeout_s" not in params["recorder"]
    others = [n for n in params if n not in ("truth_sim", "recorder")]
    assert others and all(params[n]["tick_timeout_s"] == 360.0 for n in others)
