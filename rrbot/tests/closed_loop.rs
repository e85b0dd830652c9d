//! Closed-loop runs of the built-in scenarios, shortened, checked through their bags.

use mpc_report::{Report, ReportOptions, RunData};
use mpc_rosbag::msgs::{Float64MultiArray, JointState};
use mpc_rosbag::Bag;
use mpc_sim::output::custom_data;
use mpc_sim::record::{DIAGNOSTICS_TOPIC, JOINT_STATES_TOPIC, REFERENCE_TOPIC};
use mpc_sim::scenario::Overrides;
use mpc_sim::sim::{RunSummary, Simulation};
use rrbot::scenario;
use std::path::PathBuf;

mod common;

/// Runs a built-in scenario for `duration` s at `rate` Hz and writes its bag.
fn run(name: &str, duration: f64, rate: f64) -> (Simulation, RunSummary, PathBuf) {
    let o = Overrides {
        duration: Some(duration),
        rate: Some(rate),
        ..Default::default()
    };
    let scenario = scenario::builtin(name, &o).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    let summary = sim.run(false, None).unwrap();
    // Tests run in parallel in one process: the path must differ for every call here (two
    // tests once shared `tracking-100`, and one removed the other's bag while it was read).
    let bag = common::temp(&format!("{name}-{rate}hz-{duration}s"));
    sim.log()
        .write_bag(&bag, custom_data(sim.scenario(), false))
        .unwrap();
    (sim, summary, bag)
}

/// Every topic has one message per cycle, every number in it is finite, stamps are sim time.
fn check_bag_complete(bag: &PathBuf, cycles: u64, period_ns: u64) {
    let b = Bag::open(bag).unwrap();
    for t in [DIAGNOSTICS_TOPIC, REFERENCE_TOPIC, JOINT_STATES_TOPIC] {
        assert_eq!(b.topic(t).unwrap().message_count, cycles, "{t}");
    }
    let diag = b.read_all::<Float64MultiArray>(DIAGNOSTICS_TOPIC).unwrap();
    for (k, m) in diag.iter().enumerate() {
        assert_eq!(m.log_time_ns, k as u64 * period_ns);
        assert_eq!(m.message.data.len(), 34, "the RRBot's 34-field layout");
        assert!(m.message.data.iter().all(|v| v.is_finite()), "cycle {k}");
        assert_eq!(m.message.data[27], k as f64, "cycle index field");
    }
    for m in b.read_all::<JointState>(JOINT_STATES_TOPIC).unwrap() {
        assert_eq!(m.message.name, ["joint1", "joint2"]);
        let all = m
            .message
            .position
            .iter()
            .chain(&m.message.velocity)
            .chain(&m.message.effort);
        assert!(all.clone().all(|v| v.is_finite()));
        assert!(m.message.effort.iter().all(|e| e.abs() <= 3.0));
    }
    for m in b.read_all::<Float64MultiArray>(REFERENCE_TOPIC).unwrap() {
        assert!(m.message.data.iter().all(|v| v.is_finite()));
    }
}

