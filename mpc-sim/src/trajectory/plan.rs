//! The planner-like trajectories of the `trajectory` scenario, derived from the arm's limits
//! and start pose, and the schedule that says what is desired at any time (the trajectory in
//! force, the replacement after its start, the hold after a cancel).
//!
//! **Waypoints.** Around the start positions `q₀` (at rest), joint `j` moves between
//! `q₀,j ± A_j`, `A_j` the arm's default sine amplitude ([`crate::arm::amplitudes_around`]:
//! 0.3 rad, clipped 0.05 rad inside the position limits) times
//! [`TrajectorySettings::amplitude_scale`]. Waypoint `i` of the first
//! trajectory is `q₀,j + s_j f_i A_j` and of the replacement `q₀,j + s_j g_i A_j`, with
//! `s_j = ±1` alternating from joint to joint (neighbouring joints move against each other),
//! `f = 1, −0.6, 0.8, −1, 0.5, −0.3, …` (cycled) ending at `0` (back at `q₀`) and
//! `g = −0.8, 0.6, −0.4, 0.9, …` (cycled) ending at `0.5` (the hold is not the start).
//!
//! **Timing.** Each segment lasts the time a rest-to-rest quintic needs to keep its peak
//! speed `1.875 |Δq| / T` within [`TrajectorySettings::velocity_scale`] of the URDF velocity
//! limit on every joint that has one (the most constrained joint sets it), at least
//! [`TrajectorySettings::min_segment`], rounded up to 10 ms.
//!
//! **Derivatives.** As a time-parameterising planner hands them over: the velocity at an
//! interior waypoint is the central difference of its neighbours
//! `(q_{i+1} − q_{i−1}) / (t_{i+1} − t_{i−1})`, the acceleration the central difference of
//! the velocities; the start (the point before the first, `q₀` at rest) and the last point
//! have zero velocity and acceleration. Every point carries positions, velocities and
//! accelerations, so the controller interpolates quintic splines between them.
//!
//! **Schedule.** The first trajectory starts at time 0 from the measured state (at rest at
//! `q₀`). The replacement is sent [`TrajectorySettings::replace_lead`] before its start time
//! `t_r` ([`TrajectorySettings::replace_fraction`] of the first one's duration) with that
//! start time in its header, so it replaces the remainder of the first one from `t_r` and its
//! first segment starts from the first one's desired state at `t_r`
//! (joint_trajectory_controller's rule). Its velocities at its first waypoint use that state
//! as the point before. A cancel at [`TrajectorySettings::cancel_fraction`] of the
//! replacement's duration (rounded up to 10 ms) holds the positions measured then, at rest.

use super::TrajectorySettings;
use model_urdf::Chain;
use mpc_controller::trajectory::spline::{interpolate, Knot, Sample};
use mpc_controller::trajectory::{JointTrajectory, TrajectoryPoint};
use std::time::Duration;

/// The pattern of the first trajectory's waypoints (cycled; the last one is 0).
const FIRST: [f64; 6] = [1.0, -0.6, 0.8, -1.0, 0.5, -0.3];
/// The pattern of the replacement's waypoints (cycled; the last one is [`REPLACEMENT_END`]).
const REPLACEMENT: [f64; 4] = [-0.8, 0.6, -0.4, 0.9];
/// Where the replacement ends, in amplitudes from `q₀`.
const REPLACEMENT_END: f64 = 0.5;
/// The peak speed of a rest-to-rest quintic over `T` is `1.875 |Δq| / T`.
const QUINTIC_PEAK_SPEED: f64 = 1.875;
/// Segment durations are rounded up to this (s).
const SEGMENT_GRID: f64 = 0.01;

/// Why no trajectory could be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A setting is out of range.
    #[error("trajectory.{field}: {message}")]
    Setting {
        /// The setting.
        field: &'static str,
        /// What is wrong and what is expected.
        message: String,
    },
    /// The start is not at rest (the trajectories start from rest at `q₀`, as the schedule
    /// they are measured against does).
    #[error("sim.initial_state: the trajectories start at rest, but joint {joint}'s velocity is {velocity} (expected 0)")]
    NotAtRest {
        /// The joint (0-based, chain order).
        joint: usize,
        /// Its velocity.
        velocity: f64,
    },
    /// The start positions do not fit the arm.
    #[error("the start positions: expected {expected} (one per joint), got {got}")]
    StartLength {
        /// Joints.
        expected: usize,
        /// Values given.
        got: usize,
    },
}

