#!/usr/bin/env python3
"""A Cyclone DDS peer of camrl_nav (PyPI `cyclonedds`, an implementation no one here wrote).

It plays a simulator and a robot base at once: publishes `/clock` (sim time starting at
100 s, at the real-time rate), `odom`, `humans` (camrl_msgs/TrackedHumanArray) and
`goal_pose`, all stamped with that sim time, and receives and decodes `cmd_vel` (Twist, or
TwistStamped with --stamped), `/camrl_nav/markers` and `/diagnostics` from camrl_nav.

Prints one JSON verdict on stdout and exits 0 when every check passed, 1 otherwise:
    {"ok": true, "checks": {...}, "counts": {...}, "errors": []}

Loopback only: run it with CYCLONEDDS_URI=file://.../params/cyclone-loopback.xml (the Rust
test sets it). The IDL mirrors follow the Jazzy .msg field order; DDS type names are
`pkg::msg::dds_::Type_` on topics `rt/<name>`, plain CDR (XCDR1) as every ROS 2 RMW uses.
"""

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


# --- builtin_interfaces, std_msgs, geometry_msgs -------------------------------------------
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class ColorRGBA(IdlStruct, typename="std_msgs::msg::dds_::ColorRGBA_"):
    r: float32
    g: float32
    b: float32
    a: float32


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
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


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header
    twist: Twist


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


# --- nav_msgs, rosgraph_msgs, camrl_msgs ----------------------------------------------------
@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


@dataclass
class TrackedHuman(IdlStruct, typename="camrl_msgs::msg::dds_::TrackedHuman_"):
    id: uint64
    position: Point
    velocity: Vector3
    radius: float32
    confidence: float32
    is_occluded: bool


@dataclass
class TrackedHumanArray(IdlStruct, typename="camrl_msgs::msg::dds_::TrackedHumanArray_"):
    header: Header
    humans: sequence[TrackedHuman]


# --- sensor_msgs, visualization_msgs, diagnostic_msgs ----------------------------------------
@dataclass
class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
    header: Header
    format: str
    data: sequence[uint8]


@dataclass
class UVCoordinate(IdlStruct, typename="visualization_msgs::msg::dds_::UVCoordinate_"):
    u: float32
    v: float32


@dataclass
class MeshFile(IdlStruct, typename="visualization_msgs::msg::dds_::MeshFile_"):
    filename: str
    data: sequence[uint8]


@dataclass
class Marker(IdlStruct, typename="visualization_msgs::msg::dds_::Marker_"):
    header: Header
    ns: str
    id: int32
    type: int32
    action: int32
    pose: Pose
    scale: Vector3
    color: ColorRGBA
    lifetime: Duration
    frame_locked: bool
    points: sequence[Point]
    colors: sequence[ColorRGBA]
    texture_resource: str
    texture: CompressedImage
    uv_coordinates: sequence[UVCoordinate]
    text: str
    mesh_resource: str
    mesh_file: MeshFile
    mesh_use_embedded_materials: bool


@dataclass
class MarkerArray(IdlStruct, typename="visualization_msgs::msg::dds_::MarkerArray_"):
    markers: sequence[Marker]


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: uint8
    name: str
    message: str
    hardware_id: str
    values: sequence[KeyValue]


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header
    status: sequence[DiagnosticStatus]


# --- the peer --------------------------------------------------------------------------------
SIM_START = 100.0
GOAL = (0.0, 6.0)
HUMANS = [(2.0, 3.0), (-1.5, 2.0)]


def stamp(t):
    sec = math.floor(t)
    return Time(int(sec), int(round((t - sec) * 1e9)) % 1_000_000_000)


def secs(tm):
    return tm.sec + tm.nanosec * 1e-9


