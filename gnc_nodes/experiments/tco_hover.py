"""Takahashi (2022) §6.3.1, TCO analysis 1 (check T1): fixed hovering at 2006 RH120, 300 days.

Notes ``takahashi_2022_autonomous_exploration.md`` §5.6 T1, §3.1-§3.3, §2, §1.5, §8. Pure
numpy/scipy, no ROS. One run, flown by :func:`gnc_nodes.experiments.onboard_campaign.run_campaign`
with a time-triggered command table (:func:`t1_table`; truth = filter model at the true
parameters):

* **dynamics** (truth = filter, §6.3): Eq. 2.28 in the Hill frame of the Earth's heliocentric
  orbit, i.e. frame kinematics + solar tide + C_SRP × cannonball SRP (M/A = 50 kg/m², ρ = 0.4,
  1.2768e-7 m/s² at 1 AU) + μ × point mass (+ the Earth's gravity gradient when an ephemeris is
  given), on the 13-element state of :mod:`gnc_nodes.estimation.parameter_state`. True
  C_SRP = 1, R = 2.5 m, μ = 8.7366e-6 m³/s² (Eqs. 6.9-6.11).
* **stand-in for the TCO ephemeris**: Eq. 2.28's gravity-gradient term needs r*(t), the TCO's
  geocentric position propagated from a JPL Horizons state of 2006-10-01 that the thesis does
  not print (notes §1.5 [GAP]). The default run therefore has **no Earth gravity gradient**
  (``earth_ephemeris=None``): the frame is the Earth's orbit taken circular at 1 AU
  (:data:`gnc_nodes.models.small_bodies.TCO_2006_RH120`), and the spacecraft sees SRP, the solar
  tide and the TCO's gravity. :class:`EarthGravityGradient` takes an ephemeris callable when
  one becomes available. Consequence: the stand-in's ΔV is close to the SRP floor at every
  distance, whereas the thesis's 10-km case pays ≈ 1.5 % more for the Earth gradient
  (Tab. 6.9: 3.3575 vs 3.3104 m/s at 1 km); the solar tide at 10 km *reduces* the hover
  acceleration by 3n²d/a_SRP ≈ 0.9 %.
* **start** (§6.3.1): nominal r = [−d_hov, 0, 0], v = [−1, 0, 0] cm/s; the truth is the nominal
  plus N(0, Tab. 6.8) in r and v; the filter's C_SRP, R, μ are drawn about the truth with the
  Tab. 6.8 σ (0.01, 0.5 R, 5 μ; an R draw below 0.05 R is redrawn, since a radius must be > 0).
* **sensors**: the 6° / 1000 px camera (IFOV 0.105 mrad, Tab. 6.7) through
  :class:`~gnc_nodes.models.centroid_camera.CentroidCameraModel` (r_ref = 1 km, the model's
  default); images every Δt = 2 h and at τ − 2δt, τ − δt, τ + δt around each burn
  (δt = 30 min, §6.1.2): after a burn the 2-h grid restarts at τ + δt.
* **burns**: one per day at τ_k = k days (k = 1 … days − 1; the run ends at t = days), each a
  1-day transfer back to the hover point, designed at τ − 2δt from the estimate propagated to τ
  with the estimated C_SRP and μ by :func:`gnc_nodes.flight.tpbvp.solve_tpbvp`; executed with
  Gates errors (σ_c = 0.1 mm/s, σ_p = 1 %) and σ_τ = 60 s (:data:`~gnc_nodes.models.dv_meter.GATES_TCO`,
  :func:`~gnc_nodes.models.dv_meter.execute_burn`), read by the TCO ΔV meter (0.1 mm/s, 1 %,
  60 s) and inserted into the filter as the a priori (ΔV, τ) slot (not a measurement update).
* **filter**: the library :class:`~gnc_nodes.estimation.filters.EKF` per image (4-vector
  centroid form, R = σ_θ² I), SNC σ = 1e-11 km/s² = 1e-8 m/s² (Tab. 6.7). ``design="smoother"``
  (default; the thesis's IKF, §3.3) designs each burn from the
  :func:`~gnc_nodes.estimation.smoother.iterated_smoother` solution of the arc from the previous
  burn's τ − δt (a priori: the filter there, with the burn's slot inserted) to τ − 2δt, iterated
  until the post-fit residual RMS changes by < 1e-4, and the EKF **restarts from that
  solution** (a reading: the thesis says only that the IKF solution designs the ΔV). Why: on
  this problem the EKF alone drifts to a biased range (measured here: over 24 coasting 36-h
  arcs at 1 km its range error averaged +0.45 σ, the IKF's −0.1 σ; over 8 days of hovering
  the 9-state NEES of the EKF alone grew to ≈ 15 for 9 dof, all runs on the same side), which
  is the failure the thesis cites for the IKF. ``design="ekf"`` uses the EKF alone.

Recorded (:class:`HoverResult`): total ΔV (executed |ΔV| summed), range error |r̂| − |r| and its
1σ (r̂ᵀ P_rr r̂)^½ at each image, σ_CSRP, σ_R / R, σ_μ / μ. The thesis reports
(Tab. 6.9, §6.3.1): ΔV 3.3575 / 3.3104 / 3.3171 m/s at 10 km / 1 km / 100 m (±3 % in the
notes), range error ≈ 400 m at 10 km and ≈ 5 m at 100 m, σ_CSRP best ≈ 0.5 % (better farther),
σ_R best ≈ 0.3 % (better closer), μ not reduced at 1 km, ≈ 200 % at 100 m.

Measured with this module (300 days, seed 0, ``design="smoother"``, 299 burns; 11-14 min wall
per case on a shared 2-core machine):

=========  ============  ========  ===============  ==========  =======  =======  =======
d_hov      total ΔV m/s  Tab. 6.9  range err RMS*   1σ range    σ_CSRP   σ_R/R    σ_μ/μ
=========  ============  ========  ===============  ==========  =======  =======  =======
10 km      3.2669        3.3575    573 m (~400 m)   433 m       0.15 %   1.17 %   500 %
1 km       3.2937        3.3104    22 m             22 m        0.15 %   0.37 %   500 %
100 m      3.3054        3.3171    3.9 m (~5 m)     2.9 m       0.49 %   0.19 %   194 %
=========  ============  ========  ===============  ==========  =======  =======  =======

(*) over the last 100 days. ΔV within −2.7 / −0.5 / −0.35 % of Tab. 6.9: the 10-km deficit is
the stand-in's missing Earth gradient plus the solar tide (floor × (1 − 3n²d/a_SRP) × 299/300
= 3.268 m/s); one burn fewer than a 300-burn count is −0.33 % everywhere. σ_CSRP reaches the
thesis's 0.5 % after ≈ 30 days at 10 km and 1 km and keeps falling to 0.15 % (the thesis's
"best ≈ 0.5 %" is ≈ 3× higher); at 100 m it ends at 0.49 %. 9-state NEES averaged over each run:
9.5 / 6.0 / 8.7 (9 dof). Seeds 1 and 2: 10 km ΔV 3.2704 / 3.2756 m/s, range error RMS 794 /
463 m (NEES 8.5 / 10.9); seed 1 at 1 km 3.2942 m/s, 19 m; at 100 m 3.3056 m/s, 3.5 m.
``design="ekf"`` (no IKF reset) at 1 km, seed 0: ΔV 3.3024 m/s but range error 179 m against a
1σ of 19 m, R off by 21 %, NEES 734: the EKF bias the IKF is there to remove.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import numpy as np

from gnc_nodes.estimation.parameter_state import ParameterStateDynamics, pack_state
from gnc_nodes.experiments.onboard_campaign import CampaignConfig, run_campaign
from gnc_nodes.experiments.parallel import collect_cases
from gnc_nodes.models.centroid_camera import NARROW_CAMERA, Camera
from gnc_nodes.models.dv_meter import GATES_TCO, SIGMA_TAU_S, TCO_DV_METER, DvMeter, GatesModel
from gnc_nodes.models.hill import AccelerationTerm, SolarTide
from gnc_nodes.models.small_bodies import MU_SUN_IAU_M3S2, TCO_2006_RH120

__all__ = ["THESIS_TOTAL_DV_M_S", "THESIS_RANGE_ERROR_M", "MU_EARTH_M3S2", "EarthGravityGradient",
           "tco_dynamics", "tab_6_8_sigmas", "t1_table", "campaign_config", "HoverConfig", "HoverResult", "run_hover",
           "srp_floor_dv_m_s", "format_results", "main"]

#: Tab. 6.9, total ΔV for 300 days of hovering [m/s] by hover distance [m].
THESIS_TOTAL_DV_M_S = {10000.0: 3.3575, 1000.0: 3.3104, 100.0: 3.3171}
#: §6.3.1, range error read from the text ("about 400 m", "as small as 5 m") [m].
THESIS_RANGE_ERROR_M = {10000.0: 400.0, 100.0: 5.0}
#: Earth GM [m³/s²] (IAU/WGS-84; the thesis prints none).
MU_EARTH_M3S2 = 3.986004418e14
DAY_S = 86400.0


class EarthGravityGradient(AccelerationTerm):
    """Linearised Earth gravity gradient of Eq. 2.27: −(μ_e/|r*|³)(I − 3 r̂* r̂*ᵀ) r.

    ephemeris: callable t [s] -> r* (3,) [m], the TCO's position relative to the Earth in the
    Hill frame (pre-propagated Eq. 2.25 from a Horizons state, not in the notes). Linear in r,
    no estimated parameter: a fixed term of :class:`ParameterStateDynamics`.
    """

    def __init__(self, ephemeris, mu_earth_m3s2=MU_EARTH_M3S2):
        self.ephemeris = ephemeris
        self.mu = float(mu_earth_m3s2)

    def _matrix(self, t):
        rs = np.asarray(self.ephemeris(t), float).reshape(3)
        d = float(np.linalg.norm(rs))
        u = rs / d
        return -(self.mu / d**3) * (np.eye(3) - 3.0 * np.outer(u, u))

    def acceleration(self, t, r, v, orbit):
        return r @ self._matrix(t).T

    def partials(self, t, r, v, orbit):
        return np.broadcast_to(self._matrix(t), (len(r), 3, 3)).copy(), None


def tco_dynamics(body=TCO_2006_RH120, earth_ephemeris=None, rtol=1e-10, atol=1e-12):
    """Eq. 2.28 on the 13-state: Hill frame (circular 1 AU) + solar tide + C_SRP SRP + μ point
    mass (+ Earth gravity gradient when ``earth_ephemeris`` is given; see the module docstring)."""
    fixed = [SolarTide(MU_SUN_IAU_M3S2)]
    if earth_ephemeris is not None:
        fixed.append(EarthGravityGradient(earth_ephemeris))
    return ParameterStateDynamics(body.orbit(), body.spacecraft.cannonball_accel_1au_m_s2,
                                  fixed, rtol, atol)


def tab_6_8_sigmas(body=TCO_2006_RH120):
    """Tab. 6.8 a priori 1σ (9,) of [r (m), v (m/s), C_SRP, R (m), μ (m³/s²)]."""
    return np.array([31.0, 1.0, 1.0, 1.4e-4, 2e-4, 2e-4, 0.01,
                     0.5 * body.mean_radius_m, 5.0 * body.mu_m3s2])


def srp_floor_dv_m_s(duration_s, body=TCO_2006_RH120):
    """∫ a_SRP dt at 1 AU [m/s] (check A1: 300 days → 3.3095 m/s)."""
    return body.spacecraft.cannonball_accel_1au_m_s2 * duration_s


@dataclass
class HoverConfig:
    """One T1 run. distance_m d_hov [m]; days simulated; seed of the run's Generator."""

    distance_m: float = 1000.0
    days: int = 300
    seed: int = 0
    design: str = "smoother"               # "smoother" (IKF, §3.3) or "ekf"
    image_interval_s: float = 7200.0       # Δt
    small_interval_s: float = 1800.0       # δt
    sigma_snc_m_s2: float = 1e-8           # Tab. 6.7: 1e-11 km/s²
    camera: Camera = NARROW_CAMERA
    gates: GatesModel = GATES_TCO
    sigma_tau_ctrl_s: float = SIGMA_TAU_S
    dv_meter: DvMeter = TCO_DV_METER
    smoother_iterations: int = 6
    smoother_rtol: float = 1e-4            # post-fit residual RMS change that ends the iteration
    earth_ephemeris: object = None


