//! The task-space scenarios on the UR5 and the xArm7 (example-robot-data), as the CLI runs
//! them (`Scenario::builtin` + `Simulation`): controller at 1 kHz, task outputs linearised
//! along the plan, riccati. Measured from the recorded joint states by forward kinematics and
//! exact capsule–sphere distances (`mpc_sim::task::TaskJudge`), not by the controller's
//! linearisations. Shortened runs; no timing is asserted.
//!
//! * `cartesian`: same-instant tool position RMS ≤ 1 mm, orientation RMS ≤ 0.01 rad.
//! * `obstacle`: no link capsule ever inside the sphere (distance ≥ 0), the tool back within
//!   1 mm of the circle within 1 s after the path leaves the sphere, and on it from then on.
//! * `table`: the tool never more than 1 mm below the table plane, though the path dips 5 cm
//!   below it.
//! * `self_collision` (xArm7): a joint-space fold whose far end puts two links into contact
//!   is followed while safe and stopped short: no checked link pair closer than the safety
//!   distance (to 0.1 mm, the linearisation's error along the fold), the joints the fold leaves
//!   alone still, the reference tracked again after.
//!
//! Every cycle solved, no hold. Bad input (an unknown tool frame, a non-unit quaternion, a
//! bad obstacle value, an obstacle holding a link at the start) is refused naming the field.

use model_urdf::example_robots as erd;
use model_urdf::ChainOptions;
use mpc_sim::robot::Robot;
use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::sim::{RunSummary, Simulation};
use mpc_sim::task::{task_scenario_yaml, TaskJudge, TaskKind, TaskMetrics, TaskRecord, ON_PATH};
use std::sync::Arc;

/// The arm's preset from its installed URDF; `None` (skipped) without example-robot-data.
fn robot(arm: &str) -> Option<Arc<Robot>> {
    let path = erd::installed(arm)?;
    Some(
        mpc_sim::arm::load(&path, &ChainOptions::default())
            .unwrap()
            .shared(),
    )
}

/// The arm's built-in scenario `name`, `seconds` long.
fn builtin(arm: &str, name: &str, seconds: f64) -> Option<Scenario> {
    let over = Overrides {
        duration: Some(seconds),
        ..Default::default()
    };
    Some(Scenario::builtin(&robot(arm)?, name, &over).unwrap())
}

/// The scenario of `kind` with `extra` lines appended to its `sim.task` section.
fn with_task_lines(robot: &Arc<Robot>, kind: TaskKind, extra: &str) -> Result<Scenario, String> {
    let yaml = task_scenario_yaml(kind, robot.model.chain()) + extra;
    let origin = Origin::File("t.yaml".into());
    Scenario::from_yaml_str(robot, "t", origin, &yaml, &Overrides::default())
        .map_err(|e| e.to_string())
}

fn run(scenario: Scenario) -> (RunSummary, TaskMetrics) {
    let (summary, _, m) = run_recorded(scenario);
    (summary, m)
}

/// [`run`], with the task record.
fn run_recorded(scenario: Scenario) -> (RunSummary, TaskRecord, TaskMetrics) {
    let judge = TaskJudge::new(&scenario).unwrap().expect("a task scenario");
    let mut sim = Simulation::new(scenario).unwrap();
    let summary = sim.run(false, None).unwrap();
    let record = judge.record(sim.log());
    let m = record.metrics();
    println!(
        "{} ({}): travel {:.3} m, position RMS {:.4} mm (max {:.3} mm), orientation RMS \
         {:.5} rad, min obstacle distance {:?} m, recovery {:?} s, min table clearance {:?} m, \
         optimal/approximate/held {}/{}/{}",
        sim.scenario().name,
        sim.scenario().robot.model.chain().robot_name,
        m.travel,
        m.position_rms * 1e3,
        m.position_max * 1e3,
        m.orientation_rms,
        m.min_obstacle_distance,
        m.recovery_time,
        m.min_table_clearance,
        summary.optimal,
        summary.approximate,
        summary.holds
    );
    assert_eq!(summary.holds, 0);
    assert_eq!(summary.update_errors, 0);
    assert_eq!(summary.optimal + summary.approximate, summary.cycles);
    assert!(summary.all_finite);
    (summary, record, m)
}

/// 2.5 s is the ramp and about 0.4 of a revolution: the tool is well away from its start.
fn tracks_the_circle(arm: &str) {
    let Some(s) = builtin(arm, "cartesian", 2.5) else {
        return;
    };
    let (_, m) = run(s);
    assert!(m.travel > 0.15, "the tool moved only {} m", m.travel);
    assert!(m.position_rms <= 1e-3, "position RMS {} m", m.position_rms);
    assert!(
        m.orientation_rms <= 0.01,
        "orientation RMS {} rad",
        m.orientation_rms
    );
}

