//! Every lifecycle call in every state: legal ones move to the documented state, illegal ones
//! are a typed `WrongState` error naming the current and the required state, and change
//! nothing. Failed transitions leave nothing half-built.

mod common;

use common::{mock_controller, step, try_step, RRBOT_YAML};
use mpc_config::params::ParamValue;
use mpc_controller::{
    ControllerError, InterfaceConfigurationType, LifecycleState as S, LoanedInterfaces,
    MpcController, ReturnType, UpdateError,
};
use mpc_traits::model::LtiModel;
use nalgebra::DMatrix;
use std::time::Duration;

const X0: [f64; 4] = [0.1, 0.0, -0.1, 0.0];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Call {
    Init,
    Configure,
    Activate,
    Deactivate,
    Cleanup,
    Error,
    Shutdown,
    Update,
}

const CALLS: [Call; 8] = [
    Call::Init,
    Call::Configure,
    Call::Activate,
    Call::Deactivate,
    Call::Cleanup,
    Call::Error,
    Call::Shutdown,
    Call::Update,
];
const STATES: [S; 5] = [
    S::Uninitialized,
    S::Unconfigured,
    S::Inactive,
    S::Active,
    S::Finalized,
];

/// The documented transition table: `Some(next)` when legal.
fn expected(state: S, call: Call) -> Option<S> {
    use Call::*;
    match (state, call) {
        (S::Uninitialized, Init) => Some(S::Unconfigured),
        (S::Unconfigured, Configure) => Some(S::Inactive),
        (S::Inactive, Activate) => Some(S::Active),
        (S::Active, Deactivate) => Some(S::Inactive),
        (S::Inactive, Cleanup) => Some(S::Unconfigured),
        (S::Unconfigured | S::Inactive | S::Active, Error) => Some(S::Unconfigured),
        (S::Unconfigured | S::Inactive | S::Active, Shutdown) => Some(S::Finalized),
        (S::Active, Update) => Some(S::Active),
        _ => None,
    }
}

fn name(call: Call) -> &'static str {
    match call {
        Call::Init => "on_init",
        Call::Configure => "on_configure",
        Call::Activate => "on_activate",
        Call::Deactivate => "on_deactivate",
        Call::Cleanup => "on_cleanup",
        Call::Error => "on_error",
        Call::Shutdown => "on_shutdown",
        Call::Update => "update",
    }
}

/// A controller brought into `state` through legal transitions.
fn controller_in(state: S) -> MpcController {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    // mock_controller leaves it unconfigured with parameters loaded.
    match state {
        S::Uninitialized => {
            c = MpcController::new();
        }
        S::Unconfigured => {}
        S::Inactive => c.on_configure().unwrap(),
        S::Active => {
            c.on_configure().unwrap();
            c.on_activate(&X0, None).unwrap();
        }
        S::Finalized => c.on_shutdown().unwrap(),
    }
    assert_eq!(c.state(), state);
    c
}

fn call(c: &mut MpcController, call: Call) -> Result<(), ControllerError> {
    match call {
        Call::Init => c.on_init(),
        Call::Configure => c.on_configure(),
        Call::Activate => c.on_activate(&X0, None),
        Call::Deactivate => c.on_deactivate(),
        Call::Cleanup => c.on_cleanup(),
        Call::Error => c.on_error(),
        Call::Shutdown => c.on_shutdown(),
        Call::Update => unreachable!(),
    }
}

#[test]
fn every_call_in_every_state_follows_the_table() {
    for state in STATES {
        for k in CALLS {
            let mut c = controller_in(state);
            let want = expected(state, k);
            if k == Call::Update {
                let mut u = [0.0; 2];
                let r = try_step(&mut c, &X0, &mut u);
                match want {
                    Some(_) => assert!(r.is_ok(), "update in {state}: {r:?}"),
                    None => {
                        assert_eq!(r, Err(UpdateError::WrongState { current: state }));
                        assert_eq!(u, [0.0; 2], "nothing written when refused");
                        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Error);
                    }
                }
                assert_eq!(c.state(), state);
                continue;
            }
            let r = call(&mut c, k);
            match want {
                Some(next) => {
                    assert!(r.is_ok(), "{} in {state}: {r:?}", name(k));
                    assert_eq!(c.state(), next, "{} from {state}", name(k));
                }
                None => {
                    match r {
                        Err(ControllerError::WrongState {
                            call,
                            current,
                            required,
                        }) => {
                            assert_eq!(call, name(k));
                            assert_eq!(current, state);
                            assert!(!required.0.contains(&state));
                            let msg = r.unwrap_err().to_string();
                            assert!(msg.contains(state.name()), "{msg}");
                        }
                        other => {
                            panic!("{} in {state}: expected WrongState, got {other:?}", name(k))
                        }
                    }
                    assert_eq!(c.state(), state, "refused {} changed the state", name(k));
                }
            }
        }
    }
}

