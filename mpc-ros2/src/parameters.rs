//! ROS 2 parameter services answered from the controller's [`ParameterHandle`].
//!
//! The node serves the six `rcl_interfaces` services itself (`get_parameters`,
//! `get_parameter_types`, `set_parameters`, `set_parameters_atomically`, `list_parameters`,
//! `describe_parameters` under the node's name), rather than ros2-client's built-in parameter
//! store, so that:
//!
//! - every parameter of [`PARAMETERS`] is declared with its type, its value and its
//!   **description** (`ros2 param describe`), and `read_only` says whether it can change now;
//! - a set goes through the controller's own validation ([`ParameterHandle::set`]): while
//!   the controller is configured, `Q_diag`/`R_diag`/`S_diag` are validated, the Hessian is
//!   rebuilt on the calling (DDS) thread and the change takes effect at the next cycle (the
//!   `estimator_*_noise` covariances likewise, the Kalman gain redesigned); any other
//!   parameter is refused with a reason saying it needs reconfigure. A refusal is
//!   `successful: false` with that reason, as `ros2 param set` prints it.
//!
//! Every function here that takes the [`ParameterHandle`] takes the parameter lock and
//! allocates its answer: they run on the DDS thread, never the real-time one.
//!
//! `use_sim_time` (which every ROS 2 node has) is declared too, `false` and read-only: the
//! node runs on the steady clock.
//!
//! The functions here are the service logic without DDS, so they are unit-tested directly.

use mpc_config::params::{descriptor, ParamType, ParamValue, Reload, PARAMETERS};
use mpc_controller::ParameterHandle;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersResponse, GetParameterTypesResponse, GetParametersResponse,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersResponse,
};

/// The built-in parameter every ROS 2 node has.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// `rcl_interfaces/msg/ParameterType` code of a declared type.
pub fn type_code(ty: ParamType) -> u8 {
    match ty {
        ParamType::Bool => raw::ParameterType::BOOL,
        ParamType::Integer => raw::ParameterType::INTEGER,
        ParamType::Double => raw::ParameterType::DOUBLE,
        ParamType::String => raw::ParameterType::STRING,
        ParamType::IntegerArray => raw::ParameterType::INTEGER_ARRAY,
        ParamType::DoubleArray => raw::ParameterType::DOUBLE_ARRAY,
        ParamType::StringArray => raw::ParameterType::STRING_ARRAY,
    }
}

fn empty_value() -> raw::ParameterValue {
    raw::ParameterValue {
        ptype: raw::ParameterType::NOT_SET,
        boolean_value: false,
        int_value: 0,
        double_value: 0.0,
        string_value: String::new(),
        byte_array: Vec::new(),
        bool_array: Vec::new(),
        int_array: Vec::new(),
        double_array: Vec::new(),
        string_array: Vec::new(),
    }
}

/// A controller parameter value as an `rcl_interfaces/msg/ParameterValue`.
pub fn to_wire(v: &ParamValue) -> raw::ParameterValue {
    use raw::ParameterType as T;
    let mut w = empty_value();
    match v {
        ParamValue::Bool(b) => (w.ptype, w.boolean_value) = (T::BOOL, *b),
        ParamValue::Integer(i) => (w.ptype, w.int_value) = (T::INTEGER, *i),
        ParamValue::Double(d) => (w.ptype, w.double_value) = (T::DOUBLE, *d),
        ParamValue::String(s) => (w.ptype, w.string_value) = (T::STRING, s.clone()),
        ParamValue::IntegerArray(a) => (w.ptype, w.int_array) = (T::INTEGER_ARRAY, a.clone()),
        ParamValue::DoubleArray(a) => (w.ptype, w.double_array) = (T::DOUBLE_ARRAY, a.clone()),
        ParamValue::StringArray(a) => (w.ptype, w.string_array) = (T::STRING_ARRAY, a.clone()),
    }
    w
}