#[test]
fn ur5_tool_tracks_the_circle_to_a_millimetre() {
    tracks_the_circle(erd::UR5);
}

#[test]
fn xarm7_tool_tracks_the_circle_to_a_millimetre() {
    tracks_the_circle(erd::XARM7);
}

/// 6.5 s: the path reaches the sphere (its lowest point) about 3.5 s in, leaves it at 4.65 s;
/// the tool is to be back within 1 s and stay on the circle to the end.
fn goes_around_the_sphere_and_back_onto_the_circle(arm: &str) {
    let Some(s) = builtin(arm, "obstacle", 6.5) else {
        return;
    };
    let (_, record, m) = run_recorded(s);
    let d = m.min_obstacle_distance.unwrap();
    assert!(d >= 0.0, "a link capsule went {} m into the sphere", -d);
    // Held off: the path runs through the sphere, so the tool left it by centimetres.
    assert!(
        m.position_max > 0.02,
        "never held off ({} m)",
        m.position_max
    );
    let passes = record.sphere_passes();
    assert_eq!(
        passes.len(),
        1,
        "one passage through the sphere: {passes:?}"
    );
    let back = m.recovery_time.unwrap();
    assert!(
        back <= 1.0,
        "back on the circle {back} s after the path left the sphere"
    );
    // And on it from then to the end (the run covers more than the second after the exit).
    let exit = passes[0].1;
    let from = exit + 1000;
    assert!(from + 500 < record.position_error.len());
    let off = record.position_error[from..]
        .iter()
        .copied()
        .fold(0.0, f64::max);
    assert!(
        off <= ON_PATH,
        "{off} m off the circle more than 1 s after the sphere"
    );
}

#[test]
fn ur5_goes_around_the_sphere_on_the_circle_and_back_onto_it() {
    goes_around_the_sphere_and_back_onto_the_circle(erd::UR5);
}

#[test]
fn xarm7_goes_around_the_sphere_on_the_circle_and_back_onto_it() {
    goes_around_the_sphere_and_back_onto_the_circle(erd::XARM7);
}

/// 5 s: the line's dip and back.
fn stays_above_the_table(arm: &str) {
    let Some(s) = builtin(arm, "table", 5.0) else {
        return;
    };
    let (_, m) = run(s);
    let c = m.min_table_clearance.unwrap();
    assert!(c >= -1e-3, "the tool went {} mm below the table", -c * 1e3);
    // The line's dip is 5 cm below the table: the row, not the path, kept the tool up.
    assert!(c < 5e-3, "the tool never came near the table ({c} m)");
}

#[test]
fn ur5_tool_stays_above_the_table_where_the_line_dips_below_it() {
    stays_above_the_table(erd::UR5);
}

#[test]
fn xarm7_tool_stays_above_the_table_where_the_line_dips_below_it() {
    stays_above_the_table(erd::XARM7);
}

