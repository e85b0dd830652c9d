//! Offset-free MPC: a constant disturbance the model does not know leaves a steady offset
//! without the estimator and none with it (`estimator: kalman`); bad estimator settings are
//! refused at configure, naming the field; the noise covariances retune live.

use mpc_config::params::ParamValue;
use mpc_controller::{ControllerError, LoanedInterfaces, MpcController};
use mpc_diagnostics::DiagnosticsLayout;
use std::time::Duration;

/// One joint, a unit inertia (a double integrator) at dt = 10 ms: holding any position
/// needs no effort, so the nominal closed loop settles exactly on the reference.
const JOINT: &str = "
joints: [joint1]
prediction_horizon: 20
dt: 0.01
A_data: [1.0, 0.01, 0.0, 1.0]
B_data: [0.00005, 0.01]
Q_diag: [100.0, 1.0]
R_diag: [0.1]
S_diag: [1.0]
terminal_cost: dare
input_lower: [-3.0]
input_upper: [3.0]
input_rate_lower: [-20.0]
input_rate_upper: [20.0]
";

/// One update with the measured state `x`, writing the command into `u`.
fn cycle(c: &mut MpcController, x: &[f64], u: &mut [f64]) {
    c.try_update(
        Duration::ZERO,
        Duration::ZERO,
        LoanedInterfaces {
            state: x,
            command: u,
        },
    )
    .unwrap();
}

const DISTURBANCE: f64 = 0.3;
const TARGET: f64 = 0.1;

fn controller(extra: &str, period: Option<Duration>) -> Result<MpcController, ControllerError> {
    let mut c = MpcController::new();
    c.on_init()?;
    c.load_parameters_yaml(&format!("{JOINT}{extra}"), None)?;
    if let Some(p) = period {
        c.set_expected_period(p)?;
    }
    c.on_configure()?;
    Ok(c)
}

/// Runs the joint for `seconds` with the controller every `period`, the plant (the model's
/// continuous dynamics, exactly discretised over the period) pushed by a constant effort
/// from t = 1 s; returns the positions of the last second.
fn run(c: &mut MpcController, period: f64, seconds: f64) -> Vec<f64> {
    let mut x = [0.0, 0.0];
    c.on_activate(&x, None).unwrap();
    c.reference_writer().write(&[TARGET, 0.0]).unwrap();
    let cycles = (seconds / period).round() as usize;
    let last = (1.0 / period).round() as usize;
    let mut u = [0.0];
    let mut tail = Vec::new();
    for k in 0..cycles {
        cycle(c, &x, &mut u);
        let d = if k as f64 * period >= 1.0 {
            DISTURBANCE
        } else {
            0.0
        };
        let f = u[0] + d;
        x = [
            x[0] + period * x[1] + 0.5 * period * period * f,
            x[1] + period * f,
        ];
        if k + last >= cycles {
            tail.push(x[0]);
        }
    }
    tail
}

fn worst_offset(tail: &[f64]) -> f64 {
    tail.iter().map(|p| (p - TARGET).abs()).fold(0.0, f64::max)
}

#[test]
fn a_constant_input_disturbance_leaves_an_offset_without_the_estimator_and_none_with_it() {
    let mut without = controller("", None).unwrap();
    let off = worst_offset(&run(&mut without, 0.01, 12.0));
    let mut with = controller("estimator: kalman\ndisturbance: input\n", None).unwrap();
    let on = worst_offset(&run(&mut with, 0.01, 12.0));
    println!("steady offset: without estimator {off:.2e} rad, with {on:.2e} rad");
    assert!(
        off > 1e-3,
        "the disturbance should show without the estimator: {off:e}"
    );
    assert!(on <= 1e-4, "offset with the estimator: {on:e}");
    // The diagnostics carry the estimate: the disturbance found, the state filtered.
    let d = with.diagnostics().unwrap();
    let layout = DiagnosticsLayout::from_array(d.as_slice()).unwrap();
    assert!(layout.has_estimate());
    let d_hat = d.as_slice()[layout.disturbance()][0];
    assert!((d_hat - DISTURBANCE).abs() < 1e-3, "d̂ = {d_hat}");
    assert_eq!(layout.len(), 5 + 3 * 2 + 1 + 16 + 2 + 1);
}

