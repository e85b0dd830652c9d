//! The joint-trajectory settings (`trajectory_max_points`, `allow_partial_joints_goal`,
//! `interpolation_method`, `interpolate_from_desired_state`), named as
//! joint_trajectory_controller names them where it has the same setting.

use crate::params::Parameters;
use mpc_traits::error::ConfigError;

/// How a trajectory is sampled between its points (joint_trajectory_controller's
/// `interpolation_method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryInterpolation {
    /// `none`: the next point's values from the moment the previous point is passed (a step
    /// per point; before the first point, the state at the trajectory's start).
    None,
    /// `splines`: per segment, the polynomial of the derivatives both ends give — linear with
    /// positions only, cubic with velocities, quintic with accelerations.
    Splines,
}

impl TrajectoryInterpolation {
    /// Parses `splines | none`; anything else is an error naming `interpolation_method`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "splines" => Ok(Self::Splines),
            "none" => Ok(Self::None),
            other => Err(ConfigError::new(
                "interpolation_method",
                format!("unknown interpolation method `{other}`; expected splines or none"),
            )),
        }
    }

    /// The parameter's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Splines => "splines",
        }
    }
}

/// The validated trajectory settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrajectoryConfig {
    /// Points a trajectory may have (the preallocated capacity); 0 = trajectories refused.
    pub max_points: usize,
    /// A trajectory may name a subset of the joints; the others hold their reference.
    pub allow_partial_joints_goal: bool,
    /// Sampling between the points.
    pub interpolation: TrajectoryInterpolation,
    /// The segment before the first point starts from the reference in force (the desired
    /// state) instead of the measured state.
    pub interpolate_from_desired_state: bool,
}

/// The largest `trajectory_max_points` accepted (the buffers are allocated at configure).
pub const MAX_TRAJECTORY_POINTS: i64 = 1_000_000;

impl TrajectoryConfig {
    /// Reads the four parameters; refuses a capacity outside `0..=1_000_000`, an unknown
    /// interpolation method and an unset or mistyped parameter, naming the parameter.
    pub fn from_parameters(p: &Parameters) -> Result<Self, ConfigError> {
        let max_points = p.integer("trajectory_max_points")?;
        if !(0..=MAX_TRAJECTORY_POINTS).contains(&max_points) {
            return Err(ConfigError::new(
                "trajectory_max_points",
                format!(
                    "must be in 0..={MAX_TRAJECTORY_POINTS} (0 = no trajectories), got {max_points}"
                ),
            ));
        }
        Ok(Self {
            max_points: max_points as usize,
            allow_partial_joints_goal: p.boolean("allow_partial_joints_goal")?,
            interpolation: TrajectoryInterpolation::parse(p.string("interpolation_method")?)?,
            interpolate_from_desired_state: p.boolean("interpolate_from_desired_state")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;

    #[test]
    fn defaults_and_refusals_name_the_parameter() {
        let mut p = Parameters::with_defaults();
        let c = TrajectoryConfig::from_parameters(&p).unwrap();
        assert_eq!(c.max_points, 256);
        assert_eq!(c.interpolation, TrajectoryInterpolation::Splines);
        assert!(!c.allow_partial_joints_goal && !c.interpolate_from_desired_state);
        p.set("interpolation_method", ParamValue::String("cubic".into()))
            .unwrap();
        let e = TrajectoryConfig::from_parameters(&p).unwrap_err();
        assert_eq!(e.field, "interpolation_method");
        p.set("interpolation_method", ParamValue::String("none".into()))
            .unwrap();
        p.set("trajectory_max_points", ParamValue::Integer(-1))
            .unwrap();
        let e = TrajectoryConfig::from_parameters(&p).unwrap_err();
        assert_eq!(e.field, "trajectory_max_points");
    }
}
