"""The node graph of one spacecraft: which node publishes and subscribes to which topic.

This table is the one home of the topic wiring. The runner uses it to tell every node how
many subscribers each of its publishers must have matched before the node reports ready
(so that no message of frame 0 is lost to discovery), the recorder uses it for the list of
topics and types to record, and docs/nodes.md documents it.

Topic names use ``{sc}`` for the spacecraft namespace (e.g. ``sc1``).
"""
from __future__ import annotations

from dataclasses import dataclass

TICK_TOPIC = "/gnc/tick"
ACK_TOPIC = "/gnc/ack"
READY_TOPIC = "/gnc/ready"  # start-up handshake only; not recorded (its count depends on timing)
CLOCK_TOPIC = "/clock"


@dataclass(frozen=True)
class NodeSpec:
    """Static description of one node kind."""

    executable: str
    namespaced: bool  # runs in the spacecraft namespace /{sc}
    publishes: dict[str, str]  # topic template -> message type
    subscribes: dict[str, str]
    lockstep: bool = True  # acknowledges every frame on /gnc/ack
    description: str = ""


_TRUTH_PUBS = {
    CLOCK_TOPIC: "rosgraph_msgs/msg/Clock",
    TICK_TOPIC: "gnc_msgs/msg/Tick",
    "/truth/body": "gnc_msgs/msg/BodyState",
    "/{sc}/truth/state": "gnc_msgs/msg/SpacecraftState",
    "/{sc}/truth/segment": "gnc_msgs/msg/TrajectorySegment",
    "/{sc}/truth/touchdown": "gnc_msgs/msg/Touchdown",
    "/{sc}/truth/executed_thrust": "gnc_msgs/msg/ThrustCommand",   # what the actuators did
}

