"""guidance: body-fixed hovering and descent (Broschart 2006).

Modes: ``gdts_hover`` — GDTS with open-loop cancellation and an altitude dead-band (§4.3),
fixed-duration burns at the predicted crossing (Eq. 5.45); ``sliding_descent`` — IATNS
(no open loop) with a dead-band whose target altitude slides down linearly until touchdown
(§6.6), burns reversing the margin rate at the moving boundary; ``translation`` — chained
constant-thrust legs to way-points, each solved with the phantom-target correction from the
latest estimate at its start (§6.3, §7.3), then coasting (free drop); ``coast`` — no thrust
at all (free drift, e.g. the Vetrisano 2016 Apophis navigation benchmark in the Hill frame);
``tpbvp_hover`` — Hill frame: every ``burn_interval_s`` a two-point boundary-value transfer
back to the hover point one interval later, from the latest estimate (Takahashi 2022 §2.4.3),
flown as a finite burn of ``burn_duration_s``; ``command_table`` — Hill frame: an
event-driven command table (Takahashi 2022 §6.1-§6.2, file ``command_table``) walked by
:class:`gnc_nodes.flight.command_table.CommandTableGuidance` (event prediction, lock at
τ − 2δt, TPBVP design, contingency), requesting images at τ − 2δt, τ − δt, τ + δt on
``guidance/image_request``; terminator-orbit rows are designed on board from the estimate's
``c_srp`` and ``mu`` states when it has them, else from the body's nominal values; the
onboard model (``gravity_model``) is the body's Hill dynamics or, as the thesis's §6.2.1
split, point mass + solar tide + SRP.
After the estimate of frame k it publishes the thrust command (and the image request) for
frame k+1. See docs/nodes.md.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from gnc_msgs.msg import GuidanceStatus, ImageRequest, NavEstimate, ThrustBurn, ThrustCommand
from gnc_nodes.flight.command_table import (CommandTableExecutor, CommandTableGuidance,
                                            load_command_table)
from gnc_nodes.flight.hover_guidance import HoverGuidance, iatns_descent_setup
from gnc_nodes.flight.tpbvp_hover import TransferHoverGuidance
from gnc_nodes.flight.terminator_orbit import design_insertion_at
from gnc_nodes.flight.translation import WaypointGuidance
from gnc_nodes.estimation.parameter_state import with_point_mass_gravity
from gnc_nodes.models.thrust import ThrustSchedule
from gnc_nodes.nodes.lockstep import LockstepNode, run_node, stamp_from_seconds
from gnc_nodes.nodes.params import declare_body, declare_vector

#: guidance modes per flight frame (body.frame); coast flies in either
FRAME_MODES = {"body_fixed": ("gdts_hover", "sliding_descent", "translation", "coast"),
               "hill": ("coast", "tpbvp_hover", "command_table")}
MODES = tuple(dict.fromkeys(m for modes in FRAME_MODES.values() for m in modes))
#: names of the position / velocity elements of the NavEstimate state
KINEMATIC_STATES = ("x", "y", "z", "vx", "vy", "vz")


def read_estimate(est: NavEstimate):
    """(x (6,) [m, m/s], P (6, 6), extras {name: value}) of a NavEstimate whose state may
    carry more elements than position and velocity (e.g. ``c_srp``, ``mu``)."""
    state = np.frombuffer(est.state, dtype=np.float64)
    n = state.size
    names = list(est.state_names) or list(KINEMATIC_STATES[:n])
    idx = [names.index(k) for k in KINEMATIC_STATES]
    P = np.frombuffer(est.covariance, dtype=np.float64).reshape(n, n)[np.ix_(idx, idx)]
    extras = {k: float(v) for k, v in zip(names, state) if k not in KINEMATIC_STATES}
    return state[idx], P, extras


class Guidance(LockstepNode):
    def __init__(self):
        super().__init__("guidance")
        body = declare_body(self)
        self.declare_parameter("mode", "gdts_hover")
        self.declare_parameter("frame_length_s", 60.0)
        self.declare_parameter("deadband_half_width_m", 10.0)
        self.declare_parameter("thrust_to_gravity_ratio", 80.0)
        self.declare_parameter("duration_s", 86400.0)
        self.declare_parameter("start_time_s", 0.0)
        self.declare_parameter("descent_m", 50.0)
        self.declare_parameter("descent_duration_s", 1200.0)
        self.declare_parameter("deadband_sides", "lower")      # sliding_descent: lower | both
        self.declare_parameter("waypoints_m", [0.0])          # translation: x1,y1,z1,x2,...
        self.declare_parameter("leg_durations_s", [0.0])
        self.declare_parameter("phantom_iterations", 1)
        self.declare_parameter("burn_interval_s", 21600.0)     # tpbvp_hover
        self.declare_parameter("burn_duration_s", 60.0)
        self.declare_parameter("command_table", "")            # command_table: table YAML path
        self.declare_parameter("delta_t_s", 1800.0)            # δt of the lock rule (§6.1.2)
        self.declare_parameter("lock_window_s", 10800.0)       # Δt_image + 2δt
        self.declare_parameter("event_horizon_s", 4 * 86400.0)  # surface search horizon
        self.declare_parameter("event_step_s", 3600.0)         # sign-change sampling grid
        self.declare_parameter("toi_semi_major_axis_m", 1500.0)
        self.declare_parameter("gravity_model", "body")       # command_table: body | point_mass
        r0 = declare_vector(self, "hover_point_m", [0.0, 0.0, 500.0])
        self.mode = self.get_parameter("mode").value
        if self.mode not in MODES:
            raise ValueError(f"unknown guidance mode {self.mode!r}; available: {', '.join(MODES)}")
        self.frame_length = self.get_parameter("frame_length_s").value
        self.t_final = (self.get_parameter("start_time_s").value
                        + self.get_parameter("duration_s").value)
        gamma = self.get_parameter("deadband_half_width_m").value
        k_thrust = self.get_parameter("thrust_to_gravity_ratio").value
        t0 = self.get_parameter("start_time_s").value
        self.law = self.waypoints = self.transfers = self.table = None
        self.nav_parameters: dict = {}    # latest estimated c_srp / mu (command_table TOI)
        if self.mode not in FRAME_MODES[body.frame]:
            raise ValueError(f"guidance mode {self.mode!r} does not fly in the {body.frame!r} "
                             f"frame (its modes: {', '.join(FRAME_MODES[body.frame])})")
        if self.mode == "tpbvp_hover":
            # the first transfer one interval after the start: the filter converges meanwhile
            interval = self.get_parameter("burn_interval_s").value
            self.transfers = TransferHoverGuidance(
                body.hill_dynamics, r0, interval, self.get_parameter("burn_duration_s").value,
                t_ref_s=t0 + interval)
        elif self.mode == "command_table":
            self.table = self._command_table_guidance(body, t0)
        elif self.mode == "translation":
            wps = np.asarray(self.get_parameter("waypoints_m").value, float)
            if wps.size == 0 or wps.size % 3:
                raise ValueError("waypoints_m: expected x, y, z per way-point")
            self.waypoints = WaypointGuidance(
                body.dynamics, wps.reshape(-1, 3), self.get_parameter("leg_durations_s").value,
                t_start_s=t0, iterations=self.get_parameter("phantom_iterations").value)
        elif self.mode != "coast":
            setup, rate = None, 0.0
            if self.mode == "sliding_descent":
                setup = iatns_descent_setup(
                    body.gravity, body.spin_rate, body.shape, r0, gamma, k_thrust, body.dynamics,
                    deadband_sides=self.get_parameter("deadband_sides").value)
                rate = (self.get_parameter("descent_m").value
                        / self.get_parameter("descent_duration_s").value)
            self.law = HoverGuidance(body.gravity, body.spin_rate, body.shape, r0, gamma_m=gamma,
                                     k_thrust=k_thrust, dynamics=body.dynamics, setup=setup,
                                     descent_rate_m_s=rate, t_ref_s=t0)
        self.delta_v_total = 0.0
        self.pub_cmd = self.counted_publisher(ThrustCommand, "guidance/thrust_command")
        self.pub_status = self.counted_publisher(GuidanceStatus, "guidance/status")
        self.pub_images = self.counted_publisher(ImageRequest, "guidance/image_request")
        self.add_input("estimate", NavEstimate, "nav/estimate")

    def _command_table_guidance(self, body, t0) -> CommandTableGuidance:
        path = Path(self.get_parameter("command_table").value)
        if not path.is_file():
            raise ValueError(f"command_table: file not found: {path}")
        table = load_command_table(yaml.safe_load(path.read_text()), str(path))
        delta_t = self.get_parameter("delta_t_s").value
        a_toi = self.get_parameter("toi_semi_major_axis_m").value
        orbit = body.hill_dynamics.orbit
        model = self.get_parameter("gravity_model").value
        if model == "point_mass":     # §6.2.1 split: point mass μ + solar tide + SRP
            dynamics = with_point_mass_gravity(body.hill_dynamics, body.gm)
        elif model == "body":
            dynamics = body.hill_dynamics
        else:
            raise ValueError(f"gravity_model must be 'body' or 'point_mass', got {model!r}")

        def toi_designer(t_s, _x):
            """Algorithm 2 from the estimated μ and C_SRP (else the nominal values)."""
            design = design_insertion_at(t_s, orbit, a_toi,
                                         self.nav_parameters.get("mu", body.gm),
                                         body.srp_accel_1au_m_s2,
                                         self.nav_parameters.get("c_srp", 1.0))
            return design.position_m, design.velocity_m_s

        executor = CommandTableExecutor(
            table, dynamics, last_burn_time_s=t0,
            horizon_s=self.get_parameter("event_horizon_s").value,
            sample_step_s=self.get_parameter("event_step_s").value,
            contingency_delay_s=2.5 * delta_t, toi_designer=toi_designer)
        return CommandTableGuidance(executor, self.get_parameter("burn_duration_s").value,
                                    delta_t, self.get_parameter("lock_window_s").value,
                                    frame_length_s=self.frame_length)

    def on_frame(self, tick, inputs) -> None:
        if tick.final:
            return  # nothing flies after the last frame
        est = inputs["estimate"]
        x, P, self.nav_parameters = read_estimate(est)
        t_start = tick.t_end_s
        t_end = min(t_start + self.frame_length, self.t_final)
        nan = float("nan")
        requests = []
        table = dict(table_row=-1, event_source="", predicted_event_s=nan,
                     event_surface_value=nan)
        if self.mode == "coast":
            open_loop, burns = np.zeros(3), []
            status = dict(zvs_type="", altitude_estimate=nan, altitude_target=nan,
                          deadband_half_width=nan, predicted_crossing_s=nan)
        elif self.transfers is not None:
            open_loop, burns = np.zeros(3), self.transfers.plan_frame(t_start, t_end, x)
            self.delta_v_total += ThrustSchedule(open_loop, burns).delta_v(t_start, t_end)
            status = dict(zvs_type="", altitude_estimate=nan, altitude_target=nan,
                          deadband_half_width=nan, predicted_crossing_s=nan)
        elif self.table is not None:
            open_loop = np.zeros(3)
            burns, requests, ts = self.table.plan_frame(t_start, t_end, x,
                                                        updated=len(est.update_sensor) > 0)
            self.delta_v_total += ThrustSchedule(open_loop, burns).delta_v(t_start, t_end)
            status = dict(zvs_type="", altitude_estimate=nan, altitude_target=nan,
                          deadband_half_width=nan, predicted_crossing_s=nan)
            table = dict(table_row=ts.row_index, table_repetition=ts.repetition,
                         event_source=ts.source, predicted_event_s=ts.predicted_event_s,
                         event_surface_value=ts.surface_value, burn_locked=ts.locked,
                         burn_designed=ts.designed, table_completed=ts.completed,
                         table_burns=ts.burns)
        elif self.waypoints is not None:
            open_loop, burns = np.zeros(3), self.waypoints.plan_frame(t_start, t_end, x)
            self.delta_v_total += ThrustSchedule(open_loop, burns).delta_v(t_start, t_end)
            status = dict(zvs_type="", altitude_estimate=nan, altitude_target=nan,
                          deadband_half_width=nan, predicted_crossing_s=nan)
        else:
            plan = self.law.plan_frame(t_start, t_end, x, P)
            open_loop, burns = plan.open_loop_acc, plan.burns
            self.delta_v_total += plan.status.delta_v_mps
            status = dict(zvs_type=plan.status.zvs_type,
                          altitude_estimate=float(plan.status.altitude_est_m),
                          altitude_target=float(plan.status.altitude_target_m),
                          deadband_half_width=float(self.law.setup.gamma),
                          predicted_crossing_s=float(plan.status.crossing_time_s))
        cmd = self._publish_command(tick, t_start, t_end, open_loop, burns)
        img = ImageRequest(header=cmd.header, frame=cmd.frame,
                           times_s=[float(t) for t, _ in requests],
                           labels=[label for _, label in requests])
        self.pub_images.publish(img)
        st = GuidanceStatus(header=cmd.header, frame=cmd.frame, mode=self.mode, **status,
                            burns_planned=len(burns),
                            delta_v_commanded_total=float(self.delta_v_total), **table)
        self.pub_status.publish(st)

    def _publish_command(self, tick, t_start, t_end, open_loop_acc, burns) -> ThrustCommand:
        cmd = ThrustCommand()
        stamp_from_seconds(cmd.header.stamp, t_start)
        cmd.header.frame_id = self.frame_id
        cmd.frame = tick.frame + 1
        cmd.t_start_s, cmd.t_end_s = t_start, t_end
        ol = cmd.open_loop_acceleration
        ol.x, ol.y, ol.z = (float(c) for c in open_loop_acc)
        msgs = []
        for b in burns:
            m = ThrustBurn()
            m.start_time_s, m.duration_s = float(b.start_s), float(b.duration_s)
            m.acceleration.x, m.acceleration.y, m.acceleration.z = (float(c) for c in b.acc)
            msgs.append(m)
        cmd.burns = msgs
        self.pub_cmd.publish(cmd)
        return cmd


def main(args=None):
    run_node(Guidance, args)


if __name__ == "__main__":
    main()
