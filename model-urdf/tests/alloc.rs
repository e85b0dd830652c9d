//! After the model and its workspaces are built, the dynamics and the kinematics allocate
//! nothing (their error paths included).
//!
//! Counted with `allocation-counter` (the workspace's allocation counter: per thread, inside
//! `measure` only). `count_total` is the allocations (a realloc counts as one),
//! `count_current` allocations minus frees: "nothing allocated, nothing freed" is both zero.

mod common;
use allocation_counter::{measure, AllocationInfo};
use common::*;
use model_urdf::example_robots as erd;
use model_urdf::{rk4_step, ChainOptions, FrameId, ReferenceFrame, RigidBodyModel, Rk4Workspace};
use mpc_traits::conformance::allocation_report::AllocationReport;
use mpc_traits::model::{Linearizer, LtvModel};
use nalgebra::DMatrix;

/// Runs every real-time entry point 100 times and returns the allocations counted.
fn count_allocations(model: &RigidBodyModel) -> AllocationInfo {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut rk = Rk4Workspace::new(model);
    let mut m = DMatrix::zeros(n, n);
    let (mut d1, mut d2, mut d3) = (m.clone(), m.clone(), m.clone());
    let mut q = vec![0.3; n];
    let mut qd = vec![-0.2; n];
    let tau = vec![0.1; n];
    let mut out = vec![0.0; n];
    let mut out2 = vec![0.0; n];
    let bad = vec![f64::NAN; n];
    let mut linearizer = model.linearizer();
    let mut stages = LtvModel::zeros(2 * n, n, 20).unwrap();
    let x = vec![0.2; 2 * n];
    let (q0, qd0) = (q.clone(), qd.clone());

    measure(|| {
        for _ in 0..100 {
            // From the same state each time: explicit RK4 at 1 ms diverges on the stiff xArm7.
            q.copy_from_slice(&q0);
            qd.copy_from_slice(&qd0);
            model
                .forward_dynamics(&mut ws, &q, &qd, &tau, &mut out)
                .unwrap();
            model
                .inverse_dynamics(&mut ws, &q, &qd, &out, &mut out2)
                .unwrap();
            model.mass_matrix(&mut ws, &q, &mut m).unwrap();
            model.inverse_mass_matrix(&mut ws, &q, &mut m).unwrap();
            model.gravity_torques(&mut ws, &q, &mut out).unwrap();
            model.bias_torques(&mut ws, &q, &qd, &mut out).unwrap();
            model.coriolis_torques(&mut ws, &q, &qd, &mut out).unwrap();
            model.kinetic_energy(&mut ws, &q, &qd).unwrap();
            model.potential_energy(&mut ws, &q).unwrap();
            model
                .forward_dynamics_derivatives(
                    &mut ws, &q, &qd, &tau, &mut out, &mut d1, &mut d2, &mut d3,
                )
                .unwrap();
            model
                .inverse_dynamics_derivatives(&mut ws, &q, &qd, &out2, &mut d1, &mut d2)
                .unwrap();
            rk4_step(model, &mut rk, &mut q, &mut qd, &tau, 1e-3).unwrap();
            // The error path allocates nothing either.
            assert!(model
                .forward_dynamics(&mut ws, &bad, &qd, &tau, &mut out)
                .is_err());
            assert!(rk4_step(model, &mut rk, &mut q, &mut qd, &bad, 1e-3).is_err());
            // The LTV linearizer at every Padé degree and with squarings (dt up to 1 s), and
            // its error paths.
            for (k, dt) in [1e-4, 1e-3, 1e-2, 0.1, 1.0].into_iter().enumerate() {
                linearizer
                    .linearize(&x, &tau, dt, stages.stage_mut(k))
                    .unwrap();
            }
            assert!(linearizer
                .linearize(&x[1..], &tau, 1e-2, stages.stage_mut(0))
                .is_err());
            assert!(linearizer
                .linearize(&x, &bad, 1e-2, stages.stage_mut(0))
                .is_err());
            assert!(linearizer
                .linearize(&x, &tau, f64::NAN, stages.stage_mut(0))
                .is_err());
        }
    })
}

/// Every kinematics query on every link frame, 100 times, after the workspace exists.
fn count_kinematics_allocations(model: &RigidBodyModel) -> AllocationInfo {
    let n = model.dof();
    let frames: Vec<FrameId> = model
        .frame_names()
        .map(|f| model.frame_id(f).unwrap())
        .collect();
    let mut ws = model.kinematics_workspace();
    let mut fresh = model.kinematics_workspace();
    let mut jac = DMatrix::zeros(6, n);
    let mut wrong = DMatrix::zeros(6, n + 1);
    let (q, qd, qdd) = (vec![0.3; n], vec![-0.2; n], vec![0.1; n]);
    let bad = vec![f64::NAN; n];
    let lwa = ReferenceFrame::LocalWorldAligned;
    measure(|| {
        for _ in 0..100 {
            // Refused (so nothing computed), then positions only: typed errors, no allocation.
            assert!(model.forward_kinematics(&mut fresh, &bad).is_err());
            assert!(model.frame_placement(&fresh, frames[0]).is_err());
            model.forward_kinematics(&mut fresh, &q).unwrap();
            assert!(model.frame_velocity(&fresh, frames[0], lwa).is_err());
            model
                .forward_kinematics_with_rates(&mut ws, &q, &qd, Some(&qdd))
                .unwrap();
            model
                .forward_kinematics_with_rates(&mut ws, &q, &qd, None)
                .unwrap();
            for &f in &frames {
                for rf in [lwa, ReferenceFrame::Local] {
                    model.frame_jacobian(&ws, f, rf, &mut jac).unwrap();
                    model.frame_velocity(&ws, f, rf).unwrap();
                    model.frame_classical_acceleration(&ws, f, rf).unwrap();
                }
                model.frame_placement(&ws, f).unwrap();
                model.frame_velocity_derivative(&ws, f, &mut jac).unwrap();
                assert!(model.frame_jacobian(&ws, f, lwa, &mut wrong).is_err());
            }
        }
    })
}

fn main() {
    let mut models = vec![
        ("rrbot".to_string(), rrbot()),
        ("general_chain".to_string(), general_chain(0.3)),
    ];
    // Real arms (stiff ones too), under the workspace's policy for a missing reference.
    for urdf in [erd::UR5, erd::XARM7, erd::PANDA] {
        if let Some(model) = erd::load(urdf, &ChainOptions::default()) {
            models.push((urdf.to_string(), model));
        }
    }
    type Count = fn(&RigidBodyModel) -> AllocationInfo;
    let checks: [(&str, Count); 2] = [
        ("dynamics_allocate_nothing_after_build", count_allocations),
        (
            "kinematics_allocate_nothing_after_build",
            count_kinematics_allocations,
        ),
    ];
    let mut report = AllocationReport::new();
    for (name, model) in &models {
        for (check, count) in checks {
            let stats = count(model);
            let name = format!("{check}::{name}");
            report.check(&name, stats.count_total, stats.count_current, &stats);
        }
    }
    report.finish();
}