/// An `rcl_interfaces/msg/ParameterValue` as a controller value; types the controller has no
/// parameter of (byte and bool arrays) and `NOT_SET` (deleting) are errors saying so.
pub fn from_wire(name: &str, w: &raw::ParameterValue) -> Result<ParamValue, String> {
    use raw::ParameterType as T;
    Ok(match w.ptype {
        T::BOOL => ParamValue::Bool(w.boolean_value),
        T::INTEGER => ParamValue::Integer(w.int_value),
        T::DOUBLE => ParamValue::Double(w.double_value),
        T::STRING => ParamValue::String(w.string_value.clone()),
        T::INTEGER_ARRAY => ParamValue::IntegerArray(w.int_array.clone()),
        T::DOUBLE_ARRAY => ParamValue::DoubleArray(w.double_array.clone()),
        T::STRING_ARRAY => ParamValue::StringArray(w.string_array.clone()),
        T::NOT_SET => {
            return Err(format!(
                "parameter `{name}`: a declared parameter cannot be deleted (value NOT_SET)"
            ))
        }
        T::BYTE_ARRAY | T::BOOL_ARRAY => {
            return Err(format!(
            "parameter `{name}`: byte and bool arrays are not a type any controller parameter has"
        ))
        }
        other => {
            return Err(format!(
                "parameter `{name}`: unknown parameter type code {other}"
            ))
        }
    })
}

fn use_sim_time_value() -> raw::ParameterValue {
    to_wire(&ParamValue::Bool(false))
}

/// `get_parameters`: the values, `NOT_SET` for unknown names (as rclcpp) and for a required
/// parameter not set yet. `O(names)` lookups.
pub fn get_parameters(handle: &ParameterHandle, names: &[String]) -> GetParametersResponse {
    GetParametersResponse {
        values: names
            .iter()
            .map(|n| {
                if n == USE_SIM_TIME {
                    return use_sim_time_value();
                }
                handle
                    .get(n)
                    .map(|v| to_wire(&v))
                    .unwrap_or_else(empty_value)
            })
            .collect(),
    }
}

/// `get_parameter_types`: the declared types, `NOT_SET` (0) for unknown names. No lock.
pub fn get_parameter_types(names: &[String]) -> GetParameterTypesResponse {
    GetParameterTypesResponse {
        values: names
            .iter()
            .map(|n| {
                if n == USE_SIM_TIME {
                    return raw::ParameterType::BOOL;
                }
                descriptor(n).map_or(raw::ParameterType::NOT_SET, |d| type_code(d.ty))
            })
            .collect(),
    }
}

fn all_names() -> impl Iterator<Item = &'static str> {
    PARAMETERS
        .iter()
        .map(|d| d.name)
        .chain(std::iter::once(USE_SIM_TIME))
}

/// `list_parameters` with rclcpp's semantics: no prefixes → every name with fewer than
/// `depth` dots (0 = any); otherwise the names equal to a prefix or below `prefix.`.
/// (The controller's names have no dots, so `prefixes` in the result is always empty.)
pub fn list_parameters(prefixes: &[String], depth: u64) -> ListParametersResponse {
    let within = |dots: usize| depth == 0 || (dots as u64) < depth;
    let names = all_names()
        .filter(|n| {
            if prefixes.is_empty() {
                return within(n.matches('.').count());
            }
            prefixes.iter().any(|p| {
                *n == p.as_str()
                    || n.strip_prefix(p.as_str())
                        .and_then(|rest| rest.strip_prefix('.'))
                        .is_some_and(|rest| within(rest.matches('.').count() + 1))
            })
        })
        .map(str::to_string)
        .collect();
    ListParametersResponse {
        result: ListParametersResult {
            names,
            prefixes: Vec::new(),
        },
    }
}

