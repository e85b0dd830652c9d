//! A trajectory in the controller's joint order, in preallocated storage: what the writer
//! validates a [`JointTrajectory`] into and what the real-time side samples.

use super::message::{JointTrajectory, PointField, TrajectoryError, TrajectoryTolerances};
use super::spline::{interpolate, Knot, Sample};
use mpc_config::trajectory::{TrajectoryConfig, TrajectoryInterpolation};

/// The bounds on `|desired − actual|` of one joint (0 = not checked).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StateTolerance {
    pub(crate) position: f64,
    pub(crate) velocity: f64,
}

impl StateTolerance {
    /// Whether the error is within (a zero bound is not checked).
    pub(crate) fn admits(&self, e_q: f64, e_v: f64) -> bool {
        let outside = |bound: f64, e: f64| bound > 0.0 && e.abs() > bound;
        !(outside(self.position, e_q) || outside(self.velocity, e_v))
    }
}

/// Up to `capacity` points of `n` joints, point-major, in controller order.
#[derive(Debug, Clone)]
pub(crate) struct Points {
    pub(crate) n: usize,
    pub(crate) len: usize,
    /// `time_from_start` (s), `len` of `capacity`.
    pub(crate) times: Vec<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) a: Vec<f64>,
    pub(crate) has_v: Vec<bool>,
    pub(crate) has_a: Vec<bool>,
    /// Per joint: named by the trajectory (false: held at its reference, partial goals).
    pub(crate) present: Vec<bool>,
    pub(crate) path: Vec<StateTolerance>,
    pub(crate) goal: Vec<StateTolerance>,
    pub(crate) goal_time: f64,
    /// Start on the controller's clock (s); `None` = now.
    pub(crate) start: Option<f64>,
}

impl Points {
    pub(crate) fn new(n: usize, capacity: usize) -> Self {
        Self {
            n,
            len: 0,
            times: vec![0.0; capacity],
            q: vec![0.0; capacity * n],
            v: vec![0.0; capacity * n],
            a: vec![0.0; capacity * n],
            has_v: vec![false; capacity],
            has_a: vec![false; capacity],
            present: vec![true; n],
            path: vec![StateTolerance::default(); n],
            goal: vec![StateTolerance::default(); n],
            goal_time: 0.0,
            start: None,
        }
    }

    /// Copies `other` in (same sizes). No allocation.
    pub(crate) fn copy_from(&mut self, other: &Points) {
        let (len, n) = (other.len, self.n);
        self.len = len;
        self.times[..len].copy_from_slice(&other.times[..len]);
        self.q[..len * n].copy_from_slice(&other.q[..len * n]);
        self.v[..len * n].copy_from_slice(&other.v[..len * n]);
        self.a[..len * n].copy_from_slice(&other.a[..len * n]);
        self.has_v[..len].copy_from_slice(&other.has_v[..len]);
        self.has_a[..len].copy_from_slice(&other.has_a[..len]);
        self.present.copy_from_slice(&other.present);
        self.path.copy_from_slice(&other.path);
        self.goal.copy_from_slice(&other.goal);
        self.goal_time = other.goal_time;
        self.start = other.start;
    }

    /// One point at time 0 holding `q` (velocity 0), no tolerances. No allocation.
    pub(crate) fn set_hold(&mut self, q: impl Iterator<Item = f64>) {
        self.len = 1;
        self.times[0] = 0.0;
        for (j, qj) in q.take(self.n).enumerate() {
            self.q[j] = qj;
            self.v[j] = 0.0;
            self.a[j] = 0.0;
        }
        self.has_v[0] = true;
        self.has_a[0] = false;
        self.present.fill(true);
        self.path.fill(StateTolerance::default());
        self.goal.fill(StateTolerance::default());
        self.goal_time = 0.0;
        self.start = None;
    }

    /// Joints not named hold `q_hold[j]` (velocity and acceleration 0 where given).
    pub(crate) fn fill_absent(&mut self, q_hold: &[f64]) {
        let n = self.n;
        for j in (0..n).filter(|&j| !self.present[j]) {
            for p in 0..self.len {
                self.q[p * n + j] = q_hold[j];
                self.v[p * n + j] = 0.0;
                self.a[p * n + j] = 0.0;
            }
        }
    }

