//! Every backend × formulation on random MPC problems: the same optimum (cost and first input)
//! where the problem is feasible, "infeasible" — never "solved" — where it is not.
//!
//! Tolerances, and why:
//! - Clarabel and the active-set solver are run at 1e-8: interior point to a 1e-8 duality gap,
//!   active set to machine precision on its working set. The cost is compared to 1e-6 relative.
//!   `u₀` is compared to 2e-4 absolute: with `R ≥ 0.1` the QP is strongly convex in `U` with
//!   modulus at least 2·0.1, so a cost error δ bounds the input error by √(δ / 0.1); at the
//!   interior point's δ ≈ 1e-8·(1 + |J|) that is ~3e-4 in the worst case (1.5e-5 seen).
//! - OSQP (feature `osqp`) is a first-order method; with polishing at 1e-8 it usually lands on
//!   the exact active set, but when polishing fails it stops at ADMM accuracy. It is compared at
//!   1e-4 relative cost and 1e-3 on `u₀`.

use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::cases::{random_case, Case};
use mpc_tests::{backends, tight_settings, Backend, Rng};
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::SolverStatus;
use nalgebra::DMatrix;
use proptest::prelude::*;
use std::sync::Arc;

struct Solved {
    status: SolverStatus,
    cost: f64,
    u0: Vec<f64>,
}

fn solve(c: &Case, backend: Backend, kind: FormulationKind) -> Solved {
    let settings = tight_settings();
    let mut mpc = QpMpc::new(Arc::new(c.model.clone()), &c.spec, kind, |qp| {
        backend.make(qp, &settings)
    })
    .unwrap_or_else(|e| panic!("{} {kind:?} setup: {e}", backend.name));
    let out = mpc
        .solve(&MpcInput {
            x0: &c.x0,
            reference: &c.reference,
            u_prev: &c.u_prev,
            first_step_scale: c.first_step_scale,
            input_reference: &[],
        })
        .unwrap();
    Solved {
        status: out.info.status,
        cost: out.cost,
        u0: mpc.inputs()[..c.spec.input_lower.len()].to_vec(),
    }
}

fn tolerances(name: &str) -> (f64, f64) {
    if name == "osqp" {
        (1e-4, 1e-3)
    } else {
        (1e-6, 2e-4)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn backends_and_formulations_agree(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 4]),
        nu in 1usize..3,
        n in 3usize..12,
        terminal in 0u8..3,
    ) {
        let c = random_case(seed, nx, nu, n, terminal);
        // DARE may legitimately refuse a random system (not stabilisable): skip those.
        if mpc_condense::Formulation::new(FormulationKind::Condensed, &c.model, &c.spec).is_err() {
            return Ok(());
        }
        let clarabel = backends().into_iter().find(|b| b.name == "clarabel").expect("clarabel is a default backend");
        let reference = solve(&c, clarabel, FormulationKind::Condensed);
        let infeasible = reference.status.is_infeasible();
        prop_assume!(infeasible || reference.status == SolverStatus::Solved);
        for b in backends() {
            for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
                let s = solve(&c, b, kind);
                if infeasible {
                    prop_assert!(s.status != SolverStatus::Solved,
                        "{} {kind:?} says solved where clarabel says {:?}", b.name, reference.status);
                    continue;
                }
                prop_assert!(s.status.is_optimal() || (b.name == "osqp" && s.status.is_early_stop()),
                    "{} {kind:?}: {:?}", b.name, s.status);
                let (tc, tu) = tolerances(b.name);
                prop_assert!((s.cost - reference.cost).abs() <= tc * (1.0 + reference.cost.abs()),
                    "{} {kind:?}: cost {} vs clarabel {}", b.name, s.cost, reference.cost);
                for (a, r) in s.u0.iter().zip(&reference.u0) {
                    prop_assert!((a - r).abs() <= tu, "{} {kind:?}: u0 {:?} vs {:?}", b.name, s.u0, reference.u0);
                }
                // The first move spans one control period: σ·Δ, not Δ.
                for j in 0..s.u0.len() {
                    let du = s.u0[j] - c.u_prev[j];
                    let (lo, hi) = (c.spec.delta_lower[j] * c.first_step_scale, c.spec.delta_upper[j] * c.first_step_scale);
                    prop_assert!(du >= lo - tu && du <= hi + tu,
                        "{} {kind:?}: u0 − u_prev = {du} outside σ·Δ = [{lo}, {hi}] (σ = {})", b.name, c.first_step_scale);
                }
            }
        }
    }

    /// A start the hard bounds cannot recover from: `x₁` is out of bounds whatever the input.
    #[test]
    fn infeasible_problems_are_never_reported_solved(seed in any::<u64>(), n in 2usize..10) {
        let mut g = Rng::new(seed);
        let dt = g.range(0.05, 0.2);
        let v0 = g.range(3.0, 6.0);
        let model = LtiModel::linear(
            DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]),
            DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]),
        ).unwrap();
        let spec = MpcSpec {
            horizon: n,
            weights: Weights { q: vec![1.0, 0.1], r: vec![0.1], s: vec![0.0] },
            terminal: TerminalCost::None,
            state_lower: vec![-1.0, -10.0],
            state_upper: vec![1.0, 10.0],
            soft_indices: vec![],
            slack: SlackPenalty { rho1: 1.0, rho2: 1.0 },
            input_lower: vec![-0.1],
            input_upper: vec![0.1],
            delta_lower: vec![f64::NEG_INFINITY],
            delta_upper: vec![f64::INFINITY],
            general: Default::default(),
        };
        // x₁ = 0.99 + dt·v0 ± dt²·0.05 > 1.
        let c = Case { model, spec, x0: vec![0.99, v0], reference: vec![0.0, 0.0], u_prev: vec![0.0], first_step_scale: 1.0 };
        for b in backends() {
            for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
                let s = solve(&c, b, kind);
                prop_assert!(s.status == SolverStatus::PrimalInfeasible || (b.name == "osqp" && !s.status.is_optimal()),
                    "{} {kind:?}: {:?}", b.name, s.status);
            }
        }
    }
}