/// The two trajectories of the scenario and when they are sent, replaced and cancelled.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTrajectories {
    /// The first trajectory, starting now at time 0.
    pub first: JointTrajectory,
    /// The replacement, its `start_time` the replacement time.
    pub replacement: JointTrajectory,
    /// When the replacement is sent, [`TrajectorySettings::replace_lead`] before its start
    /// (not before 0).
    pub send_replacement_at: Duration,
    /// When the cancel is sent; `None`: the replacement runs to its end.
    pub cancel_at: Option<Duration>,
    /// The replacement's last point's time (after 0).
    pub end: Duration,
}

/// One trajectory as the schedule samples it: the state before its first point and the
/// points, joint `j` of point `i` at `points[i]`.
#[derive(Debug, Clone, PartialEq)]
struct Segments {
    start: f64,
    before_q: Vec<f64>,
    before_v: Vec<f64>,
    times: Vec<f64>,
    points: Vec<TrajectoryPoint>,
}

impl Segments {
    fn new(t: &JointTrajectory, start: f64, before_q: Vec<f64>, before_v: Vec<f64>) -> Self {
        Self {
            start,
            before_q,
            before_v,
            times: t
                .points
                .iter()
                .map(|p| p.time_from_start.as_secs_f64())
                .collect(),
            points: t.points.clone(),
        }
    }

    fn knot(&self, i: usize, j: usize) -> Knot {
        let p = &self.points[i];
        Knot {
            q: p.positions[j],
            v: p.velocities.get(j).copied(),
            a: p.accelerations.get(j).copied(),
        }
    }

    /// Joint `j` at `t` (s on the controller's clock): the spline of the segment `t` lies in;
    /// before the first point from the state before it (acceleration 0); after the last
    /// point its position at rest.
    fn sample(&self, t: f64, j: usize) -> Sample {
        let rel = t - self.start;
        if rel < self.times[0] {
            let before = Knot {
                q: self.before_q[j],
                v: Some(self.before_v[j]),
                a: Some(0.0),
            };
            return interpolate(before, self.knot(0, j), self.times[0], rel);
        }
        let reached = self.times.partition_point(|&ti| ti <= rel);
        if reached >= self.times.len() {
            let q = self.knot(self.times.len() - 1, j).q;
            return Sample { q, v: 0.0, a: 0.0 };
        }
        let (i0, i1) = (reached - 1, reached);
        let duration = self.times[i1] - self.times[i0];
        interpolate(
            self.knot(i0, j),
            self.knot(i1, j),
            duration,
            rel - self.times[i0],
        )
    }
}

/// What is desired at any time of a run: the first trajectory, the replacement from its start
/// time, the hold after a cancel — the rules of `mpc_controller::trajectory`, computed here on
/// their own so that a run is measured against the trajectory itself (and the baseline
/// controllers follow the very same samples). Allocates only in [`Schedule::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    first: Segments,
    replacement: Segments,
    /// When the hold starts (`∞`: no cancel) and what it holds.
    hold_at: f64,
    hold: Vec<f64>,
}

impl Schedule {
    /// The schedule of `planned`, starting at rest at `q0` (one position per joint of the
    /// trajectories). Allocates; panics if a trajectory has no point or fewer joints than
    /// `q0`.
    pub fn new(planned: &PlannedTrajectories, q0: &[f64]) -> Self {
        let n = q0.len();
        let first = Segments::new(&planned.first, 0.0, q0.to_vec(), vec![0.0; n]);
        let t_r = planned.replacement.start_time.as_secs_f64();
        let at_r: Vec<Sample> = (0..n).map(|j| first.sample(t_r, j)).collect();
        let replacement = Segments::new(
            &planned.replacement,
            t_r,
            at_r.iter().map(|s| s.q).collect(),
            at_r.iter().map(|s| s.v).collect(),
        );
        Self {
            first,
            replacement,
            hold_at: f64::INFINITY,
            hold: q0.to_vec(),
        }
    }

    /// From `t` on, hold `positions` at rest (a cancel taken at `t`; one position per joint,
    /// extra values ignored). Allocates nothing.
    pub fn cancel(&mut self, t: f64, positions: &[f64]) {
        self.hold_at = t;
        for (h, q) in self.hold.iter_mut().zip(positions) {
            *h = *q;
        }
    }