    fn knot(&self, p: usize, j: usize) -> Knot {
        let i = p * self.n + j;
        Knot {
            q: self.q[i],
            v: self.has_v[p].then_some(self.v[i]),
            a: self.has_a[p].then_some(self.a[i]),
        }
    }

    /// The last point's time (s after the start).
    pub(crate) fn end_time(&self) -> f64 {
        self.times[self.len - 1]
    }

    /// Joint `j` at `rel` seconds after the start; before the first point, the segment from
    /// `before` (at `before_rel`), after the last, its position at rest.
    pub(crate) fn sample(
        &self,
        rel: f64,
        j: usize,
        before: (f64, Knot),
        method: TrajectoryInterpolation,
    ) -> Sample {
        let (before_rel, before_knot) = before;
        if rel < self.times[0] {
            return match method {
                TrajectoryInterpolation::None => Sample {
                    q: before_knot.q,
                    v: before_knot.v.unwrap_or(0.0),
                    a: 0.0,
                },
                TrajectoryInterpolation::Splines => interpolate(
                    before_knot,
                    self.knot(0, j),
                    self.times[0] - before_rel,
                    rel - before_rel,
                ),
            };
        }
        // The number of points reached: the segment starts at the last of them.
        let reached = self.times[..self.len].partition_point(|&t| t <= rel);
        if reached >= self.len {
            let last = self.knot(self.len - 1, j);
            return Sample {
                q: last.q,
                v: 0.0,
                a: 0.0,
            };
        }
        let (p0, p1) = (reached - 1, reached);
        match method {
            TrajectoryInterpolation::None => {
                let k = self.knot(p1, j);
                Sample {
                    q: k.q,
                    v: k.v.unwrap_or(0.0),
                    a: k.a.unwrap_or(0.0),
                }
            }
            TrajectoryInterpolation::Splines => interpolate(
                self.knot(p0, j),
                self.knot(p1, j),
                self.times[p1] - self.times[p0],
                rel - self.times[p0],
            ),
        }
    }

    /// Validates `msg` against the controller's `joints` and the settings and, when it is
    /// good, writes it here in controller order; on `Err` this storage is left unspecified
    /// (the caller does not publish it).
    pub(crate) fn load(
        &mut self,
        msg: &JointTrajectory,
        tolerances: &TrajectoryTolerances,
        joints: &[String],
        settings: &TrajectoryConfig,
    ) -> Result<(), TrajectoryError> {
        let map = joint_map(&msg.joint_names, joints, settings.allow_partial_joints_goal)?;
        check_points(msg, self.times.len())?;
        let n = self.n;
        self.present.fill(false);
        for &j in &map {
            self.present[j] = true;
        }
        self.len = msg.points.len();
        for (p, point) in msg.points.iter().enumerate() {
            self.times[p] = point.time_from_start.as_secs_f64();
            self.has_v[p] = !point.velocities.is_empty();
            self.has_a[p] = !point.accelerations.is_empty();
            for (i, &j) in map.iter().enumerate() {
                self.q[p * n + j] = point.positions[i];
                self.v[p * n + j] = point.velocities.get(i).copied().unwrap_or(0.0);
                self.a[p * n + j] = point.accelerations.get(i).copied().unwrap_or(0.0);
            }
        }
        self.load_tolerances(tolerances, joints)?;
        let start = msg.start_time.as_secs_f64();
        self.start = (start > 0.0).then_some(start);
        Ok(())
    }