/// RMS of the diagnostics' position tracking errors (`r − q`, joints 1 and 2) over the
/// cycles at `t ≥ from` seconds: the error once the start-up transient from rest is over.
fn steady_state_rms(run: &RunData, from: f64) -> f64 {
    let layout = run.layout();
    let e = layout.tracking_error();
    let (mut sum, mut n) = (0.0, 0usize);
    for (k, &t) in run.times_s().iter().enumerate() {
        if t >= from {
            let c = run.cycle(k);
            sum += c[e.start].powi(2) + c[e.start + 2].powi(2);
            n += 2;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn tracking_tracks_the_sine_without_holds() {
    let (sim, s, bag) = run("tracking", 5.0, 100.0);
    assert_eq!(s.cycles, 500);
    assert_eq!(s.holds, 0, "{s:?}");
    assert_eq!(s.update_errors + s.hardware_errors, 0);
    assert!(s.all_finite);
    assert!(s.max_abs_position < 0.1, "the arm stays up: {s:?}");
    check_bag_complete(&bag, 500, 10_000_000);
    // The metrics, as mpc-report computes them from the bag.
    let run = RunData::load(&bag).unwrap();
    let report = Report::new(std::slice::from_ref(&run), &ReportOptions::default()).unwrap();
    let m = &report.runs[0];
    assert_eq!(m.cycles, 500);
    assert_eq!(m.hold_cycles, 0);
    assert_eq!(m.optimal_rate, 1.0);
    // Five seconds are dominated by the start from rest (the sine starts at 0.16 rad/s and
    // the arm at rest); past it the error is well inside 10% of the amplitude.
    assert!(
        m.position_rms <= 0.01,
        "position RMS {} rad",
        m.position_rms
    );
    let ss = steady_state_rms(&run, 2.0);
    assert!(ss <= 0.005, "steady-state position RMS {ss} rad");
    // The preview is N·nx values, sampled at the future steps.
    assert_eq!(sim.log().reference(0).len(), 80);
    std::fs::remove_dir_all(&bag).ok();
}

#[test]
fn tracking_over_the_whole_run_is_within_ten_percent_of_the_amplitude() {
    let (_, s, bag) = run("tracking", 65.0, 100.0);
    assert_eq!(s.holds, 0, "{s:?}");
    let run = RunData::load(&bag).unwrap();
    let report = Report::new(&[run], &ReportOptions::default()).unwrap();
    let rms = report.runs[0].position_rms;
    assert!(rms <= 0.005, "position RMS over 65 s: {rms} rad");
    assert!(
        s.aligned_position_rms <= 0.005,
        "{}",
        s.aligned_position_rms
    );
    std::fs::remove_dir_all(&bag).ok();
}

/// The configured effort-rate limit (N·m/s) of a run's scenario.
fn rate_limit(sim: &Simulation) -> f64 {
    let c = &sim.scenario().config;
    c.spec.delta_upper[0] / c.dt
}

/// At 1 kHz with dt = 0.01 the applied effort changes by at most the configured rate, start-up
/// from rest included: the first rate row spans the 1 ms control period, not dt (it allowed
/// 10× the limit, 100 N·m/s, before).
#[test]
fn the_effort_rate_limit_holds_at_one_kilohertz() {
    let (sim, s, bag) = run("tracking", 0.3, 1000.0);
    assert_eq!(s.holds, 0, "{s:?}");
    let limit = rate_limit(&sim);
    assert!(
        s.max_effort_rate <= limit * (1.0 + 1e-6),
        "max effort rate {} N·m/s > {limit} N·m/s",
        s.max_effort_rate
    );
    // The start from rest needs the full rate: the limit is what binds.
    assert!(s.max_effort_rate >= 0.9 * limit, "{}", s.max_effort_rate);
    std::fs::remove_dir_all(&bag).ok();
}

#[test]
fn tracking_at_one_kilohertz() {
    let (sim, s, bag) = run("tracking", 5.0, 1000.0);
    assert_eq!(s.cycles, 5000);
    assert_eq!(s.holds, 0, "{s:?}");
    assert!(
        s.max_effort_rate <= rate_limit(&sim) * (1.0 + 1e-6),
        "{s:?}"
    );
    check_bag_complete(&bag, 5000, 1_000_000);
    let run = RunData::load(&bag).unwrap();
    let ss = steady_state_rms(&run, 2.0);
    assert!(ss <= 0.005, "steady-state position RMS {ss} rad");
    std::fs::remove_dir_all(&bag).ok();
}

/// `tracking` for `duration` s at `rate` Hz started on the reference (positions 0, velocities
/// the sine's `Aω`), so that no catch from rest on the effort-rate limit dominates the error:
/// the same-instant position RMS (`r(t) − q(t)`) and the diagnostics' (`r₁ − x₀`, the
/// reference one control period ahead).
fn started_on_the_reference(duration: f64, rate: f64) -> (RunSummary, f64) {
    let rest = scenario::builtin("tracking", &Overrides::default()).unwrap();
    let r = &rest.sim.reference;
    let w = std::f64::consts::TAU * r.frequency;
    let x0 = vec![0.0, r.amplitude[0] * w, 0.0, r.amplitude[1] * w];
    let o = Overrides {
        duration: Some(duration),
        rate: Some(rate),
        initial_state: Some(x0),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario::builtin("tracking", &o).unwrap()).unwrap();
    let s = sim.run(false, None).unwrap();
    let log = sim.log();
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..log.len() {
        let (q, _, _) = log.joint_state(k);
        let r1 = log.reference(k);
        sum += (r1[0] - q[0]).powi(2) + (r1[2] - q[1]).powi(2);
        n += 2;
    }
    (s, (sum / n as f64).sqrt())
}

/// Faster must not be worse (the prediction grid): with the cost the same continuous-time cost at every
/// rate (the prediction grid's scalings), 1 kHz tracks at least as well as 100 Hz at the same
/// instant, and the diagnostics' RMS is below 100 Hz's and the 0.0018 rad. Started on
/// the reference: from rest the first seconds are a catch on the effort-rate limit, in which
/// a per-cycle rate bound lets the slower loop step ahead (docs/benchmarks.md). Dropping the
/// grid's stage or move scalings at 1 kHz makes the same-instant RMS 1.8× 100 Hz's.
#[test]
fn a_faster_loop_tracks_at_least_as_well() {
    let (slow, slow_diag) = started_on_the_reference(4.0, 100.0);
    let (fast, fast_diag) = started_on_the_reference(4.0, 1000.0);
    for s in [&slow, &fast] {
        assert_eq!((s.holds, s.approximate), (0, 0), "{s:?}");
        assert_eq!(s.optimal, s.cycles);
    }
    let (a, b) = (slow.aligned_position_rms, fast.aligned_position_rms);
    assert!(b <= 1.02 * a, "same instant: 1 kHz {b} rad, 100 Hz {a} rad");
    assert!(b <= 0.001, "same instant at 1 kHz: {b} rad");
    assert!(
        fast_diag <= 0.0018 && fast_diag < slow_diag,
        "diagnostics: 1 kHz {fast_diag} rad, 100 Hz {slow_diag} rad"
    );
}

#[test]
fn seed_and_hard_baseline_run_to_the_end_whatever_the_arm_does() {
    // 12 s: long enough for the original's settings to lose the upright arm.
    for name in ["seed", "hard-baseline"] {
        let (_, s, bag) = run(name, 12.0, 100.0);
        assert_eq!(s.cycles, 1200, "{name}");
        assert!(s.all_finite, "{name}");
        assert_eq!(
            s.optimal + s.approximate + s.holds,
            s.cycles,
            "{name}: every cycle counted"
        );
        check_bag_complete(&bag, 1200, 10_000_000);
        // The arm falls onto the joint stops (URDF ±3.14159, just inside ±π) and never
        // passes them.
        assert!(s.max_abs_position < std::f64::consts::PI, "{name}: {s:?}");
        assert!(s.stop_hits >= 1, "{name}: {s:?}");
        // Every failed cycle is held and flagged: the report's hold count is the sim's.
        let run = RunData::load(&bag).unwrap();
        let report = Report::new(&[run], &ReportOptions::default()).unwrap();
        assert_eq!(report.runs[0].hold_cycles as u64, s.holds, "{name}");
        assert!(
            report.runs[0].failed_cycles as u64 <= s.holds,
            "{name}: a failed cycle is held"
        );
        std::fs::remove_dir_all(&bag).ok();
    }
}

#[test]
fn realtime_paces_the_loop_to_the_wall_clock() {
    let o = Overrides {
        duration: Some(0.2),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario::builtin("tracking", &o).unwrap()).unwrap();
    let s = sim.run(true, None).unwrap();
    assert!(s.realtime);
    assert_eq!(s.cycles, 20);
    // 20 cycles of 10 ms on an absolute schedule: the last starts at 190 ms. (A lower bound
    // only: how late a loaded machine wakes the thread is measured, not asserted.)
    assert!(s.wall_time.as_secs_f64() >= 0.19, "{:?}", s.wall_time);
}
