#!/usr/bin/env python3
"""Writes a small rosbag2 bag with rosbags (an implementation no one here wrote), for the
Rust reader to read back: sqlite3 or MCAP storage, optionally zstd-compressed per file or
per message, metadata version 8 or 9.

What is written (deterministic; every value a short binary fraction, exact in JSON):
- `/odom` (`nav_msgs/msg/Odometry`, frames odom/base_link), 20 messages every 50 ms;
- `/humans` (`camrl_msgs/msg/TrackedHumanArray`, two humans), 20 messages, 1 ms later;
- `/cmd_vel` (`geometry_msgs/msg/Twist`), 19 messages, 2 ms later;
- `/goal_pose` (`geometry_msgs/msg/PoseStamped`), 2 messages (steps 0 and 10).

Prints one JSON object: storage files, and per topic its type, RIHS01 hash, log times and
a few values per message, which the Rust test `tests/bag_sqlite.rs` compares with its own
reading.

Run: `.venv/bin/python scripts/write_bag.py OUT --storage sqlite3 --compression message`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parent.parent
T0 = 1_700_000_000_000_000_000
STEP = 50_000_000
INFINITE = QosTime(9_223_372_036, 854_775_807)


def typestore():
    """Jazzy's types plus camrl_msgs (from `msg/msg/*.msg`)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted((ROOT / 'msg' / 'msg').glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'camrl_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def qos(reliability: QosReliability, depth: int) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST,
        depth,
        reliability,
        QosDurability.VOLATILE,
        INFINITE,
        INFINITE,
        QosLiveliness.AUTOMATIC,
        INFINITE,
        False,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('out', type=Path, help='bag directory to create')
    parser.add_argument('--storage', choices=['sqlite3', 'mcap'], default='sqlite3')
    parser.add_argument('--compression', choices=['none', 'file', 'message'], default='none')
    parser.add_argument('--version', type=int, choices=[8, 9], default=9)
    args = parser.parse_args()

    store = typestore()
    T = store.types
    Time = T['builtin_interfaces/msg/Time']
    Header = T['std_msgs/msg/Header']
    Point = T['geometry_msgs/msg/Point']
    Vector3 = T['geometry_msgs/msg/Vector3']
    Quaternion = T['geometry_msgs/msg/Quaternion']
    Pose = T['geometry_msgs/msg/Pose']
    import numpy as np

    def header(ns: int, frame: str):
        return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame)

    def pose(x: float, y: float):
        return Pose(position=Point(x=x, y=y, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))

    plugin = StoragePlugin.SQLITE3 if args.storage == 'sqlite3' else StoragePlugin.MCAP
    writer = Writer(args.out, version=args.version, storage_plugin=plugin)
    if args.compression != 'none':
        mode = CompressionMode.FILE if args.compression == 'file' else CompressionMode.MESSAGE
        writer.set_compression(mode, CompressionFormat.ZSTD)
    topics: dict[str, dict] = {}
    with writer:
        conns = {}
        for name, msgtype, q in [
            ('/odom', 'nav_msgs/msg/Odometry', qos(QosReliability.BEST_EFFORT, 5)),
            ('/humans', 'camrl_msgs/msg/TrackedHumanArray', qos(QosReliability.BEST_EFFORT, 5)),
            ('/cmd_vel', 'geometry_msgs/msg/Twist', qos(QosReliability.RELIABLE, 10)),
            ('/goal_pose', 'geometry_msgs/msg/PoseStamped', qos(QosReliability.RELIABLE, 1)),
        ]:
            conns[name] = writer.add_connection(name, msgtype, typestore=store, offered_qos_profiles=[q])
            topics[name] = {'type': msgtype, 'hash': store.hash_rihs01(msgtype), 'log_times': [], 'values': []}

        def write(name: str, ns: int, msg, values) -> None:
            writer.write(conns[name], ns, store.serialize_cdr(msg, topics[name]['type']))
            topics[name]['log_times'].append(ns)
            topics[name]['values'].append(values)

        PoseWithCovariance = T['geometry_msgs/msg/PoseWithCovariance']
        TwistWithCovariance = T['geometry_msgs/msg/TwistWithCovariance']
        Twist = T['geometry_msgs/msg/Twist']
        for k in range(20):
            ns = T0 + k * STEP
            if k in (0, 10):
                goal = T['geometry_msgs/msg/PoseStamped'](header=header(ns, 'odom'), pose=pose(k * 0.5, 6.0))
                write('/goal_pose', ns, goal, [k * 0.5, 6.0])
            x, y = k * 0.25, -k * 0.125
            odom = T['nav_msgs/msg/Odometry'](
                header=header(ns, 'odom'),
                child_frame_id='base_link',
                pose=PoseWithCovariance(pose=pose(x, y), covariance=np.zeros(36)),
                twist=TwistWithCovariance(
                    twist=Twist(linear=Vector3(x=0.5, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36),
                ),
            )
            write('/odom', ns + 1, odom, [x, y])
            humans = [
                T['camrl_msgs/msg/TrackedHuman'](
                    id=i,
                    position=Point(x=i + k * 0.0625, y=2.0 - i, z=0.0),
                    velocity=Vector3(x=0.0625, y=0.0, z=0.0),
                    radius=0.25,
                    confidence=1.0,
                    is_occluded=False,
                )
                for i in range(2)
            ]
            msg = T['camrl_msgs/msg/TrackedHumanArray'](header=header(ns, 'odom'), humans=humans)
            write('/humans', ns + 1_000_000, msg, [[h.position.x, h.position.y] for h in humans])
            if k < 19:
                tw = Twist(linear=Vector3(x=k * 0.0625, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=-0.5))
                write('/cmd_vel', ns + 2_000_000, tw, [k * 0.0625, -0.5])
    files = sorted(p.name for p in args.out.iterdir() if p.name != 'metadata.yaml')
    print(json.dumps({'files': files, 'topics': topics}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
