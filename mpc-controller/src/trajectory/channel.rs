//! The non-real-time end: [`TrajectoryHandle`] validates a trajectory into a preallocated
//! slot of a wait-free triple buffer, and reads the real-time side's feedback back.

use super::message::{JointTrajectory, TrajectoryError, TrajectoryTolerances};
use super::points::Points;
use super::{TrajectoryFeedback, TrajectoryId};
use crate::shared::lock;
use mpc_config::trajectory::TrajectoryConfig;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use triple_buffer::{Input, Output};

/// What a slot carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SlotKind {
    /// Nothing written yet.
    Empty,
    /// A trajectory.
    Trajectory,
    /// Cancel: hold where the arm is.
    Hold,
}

/// One slot of the triple buffer (all of it preallocated at configure).
#[derive(Debug, Clone)]
pub(crate) struct TrajectorySlot {
    pub(crate) seq: u64,
    pub(crate) kind: SlotKind,
    pub(crate) points: Points,
}

/// Written by the real-time side every cycle (plain atomics: no lock), read by the writer for
/// its checks.
#[derive(Debug)]
pub(crate) struct TrajectoryClock {
    /// The last cycle's `time` (f64 seconds as bits; NaN before the first cycle).
    rt_time: AtomicU64,
    /// The sequence number of the last slot the real-time side took.
    picked: AtomicU64,
    /// The start of the trajectory waiting for its start time (f64 bits; NaN none).
    queued_start: AtomicU64,
}

impl TrajectoryClock {
    fn new() -> Self {
        Self {
            rt_time: AtomicU64::new(f64::NAN.to_bits()),
            picked: AtomicU64::new(0),
            queued_start: AtomicU64::new(f64::NAN.to_bits()),
        }
    }
    pub(crate) fn set_time(&self, t: f64) {
        self.rt_time.store(t.to_bits(), Ordering::Release);
    }
    pub(crate) fn set_picked(&self, seq: u64) {
        self.picked.store(seq, Ordering::Release);
    }
    pub(crate) fn set_queued_start(&self, start: Option<f64>) {
        let bits = start.unwrap_or(f64::NAN).to_bits();
        self.queued_start.store(bits, Ordering::Release);
    }
    fn time(&self) -> Option<f64> {
        let t = f64::from_bits(self.rt_time.load(Ordering::Acquire));
        t.is_finite().then_some(t)
    }
    fn queued_start(&self) -> Option<f64> {
        let t = f64::from_bits(self.queued_start.load(Ordering::Acquire));
        t.is_finite().then_some(t)
    }
}

/// The writer's end, installed at configure, removed at cleanup.
pub(crate) struct TrajectorySession {
    joints: Vec<String>,
    settings: TrajectoryConfig,
    /// Why this configuration takes no trajectories (then there are no buffers).
    unavailable: Option<&'static str>,
    input: Option<Input<TrajectorySlot>>,
    feedback: Option<Output<TrajectoryFeedback>>,
    clock: Arc<TrajectoryClock>,
    /// Shared with the reference writer: the newer of a reference and a trajectory wins.
    sequence: Arc<AtomicU64>,
    /// The last trajectory written: its sequence number and start (`None` = now).
    last: Option<(u64, Option<f64>)>,
}

pub(crate) type TrajectoryShared = Arc<Mutex<Option<TrajectorySession>>>;

/// The real-time side's ends.
pub(crate) struct TrajectoryRtEnds {
    pub(crate) slots: Output<TrajectorySlot>,
    pub(crate) feedback: Input<TrajectoryFeedback>,
    pub(crate) clock: Arc<TrajectoryClock>,
}

