//! From a `sensor_msgs/JointState` to the controller's state vector.
//!
//! `joint_state_broadcaster` publishes every joint of the robot, in an order of its own, and
//! may include joints the controller does not use. [`JointStateMap`] picks the controller's
//! joints by name and writes the state in the model's order
//! `[q₁, q̇₁, q₂, q̇₂, …]` (the order of
//! [`InterfaceConfiguration::states`](mpc_controller::InterfaceConfiguration::states)).
//!
//! A message is refused as a whole, with a reason naming the joint and the field, when a
//! controlled joint is missing or named twice, when `position` or `velocity` is not one value
//! per name, or when a value the controller needs is NaN or infinite. `effort` is never
//! read.

use thiserror::Error;

/// Why a joint state message was not used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum JointStateError {
    /// A controlled joint is not in `name`.
    #[error("joint state dropped: joint `{joint}` is not in the message (it has {present:?})")]
    MissingJoint {
        /// The missing joint.
        joint: String,
        /// The names the message has.
        present: Vec<String>,
    },
    /// `position` or `velocity` does not have one value per name.
    #[error(
        "joint state dropped: `{field}` has {got} values for {names} names (one per name expected)"
    )]
    Length {
        /// `position` or `velocity`.
        field: &'static str,
        /// Values given.
        got: usize,
        /// Names given.
        names: usize,
    },
    /// A position or velocity of a controlled joint is not finite.
    #[error("joint state dropped: `{field}` of joint `{joint}` is not finite ({value})")]
    NonFinite {
        /// The joint.
        joint: String,
        /// `position` or `velocity`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A name appears twice, so the value to use is ambiguous.
    #[error("joint state dropped: joint `{joint}` appears more than once")]
    Duplicate {
        /// The joint.
        joint: String,
    },
}

/// Picks the controller's joints out of joint state messages, by name.
#[derive(Debug, Clone)]
pub struct JointStateMap {
    joints: Vec<String>,
}

impl JointStateMap {
    /// For the controller's joints, in model order. Allocates the names.
    pub fn new(joints: &[String]) -> Self {
        Self {
            joints: joints.to_vec(),
        }
    }

    /// The controlled joints, in model order.
    pub fn joints(&self) -> &[String] {
        &self.joints
    }

    /// Size of the state vector written by [`extract`](Self::extract) (2 per joint).
    pub fn state_len(&self) -> usize {
        2 * self.joints.len()
    }

    /// Writes `[q₁, q̇₁, q₂, q̇₂, …]` into `state` (length [`state_len`](Self::state_len)).
    /// Refuses ([`JointStateError`], naming the joint or field) lengths that do not match
    /// `names`, then a missing or repeated joint and a non-finite value; on `Err`, `state` may
    /// be partly written and must not be used. `O(joints · names)`; allocates only an
    /// error. A `state` shorter than `state_len` may panic (in debug builds, a `state` of any
    /// other length panics).
    pub fn extract(
        &self,
        names: &[String],
        position: &[f64],
        velocity: &[f64],
        state: &mut [f64],
    ) -> Result<(), JointStateError> {
        debug_assert_eq!(state.len(), self.state_len());
        for (field, values) in [("position", position), ("velocity", velocity)] {
            if values.len() != names.len() {
                return Err(JointStateError::Length {
                    field,
                    got: values.len(),
                    names: names.len(),
                });
            }
        }
        for (j, joint) in self.joints.iter().enumerate() {
            // A scan per joint: a handful of names, and a duplicate must be caught every time.
            let mut found = names.iter().enumerate().filter(|(_, n)| *n == joint);
            let Some((k, _)) = found.next() else {
                return Err(JointStateError::MissingJoint {
                    joint: joint.clone(),
                    present: names.to_vec(),
                });
            };
            if found.next().is_some() {
                return Err(JointStateError::Duplicate {
                    joint: joint.clone(),
                });
            }
            for (field, value, slot) in [
                ("position", position[k], 2 * j),
                ("velocity", velocity[k], 2 * j + 1),
            ] {
                if !value.is_finite() {
                    return Err(JointStateError::NonFinite {
                        joint: joint.clone(),
                        field,
                        value,
                    });
                }
                state[slot] = value;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn picks_joints_by_name_in_any_order() {
        let m = JointStateMap::new(&s(&["joint1", "joint2"]));
        let mut x = [0.0; 4];
        m.extract(
            &s(&["joint2", "extra", "joint1"]),
            &[2.0, 9.0, 1.0],
            &[-2.0, 9.0, -1.0],
            &mut x,
        )
        .unwrap();
        assert_eq!(x, [1.0, -1.0, 2.0, -2.0]);
        // The order may change between messages.
        m.extract(&s(&["joint1", "joint2"]), &[3.0, 4.0], &[0.3, 0.4], &mut x)
            .unwrap();
        assert_eq!(x, [3.0, 0.3, 4.0, 0.4]);
    }

    #[test]
    fn refusals_name_the_joint_and_field() {
        let m = JointStateMap::new(&s(&["joint1", "joint2"]));
        let mut x = [0.0; 4];
        let e = m
            .extract(&s(&["joint1"]), &[0.0], &[0.0], &mut x)
            .unwrap_err();
        assert!(matches!(&e, JointStateError::MissingJoint { joint, .. } if joint == "joint2"));
        assert!(e.to_string().contains("joint2"));
        let e = m
            .extract(&s(&["joint1", "joint2"]), &[0.0, 0.0], &[], &mut x)
            .unwrap_err();
        assert_eq!(
            e,
            JointStateError::Length {
                field: "velocity",
                got: 0,
                names: 2
            }
        );
        let e = m
            .extract(
                &s(&["joint1", "joint2"]),
                &[0.0, f64::NAN],
                &[0.0, 0.0],
                &mut x,
            )
            .unwrap_err();
        assert!(
            matches!(e, JointStateError::NonFinite { ref joint, field: "position", .. } if joint == "joint2")
        );
        let e = m
            .extract(
                &s(&["joint1", "joint1", "joint2"]),
                &[0.0; 3],
                &[0.0; 3],
                &mut x,
            )
            .unwrap_err();
        assert!(matches!(e, JointStateError::Duplicate { .. }));
    }
}
