//! Reference tables generated from the single sources of truth ([`PARAMETERS`] and
//! [`DiagnosticsLayout`]), for `docs/`.

use mpc_config::params::{ParamType, Reload, PARAMETERS};
use mpc_diagnostics::DiagnosticsLayout;

fn type_name(t: ParamType) -> &'static str {
    match t {
        ParamType::Bool => "bool",
        ParamType::Integer => "int64",
        ParamType::Double => "double",
        ParamType::String => "string",
        ParamType::IntegerArray => "int64[]",
        ParamType::DoubleArray => "double[]",
        ParamType::StringArray => "string[]",
    }
}

/// Escapes `|` so a description cannot break a Markdown table row.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The parameter reference as a Markdown table: name, type, default, when it may change, and
/// its description, in declaration order, followed by a note on *live* and *reconfigure*.
/// Allocates the string, `O(parameters)`.
///
/// ```
/// let md = mpc_controller::parameter_reference_markdown();
/// assert!(md.contains("| `Q_diag` | double[] | required | live |"));
/// ```
pub fn parameter_reference_markdown() -> String {
    let mut s = String::from(
        "| parameter | type | default | changes | description |\n|---|---|---|---|---|\n",
    );
    for d in PARAMETERS {
        let default = d
            .default
            .map_or_else(|| "required".to_string(), |t| format!("`{}`", cell(t)));
        let reload = match d.reload {
            Reload::Live => "live",
            Reload::Reconfigure => "reconfigure",
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            d.name,
            type_name(d.ty),
            default,
            reload,
            cell(d.description)
        ));
    }
    s.push_str(
        "\n*live*: may be set while the controller is active (`ros2 param set`); validated \
         and prepared off the real-time thread (the weights: the cached Hessian and a DARE \
         terminal weight rebuilt; the estimator's noise covariances: its gain designed \
         again), in force from the next cycle. *reconfigure*: refused while configured; set \
         it, then deactivate → cleanup → configure → activate.\n",
    );
    s
}

/// The diagnostics table for a model with `nx` states and `nu` inputs: every index with its
/// field name and meaning (unit included), for the layout without the estimator's block.
/// Allocates the string, `O(nx + nu)` rows.
///
/// ```
/// let md = mpc_controller::diagnostics_reference_markdown(4, 2);
/// assert!(md.contains("| 31 | `active_slacks` |"));
/// ```
pub fn diagnostics_reference_markdown(nx: usize, nu: usize) -> String {
    let l = DiagnosticsLayout::new(nx, nu);
    let mut s = format!(
        "Diagnostics for nx = {nx}, nu = {nu}: {} values.\n\n| index | field | meaning |\n|---|---|---|\n",
        l.len()
    );
    for i in 0..l.len() {
        let name = l.field_name(i).unwrap_or_default();
        s.push_str(&format!("| {i} | `{name}` | {} |\n", meaning(&name)));
    }
    s
}

fn meaning(name: &str) -> &'static str {
    let base = name.split('[').next().unwrap_or(name);
    match base {
        "nx" => "number of states",
        "nu" => "number of inputs",
        "solve_time_us" => "backend solve time, µs",
        "iterations" => "solver iterations",
        "solved" => "1 = optimal, else 0",
        "state" => "measured state",
        "reference" => "reference of the first horizon step",
        "tracking_error" => "reference − state",
        "control" => "command written this cycle",
        "objective" => "full MPC cost of the solve (−1 when the solver gave none)",
        "setup_time_us" => "QP refresh (linear term, bounds, warm start) before the solve, µs",
        "cycle_time_us" => "whole update() compute time, µs",
        "native_status" => "backend's own status code",
        "primal_residual" => "primal residual (−1 when not available)",
        "dual_residual" => "dual residual (−1 when not available)",
        "approximate" => "1 = non-optimal solution used (early stop, residuals under thresholds)",
        "hold" => "1 = fallback command applied (plan step or hold)",
        "cycle_index" => "cycles since activation, from 0",
        "deadline_missed" => "1 = compute time exceeded the expected period",
        "max_slack" => "largest soft-constraint slack of the applied solution",
        "slack_l1" => "sum of slacks of the applied solution",
        "active_slacks" => "slacks > 1e-6",
        "feedback_time_us" => "from the start of update() to the command written (state-to-command latency), µs",
        "preparation_time_us" => "after the command: the next cycle's model (prediction_model along_plan), µs; 0 otherwise",
        _ => "",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_and_every_index_is_documented() {
        let p = parameter_reference_markdown();
        for d in PARAMETERS {
            assert!(p.contains(&format!("| `{}` |", d.name)), "{}", d.name);
        }
        let d = diagnostics_reference_markdown(3, 1);
        let l = DiagnosticsLayout::new(3, 1);
        for i in 0..l.len() {
            let name = l.field_name(i).unwrap();
            assert!(!meaning(&name).is_empty(), "no meaning for {name}");
            assert!(d.contains(&format!("| {i} | `{name}` |")));
        }
    }
}
