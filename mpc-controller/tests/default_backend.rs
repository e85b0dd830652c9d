//! The `solver` parameter is a name resolved against the backend registry at configure: empty
//! selects the first compiled-in solver (riccati, then activeset, clarabel, osqp), so every
//! feature set works with a YAML that names no solver — CI runs this file with
//! `--no-default-features --features clarabel` as well as with the defaults.

use mpc_config::params::ParamValue;
use mpc_controller::backends::BackendRegistry;
use mpc_controller::{CommandSource, ControllerError, LoanedInterfaces, MpcController};
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Names no solver.
const YAML: &str = include_str!("common/rrbot.yaml");

/// The solver a build with these features must pick, spelled out independently of the
/// registry under test.
fn expected_default() -> Option<&'static str> {
    if cfg!(feature = "riccati") {
        Some("riccati")
    } else {
        expected_first_qp_backend()
    }
}

/// The first QP backend of a build with these features.
fn expected_first_qp_backend() -> Option<&'static str> {
    if cfg!(feature = "activeset") {
        Some("activeset")
    } else if cfg!(feature = "clarabel") {
        Some("clarabel")
    } else if cfg!(feature = "osqp") {
        Some("osqp")
    } else {
        None
    }
}

fn initialised() -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(YAML, None).unwrap();
    c
}

/// Runs `n` cycles at the origin with a reference off it; counts optimal commands.
fn optimal_cycles(c: &mut MpcController, n: usize) -> usize {
    let x = [0.0; 4];
    c.on_activate(&x, None).unwrap();
    c.reference_writer().write(&[0.1, 0.0, -0.1, 0.0]).unwrap();
    let mut u = [0.0; 2];
    (0..n)
        .filter(|_| {
            let io = LoanedInterfaces {
                state: &x,
                command: &mut u,
            };
            let r = c.try_update(Duration::ZERO, Duration::from_millis(10), io);
            r.unwrap().source == CommandSource::Optimal
        })
        .count()
}

#[test]
fn a_yaml_naming_no_solver_runs_the_first_compiled_in_backend() {
    assert_eq!(
        initialised().get_parameter("solver"),
        Some(ParamValue::String(String::new())),
        "the default is empty: the registry decides"
    );
    let mut c = initialised();
    match expected_default() {
        Some(name) => {
            c.on_configure().unwrap();
            assert_eq!(c.solver().unwrap().backend(), name);
            assert_eq!(optimal_cycles(&mut c, 20), 20);
        }
        None => match c.on_configure().unwrap_err() {
            ControllerError::Config(e) => assert_eq!(e.field, "solver"),
            e => panic!("{e}"),
        },
    }
}

#[test]
fn an_unknown_solver_is_refused_naming_the_field_and_the_registered_names() {
    let mut c = initialised();
    c.set_parameter("solver", ParamValue::String("qpoases".into()))
        .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => {
            assert_eq!(e.field, "solver");
            assert!(e.message.contains("qpoases"), "{e}");
            for name in BackendRegistry::builtin().names() {
                assert!(e.message.contains(name), "{name} not listed: {e}");
            }
        }
        e => panic!("{e}"),
    }
    // A name that no YAML scalar could select is refused when the parameters are read.
    c.set_parameter("solver", ParamValue::String("two words".into()))
        .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => assert_eq!(e.field, "solver"),
        e => panic!("{e}"),
    }
}

#[test]
fn a_backend_registered_in_code_is_selected_by_name() {
    let Some(builtin) = expected_first_qp_backend() else {
        return; // nothing to wrap in a build without QP backends
    };
    let setups = Arc::new(AtomicUsize::new(0));
    let seen = setups.clone();
    let mut backends = BackendRegistry::builtin();
    backends
        .register_factory(
            "wrapped",
            move |p: &QpProblem, s: &QpSettings| -> Result<Box<dyn QpSolver>, SolverError> {
                seen.fetch_add(1, Ordering::Relaxed);
                BackendRegistry::builtin().setup(Some(builtin), p, s)
            },
        )
        .unwrap();
    assert_eq!(backends.names().last(), Some(&"wrapped"));

    let mut c = initialised();
    c.set_solver_builder(Box::new(backends)).unwrap();
    c.set_parameter("solver", ParamValue::String("wrapped".into()))
        .unwrap();
    c.on_configure().unwrap();
    assert_eq!(setups.load(Ordering::Relaxed), 1, "the user's factory ran");
    assert_eq!(c.solver().unwrap().backend(), builtin);
    assert_eq!(optimal_cycles(&mut c, 20), 20);
}
