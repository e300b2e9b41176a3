"""A ROS 2 peer on Cyclone DDS (PyPI `cyclonedds`), with the ROS 2 type names that a
`rmw_cyclonedds` node uses, for bomi's ROS 2 tests.

  ros2_peer.py listen DOMAIN twist|twist_stamped N  — prints `READY`, then the first N
      samples on rt/cmd_vel as one JSON list;
  ros2_peer.py publish DOMAIN TOPIC SECONDS          — publishes geometry_msgs/PoseStamped
      on rt/TOPIC at 100 Hz: position (1, 2, 3), 90° about z, stamp 7.5 s.
"""
import json
import math
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header
    twist: Twist


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))


def vec(v):
    return [v.x, v.y, v.z]


def listen(domain, kind, n):
    dp = DomainParticipant(domain)
    cls = Twist if kind == "twist" else TwistStamped
    reader = DataReader(dp, Topic(dp, "rt/cmd_vel", cls), qos=RELIABLE)
    print("READY", flush=True)
    got = []
    deadline = time.time() + 30
    while len(got) < n and time.time() < deadline:
        for s in reader.take(N=16):
            tw = s if kind == "twist" else s.twist
            d = {"linear": vec(tw.linear), "angular": vec(tw.angular)}
            if kind != "twist":
                d["stamp"] = s.header.stamp.sec + s.header.stamp.nanosec * 1e-9
                d["frame_id"] = s.header.frame_id
            got.append(d)
        time.sleep(0.005)
    print(json.dumps(got[:n]), flush=True)
    return 0 if len(got) >= n else 1


def publish(domain, topic, seconds):
    dp = DomainParticipant(domain)
    writer = DataWriter(dp, Topic(dp, "rt/" + topic.strip("/"), PoseStamped), qos=RELIABLE)
    h = math.radians(90) / 2
    msg = PoseStamped(
        header=Header(stamp=Time(sec=7, nanosec=500_000_000), frame_id="world"),
        pose=Pose(position=Point(1.0, 2.0, 3.0), orientation=Quaternion(0.0, 0.0, math.sin(h), math.cos(h))),
    )
    end = time.time() + seconds
    while time.time() < end:
        writer.write(msg)
        time.sleep(0.01)
    return 0


if __name__ == "__main__":
    mode, domain = sys.argv[1], int(sys.argv[2])
    if mode == "listen":
        sys.exit(listen(domain, sys.argv[3], int(sys.argv[4])))
    sys.exit(publish(domain, sys.argv[3], float(sys.argv[4])))