#[test]
fn offset_free_at_1_khz_too() {
    let mut c = controller("estimator: kalman\n", Some(Duration::from_millis(1))).unwrap();
    let on = worst_offset(&run(&mut c, 0.001, 12.0));
    assert!(on <= 1e-4, "offset at 1 kHz with the estimator: {on:e}");
}

#[test]
fn a_plain_filter_removes_no_offset() {
    let mut c = controller("estimator: kalman\ndisturbance: none\n", None).unwrap();
    let off = worst_offset(&run(&mut c, 0.01, 12.0));
    assert!(off > 1e-3, "{off:e}");
}

fn config_error(extra: &str) -> mpc_traits::ConfigError {
    match controller(extra, None) {
        Err(ControllerError::Config(e)) => e,
        other => panic!("expected a configuration error, got {other:?}"),
    }
}

#[test]
fn bad_estimator_settings_are_refused_at_configure_naming_the_field() {
    let e = config_error("estimator: kalman\nestimator_measurement_noise: [0.0, 1e-4]\n");
    assert_eq!(e.field, "estimator_measurement_noise[0]");
    assert!(e.message.contains("positive definite"), "{e}");
    let e = config_error("estimator: kalman\nestimator_disturbance_noise: [1e7]\n");
    assert_eq!(e.field, "estimator_disturbance_noise[0]");
    assert!(e.message.contains("out of range"), "{e}");
    // The double integrator holds any position without effort: a position offset is
    // indistinguishable from the joint standing elsewhere.
    let e = config_error("estimator: kalman\ndisturbance: output\n");
    assert_eq!(e.field, "disturbance");
    assert!(e.message.contains("output disturbance 0"), "{e}");
}