    fn load_tolerances(
        &mut self,
        t: &TrajectoryTolerances,
        joints: &[String],
    ) -> Result<(), TrajectoryError> {
        self.path.fill(StateTolerance::default());
        self.goal.fill(StateTolerance::default());
        for (list, name, out) in [
            (&t.path, "path_tolerance", &mut self.path),
            (&t.goal, "goal_tolerance", &mut self.goal),
        ] {
            for (i, jt) in list.iter().enumerate() {
                let field = |f: &str| format!("{name}[{i}].{f}");
                let j = joints.iter().position(|n| *n == jt.name).ok_or_else(|| {
                    TrajectoryError::InvalidTolerance {
                        field: field("name"),
                        message: format!("`{}` is not one of the controller's joints", jt.name),
                    }
                })?;
                out[j].position = tolerance_value(jt.position, || field("position"))?;
                out[j].velocity = tolerance_value(jt.velocity, || field("velocity"))?;
                tolerance_value(jt.acceleration, || field("acceleration"))?;
            }
        }
        self.goal_time = t.goal_time.as_secs_f64();
        Ok(())
    }
}

/// `control_msgs/JointTolerance`'s value rules: `> 0` a bound, `0` none, `−1` erased (none),
/// anything else refused.
fn tolerance_value(v: f64, field: impl Fn() -> String) -> Result<f64, TrajectoryError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else if (v + 1.0).abs() < f64::from(f32::EPSILON) {
        Ok(0.0)
    } else {
        Err(TrajectoryError::InvalidTolerance {
            field: field(),
            message: format!("{v} is neither a bound (> 0) nor 0 (none) nor -1 (erase)"),
        })
    }
}

/// For each name of the message, the controller's joint index.
fn joint_map(
    names: &[String],
    joints: &[String],
    allow_partial: bool,
) -> Result<Vec<usize>, TrajectoryError> {
    if names.is_empty() {
        return Err(TrajectoryError::NoJoints);
    }
    let mut map = Vec::with_capacity(names.len());
    for (index, name) in names.iter().enumerate() {
        if names[..index].contains(name) {
            return Err(TrajectoryError::DuplicateJoint {
                index,
                name: name.clone(),
            });
        }
        match joints.iter().position(|j| j == name) {
            Some(j) => map.push(j),
            None => {
                return Err(TrajectoryError::UnknownJoint {
                    index,
                    name: name.clone(),
                    known: joints.join(", "),
                })
            }
        }
    }
    if !allow_partial && map.len() != joints.len() {
        let missing: Vec<&str> = joints
            .iter()
            .filter(|j| !names.contains(j))
            .map(String::as_str)
            .collect();
        return Err(TrajectoryError::MissingJoints {
            missing: missing.join(", "),
        });
    }
    Ok(map)
}

/// Lengths, finiteness, monotonic times, the final velocity, the capacity.
fn check_points(msg: &JointTrajectory, capacity: usize) -> Result<(), TrajectoryError> {
    let points = &msg.points;
    if points.is_empty() {
        return Err(TrajectoryError::NoPoints);
    }
    if points.len() > capacity {
        return Err(TrajectoryError::TooManyPoints {
            got: points.len(),
            capacity,
        });
    }
    let names = &msg.joint_names;
    for (p, point) in points.iter().enumerate() {
        for (field, values) in [
            (PointField::Positions, &point.positions),
            (PointField::Velocities, &point.velocities),
            (PointField::Accelerations, &point.accelerations),
        ] {
            let optional = field != PointField::Positions;
            if values.len() != names.len() && !(optional && values.is_empty()) {
                return Err(TrajectoryError::WrongLength {
                    point: p,
                    field,
                    expected: names.len(),
                    got: values.len(),
                });
            }
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(TrajectoryError::NonFinite {
                    point: p,
                    field,
                    index,
                    joint: names[index].clone(),
                    value: values[index],
                });
            }
        }
        if point.velocities.is_empty() && !point.accelerations.is_empty() {
            return Err(TrajectoryError::AccelerationsWithoutVelocities { point: p });
        }
        if p > 0 && point.time_from_start <= points[p - 1].time_from_start {
            return Err(TrajectoryError::NonMonotonic {
                point: p,
                previous: points[p - 1].time_from_start,
                time: point.time_from_start,
            });
        }
    }
    let last = &points[points.len() - 1];
    if let Some((i, &v)) = last
        .velocities
        .iter()
        .enumerate()
        .find(|(_, v)| v.abs() > f64::from(f32::EPSILON))
    {
        return Err(TrajectoryError::NonZeroFinalVelocity {
            joint: names[i].clone(),
            value: v,
        });
    }
    Ok(())
}