@dataclass
class HoverResult:
    """Outcome of :func:`run_hover` (SI). Per-image arrays share ``image_times_s``."""

    config: HoverConfig
    burn_times_s: np.ndarray
    dv_executed_m_s: np.ndarray            # (n_burns, 3)
    dv_commanded_m_s: np.ndarray
    image_times_s: np.ndarray
    range_error_m: np.ndarray              # |r̂| − |r|
    range_sigma_m: np.ndarray              # (r̂ᵀ P_rr r̂)^½ / |r̂|
    position_error_m: np.ndarray           # (n_images, 3)
    sigma_params: np.ndarray               # (n_images, 3): σ_CSRP, σ_R / R, σ_μ / μ
    param_errors: np.ndarray               # (n_images, 3): C_SRP − 1, (R̂ − R)/R, (μ̂ − μ)/μ
    hover_offset_m: np.ndarray             # true |r − r_hover| at each burn
    nees: np.ndarray                       # NEES of [r, v, C_SRP, R, μ] (9 dof) at each image
    wall_s: float = 0.0
    smoother_iterations: list = field(default_factory=list)

    @property
    def total_dv_m_s(self) -> float:
        return float(np.linalg.norm(self.dv_executed_m_s, axis=1).sum())

    @property
    def n_burns(self) -> int:
        return len(self.burn_times_s)

    def tail(self, values, days=None):
        """Values over the last ``days`` (default: the last third of the run)."""
        d = self.config.days / 3.0 if days is None else days
        return values[self.image_times_s >= self.config.days * DAY_S - d * DAY_S]

    def summary(self) -> dict:
        """Headline numbers (floats): total ΔV, range error (final, RMS of the last third),
        final 1σ range, final σ_CSRP, σ_R/R, σ_μ/μ, mean hover offset at the burns."""
        tail_err = self.tail(self.range_error_m)
        return {
            "distance_m": self.config.distance_m, "days": self.config.days,
            "seed": self.config.seed, "n_burns": self.n_burns, "total_dv_m_s": self.total_dv_m_s,
            "srp_floor_m_s": srp_floor_dv_m_s(self.config.days * DAY_S),
            "range_error_final_m": float(self.range_error_m[-1]),
            "range_error_rms_m": float(np.sqrt(np.mean(tail_err**2))),
            "range_sigma_final_m": float(self.range_sigma_m[-1]),
            "sigma_csrp_final": float(self.sigma_params[-1, 0]),
            "sigma_radius_rel_final": float(self.sigma_params[-1, 1]),
            "sigma_mu_rel_final": float(self.sigma_params[-1, 2]),
            "csrp_error_final": float(self.param_errors[-1, 0]),
            "radius_error_rel_final": float(self.param_errors[-1, 1]),
            "hover_offset_mean_m": float(np.mean(self.hover_offset_m)),
            "wall_s": self.wall_s,
        }


