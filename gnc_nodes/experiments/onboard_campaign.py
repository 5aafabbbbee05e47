"""Event-driven onboard navigation and guidance in a Hill frame, offline (Takahashi 2022 Ch. 6).

Notes ``takahashi_2022_autonomous_exploration.md`` §2.2, §3, §4.2, §5.5, §6. Pure numpy/scipy,
no ROS: the same onboard functions the node graph runs, flown in one process so that Monte
Carlo campaigns of 50-160 days are affordable. One run:

* **truth**: any 6-state :class:`~gnc_nodes.models.hill.HillFrameDynamics` (for Bennu the
  elliptic Hill frame + 5×5 spherical harmonics of the shape + solar tide + box-wing SRP,
  :func:`gnc_nodes.models.small_bodies.bennu_truth_dynamics`), integrated burn to burn; each burn
  is an impulse at its executed time.
* **sensor**: the centroid camera (Y1 = −r̂, Y2 = R/r, σ_θ = IFOV √(1 + (r_ref/r)²), FOV fill
  limit, :class:`~gnc_nodes.models.centroid_camera.CentroidCameraModel`), on the 2-h grid plus
  τ − 2δt, τ − δt, τ + δt around each burn (§6.1.2; the grid restarts at τ + δt). With two
  cameras the narrow one is used while the body fits in it by the *estimated* range (the
  Hayabusa2-style switch, check A10), else the wide one.
* **filter**: the 13-state EKF (r, v, C_SRP, R, μ, ΔV, τ;
  :mod:`gnc_nodes.estimation.parameter_state`) on the filter model (elliptic Hill + point mass
  + solar tide + cannonball SRP), SNC process noise, Joseph updates, the 4-vector centroid form
  with R = σ_θ² I; the ΔV meter's reading of each burn enters as the a priori of the (ΔV, τ)
  slot (:func:`~gnc_nodes.estimation.parameter_state.insert_maneuver`), not as a measurement.
  ``design="smoother"``: each burn is designed from the iterated smoother of the arc since the
  previous burn (the thesis's IKF, §3.3) and the EKF restarts from that solution, as in
  :mod:`gnc_nodes.experiments.tco_hover` (where the reason is measured). The smoother's first
  pass is the extended one (``smoother_first_pass``; :mod:`gnc_nodes.estimation.smoother`):
  the arc's a priori is the filter at the previous τ − δt, and on a multi-day arc at 10 km a
  μ still a few σ off there (μ becomes observable only near 10 km, notes §5.5) puts the
  a priori trajectory kilometres from the truth; linearised about it, the fixed-reference
  iteration diverged (E1 seed 128, day 34.1: post-fit RMS 788 → 269 → 70 → 259 → 352 → 881
  from a priori 7.8 km off at the arc's end; its last iterate, 9.9 km off with σ 23 m, R and μ
  wrong by −75 % and ×18, replaced a filter 16 m off with σ 31 m, and the run never recovered).
  An IKF that has not converged in ``smoother_iterations`` gives no solution (§3.3: "iterate
  until the RMS of post-fit residuals converges"), and neither does one that converged at a
  post-fit RMS no consistent fit has (``SmootherResult.usable``, above 3: an iteration that
  stalled at a wrong solution): the filter then keeps its own estimate and the burn is
  designed from it (``CampaignResult.smoother_converged``).
* **guidance**: a :class:`~gnc_nodes.flight.command_table.CommandTableExecutor` walks the
  command table on the estimate: after each image it predicts the next event (− → + surface
  crossing, time trigger, backup surface or contingency) on the filter model at the current
  C_SRP and μ; once the event falls before the next grid image + 2δt the burn time τ is
  **locked**, images are scheduled at τ − 2δt (design), τ − δt and τ + δt, and at τ − 2δt the
  ΔV is designed (TPBVP from the design state propagated to τ). Terminator-orbit rows use
  :func:`~gnc_nodes.flight.terminator_orbit.design_terminator_orbit` (Algorithm 2) from the
  **estimated** C_SRP and μ at the Sun distance of the burn (§6.2.3). Deviation from the
  thesis, documented: the guidance model is the filter model at the estimate (elliptic), not
  the circular Hill model at the current Sun distance (§4.1); cost: none measured here.
  Re-prediction is every ``repredict_interval_s`` (12 h) while the cached event is more than
  ``repredict_window_s`` (12 h) ahead, at every image otherwise (an event moving earlier by
  more than half a day between two re-predictions is not expected at the 2-day hover
  cadence; the lock itself needs the event only within the next grid image + 2δt); never for a row
  that only time triggers can fire (its burn time does not depend on the estimate).
* **execution**: Gates errors (:class:`~gnc_nodes.models.dv_meter.GatesModel`) and σ_τ = 60 s
  burn-time error; the ΔV meter reads σ 0.1 mm/s, 60 s.

Ends: the table completed and ``coast_after_table_s`` flown, the truth inside
``impact_radius_m`` (failure "impact") or beyond ``escape_radius_m`` ("escape"), a transfer
the TPBVP solver cannot converge (direct Newton, then continuation; "guidance: ..."), or the
time limit ("time limit": the table did not complete). SI units (m, s) in the Hill frame.
"""
from __future__ import annotations

