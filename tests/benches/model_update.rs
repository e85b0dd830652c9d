//! `cargo bench -p mpc-tests --bench model_update`: what a prediction model that changes every
//! cycle (`prediction_model: at_state | along_plan`) costs per cycle — re-condensing
//! (`Formulation::update_model`: Φ, Γ, w, G, the Hessian by the backward sweep, A's values) and
//! the backend taking the new matrices (`QpSolver::update_matrices`: the active set's Cholesky
//! and transformed rows), for the RRBot's, a UR5's and an xArm7's sizes at N = 20 and 50 (set `MPC_BENCH_HORIZONS`), with
//! effort, effort-rate and hard joint position/velocity bounds. Stage matrices alternate
//! between two random stage-varying models, so every update changes every value. Median and
//! p99 over `MPC_BENCH_CYCLES` (default 300) updates each; writes `target/bench-model-update.md`.

use mpc_condense::grid::PredictionGrid;
use mpc_condense::{Formulation, QpMpc};
use mpc_config::config::FormulationKind;
use mpc_tests::{backends, env_list, Backend};
use mpc_traits::model::{LtiModel, LtvModel, ModelBase};
use mpc_traits::mpc::{MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::QpSettings;
use nalgebra::{DMatrix, DVector};
use solver_riccati::RiccatiMpc;
use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// A stage-varying model of a `joints`-joint arm's shape: near-identity `A` (positions
/// integrate velocities), `B` acting on velocities, small drift; seeded.
fn arm_like(joints: usize, n: usize, seed: u64) -> LtvModel {
    let mut rng = mpc_tests::Rng::new(seed);
    let (nx, nu, dt) = (2 * joints, joints, 0.01);
    let stages = (0..n)
        .map(|_| {
            let mut a = DMatrix::identity(nx, nx);
            let mut b = DMatrix::zeros(nx, nu);
            for i in 0..joints {
                a[(2 * i, 2 * i + 1)] = dt;
                for j in 0..joints {
                    a[(2 * i + 1, 2 * j)] = dt * rng.range(-2.0, 2.0);
                    a[(2 * i + 1, 2 * j + 1)] += dt * rng.range(-0.5, 0.0);
                    b[(2 * i + 1, j)] = dt * rng.range(0.1, 2.0);
                    b[(2 * i, j)] = 0.5 * dt * b[(2 * i + 1, j)];
                }
            }
            let c = DVector::from_fn(nx, |_, _| dt * rng.range(-0.1, 0.1));
            LtiModel::new(a, b, c).expect("finite")
        })
        .collect();
    LtvModel::new(stages).expect("same sizes")
}

fn arm_spec(joints: usize, n: usize) -> MpcSpec {
    let nx = 2 * joints;
    MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx)
                .map(|i| if i % 2 == 0 { 1e4 } else { 1.0 })
                .collect(),
            r: vec![1e-3; joints],
            s: vec![1e-2; joints],
        },
        terminal: TerminalCost::ScaledQ(5.0),
        state_lower: (0..nx)
            .map(|i| if i % 2 == 0 { -TAU } else { -PI })
            .collect(),
        state_upper: (0..nx).map(|i| if i % 2 == 0 { TAU } else { PI }).collect(),
        soft_indices: vec![],
        slack: SlackPenalty {
            rho1: 0.0,
            rho2: 1.0,
        },
        input_lower: vec![-150.0; joints],
        input_upper: vec![150.0; joints],
        delta_lower: vec![-10.0; joints],
        delta_upper: vec![10.0; joints],
        general: Default::default(),
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn time_us(cycles: usize, mut f: impl FnMut(usize)) -> (f64, f64) {
    let mut t: Vec<f64> = (0..cycles)
        .map(|i| {
            let s = Instant::now();
            f(i);
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (percentile(&t, 0.5), percentile(&t, 0.99))
}

fn row(out: &mut String, label: &str, (median, p99): (f64, f64)) {
    let line = format!("| {label} | {median:.1} | {p99:.1} |");
    println!("{line}");
    let _ = writeln!(out, "{line}");
}

fn main() {
    let cycles: usize = std::env::var("MPC_BENCH_CYCLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let mut out = String::from("| variant | median µs | p99 µs |\n|---|---|---|\n");
    print!("{out}");
    let horizons: Vec<usize> = env_list("MPC_BENCH_HORIZONS", vec![20, 50]);
    let grid = PredictionGrid::with_first_interval(0.1).expect("valid");
    for (robot, joints) in [("RRBot", 2), ("UR5", 6), ("xArm7", 7)] {
        for &n in &horizons {
            let models = [arm_like(joints, n, 1), arm_like(joints, n, 2)];
            let spec = arm_spec(joints, n);
            for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
                let mut f =
                    Formulation::time_varying(kind, &models[0], &spec, grid).expect("builds");
                let label = format!("{robot} N={n} {} update_model", kind.name());
                let t = time_us(cycles, |i| f.update_model(&models[i % 2]).expect("update"));
                row(&mut out, &label, t);
            }
            let settings = QpSettings::default();
            let model: Arc<dyn ModelBase> = Arc::new(models[0].clone());
            let mut ric = RiccatiMpc::new(model, &spec, grid, &settings, true).expect("builds");
            let label = format!("{robot} N={n} riccati (structured: one factorisation)");
            let t = time_us(cycles, |i| {
                ric.update_model(&models[i % 2]).expect("update")
            });
            row(&mut out, &label, t);
            for backend in backends().into_iter().filter(active_set_or_clarabel) {
                let model: Arc<dyn ModelBase> = Arc::new(models[0].clone());
                let kind = FormulationKind::Condensed;
                let mut mpc =
                    QpMpc::time_varying(model, &spec, kind, grid, |qp| backend.make(qp, &settings))
                        .expect("builds");
                let label = format!(
                    "{robot} N={n} condensed + {} (formulation + backend)",
                    backend.name
                );
                let t = time_us(cycles, |i| {
                    mpc.update_model(&models[i % 2]).expect("update")
                });
                row(&mut out, &label, t);
            }
        }
    }
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-model-update.md");
    let _ = std::fs::write(path, out);
}

fn active_set_or_clarabel(b: &Backend) -> bool {
    b.name == "activeset" || b.name == "clarabel"
}
