//! `sim.task`: which task-space scenario, the tool, the path, the weights, and the obstacle
//! or table — read from a scenario file, every key optional (`kind` defaults to
//! `cartesian`) — and the controller parameters and collision-row settings a task fixes.
//! The settings layer of [`task`](crate::task) (which builds the loop's pieces from a whole
//! scenario), kept apart so that the scenario loader can read and apply a task without the
//! loop.

use model_urdf::Chain;
use mpc_collision::{RowSettings, Softness};
use mpc_config::params::{ParamValue, Parameters};
use mpc_traits::ConfigError;
use serde::Deserialize;

/// Which task-space scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// The tool traces the circle, orientation held.
    Cartesian,
    /// The circle with a sphere on it: collision rows keep every link capsule `d_safe` from it.
    Obstacle,
    /// A line that dips below a table plane: a Cartesian half-space row keeps the tool above.
    Table,
    /// A joint-space fold into the arm itself: self-collision rows keep every non-adjacent
    /// link pair `d_safe` apart.
    SelfCollision,
}

impl TaskKind {
    /// Every kind, in the order of the built-in scenarios (`self_collision` only on the arms
    /// with a [`fold_target`](crate::task::fold_target)).
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Cartesian,
        TaskKind::Obstacle,
        TaskKind::Table,
        TaskKind::SelfCollision,
    ];

    /// The name (of the built-in scenario, and in `sim.task.kind`).
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Cartesian => "cartesian",
            TaskKind::Obstacle => "obstacle",
            TaskKind::Table => "table",
            TaskKind::SelfCollision => "self_collision",
        }
    }
}

/// `sim.task.obstacle`: the sphere on the circle and the collision rows that keep away
/// from it.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleSettings {
    /// The sphere's radius, m.
    pub radius: f64,
    /// Where on the circle its centre is, as the fraction of a revolution from the start.
    /// The default, 0.75, is the circle's lowest point, where the path runs horizontally
    /// across, square to the tool pointing down: the links above the tool (the UR5's
    /// `wrist_2_link` and forearm, the xArm7's `link6` and `link5`) pass over the sphere,
    /// and only the tool's own link (`wrist_3_link`, `link7`) meets it. At 0.5 (the far
    /// side, at the start's height) the path runs down through the sphere along the tool's
    /// axis, so those links follow the tool into it and hold the tool off the circle well
    /// after the path has left the sphere (the UR5's forearm is near it at the start);
    /// near the top (0.25) it overlaps the UR5's forearm at the start.
    pub at: f64,
    /// `d_safe`, m: the distance every link capsule keeps.
    pub safety: f64,
    /// Pairs farther apart than this make no row, m.
    pub activation: f64,
    /// Rows per stage (the closest link–sphere pairs).
    pub max_rows: usize,
    /// Linear slack penalty of the rows, per m.
    pub l1: f64,
    /// Quadratic slack penalty of the rows, per m².
    pub l2: f64,
}

impl Default for ObstacleSettings {
    fn default() -> Self {
        Self {
            radius: 0.05,
            at: 0.75,
            safety: 0.01,
            activation: 0.1,
            max_rows: 4,
            l1: 1e6,
            l2: 1e8,
        }
    }
}

/// `sim.task.table`: the line that dips and the table plane below the start.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TableSettings {
    /// How far below the tool's start the table's (horizontal) plane is, m.
    pub below: f64,
    /// How far the line dips below the start half-way, m (more than `below`: the reference
    /// goes through the table).
    pub dip: f64,
    /// The line's length, m.
    pub length: f64,
    /// When the tool sets off, s.
    pub start_time: f64,
    /// How long the line takes, s.
    pub travel_time: f64,
    /// Linear slack penalty of the row, per m.
    pub l1: f64,
    /// Quadratic slack penalty of the row, per m².
    pub l2: f64,
}

