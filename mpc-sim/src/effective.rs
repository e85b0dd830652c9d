//! A scenario as the YAML that reproduces it over the same robot: the controller parameters,
//! the controller manager's rate and the `sim:` section in effect — written into a run's
//! `scenario.yaml` when the run came from a robot's defaults rather than a file, so the
//! folder says what ran.

use crate::scenario::{Scenario, CONTROLLER_NAME};
use crate::settings::{InitialEffort, ReferenceVelocity};
use mpc_config::params::ParamValue;

/// A number as YAML (`.inf`, `-.inf`, `.nan` for the non-finite ones).
fn number(x: f64) -> String {
    match x {
        x if x == f64::INFINITY => ".inf".into(),
        x if x == f64::NEG_INFINITY => "-.inf".into(),
        x if x.is_nan() => ".nan".into(),
        x => format!("{x:?}"),
    }
}

/// A list of numbers as a YAML flow sequence.
fn numbers(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|&x| number(x)).collect();
    format!("[{}]", items.join(", "))
}

/// One parameter value as YAML.
fn value(v: &ParamValue) -> String {
    match v {
        ParamValue::Double(d) => number(*d),
        ParamValue::DoubleArray(v) => numbers(v),
        ParamValue::String(s) => format!("{s:?}"),
        ParamValue::StringArray(v) => {
            let items: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The scenario in effect, as a scenario file: the update rate, every controller parameter,
/// and `sim:`'s duration, physics rate, initial state, initial effort, reference and
/// prediction model. `sim.plant`, `sim.sensors` and `sim.task` are not written (read back
/// over the same robot, they keep its defaults). Allocates, `O(parameters)`.
pub fn effective_yaml(s: &Scenario) -> String {
    let mut out = format!(
        "controller_manager:\n  ros__parameters:\n    update_rate: {}\n\n{CONTROLLER_NAME}:\n  ros__parameters:\n",
        number(s.update_rate)
    );
    for (name, v) in s.parameters.iter() {
        out.push_str(&format!("    {name}: {}\n", value(v)));
    }
    let (sim, r, p) = (&s.sim, &s.sim.reference, &s.sim.prediction_model);
    let initial_effort = match sim.initial_effort {
        InitialEffort::Zero => "zero",
        InitialEffort::StaticHold => "static_hold",
    };
    let velocity = match r.velocity {
        ReferenceVelocity::Derivative => "derivative",
        ReferenceVelocity::Zero => "zero",
    };
    out.push_str(&format!(
        "\nsim:\n  duration: {}\n  physics_rate: {}\n  initial_state: {}\n  initial_effort: {initial_effort}\n  reference:\n    amplitude: {}\n    frequency: {}\n    offset: {}\n    velocity: {velocity}\n    preview: {}\n  prediction_model:\n    kind: {}\n    linearize_at: {}\n    affine: {}\n",
        number(sim.duration),
        number(sim.physics_rate),
        numbers(&sim.initial_state),
        numbers(&r.amplitude),
        number(r.frequency),
        numbers(&r.offset),
        r.preview,
        p.kind,
        numbers(&p.linearize_at),
        p.affine,
    ));
    out
}