    /// Joint `j`'s desired position, velocity and acceleration at `t` (s). No allocation;
    /// panics if there is no joint `j`.
    pub fn sample(&self, t: f64, j: usize) -> Sample {
        if t >= self.hold_at {
            Sample {
                q: self.hold[j],
                v: 0.0,
                a: 0.0,
            }
        } else if t >= self.replacement.start {
            self.replacement.sample(t, j)
        } else {
            self.first.sample(t, j)
        }
    }

    /// The desired state `[q₁, q̇₁, q₂, q̇₂, …]` at `t` into `out` (`2 · joints` values).
    /// No allocation; panics if `out` is longer than that.
    pub fn state(&self, t: f64, out: &mut [f64]) {
        for j in 0..out.len() / 2 {
            let s = self.sample(t, j);
            out[2 * j] = s.q;
            out[2 * j + 1] = s.v;
        }
    }
}

fn setting(field: &'static str, message: String) -> PlanError {
    PlanError::Setting { field, message }
}

fn check_settings(s: &TrajectorySettings) -> Result<(), PlanError> {
    let positive = |field, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(setting(
                field,
                format!("must be a finite number > 0, got {v}"),
            ))
        }
    };
    if s.waypoints == 0 {
        return Err(setting("waypoints", "must be at least 1".into()));
    }
    positive("amplitude_scale", s.amplitude_scale)?;
    if s.amplitude_scale > 1.0 {
        return Err(setting(
            "amplitude_scale",
            format!(
                "must be at most 1 (the arm's default amplitude), got {}",
                s.amplitude_scale
            ),
        ));
    }
    positive("velocity_scale", s.velocity_scale)?;
    if s.velocity_scale > 1.0 {
        return Err(setting(
            "velocity_scale",
            format!(
                "must be at most 1 (the URDF velocity limit), got {}",
                s.velocity_scale
            ),
        ));
    }
    positive("min_segment", s.min_segment)?;
    positive("replace_lead", s.replace_lead)?;
    if s.replace_lead > 86_400.0 {
        return Err(setting(
            "replace_lead",
            format!("must be at most 86400 s, got {}", s.replace_lead),
        ));
    }
    let fraction = |field, v: f64| {
        if v.is_finite() && v > 0.0 && v < 1.0 {
            Ok(())
        } else {
            Err(setting(field, format!("must be in (0, 1), got {v}")))
        }
    };
    fraction("replace_fraction", s.replace_fraction)?;
    if let Some(c) = s.cancel_fraction {
        fraction("cancel_fraction", c)?;
    }
    // control_msgs/JointTolerance: ≥ 0, or −1 for none.
    let tolerance = |field, v: f64| {
        if v.is_finite() && (v >= 0.0 || v == -1.0) {
            Ok(())
        } else {
            Err(setting(
                field,
                format!("must be ≥ 0 (0: none) or −1 (none), got {v}"),
            ))
        }
    };
    tolerance("goal_position_tolerance", s.goal_position_tolerance)?;
    tolerance("goal_velocity_tolerance", s.goal_velocity_tolerance)?;
    // A finite number of seconds a Duration can hold (a day is far beyond any run).
    if !(s.goal_time.is_finite() && (0.0..=86_400.0).contains(&s.goal_time)) {
        return Err(setting(
            "goal_time",
            format!("must be in [0, 86400] s (0: no limit), got {}", s.goal_time),
        ));
    }
    Ok(())
}

