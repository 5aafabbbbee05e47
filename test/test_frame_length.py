"""The lockstep frame length is a performance knob, not a modelling choice (DESIGN §4).

The same measurements (2 Hz altimeter, 0.1 Hz optical, a GDTS-like open-loop thrust and one
burn) are fused by the FrameNavigator with frames of 240 s down to 7.5 s. The only thing the
frame length changes is where gravity is re-linearised, so the estimates converge (at second
order) as the frame shrinks and all agree far below their 1σ.
"""
from __future__ import annotations

import numpy as np

from gnc_nodes.flight.frame_navigation import FrameNavigator, NavigatorConfig
from gnc_nodes.models.body import make_body
from gnc_nodes.models.measurements import altimeter_range, optical_direction, perturb_direction
from gnc_nodes.models.thrust import Burn, ThrustSchedule
from gnc_nodes.models.trajectory import HermiteTrajectory
from gnc_nodes.truth.propagator import propagate

SPAN_S = 1920.0  # divisible by every frame length below


class _Batch:
    """Just the fields FrameNavigator reads from the sensor batch messages."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


class _V:
    def __init__(self, v):
        self.x, self.y, self.z = (float(c) for c in v)


def _measurements():
    body = make_body("ellipsoid", semi_axes_m=(267.5, 147.0, 104.5), density_kg_m3=1900.0)
    r0 = np.array([350.0, -100.0, 60.0])
    ol = -body.dynamics.acceleration(r0, np.zeros(3), np.zeros(3))
    burn = Burn(700.0, 20.0, 2e-4 * np.array([0.0, 1.0, 0.0]))
    sched = ThrustSchedule(ol, [burn])
    y0 = np.concatenate([r0 + [3.0, -2.0, 2.0], [0.002, 0.0, -0.002]])
    prop = propagate(body.dynamics, 0.0, y0, SPAN_S, sched, max_step=60.0)
    traj = HermiteTrajectory(prop.t, prop.r, prop.v, prop.a)
    rng = np.random.default_rng(8)
    t_lidar = np.arange(1, int(SPAN_S * 2) + 1) / 2.0
    s_hat = -r0 / np.linalg.norm(r0)
    h = altimeter_range(body.shape, traj.sample(t_lidar)[0], s_hat) + rng.standard_normal(t_lidar.size)
    t_cam = np.arange(1, int(SPAN_S / 10) + 1) * 10.0
    dirs = [perturb_direction(optical_direction(r), 1e-3, rng) for r in traj.sample(t_cam)[0]]
    return body, sched, (t_lidar, h, s_hat), (t_cam, dirs), y0


def _fuse(frame_s, body, sched, lidar, cam, y0):
    cfg = NavigatorConfig(initial_state=list(y0 + [2.0, -1.0, 1.0, 0.001, 0.0, 0.0]),
                          initial_sigma=[5.0, 5.0, 5.0, 0.002, 0.002, 0.002])
    nav = FrameNavigator(cfg, body)
    t_l, h, s_hat = lidar
    t_c, dirs = cam
    command = _Batch(open_loop_acceleration=_V(sched.open_loop_acc),
                     burns=[_Batch(start_time_s=b.start_s, duration_s=b.duration_s,
                                   acceleration=_V(b.acc)) for b in sched.burns])
    edges = np.arange(0.0, SPAN_S + frame_s / 2, frame_s)
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:]), start=1):
        il = (t_l > a) & (t_l <= b)
        ic = [i for i, t in enumerate(t_c) if a < t <= b]
        lid = _Batch(boresight=_V(s_hat), sigma=1.0, time_s=t_l[il], range=h[il],
                     valid=np.ones(il.sum(), bool))
        nc = _Batch(samples=[_Batch(header=_Batch(stamp=_Batch(sec=int(t_c[i]), nanosec=0)),
                                    direction=_V(dirs[i]), sigma=1e-3, valid=True) for i in ic])
        est = nav.process_frame(k, a, b, command, {"lidar": lid, "navcam": nc})
    return est.x, est.P


def test_estimates_converge_as_the_frame_shrinks():
    body, sched, lidar, cam, y0 = _measurements()
    ref_x, ref_P = _fuse(7.5, body, sched, lidar, cam, y0)
    sigma = np.sqrt(np.diag(ref_P))
    diffs = []
    for frame_s in (240.0, 120.0, 60.0, 30.0, 15.0):
        x, _ = _fuse(frame_s, body, sched, lidar, cam, y0)
        diffs.append(np.max(np.abs(x - ref_x) / sigma))
    # second-order convergence: halving the frame divides the difference by ~4 (measured
    # 1.4e-3, 3.6e-4, 9.2e-5, 2.3e-5, 4.6e-6 sigma); require at least 3x per halving
    assert all(a > 3.0 * b for a, b in zip(diffs, diffs[1:])), diffs
    # the default 60 s frame is within 1e-3 sigma of the 7.5 s reference
    assert diffs[2] < 1e-3, diffs
