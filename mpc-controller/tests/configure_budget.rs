//! Configure's memory budget (`max_solver_memory_mb`, `mpc_controller::backends::budget`): a
//! configuration whose estimated memory is over the limit is refused by `on_configure` with
//! an error naming the parameters, before anything is allocated; and the estimate is honest —
//! within a factor of 2 of the peak heap `on_configure` really uses (counted with
//! `allocation-counter`) for every formulation and backend.

mod common;

use common::RRBOT_YAML;
use mpc_config::config::MpcConfig;
use mpc_config::params::ParamValue;
use mpc_controller::backends::budget::estimate_config;
use mpc_controller::{BackendRegistry, ControllerError, LifecycleState, MpcController};
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;

fn controller(changes: &[(&str, ParamValue)]) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(RRBOT_YAML, Some("mpc_controller"))
        .unwrap();
    for (name, value) in changes {
        c.set_parameter(name, value.clone()).unwrap();
    }
    c
}

fn config_of(c: &MpcController) -> MpcConfig {
    MpcConfig::from_parameters(&c.parameters()).unwrap()
}

/// The solvers compiled into this build.
fn compiled_solvers() -> Vec<&'static str> {
    [
        ("riccati", cfg!(feature = "riccati")),
        ("activeset", cfg!(feature = "activeset")),
        ("clarabel", cfg!(feature = "clarabel")),
        ("osqp", cfg!(feature = "osqp")),
    ]
    .into_iter()
    .filter_map(|(name, compiled)| compiled.then_some(name))
    .collect()
}

/// Configures with `solver` (`None`: the default) and checks the refusal's message.
fn refused_at_ten_thousand(solver: Option<&str>, formulation: &str) {
    let mut changes = vec![
        ("prediction_horizon", ParamValue::Integer(10_000)),
        ("formulation", ParamValue::String(formulation.into())),
    ];
    if let Some(s) = solver {
        changes.push(("solver", ParamValue::String(s.into())));
    }
    let mut c = controller(&changes);
    let err = c.on_configure().unwrap_err();
    let ControllerError::Config(e) = &err else {
        panic!("expected a configuration error, got {err}");
    };
    assert_eq!(e.field, "prediction_horizon");
    // With no solver named, the first compiled in is the one named.
    let default = BackendRegistry::builtin()
        .default_name()
        .unwrap()
        .to_string();
    let name = solver.unwrap_or(&default);
    let mut needles = vec![
        "prediction_horizon = 10000",
        name,
        "max_solver_memory_mb = 1024",
        "GB",
    ];
    // The structured solver has no formulation to name.
    if name != "riccati" {
        needles.push(formulation);
    }
    for needle in needles {
        assert!(e.message.contains(needle), "names `{needle}`: {e}");
    }
    assert_eq!(c.state(), LifecycleState::Unconfigured);
}

#[test]
fn a_horizon_of_ten_thousand_is_refused_naming_the_parameters() {
    for formulation in ["condensed", "sparse"] {
        refused_at_ten_thousand(None, formulation);
        for solver in compiled_solvers() {
            refused_at_ten_thousand(Some(solver), formulation);
        }
    }
}

#[test]
fn the_limit_is_a_parameter() {
    // The RRBot at N = 10 needs well under a megabyte: refused at a limit of 1 MB only when
    // the horizon grows.
    let mut small = controller(&[("max_solver_memory_mb", ParamValue::Integer(1))]);
    small.on_configure().unwrap();
    let mut big = controller(&[
        ("max_solver_memory_mb", ParamValue::Integer(1)),
        ("prediction_horizon", ParamValue::Integer(200)),
    ]);
    let e = big.on_configure().unwrap_err().to_string();
    assert!(e.contains("max_solver_memory_mb = 1 "), "{e}");
    let mut zero = controller(&[("max_solver_memory_mb", ParamValue::Integer(0))]);
    assert!(zero
        .on_configure()
        .unwrap_err()
        .to_string()
        .contains("max_solver_memory_mb"));
}

#[test]
fn the_estimate_is_within_a_factor_of_two_of_what_configure_allocates() {
    let solvers = compiled_solvers();
    for formulation in ["condensed", "sparse"] {
        for &solver in &solvers {
            let mut c = controller(&[
                ("prediction_horizon", ParamValue::Integer(60)),
                ("formulation", ParamValue::String(formulation.into())),
                ("solver", ParamValue::String(solver.into())),
            ]);
            let estimate = estimate_config(&config_of(&c), solver, 4, 2)
                .total()
                .peak_bytes();
            let info = allocation_counter::measure(|| c.on_configure().unwrap());
            let peak = info.bytes_max as f64;
            let ratio = estimate / peak;
            println!(
                "{formulation:9} {solver:9}: estimated {:8.0} kB, configure's peak {:8.0} kB, ratio {ratio:.2}",
                estimate / 1e3,
                peak / 1e3
            );
            assert!(
                (0.5..=2.0).contains(&ratio),
                "{formulation}/{solver}: estimate {estimate} B vs peak {peak} B (ratio {ratio:.2})"
            );
        }
    }
}

/// The budget is the one of the registry that builds: a user's registry whose first (default)
/// entry is a QP backend is charged that backend with the configured formulation, and its
/// refusal names that backend, whatever the built-in default is.
#[test]
fn the_budget_uses_the_registry_that_builds() {
    fn never(_: &QpProblem, _: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
        Err(SolverError::InvalidData(
            "the budget refuses before setup".into(),
        ))
    }
    let mut registry = BackendRegistry::new();
    registry.register_factory("mine", never).unwrap();
    let mut c = controller(&[("prediction_horizon", ParamValue::Integer(10_000))]);
    c.set_solver_builder(Box::new(registry)).unwrap();
    let err = c.on_configure().unwrap_err();
    let ControllerError::Config(e) = &err else {
        panic!("expected a configuration error, got {err}");
    };
    assert_eq!(e.field, "prediction_horizon");
    for needle in ["solver `mine`", "formulation `condensed`"] {
        assert!(e.message.contains(needle), "names {needle}: {e}");
    }
    assert!(!e.message.contains("riccati"), "{e}");
}
