//! A tool pose over DDS: `~/pose_reference` (`geometry_msgs/msg/PoseStamped`) and `~/path`
//! (`nav_msgs/msg/Path`) converted and handed to a pose task's writer
//! ([`mpc_task::PoseTask`]), the node's side of the task space the C ABI and Python write
//! through `mpc_task_write_pose` / `set_task_pose`.
//!
//! Poses are in the URDF's root frame: a `header.frame_id` must be empty or that link's name
//! (the node has no tf, so a pose in another frame is refused rather than misread). ROS's
//! quaternion order `x, y, z, w` is reordered to mpc-task's `w, x, y, z`; a quaternion whose
//! norm is further than 1e-6 from 1, and a non-finite value, are refused naming the field.
//! A path is the horizon's poses as the C ABI's `mpc_task_write_path` takes them: exactly `N`
//! poses, pose `k` for the state `x_{k+1}` (the prediction grid's time `t + T + k·dt` of the
//! first update after it arrives), or one pose for every stage; the poses' stamps are not
//! read (a planner's timed path is sampled onto the grid by its sender).

use crate::msgs::Pose;
use crate::msgs::{Path, PoseStamped};
use mpc_task::{ControllerTask, PoseReference, PoseTask};

/// The node's pose task: the writer of its path and what checking a message needs.
pub struct NodeTask {
    task: ControllerTask,
    root: String,
    /// The poses of the message being converted (capacity `N`, reused).
    poses: Vec<PoseReference>,
    /// The joint positions and velocities of the newest accepted joint state (the pose held
    /// at activation is its frame's).
    last_state: Vec<f64>,
    /// Whether a pose is held or was published since the last activation.
    holding: bool,
}

impl std::fmt::Debug for NodeTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeTask")
            .field("frame", &self.task.spec.frame)
            .field("root", &self.root)
            .finish()
    }
}

impl NodeTask {
    /// The node's side of `task`, which must be built (given to the controller with
    /// `mpc_robot::give_task`, or [`ControllerTask::build`]); `None` otherwise. `nx` is the
    /// controller's state size. Allocates.
    pub(crate) fn new(mut task: ControllerTask, nx: usize) -> Option<Self> {
        let live = task.live()?;
        let root = live.root_frame().to_string();
        let poses = Vec::with_capacity(live.horizon());
        Some(Self {
            task,
            root,
            poses,
            last_state: vec![0.0; nx],
            holding: false,
        })
    }

    fn live(&mut self) -> &mut PoseTask {
        self.task.live().expect("built: checked in NodeTask::new")
    }

    /// A joint state accepted (`x` the controller's state): the first one after start or an
    /// activation holds its frame's pose (before the control loop sees the state, so the
    /// activation's first plan tracks it). Refuses what [`PoseTask::hold_pose_of`] refuses.
    pub(crate) fn on_state(&mut self, x: &[f64]) -> Result<(), String> {
        self.last_state.copy_from_slice(x);
        if self.holding {
            return Ok(());
        }
        self.holding = true;
        self.live()
            .hold_pose_of(x)
            .map_err(|e| format!("the pose to hold: {e}"))
    }

    /// An `activate` transition asked for: hold the frame's pose at the newest joint state
    /// (as joint_trajectory_controller holds its joints' positions on activation).
    pub(crate) fn on_activate(&mut self) -> Result<(), String> {
        self.holding = false;
        let x = std::mem::take(&mut self.last_state);
        let held = self.on_state(&x);
        self.last_state = x;
        held
    }

    /// `~/pose_reference`: the pose every stage tracks from the next update. Refuses (the
    /// message names the field; nothing changes) a frame other than the root's, a
    /// non-finite value and a non-unit quaternion.
    pub(crate) fn on_pose(&mut self, m: &PoseStamped) -> Result<(), String> {
        check_frame(&self.root, "header.frame_id", &m.header.frame_id)?;
        let pose = pose_reference("pose", &m.pose)?;
        self.holding = true;
        self.live().publish(&[pose]).map_err(|e| e.to_string())
    }

    /// `~/path`: one pose per stage (`N`), or one for every stage. Refuses another count
    /// (naming `poses` and `N`), and what [`on_pose`](Self::on_pose) refuses, naming the pose
    /// (`poses[3].pose.orientation`).
    pub(crate) fn on_path(&mut self, m: &Path) -> Result<(), String> {
        let horizon = self.live().horizon();
        if m.poses.len() != 1 && m.poses.len() != horizon {
            return Err(format!(
                "poses: expected {horizon} poses (one per stage, N = prediction_horizon) or 1, got {}",
                m.poses.len()
            ));
        }
        check_frame(&self.root, "header.frame_id", &m.header.frame_id)?;
        self.poses.clear();
        for (k, p) in m.poses.iter().enumerate() {
            check_frame(
                &self.root,
                &format!("poses[{k}].header.frame_id"),
                &p.header.frame_id,
            )?;
            self.poses
                .push(pose_reference(&format!("poses[{k}].pose"), &p.pose)?);
        }
        self.holding = true;
        let poses = std::mem::take(&mut self.poses);
        let published = self.live().publish(&poses).map_err(|e| e.to_string());
        self.poses = poses;
        published
    }
}

/// Refuses a frame that is neither empty nor `root`.
fn check_frame(root: &str, field: &str, frame: &str) -> Result<(), String> {
    if frame.is_empty() || frame == root {
        Ok(())
    } else {
        Err(format!(
            "{field} is `{frame}`: poses must be in the URDF's root frame `{root}` (or empty); the node has no tf"
        ))
    }
}

/// The pose of a `geometry_msgs/Pose`, the quaternion reordered to `w, x, y, z`; errors name
/// `{field}.position` / `{field}.orientation`.
fn pose_reference(field: &str, p: &Pose) -> Result<PoseReference, String> {
    let (t, q) = (&p.position, &p.orientation);
    PoseReference::named(
        &format!("{field}.position"),
        &format!("{field}.orientation"),
        [t.x, t.y, t.z],
        [q.w, q.x, q.y, q.z],
    )
    .map_err(|e| e.to_string())
}
