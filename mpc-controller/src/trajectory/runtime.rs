//! The real-time end: the trajectory in force and one waiting for its start time, sampled
//! onto the prediction grid every cycle; tolerances checked; feedback published. Everything
//! preallocated at configure: no allocation, no lock.

use super::channel::{SlotKind, TrajectoryClock, TrajectoryRtEnds, TrajectorySlot};
use super::points::Points;
use super::spline::{Knot, Sample};
use super::{TrajectoryFeedback, TrajectoryId, TrajectoryOutcome};
use mpc_config::trajectory::{TrajectoryConfig, TrajectoryInterpolation};
use std::sync::Arc;
use triple_buffer::{Input, Output};

/// A trajectory on the real-time side, with its start resolved and the state it starts from.
struct Resident {
    on: bool,
    id: u64,
    /// Tolerances are checked and an outcome is due (false for a hold, or once decided).
    tracking: bool,
    first_sample: bool,
    start: f64,
    points: Points,
    /// The state the segment before the first point starts from, and when (s after start).
    before_rel: f64,
    before_q: Vec<f64>,
    before_v: Vec<f64>,
}

impl Resident {
    fn new(n: usize, capacity: usize) -> Self {
        Self {
            on: false,
            id: 0,
            tracking: false,
            first_sample: false,
            start: 0.0,
            points: Points::new(n, capacity.max(1)),
            before_rel: 0.0,
            before_q: vec![0.0; n],
            before_v: vec![0.0; n],
        }
    }

    fn sample(&self, t: f64, j: usize, method: TrajectoryInterpolation) -> Sample {
        let before = Knot {
            q: self.before_q[j],
            v: Some(self.before_v[j]),
            a: Some(0.0),
        };
        self.points
            .sample(t - self.start, j, (self.before_rel, before), method)
    }
}

/// The real-time side of the trajectory channel, owned by the controller's runtime.
pub(crate) struct TrajectoryRuntime {
    n: usize,
    method: TrajectoryInterpolation,
    from_desired: bool,
    slots: Output<TrajectorySlot>,
    feedback_tx: Input<TrajectoryFeedback>,
    clock: Arc<TrajectoryClock>,
    last_seq: u64,
    active: Resident,
    queued: Resident,
    /// The desired state at the trajectory's start (scratch), per joint.
    start_q: Vec<f64>,
    start_v: Vec<f64>,
    last_outcome: Option<(TrajectoryId, TrajectoryOutcome)>,
}

impl TrajectoryRuntime {
    pub(crate) fn new(n: usize, settings: &TrajectoryConfig, ends: TrajectoryRtEnds) -> Self {
        let cap = settings.max_points;
        Self {
            n,
            method: settings.interpolation,
            from_desired: settings.interpolate_from_desired_state,
            slots: ends.slots,
            feedback_tx: ends.feedback,
            clock: ends.clock,
            last_seq: 0,
            active: Resident::new(n, cap),
            queued: Resident::new(n, cap),
            start_q: vec![0.0; n],
            start_v: vec![0.0; n],
            last_outcome: None,
        }
    }

    /// Whether a trajectory (or a hold) sets the reference.
    pub(crate) fn in_force(&self) -> bool {
        self.active.on
    }

    /// The sequence number of the last trajectory or cancel taken.
    pub(crate) fn last_seq(&self) -> u64 {
        self.last_seq
    }

    /// At activation: forgets everything and discards what was written while inactive.
    pub(crate) fn reset(&mut self) {
        self.slots.update();
        self.last_seq = self.last_seq.max(self.slots.output_buffer().seq);
        self.clock.set_picked(self.last_seq);
        self.active.on = false;
        self.queued.on = false;
        self.clock.set_queued_start(None);
        self.last_outcome = None;
    }

    fn finish(&mut self, which: Which, outcome: TrajectoryOutcome) {
        let r = match which {
            Which::Active => &mut self.active,
            Which::Queued => &mut self.queued,
        };
        if r.on && r.tracking {
            self.last_outcome = Some((TrajectoryId(r.id), outcome));
        }
        r.tracking = false;
    }

    /// A raw reference newer than the last trajectory took over: trajectories stop.
    pub(crate) fn stop(&mut self) {
        self.finish(Which::Active, TrajectoryOutcome::Replaced);
        self.finish(Which::Queued, TrajectoryOutcome::Replaced);
        self.active.on = false;
        self.queued.on = false;
        self.clock.set_queued_start(None);
    }

