//! Bags from real robots: sqlite3 storage and rosbag2 zstd compression (per file, per
//! message), written by rosbags (`scripts/write_bag.py`), read by our reader and compared
//! with what was written; then damaged in the ways a real bag can be, each a clear error.

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use camrl::bag::{BagError, BagMessage, BagReader};
use camrl::nav::{NavConfig, Navigator};
use camrl::nodes::nav::{replay, ReplayConfig};
use camrl::sim::{OrcaRobot, SimConfig};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Writes a bag with rosbags into `out`; returns what the helper says it wrote. The venv is
/// part of the test set-up (`scripts/setup.sh`), so its absence fails loudly.
fn write_bag(out: &Path, storage: &str, compression: &str, version: u32) -> serde_json::Value {
    let python = Path::new(ROOT).join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run scripts/setup.sh (the test command does) — the rosbags bags cannot be skipped",
        python.display()
    );
    let out_arg = out.to_str().unwrap();
    let result = Process::new(&python)
        .arg(Path::new(ROOT).join("scripts/write_bag.py"))
        .args([out_arg, "--storage", storage, "--compression", compression])
        .args(["--version", version.to_string().as_str()])
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "write_bag.py failed:\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
    serde_json::from_slice(&result.stdout).unwrap()
}

fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Our reading of `bag` equals what rosbags wrote (`written`): topics, types, hashes, QoS,
/// counts, log times in order, decoded values.
fn agrees_with_written(bag: &BagReader, written: &serde_json::Value, what: &str) {
    let topics = bag.topics();
    let names: Vec<&str> = topics.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        ["/cmd_vel", "/goal_pose", "/humans", "/odom"],
        "{what}"
    );
    let mut total = 0;
    for t in &topics {
        let w = &written["topics"][&t.name];
        assert_eq!(
            t.type_name,
            w["type"].as_str().unwrap(),
            "{what} {}",
            t.name
        );
        // sqlite3 keeps the hash per topic, rosbags' MCAP writer only in metadata.yaml (its
        // channels have no `topic_type_hash`): the reader reports it from either.
        let meta = bag.metadata().unwrap();
        let listed = meta
            .topics_with_message_count
            .iter()
            .find(|m| m.topic_metadata.name == t.name)
            .map(|m| m.topic_metadata.type_description_hash.as_str());
        assert_eq!(listed, w["hash"].as_str(), "{what} {}", t.name);
        assert_eq!(
            t.type_hash,
            w["hash"].as_str().unwrap(),
            "{what} {}",
            t.name
        );
        assert_eq!(t.encoding, "cdr");
        // Stored as written: names (metadata v9) or rosbag2's enum numbers (v8).
        let reliable = !(t.name == "/odom" || t.name == "/humans");
        let reliability = match (reliable, bag.metadata().map(|m| m.version)) {
            (true, Some(8)) => "reliability: 1",
            (false, Some(8)) => "reliability: 2",
            (true, _) => "reliability: reliable",
            (false, _) => "reliability: best_effort",
        };
        assert!(
            t.offered_qos_profiles.contains(reliability),
            "{what} {}: {}",
            t.name,
            t.offered_qos_profiles
        );
        let times: Vec<u64> = bag
            .messages(&[&t.name])
            .unwrap()
            .iter()
            .map(|m| m.log_time())
            .collect();
        let expected: Vec<u64> = w["log_times"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        assert_eq!(times, expected, "{what} {}", t.name);
        assert_eq!(t.message_count as usize, expected.len());
        total += expected.len();
    }
    assert_eq!(bag.message_count(), total, "{what}");
    let mut last = 0;
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for m in bag.all_messages() {
        assert!(m.log_time() >= last, "{what}: log-time order");
        last = m.log_time();
        let k = seen.entry(m.topic().to_string()).or_default();
        let w = &written["topics"][m.topic()]["values"][*k];
        *k += 1;
        match m.decode().unwrap() {
            BagMessage::Odometry(o) => {
                let p = o.pose.pose.position;
                assert_eq!(vec![p.x, p.y], f64s(w), "{what}");
                assert_eq!(
                    (o.header.frame_id.as_str(), o.child_frame_id.as_str()),
                    ("odom", "base_link")
                );
                assert_eq!(o.twist.twist.linear.x, 0.5);
                assert_eq!(o.header.stamp.to_nanos() as u64 + 1, m.log_time());
            }
            BagMessage::TrackedHumans(h) => {
                let xy: Vec<Vec<f64>> = w.as_array().unwrap().iter().map(f64s).collect();
                let got: Vec<Vec<f64>> = h
                    .humans
                    .iter()
                    .map(|t| vec![t.position.x, t.position.y])
                    .collect();
                assert_eq!(got, xy, "{what}");
                assert_eq!(h.humans[1].id, 1);
                assert_eq!(h.humans[0].radius, 0.25);
            }
            BagMessage::Twist(tw) => {
                assert_eq!(vec![tw.linear.x, tw.angular.z], f64s(w), "{what}");
            }
            BagMessage::PoseStamped(g) => {
                let p = g.pose.position;
                assert_eq!(vec![p.x, p.y], f64s(w), "{what}");
                assert_eq!(g.header.frame_id, "odom");
            }
            other => panic!("{what}: unexpected {other:?}"),
        }
    }
}

