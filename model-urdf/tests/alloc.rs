//! After the model and its workspaces are built, the dynamics allocate nothing.
//!
//! Counted with `allocation-counter` (the workspace's allocation counter: per thread, inside
//! `measure` only). `count_total` is the allocations (a realloc counts as one),
//! `count_current` allocations minus frees: "nothing allocated, nothing freed" is both zero.

mod common;
use allocation_counter::{measure, AllocationInfo};
use common::*;
use model_urdf::{rk4_step, RigidBodyModel, Rk4Workspace};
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

    measure(|| {
        for _ in 0..100 {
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
        }
    })
}

fn main() {
    let mut failed = 0;
    for (name, model) in [("rrbot", rrbot()), ("general_chain", general_chain(0.3))] {
        let stats = count_allocations(&model);
        let ok = stats.count_total == 0 && stats.count_current == 0;
        println!(
            "test dynamics_allocate_nothing_after_build::{name} ... {}",
            if ok { "ok" } else { "FAILED" }
        );
        if !ok {
            println!("  {stats:?}");
            failed += 1;
        }
    }
    println!(
        "\ntest result: {}. {} passed; {failed} failed; 0 ignored; 0 measured; 0 filtered out\n",
        if failed == 0 { "ok" } else { "FAILED" },
        2 - failed
    );
    if failed > 0 {
        std::process::exit(1);
    }
}
