//! Writes a synthetic 65 s, 100 Hz RRBot-like run as a bag, then its report and plots.
//!
//! `cargo run -p mpc-report --example synthetic_report -- OUT_DIR`
//!
//! The numbers are made up (a sine reference tracked with a small lag, solve times with a
//! long tail, a burst of failed cycles); the point is to see the tables and the plots.

use std::path::PathBuf;

use mpc_diagnostics::{Diagnostics, TailField};
use mpc_report::plot::{self, PlotOptions};
use mpc_report::{markdown_table, text_table, Report, ReportOptions, RunData};
use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::{BagWriter, QosProfile};

/// A small deterministic pseudo-random generator (no dependency needed for an example).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Writes 65 s of a plausible 100 Hz tracking run (diagnostics and joint states) to `bag`,
/// with a burst of failed solves at 21 s and occasional latency spikes.
fn write_synthetic_bag(bag: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = BagWriter::create(bag)?;
    let qos = QosProfile::default_publisher();
    let diag = w.add_topic::<Float64MultiArray>("/mpc_controller/diagnostics", &qos)?;
    let joints = w.add_topic::<JointState>("/joint_states", &qos)?;
    let mut rng = Lcg(42);
    let mut d = Diagnostics::new(4, 2);
    let mut msg = Float64MultiArray::default();
    let mut js = JointState {
        name: vec!["joint1".into(), "joint2".into()],
        position: vec![0.0; 2],
        velocity: vec![0.0; 2],
        effort: vec![0.0; 2],
        ..Default::default()
    };
    let (amp, w0) = (0.05, 2.0 * std::f64::consts::PI * 0.5);
    for k in 0..6500u64 {
        let t = k as f64 * 0.01;
        let r = amp * (w0 * t).sin();
        let rd = amp * w0 * (w0 * t).cos();
        let lag = 0.03;
        let q1 = amp * (w0 * (t - lag)).sin() + 0.0005 * (rng.next() - 0.5);
        let q2 = 0.9 * amp * (w0 * (t - lag)).sin() + 0.0005 * (rng.next() - 0.5);
        let failed = (2100..2130).contains(&k);
        let solve = 80.0
            + 40.0 * rng.next()
            + if rng.next() > 0.98 {
                300.0 * rng.next()
            } else {
                0.0
            };
        d.set_solver(
            solve,
            6 + (rng.next() * 6.0) as u32 + if failed { 50 } else { 0 },
            !failed,
        );
        d.set_tracking(&[q1, rd * 0.95, q2, rd * 0.9], &[r, rd, r, rd]);
        let u1 = (2.6 * (w0 * t + 0.4).sin()).clamp(-3.0, 3.0);
        let u2 = 1.2 * (w0 * t + 0.2).sin();
        d.set_control(&[u1, u2]);
        d.set(TailField::CycleTimeUs, solve + 25.0);
        d.set_flag(TailField::HoldFlag, failed);
        d.set(TailField::CycleIndex, k as f64);
        d.set_slacks(&[if u1.abs() > 2.9 { 0.02 } else { 0.0 }]);
        msg.data.clear();
        msg.data.extend_from_slice(d.as_slice());
        let t_ns = k * 10_000_000;
        w.write(diag, t_ns, &msg)?;
        js.position.copy_from_slice(&[q1, q2]);
        js.effort.copy_from_slice(&[u1, u2]);
        w.write(joints, t_ns, &js)?;
    }
    let summary = w.finish()?;
    println!(
        "bag: {} ({} messages)",
        summary.path.display(),
        summary.message_count
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "synthetic_report".into()),
    );
    std::fs::create_dir_all(&out)?;
    let bag = out.join("synthetic_run");
    if bag.exists() {
        std::fs::remove_dir_all(&bag)?;
    }
    write_synthetic_bag(&bag)?;

    let run = RunData::load(&bag)?;
    let report = Report::new(std::slice::from_ref(&run), &ReportOptions::default())?;
    print!("{}", text_table(&report));
    std::fs::write(out.join("report.md"), markdown_table(&report))?;
    let opts = PlotOptions {
        input_limits: vec![(-3.0, 3.0); 2],
        position_names: vec!["joint1".into(), "joint2".into()],
        input_names: vec!["joint1 effort".into(), "joint2 effort".into()],
        ..Default::default()
    };
    for f in plot::write_plots(&run, &opts, &out)? {
        println!(
            "wrote {} ({} bytes)",
            f.display(),
            std::fs::metadata(&f)?.len()
        );
    }
    Ok(())
}