/// Creates the buffers for `joints` and `settings.max_points` points; `unavailable` (a
/// configuration that takes no trajectories) creates none.
pub(crate) fn channel(
    joints: &[String],
    settings: TrajectoryConfig,
    unavailable: Option<&'static str>,
    sequence: Arc<AtomicU64>,
) -> (TrajectorySession, Option<TrajectoryRtEnds>) {
    let clock = Arc::new(TrajectoryClock::new());
    let mut session = TrajectorySession {
        joints: joints.to_vec(),
        settings,
        unavailable,
        input: None,
        feedback: None,
        clock: clock.clone(),
        sequence,
        last: None,
    };
    if unavailable.is_some() {
        return (session, None);
    }
    let n = joints.len();
    let slot = TrajectorySlot {
        seq: 0,
        kind: SlotKind::Empty,
        points: Points::new(n, settings.max_points),
    };
    let (input, slots) = triple_buffer::triple_buffer(&slot);
    let (feedback_in, feedback_out) = triple_buffer::triple_buffer(&TrajectoryFeedback::new(n));
    session.input = Some(input);
    session.feedback = Some(feedback_out);
    let ends = TrajectoryRtEnds {
        slots,
        feedback: feedback_in,
        clock,
    };
    (session, Some(ends))
}

impl TrajectorySession {
    fn input(&mut self) -> Result<&mut Input<TrajectorySlot>, TrajectoryError> {
        if let Some(reason) = self.unavailable {
            return Err(TrajectoryError::Unavailable { reason });
        }
        self.input.as_mut().ok_or(TrajectoryError::Unavailable {
            reason: "no trajectory buffers",
        })
    }

    /// Refuses what the real-time side could not honour: a past trajectory, one that would
    /// drop an unread predecessor, a second waiting one.
    fn check_timing(
        &self,
        msg: &JointTrajectory,
        start: Option<f64>,
    ) -> Result<(), TrajectoryError> {
        let Some(start) = start else {
            return Ok(());
        };
        let end = start
            + msg
                .points
                .last()
                .map_or(0.0, |p| p.time_from_start.as_secs_f64());
        if let Some(now) = self.clock.time() {
            if end < now {
                return Err(TrajectoryError::EndsInThePast {
                    start: msg.start_time,
                    end: Duration::from_secs_f64(end),
                    now: Duration::from_secs_f64(now),
                });
            }
        }
        if let Some((seq, previous)) = self.last {
            let unread = self.clock.picked.load(Ordering::Acquire) < seq;
            if unread && previous.is_none_or(|p| start > p) {
                return Err(TrajectoryError::Busy);
            }
        }
        let waiting = self
            .clock
            .queued_start()
            .filter(|&q| self.clock.time().is_none_or(|now| q > now));
        if let Some(queued) = waiting {
            if start > queued {
                return Err(TrajectoryError::QueueFull {
                    queued: Duration::from_secs_f64(queued),
                    start: msg.start_time,
                });
            }
        }
        Ok(())
    }

    fn write(
        &mut self,
        msg: &JointTrajectory,
        tolerances: &TrajectoryTolerances,
    ) -> Result<TrajectoryId, TrajectoryError> {
        self.input()?;
        let start = msg.start_time.as_secs_f64();
        let start = (start > 0.0).then_some(start);
        self.check_timing(msg, start)?;
        let (joints, settings) = (&self.joints, &self.settings);
        let input = self.input.as_mut().expect("checked by input()");
        let slot = input.input_buffer_mut();
        slot.points.load(msg, tolerances, joints, settings)?;
        let seq = self.sequence.fetch_add(1, Ordering::AcqRel) + 1;
        slot.seq = seq;
        slot.kind = SlotKind::Trajectory;
        input.publish();
        self.last = Some((seq, start));
        Ok(TrajectoryId(seq))
    }

    fn cancel(&mut self) -> Result<(), TrajectoryError> {
        self.input()?;
        let seq = self.sequence.fetch_add(1, Ordering::AcqRel) + 1;
        let input = self.input()?;
        let slot = input.input_buffer_mut();
        slot.seq = seq;
        slot.kind = SlotKind::Hold;
        input.publish();
        self.last = Some((seq, None));
        Ok(())
    }
}

/// The non-real-time end of the trajectory channel (for an action server, a topic callback,
/// a planner in the same process). Cheap to clone; clones share one buffer (serialised by a
/// lock the real-time thread never takes). Valid for the controller's whole life: it always
/// writes to the current configuration's buffers; refused while not configured.
#[derive(Clone)]
pub struct TrajectoryHandle {
    shared: TrajectoryShared,
}

