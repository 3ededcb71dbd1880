//! Bag targets: an MCAP storage file opened by `BagReader` (what `camrl replay FILE.mcap`
//! does), every message decoded by schema name, and the bag replayed through the navigator
//! (`nodes::nav::replay`, timer and lockstep, ORCA); and a `metadata.yaml` beside a valid
//! MCAP file (what `camrl replay DIR` reads first); and rosbag2's other storage, a bare
//! sqlite3 `.db3` file and a zstd-compressed one (`.db3.zstd`, rosbag2's per-file
//! compression), seeded with bags rosbags wrote. Properties: no panic, no hang (a replay
//! is bounded by what the bag holds); every rejection names the file; every replayed command
//! is finite.

use camrl::bag::{BagReader, ReadOptions};
use camrl::nav::{NavConfig, Navigator, TickAction};
use camrl::nodes::nav::{replay, ReplayConfig};
use camrl::sim::{OrcaParams, OrcaRobot};

use super::params::scratch;
use crate::fuzz::corpus;
use crate::fuzz::runner::{Target, Verdict};

/// MCAP opcodes and magic, CDR headers, lengths.
const MCAP_DICTIONARY: &[&[u8]] = &[
    b"\x89MCAP0\r\n",
    &[0x01],
    &[0x02],
    &[0x03],
    &[0x04],
    &[0x05],
    &[0x06],
    &[0x0f],
    &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff],
    &[0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x00],
    &[0x00, 0x01, 0x00, 0x00],
    b"cdr",
    b"ros2msg",
    b"zstd",
    b"lz4",
    b"camrl_msgs/msg/TrackedHumanArray",
    b"nav_msgs/msg/Odometry",
];

/// sqlite3's header and rosbag2's table and column names, zstd's frame magic, counts.
const SQLITE_DICTIONARY: &[&[u8]] = &[
    b"SQLite format 3\0",
    b"CREATE TABLE",
    b"messages",
    b"topics",
    b"metadata",
    b"schema",
    b"serialized_metadata",
    b"offered_qos_profiles",
    b"type_description_hash",
    b"timestamp",
    b"topic_id",
    b"data",
    &[0x28, 0xb5, 0x2f, 0xfd],
    &[0xff, 0xff, 0xff, 0xff],
    &[0x00, 0x00, 0x00, 0x00],
    &[0x0d],
    b"cdr",
    b"camrl_msgs/msg/TrackedHumanArray",
    b"nav_msgs/msg/Odometry",
];

/// `metadata.yaml` keys and values.
const METADATA_DICTIONARY: &[&[u8]] = &[
    b"rosbag2_bagfile_information:\n",
    b"  storage_identifier: sqlite3\n",
    b"  compression_mode: FILE\n",
    b"  relative_file_paths:\n    - ",
    b"missing_0.mcap",
    b"fuzz_0.mcap",
    b"  version: 99\n",
    b"message_count: -1",
    b"message_count: 99999999999999999999999",
    b"nanoseconds: 18446744073709551615",
    b"&a [*a, *a]",
    b"{",
    b"\n  ",
    b": ",
    b"- ",
    b"~",
];

pub const TARGETS: &[Target] = &[
    Target {
        name: "bag_mcap",
        dictionary: MCAP_DICTIONARY,
        run: mcap,
        clear: clear_bag,
    },
    Target {
        name: "bag_metadata",
        dictionary: METADATA_DICTIONARY,
        run: metadata,
        clear: clear_bag,
    },
    Target {
        name: "bag_sqlite",
        dictionary: SQLITE_DICTIONARY,
        run: sqlite,
        clear: clear_bag,
    },
    Target {
        name: "bag_zstd",
        dictionary: SQLITE_DICTIONARY,
        run: zstd_file,
        clear: clear_bag,
    },
];

/// Bag errors name the file or folder (all in the scratch folder), or the topic whose
/// message is bad (every topic of the seeds).
fn clear_bag(msg: &str) -> bool {
    msg.contains("camrl_fuzz")
        || ["/humans", "/odom", "/goal_pose", "/cmd_vel"]
            .iter()
            .any(|t| msg.contains(t))
}

/// Reads every message of the bag at `path`, then replays it twice (timer, lockstep).
fn read_and_replay(path: &std::path::Path, allow_truncated: bool) -> Verdict {
    let options = ReadOptions { allow_truncated };
    let bag = match BagReader::open_with(path, &options) {
        Ok(b) => b,
        Err(e) => return Verdict::Rejected(e.to_string()),
    };
    let mut bad_message = None;
    for m in bag.all_messages() {
        if let Err(e) = m.decode() {
            let text = e.to_string();
            assert!(
                text.contains(m.topic()),
                "message error without its topic: {text}"
            );
            bad_message.get_or_insert(text);
        }
    }
    for lockstep in [false, true] {
        let config = ReplayConfig {
            lockstep,
            keep_ticks: true,
            ..ReplayConfig::default()
        };
        let policy = Box::new(OrcaRobot::new(OrcaParams::default()));
        let mut nav = match Navigator::new(NavConfig::default(), policy) {
            Ok(n) => n,
            Err(e) => panic!("default navigator refused: {e}"),
        };
        match replay(&bag, &mut nav, &config) {
            Ok(summary) => {
                for tick in &summary.tick_log {
                    if let TickAction::Command(c) | TickAction::Stop(c) = tick.action {
                        assert!(c.vx.is_finite() && c.vy.is_finite(), "replayed {c:?}");
                    }
                }
            }
            Err(e) => {
                bad_message.get_or_insert(e.to_string());
            }
        }
    }
    match bad_message {
        Some(text) => Verdict::Rejected(text),
        None => Verdict::Accepted,
    }
}

fn mcap(bytes: &[u8]) -> Verdict {
    let file = scratch("fuzz_0.mcap");
    std::fs::write(&file, bytes).unwrap_or_else(|e| panic!("cannot write fuzz input: {e}"));
    // Strict first; a truncated file is then read as far as it goes, as `--allow-truncated`.
    match read_and_replay(&file, false) {
        Verdict::Rejected(e) if e.contains("truncated") => read_and_replay(&file, true),
        v => v,
    }
}

fn metadata(bytes: &[u8]) -> Verdict {
    let dir = scratch("bag");
    if !dir.is_dir() {
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot make {dir:?}: {e}"));
        // A small valid MCAP file beside the fuzzed metadata: the corpus's `valid_small.mcap`.
        let small = corpus::dir("bag_mcap").join("valid_small.mcap");
        std::fs::copy(&small, dir.join("fuzz_0.mcap"))
            .unwrap_or_else(|e| panic!("cannot copy {}: {e}", small.display()));
    }
    std::fs::write(dir.join("metadata.yaml"), bytes)
        .unwrap_or_else(|e| panic!("cannot write fuzz input: {e}"));
    read_and_replay(&dir, false)
}

/// A bare sqlite3 storage file (`camrl replay FILE.db3`).
fn sqlite(bytes: &[u8]) -> Verdict {
    let file = scratch("fuzz_0.db3");
    std::fs::write(&file, bytes).unwrap_or_else(|e| panic!("cannot write fuzz input: {e}"));
    read_and_replay(&file, false)
}

/// A zstd-compressed sqlite3 storage file (rosbag2's `compression_mode: file`).
fn zstd_file(bytes: &[u8]) -> Verdict {
    let file = scratch("fuzz_0.db3.zstd");
    std::fs::write(&file, bytes).unwrap_or_else(|e| panic!("cannot write fuzz input: {e}"));
    read_and_replay(&file, false)
}
