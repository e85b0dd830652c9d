//! Closed loop with a real solver (the default, riccati): the RRBot-sized double integrator of
//! tests/common (the prediction model is the plant), a planner-like trajectory of waypoints
//! with velocities and accelerations tracked, replaced mid-way by one starting later (taking
//! effect from its start time), its last point held, then a cancel that holds where the arm
//! is.

mod common;

use common::RRBOT_YAML;
use mpc_config::params::ParamValue;
use mpc_controller::trajectory::{
    JointTrajectory, TrajectoryFeedback, TrajectoryId, TrajectoryOutcome, TrajectoryPoint,
};
use mpc_controller::{LoanedInterfaces, MpcController, ReturnType, TrajectoryHandle};
use std::time::Duration;

const DT: f64 = 0.01;

/// Waypoints `(t, q, v, a)` for joint1; joint2 mirrors them.
fn trajectory(waypoints: &[(f64, f64, f64, f64)], start: f64) -> JointTrajectory {
    JointTrajectory {
        joint_names: vec!["joint1".into(), "joint2".into()],
        points: waypoints
            .iter()
            .map(|&(t, q, v, a)| TrajectoryPoint {
                positions: vec![q, -q],
                velocities: vec![v, -v],
                accelerations: vec![a, -a],
                time_from_start: Duration::from_secs_f64(t),
            })
            .collect(),
        start_time: Duration::from_secs_f64(start),
    }
}

struct Loop {
    c: MpcController,
    h: TrajectoryHandle,
    x: [f64; 4],
    k: u64,
}

impl Loop {
    fn new() -> Self {
        Self::with_preview(true)
    }

    fn with_preview(preview: bool) -> Self {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
        c.set_parameter("reference_preview", ParamValue::Bool(preview))
            .unwrap();
        let d = |v: &[f64]| ParamValue::DoubleArray(v.to_vec());
        for (name, value) in [
            ("prediction_horizon", ParamValue::Integer(20)),
            ("Q_diag", d(&[1e4, 10.0, 1e4, 10.0])),
            ("R_diag", d(&[0.01, 0.01])),
            ("S_diag", d(&[0.0, 0.0])),
            ("input_lower", d(&[-20.0, -20.0])),
            ("input_upper", d(&[20.0, 20.0])),
            ("input_rate_lower", d(&[-2000.0, -2000.0])),
            ("input_rate_upper", d(&[2000.0, 2000.0])),
        ] {
            c.set_parameter(name, value).unwrap();
        }
        c.on_configure().unwrap();
        c.on_activate(&[0.0; 4], None).unwrap();
        let h = c.trajectory_handle();
        Self {
            c,
            h,
            x: [0.0; 4],
            k: 0,
        }
    }

    fn time(&self) -> f64 {
        self.k as f64 * DT
    }

    /// One cycle, then the plant (the model: unit-mass double integrators, exact ZOH).
    fn step(&mut self) -> TrajectoryFeedback {
        let mut u = [0.0; 2];
        let io = LoanedInterfaces {
            state: &self.x,
            command: &mut u,
        };
        let r = self.c.update(
            Duration::from_secs_f64(self.time()),
            Duration::from_secs_f64(DT),
            io,
        );
        assert_eq!(r, ReturnType::Ok);
        let fb = self.h.feedback().unwrap();
        for (j, uj) in u.iter().enumerate() {
            self.x[2 * j] += DT * self.x[2 * j + 1] + 0.5 * DT * DT * uj;
            self.x[2 * j + 1] += DT * uj;
        }
        self.k += 1;
        fb
    }

    /// Runs until `t` (exclusive); returns the feedback of each cycle.
    fn run_until(&mut self, t: f64) -> Vec<TrajectoryFeedback> {
        let mut out = Vec::new();
        while self.time() < t - 1e-9 {
            out.push(self.step());
        }
        out
    }
}

