"""The node graph's Bennu truth spins about Bennu's real pole (Takahashi 2022 §1.6, §2.1, §6.2.1).

Notes ``takahashi_2022_autonomous_exploration.md`` §1.1 (frames: R_[BN], R_[ON], R_HB =
R_[ON] R_[BN]ᵀ), §1.2 (the SH truth of the shape), §1.6 (Bennu: pole at ecliptic (69°, −83°),
~177° from the orbit normal, spin 4.29 h) and §5.5 (the fidelity split of the E1/E2 checks:
the truth is the 5×5 field of the constant-density shape on the body spinning about its pole).
A scenario body with ``pole_longitude_deg`` / ``pole_latitude_deg`` (make_body) must give the
same Hill-frame gravity as the offline :func:`gnc_nodes.models.small_bodies.bennu_truth_dynamics`;
without the keys the body still spins about Hill +z, bit for bit as before.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from conftest import SCENARIOS, shape_path

SPIN_PERIOD_S = 15444.0                     # 4.29 h (Tab. 6.1)
SRP_1AU = 1.01333e-7
# a spread of times over the 162-day E2 run and Hill positions from 10 km down to ~300 m
TIMES = (0.0, 1234.5, 86400.0, 30 * 86400.0, 150.3 * 86400.0)
POSITIONS = np.array([[-10000.0, 144.0, -76.4], [400.0, -350.0, 600.0],
                      [-2000.0, 1500.0, 2000.0], [300.0, 200.0, -250.0]])


def _bennu(**pole):
    from gnc_nodes.models.body import make_body
    return make_body("polyhedron", shape_file=str(shape_path("bennu_1474.obj")),
                     density_kg_m3=1249.4, gm_m3_s2=5.2, harmonic_degree=5,
                     spin_period_s=SPIN_PERIOD_S, frame="hill", orbit="bennu",
                     srp_accel_1au_m_s2=SRP_1AU, **pole)


@pytest.fixture(scope="module")
def pole_body():
    return _bennu(pole_longitude_deg=69.0, pole_latitude_deg=-83.0)


def _split(dynamics):
    """(gravity term, the other non-SRP terms) of a Hill dynamics."""
    from gnc_nodes.models.harmonics import BodyFixedGravity
    from gnc_nodes.models.hill import SolarRadiationPressure
    from gnc_nodes.models.srp import BoxWingSRP, CannonballSRP
    grav = [t for t in dynamics.terms if isinstance(t, BodyFixedGravity)]
    srp = [t for t in dynamics.terms if isinstance(t, (SolarRadiationPressure, BoxWingSRP,
                                                       CannonballSRP))]
    assert len(grav) == 1 and len(srp) == 1
    return grav[0], srp[0]


def test_graph_orientation_is_the_offline_one(pole_body):
    """§1.1/§1.6: one R_HB(t) for both paths — the graph's body orientation equals
    BENNU.hill_from_body bit for bit (same PoleOrientation class, same inputs), and the pole is
    177.2° from the orbit normal (nearly retrograde)."""
    from gnc_nodes.models.orientation import PoleOrientation
    from gnc_nodes.models.small_bodies import BENNU
    assert isinstance(pole_body.orientation, PoleOrientation)
    assert pole_body.orientation == BENNU.orientation
    for t in TIMES:
        state = BENNU.orbit().state(t)
        np.testing.assert_array_equal(pole_body.hill_from_body(t), BENNU.hill_from_body(t, state))
    assert math.degrees(pole_body.orientation.obliquity_rad) == pytest.approx(177.23, abs=0.01)
    # at t = 0 the body is not aligned with the Hill axes (the +z approximation was)
    assert pole_body.hill_from_body(0.0)[2, 2] < -0.99


def test_graph_gravity_equals_the_offline_truth(pole_body):
    """§1.2/§6.2.1: the graph's 5×5 SH term on the real pole equals bennu_truth_dynamics's
    (its own field of the same shape, reference radius 246 m instead of the volume-equivalent
    radius: equal to round-off) to 1e-12 relative, at five times over 150 days and four
    positions; so does the whole acceleration without the SRP terms (frame terms, tide) —
    the offline truth has the box-wing SRP, the graph body the far-field SRP that truth_sim's
    srp.model box_wing replaces."""
    from gnc_nodes.models.small_bodies import bennu_truth_dynamics
    offline = bennu_truth_dynamics(shape=shape_path("bennu_1474.obj"), degree=5)
    graph = pole_body.hill_dynamics
    g_graph, srp_graph = _split(graph)
    g_off, srp_off = _split(offline)
    v = np.tile([1e-3, -2e-3, 5e-4], (len(POSITIONS), 1))
    states = np.hstack([POSITIONS, v])
    worst = 0.0
    for t in TIMES:
        s_graph, s_off = graph.orbit.state(t), offline.orbit.state(t)
        a_graph = g_graph.acceleration(t, POSITIONS, v, s_graph)
        a_off = g_off.acceleration(t, POSITIONS, v, s_off)
        rel = np.linalg.norm(a_graph - a_off, axis=1) / np.linalg.norm(a_off, axis=1)
        worst = max(worst, rel.max())
        tot_graph = graph.acceleration(t, states) - srp_graph.acceleration(t, POSITIONS, v, s_graph)
        tot_off = offline.acceleration(t, states) - srp_off.acceleration(t, POSITIONS, v, s_off)
        np.testing.assert_allclose(tot_graph, tot_off, rtol=1e-12, atol=1e-20)
        # the partials (filter / TPBVP STMs) agree too
        np.testing.assert_allclose(g_graph.partials(t, POSITIONS, v, s_graph)[0],
                                   g_off.partials(t, POSITIONS, v, s_off)[0], rtol=1e-9,
                                   atol=1e-14 * np.abs(g_off.partials(t, POSITIONS, v, s_off)[0]).max())
    assert worst < 1e-12, worst


def test_the_pole_changes_the_field_close_in(pole_body):
    """The real pole matters (why the keys exist): at 600-900 m from the centre the 5×5 field
    on the real pole differs from the +z-spin approximation by more than 1e-3 of |a|."""
    z_body = _bennu()
    t, r = 86400.0, POSITIONS[1:2]
    s = pole_body.hill_dynamics.orbit.state(t)
    a_pole = _split(pole_body.hill_dynamics)[0].acceleration(t, r, None, s)
    a_z = _split(z_body.hill_dynamics)[0].acceleration(t, r, None, s)
    assert np.linalg.norm(a_pole - a_z) > 1e-3 * np.linalg.norm(a_z)


def test_without_the_keys_the_body_spins_about_hill_z_bit_for_bit():
    """No pole keys (or the ROS parameters' NaN defaults): the Hill dynamics are exactly the
    +z-spin ones — BodyFixedGravity(field, spin_about_hill_z(ω)) + tide + SRP, compared with
    assert_array_equal — and the frame transforms are the Rz(ωt) ones."""
    from gnc_nodes.models.body import _rotate_about_z
    from gnc_nodes.models.harmonics import BodyFixedGravity, spin_about_hill_z
    from gnc_nodes.models.hill import (MU_SUN_IAU_M3S2, HillFrameDynamics,
                                       SolarRadiationPressure, SolarTide, body_rotation)
    nan = float("nan")
    for body in (_bennu(), _bennu(pole_longitude_deg=nan, pole_latitude_deg=nan,
                                  spin_angle_at_epoch_deg=nan)):
        assert body.orientation is None
        w = 2.0 * math.pi / SPIN_PERIOD_S
        ref = HillFrameDynamics(body.hill_dynamics.orbit,
                                [BodyFixedGravity(body.gravity, spin_about_hill_z(w)),
                                 SolarTide(MU_SUN_IAU_M3S2), SolarRadiationPressure(SRP_1AU)])
        states = np.hstack([POSITIONS, np.full((len(POSITIONS), 3), 1e-3)])
        for t in TIMES:
            np.testing.assert_array_equal(body.hill_dynamics.acceleration(t, states),
                                          ref.acceleration(t, states))
            np.testing.assert_array_equal(body.hill_from_body(t), body_rotation(w, t))
        t = np.array(TIMES[:4])
        rb, vb = body.to_body_frame(t, POSITIONS, states[:, 3:])
        rz, vz = _rotate_about_z(t, POSITIONS, states[:, 3:], w, inverse=True)
        np.testing.assert_array_equal(rb, rz)
        np.testing.assert_array_equal(vb, vz)


def test_frame_transforms_follow_the_pole(pole_body):
    """truth_sim's altitude and touchdown use SmallBody.to/from_body_frame: with the pole,
    r_b = R_HBᵀ r and v_b is the body-relative velocity — a Hill-fixed point moves in the body
    frame at dr_b/dt (central difference, 1e-7 relative) — and from_body_frame inverts it."""
    t = np.array([1000.0, 5.0 * 86400.0])
    r = POSITIONS[:2]
    v = np.zeros((2, 3))
    rb, vb = pole_body.to_body_frame(t, r, v)
    for k in range(2):
        np.testing.assert_allclose(rb[k], pole_body.hill_from_body(t[k]).T @ r[k], rtol=1e-14)
        h = 1.0
        d = (pole_body.to_body_frame(t[k] + h, r[k], v[k])[0]
             - pole_body.to_body_frame(t[k] - h, r[k], v[k])[0]) / (2 * h)
        np.testing.assert_allclose(vb[k], d, rtol=1e-7)
    r2, v2 = pole_body.from_body_frame(t, rb, vb)
    np.testing.assert_allclose(r2, r, rtol=0, atol=1e-10)
    np.testing.assert_allclose(v2, v, rtol=0, atol=1e-15)
    # the pole is the body's +z, |ω_BH| ≈ θ̇_p + Ḟ (nearly retrograde pole)
    s = pole_body.hill_dynamics.orbit.state(t[0])
    p = pole_body.orientation.pole_in_hill(t[0], s)
    np.testing.assert_allclose(pole_body.hill_from_body(t[0]) @ [0, 0, 1], p, atol=1e-15)
    w = pole_body.orientation.angular_velocity_in_hill(t[0], s)
    assert np.linalg.norm(w) == pytest.approx(2 * math.pi / SPIN_PERIOD_S + s.anomaly_rate_rad_s,
                                              rel=1e-3)


@pytest.mark.parametrize("pole, message", [
    (dict(pole_longitude_deg=69.0), "give both or neither"),
    (dict(spin_angle_at_epoch_deg=10.0), "spin_angle_at_epoch_deg needs pole_longitude_deg"),
    (dict(pole_longitude_deg=69.0, pole_latitude_deg=-95.0), r"pole_latitude_deg must be in \[-90, 90\]"),
    (dict(pole_longitude_deg=400.0, pole_latitude_deg=-83.0), r"must be in \[-360, 360\]"),
    (dict(pole_longitude_deg=math.inf, pole_latitude_deg=-83.0), "must be finite"),
])
def test_make_body_rejects_pole_nonsense(pole, message):
    """make_body (what every node calls) refuses a half-given or impossible pole."""
    with pytest.raises(ValueError, match=message):
        _bennu(**pole)


def test_make_body_pole_needs_hill_polyhedron():
    from gnc_nodes.models.body import make_body
    pole = dict(pole_longitude_deg=69.0, pole_latitude_deg=-83.0)
    with pytest.raises(ValueError, match="needs frame 'hill'"):
        make_body("ellipsoid", **pole)
    with pytest.raises(ValueError, match="needs model 'polyhedron'"):
        make_body("ellipsoid", frame="hill", orbit="bennu", **pole)


# ------------------------------------------------------------------ scenario validation
def _scenario(tmp_path, **body) -> str:
    data = yaml.safe_load((SCENARIOS / "bennu_close_hover_toi.yaml").read_text())
    data["body"]["shape_file"] = str(shape_path("bennu_1474.obj"))
    for k in ("pole_longitude_deg", "pole_latitude_deg", "spin_angle_at_epoch_deg"):
        data["body"].pop(k, None)
    data["body"].update(body)
    data["nodes"]["guidance"]["command_table"] = str(
        SCENARIOS / "command_tables" / "bennu_e2_tab_6_5.yaml")
    path = tmp_path / "pole.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize("body, message", [
    (dict(pole_longitude_deg=69.0), "body.pole_latitude_deg: required with body.pole_longitude_deg"),
    (dict(pole_latitude_deg=-83.0), "body.pole_longitude_deg: required with body.pole_latitude_deg"),
    (dict(spin_angle_at_epoch_deg=5.0), "body.spin_angle_at_epoch_deg: needs body.pole_longitude_deg"),
    (dict(pole_longitude_deg=69.0, pole_latitude_deg=-91.0),
     "body.pole_latitude_deg: Input should be greater than or equal to -90"),
    (dict(pole_longitude_deg=math.nan, pole_latitude_deg=-83.0),     # YAML .nan
     "body.pole_longitude_deg: Input should be a finite number"),
    (dict(pole_longitude_deg=69.0, pole_latitude_deg=-83.0, model="ellipsoid",
          semi_axes_m=[252.0, 246.0, 228.0], shape_file=""),
     "body.pole_longitude_deg: needs body.model 'polyhedron'"),
])
def test_scenario_rejects_bad_pole_keys(tmp_path, body, message):
    """Validated before anything starts, with the key's path (DESIGN §6)."""
    from gnc_nodes.scenario import ScenarioError, load_scenario
    path = _scenario(tmp_path, **body)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert any(message in p for p in exc.value.problems), exc.value.problems


def test_scenario_pole_needs_the_hill_frame_and_no_feature_camera(tmp_path):
    """A pole in the body-fixed frame, or with the feature camera (its ellipsoid range model,
    and the Hill filter's, spin the body about Hill +z), is rejected with a specific message."""
    from gnc_nodes.scenario import ScenarioError, load_scenario
    data = yaml.safe_load(open(_scenario(tmp_path, pole_longitude_deg=69.0,
                                         pole_latitude_deg=-83.0)).read())
    data["nodes"]["feature_camera"] = {"rate_hz": 1.0 / 600.0}
    (tmp_path / "fc.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(tmp_path / "fc.yaml")
    assert any(p.startswith("nodes.feature_camera: its ellipsoid range model")
               for p in exc.value.problems), exc.value.problems
    data = yaml.safe_load(open(_scenario(tmp_path, pole_longitude_deg=69.0,
                                         pole_latitude_deg=-83.0, frame="body_fixed",
                                         orbit="")).read())
    (tmp_path / "bf.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(tmp_path / "bf.yaml")
    assert any(p.startswith("body.pole_longitude_deg: a pole orients the body in the Hill frame")
               for p in exc.value.problems), exc.value.problems


@pytest.mark.parametrize("name", ["bennu_approach", "bennu_close_hover_toi"])
def test_bennu_scenarios_fly_the_real_pole(name):
    """§1.6: the E1 and E2 scenarios set Bennu's pole (69°, −83°); every node that builds the
    body gets the keys, and the body they build has BENNU's orientation."""
    from gnc_nodes.models.body import make_body
    from gnc_nodes.models.small_bodies import BENNU
    from gnc_nodes.scenario import expand, load_scenario
    shape_path("bennu_1474.obj")
    scenario, base = load_scenario(SCENARIOS / f"{name}.yaml")
    assert (scenario.body.pole_longitude_deg, scenario.body.pole_latitude_deg) == (69.0, -83.0)
    params = expand(scenario, base).node_params
    for node in ("truth_sim", "centroid_camera", "nav_filter", "guidance"):
        assert params[node]["body.pole_longitude_deg"] == 69.0
        assert params[node]["body.pole_latitude_deg"] == -83.0
    bp = {k.split(".", 1)[1]: v for k, v in params["truth_sim"].items()
          if k.startswith("body.") and k != "body.model"}
    body = make_body(params["truth_sim"]["body.model"], **bp)
    assert body.orientation == BENNU.orientation


def test_trajectory_plot_draws_the_body_in_hill_axes(pole_body):
    """The scenario info carries R_HB at the start for a pole body, and the trajectory plot's
    outline is the convex hull of the vertices turned into Hill axes (thesis §2.1 R_HB)."""
    from matplotlib.figure import Figure
    from scipy.spatial import ConvexHull

    from gnc_nodes.analysis.plots import _outline
    from gnc_nodes.scenario import expand, load_scenario
    scenario, base = load_scenario(SCENARIOS / "bennu_close_hover_toi.yaml")
    info = expand(scenario, base).info
    rot = np.asarray(info["hill_from_body_at_start"])
    np.testing.assert_array_equal(rot, pole_body.hill_from_body(0.0))
    ax = Figure().subplots()
    _outline(ax, info, 0, 1, 1.0)
    drawn = ax.patches[0].get_xy()[:-1]
    p = (np.asarray(info["shape_vertices_m"]) @ rot.T)[:, [0, 1]]
    np.testing.assert_allclose(drawn, p[ConvexHull(p).vertices], atol=1e-9)
