"""What the sensor nodes share: sampling the frame's truth segment on the sensor's time grid."""
from __future__ import annotations

import math

import numpy as np

from gnc_nodes.models.trajectory import HermiteTrajectory


def sample_times(t_start: float, t_end: float, rate_hz: float, phase_s: float = 0.0) -> np.ndarray:
    """Sample instants t = phase + n / rate with t_start < t <= t_end (absolute grid)."""
    if t_end <= t_start or rate_hz <= 0:
        return np.empty(0)
    n0 = math.floor((t_start - phase_s) * rate_hz + 1e-9) + 1
    n1 = math.floor((t_end - phase_s) * rate_hz + 1e-9)
    return phase_s + np.arange(n0, n1 + 1) / rate_hz


def segment_trajectory(seg) -> HermiteTrajectory:
    t = np.frombuffer(seg.time_s, dtype=np.float64)
    return HermiteTrajectory(t, np.frombuffer(seg.position).reshape(-1, 3),
                             np.frombuffer(seg.velocity).reshape(-1, 3),
                             np.frombuffer(seg.acceleration).reshape(-1, 3))
