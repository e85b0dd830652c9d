//! The discrete linearisation as the MPC's model: an `LtiModel`, and YAML the configuration
//! reads back to the same numbers.

mod common;
use common::*;
use model_urdf::DerivativeMethod;
use mpc_config::config::MpcConfig;
use mpc_traits::model::ModelBase;

#[test]
fn lti_model_carries_the_discrete_matrices() {
    let model = rrbot();
    let d = model
        .linearize_static_hold(&[0.3, -0.2], DerivativeMethod::Analytic)
        .unwrap()
        .discretize(0.01)
        .unwrap();
    let lti = d.to_lti_model().unwrap();
    assert_eq!((lti.nx(), lti.nu()), (4, 2));
    let s = lti.stage(3);
    assert_eq!(s.a, &d.a);
    assert_eq!(s.b, &d.b);
    assert_eq!(s.c, &d.c);
    // Away from upright, holding still needs c_d ≠ 0 in absolute coordinates.
    assert!(d.c.norm() > 1e-6);
    // …and the held state is a fixed point of the discrete model.
    let x0 = d.x0.clone();
    assert!((d.predict(&x0, &d.u0) - &x0).norm() < 1e-12);
}

#[test]
fn yaml_fragment_round_trips_through_the_configuration() {
    let model = rrbot();
    let d = model
        .linearize(
            &[0.3, -0.2],
            &[0.1, 0.4],
            &[-2.0, 1.0],
            DerivativeMethod::Analytic,
        )
        .unwrap()
        .discretize(0.01)
        .unwrap();
    let fragment = d.yaml_fragment();
    assert!(fragment.contains("A_data: [") && fragment.contains("c_data: ["));
    let yaml = format!(
        "{fragment}joints: [joint1, joint2]\nQ_diag: [100.0, 1.0, 100.0, 1.0]\nR_diag: [0.1, 0.1]\n\
         input_lower: [-3.0, -3.0]\ninput_upper: [3.0, 3.0]\n"
    );
    let cfg = MpcConfig::from_yaml_str(&yaml, None).unwrap();
    let read = cfg.model.expect("the fragment defines the model");
    // Bit for bit: the fragment writes shortest round-trip decimals.
    assert_eq!(read.a(), &d.a);
    assert_eq!(read.b(), &d.b);
    assert_eq!(read.c(), &d.c);
}