    /// The desired state now, per joint (position, velocity) into `start_q`/`start_v`: the
    /// trajectory in force sampled at `t`, else the reference in force (its first stage:
    /// `[q1, v1, q2, v2, …]`).
    fn desired_at(&mut self, t: f64, reference: &[f64]) {
        for j in 0..self.n {
            let (q, v) = if self.active.on {
                let s = self.active.sample(t, j, self.method);
                (s.q, s.v)
            } else {
                (reference[2 * j], reference[2 * j + 1])
            };
            self.start_q[j] = q;
            self.start_v[j] = v;
        }
    }

    /// Takes a new trajectory or cancel, if one arrived; promotes a waiting trajectory whose
    /// start has come. `x` is the measured state, `reference` the reference in force.
    pub(crate) fn pickup(&mut self, t_now: f64, x: &[f64], reference: &[f64]) {
        self.clock.set_time(t_now);
        if self.slots.update() && self.slots.output_buffer().seq > self.last_seq {
            let (seq, kind) = {
                let slot = self.slots.output_buffer();
                (slot.seq, slot.kind)
            };
            self.last_seq = seq;
            self.clock.set_picked(seq);
            match kind {
                SlotKind::Empty => {}
                SlotKind::Hold => self.hold(t_now, x, TrajectoryOutcome::Cancelled),
                SlotKind::Trajectory => self.accept(seq, t_now, x, reference),
            }
        }
        if self.queued.on && t_now >= self.queued.start {
            self.finish(Which::Active, TrajectoryOutcome::Replaced);
            std::mem::swap(&mut self.active, &mut self.queued);
            self.queued.on = false;
            self.clock.set_queued_start(None);
        }
    }

    /// Holds the measured positions at rest from `t_now`; the trajectory in force (and a
    /// waiting one) ends with `outcome`.
    fn hold(&mut self, t_now: f64, x: &[f64], outcome: TrajectoryOutcome) {
        self.finish(Which::Active, outcome);
        self.finish(Which::Queued, outcome);
        self.queued.on = false;
        self.clock.set_queued_start(None);
        let a = &mut self.active;
        a.points.set_hold((0..self.n).map(|j| x[2 * j]));
        a.on = true;
        a.tracking = false;
        a.start = t_now;
        a.before_rel = 0.0;
        for j in 0..self.n {
            a.before_q[j] = x[2 * j];
            a.before_v[j] = 0.0;
        }
    }

    fn accept(&mut self, seq: u64, t_now: f64, x: &[f64], reference: &[f64]) {
        let start = self.slots.output_buffer().points.start.unwrap_or(t_now);
        let waits = start > t_now;
        // The state it starts from: for a waiting one, the trajectory in force at its start
        // (the reference it replaces there); else now, measured or desired.
        self.desired_at(if waits { start } else { t_now }, reference);
        if waits {
            self.finish(Which::Queued, TrajectoryOutcome::Replaced);
        } else {
            self.finish(Which::Active, TrajectoryOutcome::Replaced);
            self.finish(Which::Queued, TrajectoryOutcome::Replaced);
            self.queued.on = false;
        }
        let r = if waits {
            &mut self.queued
        } else {
            &mut self.active
        };
        r.points.copy_from(&self.slots.output_buffer().points);
        // Joints the trajectory does not name hold their reference at its start.
        r.points.fill_absent(&self.start_q);
        for j in (0..self.n).filter(|&j| !r.points.present[j]) {
            self.start_v[j] = 0.0;
        }
        if !waits && !self.from_desired {
            // (the joints not named stay at rest at their reference)
            for j in (0..self.n).filter(|&j| r.points.present[j]) {
                self.start_q[j] = x[2 * j];
                self.start_v[j] = x[2 * j + 1];
            }
        }
        r.on = true;
        r.id = seq;
        r.tracking = true;
        r.first_sample = true;
        r.start = start;
        r.before_rel = (t_now.max(start)) - start;
        r.before_q.copy_from_slice(&self.start_q);
        r.before_v.copy_from_slice(&self.start_v);
        self.clock.set_queued_start(if self.queued.on {
            Some(self.queued.start)
        } else {
            None
        });
    }

