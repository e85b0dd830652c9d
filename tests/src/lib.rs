//! Fixtures shared by the cross-crate tests and benchmarks: every compiled-in QP backend behind
//! one constructor, the RRBot MPC problem (model linearised from its URDF), and random MPC
//! problems.
#![warn(missing_docs)]

pub mod cases;
pub mod general_cases;
pub mod stacked;

use model_urdf::{DerivativeMethod, RigidBodyModel};
use mpc_condense::{PredictionGrid, QpMpc};
use mpc_config::config::SolverKind;
use mpc_controller::backends::{available, qp_backend};
use mpc_traits::error::SolverError;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{FormulationKind, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

/// The RRBot description shipped by the `rrbot` crate.
pub const RRBOT_URDF: &str = include_str!("../../rrbot/description/rrbot.urdf");

/// A compiled-in backend, built through the controller's own backend factory
/// ([`mpc_controller::backends::qp_backend`]), so tests exercise exactly what users get.
#[derive(Clone, Copy)]
pub struct Backend {
    /// Name, as in the `solver` parameter.
    pub name: &'static str,
    kind: SolverKind,
}

impl Backend {
    /// Sets the backend up for a QP.
    pub fn make(&self, p: &QpProblem, s: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
        qp_backend(self.kind, p, s)
    }
}

/// Every QP backend compiled into this build: activeset, clarabel, and osqp with feature
/// `osqp` (the structured riccati solver is not a QP backend; its tests build it directly).
pub fn backends() -> Vec<Backend> {
    available()
        .into_iter()
        .filter(|kind| kind.is_qp_backend())
        .map(|kind| Backend {
            name: kind.name(),
            kind,
        })
        .collect()
}

/// Every MPC solver of this build on `c` with [`tight_settings`], by name: each QP backend on
/// the sparse form (`"clarabel (Sparse)"`), the active set on the condensed form too, and the
/// structured `"riccati"`. A solver that refuses the case (a DARE it cannot solve, a grid its
/// model does not resample to) is left out.
pub fn every_solver(c: &cases::Case, grid: PredictionGrid) -> Vec<(String, Box<dyn MpcSolver>)> {
    let settings = tight_settings();
    let mut out: Vec<(String, Box<dyn MpcSolver>)> = Vec::new();
    for b in backends() {
        for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
            if b.name != "activeset" && kind == FormulationKind::Condensed {
                continue;
            }
            let built = QpMpc::on_grid(Arc::new(c.model.clone()), &c.spec, kind, grid, |qp| {
                b.make(qp, &settings)
            });
            if let Ok(s) = built {
                out.push((format!("{} ({kind:?})", b.name), Box::new(s)));
            }
        }
    }
    let model = Arc::new(c.model.clone());
    if let Ok(s) = RiccatiMpc::new(model, &c.spec, grid, &settings, false) {
        out.push(("riccati".into(), Box::new(s)));
    }
    out
}

/// Panics unless `built` (names as [`every_solver`] gives them) holds the active set on the
/// condensed form, Clarabel on the sparse form and riccati: the solvers every build has, so that
/// a property checked over `built` cannot pass by building none of them. `context` goes into
/// the message.
pub fn assert_every_kind_built(built: &[String], context: &str) {
    for must in ["activeset (Condensed)", "clarabel (Sparse)", "riccati"] {
        assert!(
            built.iter().any(|n| n == must),
            "{context}: {must} not built (built: {built:?})"
        );
    }
}

/// Tight settings for agreement tests: each backend as accurate as it usefully gets.
pub fn tight_settings() -> QpSettings {
    QpSettings {
        eps_abs: 1e-8,
        eps_rel: 1e-8,
        max_iter: 20_000,
        polish: true,
        ..QpSettings::default()
    }
}

/// The RRBot linearised upright (q = 0) with the static-hold input, discretised at `dt`.
pub fn rrbot_model(dt: f64) -> LtiModel {
    let model = RigidBodyModel::from_urdf_str(RRBOT_URDF).expect("shipped URDF parses");
    model
        .linearize_static_hold(&[0.0, 0.0], DerivativeMethod::Analytic)
        .expect("upright linearisation")
        .discretize(dt)
        .expect("ZOH")
        .to_lti_model()
        .expect("finite model")
}

/// The original's RRBot problem (`seed` scenario values) at horizon `n`, with the given
/// terminal cost: Q = [100, 1, 100, 1], R = 0.1, S = 1, positions ±3.10 rad hard, velocities
/// ±5 rad/s soft (ρ₁ = 100, ρ₂ = 10), efforts ±3 N·m, effort rate ±10 N·m/s.
pub fn rrbot_spec(n: usize, dt: f64, terminal: TerminalCost) -> MpcSpec {
    MpcSpec {
        horizon: n,
        weights: Weights {
            q: vec![100.0, 1.0, 100.0, 1.0],
            r: vec![0.1, 0.1],
            s: vec![1.0, 1.0],
        },
        terminal,
        state_lower: vec![-3.1, -5.0, -3.1, -5.0],
        state_upper: vec![3.1, 5.0, 3.1, 5.0],
        soft_indices: vec![1, 3],
        slack: SlackPenalty {
            rho1: 100.0,
            rho2: 10.0,
        },
        input_lower: vec![-3.0, -3.0],
        input_upper: vec![3.0, 3.0],
        delta_lower: vec![-10.0 * dt, -10.0 * dt],
        delta_upper: vec![10.0 * dt, 10.0 * dt],
        general: Default::default(),
    }
}

/// The comma-separated numbers of the environment variable `name` (a benchmark's knob, e.g.
/// `MPC_BENCH_HORIZONS=20,50`), or `default` when it is unset; entries that do not parse
/// are skipped.
pub fn env_list<T: std::str::FromStr>(name: &str, default: Vec<T>) -> Vec<T> {
    std::env::var(name)
        .ok()
        .map(|v| v.split(',').filter_map(|s| s.trim().parse().ok()).collect())
        .unwrap_or(default)
}

/// A small deterministic generator (xorshift), so fixtures need no RNG crate.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// Seeded generator (a zero seed is replaced).
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * 0.5 * (self.uniform() + 1.0)
    }
}