fn messages(bag: &BagReader) -> Vec<(String, u64, Vec<u8>)> {
    bag.all_messages()
        .map(|m| (m.topic().to_string(), m.log_time(), m.data().to_vec()))
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
}

fn storage_file(dir: &Path) -> PathBuf {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap() != "metadata.yaml")
        .unwrap()
}

#[test]
fn rosbags_sqlite3_and_zstd_bags_read_as_written_and_replay() {
    let tmp = tempfile::tempdir().unwrap();
    let mut reference = None;
    for (storage, compression, version) in [
        ("sqlite3", "none", 9),
        ("sqlite3", "none", 8),
        ("sqlite3", "file", 9),
        ("sqlite3", "message", 9),
        ("mcap", "none", 9),
        ("mcap", "file", 9),
        ("mcap", "message", 9),
    ] {
        let what = format!("{storage} {compression} v{version}");
        let dir = tmp.path().join(what.replace(' ', "_"));
        let written = write_bag(&dir, storage, compression, version);
        let bag = BagReader::open(&dir).unwrap_or_else(|e| panic!("{what}: {e}"));
        let meta = bag.metadata().expect("metadata.yaml");
        assert_eq!(meta.storage_identifier, storage);
        assert_eq!(meta.version, version);
        agrees_with_written(&bag, &written, &what);
        // Every storage and compression gives the same messages, byte for byte.
        let all = messages(&bag);
        match &reference {
            None => reference = Some(all),
            Some(r) => assert!(*r == all, "{what} differs from sqlite3 none v9"),
        }
        if compression != "message" {
            // The storage file alone, and in a directory without metadata.yaml, opens too.
            let file = storage_file(&dir);
            let alone = BagReader::open(&file).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(messages(&alone) == *reference.as_ref().unwrap(), "{what}");
            let bare = tmp.path().join(format!("{}_bare", dir.display()));
            std::fs::create_dir(&bare).unwrap();
            std::fs::copy(&file, bare.join(file.file_name().unwrap())).unwrap();
            let bare = BagReader::open(&bare).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(bare.metadata().is_none());
            assert!(messages(&bare) == *reference.as_ref().unwrap(), "{what}");
        }
    }

    // Every caller works unchanged: the sqlite3 bag replays through the navigator.
    let bag = BagReader::open(tmp.path().join("sqlite3_file_v9")).unwrap();
    let orca = Box::new(OrcaRobot::new(SimConfig::default().orca));
    let mut nav = Navigator::new(NavConfig::default(), orca).unwrap();
    let s = replay(&bag, &mut nav, &ReplayConfig::default()).unwrap();
    assert_eq!(s.recorded_commands, 19, "{s}");
    assert!(s.ticks >= 3 && s.commands >= 1, "{s}");
    assert!(s.rejected.is_empty(), "{s}");
    // A message's location is its row.
    let m = bag.messages(&["/odom"]).unwrap();
    let at = m[0].location();
    assert!(at.row.is_some(), "{at}");
    assert!(
        at.to_string().contains("sqlite3_file_v9.db3.zstd row "),
        "{at}"
    );
}

/// Opens `path`; the error, which must name `path`'s file.
fn open_err(path: &Path) -> BagError {
    let err = BagReader::open(path).expect_err("damaged bag opened");
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let text = err.to_string();
    assert!(text.contains(name.trim_end_matches(".db3")), "{text}");
    err
}