/// `describe_parameters`: type, description (with when it may change) and whether it is
/// read-only in the controller's current state; an unknown name is described as `NOT_SET`,
/// read-only, "unknown parameter". `O(names · parameters)`.
pub fn describe_parameters(
    handle: &ParameterHandle,
    names: &[String],
) -> DescribeParametersResponse {
    let infos = handle.list();
    let values = names
        .iter()
        .map(|n| {
            let mut d = raw::ParameterDescriptor {
                name: n.clone(),
                r#type: raw::ParameterType::NOT_SET,
                description: String::new(),
                additional_constraints: String::new(),
                read_only: true,
                dynamic_typing: false,
                floating_point_range: Vec::new(),
                integer_range: Vec::new(),
            };
            if n == USE_SIM_TIME {
                d.r#type = raw::ParameterType::BOOL;
                d.description =
                    "Use the /clock topic as time source. Not supported: the controller runs on the steady clock.".into();
            } else if let Some(desc) = descriptor(n) {
                d.r#type = type_code(desc.ty);
                d.description = desc.description.to_string();
                d.additional_constraints = match desc.reload {
                    Reload::Live => "Changeable while active (validated; takes effect at the next cycle).".into(),
                    Reload::Reconfigure => "Read-only once configured: needs deactivate → cleanup → set → configure → activate.".into(),
                };
                d.read_only = infos
                    .iter()
                    .find(|i| i.descriptor.name == desc.name)
                    .is_none_or(|i| i.read_only_now);
            } else {
                d.description = "unknown parameter".into();
            }
            d
        })
        .collect();
    DescribeParametersResponse { values }
}

/// One set, with the controller's rules. `Err` is the reason returned to the caller: a value
/// [`from_wire`] refuses, `use_sim_time` set to anything but `false`, or the controller's
/// refusal (an unknown name, a bad value, a parameter that cannot change now, naming it). A
/// live retune runs the solver's tuner or the Kalman design on the calling thread.
pub fn set_one(handle: &ParameterHandle, p: &raw::Parameter) -> Result<(), String> {
    if p.name == USE_SIM_TIME {
        return match from_wire(&p.name, &p.value)? {
            ParamValue::Bool(false) => Ok(()),
            _ => Err(format!(
                "parameter `{USE_SIM_TIME}` is read-only (false): this node runs on the steady clock"
            )),
        };
    }
    let value = from_wire(&p.name, &p.value)?;
    handle.set(&p.name, value)
}

