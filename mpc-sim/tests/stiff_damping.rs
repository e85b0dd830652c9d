//! The plant survives real URDFs: xArm7's last joint (damping rate ~1.5·10⁴ s⁻¹) and the Z1
//! at a 1 ms physics step, checked against a reference integration at a tight step.

use model_urdf::example_robots::{self as erd, installed};
use model_urdf::{rk4_step, RigidBodyModel, Rk4Workspace};
use mpc_sim::plant::Plant;

fn model(relative: &str) -> Option<RigidBodyModel> {
    let path = installed(relative)?;
    Some(RigidBodyModel::from_urdf_file(path).unwrap())
}

/// A motion well inside the joint limits: start at mid-range with the last joints spinning,
/// under a constant effort of a fifth of each joint's limit plus the gravity hold.
fn setup(model: &RigidBodyModel) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q0 = model.chain().mid_range();
    let n = model.dof();
    let mut qd0 = vec![0.0; n];
    qd0[n - 1] = 2.0;
    qd0[n - 2] = -1.0;
    let hold = model.static_hold(&q0).unwrap();
    let limits = model.chain().effort_limits().unwrap();
    let tau = (0..n)
        .map(|i| hold[i] + 0.02 * limits[i] * if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    (q0, qd0, tau)
}

/// Plain RK4 at a fixed step (the reference at a tight step, or the naive plant at 1 ms).
fn plain_rk4(
    model: &RigidBodyModel,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    dt: f64,
    t: f64,
) -> bool {
    let mut ws = Rk4Workspace::new(model);
    for _ in 0..(t / dt).round() as usize {
        if rk4_step(model, &mut ws, q, qd, tau, dt).is_err() {
            return false;
        }
        if q.iter()
            .chain(qd.iter())
            .any(|x| !x.is_finite() || x.abs() > 1e6)
        {
            return false;
        }
    }
    true
}

fn check_against_reference(relative: &str, expect_substeps: std::ops::RangeInclusive<usize>) {
    let Some(model) = model(relative) else { return };
    let (q0, qd0, tau) = setup(&model);
    let duration = 0.3;
    // The naive plant: RK4 at 1 ms diverges.
    let (mut q, mut qd) = (q0.clone(), qd0.clone());
    assert!(
        !plain_rk4(&model, &mut q, &mut qd, &tau, 1e-3, duration),
        "{relative}: plain RK4 at 1 ms was expected to diverge"
    );
    // Reference: RK4 at 10 µs (hλ ≈ 0.15 for xArm7).
    let (mut q_ref, mut qd_ref) = (q0.clone(), qd0.clone());
    assert!(plain_rk4(
        &model,
        &mut q_ref,
        &mut qd_ref,
        &tau,
        1e-5,
        duration
    ));
    // The plant at 1 ms.
    let mut plant = Plant::new(model.clone(), 1e-3, &q0, &qd0).unwrap();
    plant.set_effort(&tau).unwrap();
    assert_eq!(plant.saturations(), 0);
    let mut most = 0;
    for _ in 0..(duration / 1e-3).round() as usize {
        plant.advance().unwrap();
        most = most.max(plant.substeps());
    }
    assert_eq!(plant.stop_hits(), 0, "the motion must stay off the stops");
    assert!(
        expect_substeps.contains(&most),
        "{relative}: {most} substeps"
    );
    let dq = plant
        .position()
        .iter()
        .zip(&q_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let dv = plant
        .velocity()
        .iter()
        .zip(&qd_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{relative}: {most} substeps, |Δq| {dq:.2e} rad, |Δq̇| {dv:.2e} rad/s after {duration} s"
    );
    assert!(
        dq < 1e-6 && dv < 1e-5,
        "{relative}: |Δq| {dq:e}, |Δq̇| {dv:e}"
    );
}

#[test]
fn xarm7_at_1ms_matches_a_tight_reference() {
    check_against_reference(erd::XARM7, 5..=60);
}

#[test]
fn z1_at_1ms_matches_a_tight_reference() {
    check_against_reference(erd::Z1, 2..=30);
}