#[test]
fn a_full_cycle_can_repeat() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    let mut u = [0.0; 2];
    for _ in 0..3 {
        c.on_configure().unwrap();
        c.on_activate(&X0, None).unwrap();
        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
        c.on_deactivate().unwrap();
        c.on_activate(&X0, Some(&u)).unwrap();
        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
        c.on_deactivate().unwrap();
        c.on_cleanup().unwrap();
        assert!(c.config().is_none());
    }
    c.on_configure().unwrap();
    c.on_activate(&X0, None).unwrap();
    c.on_error().unwrap();
    assert_eq!(c.state(), S::Unconfigured);
    assert!(c.diagnostics().is_none(), "on_error frees the runtime");
    c.on_configure().unwrap();
}

#[test]
fn failed_configure_stays_unconfigured_with_nothing_allocated() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    let writer = c.reference_writer();
    let b = c.get_parameter("B_data").unwrap();
    c.set_parameter("B_data", ParamValue::DoubleArray(vec![0.0; 3]))
        .unwrap();
    let e = c.on_configure().unwrap_err();
    assert!(
        matches!(&e, ControllerError::Config(ce) if ce.field == "B_data"),
        "{e}"
    );
    assert_eq!(c.state(), S::Unconfigured);
    assert!(c.config().is_none());
    assert!(writer.write(&X0).is_err());
    assert!(writer.dims().is_none());
    c.set_parameter("B_data", b).unwrap();
    c.on_configure().unwrap();
    assert_eq!(writer.dims(), Some((4, 10)));
}

#[test]
fn joints_must_match_the_model() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.set_parameter(
        "joints",
        ParamValue::StringArray(vec!["joint1".into(), "joint1".into()]),
    )
    .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => assert_eq!(e.field, "joints[1]"),
        e => panic!("{e}"),
    }
    c.set_parameter("joints", ParamValue::StringArray(vec!["joint1".into()]))
        .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => {
            assert_eq!(e.field, "joints");
            assert!(e.message.contains("nu = 2"), "{}", e.message);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn model_comes_from_yaml_or_code_not_both_nor_neither() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    let lti = LtiModel::linear(DMatrix::identity(4, 4), DMatrix::zeros(4, 2)).unwrap();
    c.set_model(Box::new(lti.clone())).unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => {
            assert_eq!(e.field, "A_data");
            assert!(e.message.contains("set_model"));
        }
        e => panic!("{e}"),
    }
    c.set_parameter("A_data", ParamValue::DoubleArray(vec![]))
        .unwrap();
    c.set_parameter("B_data", ParamValue::DoubleArray(vec![]))
        .unwrap();
    c.on_configure().unwrap();
    c.on_cleanup().unwrap();
    c.clear_model().unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => assert_eq!(e.field, "A_data"),
        e => panic!("{e}"),
    }
    // A model whose size disagrees with the weights names Q_diag.
    let small = LtiModel::linear(DMatrix::identity(2, 2), DMatrix::zeros(2, 2)).unwrap();
    c.set_model(Box::new(small)).unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => assert_eq!(e.field, "Q_diag"),
        e => panic!("{e}"),
    }
    assert_eq!(c.state(), S::Unconfigured);
}

#[test]
fn setup_calls_are_refused_once_configured() {
    let mut c = controller_in(S::Inactive);
    let lti = LtiModel::linear(DMatrix::identity(4, 4), DMatrix::zeros(4, 2)).unwrap();
    assert!(matches!(
        c.set_model(Box::new(lti)),
        Err(ControllerError::WrongState { .. })
    ));
    assert!(matches!(
        c.load_parameters_yaml(RRBOT_YAML, None),
        Err(ControllerError::WrongState { .. })
    ));
    assert!(matches!(
        c.set_solver_builder(Box::new(mpc_controller::DefaultSolverBuilder)),
        Err(ControllerError::WrongState { .. })
    ));
    let mut c = controller_in(S::Active);
    assert!(matches!(
        c.set_expected_period(Duration::from_millis(1)),
        Err(ControllerError::WrongState { .. })
    ));
}

