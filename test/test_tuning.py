"""Filter tuning over a recorded run (gnc_nodes.tuning), on the 1 h hover_demo run that
test_replay records once per session."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from gnc_nodes.replay import load_params_file, recorded_filter_config
from gnc_nodes.tuning import TUNABLE_PARAMETERS, TuneError, objective_value, parse_grid, parse_optimize, tune
from test_replay import record_short_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return record_short_run(tmp_path_factory)


@pytest.mark.ros
def test_mistuned_filter_ranks_below_nominal(run_dir, tmp_path):
    """accel_noise_psd x 1e-4 ranks below the recorded (nominal) value; outputs round-trip.

    On 1 h of quiet hovering the two position RMSEs agree to ~0.1 %: what separates them is
    the covariance — the mistuned filter's NEES is ~3x its expectation (overconfident), which
    the objective's NEES factor penalises (see gnc_nodes.tuning)."""
    config, _ = recorded_filter_config(run_dir)
    q0 = config.accel_noise_psd
    res = tune(run_dir, grid={"accel_noise_psd": [q0 * 1e-4, q0]}, workers=2)
    by_q = {r["params"]["accel_noise_psd"]: r for r in res.rows}
    nominal, mistuned = by_q[q0], by_q[q0 * 1e-4]
    assert nominal["rank"] < mistuned["rank"]
    assert nominal["source"] == "base+grid" and len(res.rows) == 2 and res.workers == 2
    assert nominal["scores"]["nees_mean"] < 6 < mistuned["scores"]["nees_mean"]
    assert mistuned["nees_penalty"] > 1.0 == nominal["nees_penalty"]
    assert res.best_params == {"accel_noise_psd": q0}
    # the best configuration as a nav_filter ROS params file, tuned parameters only
    best = res.write_best_params(tmp_path / "best.yaml")
    import yaml
    doc = yaml.safe_load(best.read_text())
    assert doc == {"/sc1/nav_filter": {"ros__parameters": {"accel_noise_psd": q0}}}
    assert load_params_file(best) == {"accel_noise_psd": q0}
    with open(res.write_csv(tmp_path / "tune.csv")) as f:
        rows = list(csv.DictReader(f))
    assert [int(r["rank"]) for r in rows] == [1, 2] and float(rows[0]["accel_noise_psd"]) == q0
    assert "nis_altimeter" in rows[0] and "pos_radial_rmse_m" in rows[0]
    png = res.plot(tmp_path / "tune.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = res.table()
    assert "accel_noise_psd" in table and "base (recorded) configuration: rank 1" in table


@pytest.mark.ros
def test_optimize_in_log_space(run_dir, tmp_path):
    """One parameter spanning decades: bounded Brent in log10 space, within the budget and bounds."""
    res = tune(run_dir, optimize={"accel_noise_psd": (1e-15, 1e-9)}, workers=1, max_evals=6,
               include_base=False)
    assert res.optimizer["method"] == "minimize_scalar(bounded)"
    assert res.optimizer["log10_space"] == {"accel_noise_psd": True}
    qs = np.array([r["params"]["accel_noise_psd"] for r in res.rows])
    assert 1 <= len(qs) <= 6 and np.all((qs >= 1e-15) & (qs <= 1e-9))
    assert np.ptp(np.log10(qs)) > 1.0                      # the search moves in decades
    scores = [r["score"] for r in res.rows]
    assert scores == sorted(scores)
    out = res.save(tmp_path / "tune")
    assert all(p.is_file() for p in out.values())


def test_parse_grid_and_optimize():
    assert parse_grid(["accel_noise_psd=1e-13,1e-12", "gate_sigma=4:6:3"]) == {
        "accel_noise_psd": [1e-13, 1e-12], "gate_sigma": [4.0, 5.0, 6.0]}
    q = parse_grid(["nav_filter.accel_noise_psd=1e-14:1e-10:5"])["accel_noise_psd"]
    assert np.allclose(np.log10(q), [-14, -13, -12, -11, -10])     # hi/lo >= 100: log-spaced
    assert parse_optimize(["accel_noise_psd=1e-14:1e-10"]) == {"accel_noise_psd": (1e-14, 1e-10)}
    # every numeric NavigatorConfig field is tunable, including the sigma-point and H-infinity
    # weights of the filter_type estimators and the burn-slot / design-smoother settings
    assert set(TUNABLE_PARAMETERS) == {"accel_noise_psd", "gate_sigma", "ukf_alpha", "ukf_beta",
                                       "ukf_kappa", "hinf_alpha_inf", "hinf_rho",
                                       "unmetered_burn_sigma_m_s", "smoother_rtol"}


@pytest.mark.parametrize("items, message", [
    (["accel_noise_psd="], "--grid accel_noise_psd: no values"),
    (["accel_noise_psd=,"], "--grid accel_noise_psd: no values"),
    (["accel_noise=1e-12"], "--grid accel_noise: unknown parameter 'accel_noise'; tunable nav_filter "
                            "parameters: accel_noise_psd, gate_sigma, "),
    (["accel_noise_psd=1e-12,big"], "--grid accel_noise_psd: non-numeric value 'big'"),
    (["accel_noise_psd"], "expected param=v1,v2"),
])
def test_parse_grid_errors(items, message):
    with pytest.raises(TuneError, match=message.replace("(", r"\(")):
        parse_grid(items)


@pytest.mark.parametrize("items, message", [
    (["accel_noise_psd=1e-10:1e-14"], "--optimize accel_noise_psd: lo 1e-10 >= hi 1e-14"),
    (["gate_sigma=5:5"], "--optimize gate_sigma: lo 5 >= hi 5"),
    (["gate_sigma=a:5"], "--optimize gate_sigma: non-numeric value 'a'"),
    (["sensors=1:2"], "unknown parameter 'sensors'"),
    (["gate_sigma=5"], "expected param=lo:hi"),
])
def test_parse_optimize_errors(items, message):
    with pytest.raises(TuneError, match=message):
        parse_optimize(items)


def test_tune_argument_errors(tmp_path):
    """Checked before the bag is read (the path need not exist)."""
    nope = tmp_path / "nope"
    with pytest.raises(TuneError, match="--grid accel_noise_psd: no values"):
        tune(nope, grid={"accel_noise_psd": []})
    with pytest.raises(TuneError, match="unknown parameter 'q'"):
        tune(nope, grid={"q": [1.0]})
    with pytest.raises(TuneError, match="lo 2 >= hi 1"):
        tune(nope, optimize={"gate_sigma": (2.0, 1.0)})
    with pytest.raises(TuneError, match="both --grid and --optimize"):
        tune(nope, grid={"gate_sigma": [4.0]}, optimize={"gate_sigma": (3.0, 6.0)})
    with pytest.raises(TuneError, match="nothing to tune"):
        tune(nope)
    with pytest.raises(FileNotFoundError, match="nope"):
        tune(nope, grid={"gate_sigma": [4.0]})


def test_objective_value():
    ok = {"position_rmse_m": 0.05, "nees_mean": 3.5, "nees_dof": 6}
    assert objective_value(ok) == (0.05, 1.0)                       # within x2 of n: free
    hot = {"position_rmse_m": 0.05, "nees_mean": 6 * 8.0, "nees_dof": 6}
    score, pen = objective_value(hot)                               # 4x beyond the band: x2
    assert pen == pytest.approx(2.0) and score == pytest.approx(0.1)
    assert objective_value(hot, objective="position_rmse") == (0.05, 1.0)
    assert objective_value({"position_rmse_m": float("nan")})[0] == float("inf")