impl Default for TableSettings {
    fn default() -> Self {
        Self {
            below: 0.05,
            dip: 0.1,
            length: 0.2,
            start_time: 0.5,
            travel_time: 4.0,
            l1: 1e6,
            l2: 1e8,
        }
    }
}

/// `sim.task.self_collision`: the joint-space fold ([`JointFold`](crate::task::JointFold)) from
/// the start and the self-collision rows that stop it short of contact.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelfCollisionSettings {
    /// The fold's far end, rad per joint; `None`: the arm's
    /// [`fold_target`](crate::task::fold_target).
    pub target: Option<Vec<f64>>,
    /// When the fold sets off, s.
    pub start_time: f64,
    /// How long each way takes, s.
    pub travel_time: f64,
    /// How long the reference stays at the far end, s.
    pub hold_time: f64,
    /// `d_safe`, m: the distance every checked link pair keeps.
    pub safety: f64,
    /// Pairs farther apart than this make no row, m.
    pub activation: f64,
    /// Rows per stage (the closest pairs).
    pub max_rows: usize,
    /// Linear slack penalty of the rows, per m.
    pub l1: f64,
    /// Quadratic slack penalty of the rows, per m².
    pub l2: f64,
}

impl Default for SelfCollisionSettings {
    fn default() -> Self {
        Self {
            target: None,
            start_time: 0.5,
            travel_time: 2.0,
            hold_time: 1.0,
            safety: 0.01,
            activation: 0.15,
            max_rows: 10,
            l1: 1e7,
            l2: 1e9,
        }
    }
}

/// The `sim.task` section.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskSettings {
    /// Which scenario (`cartesian` unless given).
    pub kind: TaskKind,
    /// The tool frame (a URDF link); `None`: [`default_tool`](crate::task::default_tool).
    pub tool_link: Option<String>,
    /// The orientation to hold, a unit quaternion `[w, x, y, z]` (scalar first, as
    /// `mpc_task::PoseReference`) in the URDF's root frame; `None`: the tool's start
    /// orientation. A norm further than `mpc_task::reference::UNIT_TOLERANCE` from 1 is
    /// refused, not renormalised.
    pub orientation: Option<[f64; 4]>,
    /// The circle's radius, m.
    pub radius: f64,
    /// Revolutions per second.
    pub frequency: f64,
    /// Seconds over which the circle's phase rate ramps up from 0.
    pub ramp: f64,
    /// Weight of each position output (`W_diag`), 1/m².
    pub position_weight: f64,
    /// Weight of each orientation-error output (`W_diag`), 1/rad².
    pub orientation_weight: f64,
    /// Weight of each joint velocity (`Q_diag`'s velocity entries; its position entries
    /// are 0: the task outputs are the objective).
    pub velocity_weight: f64,
    /// The obstacle (`kind: obstacle`).
    pub obstacle: ObstacleSettings,
    /// The table (`kind: table`).
    pub table: TableSettings,
    /// The fold (`kind: self_collision`).
    pub self_collision: SelfCollisionSettings,
}

impl Default for TaskSettings {
    fn default() -> Self {
        Self {
            kind: TaskKind::Cartesian,
            tool_link: None,
            orientation: None,
            radius: 0.1,
            frequency: 0.2,
            ramp: 1.0,
            position_weight: 1.0e6,
            orientation_weight: 1.0e4,
            velocity_weight: 0.1,
            obstacle: ObstacleSettings::default(),
            table: TableSettings::default(),
            self_collision: SelfCollisionSettings::default(),
        }
    }
}

/// A value that must be finite and `> 0` (`positive`) or `≥ 0`.
fn check(field: &str, v: f64, positive: bool) -> Result<(), (String, String)> {
    let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
    if ok {
        return Ok(());
    }
    let bound = if positive { "> 0" } else { "≥ 0" };
    Err((
        format!("sim.task.{field}"),
        format!("must be a finite number {bound}, got {v}"),
    ))
}

