//! Long RK4 runs: energy is conserved without damping, and dissipated exactly as
//! `−q̇ᵀ D q̇` with it.

mod common;
use common::*;
use model_urdf::{rk4_step, RigidBodyModel, Rk4Workspace};

fn energy(model: &RigidBodyModel, q: &[f64], qd: &[f64]) -> f64 {
    let mut ws = model.workspace();
    model.kinetic_energy(&mut ws, q, qd).unwrap() + model.potential_energy(&mut ws, q).unwrap()
}

fn run_conservation(model: &RigidBodyModel, q0: &[f64], qd0: &[f64], seconds: f64, dt: f64) -> f64 {
    let mut rk = Rk4Workspace::new(model);
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let tau = vec![0.0; model.dof()];
    let e0 = energy(model, &q, &qd);
    let mut worst: f64 = 0.0;
    let steps = (seconds / dt).round() as usize;
    for _ in 0..steps {
        rk4_step(model, &mut rk, &mut q, &mut qd, &tau, dt).unwrap();
        worst = worst.max((energy(model, &q, &qd) - e0).abs());
    }
    worst
}

#[test]
fn undamped_rrbot_conserves_energy_over_a_long_run() {
    let model = rrbot_undamped();
    // Released near upright: the double pendulum falls and tumbles chaotically for 20 s,
    // 20 000 RK4 steps at 1 kHz.
    let drift = run_conservation(&model, &[0.2, -0.1], &[0.0, 0.5], 20.0, 1e-3);
    // Energy scale: ~2·9.81·1.8 ≈ 35 J swings between kinetic and potential.
    assert!(drift < 1e-6, "energy drift {drift:e} J");
}

#[test]
fn undamped_general_chain_conserves_energy() {
    let model = general_chain(0.0);
    let drift = run_conservation(&model, &[0.5, 0.1, -1.0], &[1.0, 0.2, -2.0], 5.0, 5e-4);
    assert!(drift < 1e-7, "energy drift {drift:e} J");
}

#[test]
fn energy_error_shrinks_at_fourth_order() {
    let model = rrbot_undamped();
    let e1 = run_conservation(&model, &[1.0, 0.5], &[0.0, 0.0], 1.0, 0.01);
    let e2 = run_conservation(&model, &[1.0, 0.5], &[0.0, 0.0], 1.0, 0.005);
    let ratio = e1 / e2;
    assert!((8.0..40.0).contains(&ratio), "ratio {ratio} (16 expected)");
}

#[test]
fn damping_dissipates_exactly_its_power() {
    // dE/dt = −Σ dᵢ q̇ᵢ²: integrate the dissipated power alongside and compare.
    let model = rrbot();
    let mut rk = Rk4Workspace::new(&model);
    let (mut q, mut qd) = (vec![0.2, -0.1], vec![0.0, 0.5]);
    let e0 = energy(&model, &q, &qd);
    let dt = 1e-3;
    let mut dissipated = 0.0;
    for _ in 0..5000 {
        let p0: f64 = qd.iter().map(|v| DAMPING * v * v).sum();
        rk4_step(&model, &mut rk, &mut q, &mut qd, &[0.0, 0.0], dt).unwrap();
        let p1: f64 = qd.iter().map(|v| DAMPING * v * v).sum();
        dissipated += 0.5 * dt * (p0 + p1);
    }
    let e1 = energy(&model, &q, &qd);
    assert!(
        dissipated > 1.0,
        "the arm fell and lost energy: {dissipated} J"
    );
    // Trapezoidal quadrature of the power: error O(dt²).
    assert!(
        (e0 - e1 - dissipated).abs() < 1e-3 * dissipated,
        "{e0} {e1} {dissipated}"
    );
}

#[test]
fn rk4_step_rejects_bad_input_and_leaves_state_untouched() {
    let model = rrbot();
    let mut rk = Rk4Workspace::new(&model);
    let (mut q, mut qd) = (vec![0.1, 0.2], vec![0.3, 0.4]);
    assert!(rk4_step(&model, &mut rk, &mut q, &mut qd, &[f64::NAN, 0.0], 1e-3).is_err());
    assert!(rk4_step(&model, &mut rk, &mut q, &mut qd, &[0.0], 1e-3).is_err());
    assert!(rk4_step(&model, &mut rk, &mut q, &mut qd, &[0.0, 0.0], 0.0).is_err());
    assert!(rk4_step(&model, &mut rk, &mut q, &mut qd, &[0.0, 0.0], f64::NAN).is_err());
    assert_eq!((q, qd), (vec![0.1, 0.2], vec![0.3, 0.4]));
}
