#!/usr/bin/env python3
"""Generate CDR test vectors and message definitions for camrl's ROS 2 message mirrors.

An implementation that no one here wrote (rosbags 0.11.9, its ROS 2 Jazzy type store)
is the reference for camrl's hand-written serde mirrors in `src/ros/msgs/`:

1. Build the type store: Jazzy's standard types, plus `people_msgs` (not in the store;
   its two `.msg` texts are below, as shipped for ROS 2 by wg-perception/people), plus
   our own `camrl_msgs` read from `msg/msg/*.msg` (their one source).
2. For every mirrored type, serialize samples with rosbags: a distinctive one (non-zero
   fields, strings of odd lengths to exercise alignment, sequences of several elements)
   and an all-default one (zeros, empty strings and sequences).
3. Write one JSON file per type to `tests/data/cdr/<pkg>__msg__<Type>.json` holding the
   type name, the full rosbag2 message definition, the RIHS01 type hash and the samples
   (fields as nested JSON, bytes as hex including the 4-byte encapsulation header).
4. Write `src/ros/msgs/definitions.rs`: each standard type's own `.msg` text (once; the
   Rust side composes the dependency-expanded MCAP schema) and the RIHS01 hashes.

Run from anywhere: `.venv/bin/python scripts/gen_cdr_vectors.py` (writes) or with
`--check` (fails if any output is out of date). The Rust tests in `src/ros/msgs/`
decode every sample with cdr-encoding, compare every field, and re-encode byte-exactly.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parent.parent
VECTOR_DIR = ROOT / 'tests' / 'data' / 'cdr'
DEFINITIONS_RS = ROOT / 'src' / 'ros' / 'msgs' / 'definitions.rs'
OWN_MSG_DIR = ROOT / 'msg' / 'msg'
OWN_PACKAGE = 'camrl_msgs'

# people_msgs (ROS 1-era, as shipped for ROS 2 by wg-perception/people).
PEOPLE_MSGS = {
    'people_msgs/msg/Person': (
        'string name\n'
        'geometry_msgs/Point position\n'
        'geometry_msgs/Point velocity\n'
        'float64 reliability\n'
        'string[] tagnames\n'
        'string[] tags\n'
    ),
    'people_msgs/msg/People': ('std_msgs/Header header\npeople_msgs/Person[] people\n'),
}

# Every type camrl mirrors, in the order of src/ros/msgs/ (dependencies included).
MIRRORED = [
    'builtin_interfaces/msg/Time',
    'builtin_interfaces/msg/Duration',
    'std_msgs/msg/Header',
    'std_msgs/msg/ColorRGBA',
    'geometry_msgs/msg/Point',
    'geometry_msgs/msg/Vector3',
    'geometry_msgs/msg/Quaternion',
    'geometry_msgs/msg/Pose',
    'geometry_msgs/msg/PoseStamped',
    'geometry_msgs/msg/PoseWithCovariance',
    'geometry_msgs/msg/Twist',
    'geometry_msgs/msg/TwistStamped',
    'geometry_msgs/msg/TwistWithCovariance',
    'geometry_msgs/msg/Transform',
    'geometry_msgs/msg/TransformStamped',
    'nav_msgs/msg/Odometry',
    'rosgraph_msgs/msg/Clock',
    'tf2_msgs/msg/TFMessage',
    'sensor_msgs/msg/CompressedImage',
    'visualization_msgs/msg/UVCoordinate',
    'visualization_msgs/msg/MeshFile',
    'visualization_msgs/msg/Marker',
    'visualization_msgs/msg/MarkerArray',
    'diagnostic_msgs/msg/KeyValue',
    'diagnostic_msgs/msg/DiagnosticStatus',
    'diagnostic_msgs/msg/DiagnosticArray',
    'people_msgs/msg/Person',
    'people_msgs/msg/People',
    'lifecycle_msgs/msg/State',
    'lifecycle_msgs/msg/Transition',
    'lifecycle_msgs/msg/TransitionDescription',
    'lifecycle_msgs/msg/TransitionEvent',
    'camrl_msgs/msg/TrackedHuman',
    'camrl_msgs/msg/TrackedHumanArray',
]

NUMPY_DTYPES = {
    'bool': np.bool_,
    'byte': np.uint8,
    'char': np.uint8,
    'int8': np.int8,
    'uint8': np.uint8,
    'int16': np.int16,
    'uint16': np.uint16,
    'int32': np.int32,
    'uint32': np.uint32,
    'int64': np.int64,
    'uint64': np.uint64,
    'float32': np.float32,
    'float64': np.float64,
}


def make_typestore():
    """Jazzy store plus people_msgs and camrl_msgs."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    extra = {}
    for name, text in PEOPLE_MSGS.items():
        extra.update(get_types_from_msg(text, name))
    for path in sorted(OWN_MSG_DIR.glob('*.msg')):
        extra.update(get_types_from_msg(path.read_text(), f'{OWN_PACKAGE}/msg/{path.stem}'))
    ts.register(extra)
    return ts