impl TaskSettings {
    /// Checks every value, naming the first bad one (`sim.task.obstacle.radius`) and what it
    /// must be, as `(field path, message)`: an orientation that is not a unit quaternion, a
    /// value that is not finite or out of its range (radii, `position_weight`, `l2`, travel
    /// times and activations `> 0`; the rest `≥ 0`), an activation not above its safety
    /// distance, `max_rows` 0, a non-finite `self_collision.target`. The target's length is
    /// checked when the scenario is built ([`TaskPlan::of`]).
    ///
    /// [`TaskPlan::of`]: crate::task::TaskPlan::of
    pub fn validate(&self) -> Result<(), (String, String)> {
        if let Some(wxyz) = self.orientation {
            mpc_task::PoseReference::named("position", "sim.task.orientation", [0.0; 3], wxyz)
                .map_err(|e| ("sim.task.orientation".to_string(), e.to_string()))?;
        }
        check("radius", self.radius, true)?;
        check("frequency", self.frequency, false)?;
        check("ramp", self.ramp, false)?;
        check("position_weight", self.position_weight, true)?;
        check("orientation_weight", self.orientation_weight, false)?;
        check("velocity_weight", self.velocity_weight, false)?;
        let o = &self.obstacle;
        check("obstacle.radius", o.radius, true)?;
        check("obstacle.at", o.at, false)?;
        check("obstacle.safety", o.safety, false)?;
        check("obstacle.activation", o.activation, true)?;
        check("obstacle.l1", o.l1, false)?;
        check("obstacle.l2", o.l2, true)?;
        if o.activation <= o.safety {
            return Err((
                "sim.task.obstacle.activation".into(),
                format!(
                    "must exceed the safety distance ({} m), got {} m",
                    o.safety, o.activation
                ),
            ));
        }
        if o.max_rows == 0 {
            return Err((
                "sim.task.obstacle.max_rows".into(),
                "must be at least 1 (rows per stage)".into(),
            ));
        }
        let t = &self.table;
        check("table.below", t.below, false)?;
        check("table.dip", t.dip, false)?;
        check("table.length", t.length, false)?;
        check("table.start_time", t.start_time, false)?;
        check("table.travel_time", t.travel_time, true)?;
        check("table.l1", t.l1, false)?;
        check("table.l2", t.l2, true)?;
        self.validate_self_collision()
    }

    /// The `self_collision` values (the target's length is checked against the arm when the
    /// scenario is built).
    fn validate_self_collision(&self) -> Result<(), (String, String)> {
        let c = &self.self_collision;
        if let Some(target) = &c.target {
            if let Some(j) = target.iter().position(|v| !v.is_finite()) {
                return Err((
                    "sim.task.self_collision.target".into(),
                    format!("joint {j}: must be finite (rad), got {}", target[j]),
                ));
            }
        }
        check("self_collision.start_time", c.start_time, false)?;
        check("self_collision.travel_time", c.travel_time, true)?;
        check("self_collision.hold_time", c.hold_time, false)?;
        check("self_collision.safety", c.safety, false)?;
        check("self_collision.activation", c.activation, true)?;
        check("self_collision.l1", c.l1, false)?;
        check("self_collision.l2", c.l2, true)?;
        if c.activation <= c.safety {
            return Err((
                "sim.task.self_collision.activation".into(),
                format!(
                    "must exceed the safety distance ({} m), got {} m",
                    c.safety, c.activation
                ),
            ));
        }
        if c.max_rows == 0 {
            return Err((
                "sim.task.self_collision.max_rows".into(),
                "must be at least 1 (rows per stage)".into(),
            ));
        }
        Ok(())
    }

    /// General rows per stage the scenario needs: the collision rows (`obstacle`,
    /// `self_collision`), the table's half-space row (`table`), none (`cartesian`).
    pub fn rows(&self) -> usize {
        match self.kind {
            TaskKind::Cartesian => 0,
            TaskKind::Obstacle => self.obstacle.max_rows,
            TaskKind::Table => 1,
            TaskKind::SelfCollision => self.self_collision.max_rows,
        }
    }
}