#[test]
fn damaged_sqlite3_and_zstd_bags_give_clear_errors_and_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = tmp.path().join("plain");
    write_bag(&plain, "sqlite3", "none", 9);
    let db = storage_file(&plain);
    let bytes = std::fs::read(&db).unwrap();
    let file = tmp.path().join("damaged.db3");

    // Truncated: an error or (a cut in free pages at the end) fewer messages; never a panic.
    let total = BagReader::open(&db).unwrap().message_count();
    let mut errors = 0;
    for cut in (0..bytes.len()).step_by(bytes.len() / 40) {
        std::fs::write(&file, &bytes[..cut]).unwrap();
        match BagReader::open(&file) {
            Ok(bag) => assert!(bag.message_count() <= total, "cut at {cut}"),
            Err(e) => {
                errors += 1;
                assert!(e.to_string().contains("damaged.db3"), "{e}");
            }
        }
    }
    assert!(errors >= 30, "{errors} of 40 cuts failed");
    // Random damage: no panic.
    for damaged in super::bag_replay::random_byte_damage(&bytes, 100) {
        std::fs::write(&file, &damaged).unwrap();
        if let Ok(bag) = BagReader::open(&file) {
            bag.all_messages().for_each(|m| drop(m.decode()));
        }
    }
    // Not a database at all.
    std::fs::write(&file, b"#!/bin/sh\necho not a bag\n".repeat(40)).unwrap();
    let err = open_err(&file);
    assert!(
        matches!(err, BagError::Sqlite { .. }) && err.to_string().contains("not a database"),
        "{err}"
    );

    // A database of another layout: the missing table or column is named.
    let other = tmp.path().join("other.db3");
    let conn = rusqlite::Connection::open(&other).unwrap();
    conn.execute_batch("CREATE TABLE readings(id INTEGER PRIMARY KEY, value REAL);")
        .unwrap();
    drop(conn);
    let err = open_err(&other);
    assert!(
        matches!(err, BagError::Unsupported { .. })
            && err.to_string().contains("no table `topics`"),
        "{err}"
    );
    let conn = rusqlite::Connection::open(&other).unwrap();
    conn.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic INTEGER, stamp INTEGER, payload BLOB);",
    )
    .unwrap();
    drop(conn);
    let err = open_err(&other);
    assert!(
        err.to_string().contains("has no column `topic_id`"),
        "{err}"
    );

    // Bad values in a rosbag2 layout: each names its row.
    let edited = tmp.path().join("edited");
    for (sql, expect) in [
        (
            "UPDATE messages SET timestamp = 'soon' WHERE id = 3",
            "row 3 of table messages",
        ),
        (
            "UPDATE messages SET timestamp = -5 WHERE id = 4",
            "negative timestamp -5",
        ),
        (
            "UPDATE messages SET data = 'text' WHERE id = 5",
            "data is Text, not a blob",
        ),
        (
            "UPDATE messages SET topic_id = 99 WHERE id = 6",
            "unknown topic id 99",
        ),
        (
            "UPDATE topics SET name = x'6f6f' WHERE id = 1",
            "reading table topics",
        ),
    ] {
        let _ = std::fs::remove_dir_all(&edited);
        copy_dir(&plain, &edited);
        let conn = rusqlite::Connection::open(storage_file(&edited)).unwrap();
        conn.execute_batch(sql).unwrap();
        drop(conn);
        let err = BagReader::open(&edited).expect_err(sql);
        assert!(err.to_string().contains(expect), "{sql}: {err}");
        assert!(err.to_string().contains("plain.db3"), "{err}");
    }

    // zstd: a bad or truncated stream per file, a bad message, a format that is not zstd.
    for storage in ["sqlite3", "mcap"] {
        let dir = tmp.path().join(format!("{storage}_file"));
        write_bag(&dir, storage, "file", 9);
        let zst = storage_file(&dir);
        let packed = std::fs::read(&zst).unwrap();
        for damaged in [&packed[..packed.len() / 2], b"not zstd".as_slice()] {
            std::fs::write(&zst, damaged).unwrap();
            let err = open_err(&dir);
            assert!(
                matches!(err, BagError::Decompress { .. }),
                "{storage}: {err}"
            );
            assert!(err.to_string().contains(".zstd"), "{err}");
        }
        let meta = dir.join("metadata.yaml");
        let text = std::fs::read_to_string(&meta).unwrap();
        std::fs::write(
            &meta,
            text.replace("compression_format: zstd", "compression_format: lz4"),
        )
        .unwrap();
        let err = open_err(&dir);
        assert!(
            matches!(err, BagError::Unsupported { .. }) && err.to_string().contains("`lz4`"),
            "{err}"
        );
        std::fs::write(
            &meta,
            text.replace("storage_identifier: ", "storage_identifier: x"),
        )
        .unwrap();
        let err = open_err(&dir);
        assert!(err.to_string().contains("unsupported storage `x"), "{err}");
    }
    let dir = tmp.path().join("sqlite3_message");
    write_bag(&dir, "sqlite3", "message", 9);
    let conn = rusqlite::Connection::open(storage_file(&dir)).unwrap();
    conn.execute_batch("UPDATE messages SET data = x'28b52ffd0102' WHERE id = 7")
        .unwrap();
    drop(conn);
    let err = open_err(&dir);
    assert!(
        matches!(err, BagError::Decompress { .. })
            && err
                .to_string()
                .contains("zstd message, row 7 of table messages"),
        "{err}"
    );
}
