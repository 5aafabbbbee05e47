"""nav_filter: the onboard navigation filter.

Per frame it waits for the frame's batch of every configured sensor and the thrust command
that applies to the frame, fuses the measurements in time order (ties by sensor name) with
innovation gating, and publishes a NavEstimate at the frame end with the full covariance,
per-update NIS and cumulative accepted / rejected counts. Estimator selected by
``filter_type`` (this release: ``ekf``, the hovering EKF of gnc_nodes.flight.hover_ekf).
See docs/nodes.md.
"""
from __future__ import annotations

import numpy as np

from gnc_msgs.msg import AltimeterRangeArray, NavEstimate, OpticalObservationArray, ThrustCommand
from gnc_nodes.flight.hover_ekf import ALTIMETER, OPTICAL, HoverEKF, Measurement
from gnc_nodes.nodes.lockstep import LockstepNode, run_node, stamp_from_seconds
from gnc_nodes.nodes.params import command_thrust, declare_body, declare_vector, to_float_array

FILTER_TYPES = ("ekf",)
STATE_NAMES = ["x", "y", "z", "vx", "vy", "vz"]
SENSOR_INPUTS = {  # sensor name -> (message type, topic relative to the namespace, filter kind)
    "lidar": (AltimeterRangeArray, "lidar/ranges", ALTIMETER),
    "navcam": (OpticalObservationArray, "navcam/observations", OPTICAL),
}


def measurements_from_batch(kind: str, batch) -> list[Measurement]:
    """Convert one sensor batch message into filter measurements (invalid samples kept as NaN)."""
    if kind == ALTIMETER:
        b = batch.boresight
        boresight = np.array([b.x, b.y, b.z])
        ranges = np.where(np.asarray(batch.valid, bool), np.frombuffer(batch.range), np.nan)
        return [Measurement(t, ALTIMETER, h, batch.sigma, boresight)
                for t, h in zip(np.frombuffer(batch.time_s).tolist(), ranges.tolist())]
    out = []
    for s in batch.samples:
        t = s.header.stamp.sec + s.header.stamp.nanosec * 1e-9
        d = s.direction
        value = np.array([d.x, d.y, d.z]) if s.valid else np.full(3, np.nan)
        out.append(Measurement(t, OPTICAL, value, s.sigma))
    return out


class NavFilter(LockstepNode):
    def __init__(self):
        super().__init__("nav_filter")
        body = declare_body(self)
        self.declare_parameter("filter_type", "ekf")
        self.declare_parameter("sensors", ["lidar", "navcam"])
        self.declare_parameter("accel_noise_psd", 1.0e-12)
        self.declare_parameter("gate_sigma", 5.0)
        self.declare_parameter("start_time_s", 0.0)
        x0 = declare_vector(self, "initial_state", [0.0, 0.0, 500.0, 0.0, 0.0, 0.0])
        sig = declare_vector(self, "initial_sigma", [10.0, 10.0, 10.0, 0.01, 0.01, 0.01])
        self.filter_type = self.get_parameter("filter_type").value
        if self.filter_type not in FILTER_TYPES:
            raise ValueError(f"unknown filter_type {self.filter_type!r}; available: "
                             f"{', '.join(FILTER_TYPES)}")
        self.sensors = [s for s in self.get_parameter("sensors").value if s]
        unknown = sorted(set(self.sensors) - set(SENSOR_INPUTS))
        if unknown or not self.sensors:
            raise ValueError(f"sensors must be a non-empty subset of {sorted(SENSOR_INPUTS)}; "
                             f"unknown: {unknown}")
        if x0.size != 6 or sig.size != 6 or np.any(sig <= 0):
            raise ValueError("initial_state and initial_sigma need 6 elements, sigmas > 0")
        self.ekf = HoverEKF(body.gravity, body.spin_rate, x0, np.diag(sig**2),
                            self.get_parameter("accel_noise_psd").value,
                            gate_sigma=self.get_parameter("gate_sigma").value, shape=body.shape,
                            t0=self.get_parameter("start_time_s").value, dynamics=body.dynamics)
        self.pub = self.counted_publisher(NavEstimate, "nav/estimate")
        for name in self.sensors:
            msg_type, topic, _ = SENSOR_INPUTS[name]
            self.add_input(name, msg_type, topic)
        self.add_input("command", ThrustCommand, "guidance/thrust_command", required_from_frame=1)

    def on_frame(self, tick, inputs) -> None:
        if "command" in inputs:
            open_loop, burns = command_thrust(inputs["command"])
        else:
            open_loop, burns = np.zeros(3), []
        self.ekf.begin_frame(tick.t_start_s, tick.t_end_s, open_loop, burns)
        batch = []
        for name in self.sensors:
            batch += measurements_from_batch(SENSOR_INPUTS[name][2], inputs[name])
        results = self.ekf.process_batch(batch)
        self.ekf.predict_to(tick.t_end_s)
        self.pub.publish(self._estimate_msg(tick, results))

    def _estimate_msg(self, tick, results) -> NavEstimate:
        msg = NavEstimate()
        stamp_from_seconds(msg.header.stamp, tick.t_end_s)
        msg.header.frame_id = self.frame_id
        msg.frame = tick.frame
        msg.filter_type = self.filter_type
        msg.state_names = STATE_NAMES
        msg.state = to_float_array(self.ekf.x)
        msg.covariance = to_float_array(self.ekf.P.ravel())
        msg.update_sensor = [m.sensor for m, _ in results]
        msg.update_time_s = to_float_array([m.t for m, _ in results])
        msg.update_nis = to_float_array([r.nis for _, r in results])
        msg.update_dof = [int(r.dof) for _, r in results]
        msg.update_accepted = [bool(r.accepted) for _, r in results]
        stats = self.ekf.stats
        kinds = [ALTIMETER, OPTICAL]
        msg.sensor_names = kinds
        msg.accepted_count = [int(stats.accepted[k]) for k in kinds]
        msg.rejected_gate_count = [int(stats.gated[k]) for k in kinds]
        msg.rejected_invalid_count = [int(stats.invalid[k]) for k in kinds]
        return msg


def main(args=None):
    run_node(NavFilter, args)


if __name__ == "__main__":
    main()