fn result(r: Result<(), String>) -> raw::SetParametersResult {
    match r {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

/// `set_parameters`: each parameter on its own, one result each (as rclcpp).
pub fn set_parameters(
    handle: &ParameterHandle,
    params: &[raw::Parameter],
) -> SetParametersResponse {
    SetParametersResponse {
        results: params.iter().map(|p| result(set_one(handle, p))).collect(),
    }
}

/// `set_parameters_atomically`: all or nothing. Every parameter is checked first against the
/// rules that do not depend on the value (known name, convertible type, changeable now);
/// the values are then applied in order and, if one is refused, the ones applied before it
/// are restored (so a failed atomic set leaves the parameters as they were).
pub fn set_parameters_atomically(
    handle: &ParameterHandle,
    params: &[raw::Parameter],
) -> SetParametersAtomicallyResponse {
    let configured = handle.list().iter().any(|i| i.read_only_now);
    for p in params {
        if p.name == USE_SIM_TIME {
            continue;
        }
        let Some(d) = descriptor(&p.name) else {
            return SetParametersAtomicallyResponse {
                result: result(Err(format!("parameter `{}`: unknown parameter", p.name))),
            };
        };
        if let Err(e) = from_wire(&p.name, &p.value) {
            return SetParametersAtomicallyResponse {
                result: result(Err(e)),
            };
        }
        if configured && d.reload != Reload::Live {
            // Let the controller phrase the refusal (it names the steps to take).
            if let Err(e) = set_one(handle, p) {
                return SetParametersAtomicallyResponse {
                    result: result(Err(e)),
                };
            }
        }
    }
    let mut applied: Vec<(String, Option<ParamValue>)> = Vec::new();
    for p in params {
        let before = handle.get(&p.name);
        if let Err(e) = set_one(handle, p) {
            for (name, old) in applied.into_iter().rev() {
                if let Some(old) = old {
                    // Restoring a value that was in force is accepted by construction.
                    let _ = handle.set(&name, old);
                }
            }
            return SetParametersAtomicallyResponse {
                result: result(Err(e)),
            };
        }
        applied.push((p.name.clone(), before));
    }
    SetParametersAtomicallyResponse {
        result: result(Ok(())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_controller::MpcController;

    fn wire_param(name: &str, v: ParamValue) -> raw::Parameter {
        raw::Parameter {
            name: name.into(),
            value: to_wire(&v),
        }
    }

    #[test]
    fn values_round_trip_through_the_wire_type() {
        for v in [
            ParamValue::Bool(true),
            ParamValue::Integer(-3),
            ParamValue::Double(0.25),
            ParamValue::String("condensed".into()),
            ParamValue::IntegerArray(vec![1, 3]),
            ParamValue::DoubleArray(vec![100.0, 1.0]),
            ParamValue::StringArray(vec!["joint1".into()]),
        ] {
            let w = to_wire(&v);
            assert_eq!(w.ptype, type_code(v.param_type()));
            assert_eq!(from_wire("p", &w).unwrap(), v);
        }
        let mut w = to_wire(&ParamValue::Bool(true));
        w.ptype = raw::ParameterType::BYTE_ARRAY;
        assert!(from_wire("p", &w)
            .unwrap_err()
            .contains("byte and bool arrays"));
        w.ptype = raw::ParameterType::NOT_SET;
        assert!(from_wire("p", &w)
            .unwrap_err()
            .contains("cannot be deleted"));
    }

    #[test]
    fn every_declared_parameter_is_listed_typed_and_described() {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        let h = c.parameter_handle();
        let names = list_parameters(&[], 0).result.names;
        assert_eq!(names.len(), PARAMETERS.len() + 1);
        let types = get_parameter_types(&names).values;
        let described = describe_parameters(&h, &names).values;
        for (i, d) in PARAMETERS.iter().enumerate() {
            assert_eq!(names[i], d.name);
            assert_eq!(types[i], type_code(d.ty));
            assert_eq!(described[i].description, d.description);
            assert!(
                !described[i].read_only,
                "unconfigured: everything is settable"
            );
        }
        assert_eq!(get_parameter_types(&["nope".into()]).values, [0]);
        let got = get_parameters(&h, &["dt".into(), "nope".into()]).values;
        assert_eq!(got[0].ptype, raw::ParameterType::DOUBLE);
        assert_eq!(got[0].double_value, 0.01);
        assert_eq!(got[1].ptype, raw::ParameterType::NOT_SET);
        assert_eq!(list_parameters(&["dt".into()], 0).result.names, ["dt"]);
        assert!(list_parameters(&["d".into()], 0).result.names.is_empty());
    }

    #[test]
    fn sets_go_through_the_controller_rules() {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        let h = c.parameter_handle();
        // Integers where numbers are expected (what `ros2 param set ... "[1, 2]"` sends).
        let r = set_parameters(
            &h,
            &[
                wire_param("Q_diag", ParamValue::IntegerArray(vec![1, 2])),
                wire_param("dt", ParamValue::String("fast".into())),
                wire_param("no_such", ParamValue::Bool(true)),
                wire_param(USE_SIM_TIME, ParamValue::Bool(true)),
            ],
        );
        assert!(r.results[0].successful, "{}", r.results[0].reason);
        assert_eq!(
            h.get("Q_diag"),
            Some(ParamValue::DoubleArray(vec![1.0, 2.0]))
        );
        assert!(!r.results[1].successful && r.results[1].reason.contains("dt"));
        assert!(!r.results[2].successful && r.results[2].reason.contains("unknown"));
        assert!(!r.results[3].successful && r.results[3].reason.contains("read-only"));

        // Atomic: the second is refused, so the first is rolled back.
        let r = set_parameters_atomically(
            &h,
            &[
                wire_param("prediction_horizon", ParamValue::Integer(7)),
                wire_param("dt", ParamValue::String("fast".into())),
            ],
        );
        assert!(!r.result.successful);
        assert_eq!(h.get("prediction_horizon"), Some(ParamValue::Integer(20)));
    }
}
