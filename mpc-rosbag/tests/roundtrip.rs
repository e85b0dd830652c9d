//! Writer → reader round trips and the writer's and reader's error paths.

use std::path::PathBuf;

use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::{
    is_bag, Bag, BagError, BagWriter, ChunkCompression, QosProfile, RosMessage, WriterOptions,
};

fn scratch(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!(
        "mpc_rosbag_rt_{name}_{}_{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &std::path::Path, options: WriterOptions, n: u64) {
    let mut w = BagWriter::create_with(dir, options).unwrap();
    let qos = QosProfile::default_publisher();
    let a = w.add_topic::<Float64MultiArray>("/a", &qos).unwrap();
    let b = w.add_topic::<JointState>("/b", &qos).unwrap();
    for k in 0..n {
        w.write(
            a,
            1_000 + k * 1_000_000,
            &Float64MultiArray::from_slice(&[k as f64; 32]),
        )
        .unwrap();
        if k % 3 == 0 {
            let js = JointState {
                name: vec![format!("j{k}")],
                position: vec![k as f64],
                ..Default::default()
            };
            w.write(b, 1_000 + k * 1_000_000, &js).unwrap();
        }
    }
    let s = w.finish().unwrap();
    assert_eq!(
        s.topics,
        vec![("/a".to_string(), n), ("/b".to_string(), n.div_ceil(3))]
    );
    assert_eq!(s.starting_time_ns, 1_000);
    assert_eq!(s.duration_ns, (n - 1) * 1_000_000);
}

#[test]
fn every_compression_and_many_chunks_round_trip() {
    let root = scratch("compression");
    for (i, compression) in [
        ChunkCompression::None,
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
    ]
    .into_iter()
    .enumerate()
    {
        let dir = root.join(format!("bag{i}"));
        // Small chunks: the 3000 messages span many chunks.
        let options = WriterOptions {
            compression,
            chunk_size: 16 * 1024,
            ..Default::default()
        };
        write(&dir, options, 3000);
        let bag = Bag::open(&dir).unwrap();
        let meta = bag.metadata().unwrap();
        assert_eq!(
            (meta.version, meta.storage_identifier.as_str()),
            (9, "mcap")
        );
        assert_eq!(meta.message_count, 4000);
        assert_eq!(meta.ros_distro.as_deref(), Some("jazzy"));
        let a = bag.topic("/a").unwrap();
        assert_eq!(a.message_count, 3000);
        assert_eq!(a.type_hash, Float64MultiArray::TYPE_HASH);
        assert_eq!(a.definition.as_deref(), Some(Float64MultiArray::DEFINITION));
        let msgs = bag.read_all::<Float64MultiArray>("/a").unwrap();
        assert_eq!(msgs.len(), 3000);
        assert!(msgs
            .iter()
            .enumerate()
            .all(|(k, m)| m.message.data == vec![k as f64; 32]
                && m.log_time_ns == 1_000 + k as u64 * 1_000_000));
        let js = bag.read_all::<JointState>("/b").unwrap();
        assert_eq!(js.len(), 1000);
        assert_eq!(js[7].message.name, vec!["j21".to_string()]);
    }
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn metadata_and_channel_carry_the_same_qos() {
    let root = scratch("qos");
    let dir = root.join("bag");
    write(&dir, WriterOptions::default(), 5);
    let yaml = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    for needle in [
        "version: 9",
        "storage_identifier: mcap",
        "serialization_format: cdr",
        "history: keep_last",
        "type_description_hash: RIHS01_1025ddc6",
        "relative_file_paths:\n  - bag_0.mcap",
        "ros_distro: jazzy",
    ] {
        assert!(
            yaml.contains(needle),
            "metadata.yaml lacks `{needle}`:\n{yaml}"
        );
    }
    let bag = Bag::open(dir.join("bag_0.mcap")).unwrap();
    assert!(bag.metadata().is_none());
    let channel_qos = &bag.topic("/a").unwrap().offered_qos_profiles;
    let from_channel: serde_norway::Value = serde_norway::from_str(channel_qos).unwrap();
    let meta: serde_norway::Value = serde_norway::from_str(&yaml).unwrap();
    let from_meta = &meta["rosbag2_bagfile_information"]["topics_with_message_count"][0]
        ["topic_metadata"]["offered_qos_profiles"];
    assert_eq!(&from_channel, from_meta);
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn dropping_an_unfinished_writer_still_leaves_a_readable_bag() {
    let root = scratch("drop");
    let dir = root.join("bag");
    {
        let mut w = BagWriter::create(&dir).unwrap();
        let a = w
            .add_topic::<Float64MultiArray>("/a", &QosProfile::default())
            .unwrap();
        for k in 0..10 {
            w.write(a, k, &Float64MultiArray::from_slice(&[1.0]))
                .unwrap();
        }
    }
    let bag = Bag::open(&dir).unwrap();
    assert_eq!(bag.topic("/a").unwrap().message_count, 10);
    assert!(is_bag(&dir));
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn writer_refuses_bad_input() {
    let root = scratch("writer_errors");
    let dir = root.join("bag");
    std::fs::create_dir_all(&dir).unwrap();
    let err = BagWriter::create(&dir).err().unwrap();
    assert!(matches!(err, BagError::AlreadyExists { .. }), "{err}");
    assert!(err.to_string().contains("not overwriting"));

    let mut w = BagWriter::create(root.join("ok")).unwrap();
    let qos = QosProfile::default();
    let err = w.add_topic::<JointState>("joint_states", &qos).unwrap_err();
    assert!(err.to_string().contains("absolute"), "{err}");
    w.add_topic::<JointState>("/joint_states", &qos).unwrap();
    let err = w
        .add_topic::<JointState>("/joint_states", &qos)
        .unwrap_err();
    assert!(err.to_string().contains("registered twice"), "{err}");
    w.finish().unwrap();

    // The parent is a file: creation fails with an I/O error naming the path.
    let file = root.join("file");
    std::fs::write(&file, b"x").unwrap();
    let err = BagWriter::create(file.join("bag")).err().unwrap();
    assert!(
        matches!(err, BagError::Io { .. }) && err.to_string().contains("file"),
        "{err}"
    );
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn reader_errors_name_the_file_and_the_problem() {
    let root = scratch("reader_errors");
    let err = Bag::open(root.join("missing")).unwrap_err();
    assert!(err.to_string().contains("missing"), "{err}");
    let err = Bag::open(&root).unwrap_err();
    assert!(matches!(err, BagError::NotABag { .. }), "{err}");

    let txt = root.join("notes.txt");
    std::fs::write(&txt, "hi").unwrap();
    assert!(matches!(
        Bag::open(&txt).unwrap_err(),
        BagError::NotABag { .. }
    ));

    let junk = root.join("junk.mcap");
    std::fs::write(&junk, b"this is not an mcap file at all").unwrap();
    let err = Bag::open(&junk).unwrap_err().to_string();
    assert!(err.contains("junk.mcap") && err.contains("MCAP"), "{err}");

    let dir = root.join("bag");
    write(&dir, WriterOptions::default(), 4);
    let yaml = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    std::fs::write(
        dir.join("metadata.yaml"),
        yaml.replace("compression_mode: ''", "compression_mode: file"),
    )
    .unwrap();
    let err = Bag::open(&dir).unwrap_err().to_string();
    assert!(err.contains("compression_mode `file`"), "{err}");
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information: [1, 2]\n",
    )
    .unwrap();
    let err = Bag::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("invalid rosbag2 metadata"),
        "{err}"
    );

    let dir = root.join("bag2");
    write(&dir, WriterOptions::default(), 4);
    let bag = Bag::open(&dir).unwrap();
    let err = bag
        .messages::<JointState>("/nope")
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("no topic `/nope`") && err.contains("/a, /b"),
        "{err}"
    );
    std::fs::remove_dir_all(root).ok();
}
