"""truth_sim: the real world and the clock master of the lockstep protocol.

Integrates the body-fixed two-body equations of motion of a uniformly rotating small body
(Broschart 2006 Eq. 2.14) — or, with body.frame = hill, the spacecraft's motion in the
asteroid's Hill frame on its heliocentric orbit (solar tide, SRP, C20/C22 or the shape's
spherical harmonics on the spinning body — about Hill +z, or about its real pole with
body.pole_*_deg; gnc_nodes.models.hill, gnc_nodes.models.orientation) — frame by frame with
the thrust that guidance commanded for the frame (executed with errors), and publishes per frame: the Tick, the trajectory segment
(knots for Hermite interpolation, which the sensors sample), the thrust actually executed
(the ΔV meter's truth), the spacecraft state at the frame end (with Jacobi constant and ΔV),
the body state and /clock. A frame that enters the
shape is cut at the touchdown (refined to 0.1 mm), the Touchdown record is published and the
run ends; so does an escape beyond ``escape_radius_m``. See docs/nodes.md.
"""
from __future__ import annotations


import numpy as np
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation

from gnc_msgs.msg import (BodyState, SpacecraftState, ThrustBurn, ThrustCommand, Tick,
                          Touchdown, TrajectorySegment)
from gnc_nodes import graph
from gnc_nodes.models.body import radial_altitude
from gnc_nodes.models.hill import AU_M, ControlledHillDynamics
from gnc_nodes.models.srp import BoxWingSRP, mass_to_area_for, with_box_wing_srp
from gnc_nodes.models.thrust import ThrustSchedule, command_thrust
from gnc_nodes.nodes.lockstep import LOCKSTEP_QOS, ClockMaster, run_node, stamp_from_seconds
from gnc_nodes.nodes.params import declare_body, declare_vector, to_float_array
from gnc_nodes.truth.contact import find_touchdown
from gnc_nodes.truth.propagator import propagate
from gnc_nodes.truth.thrusters import ExecutionErrors, execute