# ---------------------------------------------------------------------------------------
# Sample values. Floats are exactly representable where the field is float32 (checked),
# and short decimals elsewhere, so that JSON round-trips them exactly.


def time(sec, nanosec):
    return {'sec': sec, 'nanosec': nanosec}


def header(sec, nanosec, frame_id):
    return {'stamp': time(sec, nanosec), 'frame_id': frame_id}


def xyz(x, y, z):
    return {'x': x, 'y': y, 'z': z}


def quat(x, y, z, w):
    return {'x': x, 'y': y, 'z': z, 'w': w}


def pose(k):
    return {
        'position': xyz(1.5 * k, -2.25 * k, 3.125 * k),
        'orientation': quat(0.125 * k, -0.25 * k, 0.5, 0.8125),
    }


def twist(k):
    return {'linear': xyz(0.5 * k, -0.25 * k, 0.125), 'angular': xyz(0.0625, -0.75 * k, 1.25 * k)}


def transform_stamped(k, frame, child):
    return {
        'header': header(1700000000 + k, 1000 * k + 7, frame),
        'child_frame_id': child,
        'transform': {
            'translation': xyz(0.1 * k, -0.2 * k, 0.3 * k),
            'rotation': quat(0.0, 0.0, -0.375 * k, 0.9),
        },
    }


def compressed_image(fmt, data):
    return {'header': header(12, 34, 'camera'), 'format': fmt, 'data': data}


def color(r, g, b, a):
    return {'r': r, 'g': g, 'b': b, 'a': a}


def marker(k, ns):
    return {
        'header': header(1700000100 + k, 250000000, 'odom_frame_7'),
        'ns': ns,
        'id': 40 + k,
        'type': 2,
        'action': 3 - k,
        'pose': pose(k + 1),
        'scale': xyz(0.6, 0.7 * k + 0.1, 1.8),
        'color': color(0.25, 0.5, 0.75, 0.875),
        'lifetime': time(1, 500000000),
        'frame_locked': True,
        'points': [xyz(1.0 * i, -1.0 * i - 0.5, 0.25) for i in range(1, 4)],
        'colors': [color(1.0, 0.0625, 0.125, 0.5), color(0.5, 0.25, 1.0, 0.75)],
        'texture_resource': 'tex.png',
        'texture': compressed_image('png', [1, 2, 3, 250, 255]),
        'uv_coordinates': [{'u': 0.25, 'v': 0.75}, {'u': -0.5, 'v': 1.5}],
        'text': 'human 3',
        'mesh_resource': 'package://camrl/m.stl',
        'mesh_file': {'filename': 'mesh.dae', 'data': [7, 8, 9]},
        'mesh_use_embedded_materials': True,
    }


def key_value(key, value):
    return {'key': key, 'value': value}


def diagnostic_status(level, name, message):
    return {
        'level': level,
        'name': name,
        'message': message,
        'hardware_id': 'robot_1',
        'values': [
            key_value('odom_age_s', '0.75'),
            key_value('humans', '12'),
            key_value('inference_ms', '1.9'),
        ],
    }


def person(k):
    return {
        'name': f'h{17 + k}',
        'position': xyz(2.5 + k, -1.25 * k, 0.0625),
        'velocity': xyz(0.75, -0.5 * k, 0.03125),
        'reliability': 0.9 - 0.25 * k,
        'tagnames': ['id', 'group'],
        'tags': [str(17 + k), 'abc'],
    }


