//! Property-based fuzzing of the bag reader on damaged input: an MCAP file truncated or with
//! bytes overwritten, a `metadata.yaml` truncated or with values replaced, and random CDR
//! payloads. Opening and reading every topic returns a bag, messages or a typed `BagError` /
//! `CdrError` — never a panic, never an abort.

use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::{Bag, BagWriter, QosProfile, RosMessage};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small valid bag (two topics, a few chunks' worth of messages), written once.
struct Original {
    mcap_name: String,
    mcap: Vec<u8>,
    metadata: String,
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc_rosbag_fuzz_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn original() -> &'static Original {
    static BAG: OnceLock<Original> = OnceLock::new();
    BAG.get_or_init(|| {
        let dir = scratch("original").join("bag");
        let mut w = BagWriter::create(&dir).unwrap();
        let qos = QosProfile::default_publisher();
        let a = w.add_topic::<Float64MultiArray>("/a", &qos).unwrap();
        let b = w.add_topic::<JointState>("/b", &qos).unwrap();
        for k in 0..40u64 {
            w.write(
                a,
                1_000 + k * 1_000_000,
                &Float64MultiArray::from_slice(&[k as f64; 8]),
            )
            .unwrap();
            let js = JointState {
                name: vec!["j1".into(), "j2".into()],
                position: vec![k as f64, -(k as f64)],
                ..Default::default()
            };
            w.write(b, 1_000 + k * 1_000_000, &js).unwrap();
        }
        w.finish().unwrap();
        let mcap_path = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "mcap"))
            .unwrap();
        Original {
            mcap_name: mcap_path.file_name().unwrap().to_str().unwrap().to_string(),
            mcap: std::fs::read(&mcap_path).unwrap(),
            metadata: std::fs::read_to_string(dir.join("metadata.yaml")).unwrap(),
        }
    })
}

/// Opens `path` and reads every topic with the type it declares; panics only on a panic.
fn read_everything(path: &Path) {
    let Ok(bag) = Bag::open(path) else { return };
    let topics: Vec<_> = bag.topics().to_vec();
    for t in topics {
        let _ = bag.read_all::<Float64MultiArray>(&t.name);
        let _ = bag.read_all::<JointState>(&t.name);
        if let Ok(raw) = bag.raw_messages(&t.name) {
            for m in raw.take(1000) {
                if m.is_err() {
                    break;
                }
            }
        }
    }
}

/// Writes a bag folder with the given MCAP bytes and metadata text, and reads it (as a
/// folder, and the MCAP file alone).
fn write_and_read(dir: &Path, mcap: &[u8], metadata: &str) {
    let o = original();
    std::fs::write(dir.join(&o.mcap_name), mcap).unwrap();
    std::fs::write(dir.join("metadata.yaml"), metadata).unwrap();
    read_everything(dir);
    read_everything(&dir.join(&o.mcap_name));
}

fn case_dir() -> PathBuf {
    // One folder per test thread, reused by its cases.
    let id =
        format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_alphanumeric(), "");
    let dir =
        std::env::temp_dir().join(format!("mpc_rosbag_fuzz_case_{}_{id}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn yaml_junk() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        prop::sample::select(vec![
            "",
            "~",
            "[]",
            "{}",
            "-1",
            "18446744073709551616",
            ".nan",
            "zstd",
            "file",
            "abc",
            "\"\"",
            "../x.mcap",
            "/",
            "[a, b]",
            "{a: 1}",
        ])
        .prop_map(str::to_string),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn truncated_mcap_is_read_or_refused(frac in 0.0f64..1.0) {
        let o = original();
        let cut = (o.mcap.len() as f64 * frac) as usize;
        write_and_read(&case_dir(), &o.mcap[..cut], &o.metadata);
    }

    #[test]
    fn garbled_mcap_is_read_or_refused(
        edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 1..16)
    ) {
        let o = original();
        let mut bytes = o.mcap.clone();
        for (at, v) in edits {
            let i = ((bytes.len() - 1) as f64 * at) as usize;
            bytes[i] = v;
        }
        write_and_read(&case_dir(), &bytes, &o.metadata);
    }

    #[test]
    fn damaged_metadata_is_read_or_refused(
        cut in 0.0f64..1.0,
        line in 0usize..200,
        value in yaml_junk(),
    ) {
        let o = original();
        let lines: Vec<&str> = o.metadata.lines().collect();
        // One line's value replaced.
        let k = line % lines.len();
        let mut replaced: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        if let Some((key, _)) = lines[k].split_once(':') {
            replaced[k] = format!("{key}: {value}");
        }
        let dir = case_dir();
        write_and_read(&dir, &o.mcap, &replaced.join("\n"));
        // Truncated.
        let mut at = (o.metadata.len() as f64 * cut) as usize;
        while !o.metadata.is_char_boundary(at) {
            at -= 1;
        }
        write_and_read(&dir, &o.mcap, &o.metadata[..at]);
    }

    #[test]
    fn random_cdr_payloads_decode_or_are_refused(
        payload in prop::collection::vec(any::<u8>(), 0..200),
        header in any::<bool>(),
    ) {
        let mut p = payload;
        if header && p.len() >= 4 {
            p[..4].copy_from_slice(&[0, 1, 0, 0]);
        }
        let _ = Float64MultiArray::decode(&p);
        let _ = JointState::decode(&p);
    }
}

#[test]
fn the_original_bag_reads_back() {
    let o = original();
    let dir = scratch("intact");
    std::fs::write(dir.join(&o.mcap_name), &o.mcap).unwrap();
    std::fs::write(dir.join("metadata.yaml"), &o.metadata).unwrap();
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.read_all::<JointState>("/b").unwrap().len(), 40);
    std::fs::remove_dir_all(&dir).ok();
}

/// Regression (found by `garbled_mcap_is_read_or_refused`): a chunk header declaring an
/// absurd uncompressed size made the `mcap` crate reserve it and the process abort
/// ("memory allocation of 27926336119294022 bytes failed"). Now a typed error.
#[test]
fn a_chunk_claiming_an_absurd_size_is_an_error_not_an_abort() {
    let o = original();
    let mut bytes = o.mcap.clone();
    // Records after the 8-byte magic: opcode (1 byte), length (u64 LE), body.
    let mut at = 8;
    let mut patched = false;
    while at + 9 <= bytes.len() {
        let opcode = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if opcode == 0x06 {
            // Chunk body: message_start_time, message_end_time, uncompressed_size, ...
            let size = at + 9 + 16;
            bytes[size..size + 8].copy_from_slice(&0x0063_3600_0000_0000u64.to_le_bytes());
            patched = true;
            break;
        }
        at += 9 + len;
    }
    assert!(patched, "the bag has a chunk");
    let dir = scratch("absurd_chunk");
    std::fs::write(dir.join(&o.mcap_name), &bytes).unwrap();
    std::fs::write(dir.join("metadata.yaml"), &o.metadata).unwrap();
    let err = Bag::open(&dir).unwrap_err().to_string();
    assert!(err.contains("invalid MCAP"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