class TruthSim(ClockMaster):
    def __init__(self):
        super().__init__("truth_sim")
        self.body = declare_body(self)
        # body_fixed: Broschart Eq. 2.14; hill: the asteroid's Hill frame (body.frame)
        self.dynamics = (ControlledHillDynamics(self.body.hill_dynamics)
                         if self.body.frame == "hill" else self.body.dynamics)
        p = lambda name, default: (self.declare_parameter(name, default),  # noqa: E731
                                   self.get_parameter(name).value)[1]
        srp_model = p("srp.model", "cannonball")
        if srp_model == "box_wing":
            self.dynamics = ControlledHillDynamics(self._box_wing_truth(
                p("srp.mass_to_area_kg_m2", 0.0), p("srp.reflectivity", 0.4),
                p("srp.specular_fraction", 0.9)))
        elif srp_model != "cannonball":
            raise ValueError(f"srp.model {srp_model!r}: expected 'cannonball' or 'box_wing'")
        self.duration_s = p("duration_s", 86400.0)
        self.frame_length_s = p("frame_length_s", 60.0)
        self.t0 = p("start_time_s", 0.0)
        self.rtol = p("integrator.rtol", 1e-10)
        self.atol = p("integrator.atol", 1e-9)
        self.escape_radius_m = p("escape_radius_m", 20000.0)
        self.errors = ExecutionErrors(p("thrust.magnitude_sigma", 0.01),
                                      p("thrust.pointing_sigma_rad", 0.0),
                                      p("thrust.timing_sigma_s", 0.001))
        # unmodelled accelerations, constant over each frame (Vetrisano 2016 Ch. 3.12.3: a_w and
        # the "20 % SRP uncertainty introduced as random noise"); 0 = none, no random draws
        self.disturbance_sigma = p("disturbance.accel_sigma_m_s2", 0.0)
        self.srp_fraction_sigma = p("disturbance.srp_fraction_sigma", 0.0)
        if self.srp_fraction_sigma > 0 and self.body.frame != "hill":
            raise ValueError("disturbance.srp_fraction_sigma needs body.frame = hill (SRP)")
        r0 = declare_vector(self, "initial_position_m", [0.0, 0.0, 500.0])
        v0 = declare_vector(self, "initial_velocity_m_s", [0.0, 0.0, 0.0])
        target = p("touchdown_target_m", [float("nan")] * 3)
        self.touchdown_target = (np.array(target, float)
                                 if len(target) == 3 and np.all(np.isfinite(target)) else None)
        if self.frame_length_s <= 0 or self.duration_s < 0:
            raise ValueError("frame_length_s must be > 0 and duration_s >= 0")
        self.y = np.concatenate([r0, v0])
        self.t = self.t0
        self.delta_v_total = 0.0
        self.executed = ThrustSchedule()    # thrust executed over the last frame
        self.impact = False
        self.touchdown = None               # gnc_nodes.truth.contact.Touchdown once in contact

        sc = self.spacecraft
        self.pub_clock = self.counted_publisher(Clock, graph.CLOCK_TOPIC)
        self.pub_tick = self.counted_publisher(Tick, graph.TICK_TOPIC)
        self.pub_body = self.counted_publisher(BodyState, "/truth/body")
        self.pub_state = self.counted_publisher(SpacecraftState, f"/{sc}/truth/state")
        self.pub_segment = self.counted_publisher(TrajectorySegment, f"/{sc}/truth/segment")
        self.pub_touchdown = self.counted_publisher(Touchdown, f"/{sc}/truth/touchdown")
        self.pub_executed = self.counted_publisher(ThrustCommand, f"/{sc}/truth/executed_thrust")
        self.commands: dict[int, ThrustCommand] = {}
        self.create_subscription(ThrustCommand, f"/{sc}/guidance/thrust_command",
                                 lambda m: self.commands.__setitem__(m.frame, m), LOCKSTEP_QOS)

    # --- frame work -------------------------------------------------------------------
    def _integrate_frame(self, t_end: float, command: ThrustCommand | None):
        """Propagate the truth to t_end with the executed command; returns the knots."""
        ol_cmd, burns_cmd = command_thrust(command) if command is not None else (np.zeros(3), [])
        ol, burns = execute(ol_cmd, burns_cmd, self.t, t_end, self.errors, self.rng)
        thrust = ThrustSchedule(ol, burns)
        disturbance = self._disturbance(self.t)
        knots = propagate(self.dynamics, self.t, self.y, t_end,
                          thrust if disturbance is None else ThrustSchedule(ol + disturbance, burns),
                          rtol=self.rtol, atol=self.atol)
        self.delta_v_total += thrust.delta_v(self.t, t_end)
        self.executed = thrust
        return knots

    def _box_wing_truth(self, mass_to_area, reflectivity, specular):
        """The body's Hill dynamics with the box-wing SRP of the asteroid-pointing spacecraft
        (Takahashi §6.2.1); M/A = 0 takes the one whose cannonball is the body's SRP."""
        if self.body.frame != "hill" or self.body.srp_accel_1au_m_s2 <= 0:
            raise ValueError("srp.model box_wing needs body.frame = hill and an SRP acceleration")
        b = mass_to_area or mass_to_area_for(self.body.srp_accel_1au_m_s2, reflectivity)
        return with_box_wing_srp(self.body.hill_dynamics,
                                 BoxWingSRP(b, reflectivity, specular_fraction=specular))

    def _disturbance(self, t: float):
        """This frame's unmodelled acceleration (3,) [m/s²], or None when there is none."""
        if self.disturbance_sigma <= 0 and self.srp_fraction_sigma <= 0:
            return None
        d = self.disturbance_sigma * self.rng.standard_normal(3)
        if self.srp_fraction_sigma > 0:   # along +x̂ (away from the Sun), Hill frame
            r_sun = self.body.hill_dynamics.orbit.state(t).radius_m
            d[0] += (self.srp_fraction_sigma * self.rng.standard_normal()
                     * self.body.srp_accel_1au_m_s2 * (AU_M / r_sun) ** 2)
        return d

    def _publish_frame(self, frame: int, t_start: float, knots, final: bool) -> None:
        kt, kr, kv, ka, y_end = knots
        t_end = float(kt[-1])
        stamp = Time()
        stamp_from_seconds(stamp, t_end)
        seg = TrajectorySegment()
        stamp_from_seconds(seg.header.stamp, t_start)
        seg.header.frame_id = self.frame_id
        seg.frame = frame
        seg.spacecraft = self.spacecraft
        seg.time_s = to_float_array(kt)
        seg.position = to_float_array(kr)
        seg.velocity = to_float_array(kv)
        seg.acceleration = to_float_array(ka)
        self.pub_segment.publish(seg)
        self._publish_executed(frame, t_start, t_end)

        r, v = y_end[:3], y_end[3:]
        thrust = self.executed.acc_at(t_end)
        state = SpacecraftState()
        state.header.stamp = stamp
        state.header.frame_id = self.frame_id
        state.spacecraft = self.spacecraft
        state.position.x, state.position.y, state.position.z = (float(c) for c in r)
        state.velocity.x, state.velocity.y, state.velocity.z = (float(c) for c in v)
        (state.thrust_acceleration.x, state.thrust_acceleration.y,
         state.thrust_acceleration.z) = (float(c) for c in thrust)
        state.jacobi_constant = float(self.dynamics.jacobi(r, v, self.executed.open_loop_acc))
        state.delta_v_total = float(self.delta_v_total)
        state.altitude = float(radial_altitude(self.body, self.body.to_body_frame(t_end, r, v)[0])[0])
        state.in_contact = bool(self.impact)
        self.pub_state.publish(state)

        body = BodyState()
        body.header.stamp = stamp
        body.header.frame_id = self.frame_id
        body.name = self.body.name
        body.gravity_model = self.body.model
        body.gm = self.body.gm
        body.spin_rate = self.body.spin_rate
        if self.body.orientation is not None:
            # hill with the real pole: the spin angle about the pole and R_HB(t) (body -> Hill)
            body.rotation_angle = float(self.body.orientation.spin_angle(t_end))
            q = Rotation.from_matrix(self.body.hill_from_body(t_end)).as_quat()
            (body.orientation.x, body.orientation.y, body.orientation.z,
             body.orientation.w) = (float(c) for c in q)
        else:
            # body_fixed: turned since the start; hill: body frame relative to Hill (hill.body_rotation)
            angle = self.body.spin_rate * (t_end if self.body.frame == "hill" else t_end - self.t0)
            body.rotation_angle = float(angle)
            body.orientation.z, body.orientation.w = float(np.sin(angle / 2)), float(np.cos(angle / 2))
        self.pub_body.publish(body)

        if self.touchdown is not None and final:
            self._publish_touchdown(stamp)

        clock = Clock()
        clock.clock = stamp
        self.pub_clock.publish(clock)

        tick = Tick()
        tick.frame, tick.t_start_s, tick.t_end_s, tick.final = frame, t_start, t_end, final
        self.pub_tick.publish(tick)

    def _publish_executed(self, frame: int, t_start: float, t_end: float) -> None:
        """The frame's executed thrust as a ThrustCommand: open loop and the burns as executed,
        clipped to the frame (and to a touchdown). A burn crossing the frame end appears here
        and, from the frame start, in the next frame: the ΔV meter joins the two."""
        msg = ThrustCommand()
        stamp_from_seconds(msg.header.stamp, t_start)
        msg.header.frame_id = self.frame_id
        msg.frame, msg.t_start_s, msg.t_end_s = frame, float(t_start), float(t_end)
        ol = msg.open_loop_acceleration
        ol.x, ol.y, ol.z = (float(c) for c in self.executed.open_loop_acc)
        burns = []
        for b in self.executed.burns:
            if b.start_s < t_end:
                m = ThrustBurn(start_time_s=b.start_s, duration_s=min(b.end_s, t_end) - b.start_s)
                m.acceleration.x, m.acceleration.y, m.acceleration.z = (float(c) for c in b.acc)
                burns.append(m)
        msg.burns = burns
        self.pub_executed.publish(msg)

    def _cut_at_touchdown(self, knots):
        """Knots up to the first contact with the shape (setting self.impact and
        self.touchdown), or unchanged. One inside test per frame: this runs every frame.
        The Touchdown record is body-fixed (contact point, speeds relative to the surface)
        whatever the flight frame; the cut knots stay in the flight frame."""
        kt, kr, kv, ka, _ = knots
        rb, vb = self.body.to_body_frame(kt, kr, kv)
        self.impact = bool(self.body.shape.contains(rb).any())
        if not self.impact:
            return knots
        # in the Hill frame ka is not the body-frame acceleration: cubic Hermite on r, v only
        td = find_touchdown(kt, rb, vb, self.body.shape, ka if rb is kr else None,
                            target=self.touchdown_target)
        if td is None:  # contains() and the radial altitude disagree on a knot: end there
            return knots
        self.touchdown = td
        keep = kt < td.t
        r_td, v_td = self.body.from_body_frame(td.t, td.r, td.v)
        a_td = self.dynamics.acceleration(r_td, v_td, self.executed.acc_at(td.t), t=td.t)
        return (np.append(kt[keep], td.t), np.vstack([kr[keep], r_td]),
                np.vstack([kv[keep], v_td]), np.vstack([ka[keep], a_td]),
                np.concatenate([r_td, v_td]))

    def _publish_touchdown(self, stamp) -> None:
        td = self.touchdown
        msg = Touchdown()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id if self.body.frame == "body_fixed" else "body_fixed"
        msg.spacecraft = self.spacecraft
        msg.time_s = float(td.t)
        msg.position.x, msg.position.y, msg.position.z = (float(c) for c in td.r)
        msg.normal.x, msg.normal.y, msg.normal.z = (float(c) for c in td.normal)
        msg.velocity.x, msg.velocity.y, msg.velocity.z = (float(c) for c in td.v)
        msg.normal_speed, msg.tangential_speed = float(td.v_normal), float(td.v_tangential)
        msg.speed = float(td.speed)
        msg.has_target = td.target is not None
        if td.target is not None:
            msg.target.x, msg.target.y, msg.target.z = (float(c) for c in td.target)
        msg.miss_distance = float(td.miss_distance)
        self.pub_touchdown.publish(msg)

    # --- main loop ----------------------------------------------------------------------
    def run(self) -> None:
        self.wait_until_ready()
        t_final = self.t0 + self.duration_s
        frame = 0
        knots = (np.array([self.t]), self.y[None, :3], self.y[None, 3:],
                 self.dynamics.acceleration(self.y[:3], self.y[3:], np.zeros(3), t=self.t)[None, :],
                 self.y)
        final = self.duration_s == 0
        t_start = self.t
        while True:
            self._publish_frame(frame, t_start, knots, final)
            self.acknowledge_and_wait(
                frame, None if final else (lambda: frame + 1 in self.commands),
                "no thrust command for the next frame from guidance")
            if final:
                break
            frame += 1
            t_start = self.t
            t_end = min(t_start + self.frame_length_s, t_final)
            knots = self._cut_at_touchdown(self._integrate_frame(t_end, self.commands.pop(frame)))
            self.t, self.y = float(knots[0][-1]), knots[4]
            r = self.y[:3]
            escaped = float(np.linalg.norm(r)) > self.escape_radius_m
            if self.touchdown is not None:
                td = self.touchdown
                self.get_logger().warning(
                    f"touchdown at t = {td.t:.2f} s: normal speed {td.v_normal * 100:.2f} cm/s, "
                    f"tangential {td.v_tangential * 100:.2f} cm/s, miss {td.miss_distance:.2f} m: "
                    "ending the run")
            elif self.impact:
                self.get_logger().warning(f"impact at t = {self.t:.1f} s: ending the run")
            if escaped:
                self.get_logger().warning(f"escape (|r| > {self.escape_radius_m:.0f} m) at "
                                          f"t = {self.t:.1f} s: ending the run")
            final = self.t >= t_final - 1e-9 or self.impact or escaped
        self.flush_publications()


def main(args=None):
    run_node(TruthSim, args)


if __name__ == "__main__":
    main()