def tracked_human(k):
    return {
        'id': 0xFEDCBA9876543210 - k,
        'position': xyz(3.5 - k, 1.25 * k + 0.5, 0.5),
        'velocity': xyz(-0.75, 0.125 * k, 0.015625),
        'radius': 0.375 - 0.0625 * k,
        'confidence': 0.875,
        'is_occluded': k == 1,
    }


def lifecycle_state(state_id, label):
    return {'id': state_id, 'label': label}


def lifecycle_transition(transition_id, label):
    return {'id': transition_id, 'label': label}


def covariance(scale, offset):
    return [scale * i + offset for i in range(36)]


DISTINCTIVE = {
    'builtin_interfaces/msg/Time': time(1700000123, 456789012),
    'builtin_interfaces/msg/Duration': time(-2, 999999999),
    'std_msgs/msg/Header': header(1700000001, 123456789, 'odom_frame_7'),
    'std_msgs/msg/ColorRGBA': color(0.25, 0.5, 0.75, 0.875),
    'geometry_msgs/msg/Point': xyz(1.5, -2.25, 3.125),
    'geometry_msgs/msg/Vector3': xyz(0.1, -0.2, 0.3),
    'geometry_msgs/msg/Quaternion': quat(0.125, -0.25, 0.5, 0.8125),
    'geometry_msgs/msg/Pose': pose(1),
    'geometry_msgs/msg/PoseStamped': {'header': header(5, 6, 'mapx1'), 'pose': pose(2)},
    'geometry_msgs/msg/PoseWithCovariance': {'pose': pose(3), 'covariance': covariance(0.5, 0.25)},
    'geometry_msgs/msg/Twist': twist(1),
    'geometry_msgs/msg/TwistStamped': {'header': header(7, 8, 'base_link'), 'twist': twist(2)},
    'geometry_msgs/msg/TwistWithCovariance': {
        'twist': twist(3),
        'covariance': covariance(-0.125, -1.0),
    },
    'geometry_msgs/msg/Transform': transform_stamped(1, 'odom', 'base')['transform'],
    'geometry_msgs/msg/TransformStamped': transform_stamped(2, 'odom', 'base_link'),
    'nav_msgs/msg/Odometry': {
        'header': header(1700000002, 5, 'odom'),
        'child_frame_id': 'base_link_x',
        'pose': {'pose': pose(4), 'covariance': covariance(0.25, 0.5)},
        'twist': {'twist': twist(4), 'covariance': covariance(0.0625, -2.0)},
    },
    'rosgraph_msgs/msg/Clock': {'clock': time(42, 250000000)},
    'tf2_msgs/msg/TFMessage': {
        'transforms': [
            transform_stamped(1, 'a', 'bb'),
            transform_stamped(2, 'ccc', 'dddd'),
            transform_stamped(3, 'odom', 'base_link'),
        ],
    },
    'sensor_msgs/msg/CompressedImage': compressed_image('jpeg', [255, 216, 255, 224, 0, 16, 74]),
    'visualization_msgs/msg/UVCoordinate': {'u': 0.25, 'v': -0.75},
    'visualization_msgs/msg/MeshFile': {'filename': 'package://camrl/mesh.dae', 'data': [7, 8, 9]},
    'visualization_msgs/msg/Marker': marker(1, 'camrl_attention'),
    'visualization_msgs/msg/MarkerArray': {'markers': [marker(1, 'attn'), marker(2, 'goal_x')]},
    'diagnostic_msgs/msg/KeyValue': key_value('odom_age_s', '0.125'),
    'diagnostic_msgs/msg/DiagnosticStatus': diagnostic_status(1, 'camrl_nav: inputs', 'odom stale'),
    'diagnostic_msgs/msg/DiagnosticArray': {
        'header': header(1700000003, 77, 'x'),
        'status': [
            diagnostic_status(2, 'camrl_nav: watchdog', 'stopped'),
            diagnostic_status(0, 'camrl_nav: policy', 'ok'),
        ],
    },
    'people_msgs/msg/Person': person(0),
    'people_msgs/msg/People': {
        'header': header(1700000004, 99, 'map'),
        'people': [person(0), person(1), person(2)],
    },
    'lifecycle_msgs/msg/State': lifecycle_state(13, 'activating'),
    'lifecycle_msgs/msg/Transition': lifecycle_transition(41, 'transition_failure'),
    'lifecycle_msgs/msg/TransitionDescription': {
        'transition': lifecycle_transition(6, 'shutdown'),
        'start_state': lifecycle_state(2, 'inactive'),
        'goal_state': lifecycle_state(12, 'shuttingdown'),
    },
    'lifecycle_msgs/msg/TransitionEvent': {
        'timestamp': 1700000006123456789,
        'transition': lifecycle_transition(30, 'transition_success'),
        'start_state': lifecycle_state(13, 'activating'),
        'goal_state': lifecycle_state(3, 'active'),
    },
    'camrl_msgs/msg/TrackedHuman': tracked_human(0),
    'camrl_msgs/msg/TrackedHumanArray': {
        'header': header(1700000005, 500, 'odom'),
        'humans': [tracked_human(0), tracked_human(1), tracked_human(2)],
    },
}


