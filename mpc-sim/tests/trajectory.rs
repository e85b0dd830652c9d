//! The `trajectory` scenario: planned joint trajectories (quintic waypoints) handed to the
//! MPC through its trajectory handle, replaced mid-way, cancelled near the end.
//!
//! - UR5 (example-robot-data) at 1 kHz along the plan, four waypoints each, without the cancel:
//!   joint RMS against the trajectory ≤ 1 mrad, the final error within the goal tolerance,
//!   the replacement `Succeeded` and the first one `Replaced`; what the controller published
//!   as desired equals the trajectory sampled here on its own; and the MPC closer to the
//!   trajectory (RMS and peak) than the PID with gravity feed-forward on the same plant.
//! - UR5 on a plan whose accelerations need the drives' limits (segments of 0.12 s), the MPC
//!   with `input_reference: model` and a small `S_diag`: it stays inside the limits where
//!   the PIDs are cut, and tracks closer than the PID with the full inverse-dynamics
//!   feed-forward (RMS and peak).
//! - RRBot (in the repository, within what its 3 N·m drives hold upright): the cancel holds
//!   where the arm was; the plan's speeds stay inside the URDF limits; bad settings are
//!   refused by name; the PID baselines follow the same samples.
//!
//! No timing is asserted.

mod common;

use model_urdf::example_robots as erd;
use model_urdf::RigidBodyModel;
use mpc_controller::trajectory::TrajectoryOutcome;
use mpc_sim::arm::arm_robot;
use mpc_sim::robot::Robot;
use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::settings::PredictionModel;
use mpc_sim::trajectory::baseline::BANDWIDTH_HZ;
use mpc_sim::trajectory::plan::plan;
use mpc_sim::trajectory::{compare, start_positions, TrajectoryRun, TrajectorySettings};
use std::sync::Arc;

const RRBOT: &str = include_str!("../../rrbot/description/rrbot.urdf");

fn rrbot() -> Arc<Robot> {
    arm_robot(RigidBodyModel::from_urdf_str(RRBOT).unwrap())
        .unwrap()
        .shared()
}

/// Two waypoints per trajectory, a quarter of the default amplitude, segments of at least 1 s:
/// the RRBot's 3 N·m drives cannot hold it 0.15 rad from upright.
fn rrbot_settings() -> TrajectorySettings {
    TrajectorySettings {
        waypoints: 2,
        amplitude_scale: 0.25,
        min_segment: 1.0,
        ..Default::default()
    }
}

/// The arm's defaults at `rate` Hz with the prediction model along the plan.
fn scenario(robot: &Arc<Robot>, rate: f64) -> Scenario {
    let o = Overrides {
        rate: Some(rate),
        prediction_model: Some(PredictionModel::AlongPlan),
        ..Default::default()
    };
    Scenario::defaults(robot, "trajectory", &o).unwrap()
}

/// The largest difference between the desired state the controller published (recorded as
/// the reference) and the schedule's sample at the same time.
fn published_vs_schedule(run: &TrajectoryRun) -> f64 {
    let log = run.log();
    let mut state = vec![0.0; log.reference(0).len()];
    let mut worst = 0.0f64;
    for (k, &t) in log.times_ns().iter().enumerate() {
        run.schedule().state(t as f64 * 1e-9, &mut state);
        for (a, b) in log.reference(k).iter().zip(&state) {
            worst = worst.max((a - b).abs());
        }
    }
    worst
}

#[test]
fn ur5_follows_the_replaced_trajectory_within_a_milliradian_at_1khz_closer_than_the_pid() {
    let Some(robot) = common::robot(erd::UR5, None) else {
        return;
    };
    let settings = TrajectorySettings {
        cancel_fraction: None,
        ..Default::default()
    };
    let (run, all) = compare(scenario(&robot, 1000.0), &settings, BANDWIDTH_HZ).unwrap();
    let s = run.summary();
    let m = run.metrics();
    for m in &all {
        println!(
            "UR5 1 kHz, {}: {} cycles, RMS {:.3e} rad, peak {:.3e} rad, final {:.3e} rad, effort RMS {:.2} N·m, cuts {}",
            m.controller, m.cycles, m.position_rms, m.peak_error, m.final_error, m.effort_rms, m.effort_limit_cuts
        );
    }
    println!("outcomes {:?}", run.outcomes());
    assert_eq!(s.optimal, s.cycles, "{s:?}");
    assert!(!s.wall_time.is_zero(), "{s:?}");
    assert!(s.all_finite);
    assert_eq!(
        run.outcomes(),
        (
            Some(TrajectoryOutcome::Replaced),
            Some(TrajectoryOutcome::Succeeded)
        )
    );
    assert!(m.position_rms <= 1e-3, "RMS {} rad", m.position_rms);
    assert!(
        m.final_error <= settings.goal_position_tolerance,
        "final error {} rad",
        m.final_error
    );
    assert!(m.final_velocity_error <= settings.goal_velocity_tolerance);
    let worst = published_vs_schedule(&run);
    assert!(worst < 1e-9, "published desired vs schedule: {worst}");
    // The MPC, which sees the trajectory ahead, against the PID with the URDF's gravity
    // feed-forward on the same plant and drive limits.
    let pid_gravity = &all[2];
    assert_eq!(pid_gravity.controller, "PID + gravity FF");
    assert!(
        m.position_rms < pid_gravity.position_rms && m.peak_error < pid_gravity.peak_error,
        "MPC {m:?}\nvs {pid_gravity:?}"
    );
    // The arm moved: the trajectory is not a hold.
    let (q0, q_end) = (
        run.log().joint_state(0).0,
        run.log().joint_state(m.cycles - 1).0,
    );
    let travel = q0
        .iter()
        .zip(q_end)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(travel > 0.1, "moved {travel} rad");
}