/// Plans the scenario's trajectories for `chain` from rest at `q0` (see the
/// [module docs](self)). Refuses settings out of range ([`PlanError::Setting`], naming the
/// setting: `waypoints` 0, scales outside (0, 1], a `min_segment` or `replace_lead` that is
/// not finite and positive, fractions outside (0, 1), goal tolerances that are neither ≥ 0
/// nor −1, a `goal_time` outside [0, 86400] s) and a `q0` of the wrong length
/// ([`PlanError::StartLength`]). Allocates, `O(waypoints · joints)`.
pub fn plan(
    chain: &Chain,
    q0: &[f64],
    s: &TrajectorySettings,
) -> Result<PlannedTrajectories, PlanError> {
    check_settings(s)?;
    let n = chain.dof();
    if q0.len() != n {
        return Err(PlanError::StartLength {
            expected: n,
            got: q0.len(),
        });
    }
    let amplitude: Vec<f64> = crate::arm::amplitudes_around(chain, q0)
        .into_iter()
        .map(|a| a * s.amplitude_scale)
        .collect();
    let waypoint = |f: f64| -> Vec<f64> {
        (0..n)
            .map(|j| {
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                q0[j] + sign * f * amplitude[j]
            })
            .collect()
    };
    let pattern = |cycle: &[f64], last: f64| -> Vec<Vec<f64>> {
        let mut w: Vec<Vec<f64>> = (0..s.waypoints - 1)
            .map(|i| waypoint(cycle[i % cycle.len()]))
            .collect();
        w.push(waypoint(last));
        w
    };
    let names: Vec<String> = chain.joints.iter().map(|j| j.name.clone()).collect();
    let first = timed(chain, s, &names, q0, &pattern(&FIRST, 0.0), Duration::ZERO);
    let first_end = end_of(&first);
    let t_r = grid_time(s.replace_fraction * first_end.as_secs_f64());
    let send = t_r.saturating_sub(Duration::from_secs_f64(s.replace_lead));
    let before_first = Segments::new(&first, 0.0, q0.to_vec(), vec![0.0; n]);
    let q_r: Vec<f64> = (0..n)
        .map(|j| before_first.sample(t_r.as_secs_f64(), j).q)
        .collect();
    let replacement = timed(
        chain,
        s,
        &names,
        &q_r,
        &pattern(&REPLACEMENT, REPLACEMENT_END),
        t_r,
    );
    let end = t_r + end_of(&replacement);
    let cancel_at = s
        .cancel_fraction
        .map(|c| grid_time(t_r.as_secs_f64() + c * end_of(&replacement).as_secs_f64()));
    Ok(PlannedTrajectories {
        first,
        replacement,
        send_replacement_at: send,
        cancel_at,
        end,
    })
}

/// `t` rounded up to the segment grid.
fn grid_time(t: f64) -> Duration {
    let ms = ((t / SEGMENT_GRID).ceil() * SEGMENT_GRID * 1e3).round();
    Duration::from_millis(ms as u64)
}

fn end_of(t: &JointTrajectory) -> Duration {
    t.points
        .last()
        .map_or(Duration::ZERO, |p| p.time_from_start)
}

/// The trajectory through `waypoints` from `before` (the positions at its start), timed and
/// given velocities and accelerations as the module docs say.
fn timed(
    chain: &Chain,
    s: &TrajectorySettings,
    names: &[String],
    before: &[f64],
    waypoints: &[Vec<f64>],
    start_time: Duration,
) -> JointTrajectory {
    let n = names.len();
    let mut q: Vec<&[f64]> = vec![before];
    q.extend(waypoints.iter().map(|w| w.as_slice()));
    let mut at = vec![Duration::ZERO];
    for pair in q.windows(2) {
        let mut t = s.min_segment;
        for j in 0..n {
            if let Some(v) = chain.joints[j].limits.velocity.filter(|v| *v > 0.0) {
                let dq = (pair[1][j] - pair[0][j]).abs();
                t = t.max(QUINTIC_PEAK_SPEED * dq / (s.velocity_scale * v));
            }
        }
        let last = at[at.len() - 1];
        at.push(last + grid_time(t));
    }
    let times: Vec<f64> = at.iter().map(Duration::as_secs_f64).collect();
    let m = q.len();
    let central = |values: &dyn Fn(usize, usize) -> f64, i: usize, j: usize| {
        if i == 0 || i == m - 1 {
            0.0
        } else {
            (values(i + 1, j) - values(i - 1, j)) / (times[i + 1] - times[i - 1])
        }
    };
    let position = |i: usize, j: usize| q[i][j];
    let velocity = |i: usize, j: usize| central(&position, i, j);
    let points = (1..m)
        .map(|i| TrajectoryPoint {
            positions: q[i].to_vec(),
            velocities: (0..n).map(|j| velocity(i, j)).collect(),
            accelerations: (0..n).map(|j| central(&velocity, i, j)).collect(),
            time_from_start: at[i],
        })
        .collect();
    JointTrajectory {
        joint_names: names.to_vec(),
        points,
        start_time,
    }
}