# ---------------------------------------------------------------------------------------
# Fields (nested JSON) <-> rosbags message objects.


def base_name(desc):
    """Primitive type name of a BASE field description."""
    return desc[1][0]


def default_value(ts, desc):
    kind, rest = desc
    if kind == Nodetype.BASE:
        name = rest[0]
        if name == 'bool':
            return False
        if name in ('string', 'wstring'):
            return ''
        if name.startswith('float'):
            return 0.0
        return 0
    if kind == Nodetype.NAME:
        return default_fields(ts, rest)
    if kind == Nodetype.ARRAY:
        sub, count = rest
        return [default_value(ts, sub) for _ in range(count)]
    return []  # SEQUENCE


def default_fields(ts, typename):
    _, fdefs = ts.fielddefs[typename]
    return {name: default_value(ts, desc) for name, desc in fdefs}


def build(ts, typename, fields):
    """A rosbags message object of `typename` from nested JSON `fields`."""
    _, fdefs = ts.fielddefs[typename]
    names = [name for name, _ in fdefs]
    if sorted(names) != sorted(fields):
        raise ValueError(f'{typename}: fields {sorted(fields)} != definition {sorted(names)}')
    kwargs = {name: build_value(ts, desc, fields[name], f'{typename}.{name}') for name, desc in fdefs}
    return ts.types[typename](**kwargs)


def build_value(ts, desc, value, where):
    kind, rest = desc
    if kind == Nodetype.BASE:
        if rest[0] == 'float32' and float(np.float32(value)) != value:
            raise ValueError(f'{where}: {value} is not exactly representable as float32')
        return value
    if kind == Nodetype.NAME:
        return build(ts, rest, value)
    sub, count = rest
    if kind == Nodetype.ARRAY and len(value) != count:
        raise ValueError(f'{where}: array needs {count} elements, has {len(value)}')
    if sub[0] == Nodetype.BASE and base_name(sub) not in ('string', 'wstring'):
        if base_name(sub) == 'float32':
            for v in value:
                build_value(ts, sub, v, where)
        return np.array(value, dtype=NUMPY_DTYPES[base_name(sub)])
    return [build_value(ts, sub, v, where) for v in value]


def to_fields(ts, typename, msg):
    """Nested JSON fields of a rosbags message object (the inverse of `build`)."""
    _, fdefs = ts.fielddefs[typename]
    return {name: to_value(ts, desc, getattr(msg, name)) for name, desc in fdefs}


def to_value(ts, desc, value):
    kind, rest = desc
    if kind == Nodetype.BASE:
        if isinstance(value, np.generic):
            return value.item()
        return value
    if kind == Nodetype.NAME:
        return to_fields(ts, rest, value)
    sub, _ = rest
    return [to_value(ts, sub, v) for v in value]


# ---------------------------------------------------------------------------------------
# Outputs.


def own_text(ts, typename):
    """Own `.msg` text of a type, as rosbags normalises it (no comments or defaults)."""
    return ts.generate_msgdef(typename, ros_version=2)[0].split('=' * 80)[0]


