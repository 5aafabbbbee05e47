"""A single real node process driven over DDS by the test, which plays the clock master.

Shows the protocol a user's own launch-free test follows: start the node with a parameter
file, wait for its ready announcement, publish a Tick and the frame's truth segment, and
assert on what the node publishes.
"""
from __future__ import annotations

import subprocess
import time

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from gnc_msgs.msg import Ack, AltimeterRangeArray, Tick, TrajectorySegment
from gnc_nodes import graph
from gnc_nodes.nodes.lockstep import LOCKSTEP_QOS
from gnc_nodes.nodes.params import to_float_array
from gnc_nodes.runner import DomainLease, node_command, ros_environment, write_param_files

pytestmark = pytest.mark.ros

RADIUS = 200.0


@pytest.fixture
def lidar_process(tmp_path):
    lease = DomainLease()
    params = {"lidar": {
        "spacecraft": "sc1", "seed": 3, "rate_hz": 2.0, "sigma_m": 0.5, "max_range_m": 1000.0,
        "boresight": [0.0, 0.0, -1.0], "body.model": "ellipsoid",
        "body.semi_axes_m": [RADIUS, RADIUS, RADIUS],
        "expected_subscribers": ["/sc1/lidar/ranges=1", "/gnc/ack=1", "/gnc/ready=1"]}}
    files = write_param_files(params, {"lidar": "/sc1/lidar"}, tmp_path)
    log = open(tmp_path / "lidar.log", "w")
    proc = subprocess.Popen(node_command("lidar", "/sc1/lidar", files["lidar"]),
                            env=ros_environment(lease.domain_id), stdout=log,
                            stderr=subprocess.STDOUT)
    yield lease.domain_id, proc, tmp_path / "lidar.log"
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    log.close()
    lease.release()


def test_lidar_node_samples_the_segment(lidar_process):
    domain, proc, log_path = lidar_process
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node("test_master", context=ctx)
        got = {"ranges": [], "acks": [], "ready": []}
        node.create_subscription(AltimeterRangeArray, "/sc1/lidar/ranges", got["ranges"].append,
                                 LOCKSTEP_QOS)
        node.create_subscription(Ack, graph.ACK_TOPIC, got["acks"].append, LOCKSTEP_QOS)
        node.create_subscription(Ack, graph.READY_TOPIC, got["ready"].append, LOCKSTEP_QOS)
        pub_tick = node.create_publisher(Tick, graph.TICK_TOPIC, LOCKSTEP_QOS)
        pub_seg = node.create_publisher(TrajectorySegment, "/sc1/truth/segment", LOCKSTEP_QOS)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)

        def spin_until(cond, timeout=60.0):
            end = time.monotonic() + timeout
            while not cond():
                ex.spin_once(timeout_sec=0.05)
                assert proc.poll() is None, log_path.read_text()
                assert time.monotonic() < end, log_path.read_text()

        spin_until(lambda: got["ready"] and pub_tick.get_subscription_count() >= 1
                   and pub_seg.get_subscription_count() >= 1)
        # Frame 1: hovering at rest 300 m above the pole of a 200 m sphere for 10 s.
        seg = TrajectorySegment()
        seg.frame = 1
        seg.time_s = to_float_array([0.0, 10.0])
        seg.position = to_float_array([0.0, 0.0, 300.0, 0.0, 0.0, 300.0])
        seg.velocity = to_float_array(np.zeros(6))
        seg.acceleration = to_float_array(np.zeros(6))
        # the node starts at frame 0; send an empty initialisation frame first
        seg0 = TrajectorySegment(frame=0, time_s=to_float_array([0.0]),
                                 position=to_float_array([0.0, 0.0, 300.0]),
                                 velocity=to_float_array(np.zeros(3)),
                                 acceleration=to_float_array(np.zeros(3)))
        pub_seg.publish(seg0)
        pub_tick.publish(Tick(frame=0, t_start_s=0.0, t_end_s=0.0, final=False))
        pub_seg.publish(seg)
        pub_tick.publish(Tick(frame=1, t_start_s=0.0, t_end_s=10.0, final=True))
        spin_until(lambda: len(got["ranges"]) == 2 and len(got["acks"]) == 2)
        proc.wait(timeout=30)
        assert proc.returncode == 0, log_path.read_text()
    finally:
        ctx.try_shutdown()
    batch = got["ranges"][1]
    assert len(got["ranges"][0].time_s) == 0
    assert len(batch.time_s) == 20  # 2 Hz over (0, 10] s
    ranges = np.asarray(batch.range)
    true = np.asarray(batch.true_range)
    np.testing.assert_allclose(true, 100.0, rtol=1e-12)  # 300 m - 200 m radius, analytic
    assert np.all(np.abs(ranges - true) < 5 * 0.5)  # sigma 0.5 m: all inside 5 sigma
    ack = got["acks"][-1]
    assert ack.node == "/sc1/lidar" and ack.frame == 1
    assert dict(zip(ack.topics, ack.published_counts))["/sc1/lidar/ranges"] == 2
