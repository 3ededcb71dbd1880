#!/usr/bin/env python3
"""Independent check of rosbag2 (MCAP) bags with rosbags, an implementation no one here wrote.

For every bag given (a directory with metadata.yaml):

1. Build the type store: rosbags' ROS 2 Jazzy types plus our `camrl_msgs` from
   `msg/msg/*.msg` (their one source).
2. Open the bag with `rosbags.rosbag2.Reader` (metadata.yaml + the MCAP summary and chunks).
3. Per connection: the type must be known; for standard types the schema text must equal
   rosbags' own `ros2msg` definition; the recorded type hash must equal rosbags' RIHS01.
4. Deserialize every message, re-serialize it and compare byte for byte; check that log
   times never decrease and that per-topic counts match metadata.yaml.
5. Print a summary (or `--json`: one JSON object per bag, which the Rust test
   `tests/bag_replay.rs` compares with its own reader) and exit 1 on any problem.

Run: `.venv/bin/python scripts/check_bag.py bagfiles/circle5_orca_case0 [--json]`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from ruamel.yaml import YAML
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parent.parent
OWN_MSG_DIR = ROOT / 'msg' / 'msg'
OWN_PACKAGE = 'camrl_msgs'


def typestore():
    """Jazzy's types plus camrl_msgs."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(OWN_MSG_DIR.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'{OWN_PACKAGE}/msg/{path.stem}'))
    store.register(types)
    return store


def custom_data(bag: Path) -> dict | None:
    """`custom_data` of metadata.yaml (rosbags' Reader does not expose it)."""
    meta = YAML(typ='safe').load((bag / 'metadata.yaml').read_text())
    return meta['rosbag2_bagfile_information'].get('custom_data')


def values(msgtype: str, msg, acc: dict) -> None:
    """A few decoded values per type, for the Rust side to compare."""
    if msgtype == 'nav_msgs/msg/Odometry':
        p = msg.pose.pose.position
        acc['last_xy'] = [p.x, p.y]
        acc['frames'] = [msg.header.frame_id, msg.child_frame_id]
    elif msgtype == f'{OWN_PACKAGE}/msg/TrackedHumanArray':
        acc['last_xy'] = [[h.position.x, h.position.y] for h in msg.humans]
        acc['ids'] = [int(h.id) for h in msg.humans]
    elif msgtype == 'geometry_msgs/msg/Twist':
        s = acc.setdefault('sum_linear', [0.0, 0.0])
        s[0] += msg.linear.x
        s[1] += msg.linear.y
    elif msgtype == 'geometry_msgs/msg/PoseStamped':
        acc['last_xy'] = [msg.pose.position.x, msg.pose.position.y]
    elif msgtype == 'rosgraph_msgs/msg/Clock':
        acc['last_ns'] = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
    elif msgtype == 'tf2_msgs/msg/TFMessage':
        acc['children'] = [t.child_frame_id for t in msg.transforms]


def check(bag: Path, store) -> dict:
    """Checks one bag; returns its summary with a list of problems."""
    problems: list[str] = []
    topics: dict[str, dict] = {}
    with Reader(bag) as reader:
        for conn in reader.connections:
            t = topics.setdefault(
                conn.topic,
                {'type': conn.msgtype, 'count': 0, 'metadata_count': 0, 'values': {}},
            )
            t['metadata_count'] += conn.msgcount
            if conn.msgtype not in store.fielddefs:
                problems.append(f'{conn.topic}: type {conn.msgtype} unknown to rosbags')
                continue
            if not conn.msgtype.startswith(f'{OWN_PACKAGE}/'):
                expected, _ = store.generate_msgdef(conn.msgtype, ros_version=2)
                if conn.msgdef.data != expected:
                    problems.append(f'{conn.topic}: schema text differs from rosbags\' definition')
            if conn.digest and conn.digest != store.hash_rihs01(conn.msgtype):
                problems.append(f'{conn.topic}: type hash {conn.digest} is not rosbags\' RIHS01')
            t['qos_profiles'] = len(conn.ext.offered_qos_profiles)
        last = -1
        stamps_equal_log_time = True
        for conn, timestamp, raw in reader.messages():
            t = topics[conn.topic]
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if bytes(store.serialize_cdr(msg, conn.msgtype)) != bytes(raw):
                problems.append(f'{conn.topic}: message at {timestamp} ns does not re-encode byte-exactly')
            if timestamp < last:
                problems.append(f'{conn.topic}: log time {timestamp} ns goes back (after {last})')
            last = timestamp
            header = getattr(msg, 'header', None)
            if header is not None:
                stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
                stamps_equal_log_time &= stamp == timestamp
            t['count'] += 1
            values(conn.msgtype, msg, t['values'])
        for name, t in topics.items():
            if t['count'] != t['metadata_count']:
                problems.append(f'{name}: {t["count"]} messages read, metadata.yaml says {t["metadata_count"]}')
        summary = {
            'bag': str(bag),
            'message_count': reader.message_count,
            'start_ns': reader.start_time,
            'end_ns': reader.end_time,
            'ros_distro': reader.ros_distro,
            'custom_data': custom_data(bag),
            'stamps_equal_log_time': stamps_equal_log_time,
            'topics': topics,
            'problems': problems,
        }
    if sum(t['count'] for t in topics.values()) != summary['message_count']:
        problems.append('message_count of metadata.yaml differs from the messages read')
    return summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('bags', nargs='+', type=Path, help='bag directories')
    parser.add_argument('--json', action='store_true', help='one JSON object per bag')
    args = parser.parse_args()
    store = typestore()
    failed = False
    for bag in args.bags:
        try:
            summary = check(bag, store)
        except Exception as exc:  # noqa: BLE001 - report any reader failure as a problem
            summary = {'bag': str(bag), 'topics': {}, 'problems': [f'rosbags failed: {exc!r}']}
        failed |= bool(summary['problems'])
        if args.json:
            print(json.dumps(summary))
            continue
        print(f'{bag}: {summary.get("message_count", 0)} messages')
        for name, t in sorted(summary['topics'].items()):
            print(f'  {name:<12} {t["type"]:<36} {t["count"]:>6}')
        for p in summary['problems']:
            print(f'  PROBLEM: {p}')
        if not summary['problems']:
            print('  ok: every message deserialized and re-encoded byte-exactly by rosbags')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
