"""Takahashi (2022) §6.2.2-§6.2.3 end-to-end at Bennu, offline: checks E1 (approach) and E2
(event-driven close hovering and terminator-orbit insertion).

Notes ``takahashi_2022_autonomous_exploration.md`` §5.5, §1.6, §2, §3, §4.2-§4.3. Each run is
:func:`gnc_nodes.experiments.onboard_campaign.run_campaign` with the §6.2.1 fidelity split:

* truth: elliptic Hill frame of Bennu's orbit (A = 1.126 AU, E = 0.2, perihelion at t = 0),
  5×5 spherical harmonics of the constant-density shape (``--shape``, default
  ``../shared/data/shapes/bennu_1474.obj``; the thesis's ref. [62] coefficients are not
  printed) on the real pole (69°, −83°) spinning at 4.29 h, solar tide, box-wing SRP of the
  asteroid-pointing spacecraft (:func:`~gnc_nodes.models.small_bodies.bennu_truth_dynamics`);
* filter: elliptic Hill + point mass μ̂ + solar tide + cannonball SRP Ĉ_SRP × P0(1+ρ)/B
  (B = 63 kg/m², exact form Eq. 2.8), on the 13-element state; the truth SRP is box-wing, so
  "C_SRP = 1" is the cannonball-equivalent and the estimate is biased by the attitude-
  dependent difference (the thesis's off-axis C_SRP bias);
* guidance on the filter model at the estimate (deviation: see the onboard_campaign docstring).

E1 (``bennu_e1_approach.yaml``): r0 = [−500, −1000, 0] km, v0 = [0, 2, 0] m/s, Tab. 6.3 prior
σ_r = 10 km, σ_v = 10 cm/s, σ_CSRP = 0.5, σ_μ = 5 μ, σ_R a [GAP] of the notes, read as 0.5 R
(the T1 value); 6° camera switching to the 60° one when the body no longer fits; Gates
σ_c = 1 mm/s; five 5-day approach burns from day 5 (Eq. 6.6), then 2-day hovers at
x = −10 km; 50 days. Check: every run reaches the home position, with "a few overshoots at the
x = −10 km surface (large μ error) recovered by the contingency burn" (notes §5.5) — here: all
five approach burns and at least 5 hover burns flown and the truth within
``HOME_TOLERANCE_M`` of [−10, 0, 0] km at each of the last ``settled_hovers`` = 5 hover burns
(the last 10 days: the run has reached home and stays). The stricter reading, within 1 km at
every hover burn after the first (an overshoot after the first hover burn counts as a
failure), is reported beside it (``home_every_hover``).

E2 (``bennu_e2_tab_6_5.yaml``): r0 = [−10.0, 0.144, −0.0764] km, v0 = [−1.08e-2, −1.55e-3,
−5.39e-5] m/s, Tab. 6.4 prior with the velocity in cm/s (notes [GAP]: 0.141 and 0.2 mm/s, as
in Tab. 6.8) and σ_R = 7.07e-4 km (0.707 m); 60° camera; Gates σ_c = 1 mm/s; the 19 rows of
Tab. 6.5 then 2 days of terminator-orbit coast (a = 1.5 km). Checks: every run completes the
table; mean total ΔV 2.759 m/s ± 10 % (Fig. 6.15).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gnc_nodes.estimation.parameter_state import ParameterStateDynamics
from gnc_nodes.experiments.onboard_campaign import DAY_S, CampaignConfig, run_campaign
from gnc_nodes.experiments.parallel import collect_cases
from gnc_nodes.models.centroid_camera import NARROW_CAMERA, WIDE_CAMERA
from gnc_nodes.models.dv_meter import GATES_APPROACH
from gnc_nodes.models.hill import MU_SUN_IAU_M3S2, SolarTide
from gnc_nodes.models.small_bodies import BENNU, bennu_gravity_field, bennu_truth_dynamics

__all__ = ["TABLES", "THESIS_E2_MEAN_DV_M_S", "HOME_M", "HOME_TOLERANCE_M", "default_shape_path",
           "bennu_onboard_dynamics", "e1_config", "e2_config", "home_reached", "main"]

ROOT = Path(__file__).resolve().parents[2]
TABLES = {"e1": ROOT / "scenarios" / "command_tables" / "bennu_e1_approach.yaml",
          "e2": ROOT / "scenarios" / "command_tables" / "bennu_e2_tab_6_5.yaml"}
#: Fig. 6.15: mean total ΔV of the 1000 E2 runs [m/s] (notes §5.5, tolerance ±10 %).
THESIS_E2_MEAN_DV_M_S = 2.759
#: Home position (Hayabusa2-style, §6.1.1) and how close a hover burn must be to count [m].
HOME_M = np.array([-10000.0, 0.0, 0.0])
HOME_TOLERANCE_M = 1000.0
KM = 1000.0


def default_shape_path() -> Path:
    """The shared Bennu shape next to the repository (CI has it), ``../shared/data/shapes``."""
    return ROOT.parent / "shared" / "data" / "shapes" / "bennu_1474.obj"


def bennu_onboard_dynamics(shape_path=None, degree=5):
    """(truth, filter) dynamics of §6.2.1 (see the module docstring)."""
    path = Path(shape_path) if shape_path is not None else default_shape_path()
    if not path.is_file():
        raise FileNotFoundError(f"Bennu shape model not found: {path} (pass --shape PATH to an "
                                "OBJ such as ../shared/data/shapes/bennu_1474.obj)")
    truth = bennu_truth_dynamics(gravity=bennu_gravity_field(str(path), degree))
    onboard = ParameterStateDynamics(BENNU.orbit(), BENNU.spacecraft.cannonball_accel_1au_m_s2,
                                     [SolarTide(MU_SUN_IAU_M3S2)])
    return truth, onboard


def _common(truth, onboard, **kw):
    return dict(truth=truth, filter_dynamics=onboard, true_radius_m=BENNU.mean_radius_m,
                true_mu_m3s2=BENNU.mu_m3s2, gates=GATES_APPROACH,
                impact_radius_m=1.2 * BENNU.mean_radius_m, **kw)


def e1_config(truth, onboard, seed=0, days=50.0) -> CampaignConfig:
    """E1 run (module docstring)."""
    sig = [10 * KM] * 3 + [0.1] * 3 + [0.5, 0.5 * BENNU.mean_radius_m, 5.0 * BENNU.mu_m3s2]
    return CampaignConfig(**_common(truth, onboard), r0_m=[-500 * KM, -1000 * KM, 0.0],
                          v0_m_s=[0.0, 2.0, 0.0], prior_sigma=sig, table=TABLES["e1"], days=days,
                          seed=seed, cameras=(NARROW_CAMERA, WIDE_CAMERA),
                          first_time_event_epoch_s=0.0, horizon_s=6 * DAY_S,
                          escape_radius_m=5000 * KM)


def e2_config(truth, onboard, seed=0, days=175.0, table=None) -> CampaignConfig:
    """E2 run (module docstring); ``table`` overrides Tab. 6.5 (e.g. its first rows in tests)."""
    sig = [31.6, 1.0, 1.0, 1.41e-4, 2.0e-4, 2.0e-4, 1e-2, 0.707, 3.85e-2 * BENNU.mu_m3s2]
    return CampaignConfig(**_common(truth, onboard), r0_m=[-10.0 * KM, 144.0, -76.4],
                          v0_m_s=[-1.08e-2, -1.55e-3, -5.39e-5], prior_sigma=sig,
                          table=TABLES["e2"] if table is None else table, days=days, seed=seed,
                          cameras=(WIDE_CAMERA,), escape_radius_m=50 * KM)


def home_reached(result, n_approach=5, min_hovers=5, settled_hovers=5,
                 every_hover=False) -> bool:
    """E1 success (module docstring): the approach burns and ≥ min_hovers hover burns flown,
    and the truth within HOME_TOLERANCE_M of home at each of the last ``settled_hovers``
    hover burns; every_hover: at each hover burn after the first instead (the stricter
    reading, which counts a recovered overshoot as a failure)."""
    approach = [b for b in result.burns if b.maneuver == "approach"]
    hovers = [b for b in result.burns if b.maneuver == "hover"]
    if result.failure not in ("", "time limit") or len(approach) < n_approach \
            or len(hovers) < min_hovers:
        return False
    judged = hovers[1:] if every_hover else hovers[-settled_hovers:]
    return all(d <= HOME_TOLERANCE_M for d in _true_offsets(result, judged))


def _true_offsets(result, burns):
    """True distance to home at each burn (the nearest recorded image before it)."""
    out = []
    for b in burns:
        i = int(np.searchsorted(result.image_times_s, b.time_s)) - 1
        out.append(float(np.linalg.norm(result.true_position_m[max(i, 0)] - HOME_M)))
    return out


# ----------------------------------------------------------------------------- CLI
_DYNAMICS = {}


def _run_case(case):
    name, seed, days, shape, plots_dir = case
    if shape not in _DYNAMICS:
        _DYNAMICS[shape] = bennu_onboard_dynamics(shape)
    truth, onboard = _DYNAMICS[shape]
    cfg = (e1_config if name == "e1" else e2_config)(truth, onboard, seed=seed,
                                                    **({} if days is None else {"days": days}))
    res = run_campaign(cfg)
    s = res.summary()
    s["case"] = name
    if plots_dir is not None:
        from gnc_nodes.analysis.campaign_plots import make_campaign_plots
        s["plots"] = [str(p) for p in make_campaign_plots(res, plots_dir, f"{name}_seed{seed}")]
    if name == "e1":
        s["home_reached"] = home_reached(res)
        s["home_every_hover"] = home_reached(res, every_hover=True)
        hovers = [b for b in res.burns if b.maneuver == "hover"]
        offs = _true_offsets(res, hovers[1:])
        s["home_offset_max_m"] = max(offs) if offs else float("nan")
    return s


def format_results(summaries) -> str:
    """Campaign table next to the thesis's E1 / E2 figures."""
    lines = []
    for name in ("e1", "e2"):
        runs = [s for s in summaries if s["case"] == name]
        if not runs:
            continue
        dv = np.array([s["total_dv_m_s"] for s in runs])
        lines.append(f"{name.upper()}: {len(runs)} run(s)")
        lines.append(f"  total dV mean {dv.mean():.4f} m/s (min {dv.min():.4f}, max {dv.max():.4f})"
                     + (f"; thesis mean {THESIS_E2_MEAN_DV_M_S} m/s (Fig. 6.15), diff "
                        f"{100 * (dv.mean() / THESIS_E2_MEAN_DV_M_S - 1):+.1f} %" if name == "e2" else ""))
        if name == "e1":
            ok = sum(s["home_reached"] for s in runs)
            strict = sum(s.get("home_every_hover", s["home_reached"]) for s in runs)
            lines.append(f"  reached home (last 5 hover burns within 1 km): {ok}/{len(runs)} "
                         f"(thesis: every run); within 1 km at every hover burn after the "
                         f"first: {strict}/{len(runs)}; worst home offset at a hover burn "
                         f"{max(s['home_offset_max_m'] for s in runs):.0f} m")
        else:
            ok = sum(s["completed"] for s in runs)
            lines.append(f"  completed the table: {ok}/{len(runs)} (thesis: all 1000 runs); "
                         f"failures: {sorted({s['failure'] for s in runs if s['failure']}) or 'none'}")
        srcs = {}
        for s in runs:
            for k, v in s["burns_by_source"].items():
                srcs[k] = srcs.get(k, 0) + v
        lines.append(f"  burns by trigger: {srcs}")
        for key, label, scale, unit in (("position_error_final_m", "final |r err|", 1, "m"),
                                        ("sigma_csrp_final", "final sig C_SRP", 100, "%"),
                                        ("sigma_radius_rel_final", "final sig R/R", 100, "%"),
                                        ("sigma_mu_rel_final", "final sig mu/mu", 100, "%"),
                                        ("nees_mean", "mean NEES (9 dof)", 1, "")):
            vals = np.array([s[key] for s in runs]) * scale
            lines.append(f"  {label:18s} mean {vals.mean():.4g} {unit}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """CLI: ``gnc reproduce bennu-campaign [--case e1 e2] [--runs N] [--seed S] [--days D]
    [--shape OBJ] [--jobs J] [--json FILE]``."""
    parser = argparse.ArgumentParser(prog="gnc reproduce bennu-campaign",
                                     description="Takahashi (2022) §6.2.2-§6.2.3 at Bennu: E1 "
                                                 "approach, E2 event-driven hovering + TOI")
    parser.add_argument("--case", nargs="+", choices=("e1", "e2"), default=["e1", "e2"])
    parser.add_argument("--runs", type=int, default=1, help="Monte Carlo runs per case")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first run")
    parser.add_argument("--days", type=float, default=None,
                        help="time limit [days] (default: 50 for E1, 175 for E2)")
    parser.add_argument("--shape", default=None, help="Bennu OBJ (default: ../shared/data/shapes/"
                                                      "bennu_1474.obj next to the repository)")
    parser.add_argument("--jobs", type=int, default=None, help="parallel processes (default: all cores)")
    parser.add_argument("--json", default=None, help="write the per-run summaries to this file")
    parser.add_argument("--plots", default=None, metavar="DIR",
                        help="write trajectory / error / command-timeline PNGs of each run here")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be >= 1")
    shape = str(args.shape or default_shape_path())
    try:
        bennu_onboard_dynamics(shape)        # fail fast on a missing shape
    except FileNotFoundError as exc:
        parser.error(str(exc))
    cases = [(c, args.seed + k, args.days, shape, args.plots)
             for c in args.case for k in range(args.runs)]
    summaries = collect_cases(
        _run_case, cases, args.jobs, lambda s: (
            f"{s['case']} seed {s['seed']}: {'completed' if s['completed'] else s['failure']}, "
            f"{s['n_burns']} burns, total dV {s['total_dv_m_s']:.4f} m/s, end day "
            f"{s['end_day']:.1f}, wall {s['wall_s']:.0f} s"), "run(s)", args.json)
    print(format_results(summaries))
    return 0
