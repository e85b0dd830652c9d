//! The general terms through the controller, end to end: the `mass_spring_outputs` example's
//! closed loop (the last mass's position alone tracked through an output-space reference,
//! soft general rows on the spring elongations, a hard terminal set, a live retune) with every
//! solver that takes general terms; and the parameters refused with their names.

#[allow(dead_code)]
#[path = "../examples/mass_spring_outputs.rs"]
mod example;

use mpc_config::config::MpcConfig;
use mpc_controller::backends;

#[test]
fn the_last_mass_tracks_its_target_within_the_soft_elongation_bounds() {
    let mut ran = 0;
    for kind in backends::available() {
        let o = example::run(kind.name()).unwrap();
        assert!(o.final_error < 1e-3, "{}: {o:?}", kind.name());
        // The soft rows hold up to a small violation while the chain is pulled.
        assert!(o.max_elongation < 0.16, "{}: {o:?}", kind.name());
        // The exact solvers end every cycle optimal; OSQP (first-order, to its tolerances)
        // may stop a few at its iteration cap, which the controller applies as approximate.
        let optimal_share = o.optimal.0 as f64 / o.optimal.1 as f64;
        let floor = if kind.name() == "osqp" { 0.95 } else { 1.0 };
        assert!(optimal_share >= floor, "{}: {o:?}", kind.name());
        ran += 1;
    }
    assert!(ran > 0);
}

fn config_error(extra: &str) -> mpc_traits::ConfigError {
    let base = "Q_diag: [1, 1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\n";
    MpcConfig::from_yaml_str(&format!("{base}{extra}"), None).unwrap_err()
}

#[test]
fn a_bad_output_offset_is_refused_by_its_parameter() {
    let e = config_error("C_data: [1, 0]\nW_diag: [1]\noutput_offset: [0.1, 0.2]\n");
    assert_eq!(e.field, "output_offset", "{e:?}");
    assert!(e.message.contains("ny = 1"), "{e:?}");
    let e = config_error(
        "C_data: [1, 0]\nW_diag: [1]\noutput_offset: [0.1]\noutput_reference: states\n",
    );
    assert_eq!(e.field, "output_offset", "{e:?}");
    let e = config_error("output_offset: [0.1]\n");
    assert_eq!(e.field, "output_offset", "{e:?}");
    let base = "Q_diag: [1, 1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\n";
    let ok = format!("{base}C_data: [1, 0]\nW_diag: [1]\noutput_offset: [0.1]\n");
    let c = MpcConfig::from_yaml_str(&ok, None).unwrap();
    let o = c.spec.general.output.as_ref().unwrap();
    assert_eq!(o.offset.as_ref().unwrap().at(3).as_slice(), &[0.1]);
}

#[test]
fn bad_general_parameters_are_refused_with_their_names() {
    assert_eq!(
        config_error("C_data: [1, 0, 0]\nW_diag: [1]\n").field,
        "C_data"
    );
    assert_eq!(config_error("C_data: [1, 0]\n").field, "W_data");
    assert_eq!(
        config_error("C_data: [1, 0]\nW_diag: [1, 2]\n").field,
        "W_diag"
    );
    assert_eq!(
        config_error("C_data: [1, 0]\nW_data: [-1]\n").field,
        "W_data"
    );
    assert_eq!(config_error("D_data: [1]\n").field, "D_data");
    assert_eq!(
        config_error("G_data: [1, 0]\nconstraint_lower: [1]\nconstraint_upper: [0]\n").field,
        "constraint_lower"
    );
    assert_eq!(
        config_error("G_data: [1, 0]\nconstraint_soft_indices: [1]\n").field,
        "constraint_soft_indices"
    );
    assert_eq!(
        config_error("G_data: [1, 0]\nconstraint_soft_indices: [0]\nconstraint_soft_l2: [0]\n")
            .field,
        "constraint_soft_indices"
    );
    assert_eq!(config_error("Q_data: [1, 2, 2, 1]\n").field, "Q_data");
    assert_eq!(
        config_error("terminal_lower: [0]\n").field,
        "terminal_lower"
    );
    assert_eq!(
        config_error("C_data: [1, 0]\nW_diag: [1]\noutput_reference: both\n").field,
        "output_reference"
    );
}

#[test]
fn an_output_space_reference_has_the_outputs_dimension() {
    let base = "Q_diag: [0, 0.1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\nA_data: [1, 0.1, 0, 1]\nB_data: [0, 0.1]\nprediction_horizon: 5\n";
    let c =
        MpcConfig::from_yaml_str(&format!("{base}C_data: [1, 0]\nW_diag: [10]\n"), None).unwrap();
    assert_eq!(c.spec.reference_dim(2), 1);
    let c = MpcConfig::from_yaml_str(
        &format!("{base}C_data: [1, 0]\nW_diag: [10]\noutput_reference: states\n"),
        None,
    )
    .unwrap();
    assert_eq!(c.spec.reference_dim(2), 2);
    let c = MpcConfig::from_yaml_str(&format!("{base}Q_data: [1, 0.5, 0.5, 1]\n"), None).unwrap();
    assert_eq!(c.spec.reference_dim(2), 2);
}

/// Without the preview an output-space reference hands the solver its first setpoint of
/// `reference_dim` values (not `nx`): every cycle solves.
#[test]
fn an_output_space_reference_without_preview_solves_every_cycle() {
    use mpc_config::params::ParamValue;
    use mpc_controller::{LoanedInterfaces, MpcController, ReturnType};
    use std::time::Duration;
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(example::CONFIG, None).unwrap();
    c.set_parameter("reference_preview", ParamValue::Bool(false))
        .unwrap();
    let first = backends::available()[0].name();
    c.set_parameter("solver", ParamValue::String(first.into()))
        .unwrap();
    c.set_model(Box::new(example::chain_model())).unwrap();
    c.on_configure().unwrap();
    let (x, mut u) = ([0.0; 8], [0.0; 4]);
    c.on_activate(&x, Some(&u)).unwrap();
    c.reference_writer().write(&[0.2; 25]).unwrap();
    for _ in 0..5 {
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        assert_eq!(
            c.update(Duration::ZERO, Duration::from_millis(20), io),
            ReturnType::Ok
        );
    }
    assert_eq!(c.stats().optimal, 5);
}