/// The xArm7's fold (shoulder forward, elbow folded back) whose far end drives a link pair
/// into contact: followed while safe, stopped short of contact, back on the reference after.
#[test]
fn xarm7_folding_into_itself_keeps_every_pair_apart_and_tracks_where_safe() {
    let Some(s) = builtin(erd::XARM7, "self_collision", 6.5) else {
        return;
    };
    let judge = TaskJudge::new(&s).unwrap().unwrap();
    let plan = judge.plan().clone();
    let fold = plan.fold.clone().expect("the fold");
    let safety = plan.collision_safety().unwrap();
    // Without the rows the reference's far end would put a pair into contact.
    let mut scene = plan.scene.clone().unwrap();
    let (mut kin, mut poses) = (plan.model.kinematics_workspace(), Vec::new());
    mpc_sim::task::link_poses(&plan.model, &mut kin, &scene, &fold.to, &mut poses);
    let mut one = mpc_collision::ClosestPairs::with_capacity(1);
    scene
        .closest_pairs(&poses, 0.0, f64::MAX, &mut one)
        .unwrap();
    let far_end = one.as_slice()[0].contact.distance;
    assert!(far_end < 0.0, "the far end is no collision ({far_end} m)");

    let mut sim = Simulation::new(s).unwrap();
    let summary = sim.run(false, None).unwrap();
    assert_eq!(summary.holds, 0);
    assert_eq!(summary.optimal + summary.approximate, summary.cycles);
    let record = judge.record(sim.log());
    let worst = record.metrics().min_self_distance.unwrap();
    // Joint errors against the fold: the moving joints held back at the far end, every joint
    // on the reference where it is safe (before the fold, and at the end, back at the start).
    let log = sim.log();
    let n = fold.from.len();
    let mut q_ref = vec![0.0; n];
    let error = |k: usize, q_ref: &mut Vec<f64>| {
        let t = log.times_ns()[k] as f64 * 1e-9;
        fold.position(t, q_ref);
        let (q, _, _) = log.joint_state(k);
        q.iter()
            .zip(q_ref.iter())
            .map(|(a, b)| (a - b).abs())
            .collect::<Vec<f64>>()
    };
    let far = ((fold.start_time + fold.travel + 0.5 * fold.hold) * 1000.0) as usize;
    let held = error(far, &mut q_ref);
    let blocked = held.iter().copied().fold(0.0, f64::max);
    let last = error(log.times_ns().len() - 1, &mut q_ref);
    let end = last.iter().copied().fold(0.0, f64::max);
    let start = error((fold.start_time * 1000.0) as usize, &mut q_ref);
    let still = fold
        .from
        .iter()
        .zip(&fold.to)
        .zip(&held)
        .filter(|((a, b), _)| a == b)
        .map(|(_, e)| *e)
        .fold(0.0, f64::max);
    println!(
        "self_collision (xArm7): min pair distance {:.2} mm (safety {} mm), far end {:.1} mm \
         without rows; joint error at the far end {held:.3?} rad, at the end {end:.2e} rad; \
         joints the fold leaves alone off by {still:.2e} rad; optimal/approximate/held {}/{}/{}",
        worst * 1e3,
        safety * 1e3,
        far_end * 1e3,
        summary.optimal,
        summary.approximate,
        summary.holds
    );
    assert!(worst >= safety - 1e-4, "a pair came within {worst} m");
    assert!(blocked > 0.05, "never held back ({blocked} rad)");
    assert!(
        start.iter().all(|&e| e < 1e-3),
        "off before the fold: {start:?}"
    );
    assert!(end < 5e-3, "not back on the reference: {last:?}");
    assert!(
        still < 0.05,
        "the joints the fold leaves alone moved {still} rad"
    );
}

#[test]
fn bad_task_input_is_refused_naming_the_field() {
    let Some(robot) = robot(erd::UR5) else {
        return;
    };
    // An unknown tool frame: refused when the loop is built, naming the field and the
    // nearest links.
    let s = with_task_lines(&robot, TaskKind::Cartesian, "    tool_link: tool9\n").unwrap();
    let e = Simulation::new(s).unwrap_err().to_string();
    assert!(
        e.contains("sim.task.tool_link") && e.contains("tool9"),
        "{e}"
    );
    assert!(e.contains("tool0"), "the nearest link is suggested: {e}");
    // A quaternion that is not unit: refused by the loader.
    let lines = "    orientation: [1.0, 1.0, 0.0, 0.0]\n";
    let e = with_task_lines(&robot, TaskKind::Cartesian, lines).unwrap_err();
    assert!(
        e.contains("sim.task.orientation") && e.contains("unit"),
        "{e}"
    );
    // A value out of range.
    let lines = "    obstacle: { radius: -1.0 }\n";
    let e = with_task_lines(&robot, TaskKind::Obstacle, lines).unwrap_err();
    assert!(e.contains("`sim.task.obstacle.radius`"), "{e}");
    // A fold target of the wrong length, and an arm without a built-in fold.
    let lines = "    self_collision: { target: [0.0, 1.0] }\n";
    let s = with_task_lines(&robot, TaskKind::SelfCollision, lines).unwrap();
    let e = Simulation::new(s).unwrap_err().to_string();
    assert!(
        e.contains("sim.task.self_collision.target") && e.contains("6"),
        "{e}"
    );
    let s = with_task_lines(&robot, TaskKind::SelfCollision, "").unwrap();
    let e = Simulation::new(s).unwrap_err().to_string();
    assert!(e.contains("sim.task.self_collision.target"), "{e}");
    // The sphere centred on the tool's start (a big one): it holds links at the start.
    let lines = "    obstacle: { at: 0.0, radius: 0.08 }\n";
    let s = with_task_lines(&robot, TaskKind::Obstacle, lines).unwrap();
    let e = Simulation::new(s).unwrap_err().to_string();
    assert!(e.contains("sim.task.obstacle"), "{e}");
    assert!(e.contains("sphere"), "the obstacle is named: {e}");
}

#[test]
fn a_held_orientation_given_as_a_unit_quaternion_is_taken() {
    let Some(robot) = robot(erd::UR5) else {
        return;
    };
    let lines = "    orientation: [0.0, 1.0, 0.0, 0.0]\n";
    let s = with_task_lines(&robot, TaskKind::Cartesian, lines).unwrap();
    let judge = TaskJudge::new(&s).unwrap().unwrap();
    let q = judge.plan().path.orientation;
    assert_eq!([q.w, q.i, q.j, q.k], [0.0, 1.0, 0.0, 0.0]);
}