def t1_table(distance_m, days):
    """The T1 command table: a 1-day transfer back to [−d_hov, 0, 0] every day, days − 1 times."""
    return {"rows": [{"event": {"type": "time", "after_previous_burn_s": DAY_S},
                      "maneuver": {"type": "hover", "point_m": [-float(distance_m), 0.0, 0.0],
                                   "duration_s": DAY_S},
                      "repetitions": int(days) - 1, "note": "T1: daily hover burn"}]}


def campaign_config(config: HoverConfig) -> CampaignConfig:
    """The T1 run as an onboard campaign (truth = filter dynamics at the true parameters)."""
    body = TCO_2006_RH120
    dyn = tco_dynamics(body, config.earth_ephemeris)
    truth = dyn.hill_dynamics(pack_state(np.zeros(3), np.zeros(3), 1.0, body.mean_radius_m,
                                         body.mu_m3s2))
    return CampaignConfig(
        truth=truth, filter_dynamics=dyn, true_radius_m=body.mean_radius_m,
        true_mu_m3s2=body.mu_m3s2, r0_m=[-config.distance_m, 0.0, 0.0], v0_m_s=[-1e-2, 0.0, 0.0],
        prior_sigma=tab_6_8_sigmas(body), table=t1_table(config.distance_m, config.days),
        days=config.days, seed=config.seed, first_time_event_epoch_s=0.0,
        cameras=(config.camera,), gates=config.gates, sigma_tau_ctrl_s=config.sigma_tau_ctrl_s,
        dv_meter=config.dv_meter, sigma_snc_m_s2=config.sigma_snc_m_s2,
        image_interval_s=config.image_interval_s, small_interval_s=config.small_interval_s,
        design=config.design, smoother_iterations=config.smoother_iterations,
        smoother_rtol=config.smoother_rtol, coast_after_table_s=DAY_S, tpbvp_tol_m=1e-5)


