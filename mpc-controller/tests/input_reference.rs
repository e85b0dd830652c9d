//! `input_reference: model`: `R` weighs the inputs around the input the model needs to follow
//! the state reference. On a joint under gravity (its model knows the gravity, as a URDF
//! model does), `none` settles short of a setpoint by `R`'s weight and lags a moving
//! reference, `model` holds the setpoint exactly and follows the motion closely; bad values
//! are refused at configure, naming the field.

use mpc_controller::{ControllerError, LoanedInterfaces, MpcController};
use std::time::Duration;

const DT: f64 = 0.01;
const GRAVITY: f64 = 2.0; // N·m on a unit inertia
const HORIZON: usize = 20;

/// One joint of unit inertia pulled by a constant torque `−GRAVITY`, exactly discretised at
/// `DT` (the affine term is the gravity's): holding a position takes `u = GRAVITY`.
fn joint() -> String {
    let (p, v) = (-0.5 * GRAVITY * DT * DT, -GRAVITY * DT);
    format!(
        "joints: [joint1]\nprediction_horizon: {HORIZON}\ndt: {DT}\n\
         A_data: [1.0, {DT}, 0.0, 1.0]\nB_data: [{}, {DT}]\nc_data: [{p}, {v}]\n\
         Q_diag: [100.0, 1.0]\nR_diag: [1.0]\nS_diag: [0.1]\nterminal_cost: dare\n\
         input_lower: [-5.0]\ninput_upper: [5.0]\n",
        0.5 * DT * DT
    )
}

fn controller(extra: &str) -> Result<MpcController, ControllerError> {
    let mut c = MpcController::new();
    c.on_init()?;
    c.load_parameters_yaml(&format!("{}{extra}", joint()), None)?;
    c.on_configure()?;
    Ok(c)
}

/// The reference motion `q = 0.2 sin(2t)` and its velocity.
fn motion(t: f64) -> [f64; 2] {
    [0.2 * (2.0 * t).sin(), 0.4 * (2.0 * t).cos()]
}

/// Runs the joint at `1/DT` for `seconds`; `moving`: the reference is the motion laid on the
/// prediction grid each cycle, else the setpoint `(0.1, 0)`. Returns the position errors of
/// the last second.
fn run(c: &mut MpcController, moving: bool, seconds: f64) -> Vec<f64> {
    let mut x = if moving { motion(0.0) } else { [0.0, 0.0] };
    c.on_activate(&x, None).unwrap();
    let mut reference = vec![0.0; 2 * HORIZON];
    let mut u = [0.0];
    let cycles = (seconds / DT).round() as usize;
    let mut tail = Vec::new();
    for i in 0..cycles {
        let t = i as f64 * DT;
        for (k, r) in reference.chunks_mut(2).enumerate() {
            let at = if moving {
                motion(t + (k + 1) as f64 * DT)
            } else {
                [0.1, 0.0]
            };
            r.copy_from_slice(&at);
        }
        c.reference_writer().write(&reference).unwrap();
        let loaned = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        c.try_update(
            Duration::from_secs_f64(t),
            Duration::from_secs_f64(DT),
            loaned,
        )
        .unwrap();
        assert!(u[0].is_finite());
        let f = u[0] - GRAVITY;
        x = [x[0] + DT * x[1] + 0.5 * DT * DT * f, x[1] + DT * f];
        if i + 100 >= cycles {
            let want = if moving { motion(t + DT)[0] } else { 0.1 };
            tail.push(x[0] - want);
        }
    }
    tail
}

fn worst(errors: &[f64]) -> f64 {
    errors.iter().fold(0.0, |m, e| e.abs().max(m))
}

/// The worst error of the last second with `input_reference: none` and with `model`, 12 s each.
fn none_and_model(moving: bool) -> (f64, f64) {
    let worst_of = |extra: &str| worst(&run(&mut controller(extra).unwrap(), moving, 12.0));
    (worst_of(""), worst_of("input_reference: model\n"))
}

#[test]
fn the_model_input_reference_holds_a_setpoint_that_needs_an_effort_without_offset() {
    let (off, on) = none_and_model(false);
    println!("steady offset under gravity: none {off:.2e} rad, model {on:.2e} rad");
    assert!(off > 1e-3, "R should pull `none` short: {off:e}");
    // To the solver's accuracy: riccati's exact solve leaves ~1e-13, an interior point
    // (clarabel alone compiled in) ~1e-8.
    assert!(on < 1e-6, "`model` holds the setpoint: {on:e}");
}

#[test]
fn the_model_input_reference_follows_a_motion_closer() {
    let (off, on) = none_and_model(true);
    println!("peak error along the motion: none {off:.2e} rad, model {on:.2e} rad");
    assert!(on * 100.0 < off && on < 1e-4, "none {off:e}, model {on:e}");
}

#[test]
fn bad_input_references_are_refused_naming_the_field() {
    let e = controller("input_reference: gravity\n").unwrap_err();
    let text = e.to_string();
    assert!(text.contains("input_reference"), "{text}");
    assert!(text.contains("none or model"), "{text}");
    // An output-space reference: there is no state reference to follow.
    let e = controller("input_reference: model\nC_data: [1.0, 0.0]\nW_diag: [10.0]\n").unwrap_err();
    let text = e.to_string();
    assert!(text.contains("input_reference"), "{text}");
    assert!(text.contains("output-space"), "{text}");
}