#[test]
fn ur5_with_the_model_feed_forward_tracks_a_plan_at_the_torque_limits_closer_than_computed_torque()
{
    let Some(robot) = common::robot(erd::UR5, None) else {
        return;
    };
    let settings = TrajectorySettings {
        cancel_fraction: None,
        min_segment: 0.12,
        ..Default::default()
    };
    let o = Overrides {
        rate: Some(1000.0),
        prediction_model: Some(PredictionModel::AlongPlan),
        ..Default::default()
    };
    let yaml = "mpc_controller:\n  ros__parameters:\n    input_reference: model\n    \
                S_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]\n";
    let origin = Origin::Defaults("feed-forward".into());
    let scenario = Scenario::from_yaml_str(&robot, "trajectory", origin, yaml, &o).unwrap();
    let (run, all) = compare(scenario, &settings, BANDWIDTH_HZ).unwrap();
    for m in &all {
        println!(
            "UR5 at the limits, {}: RMS {:.3e} rad, peak {:.3e} rad, cuts {}",
            m.controller, m.position_rms, m.peak_error, m.effort_limit_cuts
        );
    }
    let (m, computed_torque) = (&all[0], &all[3]);
    assert_eq!(computed_torque.controller, "PID + inverse-dynamics FF");
    assert_eq!(run.summary().optimal, run.summary().cycles);
    // The plan needs the limits: computed torque asks for more and is cut; the MPC is not.
    assert!(computed_torque.effort_limit_cuts > 0, "{computed_torque:?}");
    assert_eq!(m.effort_limit_cuts, 0, "{m:?}");
    assert!(
        m.position_rms < computed_torque.position_rms && m.peak_error < computed_torque.peak_error,
        "MPC {m:?}\nvs {computed_torque:?}"
    );
}

#[test]
fn a_cancel_holds_where_the_arm_was() {
    let robot = rrbot();
    let settings = rrbot_settings();
    let mut run = TrajectoryRun::new(scenario(&robot, 100.0), &settings).unwrap();
    run.run().unwrap();
    assert_eq!(
        run.outcomes(),
        (
            Some(TrajectoryOutcome::Replaced),
            Some(TrajectoryOutcome::Cancelled)
        )
    );
    let worst = published_vs_schedule(&run);
    assert!(worst < 1e-9, "published desired vs schedule: {worst}");
    // After the cancel the desired state is the position measured then, at rest.
    let cancel = run.planned().cancel_at.unwrap().as_secs_f64();
    let log = run.log();
    let k = log
        .times_ns()
        .iter()
        .position(|&t| t as f64 * 1e-9 >= cancel)
        .unwrap();
    let held = log.joint_state(k).0.to_vec();
    let last = log.reference(log.len() - 1);
    for (j, q) in held.iter().enumerate() {
        assert_eq!(last[2 * j], *q);
        assert_eq!(last[2 * j + 1], 0.0);
    }
    let m = run.metrics();
    assert!(m.final_error < 0.01, "{m:?}");
}

#[test]
fn the_plan_has_quintic_points_within_the_velocity_limits() {
    let robot = rrbot();
    let chain = robot.model.chain();
    let sc = scenario(&robot, 100.0);
    let q0 = start_positions(&sc);
    let s = TrajectorySettings::default();
    let p = plan(chain, &q0, &s).unwrap();
    for t in [&p.first, &p.replacement] {
        assert_eq!(t.points.len(), s.waypoints);
        for point in &t.points {
            assert_eq!(point.velocities.len(), 2);
            assert_eq!(point.accelerations.len(), 2);
        }
        let last = t.points.last().unwrap();
        assert!(last.velocities.iter().all(|v| *v == 0.0));
    }
    assert!(p.send_replacement_at < p.replacement.start_time);
    assert!(p.cancel_at.unwrap() < p.end);
    let schedule = mpc_sim::trajectory::plan::Schedule::new(&p, &q0);
    let end = p.end.as_secs_f64();
    let mut prev = schedule.sample(0.0, 0).q;
    for k in 0..=(end * 1000.0) as usize {
        let t = k as f64 * 1e-3;
        for (j, joint) in chain.joints.iter().enumerate() {
            let d = schedule.sample(t, j);
            let limit = joint.limits.velocity.unwrap();
            assert!(d.v.abs() <= limit, "joint {j} at {t} s: {} rad/s", d.v);
        }
        // Continuous in position, also across the replacement.
        let q = schedule.sample(t, 0).q;
        assert!((q - prev).abs() < 0.01, "jump at {t} s");
        prev = q;
    }
}