    /// Checks the tolerances at `t_now` against the measured state `x` (holding the measured
    /// positions on a violation), then samples the prediction grid `t_now + offset(k)`,
    /// `k = 0..horizon`, into `reference` (`[q1, v1, q2, v2, …]` per stage) and publishes the
    /// feedback. Call only while [`in_force`](Self::in_force).
    pub(crate) fn track(
        &mut self,
        t_now: f64,
        x: &[f64],
        reference: &mut [f64],
        horizon: usize,
        offset: impl Fn(usize) -> f64,
    ) {
        self.check_tolerances(t_now, x);
        let nx = 2 * self.n;
        for k in 0..horizon {
            let t = t_now + offset(k);
            let r = if self.queued.on && t >= self.queued.start {
                &self.queued
            } else {
                &self.active
            };
            for j in 0..self.n {
                let s = r.sample(t, j, self.method);
                reference[k * nx + 2 * j] = s.q;
                reference[k * nx + 2 * j + 1] = s.v;
            }
        }
        self.publish_feedback(t_now, x);
    }

    fn check_tolerances(&mut self, t_now: f64, x: &[f64]) {
        let a = &mut self.active;
        if !a.tracking {
            return;
        }
        let rel = t_now - a.start;
        let before_last = rel < a.points.end_time();
        let check_path = before_last || a.first_sample;
        a.first_sample = false;
        let mut path_violation = None;
        let mut outside_goal = None;
        for j in 0..self.n {
            let d = a.sample(t_now, j, self.method);
            let (e_q, e_v) = (d.q - x[2 * j], d.v - x[2 * j + 1]);
            if check_path && !a.points.path[j].admits(e_q, e_v) && path_violation.is_none() {
                path_violation = Some(j);
            }
            if !before_last && !a.points.goal[j].admits(e_q, e_v) && outside_goal.is_none() {
                outside_goal = Some(j);
            }
        }
        let late = a.points.goal_time > 0.0 && rel - a.points.end_time() > a.points.goal_time;
        if let Some(joint) = path_violation {
            self.hold(t_now, x, TrajectoryOutcome::PathToleranceViolated { joint });
        } else if before_last {
        } else if outside_goal.is_none() {
            self.finish(Which::Active, TrajectoryOutcome::Succeeded);
        } else if late {
            let joint = outside_goal.unwrap_or(0);
            self.hold(t_now, x, TrajectoryOutcome::GoalToleranceViolated { joint });
        }
    }

    /// Publishes the feedback of a cycle without a trajectory in force: the reference's
    /// first stage as the desired state.
    pub(crate) fn publish_idle(&mut self, t_now: f64, x: &[f64], reference: &[f64]) {
        let fb = self.feedback_tx.input_buffer_mut();
        fb.time = t_now;
        fb.active = None;
        fb.queued = self.queued.on.then_some(TrajectoryId(self.queued.id));
        fb.holding = false;
        fb.time_from_start = 0.0;
        fb.last_outcome = self.last_outcome;
        for j in 0..self.n {
            let d = Sample {
                q: reference[2 * j],
                v: reference[2 * j + 1],
                a: 0.0,
            };
            fill_joint(fb, j, d, x);
        }
        self.feedback_tx.publish();
    }

    fn publish_feedback(&mut self, t_now: f64, x: &[f64]) {
        let a = &self.active;
        let fb = self.feedback_tx.input_buffer_mut();
        fb.time = t_now;
        fb.active = (a.on && a.tracking).then_some(TrajectoryId(a.id));
        fb.queued = self.queued.on.then_some(TrajectoryId(self.queued.id));
        fb.holding = a.on && !a.tracking;
        fb.time_from_start = t_now - a.start;
        fb.last_outcome = self.last_outcome;
        for j in 0..self.n {
            fill_joint(fb, j, a.sample(t_now, j, self.method), x);
        }
        self.feedback_tx.publish();
    }
}

#[derive(Clone, Copy)]
enum Which {
    Active,
    Queued,
}

/// Joint `j`'s desired, actual and error values.
fn fill_joint(fb: &mut TrajectoryFeedback, j: usize, d: Sample, x: &[f64]) {
    let (q, v) = (x[2 * j], x[2 * j + 1]);
    fb.desired_positions[j] = d.q;
    fb.desired_velocities[j] = d.v;
    fb.desired_accelerations[j] = d.a;
    fb.actual_positions[j] = q;
    fb.actual_velocities[j] = v;
    fb.error_positions[j] = d.q - q;
    fb.error_velocities[j] = d.v - v;
}