def short_floats(value):
    """Round floats to 9 decimals so that their JSON text is short and parses exactly."""
    if isinstance(value, float):
        return round(value, 9)
    if isinstance(value, dict):
        return {k: short_floats(v) for k, v in value.items()}
    if isinstance(value, list):
        return [short_floats(v) for v in value]
    return value


def vector_file(ts, typename):
    samples = []
    for name, fields in (('distinctive', DISTINCTIVE[typename]), ('defaults', None)):
        if fields is None:
            fields = default_fields(ts, typename)
        fields = short_floats(fields)
        msg = build(ts, typename, fields)
        data = ts.serialize_cdr(msg, typename)
        if data[:4] != b'\x00\x01\x00\x00':
            raise ValueError(f'{typename}: unexpected encapsulation header {data[:4].hex()}')
        back = to_fields(ts, typename, ts.deserialize_cdr(data, typename))
        if back != fields:
            raise ValueError(f'{typename}/{name}: rosbags round trip differs')
        samples.append({'name': name, 'fields': fields, 'cdr_hex': data.hex()})
    doc = {
        'type': typename,
        'generator': 'scripts/gen_cdr_vectors.py (rosbags 0.11.9, Stores.ROS2_JAZZY)',
        'definition': ts.generate_msgdef(typename, ros_version=2)[0],
        'type_hash': ts.hash_rihs01(typename),
        'samples': samples,
    }
    return json.dumps(doc, indent=1) + '\n'


def rust_str(text):
    if '"#' in text:
        raise ValueError('definition text contains "#')
    return f'r#"{text}"#'


def definitions_rs(ts):
    standard = [t for t in MIRRORED if not t.startswith(f'{OWN_PACKAGE}/')]
    lines = [
        '//! Message definitions of the standard types camrl mirrors: each type\'s own `.msg` text',
        '//! (comments and defaults dropped, as rosbags normalises it) and its RIHS01 type hash.',
        '//!',
        '//! GENERATED by `scripts/gen_cdr_vectors.py` from rosbags 0.11.9 (`Stores.ROS2_JAZZY`,',
        '//! plus `people_msgs` from the script); do not edit. `camrl_msgs` texts are not here:',
        '//! they are `include_str!`-ed from `msg/msg/`, their one source.',
        '',
        '/// `(type name "pkg/msg/Type", own .msg text)` of every standard mirrored type.',
        '#[rustfmt::skip]',
        'pub(crate) const STANDARD_TEXTS: &[(&str, &str)] = &[',
    ]
    for t in standard:
        lines.append(f'    ("{t}", {rust_str(own_text(ts, t))}),')
    lines += [
        '];',
        '',
        '/// `(type name "pkg/msg/Type", RIHS01 type hash)` of every mirrored type, ours included.',
        '#[rustfmt::skip]',
        'pub(crate) const TYPE_HASHES: &[(&str, &str)] = &[',
    ]
    for t in MIRRORED:
        lines.append(f'    ("{t}", "{ts.hash_rihs01(t)}"),')
    lines += ['];', '']
    return '\n'.join(lines)


def outputs():
    ts = make_typestore()
    missing = set(MIRRORED) - set(DISTINCTIVE)
    if missing:
        raise ValueError(f'no distinctive sample for {sorted(missing)}')
    files = {}
    for t in MIRRORED:
        pkg, _, name = t.split('/')
        files[VECTOR_DIR / f'{pkg}__msg__{name}.json'] = vector_file(ts, t)
    files[DEFINITIONS_RS] = definitions_rs(ts)
    return files


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true', help='fail if outputs are out of date')
    args = parser.parse_args()
    files = outputs()
    stale = [p for p, text in files.items() if not p.exists() or p.read_text() != text]
    extra = [p for p in VECTOR_DIR.glob('*.json') if p not in files]
    if args.check:
        for p in stale + extra:
            print(f'out of date: {p.relative_to(ROOT)}', file=sys.stderr)
        return 1 if stale or extra else 0
    VECTOR_DIR.mkdir(parents=True, exist_ok=True)
    for p in extra:
        p.unlink()
    for p in stale:
        p.write_text(files[p])
        print(f'wrote {p.relative_to(ROOT)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