def qos(reliable, depth):
    rel = (Policy.Reliability.Reliable(duration(seconds=1)) if reliable
           else Policy.Reliability.BestEffort)
    # Plain CDR, as ROS 2 RMWs write it.
    return Qos(rel, Policy.History.KeepLast(depth),
               Policy.DataRepresentation(use_cdrv0_representation=True))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--stamped", action="store_true", help="cmd_vel is TwistStamped")
    ap.add_argument("--timeout", type=float, default=8.0, help="give up after this, s")
    ap.add_argument("--node", default="/camrl_nav", help="the node's full name")
    args = ap.parse_args()

    dp = DomainParticipant(args.domain)
    w = lambda name, ty, q: DataWriter(dp, Topic(dp, "rt" + name, ty), qos=q)
    r = lambda name, ty, q: DataReader(dp, Topic(dp, "rt" + name, ty), qos=q)
    clock_w = w("/clock", Clock, qos(False, 1))
    odom_w = w("/odom", Odometry, qos(False, 5))
    humans_w = w("/humans", TrackedHumanArray, qos(False, 5))
    goal_w = w("/goal_pose", PoseStamped, qos(True, 10))
    cmd_type = TwistStamped if args.stamped else Twist
    cmd_r = r("/cmd_vel", cmd_type, qos(True, 10))
    markers_r = r(args.node + "/markers", MarkerArray, qos(True, 10))
    diag_r = r("/diagnostics", DiagnosticArray, qos(True, 10))

    counts = {"cmd_vel": 0, "nonzero": 0, "markers": 0, "diagnostics": 0}
    checks = {
        "cmd_vel_nonzero": False,
        "cmd_vel_speed_limited": True,
        "markers_humans_and_velocity": False,
        "diagnostics_status": False,
    }
    if args.stamped:
        checks["stamped_frame_and_sim_time"] = False
    errors = []
    t0 = time.monotonic()
    done = lambda: all(checks.values()) and counts["nonzero"] >= 3

    while time.monotonic() - t0 < args.timeout and not done():
        sim = SIM_START + (time.monotonic() - t0)
        now = stamp(sim)
        clock_w.write(Clock(now))
        goal_w.write(PoseStamped(Header(now, "odom"),
                                 Pose(Point(GOAL[0], GOAL[1], 0.0), Quaternion(0.0, 0.0, 0.0, 1.0))))
        humans_w.write(TrackedHumanArray(Header(now, "odom"), [
            TrackedHuman(10 + i, Point(x, y, 0.0), Vector3(0.0, -0.5, 0.0), 0.3, 1.0, False)
            for i, (x, y) in enumerate(HUMANS)]))
        # Facing +y (yaw 90°), at rest, at the origin.
        yaw = math.pi / 2
        odom_w.write(Odometry(
            Header(now, "odom"), "base_link",
            PoseWithCovariance(Pose(Point(0.0, 0.0, 0.0),
                                    Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))),
                               [0.0] * 36),
            TwistWithCovariance(Twist(Vector3(0.0, 0.0, 0.0), Vector3(0.0, 0.0, 0.0)), [0.0] * 36)))

        for msg in cmd_r.take(N=100):
            counts["cmd_vel"] += 1
            twist = msg.twist if args.stamped else msg
            speed = math.hypot(twist.linear.x, twist.linear.y)
            if speed > 0.0:
                counts["nonzero"] += 1
                checks["cmd_vel_nonzero"] = True
            if speed > 1.0 + 1e-9 or not math.isfinite(speed):
                checks["cmd_vel_speed_limited"] = False
                errors.append(f"cmd_vel speed {speed}")
            if args.stamped:
                t = secs(msg.header.stamp)
                sim_now = SIM_START + (time.monotonic() - t0)
                if msg.header.frame_id == "base_link" and SIM_START - 1.0 <= t <= sim_now + 0.1:
                    checks["stamped_frame_and_sim_time"] = True
                else:
                    errors.append(f"TwistStamped frame {msg.header.frame_id!r} stamp {t:.3f} "
                                  f"(sim now {sim_now:.3f})")
        for msg in markers_r.take(N=100):
            counts["markers"] += 1
            ns = [m.ns for m in msg.markers]
            if ns.count("humans") == len(HUMANS) and "velocity" in ns and "goal" in ns:
                if all(m.header.frame_id == "odom" for m in msg.markers):
                    checks["markers_humans_and_velocity"] = True
        for msg in diag_r.take(N=100):
            counts["diagnostics"] += 1
            for s in msg.status:
                keys = {kv.key: kv.value for kv in s.values}
                if s.name.startswith("camrl_nav") and "planning_ms" in keys and "odom_age_s" in keys:
                    checks["diagnostics_status"] = True
        time.sleep(0.05)

    ok = done() and not errors
    print(json.dumps({"ok": ok, "checks": checks, "counts": counts, "errors": errors[:10]}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