import heapq
import time
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from gnc_nodes.estimation.filters import EKF
from gnc_nodes.estimation.parameter_state import (CSRP_INDEX, MU_INDEX, POSITION, RADIUS_INDEX,
                                                  STATE_DIM, VELOCITY, ParameterStateDynamics,
                                                  insert_maneuver, null_maneuver_prior, pack_state,
                                                  process_noise)
from gnc_nodes.estimation.smoother import Observation, iterated_smoother
from gnc_nodes.flight.command_table import (ARC_EPOCH_IMAGE_LABEL, DESIGN_IMAGE_LABEL,
                                            POST_BURN_IMAGE_LABEL, CommandTable,
                                            CommandTableExecutor, EventPrediction,
                                            burn_image_schedule, load_command_table, lock_due)
from gnc_nodes.flight.terminator_orbit import design_terminator_orbit
from gnc_nodes.flight.tpbvp import TPBVPConvergenceError
from gnc_nodes.models.centroid_camera import (NARROW_CAMERA, CentroidCameraModel,
                                              fits_in_fov)
from gnc_nodes.models.dv_meter import (GATES_APPROACH, NOMINAL_DV_METER, SIGMA_TAU_S, DvMeter,
                                       GatesModel, execute_burn)
from gnc_nodes.models.hill import AU_M, HillFrameDynamics

__all__ = ["CampaignConfig", "BurnRecord", "CampaignResult", "run_campaign", "DAY_S"]

#: Role in the loop below of each image of :func:`burn_image_schedule`.
IMAGE_ROLES = {DESIGN_IMAGE_LABEL: "design", ARC_EPOCH_IMAGE_LABEL: "epoch",
               POST_BURN_IMAGE_LABEL: "post"}

DAY_S = 86400.0


@dataclass
class CampaignConfig:
    """One onboard run (SI, Hill frame). See the module docstring for the roles.

    truth: truth HillFrameDynamics; filter_dynamics: the onboard 13-state model;
    true_radius_m, true_mu_m3s2: the body (the truth C_SRP is 1 by definition of the truth SRP);
    r0_m, v0_m_s: nominal start; prior_sigma (9,): a priori 1σ of [r, v, C_SRP, R, μ] — the
    truth start is the nominal + N(0, σ²) in r and v, the filter's C_SRP, R, μ are drawn about
    the truth with their σ (R redrawn below 0.05 R: a radius is positive); table: a
    :class:`CommandTable`, plain data or a YAML path; first_time_event_epoch_s: t_prev of the
    first time trigger; cameras: tried in order by estimated range (the first that fits).
    """

    truth: HillFrameDynamics
    filter_dynamics: ParameterStateDynamics
    true_radius_m: float
    true_mu_m3s2: float
    r0_m: Sequence[float]
    v0_m_s: Sequence[float]
    prior_sigma: Sequence[float]
    table: object
    days: float
    seed: int = 0
    first_time_event_epoch_s: float = 0.0
    cameras: tuple = (NARROW_CAMERA,)
    r_ref_m: float = 1000.0
    gates: GatesModel = GATES_APPROACH
    sigma_tau_ctrl_s: float = SIGMA_TAU_S
    dv_meter: DvMeter = NOMINAL_DV_METER
    sigma_snc_m_s2: float = 1e-8                 # Tab. 6.3: σ_snc = 1e-11 km/s²
    image_interval_s: float = 7200.0             # Δt
    small_interval_s: float = 1800.0             # δt
    design: str = "smoother"
    smoother_iterations: int = 6
    smoother_rtol: float = 1e-4
    smoother_first_pass: str = "extended"       # "fixed": the thesis's plain IKF start
    horizon_s: float = 4 * DAY_S
    sample_step_s: float = 3 * 3600.0
    repredict_interval_s: float = 12 * 3600.0
    repredict_window_s: float = 12 * 3600.0
    toi_semi_major_axis_m: float = 1500.0
    coast_after_table_s: float = 2 * DAY_S
    tpbvp_tol_m: float = 1e-3                   # transfer miss accepted (1 mm: far below the
                                                # navigation error; 1e-5 m is the integrator's
                                                # noise floor on 100-km approach transfers)
    impact_radius_m: float = 0.0
    escape_radius_m: float = float("inf")


