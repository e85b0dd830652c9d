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
use mpc_tests::{backends, tight_settings, Backend, Rng};
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::SolverStatus;
use nalgebra::DMatrix;
use proptest::prelude::*;
use std::sync::Arc;

#[derive(Debug, Clone)]
struct Case {
    model: LtiModel,
    spec: MpcSpec,
    x0: Vec<f64>,
    reference: Vec<f64>,
    u_prev: Vec<f64>,
    /// Control period / dt (the first rate row's scale): at, above or below 1.
    first_step_scale: f64,
}

/// Random controllable systems (scaled random A with spectral radius around 1, random B),
/// random weights, bounds (odd states soft), a start inside the hard bounds, a control period
/// from a tenth of the prediction step to twice it.
fn random_case(seed: u64, nx: usize, nu: usize, n: usize, terminal: u8) -> Case {
    let mut g = Rng::new(seed);
    let mut a = DMatrix::from_fn(nx, nx, |_, _| g.uniform());
    let rho = a
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    a *= g.range(0.8, 1.1) / rho.max(1e-3);
    let b = DMatrix::from_fn(nx, nu, |_, _| g.uniform());
    let model = LtiModel::linear(a, b).unwrap();
    let hi: Vec<f64> = (0..nx).map(|_| g.range(1.0, 3.0)).collect();
    let umax: Vec<f64> = (0..nu).map(|_| g.range(0.5, 2.0)).collect();
    let rate: Vec<f64> = (0..nu).map(|_| g.range(0.2, 1.0)).collect();
    let spec = MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx).map(|_| g.range(0.1, 10.0)).collect(),
            r: (0..nu).map(|_| g.range(0.1, 1.0)).collect(),
            s: (0..nu).map(|_| g.range(0.0, 1.0)).collect(),
        },
        terminal: match terminal {
            0 => TerminalCost::None,
            1 => TerminalCost::ScaledQ(5.0),
            _ => TerminalCost::Dare,
        },
        state_lower: hi.iter().map(|h| -h).collect(),
        state_upper: hi.clone(),
        soft_indices: (0..nx).filter(|i| i % 2 == 1).collect(),
        slack: SlackPenalty {
            rho1: 50.0,
            rho2: 5.0,
        },
        input_lower: umax.iter().map(|u| -u).collect(),
        input_upper: umax.clone(),
        delta_lower: rate.iter().map(|r| -r).collect(),
        delta_upper: rate,
    };
    Case {
        x0: hi.iter().map(|h| g.range(-0.6, 0.6) * h).collect(),
        reference: (0..nx * n).map(|_| g.range(-1.0, 1.0)).collect(),
        u_prev: umax.iter().map(|u| g.range(-0.9, 0.9) * u).collect(),
        first_step_scale: match g.range(0.0, 3.0) {
            s if s < 1.0 => 1.0,
            s if s < 2.0 => g.range(0.1, 1.0),
            _ => g.range(1.0, 2.0),
        },
        model,
        spec,
    }
}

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
