//! `~/joint_trajectory` (`trajectory_msgs/JointTrajectory`, as joint_trajectory_controller
//! subscribes it): a message becomes the controller's [`JointTrajectory`], its header stamp
//! the start time on the control loop's clock.
//!
//! The loop's `update()` time counts from the loop's start; a stamp is wall-clock (ROS) time.
//! A stamp of zero means "now" (unchanged); any other stamp `s` becomes `s − origin`, `origin`
//! the wall-clock time of the loop's time zero
//! ([`ControlLoop::clock_origin`](crate::rt::ControlLoop::clock_origin)); a stamp before the
//! origin becomes the earliest non-zero time (a trajectory in the past, refused when it has
//! ended). Efforts are refused: the MPC computes the effort.

use mpc_controller::trajectory::{JointTrajectory, TrajectoryPoint};
use mpc_msgs::JointTrajectory as JointTrajectoryMsg;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Converts a message; `Err` names the field (the controller validates the rest): a
/// `points[i].time_from_start` that is negative or not normalised, a non-empty
/// `points[i].effort`, a `header.stamp` before 1970. Copies the points (allocates),
/// `O(points · joints)`.
pub fn trajectory_from_message(
    m: &JointTrajectoryMsg,
    origin: SystemTime,
) -> Result<JointTrajectory, String> {
    let mut points = Vec::with_capacity(m.points.len());
    for (i, p) in m.points.iter().enumerate() {
        let ns = p.time_from_start.as_nanos();
        if ns < 0 || p.time_from_start.nanosec >= 1_000_000_000 {
            return Err(format!(
                "trajectory rejected: points[{i}].time_from_start ({} s {} ns) is negative or not normalised",
                p.time_from_start.sec, p.time_from_start.nanosec
            ));
        }
        if !p.effort.is_empty() {
            return Err(format!(
                "trajectory rejected: points[{i}].effort has {} values; efforts are not taken (the MPC computes the effort), leave it empty",
                p.effort.len()
            ));
        }
        points.push(TrajectoryPoint {
            positions: p.positions.clone(),
            velocities: p.velocities.clone(),
            accelerations: p.accelerations.clone(),
            time_from_start: Duration::from_nanos(ns as u64),
        });
    }
    Ok(JointTrajectory {
        joint_names: m.joint_names.clone(),
        points,
        start_time: start_time(m.header.stamp.as_nanos(), origin)?,
    })
}

/// The stamp on the loop's clock (zero stays zero: now).
fn start_time(stamp_ns: i64, origin: SystemTime) -> Result<Duration, String> {
    if stamp_ns == 0 {
        return Ok(Duration::ZERO);
    }
    if stamp_ns < 0 {
        return Err(format!(
            "trajectory rejected: header.stamp ({stamp_ns} ns) is before 1970"
        ));
    }
    let stamp = UNIX_EPOCH + Duration::from_nanos(stamp_ns as u64);
    Ok(stamp
        .duration_since(origin)
        .unwrap_or(Duration::ZERO)
        .max(Duration::from_nanos(1)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_msgs::{Duration as RosDuration, Header, JointTrajectoryPoint, Time};

    fn message(stamp: Time, tfs: RosDuration) -> JointTrajectoryMsg {
        JointTrajectoryMsg {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            joint_names: vec!["joint1".into()],
            points: vec![JointTrajectoryPoint {
                positions: vec![1.0],
                velocities: vec![0.0],
                time_from_start: tfs,
                ..Default::default()
            }],
        }
    }

    #[test]
    fn stamps_map_onto_the_loops_clock() {
        let origin = UNIX_EPOCH + Duration::from_secs(1000);
        let tfs = RosDuration {
            sec: 1,
            nanosec: 500_000_000,
        };
        let now = trajectory_from_message(&message(Time::default(), tfs), origin).unwrap();
        assert_eq!(now.start_time, Duration::ZERO);
        assert_eq!(now.points[0].time_from_start, Duration::from_millis(1500));
        assert_eq!(now.points[0].positions, [1.0]);
        let later = Time {
            sec: 1002,
            nanosec: 250_000_000,
        };
        let t = trajectory_from_message(&message(later, tfs), origin).unwrap();
        assert_eq!(t.start_time, Duration::from_millis(2250));
        let before = Time { sec: 5, nanosec: 0 };
        let t = trajectory_from_message(&message(before, tfs), origin).unwrap();
        assert_eq!(
            t.start_time,
            Duration::from_nanos(1),
            "in the past, not 'now'"
        );
    }

    #[test]
    fn negative_times_and_efforts_are_refused_naming_the_field() {
        let origin = UNIX_EPOCH;
        let negative = RosDuration {
            sec: -1,
            nanosec: 0,
        };
        let e = trajectory_from_message(&message(Time::default(), negative), origin).unwrap_err();
        assert!(e.contains("points[0].time_from_start"), "{e}");
        let mut m = message(Time::default(), RosDuration::default());
        m.points[0].effort = vec![1.0];
        let e = trajectory_from_message(&m, origin).unwrap_err();
        assert!(e.contains("points[0].effort"), "{e}");
    }
}