def run_hover(config: HoverConfig = HoverConfig()) -> HoverResult:
    """Fly one T1 case (see the module docstring); deterministic for a given config."""
    if config.design not in ("smoother", "ekf"):
        raise ValueError(f"design must be 'smoother' or 'ekf', not {config.design!r}")
    res = run_campaign(campaign_config(config))
    if res.failure:
        raise RuntimeError(f"T1 run {config} ended early: {res.failure}")
    r_hover = np.array([-config.distance_m, 0.0, 0.0])
    r_est = res.true_position_m + res.position_error_m
    r_hat = r_est / np.linalg.norm(r_est, axis=1)[:, None]
    range_sigma = np.sqrt(np.einsum("ni,nij,nj->n", r_hat, res.position_covariance_m2, r_hat))
    return HoverResult(
        config=config, burn_times_s=np.array([b.time_s for b in res.burns]),
        dv_executed_m_s=np.array([b.dv_executed_m_s for b in res.burns]).reshape(-1, 3),
        dv_commanded_m_s=np.array([b.dv_commanded_m_s for b in res.burns]).reshape(-1, 3),
        image_times_s=res.image_times_s,
        range_error_m=np.linalg.norm(r_est, axis=1) - np.linalg.norm(res.true_position_m, axis=1),
        range_sigma_m=range_sigma, position_error_m=res.position_error_m,
        sigma_params=res.param_sigmas, param_errors=res.param_errors,
        hover_offset_m=np.array([np.linalg.norm(b.true_state[:3] - r_hover) for b in res.burns]),
        nees=res.nees, wall_s=res.wall_s, smoother_iterations=res.smoother_iterations)


