//! The example end to end: the user's backend is the one that runs, by name, through a
//! reconfigure; the user's model is controlled to its target; a wrong name is refused.

use custom_backend::{
    controller, registry, run, CallCounts, Cart, CYCLES, CYCLES_AFTER_RECONFIGURE, DT, TARGET,
};
use mpc_config::params::ParamValue;
use mpc_controller::ControllerError;
use std::sync::Arc;

#[test]
fn the_cart_reaches_its_target_through_the_counting_backend() {
    let r = run().unwrap();
    assert_eq!(r.backend, "counting");
    // Every update solved once with the user's backend, set up once per configure.
    assert_eq!(r.setups, 2);
    assert_eq!(r.solves, CYCLES + CYCLES_AFTER_RECONFIGURE);
    assert_eq!(r.optimal_cycles, CYCLES, "every solve optimal");
    assert!(r.warm_starts > 0 && r.iterations > 0, "{r:?}");
    let [p, v] = r.final_state;
    assert!((p - TARGET).abs() < 1e-3 && v.abs() < 1e-3, "{p}, {v}");
}

#[test]
fn an_unknown_backend_name_is_refused_with_the_registered_names() {
    let counts = Arc::new(CallCounts::default());
    let cart = Cart::new(2.0, 0.5, DT).unwrap();
    let mut c = controller(&cart, registry(&counts).unwrap()).unwrap();
    c.set_parameter("solver", ParamValue::String("countin".into()))
        .unwrap();
    match c.on_configure().unwrap_err() {
        ControllerError::Config(e) => {
            assert_eq!(e.field, "solver");
            assert!(e.message.contains("counting"), "{e}");
        }
        e => panic!("{e}"),
    }
    assert_eq!(counts.setups(), 0);
}
