//! Soft constraints on the RRBot problem: slacks are zero while the soft bounds hold and
//! positive when they must be violated, with every backend.

use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::{backends, rrbot_model, rrbot_spec, tight_settings};
use mpc_traits::mpc::{MpcInput, MpcSolver, TerminalCost};
use std::sync::Arc;

fn slacks_for(x0: [f64; 4]) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for b in backends() {
        for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
            let s = tight_settings();
            let mut mpc = QpMpc::new(
                Arc::new(rrbot_model(0.01)),
                &rrbot_spec(20, 0.01, TerminalCost::Dare),
                kind,
                |qp| b.make(qp, &s),
            )
            .unwrap();
            let o = mpc
                .solve(&MpcInput {
                    x0: &x0,
                    reference: &[0.0; 4],
                    u_prev: &[0.0, 0.0],
                    first_step_scale: 1.0,
                    input_reference: &[],
                })
                .unwrap();
            assert!(
                o.info.status.is_optimal(),
                "{} {kind:?}: {:?}",
                b.name,
                o.info.status
            );
            let max = mpc.slacks().iter().copied().fold(0.0, f64::max);
            out.push((format!("{} {kind:?}", b.name), max));
        }
    }
    out
}

#[test]
fn slack_is_zero_when_soft_bounds_are_inactive() {
    for (name, max) in slacks_for([0.02, 0.5, -0.01, -0.3]) {
        assert!(max < 1e-6, "{name}: max slack {max}");
    }
}

#[test]
fn slack_is_positive_when_a_soft_bound_must_be_violated() {
    // Joint 1 starts at 6 rad/s against a 5 rad/s soft bound: efforts of ±3 N·m cannot brake
    // it within one 10 ms step, so ε at step 1 must be about 1.
    for (name, max) in slacks_for([0.0, 6.0, 0.0, 0.0]) {
        assert!(max > 0.5, "{name}: max slack {max}");
    }
}