@dataclass
class BurnRecord:
    """A designed and executed burn: locked time, row (0-based), repetition, event source,
    manoeuvre type, commanded and executed ΔV [m/s], executed time [s], target [m] (None for
    TOI) and the true state just before the executed burn."""

    time_s: float
    row_index: int
    repetition: int
    source: str
    maneuver: str
    dv_commanded_m_s: np.ndarray
    dv_executed_m_s: np.ndarray
    executed_time_s: float
    target_m: Optional[np.ndarray]
    true_state: Optional[np.ndarray] = None     # truth (6,) just before the executed burn


@dataclass
class CampaignResult:
    """Outcome of :func:`run_campaign`. Per-image arrays share ``image_times_s``."""

    config: CampaignConfig
    burns: list
    completed: bool                 # every row executed and the coast flown
    failure: str                    # "", "impact", "escape", "time limit" or "guidance: ..."
    end_time_s: float
    image_times_s: np.ndarray
    true_position_m: np.ndarray     # (n, 3)
    position_error_m: np.ndarray    # (n, 3) estimate − truth
    position_sigma_m: np.ndarray    # (n, 3)
    position_covariance_m2: np.ndarray  # (n, 3, 3)
    velocity_error_m_s: np.ndarray
    velocity_sigma_m_s: np.ndarray
    param_errors: np.ndarray        # (n, 3): C_SRP − 1, (R̂ − R)/R, (μ̂ − μ)/μ
    param_sigmas: np.ndarray        # (n, 3): σ_CSRP, σ_R/R, σ_μ/μ
    nees: np.ndarray                # 9-dof NEES of [r, v, C_SRP, R, μ]
    camera_fov_rad: np.ndarray
    wall_s: float = 0.0
    toi_radius_range_m: tuple = (float("nan"), float("nan"))
    smoother_iterations: list = None    # iterations of each design's smoother
    smoother_converged: list = None     # usable: converged at RMS ≤ 3 (else the EKF's was kept)
    smoother_rms: list = None           # its last whitened post-fit residual RMS

    @property
    def total_dv_m_s(self) -> float:
        return float(sum(np.linalg.norm(b.dv_executed_m_s) for b in self.burns))

    def burns_by_source(self) -> dict:
        out = {}
        for b in self.burns:
            out[b.source] = out.get(b.source, 0) + 1
        return out

    def summary(self) -> dict:
        """Headline numbers (floats / ints / str)."""
        last = -1
        return {
            "seed": self.config.seed, "completed": self.completed, "failure": self.failure,
            "end_day": self.end_time_s / DAY_S, "n_burns": len(self.burns),
            "total_dv_m_s": self.total_dv_m_s, "burns_by_source": self.burns_by_source(),
            "rows_done": (max(b.row_index for b in self.burns) + 1) if self.burns else 0,
            "position_error_final_m": float(np.linalg.norm(self.position_error_m[last])),
            "position_sigma_final_m": float(np.linalg.norm(self.position_sigma_m[last])),
            "csrp_error_final": float(self.param_errors[last, 0]),
            "sigma_csrp_final": float(self.param_sigmas[last, 0]),
            "radius_error_rel_final": float(self.param_errors[last, 1]),
            "sigma_radius_rel_final": float(self.param_sigmas[last, 1]),
            "mu_error_rel_final": float(self.param_errors[last, 2]),
            "sigma_mu_rel_final": float(self.param_sigmas[last, 2]),
            "nees_mean": float(np.mean(self.nees)),
            "inside_3sigma_position": float(np.mean(np.abs(self.position_error_m)
                                                    <= 3.0 * self.position_sigma_m)),
            "smoother_unconverged": sum(not c for c in (self.smoother_converged or [])),
            "smoother_rms_max": max(self.smoother_rms or [float("nan")]),
            "toi_radius_min_m": self.toi_radius_range_m[0],
            "toi_radius_max_m": self.toi_radius_range_m[1],
            "wall_s": self.wall_s,
        }