NODE_SPECS: dict[str, NodeSpec] = {
    "truth_sim": NodeSpec(
        executable="truth_sim",
        namespaced=False,
        publishes={**_TRUTH_PUBS, ACK_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={
            ACK_TOPIC: "gnc_msgs/msg/Ack",
            READY_TOPIC: "gnc_msgs/msg/Ack",
            "/{sc}/guidance/thrust_command": "gnc_msgs/msg/ThrustCommand",
        },
        description="Truth dynamics and clock master of the lockstep protocol.",
    ),
    "lidar": NodeSpec(
        executable="lidar",
        namespaced=True,
        publishes={"/{sc}/lidar/ranges": "gnc_msgs/msg/AltimeterRangeArray",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/truth/segment": "gnc_msgs/msg/TrajectorySegment"},
        description="Laser altimeter: ray cast along a fixed body-fixed boresight.",
    ),
    "navcam": NodeSpec(
        executable="navcam",
        namespaced=True,
        publishes={"/{sc}/navcam/observations": "gnc_msgs/msg/OpticalObservationArray",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/truth/segment": "gnc_msgs/msg/TrajectorySegment"},
        description="Navigation camera: direction from the body centre to the spacecraft.",
    ),
    "feature_camera": NodeSpec(
        executable="feature_camera",
        namespaced=True,
        publishes={"/{sc}/feature_camera/measurements": "gnc_msgs/msg/RangeAnglesArray",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/truth/segment": "gnc_msgs/msg/TrajectorySegment"},
        description="Hill-frame camera + LIDAR: angles to the centroid of the visible surface "
                    "features and the range to the surface along that line (Vetrisano 2016).",
    ),
    "centroid_camera": NodeSpec(
        executable="centroid_camera",
        namespaced=True,
        publishes={"/{sc}/centroid_camera/observations": "gnc_msgs/msg/CentroidObservationArray",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/truth/segment": "gnc_msgs/msg/TrajectorySegment",
                    "/{sc}/guidance/image_request": "gnc_msgs/msg/ImageRequest",
                    "/{sc}/nav/estimate": "gnc_msgs/msg/NavEstimate"},
        description="Hill-frame centroid camera: direction to the body centre and apparent "
                    "size R/r (Takahashi 2022 §5.1), plus the images guidance requests; "
                    "the 6/60 deg switch by the previous frame's estimate.",
    ),
    "dv_meter": NodeSpec(
        executable="dv_meter",
        namespaced=True,
        publishes={"/{sc}/dv_meter/measurements": "gnc_msgs/msg/DeltaVMeasurementArray",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/truth/executed_thrust": "gnc_msgs/msg/ThrustCommand"},
        description="Accelerometer-measured ΔV and burn time of each executed burn "
                    "(Takahashi 2022 §5.1).",
    ),
    "nav_filter": NodeSpec(
        executable="nav_filter",
        namespaced=True,
        publishes={"/{sc}/nav/estimate": "gnc_msgs/msg/NavEstimate",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/lidar/ranges": "gnc_msgs/msg/AltimeterRangeArray",
                    "/{sc}/navcam/observations": "gnc_msgs/msg/OpticalObservationArray",
                    "/{sc}/feature_camera/measurements": "gnc_msgs/msg/RangeAnglesArray",
                    "/{sc}/centroid_camera/observations": "gnc_msgs/msg/CentroidObservationArray",
                    "/{sc}/dv_meter/measurements": "gnc_msgs/msg/DeltaVMeasurementArray",
                    "/{sc}/guidance/thrust_command": "gnc_msgs/msg/ThrustCommand"},
        description="Onboard estimator (EKF, UKF, EHF, UHF) on position and velocity.",
    ),
    "guidance": NodeSpec(
        executable="guidance",
        namespaced=True,
        publishes={"/{sc}/guidance/thrust_command": "gnc_msgs/msg/ThrustCommand",
                   "/{sc}/guidance/status": "gnc_msgs/msg/GuidanceStatus",
                   "/{sc}/guidance/image_request": "gnc_msgs/msg/ImageRequest",
                   ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={TICK_TOPIC: "gnc_msgs/msg/Tick",
                    "/{sc}/nav/estimate": "gnc_msgs/msg/NavEstimate"},
        description="Hovering (GDTS), sliding descent, way-point translation, coasting, "
                    "TPBVP hovering or an event-driven command table (Hill frame).",
    ),
    "bag_player": NodeSpec(
        executable="bag_player",
        namespaced=False,
        publishes={CLOCK_TOPIC: "rosgraph_msgs/msg/Clock", TICK_TOPIC: "gnc_msgs/msg/Tick",
                   ACK_TOPIC: "gnc_msgs/msg/Ack",
                   "/{sc}/lidar/ranges": "gnc_msgs/msg/AltimeterRangeArray",
                   "/{sc}/navcam/observations": "gnc_msgs/msg/OpticalObservationArray",
                   "/{sc}/feature_camera/measurements": "gnc_msgs/msg/RangeAnglesArray",
                   "/{sc}/centroid_camera/observations": "gnc_msgs/msg/CentroidObservationArray",
                   "/{sc}/dv_meter/measurements": "gnc_msgs/msg/DeltaVMeasurementArray",
                   "/{sc}/guidance/thrust_command": "gnc_msgs/msg/ThrustCommand",
                   "/{sc}/truth/state": "gnc_msgs/msg/SpacecraftState"},
        subscribes={ACK_TOPIC: "gnc_msgs/msg/Ack", READY_TOPIC: "gnc_msgs/msg/Ack"},
        description="Replays a recorded run (sensors, commands, truth, clock) as lockstep master.",
    ),
    "recorder": NodeSpec(
        executable="recorder",
        namespaced=False,
        publishes={READY_TOPIC: "gnc_msgs/msg/Ack"},
        subscribes={},  # every recorded topic, see recorded_topics()
        lockstep=False,
        description="Writes every topic of the run into one rosbag2-compatible MCAP file.",
    ),
}


def resolve(template: str, spacecraft: str) -> str:
    return template.format(sc=spacecraft)


def recorded_topics(nodes: list[str], spacecraft: str) -> dict[str, str]:
    """Topic -> type of everything the given nodes publish, except the start-up handshake."""
    topics: dict[str, str] = {}
    for name in nodes:
        for tmpl, typ in NODE_SPECS[name].publishes.items():
            if tmpl != READY_TOPIC:
                topics[resolve(tmpl, spacecraft)] = typ
    return dict(sorted(topics.items()))


#: nav_filter's sensor inputs: it subscribes only to the sensors of its ``sensors`` parameter
FILTER_SENSOR_TOPICS = {"lidar": "/{sc}/lidar/ranges", "navcam": "/{sc}/navcam/observations",
                        "feature_camera": "/{sc}/feature_camera/measurements",
                        "centroid_camera": "/{sc}/centroid_camera/observations",
                        "dv_meter": "/{sc}/dv_meter/measurements"}


def subscriptions(name: str, filter_sensors=None) -> list[str]:
    """Topic templates a node subscribes to (nav_filter: only its configured sensors)."""
    topics = list(NODE_SPECS[name].subscribes)
    if name == "nav_filter" and filter_sensors is not None:
        dropped = {t for s, t in FILTER_SENSOR_TOPICS.items() if s not in filter_sensors}
        topics = [t for t in topics if t not in dropped]
    return topics


def expected_subscribers(nodes: list[str], spacecraft: str, with_recorder: bool = True,
                         filter_sensors=None) -> dict[str, int]:
    """Topic -> number of subscribing node processes in this graph."""
    counts: dict[str, int] = {}
    for name in nodes:
        if name == "recorder":
            continue
        for tmpl in subscriptions(name, filter_sensors):
            topic = resolve(tmpl, spacecraft)
            counts[topic] = counts.get(topic, 0) + 1
    if with_recorder:
        for topic in recorded_topics(nodes, spacecraft):
            counts[topic] = counts.get(topic, 0) + 1
    return counts
