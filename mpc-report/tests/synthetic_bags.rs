//! Report numbers recomputed by hand from small synthetic bags, malformed bags, and the plots.

use std::path::{Path, PathBuf};

use mpc_diagnostics::{Diagnostics, TailField};
use mpc_report::plot::{self, PlotOptions};
use mpc_report::{
    find_bags, markdown_table, text_table, PositionIndices, QualityGate, Report, ReportError,
    ReportOptions, RunData, DIAGNOSTICS_TOPIC,
};
use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::{BagWriter, QosProfile, TopicSpec};

fn scratch(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir =
        std::env::temp_dir().join(format!("mpc_report_{name}_{}_{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run A, 10 cycles at 100 Hz, values chosen so every metric is easy to recompute by hand:
/// - solve time 100 + 10k µs, cycle time 200 + 10k µs, iterations 5 + k mod 3
/// - optimal except k = 4 (failed, held) and k = 7 (approximate)
/// - deadline missed at k = 9; max slack 0.001 k
/// - position errors: joint 1 ±0.01 (alternating), joint 2 0.03 for k < 5 else 0;
///   velocity errors 0.5 (must not enter the position RMS)
fn run_a_arrays() -> Vec<Vec<f64>> {
    (0..10)
        .map(|k| {
            let kf = k as f64;
            let mut d = Diagnostics::new(4, 2);
            let solved = k != 4 && k != 7;
            d.set_solver(100.0 + 10.0 * kf, 5 + (k % 3) as u32, solved);
            let e1 = if k % 2 == 0 { 0.01 } else { -0.01 };
            let e2 = if k < 5 { 0.03 } else { 0.0 };
            let x = [0.1 * kf, 1.0, -0.1 * kf, -1.0];
            let r = [x[0] + e1, x[1] + 0.5, x[2] + e2, x[3] + 0.5];
            d.set_tracking(&x, &r);
            d.set_control(&[(kf * 0.6).sin() * 2.5, -(kf * 0.6).cos() * 2.5]);
            d.set(TailField::CycleTimeUs, 200.0 + 10.0 * kf);
            d.set_flag(TailField::ApproximateFlag, k == 7);
            d.set_flag(TailField::HoldFlag, k == 4);
            d.set_flag(TailField::DeadlineMissed, k == 9);
            d.set(TailField::CycleIndex, kf);
            d.set_slacks(&[0.001 * kf, 0.0]);
            d.as_slice().to_vec()
        })
        .collect()
}

/// Run B, 30 cycles, every solve failed (held), solve time 50 µs, zero error.
fn run_b_arrays() -> Vec<Vec<f64>> {
    (0..30)
        .map(|k| {
            let mut d = Diagnostics::new(4, 2);
            d.set_solver(50.0, 100, false);
            d.set_tracking(&[0.0; 4], &[0.0; 4]);
            d.set(TailField::CycleTimeUs, 60.0);
            d.set_flag(TailField::HoldFlag, true);
            d.set(TailField::CycleIndex, k as f64);
            d.as_slice().to_vec()
        })
        .collect()
}

fn write_bag(dir: &Path, arrays: &[Vec<f64>]) {
    let mut w = BagWriter::create(dir).unwrap();
    let qos = QosProfile::default_publisher();
    let diag = w
        .add_topic::<Float64MultiArray>(DIAGNOSTICS_TOPIC, &qos)
        .unwrap();
    let js = w.add_topic::<JointState>("/joint_states", &qos).unwrap();
    let reference = w
        .add_topic::<Float64MultiArray>("/mpc_controller/reference", &qos)
        .unwrap();
    for (k, a) in arrays.iter().enumerate() {
        let t = k as u64 * 10_000_000;
        w.write(diag, t, &Float64MultiArray::from_slice(a)).unwrap();
        let state = JointState {
            name: vec!["joint1".into(), "joint2".into()],
            position: vec![a[5], a[7]],
            velocity: vec![a[6], a[8]],
            ..Default::default()
        };
        w.write(js, t, &state).unwrap();
        w.write(reference, t, &Float64MultiArray::from_slice(&a[9..13]))
            .unwrap();
    }
    w.finish().unwrap();
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

macro_rules! assert_close {
    ($a:expr, $b:expr) => {
        assert!(
            close($a, $b),
            "{} = {} (expected {})",
            stringify!($a),
            $a,
            $b
        )
    };
}

#[test]
fn ten_cycle_run_matches_hand_computation() {
    let root = scratch("hand");
    let bag = root.join("run_a");
    write_bag(&bag, &run_a_arrays());
    let run = RunData::load(&bag).unwrap();
    assert_eq!(run.name(), "run_a");
    assert_eq!(run.cycles(), 10);
    assert_eq!(run.joint_state_messages(), 10);
    assert_eq!(run.reference_messages(), 10);
    assert_close!(run.times_s()[9], 0.09);

    let report = Report::new(std::slice::from_ref(&run), &ReportOptions::default()).unwrap();
    let m = &report.runs[0];
    assert_eq!(m.cycles, 10);
    assert_close!(m.optimal_rate, 0.8);
    assert_eq!(m.approximate_cycles, 1);
    assert_eq!(m.failed_cycles, 1);
    assert_close!(m.failed_rate, 0.1);
    assert_eq!(m.hold_cycles, 1);
    // (100 + 110 + … + 190) / 10
    assert_close!(m.mean_solve_us, 145.0);
    // h = 0.95 · 9 = 8.55 → 180 + 0.55 · (190 − 180)
    assert_close!(m.p95_solve_us, 185.5);
    assert_close!(m.mean_cycle_us, 245.0);
    // iterations 5,6,7,5,6,7,5,6,7,5
    assert_close!(m.mean_iterations, 5.9);
    assert_close!(m.deadline_miss_rate, 0.1);
    // Σ e² over positions: 10 · 0.01² + 5 · 0.03² = 0.0055 over 20 samples
    assert_close!(m.position_rms, (0.0055f64 / 20.0).sqrt());
    assert_close!(m.position_rms_per_joint[0], 0.01);
    assert_close!(m.position_rms_per_joint[1], (0.0045f64 / 10.0).sqrt());
    assert_close!(m.max_slack, 0.009);
    // 10 % failed is exactly at the default gate: clean.
    assert_eq!(report.clean, vec![true]);
    assert_eq!(report.clean_aggregate.as_ref().unwrap().cycles, 10);

    // Explicit position indices {0} and a stricter gate.
    let strict = ReportOptions {
        positions: PositionIndices::Explicit(vec![0]),
        gate: QualityGate::new(0.05).unwrap(),
    };
    let r2 = Report::new(&[run], &strict).unwrap();
    assert_close!(r2.runs[0].position_rms, 0.01);
    assert_eq!(r2.clean, vec![false]);
    assert!(r2.clean_aggregate.is_none());
    assert!(
        text_table(&r2).contains("no run ≤5% failed"),
        "{}",
        text_table(&r2)
    );
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn aggregate_is_cycle_weighted_and_gate_separates_clean_runs() {
    let root = scratch("aggregate");
    write_bag(&root.join("a"), &run_a_arrays());
    write_bag(&root.join("b"), &run_b_arrays());
    let bags = find_bags(&[&root]).unwrap();
    assert_eq!(bags.len(), 2);
    let (report, runs) = Report::from_bags(&bags, &ReportOptions::default()).unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(report.clean, vec![true, false]);
    let agg = &report.aggregate;
    assert_eq!((agg.runs, agg.cycles), (2, 40));
    assert_close!(agg.mean_solve_us, (10.0 * 145.0 + 30.0 * 50.0) / 40.0);
    assert_close!(agg.p95_solve_us, (10.0 * 185.5 + 30.0 * 50.0) / 40.0);
    assert_close!(agg.optimal_rate, 8.0 / 40.0);
    assert_eq!(agg.failed_cycles, 31);
    assert_eq!(agg.hold_cycles, 31);
    assert_close!(agg.position_rms, (10.0 * (0.0055f64 / 20.0) / 40.0).sqrt());
    assert_close!(agg.max_slack, 0.009);
    let clean = report.clean_aggregate.as_ref().unwrap();
    assert_eq!((clean.runs, clean.cycles), (1, 10));
    assert_close!(clean.mean_solve_us, 145.0);

    let text = text_table(&report);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2 + 2 + 1 + 2, "{text}");
    assert!(lines[2].starts_with("a ") && lines[2].contains("145.0") && lines[2].contains("clean"));
    assert!(lines[3].contains("FAIL 100.0% failed"), "{text}");
    // Columns aligned: every data row as wide as the header up to the last column.
    let gate_col = lines[0].find("gate").unwrap();
    assert!(lines[2..4].iter().all(|l| l.len() > gate_col), "{text}");
    let md = markdown_table(&report);
    assert!(md.starts_with("| run | cycles |"), "{md}");
    assert!(md.contains("| **aggregate** | **40** |"), "{md}");
    assert!(md.contains("**clean aggregate**"), "{md}");
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn array_disagreeing_with_its_header_names_the_cycle() {
    let root = scratch("bad_len");
    let mut arrays = run_a_arrays();
    arrays[3].pop();
    write_bag(&root.join("bag"), &arrays);
    let err = RunData::load(root.join("bag")).unwrap_err().to_string();
    assert!(err.contains("cycle 3") && err.contains("33"), "{err}");

    let mut arrays = run_a_arrays();
    arrays[6] = Diagnostics::new(3, 1).as_slice().to_vec();
    std::fs::remove_dir_all(root.join("bag")).unwrap();
    write_bag(&root.join("bag"), &arrays);
    let err = RunData::load(root.join("bag")).unwrap_err().to_string();
    assert!(err.contains("cycle 6") && err.contains("nx = 3"), "{err}");

    let mut arrays = run_a_arrays();
    arrays[2][2] = f64::NAN;
    std::fs::remove_dir_all(root.join("bag")).unwrap();
    write_bag(&root.join("bag"), &arrays);
    let err = RunData::load(root.join("bag")).unwrap_err().to_string();
    assert!(
        err.contains("cycle 2") && err.contains("solve_time_us"),
        "{err}"
    );
    std::fs::remove_dir_all(root).ok();
}

// Long because it walks the malformed-bag cases one after another, each a few lines in one scratch dir.
#[test]
fn malformed_bags_give_clear_errors() {
    let root = scratch("malformed");

    // Not a bag at all.
    let err = RunData::load(&root).unwrap_err().to_string();
    assert!(err.contains("not a rosbag2 bag"), "{err}");
    let err = find_bags(&[&root]).unwrap_err().to_string();
    assert!(err.contains("no rosbag2 bag"), "{err}");

    // Broken metadata.yaml.
    let bad_meta = root.join("bad_meta");
    std::fs::create_dir_all(&bad_meta).unwrap();
    std::fs::write(
        bad_meta.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: x\n",
    )
    .unwrap();
    let err = RunData::load(&bad_meta).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("version"),
        "{err}"
    );

    // Truncated MCAP.
    let cut = root.join("cut");
    write_bag(&cut, &run_a_arrays());
    let mcap = cut.join("cut_0.mcap");
    let bytes = std::fs::read(&mcap).unwrap();
    std::fs::write(&mcap, &bytes[..bytes.len() / 2]).unwrap();
    let err = RunData::load(&cut).unwrap_err().to_string();
    assert!(err.contains("cut_0.mcap"), "{err}");

    // No diagnostics topic.
    let other = root.join("other");
    let mut w = BagWriter::create(&other).unwrap();
    let js = w
        .add_topic::<JointState>("/joint_states", &QosProfile::default())
        .unwrap();
    w.write(js, 0, &JointState::default()).unwrap();
    w.finish().unwrap();
    let err = RunData::load(&other).unwrap_err();
    assert!(matches!(err, ReportError::MissingDiagnostics { .. }));
    assert!(err.to_string().contains("/joint_states"), "{err}");

    // Garbage payload on the diagnostics topic.
    let garbage = root.join("garbage");
    let mut w = BagWriter::create(&garbage).unwrap();
    let raw = w
        .add_raw_topic(TopicSpec {
            name: DIAGNOSTICS_TOPIC.into(),
            type_name: "std_msgs/msg/Float64MultiArray".into(),
            definition: String::new(),
            type_hash: String::new(),
            qos: vec![QosProfile::default()],
        })
        .unwrap();
    let mut buf = Vec::new();
    use mpc_rosbag::RosMessage;
    Float64MultiArray::from_slice(&run_a_arrays()[0])
        .encode(&mut buf)
        .unwrap();
    w.write_raw(raw, 0, &buf).unwrap();
    w.write_raw(raw, 10_000_000, &[0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f])
        .unwrap();
    w.finish().unwrap();
    let err = RunData::load(&garbage).unwrap_err().to_string();
    assert!(
        err.contains("message 1") && err.contains(DIAGNOSTICS_TOPIC),
        "{err}"
    );

    // Wrong type on the diagnostics topic.
    let wrong = root.join("wrong");
    let mut w = BagWriter::create(&wrong).unwrap();
    let t = w
        .add_topic::<JointState>(DIAGNOSTICS_TOPIC, &QosProfile::default())
        .unwrap();
    w.write(t, 0, &JointState::default()).unwrap();
    w.finish().unwrap();
    let err = RunData::load(&wrong).unwrap_err().to_string();
    assert!(err.contains("sensor_msgs/msg/JointState"), "{err}");

    // Position index out of range.
    write_bag(&root.join("ok"), &run_a_arrays());
    let run = RunData::load(root.join("ok")).unwrap();
    let opts = ReportOptions {
        positions: PositionIndices::Explicit(vec![4]),
        ..Default::default()
    };
    let err = Report::new(&[run], &opts).unwrap_err().to_string();
    assert!(
        err.contains("position index 4") && err.contains("nx = 4"),
        "{err}"
    );
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let root = scratch("plots");
    let bag = root.join("run_a");
    write_bag(&bag, &run_a_arrays());
    let run = RunData::load(&bag).unwrap();
    let opts = PlotOptions {
        input_limits: vec![(-3.0, 3.0), (-3.0, 3.0)],
        ..Default::default()
    };
    let out = root.join("plots");
    let files = plot::write_plots(&run, &opts, &out).unwrap();
    assert_eq!(files.len(), 4);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert!(
            bytes.len() > 10_000,
            "{} is only {} bytes",
            f.display(),
            bytes.len()
        );
        if f.extension().unwrap() == "png" {
            assert_eq!(&bytes[1..4], b"PNG", "{}", f.display());
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(
                text.contains("<svg") && text.contains("solve time [µs]"),
                "{}",
                f.display()
            );
        }
    }
    let err = plot::dashboard(&run, &opts, &out.join("x.jpg"))
        .unwrap_err()
        .to_string();
    assert!(err.contains(".png or .svg"), "{err}");
    std::fs::remove_dir_all(root).ok();
}

/// A task-space bag by hand: the tool 3 mm off its reference along x at every cycle and
/// turned by 0.02 rad about z, the obstacle distance falling 30, 20, 10 mm, and one tool pose
/// without a reference (left out). `TaskData` pairs the poses by stamp and the figure draws.
#[test]
fn task_topics_give_the_pose_error_and_distances_and_plot() {
    use mpc_report::task::{OBSTACLE_DISTANCE_TOPIC, TOOL_POSE_TOPIC, TOOL_REFERENCE_TOPIC};
    use mpc_report::TaskData;
    use mpc_rosbag::msgs::{Pose, PoseStamped};
    let dir = scratch("task");
    let bag = dir.join("bag");
    let mut w = BagWriter::create(&bag).unwrap();
    let qos = QosProfile::default_publisher();
    let tool = w.add_topic::<PoseStamped>(TOOL_POSE_TOPIC, &qos).unwrap();
    let reference = w
        .add_topic::<PoseStamped>(TOOL_REFERENCE_TOPIC, &qos)
        .unwrap();
    let distance = w
        .add_topic::<Float64MultiArray>(OBSTACLE_DISTANCE_TOPIC, &qos)
        .unwrap();
    let (s, c) = (0.01f64.sin(), 0.01f64.cos());
    for k in 0..4u64 {
        let t = k * 1_000_000;
        let p = 0.5 + 0.001 * k as f64;
        let at = |x: f64, q: [f64; 4]| PoseStamped {
            pose: Pose::from_arrays([x, 0.0, 0.3], q),
            ..Default::default()
        };
        w.write(tool, t, &at(p + 0.003, [c, 0.0, 0.0, s])).unwrap();
        if k < 3 {
            w.write(reference, t, &at(p, [1.0, 0.0, 0.0, 0.0])).unwrap();
            let d = Float64MultiArray::from_slice(&[0.03 - 0.01 * k as f64]);
            w.write(distance, t, &d).unwrap();
        }
    }
    w.finish().unwrap();
    let task = TaskData::load(&bag).unwrap().expect("the tool pose topic");
    assert_eq!(task.times_s, vec![0.0, 0.001, 0.002]);
    assert!(task
        .position_error
        .iter()
        .all(|e| (e - 0.003).abs() < 1e-12));
    assert!((task.orientation_rms() - 0.02).abs() < 1e-9);
    assert_eq!(task.reference_position[2], [0.502, 0.0, 0.3]);
    assert!((task.min_obstacle_distance().unwrap() - 0.01).abs() < 1e-12);
    assert_eq!(task.min_table_clearance(), None);
    assert!(task.markdown().contains("position error RMS: 3.0000 mm"));
    let files = plot::write_task_plots(&task, "task", Some(0.01), &dir, "t").unwrap();
    assert!(files
        .iter()
        .all(|f| std::fs::metadata(f).unwrap().len() > 1000));
    // A bag without the topic has no task data.
    let plain = dir.join("plain");
    let mut w = BagWriter::create(&plain).unwrap();
    w.add_topic::<Float64MultiArray>(DIAGNOSTICS_TOPIC, &qos)
        .unwrap();
    w.finish().unwrap();
    assert_eq!(TaskData::load(&plain).unwrap(), None);
}