/// Outputs of the tool task: position (3) and orientation error (3).
pub const TASK_OUTPUTS: usize = 6;

/// The controller parameters a task fixes on top of the arm's (set by the scenario loader
/// when `sim.task` is present, so a file's own values for these are replaced):
/// `Q_diag = [0, velocity_weight]` per joint, the six task outputs (`C_data` and
/// `output_offset` zero, rewritten every cycle; `W_diag` the position and orientation
/// weights; `output_reference: outputs`), and the general rows of the kind — none
/// (`cartesian`), the table's half-space row `−∞ ≤ G x ≤ h` (`table`), or the collision
/// rows of `mpc_collision::RowSettings::template` (`obstacle`, `self_collision`) — soft with
/// the kind's penalties. `self_collision` tracks joints: it keeps the arm's weights and sets
/// only the rows. Refuses nothing the parameter table accepts (an error is a bug, named by
/// field). Allocates, `O(outputs · nx)` for `C_data` and `O(rows · nx)` for `G_data`.
pub fn task_parameters(
    parameters: &mut Parameters,
    task: &TaskSettings,
    chain: &Chain,
) -> Result<(), ConfigError> {
    let n = chain.dof();
    let (nx, ny) = (2 * n, TASK_OUTPUTS);
    let d = |v: Vec<f64>| ParamValue::DoubleArray(v);
    let mut values = Vec::new();
    if task.kind != TaskKind::SelfCollision {
        values = vec![
            (
                "Q_diag",
                d((0..n).flat_map(|_| [0.0, task.velocity_weight]).collect()),
            ),
            ("C_data", d(vec![0.0; ny * nx])),
            (
                "W_diag",
                d([[task.position_weight; 3], [task.orientation_weight; 3]].concat()),
            ),
            ("output_offset", d(vec![0.0; ny])),
            ("output_reference", ParamValue::String("outputs".into())),
        ];
    }
    let rows = match task.kind {
        TaskKind::Cartesian => None,
        TaskKind::Table => Some((
            vec![0.0; nx],
            vec![f64::NEG_INFINITY],
            vec![0.0],
            vec![(0, task.table.l1, task.table.l2)],
        )),
        TaskKind::Obstacle | TaskKind::SelfCollision => {
            let t = row_settings(task).template(nx);
            let soft = t.soft.iter().map(|s| (s.row, s.l1, s.l2)).collect();
            Some((t.g.transpose().as_slice().to_vec(), t.lower, t.upper, soft))
        }
    };
    if let Some((g, lower, upper, soft)) = rows {
        values.extend([
            ("G_data", d(g)),
            ("constraint_lower", d(lower)),
            ("constraint_upper", d(upper)),
            (
                "constraint_soft_indices",
                ParamValue::IntegerArray(soft.iter().map(|s| s.0 as i64).collect()),
            ),
            ("constraint_soft_l1", d(soft.iter().map(|s| s.1).collect())),
            ("constraint_soft_l2", d(soft.iter().map(|s| s.2).collect())),
        ]);
    }
    for (name, value) in values {
        parameters.set(name, value)?;
    }
    Ok(())
}

/// The collision rows of an `obstacle` or `self_collision` task: from general row 0.
pub(crate) fn row_settings(task: &TaskSettings) -> RowSettings {
    let (o, c) = (&task.obstacle, &task.self_collision);
    let (max_rows, activation, safety, l1, l2) = match task.kind {
        TaskKind::SelfCollision => (c.max_rows, c.activation, c.safety, c.l1, c.l2),
        _ => (o.max_rows, o.activation, o.safety, o.l1, o.l2),
    };
    RowSettings {
        max_rows,
        activation,
        safety,
        first_row: 0,
        softness: Softness::Soft { l1, l2 },
    }
}
