//! A UR5's closed loop allocates and frees nothing per cycle once built (reference write,
//! read → update → write, recording, the stiff-damping-aware physics), at 100 Hz and 1 kHz,
//! with the fixed model and re-linearised from the URDF every cycle (`at_state`,
//! `along_plan`: 20 stage linearisations, re-condensing and the backend's refactorisation),
//! and with the structured `riccati` solver along the plan at 1 kHz under every
//! `relinearize` mode (per_step: stage 0 and a rotating window, the partial refactorisation;
//! per_step_batched: the staging copy handed over once per sweep).
//! The task-space scenarios (task outputs, a Cartesian row, collision rows through a
//! provider stack) allocate nothing per cycle either, on the UR5 and the xArm7, and so does
//! the xArm7's `self_collision` fold (self-collision rows, the joint reference from a hook).
//! `allocation_counter` is this test binary's global allocator and counts per thread, inside
//! `measure(..)` only.

mod common;

use allocation_counter::measure;
use model_urdf::example_robots as erd;
use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::settings::PredictionModel;
use mpc_sim::sim::Simulation;

#[test]
fn ur5_cycles_do_not_allocate() {
    let Some(robot) = common::robot(erd::UR5, None) else {
        return;
    };
    let variants = [
        (100.0, PredictionModel::Fixed, 300),
        (1000.0, PredictionModel::Fixed, 300),
        (100.0, PredictionModel::AtState, 60),
        (1000.0, PredictionModel::AlongPlan, 60),
    ];
    for (rate, kind, counted) in variants {
        let warmup = 10;
        let duration = (warmup + counted) as f64 / rate;
        let mut scenario = common::defaults(&robot, duration, rate);
        scenario.sim.prediction_model.kind = kind;
        counts_nothing(scenario, warmup, counted, &format!("{rate} Hz, {kind}"));
    }
    for refresh in ["per_step_batched", "per_step", "every_cycle"] {
        let (warmup, counted) = (10, 60);
        let text = format!(
            "mpc_controller:\n  ros__parameters:\n    solver: riccati\n    relinearize: {refresh}\n\
             sim:\n  prediction_model:\n    kind: along_plan\n"
        );
        let o = Overrides {
            duration: Some((warmup + counted) as f64 / 1000.0),
            rate: Some(1000.0),
            ..Default::default()
        };
        let origin = Origin::File("riccati.yaml".into());
        let scenario = Scenario::from_yaml_str(&robot, "riccati", origin, &text, &o).unwrap();
        assert_eq!(scenario.config.solver.as_deref(), Some("riccati"));
        counts_nothing(
            scenario,
            warmup,
            counted,
            &format!("1 kHz, riccati along_plan {refresh}"),
        );
    }
}

/// The task-space scenarios as the CLI runs them: the controller with the task provider
/// (tool pose outputs along the plan), with the table's Cartesian row, and stacked with the
/// collision provider (`obstacle`: the closest link–sphere pairs linearised every stage),
/// the path written before every update — on the UR5 and the xArm7, past the point where the
/// obstacle's rows hold the tool (it meets the sphere, three quarters of a revolution on,
/// about 3.5 s in, so the obstacle runs are counted from 3.5 s).
#[test]
fn task_scenarios_do_not_allocate() {
    for arm in [erd::UR5, erd::XARM7] {
        let Some(robot) = common::robot(arm, None) else {
            continue;
        };
        for (name, warmup, counted) in [
            ("cartesian", 10, 60),
            ("table", 10, 60),
            ("obstacle", 3500, 300),
        ] {
            let o = Overrides {
                duration: Some((warmup + counted) as f64 / 1000.0),
                ..Default::default()
            };
            let scenario = Scenario::builtin(&robot, name, &o).unwrap();
            counts_nothing(scenario, warmup, counted, &format!("{arm} {name}"));
        }
    }
    // The xArm7's fold, counted where the self-collision rows hold it (from 1.5 s).
    if let Some(robot) = common::robot(erd::XARM7, None) {
        let (warmup, counted) = (1500, 300);
        let o = Overrides {
            duration: Some((warmup + counted) as f64 / 1000.0),
            ..Default::default()
        };
        let scenario = Scenario::builtin(&robot, "self_collision", &o).unwrap();
        counts_nothing(scenario, warmup, counted, "xArm7 self_collision");
    }
}

/// Runs `warmup` cycles, then asserts that the next `counted` allocate and free nothing.
fn counts_nothing(scenario: Scenario, warmup: usize, counted: usize, what: &str) {
    let mut sim = Simulation::new(scenario).unwrap();
    for _ in 0..warmup {
        sim.step().unwrap();
    }
    let info = measure(|| {
        for _ in 0..counted {
            sim.step().unwrap();
        }
    });
    assert!(sim.finished());
    assert_eq!(
        (info.count_total, info.count_current),
        (0, 0),
        "{what}: (allocations, allocations − frees) = {info:?}"
    );
}

/// The `trajectory` scenario's loop (RRBot, 1 kHz, along the plan): from the cycle after the
/// replacement was sent, through its start (the real-time side switches to it) and the
/// cancel, to the end, the cycles — the controller sampling the trajectory, the feedback
/// read, the recording, the physics — allocate and free nothing, the cancel written on this
/// thread included. The two trajectory writes (validated and copied on the writer's side,
/// which builds a small joint map) come before the counted cycles.
#[test]
fn trajectory_cycles_do_not_allocate_through_replacement_and_cancel() {
    use mpc_sim::trajectory::{TrajectoryRun, TrajectorySettings};
    let urdf = include_str!("../../rrbot/description/rrbot.urdf");
    let model = model_urdf::RigidBodyModel::from_urdf_str(urdf).unwrap();
    let robot = mpc_sim::arm::arm_robot(model).unwrap().shared();
    let o = Overrides {
        rate: Some(1000.0),
        prediction_model: Some(PredictionModel::AlongPlan),
        ..Default::default()
    };
    let scenario = Scenario::defaults(&robot, "trajectory", &o).unwrap();
    // Within what the RRBot's 3 N·m drives hold upright (as tests/trajectory.rs runs it).
    let settings = TrajectorySettings {
        waypoints: 2,
        amplitude_scale: 0.25,
        min_segment: 1.0,
        ..Default::default()
    };
    let mut run = TrajectoryRun::new(scenario, &settings).unwrap();
    let sent = run.planned().send_replacement_at.as_millis() as usize;
    for _ in 0..=sent {
        run.step().unwrap();
    }
    let info = measure(|| {
        while !run.finished() {
            run.step().unwrap();
        }
    });
    assert_eq!(
        (info.count_total, info.count_current),
        (0, 0),
        "trajectory cycles: (allocations, allocations − frees) = {info:?}"
    );
    assert!(run.outcomes().1.is_some());
}