impl std::fmt::Debug for TrajectoryHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrajectoryHandle").finish_non_exhaustive()
    }
}

impl TrajectoryHandle {
    pub(crate) fn new(shared: TrajectoryShared) -> Self {
        Self { shared }
    }

    /// Validates `trajectory` and hands it to the real-time side; it replaces what is in
    /// force from its start time (see the [module docs](super)). Returns its id, which the
    /// [`feedback`](Self::feedback) names. No tolerances (it ends `Succeeded` at its last
    /// point's time).
    ///
    /// Refused, what is in force staying: [`TrajectoryError::NotConfigured`],
    /// [`Unavailable`](TrajectoryError::Unavailable); a start time whose trajectory ends
    /// before the last cycle's time ([`EndsInThePast`](TrajectoryError::EndsInThePast)), one
    /// that cannot wait ([`Busy`](TrajectoryError::Busy),
    /// [`QueueFull`](TrajectoryError::QueueFull)); then a shape the [module docs](super)
    /// exclude, the error naming the joint name, or the point and the field.
    ///
    /// Copies into preallocated storage: allocates only for an error's message and the joint
    /// map (one small vector). `O(points·joints + joints²)`; takes the handle's lock (shared
    /// with its clones and the lifecycle calls, never with `update()`).
    pub fn set_trajectory(
        &self,
        trajectory: &JointTrajectory,
    ) -> Result<TrajectoryId, TrajectoryError> {
        self.set_trajectory_with_tolerances(trajectory, &TrajectoryTolerances::default())
    }

    /// [`set_trajectory`](Self::set_trajectory) with path and goal tolerances, as a
    /// `FollowJointTrajectory` goal carries them (refused: a negative value other than −1,
    /// a non-finite one, an unknown joint name, each naming the field:
    /// [`TrajectoryError::InvalidTolerance`]). Costs as `set_trajectory`, plus
    /// `O(tolerances·joints)`.
    pub fn set_trajectory_with_tolerances(
        &self,
        trajectory: &JointTrajectory,
        tolerances: &TrajectoryTolerances,
    ) -> Result<TrajectoryId, TrajectoryError> {
        let mut guard = lock(&self.shared);
        let session = guard.as_mut().ok_or(TrajectoryError::NotConfigured)?;
        session.write(trajectory, tolerances)
    }

    /// Stops the trajectory in force (and a waiting one): the controller holds the measured
    /// positions of the cycle that takes the cancel, at rest, and the MPC brings the arm
    /// there within its limits. The trajectory's outcome becomes `Cancelled`. Refused with
    /// [`TrajectoryError::NotConfigured`] or [`Unavailable`](TrajectoryError::Unavailable).
    /// No allocation; takes the handle's lock.
    pub fn cancel(&self) -> Result<(), TrajectoryError> {
        let mut guard = lock(&self.shared);
        let session = guard.as_mut().ok_or(TrajectoryError::NotConfigured)?;
        session.cancel()
    }

    /// The controller's joints, in the order of the feedback's values (`None`: not
    /// configured). Takes the handle's lock; allocates the copy.
    pub fn joints(&self) -> Option<Vec<String>> {
        lock(&self.shared).as_ref().map(|s| s.joints.clone())
    }

    /// Calls `f` with the latest feedback of the real-time side (desired, actual, error per
    /// joint, outcomes), never waiting for `update()`; `None` when not configured or
    /// trajectories are unavailable. `f` runs under the handle's lock. Allocates nothing
    /// itself.
    pub fn with_feedback<R>(&self, f: impl FnOnce(&TrajectoryFeedback) -> R) -> Option<R> {
        let mut guard = lock(&self.shared);
        let out = guard.as_mut()?.feedback.as_mut()?;
        out.update();
        Some(f(out.output_buffer()))
    }

    /// A copy of the latest feedback (allocates the copy).
    pub fn feedback(&self) -> Option<TrajectoryFeedback> {
        self.with_feedback(|f| f.clone())
    }
}
