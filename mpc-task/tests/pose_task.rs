//! The pose task's hand-over to a controller (`pose_task`): the parameters it owns and the
//! refusal of a user's value in them, a second build recognising its own values, the start
//! pose held, one pose or `N` published, and the poses of flat arrays refused naming the
//! argument and the pose.

use model_urdf::RigidBodyModel;
use mpc_config::params::ParamValue;
use mpc_task::{poses_from_values, ControllerTask, PoseTaskSpec, TaskError};
use std::collections::HashMap;

const URDF: &str = include_str!("../../rrbot/description/rrbot.urdf");

fn spec() -> PoseTaskSpec {
    PoseTaskSpec {
        frame: "tool_link".into(),
        position_weight: [1e4; 3],
        orientation_weight: [1e2; 3],
    }
}

fn horizon(n: i64) -> HashMap<&'static str, ParamValue> {
    HashMap::from([("prediction_horizon", ParamValue::Integer(n))])
}

#[test]
fn parameters_are_the_tasks_and_a_users_value_is_refused_naming_it() {
    let model = RigidBodyModel::from_urdf_str(URDF).unwrap();
    let mut task = ControllerTask::new(spec());
    let mut params = horizon(20);
    let wanted = task.parameters(&model, |n| params.get(n).cloned()).unwrap();
    assert_eq!(wanted.horizon, 20);
    let names: Vec<_> = wanted.values.iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        ["C_data", "W_diag", "output_offset", "output_reference"]
    );
    assert_eq!(
        wanted.values[1].1,
        ParamValue::DoubleArray(vec![1e4, 1e4, 1e4, 1e2, 1e2, 1e2])
    );
    // What it wrote is its own at the next configure; a value of the user's is not.
    params.extend(wanted.values.iter().cloned());
    task.parameters(&model, |n| params.get(n).cloned()).unwrap();
    params.insert("W_diag", ParamValue::DoubleArray(vec![1.0; 6]));
    let e = task
        .parameters(&model, |n| params.get(n).cloned())
        .unwrap_err();
    assert!(
        matches!(e, TaskError::Parameter { name: "W_diag", .. }),
        "{e}"
    );
    let e = ControllerTask::new(spec())
        .parameters(&model, |_| None)
        .unwrap_err();
    assert!(e.to_string().starts_with("prediction_horizon"), "{e}");
    let mut bad = spec();
    bad.orientation_weight[2] = -1.0;
    let e = ControllerTask::new(bad)
        .parameters(&model, |n| horizon(20).get(n).cloned())
        .unwrap_err();
    assert!(e.to_string().contains("orientation_weight[2]"), "{e}");
}

#[test]
fn a_replaced_spec_still_knows_the_values_written_for_the_earlier_one() {
    let model = RigidBodyModel::from_urdf_str(URDF).unwrap();
    let mut task = ControllerTask::new(spec());
    let mut params = horizon(20);
    let wanted = task.parameters(&model, |n| params.get(n).cloned()).unwrap();
    params.extend(wanted.values.iter().cloned());
    let mut other = spec();
    other.position_weight = [1.0; 3];
    // A new task object would take the earlier task's values for the user's.
    let e = ControllerTask::new(other.clone())
        .parameters(&model, |n| params.get(n).cloned())
        .unwrap_err();
    assert!(matches!(e, TaskError::Parameter { .. }), "{e}");
    // The front ends' set_task: the task in the slot gets the new spec, its record kept.
    let mut slot = Some(task);
    ControllerTask::set_in(&mut slot, other.clone());
    let mut task = slot.unwrap();
    let wanted = task.parameters(&model, |n| params.get(n).cloned()).unwrap();
    assert_eq!(
        wanted.values[1].1,
        ParamValue::DoubleArray(vec![1.0, 1.0, 1.0, 1e2, 1e2, 1e2])
    );
    // An empty slot gets a new task.
    let mut empty = None;
    ControllerTask::set_in(&mut empty, other);
    assert!(empty.is_some_and(|mut t| t.live().is_none()));
}

#[test]
fn the_built_task_holds_the_start_pose_and_publishes_one_or_n_poses() {
    let model = RigidBodyModel::from_urdf_str(URDF).unwrap();
    let mut task = ControllerTask::new(spec());
    assert!(task.live().is_none());
    task.build(model, 5, &[0.3, -0.4]).unwrap();
    let live = task.live().unwrap();
    assert_eq!(live.horizon(), 5);
    live.hold_pose_of(&[0.3, 0.0, -0.4, 0.0]).unwrap();
    let e = live.hold_pose_of(&[0.3, 0.0]).unwrap_err();
    assert!(e.to_string().contains("x0"), "{e}");
    let one = poses_from_values(
        "position",
        &[0.0, 0.1, 1.9],
        "quaternion",
        &[1.0, 0.0, 0.0, 0.0],
    )
    .unwrap();
    live.publish(&one).unwrap();
    live.publish(&[one[0]; 5]).unwrap();
    let e = live.publish(&[one[0]; 3]).unwrap_err();
    assert!(e.to_string().contains("poses"), "{e}");
}

#[test]
fn flat_poses_are_refused_naming_the_argument_and_the_pose() {
    let q = [1.0, 0.0, 0.0, 0.0];
    let e = poses_from_values("positions", &[0.0; 5], "quaternions", &q).unwrap_err();
    assert!(e.to_string().contains("`positions`"), "{e}");
    let e = poses_from_values("positions", &[0.0; 6], "quaternions", &q).unwrap_err();
    assert!(
        e.to_string().contains("`quaternions` must be of length 8"),
        "{e}"
    );
    let mut qs = [q, q].concat();
    qs[5] = 1.0;
    let e = poses_from_values("positions", &[0.0; 6], "quaternions", &qs).unwrap_err();
    assert!(
        e.to_string()
            .contains("`quaternions[1]` must be a unit quaternion"),
        "{e}"
    );
    let e = poses_from_values("position", &[0.0, f64::NAN, 0.0], "quaternion", &q).unwrap_err();
    assert!(e.to_string().contains("`position[1]`"), "{e}");
}