def _load_table(table):
    if isinstance(table, CommandTable):
        return table
    if isinstance(table, (str, bytes)) or hasattr(table, "read_text"):
        import yaml
        from pathlib import Path
        path = Path(table)
        return load_command_table(yaml.safe_load(path.read_text()), str(path))
    return load_command_table(table)


def run_campaign(config: CampaignConfig) -> CampaignResult:
    """Fly one run (see the module docstring); deterministic for a given config and seed."""
    wall0 = time.perf_counter()
    if config.design not in ("smoother", "ekf"):
        raise ValueError(f"design must be 'smoother' or 'ekf', not {config.design!r}")
    if config.smoother_first_pass not in ("fixed", "extended"):
        raise ValueError("smoother_first_pass must be 'fixed' or 'extended', not "
                         f"{config.smoother_first_pass!r}")
    table = _load_table(config.table)
    rng = np.random.default_rng(config.seed)
    dyn = config.filter_dynamics
    sig = np.asarray(config.prior_sigma, float)
    if sig.shape != (9,) or np.any(sig <= 0.0):
        raise ValueError("prior_sigma: expected 9 positive 1-sigma values [r, v, C_SRP, R, mu]")
    radius, mu = float(config.true_radius_m), float(config.true_mu_m3s2)
    dt, small = config.image_interval_s, config.small_interval_s
    t_end = config.days * DAY_S
    models = {c.fov_rad: CentroidCameraModel(c, config.r_ref_m) for c in config.cameras}

    # Truth start: nominal + prior draw; filter: nominal r, v and drawn C_SRP, R, μ (the
    # order of the draws is that of experiments.tco_hover).
    slot_x, slot_P = null_maneuver_prior(-DAY_S, config.dv_meter.sigma_dv_m_s,
                                         config.dv_meter.sigma_tau_s)
    r0, v0 = np.asarray(config.r0_m, float), np.asarray(config.v0_m_s, float)
    x_true = np.concatenate([r0 + sig[0:3] * rng.standard_normal(3),
                             v0 + sig[3:6] * rng.standard_normal(3)])
    r_hat = radius + sig[7] * rng.standard_normal()
    while r_hat < 0.05 * radius:
        r_hat = radius + sig[7] * rng.standard_normal()
    x_hat = pack_state(r0, v0, 1.0 + sig[6] * rng.standard_normal(), r_hat,
                       mu + sig[8] * rng.standard_normal(), slot_x[:3], slot_x[3])
    P0 = np.zeros((STATE_DIM, STATE_DIM))
    P0[:9, :9] = np.diag(sig**2)
    P0[9:, 9:] = slot_P
    ekf = EKF(x_hat, P0)

    def q_of(a, b):
        return process_noise(b - a, config.sigma_snc_m_s2)

    def toi_designer(t, x6):
        orbit = dyn.orbit.state(t)
        a_srp = ekf.x[CSRP_INDEX] * dyn.srp_accel_1au * (AU_M / orbit.radius_m) ** 2
        d = design_terminator_orbit(config.toi_semi_major_axis_m, ekf.x[MU_INDEX], a_srp,
                                    orbit.anomaly_rate_rad_s)
        return d.position_m, d.velocity_m_s

    executor = CommandTableExecutor(
        table, dyn.hill_dynamics(ekf.x), lambda x6, t0, t1: executor.dynamics.propagate(x6, t0, t1),
        last_burn_time_s=config.first_time_event_epoch_s,
        horizon_s=config.horizon_s, sample_step_s=config.sample_step_s,
        toi_designer=toi_designer if table.needs_toi_designer else None,
        tpbvp_options={"strategy": "auto", "tol_m": config.tpbvp_tol_m})

    def true13(x6):
        return pack_state(x6[:3], x6[3:], 1.0, radius, mu)

    rec = {k: [] for k in ("t", "rt", "pe", "ps", "pc", "ve", "vs", "pa", "pp", "nees", "fov")}

    def record(t, fov):
        d = np.sqrt(np.diag(ekf.P))
        rec["t"].append(t)
        rec["rt"].append(x_true[:3].copy())
        rec["pe"].append(ekf.x[POSITION] - x_true[:3])
        rec["ps"].append(d[POSITION])
        rec["pc"].append(ekf.P[POSITION, POSITION].copy())
        rec["ve"].append(ekf.x[VELOCITY] - x_true[3:])
        rec["vs"].append(d[VELOCITY])
        rec["pa"].append([ekf.x[CSRP_INDEX] - 1.0, (ekf.x[RADIUS_INDEX] - radius) / radius,
                          (ekf.x[MU_INDEX] - mu) / mu])
        rec["pp"].append([d[CSRP_INDEX], d[RADIUS_INDEX] / radius, d[MU_INDEX] / mu])
        e = ekf.x[:9] - np.concatenate([x_true, [1.0, radius, mu]])
        rec["nees"].append(float(e @ np.linalg.solve(ekf.P[:9, :9], e)))
        rec["fov"].append(fov)

    def choose_model():
        rng_est = float(np.linalg.norm(ekf.x[POSITION]))
        for cam in config.cameras:
            if fits_in_fov(rng_est, max(ekf.x[RADIUS_INDEX], 0.0), cam.fov_rad):
                return models[cam.fov_rad]
        return models[config.cameras[-1].fov_rad]

    # Image queue: (time, order, role). Roles: "grid", "design", "epoch", "post".
    queue = [(0.0, 0, "grid")]
    order = 1
    arc_epoch, arc_x, arc_P, arc_obs = 0.0, ekf.x.copy(), ekf.P.copy(), []
    t_prev = 0.0
    locked: Optional[EventPrediction] = None      # burn with its images scheduled
    cached: Optional[EventPrediction] = None
    t_predicted = -np.inf
    truth_burn = None                             # (executed time, executed ΔV) not yet flown
    reading = None                                # meter reading of the last executed burn
    filter_burn_pending = False                   # slot to insert before crossing τ
    burns: list[BurnRecord] = []
    failure, t_table_done = "", None
    toi_time, radii_after_toi, iterations, converged, smoother_rms = None, [], [], [], []

    def schedule(t, role):
        nonlocal order
        heapq.heappush(queue, (t, order, role))
        order += 1

    while queue:
        t, _, role = heapq.heappop(queue)
        end = t_end if t_table_done is None else min(t_end, t_table_done + config.coast_after_table_s)
        if t > end + 1e-6:
            break
        # Truth: to t, flying the executed burn if it falls in between.
        if truth_burn is not None and truth_burn[0] <= t:
            x_true = config.truth.propagate(x_true, t_prev, truth_burn[0])
            burns[-1].true_state = x_true.copy()
            x_true[3:] += truth_burn[1]
            if t > truth_burn[0]:
                x_true = config.truth.propagate(x_true, truth_burn[0], t)
            truth_burn = None
        elif t > t_prev:
            x_true = config.truth.propagate(x_true, t_prev, t)
        r_true = float(np.linalg.norm(x_true[:3]))
        if toi_time is not None and t > toi_time:      # on the terminator orbit
            radii_after_toi.append(r_true)
        if r_true <= config.impact_radius_m:
            failure = "impact"
            t_prev = t
            break
        if r_true >= config.escape_radius_m:
            failure = "escape"
            t_prev = t
            break
        # Filter: the meter's reading enters as the slot's a priori before crossing τ.
        if filter_burn_pending:
            ekf.x, ekf.P = insert_maneuver(ekf.x, ekf.P, *reading.prior())
            filter_burn_pending = False
        if t > t_prev:
            ekf.predict(dyn, t_prev, t, q_of(t_prev, t))
        model = choose_model()
        z = model.simulate(true13(x_true), rng)
        R = model.noise_covariance(ekf.x)
        if ekf.update(z, model, R).accepted:   # an invalid image (body overfills) is no datum
            arc_obs.append(Observation(t, z, model, R))
        record(t, model.camera.fov_rad)
        t_prev = t

        if role == "design":
            if config.design == "smoother":
                res = iterated_smoother(dyn, arc_x, arc_P, arc_epoch, arc_obs, Q=q_of,
                                        max_iterations=config.smoother_iterations,
                                        rtol=config.smoother_rtol,
                                        first_pass=config.smoother_first_pass)
                usable = res.usable()
                if usable:                   # else no IKF solution: keep the EKF's
                    ekf.x, ekf.P = res.x_smoothed[-1].copy(), res.P_smoothed[-1].copy()
                iterations.append(res.iterations)
                converged.append(usable)
                smoother_rms.append(float(res.residual_rms[-1]))
            tau = locked.time_s
            x_tau = dyn.propagate(ekf.x, t, tau)
            executor.dynamics = dyn.hill_dynamics(ekf.x)
            pred = EventPrediction(tau, x_tau[:6], locked.source, locked.row_index,
                                   locked.repetition, locked.late)
            try:
                cmd = executor.execute(pred)
            except TPBVPConvergenceError as exc:
                failure = f"guidance: {exc}"
                break
            dv_e, tau_e = execute_burn(cmd.delta_v_m_s, tau, config.gates, rng,
                                       config.sigma_tau_ctrl_s)
            truth_burn = (tau_e, dv_e)
            reading = config.dv_meter.measure(dv_e, tau_e, rng)
            filter_burn_pending = True           # inserted at the first image after τ
            burns.append(BurnRecord(tau, cmd.row_index, cmd.repetition, cmd.source, cmd.maneuver,
                                    np.asarray(cmd.delta_v_m_s), dv_e, tau_e,
                                    None if cmd.target_m is None else np.asarray(cmd.target_m)))
            if cmd.maneuver == "toi":
                toi_time = tau
            if executor.done:
                t_table_done = tau
            locked, cached = None, None
            continue
        if role == "epoch":
            arc_epoch, arc_obs = t, []
            arc_x, arc_P = insert_maneuver(ekf.x, ekf.P, *reading.prior()) \
                if reading is not None and truth_burn is not None else (ekf.x.copy(), ekf.P.copy())
            continue
        # A grid or post-burn image: continue the grid, maybe lock the next burn.
        next_grid = t + dt
        if locked is None and not executor.done:
            stale = cached is None or (not executor.current_row.time_only and (
                cached.time_s - t < config.repredict_window_s
                or t - t_predicted >= config.repredict_interval_s))
            if stale:
                executor.dynamics = dyn.hill_dynamics(ekf.x)
                cached = executor.predict(t, ekf.x[:6])
                t_predicted = t
            if cached is not None and lock_due(cached.time_s, t, dt + 2.0 * small):
                locked = cached
                # at least the contingency delay ahead, so that the design image follows this one
                tau = max(locked.time_s, t + executor.contingency_delay_s)
                locked = EventPrediction(tau, locked.state, locked.source, locked.row_index,
                                         locked.repetition, locked.late)
                for t_image, label in burn_image_schedule(tau, small):
                    schedule(t_image, IMAGE_ROLES[label])
                continue
        if role == "grid" or role == "post":
            schedule(next_grid, "grid")

    # The loop ends at the first image past the end: the coast was flown unless a failure
    # stopped it or the time limit came first.
    completed = executor.done and not failure \
        and t_table_done + config.coast_after_table_s <= t_end + 1e-6
    if not failure and not completed:
        failure = "time limit"
    toi_range = (min(radii_after_toi), max(radii_after_toi)) if radii_after_toi \
        else (float("nan"), float("nan"))
    return CampaignResult(
        config=config, burns=burns, completed=completed, failure=failure, end_time_s=t_prev,
        image_times_s=np.array(rec["t"]), true_position_m=np.array(rec["rt"]),
        position_error_m=np.array(rec["pe"]), position_sigma_m=np.array(rec["ps"]),
        position_covariance_m2=np.array(rec["pc"]),
        velocity_error_m_s=np.array(rec["ve"]), velocity_sigma_m_s=np.array(rec["vs"]),
        param_errors=np.array(rec["pa"]), param_sigmas=np.array(rec["pp"]),
        nees=np.array(rec["nees"]), camera_fov_rad=np.array(rec["fov"]),
        wall_s=time.perf_counter() - wall0,
        toi_radius_range_m=toi_range, smoother_iterations=iterations,
        smoother_converged=converged, smoother_rms=smoother_rms)
