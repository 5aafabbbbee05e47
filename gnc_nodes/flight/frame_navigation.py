"""One lockstep frame of onboard navigation, independent of the middleware.

:class:`FrameNavigator` is what ``nav_filter`` does per frame: take the frame's thrust
command and sensor batches (gnc_msgs messages, or the same messages decoded from a bag by
mcap_ros2 — only field names are used), fuse the samples in time order (ties by sensor
name) and predict to the frame end. The ROS node and the offline replay over a bag both
run this class, so they give the same estimates.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gnc_nodes.flight.hover_ekf import ALTIMETER, OPTICAL, HoverEKF, Measurement
from gnc_nodes.models.thrust import command_thrust

FILTER_TYPES = ("ekf",)
STATE_NAMES = ["x", "y", "z", "vx", "vy", "vz"]
#: sensor node -> kind of measurement it provides to the filter
SENSOR_KINDS = {"lidar": ALTIMETER, "navcam": OPTICAL}


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def _stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def measurements_from_batch(kind: str, batch) -> list[Measurement]:
    """One sensor batch message -> filter measurements (invalid samples kept, as NaN)."""
    if kind == ALTIMETER:
        boresight = _vec(batch.boresight)
        ranges = np.where(np.asarray(batch.valid, bool), np.asarray(batch.range, float), np.nan)
        return [Measurement(t, ALTIMETER, h, batch.sigma, boresight)
                for t, h in zip(np.asarray(batch.time_s, float).tolist(), ranges.tolist())]
    return [Measurement(_stamp_s(s.header.stamp), OPTICAL,
                        _vec(s.direction) if s.valid else np.full(3, np.nan), s.sigma)
            for s in batch.samples]


@dataclass
class NavigatorConfig:
    """The nav_filter parameters that define the estimator (ROS parameter names)."""

    filter_type: str = "ekf"
    sensors: list[str] = field(default_factory=lambda: ["lidar", "navcam"])
    accel_noise_psd: float = 1.0e-12   # [m^2/s^3]
    gate_sigma: float = 5.0
    initial_state: list[float] = field(default_factory=lambda: [0.0, 0.0, 500.0, 0.0, 0.0, 0.0])
    initial_sigma: list[float] = field(default_factory=lambda: [10.0, 10.0, 10.0, 0.01, 0.01, 0.01])
    start_time_s: float = 0.0

    @classmethod
    def from_parameters(cls, params: dict) -> "NavigatorConfig":
        """Config from a parameter mapping (extra keys ignored), coercing each value to the
        field's type (YAML reads '1e-12' as a string); a wrong type raises ValueError."""
        values = {}
        for name, default in vars(cls()).items():
            if name not in params:
                continue
            v = params[name]
            try:
                if isinstance(default, float):
                    v = float(v)
                elif isinstance(default, list):
                    kind = float if isinstance(default[0], float) else str
                    v = [kind(x) for x in (v if isinstance(v, (list, tuple)) else [v])]
                else:
                    v = type(default)(v)
            except (TypeError, ValueError):
                raise ValueError(f"{name}: expected {type(default).__name__}, got {v!r}") from None
            values[name] = v
        return cls(**values)

    def validate(self) -> None:
        if self.filter_type not in FILTER_TYPES:
            raise ValueError(f"unknown filter_type {self.filter_type!r}; available: "
                             f"{', '.join(FILTER_TYPES)}")
        unknown = sorted(set(self.sensors) - set(SENSOR_KINDS))
        if unknown or not self.sensors:
            raise ValueError(f"sensors must be a non-empty subset of {sorted(SENSOR_KINDS)}; "
                             f"unknown: {unknown}")
        if len(self.initial_state) != 6 or len(self.initial_sigma) != 6 \
                or min(self.initial_sigma) <= 0:
            raise ValueError("initial_state and initial_sigma need 6 elements, sigmas > 0")
        if not self.accel_noise_psd > 0 or not self.gate_sigma > 0:
            raise ValueError("accel_noise_psd and gate_sigma must be > 0")


@dataclass
class FrameEstimate:
    """Filter output at the end of one frame."""

    frame: int
    t_s: float
    x: np.ndarray
    P: np.ndarray
    results: list  # [(Measurement, UpdateResult)] in processing order


class FrameNavigator:
    """The onboard estimator, fed one lockstep frame at a time."""

    def __init__(self, config: NavigatorConfig, body):
        config.validate()
        self.config = config
        self.sensors = list(config.sensors)
        sig = np.asarray(config.initial_sigma, float)
        self.ekf = HoverEKF(body.gravity, body.spin_rate, np.asarray(config.initial_state, float),
                            np.diag(sig**2), config.accel_noise_psd, gate_sigma=config.gate_sigma,
                            shape=body.shape, t0=config.start_time_s, dynamics=body.dynamics)

    def process_frame(self, frame: int, t_start: float, t_end: float, command, batches: dict
                      ) -> FrameEstimate:
        """Fuse one frame. ``command``: ThrustCommand for the frame or None (frame 0);
        ``batches``: sensor name -> that sensor's batch message for the frame."""
        thrust = command_thrust(command) if command is not None else None
        measurements = []
        for name in self.sensors:
            measurements += measurements_from_batch(SENSOR_KINDS[name], batches[name])
        return self.process_measurements(frame, t_start, t_end, thrust, measurements)

    def process_measurements(self, frame: int, t_start: float, t_end: float, thrust,
                             measurements: list[Measurement]) -> FrameEstimate:
        """:meth:`process_frame` on converted inputs: ``thrust`` = (open-loop acceleration,
        burns) from :func:`command_thrust` or None (frame 0); ``measurements`` = the frame's
        batches of the configured sensors through :func:`measurements_from_batch`, in
        ``sensors`` order. The offline replay converts a bag once and calls this per frame."""
        open_loop, burns = thrust if thrust is not None else (np.zeros(3), [])
        self.ekf.begin_frame(t_start, t_end, open_loop, burns)
        results = self.ekf.process_batch(measurements)
        self.ekf.predict_to(t_end)
        return FrameEstimate(frame, t_end, self.ekf.x, self.ekf.P, results)

    def counts(self) -> dict[str, tuple[int, int, int]]:
        """Cumulative (accepted, rejected by the gate, rejected as invalid) per measurement kind."""
        st = self.ekf.stats
        return {k: (int(st.accepted[k]), int(st.gated[k]), int(st.invalid[k]))
                for k in (ALTIMETER, OPTICAL)}