#[test]
fn activation_refuses_bad_state_and_out_of_limit_commands() {
    let mut c = controller_in(S::Inactive);
    assert!(matches!(
        c.on_activate(&X0[..3], None),
        Err(ControllerError::Length {
            expected: 4,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        c.on_activate(&[f64::NAN, 0.0, 0.0, 0.0], None),
        Err(ControllerError::NonFinite { index: 0, .. })
    ));
    // Position 3.2 is outside the hard bound 3.1.
    match c.on_activate(&[3.2, 0.0, 0.0, 0.0], None) {
        Err(ControllerError::Config(e)) => assert_eq!(e.field, "state_lower[0]"),
        r => panic!("{r:?}"),
    }
    // A velocity outside its *soft* bound is fine.
    c.on_activate(&[0.0, 6.0, 0.0, 0.0], None).unwrap();
    c.on_deactivate().unwrap();
    match c.on_activate(&X0, Some(&[0.0, 3.5])) {
        Err(ControllerError::CommandOutOfLimits {
            index: 1,
            value,
            lower,
            upper,
        }) => assert_eq!((value, lower, upper), (3.5, -3.0, 3.0)),
        r => panic!("{r:?}"),
    }
    assert_eq!(c.state(), S::Inactive);
    c.on_activate(&X0, Some(&[1.0, -1.0])).unwrap();
    assert_eq!(c.last_command(), Some(&[1.0, -1.0][..]));
    assert_eq!(
        c.reference(),
        Some(&X0[..]),
        "initial reference = current state"
    );
}

#[test]
fn zero_is_refused_as_unknown_command_when_limits_exclude_it() {
    let yaml = RRBOT_YAML.replace("input_lower: [-3.0, -3.0]", "input_lower: [0.5, -3.0]");
    let (mut c, _) = mock_controller(&yaml);
    c.on_configure().unwrap();
    assert!(matches!(
        c.on_activate(&X0, None),
        Err(ControllerError::CommandOutOfLimits { index: 0, value, .. }) if value == 0.0
    ));
}

#[test]
fn interfaces_are_named_ros2_control_style() {
    let mut c = controller_in(S::Unconfigured);
    assert_eq!(
        c.command_interface_configuration().names,
        ["joint1/effort", "joint2/effort"]
    );
    c.on_configure().unwrap();
    let s = c.state_interface_configuration();
    assert_eq!(s.kind, InterfaceConfigurationType::Individual);
    assert_eq!(
        s.names,
        [
            "joint1/position",
            "joint1/velocity",
            "joint2/position",
            "joint2/velocity"
        ]
    );
    let before = MpcController::new();
    assert_eq!(
        before.command_interface_configuration().kind,
        InterfaceConfigurationType::None
    );
}

#[test]
fn bad_interface_slices_are_errors_not_panics() {
    let mut c = controller_in(S::Active);
    let mut short = [7.0; 1];
    let r = c.try_update(
        Duration::ZERO,
        Duration::ZERO,
        LoanedInterfaces {
            state: &X0,
            command: &mut short,
        },
    );
    assert_eq!(
        r,
        Err(UpdateError::InterfaceLength {
            which: "command",
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        short,
        [7.0],
        "nothing written into a wrong-sized command slice"
    );
    let mut u = [9.0; 2];
    let r = c.try_update(
        Duration::ZERO,
        Duration::ZERO,
        LoanedInterfaces {
            state: &X0[..2],
            command: &mut u,
        },
    );
    assert!(matches!(
        r,
        Err(UpdateError::InterfaceLength { which: "state", .. })
    ));
    assert_eq!(u, [0.0; 2], "a hold command (u₋₁ = 0) was written");
    assert_eq!(c.state(), S::Active);
}

#[test]
fn the_controller_moves_to_an_rt_thread_and_the_handles_are_shareable() {
    fn send<T: Send>() {}
    fn send_sync_clone<T: Send + Sync + Clone>() {}
    send::<MpcController>();
    send_sync_clone::<mpc_controller::ReferenceWriter>();
    send_sync_clone::<mpc_controller::ParameterHandle>();
    send_sync_clone::<mpc_controller::DiagnosticsReader>();
    let mut c = controller_in(S::Inactive);
    let h = c.parameter_handle();
    assert_eq!(h.state(), S::Inactive);
    let t = std::thread::spawn(move || {
        c.on_activate(&X0, None).unwrap();
        let mut u = [0.0; 2];
        step(&mut c, &X0, &mut u)
    });
    assert_eq!(t.join().unwrap(), ReturnType::Ok);
    assert_eq!(h.state(), S::Active, "the handle sees lifecycle changes");
}

#[cfg(not(feature = "osqp"))]
#[test]
fn a_backend_not_compiled_in_is_unavailable_at_configure() {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
    c.set_parameter("solver", ParamValue::String("osqp".into()))
        .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Solver(mpc_traits::SolverError::Unavailable(what)) => {
            assert!(what.contains("osqp"), "{what}")
        }
        e => panic!("{e}"),
    }
    assert_eq!(c.state(), S::Unconfigured);
}