def format_results(summaries) -> str:
    """Table of :meth:`HoverResult.summary` dicts next to Tab. 6.9 / §6.3.1."""
    lines = [f"{'d_hov':>7} {'days':>4} {'runs':>4} {'total dV m/s':>13} {'thesis':>7} {'diff':>7} "
             f"{'SRP floor':>9} {'range err m':>12} {'(thesis)':>8} {'1sig rng m':>10} "
             f"{'sig C_SRP':>9} {'sig R/R':>8} {'sig mu/mu':>9}"]
    by_distance = {}
    for s in summaries:
        by_distance.setdefault(s["distance_m"], []).append(s)
    for d, runs in sorted(by_distance.items(), reverse=True):
        dv = np.array([s["total_dv_m_s"] for s in runs])
        days = runs[0]["days"]
        thesis = THESIS_TOTAL_DV_M_S.get(d)
        # Tab. 6.9 is for 300 days; scale to a shorter run for the comparison column.
        ref = None if thesis is None else thesis * days / 300.0
        diff = "" if ref is None else f"{100.0 * (dv.mean() - ref) / ref:+6.2f}%"
        rng_err = np.sqrt(np.mean([s["range_error_rms_m"] ** 2 for s in runs]))
        th_rng = THESIS_RANGE_ERROR_M.get(d)
        lines.append(
            f"{d:7.0f} {days:4d} {len(runs):4d} {dv.mean():13.4f} "
            f"{'' if ref is None else f'{ref:.4f}':>7} {diff:>7} {runs[0]['srp_floor_m_s']:9.4f} "
            f"{rng_err:12.2f} {'' if th_rng is None else f'{th_rng:.0f}':>8} "
            f"{np.mean([s['range_sigma_final_m'] for s in runs]):10.2f} "
            f"{100 * np.mean([s['sigma_csrp_final'] for s in runs]):8.3f}% "
            f"{100 * np.mean([s['sigma_radius_rel_final'] for s in runs]):7.3f}% "
            f"{100 * np.mean([s['sigma_mu_rel_final'] for s in runs]):8.1f}%")
    lines.append("thesis (Tab. 6.9, §6.3.1): dV 3.3575 / 3.3104 / 3.3171 m/s (10 km / 1 km / 100 m, "
                 "300 d); range error ~400 m (10 km), ~5 m (100 m); sig C_SRP best ~0.5 %; "
                 "sig R best ~0.3 %; mu not reduced at 1 km, ~200 % at 100 m. Range error column: "
                 "RMS of |r_hat| - |r| over the last third of the run. Stand-in dynamics without the "
                 "Earth gravity gradient (no Horizons ephemeris): see the module docstring.")
    return "\n".join(lines)