#[test]
fn bad_settings_are_refused_by_name() {
    let robot = rrbot();
    let sc = || scenario(&robot, 100.0);
    let cases = [
        (
            TrajectorySettings {
                waypoints: 0,
                ..Default::default()
            },
            "trajectory.waypoints",
        ),
        (
            TrajectorySettings {
                amplitude_scale: 0.0,
                ..Default::default()
            },
            "trajectory.amplitude_scale",
        ),
        (
            TrajectorySettings {
                velocity_scale: 1.5,
                ..Default::default()
            },
            "trajectory.velocity_scale",
        ),
        (
            TrajectorySettings {
                replace_fraction: 1.0,
                ..Default::default()
            },
            "trajectory.replace_fraction",
        ),
        (
            TrajectorySettings {
                cancel_fraction: Some(f64::NAN),
                ..Default::default()
            },
            "trajectory.cancel_fraction",
        ),
        (
            TrajectorySettings {
                settle: -1.0,
                ..Default::default()
            },
            "trajectory.settle",
        ),
        (
            TrajectorySettings {
                goal_time: f64::INFINITY,
                ..Default::default()
            },
            "trajectory.goal_time",
        ),
        (
            TrajectorySettings {
                goal_position_tolerance: -0.5,
                ..Default::default()
            },
            "trajectory.goal_position_tolerance",
        ),
        (
            TrajectorySettings {
                goal_velocity_tolerance: f64::NAN,
                ..Default::default()
            },
            "trajectory.goal_velocity_tolerance",
        ),
    ];
    for (s, field) in cases {
        let e = TrajectoryRun::new(sc(), &s).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    let moving = Overrides {
        rate: Some(100.0),
        initial_state: Some(vec![0.0, 0.5, 0.0, 0.0]),
        ..Default::default()
    };
    let moving = Scenario::defaults(&robot, "trajectory", &moving).unwrap();
    let e = TrajectoryRun::new(moving, &TrajectorySettings::default()).unwrap_err();
    assert!(e.to_string().contains("sim.initial_state"), "{e}");
}

#[test]
fn the_baselines_follow_the_same_samples_on_the_same_plant() {
    let robot = rrbot();
    let settings = rrbot_settings();
    let (_, all) = compare(scenario(&robot, 1000.0), &settings, 10.0).unwrap();
    let names: Vec<&str> = all.iter().map(|m| m.controller.as_str()).collect();
    assert_eq!(
        names,
        [
            "MPC",
            "PID",
            "PID + gravity FF",
            "PID + inverse-dynamics FF"
        ]
    );
    for m in &all {
        println!(
            "{}: RMS {:.3e} rad, peak {:.3e} rad, final {:.3e} rad, effort RMS {:.2} N·m, cuts {}",
            m.controller,
            m.position_rms,
            m.peak_error,
            m.final_error,
            m.effort_rms,
            m.effort_limit_cuts
        );
    }
    for m in &all {
        assert_eq!(m.cycles, all[0].cycles);
        assert!(m.position_rms < 0.005 && m.final_error < 0.005, "{m:?}");
    }
    // Near its drives' limit the MPC keeps within them; the PIDs' commands are cut.
    assert_eq!(all[0].effort_limit_cuts, 0, "{:?}", all[0]);
}

#[test]
fn the_command_line_writes_the_bag_and_the_comparison() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../rrbot/description/rrbot.urdf"
    );
    let out = common::temp("trajectory");
    let args = [
        "trajectory",
        "--urdf",
        urdf,
        "--rate",
        "100",
        "--waypoints",
        "2",
        "--amplitude-scale",
        "0.25",
        "--min-segment",
        "1",
        "--compare",
        "--bandwidth",
        "3",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = common::mpc_sim(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = common::stdout(&o);
    assert!(text.contains("| PID + gravity FF |"), "{text}");
    for f in [
        "bag/metadata.yaml",
        "scenario.yaml",
        "report.md",
        "trajectory.md",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let table = std::fs::read_to_string(out.join("trajectory.md")).unwrap();
    assert!(table.contains("Cancelled"), "{table}");
    std::fs::remove_dir_all(&out).ok();
    let bad = |flag: &str, value: &str, needle: &str| {
        let o = common::mpc_sim(&["trajectory", "--urdf", urdf, flag, value]);
        common::assert_clean_failure(&o, needle);
    };
    bad("--bandwidth", "0", "--bandwidth");
    bad("--amplitude-scale", "2", "trajectory.amplitude_scale");
    bad("--waypoints", "0", "trajectory.waypoints");
}
