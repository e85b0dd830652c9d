//! What a controller's parameters ask of a model supplied in code (a URDF's, say): the joint
//! names, the step and whether the model is re-linearised every cycle — read here once, so
//! that every front end that builds a model for the controller (the C ABI, the Python package)
//! reads them by one rule.

use crate::MpcController;
use mpc_config::config::PredictionModel;
use mpc_config::params::ParamValue;

/// The model-shaping parameters of a controller ([`MpcController::model_request`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRequest {
    /// `joints`, in order (empty when unset).
    pub joints: Vec<String>,
    /// `dt`, seconds; `None` when unset.
    pub dt: Option<f64>,
    /// Whether `prediction_model` is `at_state` or `along_plan`: the controller then wants a
    /// linearizer beside the fixed model. An unknown name is not time-varying here;
    /// `on_configure` refuses it, naming the parameter.
    pub time_varying: bool,
}

impl MpcController {
    /// The parameters a model supplied in code must match: `joints`, `dt` and whether
    /// `prediction_model` is time-varying. Refuses nothing (see [`ModelRequest`] for unset
    /// values); copies the joint names.
    pub fn model_request(&self) -> ModelRequest {
        let joints = match self.get_parameter("joints") {
            Some(ParamValue::StringArray(j)) => j,
            _ => Vec::new(),
        };
        let dt = match self.get_parameter("dt") {
            Some(ParamValue::Double(dt)) => Some(dt),
            _ => None,
        };
        let time_varying = match self.get_parameter("prediction_model") {
            Some(ParamValue::String(kind)) => {
                PredictionModel::parse(&kind).is_ok_and(PredictionModel::is_time_varying)
            }
            _ => false,
        };
        ModelRequest {
            joints,
            dt,
            time_varying,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_joints_dt_and_the_prediction_model() {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        c.set_parameter(
            "joints",
            ParamValue::StringArray(vec!["a".into(), "b".into()]),
        )
        .unwrap();
        c.set_parameter("prediction_model", ParamValue::String("along_plan".into()))
            .unwrap();
        let r = c.model_request();
        assert_eq!(r.joints, ["a", "b"]);
        assert!(r.time_varying);
        assert!(r.dt.is_some_and(|dt| dt > 0.0));
        c.set_parameter("prediction_model", ParamValue::String("fixed".into()))
            .unwrap();
        assert!(!c.model_request().time_varying);
    }
}