def main(argv=None) -> int:
    """CLI: ``gnc reproduce tco-hover [--days N] [--distance M ...] [--runs K] [--seed S]``.

    Runs every (distance, run) case, prints :func:`format_results`; returns 0.
    """
    parser = argparse.ArgumentParser(prog="gnc reproduce tco-hover",
                                     description="Takahashi (2022) §6.3.1 T1: fixed hovering at "
                                                 "the TCO 2006 RH120 (Tab. 6.9)")
    parser.add_argument("--days", type=int, default=300)
    parser.add_argument("--distance", type=float, nargs="+", default=[10000.0, 1000.0, 100.0],
                        help="hover distance(s) d_hov [m] (default: the thesis's 10 km, 1 km, 100 m)")
    parser.add_argument("--runs", type=int, default=1, help="Monte Carlo runs per distance")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first run")
    parser.add_argument("--design", choices=("smoother", "ekf"), default="smoother",
                        help="burn design from the iterated smoother (thesis IKF) or the EKF")
    parser.add_argument("--jobs", type=int, default=None,
                        help="cases run in parallel processes (default: all cores)")
    args = parser.parse_args(argv)
    if args.days < 2:
        parser.error("--days must be >= 2 (one burn per day, the first at day 1)")
    configs = [HoverConfig(distance_m=d, days=args.days, seed=args.seed + k, design=args.design)
               for d in args.distance for k in range(args.runs)]
    summaries = collect_cases(
        _run_summary, configs, args.jobs, lambda s: (
            f"d_hov {s['distance_m']:.0f} m seed {s['seed']}: total dV "
            f"{s['total_dv_m_s']:.4f} m/s, {s['n_burns']} burns, final range error "
            f"{s['range_error_final_m']:.2f} m, wall {s['wall_s']:.0f} s"),
        f"case(s) of {args.days} days")
    print(format_results(summaries))
    return 0


def _run_summary(config):
    return run_hover(config).summary()