#[test]
fn an_input_that_moves_nothing_is_named() {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(
        "
prediction_horizon: 10
dt: 0.01
A_data: [1.0, 0.01, 0.0, 1.0]
B_data: [0.00005, 0.0, 0.01, 0.0]
Q_diag: [100.0, 1.0]
R_diag: [0.1, 0.1]
input_lower: [-3.0, -3.0]
input_upper: [3.0, 3.0]
estimator: kalman
",
        None,
    )
    .unwrap();
    match c.on_configure() {
        Err(ControllerError::Config(e)) => {
            assert_eq!(e.field, "disturbance");
            assert!(e.message.contains("input disturbance 1"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_noise_covariances_retune_live_and_bad_values_change_nothing() {
    let mut c = controller("estimator: kalman\n", None).unwrap();
    c.on_activate(&[0.0, 0.0], None).unwrap();
    let h = c.parameter_handle();
    h.set(
        "estimator_disturbance_noise",
        ParamValue::DoubleArray(vec![1e-2]),
    )
    .unwrap();
    let e = h
        .set(
            "estimator_disturbance_noise",
            ParamValue::DoubleArray(vec![-1.0]),
        )
        .unwrap_err();
    assert!(e.contains("estimator_disturbance_noise[0]"), "{e}");
    assert_eq!(
        h.get("estimator_disturbance_noise"),
        Some(ParamValue::DoubleArray(vec![1e-2]))
    );
    // Still structural: the disturbance model needs reconfigure.
    assert!(h
        .set("disturbance", ParamValue::String("output".into()))
        .is_err());
    let mut x = [0.0, 0.0];
    let mut u = [0.0];
    for _ in 0..10 {
        cycle(&mut c, &x, &mut u);
        x[1] += 0.01 * u[0];
    }
}

/// An inverted pendulum (`q̈ = 20 q + u`, unstable at 4.5 rad/s) on a plant 20 % heavier than
/// the model (`1.2 q̈ = 1.2·20 q + u + d`, a 0.3 push from t = 1 s): the model error is
/// input-multiplicative and state-dependent, not a constant. Holding 0.05 rad costs effort,
/// which `R` weighs, so even the nominal loop (plant = model) settles slightly off the
/// reference; with the estimator the heavier, pushed plant settles where the nominal loop
/// does, without it measurably elsewhere. Returns the final position.
fn inverted_pendulum(estimator: &str, heavier: f64, push: f64) -> f64 {
    let yaml = "
joints: [joint1]
prediction_horizon: 20
dt: 0.01
A_data: [1.0010001666777781, 0.010003333666682539, 0.2000666733336508, 1.0010001666777781]
B_data: [5.00083338889068e-05, 0.010003333666682539]
Q_diag: [100.0, 300.0]
R_diag: [0.05]
S_diag: [1.0]
terminal_cost: dare
input_lower: [-30.0]
input_upper: [30.0]
input_rate_lower: [-100.0]
input_rate_upper: [100.0]
";
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(&format!("{yaml}estimator: {estimator}\n"), None)
        .unwrap();
    c.on_configure().unwrap();
    let mut x = [0.0, 0.0];
    c.on_activate(&x, None).unwrap();
    c.reference_writer().write(&[0.05, 0.0]).unwrap();
    let mut u = [0.0];
    for k in 0..1500 {
        cycle(&mut c, &x, &mut u);
        let d = if k >= 100 { push } else { 0.0 };
        for _ in 0..100 {
            // The continuous plant, by small Euler steps (1e-4 s).
            let acc = 20.0 * x[0] + (u[0] + d) / heavier;
            x = [x[0] + 1e-4 * x[1], x[1] + 1e-4 * acc];
        }
    }
    x[0]
}

#[test]
fn a_heavier_pushed_unstable_plant_settles_where_the_nominal_loop_does() {
    let nominal = inverted_pendulum("none", 1.0, 0.0);
    let with = inverted_pendulum("kalman", 1.2, 0.3);
    let without = inverted_pendulum("none", 1.2, 0.3);
    println!("inverted pendulum at 0.05 rad: nominal {nominal:.6}, heavier and pushed: with the estimator {with:.6}, without {without:.6}");
    assert!((with - nominal).abs() <= 1e-4, "{with} vs {nominal}");
    assert!((without - nominal).abs() > 1e-2, "{without} vs {nominal}");
}

/// `MpcSolver::set_input_offset` on the built-in formulations with every backend: an active
/// input bound moves by the offset (the QP's inputs are `v = u + offset`), zero restores it,
/// and a wrong length or a NaN is refused.
#[test]
fn the_input_offset_shifts_the_input_bounds_of_every_built_in_solver() {
    use mpc_config::config::MpcConfig;
    use mpc_controller::{DefaultSolverBuilder, SolverBuilder};
    use mpc_traits::mpc::MpcInput;
    use std::sync::Arc;
    // Every built-in solver, the structured `riccati` included.
    for backend in mpc_controller::BackendRegistry::builtin().names() {
        for formulation in ["condensed", "sparse"] {
            let yaml = format!("{JOINT}solver: {backend}\nformulation: {formulation}\n");
            let cfg = MpcConfig::from_yaml_str(&yaml, None).unwrap();
            let model = Arc::new(cfg.model.clone().unwrap());
            let mut s = DefaultSolverBuilder.build(model, &cfg).unwrap();
            assert!(s.supports_input_offset());
            let label = format!("{backend} / {formulation}");
            // Far from the reference, at rest, the previous input on the upper bound: the
            // first input stays on it.
            let first = |s: &mut Box<dyn mpc_traits::mpc::MpcSolver>, u_prev: f64| {
                let input = MpcInput {
                    x0: &[0.0, 0.0],
                    reference: &[10.0, 0.0],
                    u_prev: &[u_prev],
                    first_step_scale: 1.0,
                    input_reference: &[],
                };
                s.solve(&input).unwrap();
                s.inputs()[0]
            };
            assert!((first(&mut s, 3.0) - 3.0).abs() < 1e-4, "{label}");
            s.set_input_offset(&[0.5]).unwrap();
            assert!((first(&mut s, 3.5) - 3.5).abs() < 1e-4, "{label}");
            s.set_input_offset(&[0.0]).unwrap();
            assert!((first(&mut s, 3.0) - 3.0).abs() < 1e-4, "{label}");
            assert!(s.set_input_offset(&[0.1, 0.2]).is_err(), "{label}");
            assert!(s.set_input_offset(&[f64::NAN]).is_err(), "{label}");
        }
    }
}