fn rms_and_peak(feedback: &[TrajectoryFeedback]) -> (f64, f64) {
    let e: Vec<f64> = feedback
        .iter()
        .flat_map(|f| f.error_positions.iter().copied())
        .collect();
    let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
    (rms, e.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

fn active_ids(feedback: &[TrajectoryFeedback]) -> Vec<Option<TrajectoryId>> {
    let mut ids: Vec<_> = feedback.iter().map(|f| f.active).collect();
    ids.dedup();
    ids
}

#[test]
fn a_trajectory_is_tracked_replaced_from_its_start_time_held_and_cancelled() {
    let mut lp = Loop::new();
    let a =
        lp.h.set_trajectory(&trajectory(
            &[
                (0.5, 0.1, 0.4, 0.0),
                (1.0, 0.3, 0.4, 0.0),
                (1.5, 0.5, 0.2, -0.4),
                (2.0, 0.6, 0.0, 0.0),
            ],
            0.0,
        ))
        .unwrap();
    let mut fb = lp.run_until(1.0);
    // written at 1.0 s, starting at 1.3 s: back to 0 over 1 s
    let b =
        lp.h.set_trajectory(&trajectory(
            &[(0.5, 0.2, -0.4, 0.0), (1.0, 0.0, 0.0, 0.0)],
            1.3,
        ))
        .unwrap();
    let before = lp.run_until(1.3);
    let q_at_switch = lp.x[0];
    let after = lp.run_until(2.3);
    fb.extend(before.iter().cloned());
    fb.extend(after.iter().cloned());
    let (rms, peak) = rms_and_peak(&fb);
    println!("tracking over 2.3 s: RMS {rms:.2e} rad, peak {peak:.2e} rad");
    assert!(rms < 1e-3 && peak < 2e-3, "RMS {rms}, peak {peak}");
    // A until 1.3 s (B waiting), B from then on
    assert!(before
        .iter()
        .all(|f| f.active == Some(a) && f.queued == Some(b)));
    assert_eq!(active_ids(&after), vec![Some(b)]);
    assert_eq!(
        after[0].last_outcome,
        Some((a, TrajectoryOutcome::Replaced))
    );
    // at the switch the arm was near A's path (going up), and it ends at B's last point
    assert!(q_at_switch > 0.35, "{q_at_switch}");
    // the last point held (velocity zero), B succeeded
    let held = lp.run_until(3.0);
    assert_eq!(
        held.last().unwrap().last_outcome,
        Some((b, TrajectoryOutcome::Succeeded))
    );
    for f in &held[20..] {
        for j in 0..2 {
            assert!(f.actual_positions[j].abs() < 1e-3, "{f:?}");
            assert!(f.actual_velocities[j].abs() < 1e-2, "{f:?}");
        }
    }

    // a cancel mid-way holds where the arm is
    let c =
        lp.h.set_trajectory(&trajectory(&[(1.0, 0.5, 0.0, 0.0)], 0.0))
            .unwrap();
    lp.run_until(3.5);
    assert!(lp.x[1] > 0.3, "moving at the cancel: {:?}", lp.x);
    lp.h.cancel().unwrap();
    let q_cancel = lp.x[0];
    let first = lp.step();
    assert_eq!(first.last_outcome, Some((c, TrajectoryOutcome::Cancelled)));
    assert!(first.holding);
    assert!((first.desired_positions[0] - q_cancel).abs() < 1e-12);
    let rest = lp.run_until(4.5);
    let end = rest.last().unwrap();
    println!(
        "cancelled at {q_cancel:.4} rad moving {:.3} rad/s; 1 s later at {:.4} rad, {:.1e} rad/s",
        first.actual_velocities[0], end.actual_positions[0], end.actual_velocities[0]
    );
    assert!((end.actual_positions[0] - q_cancel).abs() < 1e-3, "{end:?}");
    assert!(end.actual_velocities[0].abs() < 1e-2, "{end:?}");
    let overshoot = rest
        .iter()
        .map(|f| f.actual_positions[0] - q_cancel)
        .fold(0.0f64, f64::max);
    assert!(
        overshoot < 0.05,
        "stops near the cancel point: overshoot {overshoot}"
    );
}

/// The horizon's preview of the trajectory is what the sampling onto the grid buys: without
/// it (`reference_preview: false`, the sample at `t + T` for every stage) the same trajectory
/// is tracked markedly worse.
#[test]
fn the_preview_of_the_trajectory_over_the_horizon_tracks_better_than_its_next_sample() {
    let mut rms = Vec::new();
    for preview in [true, false] {
        let mut lp = Loop::with_preview(preview);
        lp.h.set_trajectory(&trajectory(
            &[
                (0.5, 0.1, 0.4, 0.0),
                (1.0, 0.3, 0.4, 0.0),
                (1.5, 0.5, 0.2, -0.4),
                (2.0, 0.6, 0.0, 0.0),
            ],
            0.0,
        ))
        .unwrap();
        rms.push(rms_and_peak(&lp.run_until(2.0)).0);
    }
    println!(
        "tracking RMS with the preview {:.2e} rad, without {:.2e} rad",
        rms[0], rms[1]
    );
    assert!(rms[0] < 0.5 * rms[1], "{rms:?}");
}
