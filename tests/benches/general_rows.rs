//! `cargo bench -p mpc-tests --bench general_rows`: the structured Riccati solver on a
//! UR5-sized problem (nx = 12, nu = 6) with 12 general rows per stage, at N = 50, 100, 200 —
//! how one cycle's cost grows with the horizon when general rows enter its active set — and the
//! condensed active set beside it at the smallest horizon for scale.
//!
//! The model: six joints, each a double integrator (`dt = 10 ms`) with a weak random coupling
//! of the accelerations. The rows, on every stage: the six differences of neighbouring joint
//! positions (`q_i − q_{i+1}` within ±0.3 rad, the last against joint 1; four soft) and six
//! velocity–effort rows (`q̇_i + 0.05 u_i` within ±1.5, hard). Two references
//! (`MPC_BENCH_REFERENCE`):
//!
//! - `steps` (default): every 5 s the joints swap between two configurations inside the
//!   bands (every neighbouring difference within ±0.25 rad); rows bind during each transient
//!   only, and a plan of at most 2 s sees at most one flip — the usual way constraints bind;
//! - `sine`: a 0.5 rad, 0.5 Hz sine on every joint with phases that spread them beyond the
//!   bands, so that rows are active over a fixed fraction of every horizon: the working set
//!   grows with `N`, and with it the hot start's rebuild of its factor (one solve per member).
//!
//! Beside each riccati horizon, the same with new row values every cycle (`update_general`:
//! every stage's bands and effort coefficients moving, handed over before each solve, the
//! update inside the timed cycle) — what rows linearised along the plan cost.
//!
//! Closed loop on the model; per-cycle wall times (median, p99) after a warm-up, variants
//! interleaved in rounds. `MPC_BENCH_CYCLES` sets the measured cycles (default 1000),
//! `MPC_BENCH_HORIZONS` the horizons (default `50,100,200`). Writes the Markdown table to
//! stdout and `target/bench-general-rows.md`.

use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::{backends, env_list, Rng};
use mpc_traits::model::{LtiModel, ModelBase};
use mpc_traits::mpc::{MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::QpSettings;
use mpc_traits::terms::{GeneralRows, GeneralTerms, PerStage, SoftRow};
use nalgebra::{DMatrix, DVector};
use solver_riccati::RiccatiMpc;
use std::sync::Arc;
use std::time::Instant;

const JOINTS: usize = 6;
const DT: f64 = 0.01;
const WARMUP: usize = 100;
const ROUND: usize = 100;

fn model() -> LtiModel {
    let (nx, nu) = (2 * JOINTS, JOINTS);
    let mut g = Rng::new(12);
    let mut a = DMatrix::identity(nx, nx);
    let mut b = DMatrix::zeros(nx, nu);
    for i in 0..JOINTS {
        a[(2 * i, 2 * i + 1)] = DT;
        for j in 0..JOINTS {
            let m = if i == j {
                1.0
            } else {
                0.05 * g.range(-1.0, 1.0)
            };
            b[(2 * i, j)] = 0.5 * DT * DT * m;
            b[(2 * i + 1, j)] = DT * m;
        }
    }
    LtiModel::new(a, b, DVector::zeros(nx)).expect("finite model")
}

fn spec(n: usize) -> MpcSpec {
    let (nx, nu) = (2 * JOINTS, JOINTS);
    let mut g = DMatrix::zeros(2 * JOINTS, nx);
    let mut h = DMatrix::zeros(2 * JOINTS, nu);
    for i in 0..JOINTS {
        g[(i, 2 * i)] = 1.0;
        g[(i, 2 * ((i + 1) % JOINTS))] = -1.0;
        g[(JOINTS + i, 2 * i + 1)] = 1.0;
        h[(JOINTS + i, i)] = 0.05;
    }
    let band = |a: f64, b: f64| {
        (0..2 * JOINTS)
            .map(|r| if r < JOINTS { a } else { b })
            .collect()
    };
    MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx)
                .map(|i| if i % 2 == 0 { 100.0 } else { 1.0 })
                .collect(),
            r: vec![0.01; nu],
            s: vec![0.1; nu],
        },
        terminal: TerminalCost::ScaledQ(10.0),
        state_lower: vec![f64::NEG_INFINITY; nx],
        state_upper: vec![f64::INFINITY; nx],
        soft_indices: vec![],
        slack: SlackPenalty {
            rho1: 100.0,
            rho2: 10.0,
        },
        input_lower: vec![-20.0; nu],
        input_upper: vec![20.0; nu],
        delta_lower: vec![f64::NEG_INFINITY; nu],
        delta_upper: vec![f64::INFINITY; nu],
        general: GeneralTerms {
            rows: Some(GeneralRows {
                g: PerStage::same(g),
                h: Some(PerStage::same(h)),
                lower: PerStage::same(band(-0.3, -1.5)),
                upper: PerStage::same(band(0.3, 1.5)),
                soft: (0..4)
                    .map(|row| SoftRow {
                        row,
                        l1: 100.0,
                        l2: 10.0,
                    })
                    .collect(),
            }),
            ..Default::default()
        },
    }
}

/// Which solver a variant runs, and whether its rows take new values every cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Riccati,
    /// riccati with every stage's bands and velocity–effort coefficients replaced before each
    /// solve (`update_general`), as rows linearised along a plan are.
    RiccatiMoving,
    ActiveSet,
}

struct Variant {
    label: String,
    n: usize,
    mpc: Box<dyn MpcSolver>,
    /// The per-stage terms a moving variant rewrites and hands over each cycle.
    moving: Option<GeneralTerms>,
    x: Vec<f64>,
    u: Vec<f64>,
    t: usize,
    times_us: Vec<f64>,
    iterations: Vec<f64>,
    failures: usize,
}

impl Variant {
    fn new(n: usize, kind: Kind) -> Self {
        let model = Arc::new(model());
        let mut spec = spec(n);
        let moving = (kind == Kind::RiccatiMoving).then(|| {
            spec.general = spec.general.per_stage(n);
            spec.general.clone()
        });
        let settings = QpSettings {
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            ..QpSettings::default()
        };
        let (label, mpc): (String, Box<dyn MpcSolver>) = if kind == Kind::ActiveSet {
            let b = backends()
                .into_iter()
                .find(|b| b.name == "activeset")
                .expect("activeset");
            let kind = FormulationKind::Condensed;
            let m = QpMpc::new(model, &spec, kind, |p| b.make(p, &settings)).expect("builds");
            ("activeset / condensed".into(), Box::new(m))
        } else {
            let m = RiccatiMpc::new(model, &spec, Default::default(), &settings, false)
                .expect("builds");
            let label = if moving.is_some() {
                "riccati, new row values each cycle"
            } else {
                "riccati / structured"
            };
            (label.into(), Box::new(m))
        };
        Self {
            label,
            n,
            mpc,
            moving,
            x: vec![0.0; 2 * JOINTS],
            u: vec![0.0; JOINTS],
            t: 0,
            times_us: Vec::new(),
            iterations: Vec::new(),
            failures: 0,
        }
    }

    fn cycle(&mut self, r: &mut [f64], model: &LtiModel, measure: bool, sine: bool) {
        for k in 0..self.n {
            let time = (self.t + k + 1) as f64 * DT;
            for i in 0..JOINTS {
                r[k * 2 * JOINTS + 2 * i] = if sine {
                    let phase = i as f64 * std::f64::consts::PI / 3.0;
                    0.5 * (std::f64::consts::TAU * 0.5 * time + phase).sin()
                } else {
                    // Every neighbouring difference (the last against joint 1 too) within
                    // ±0.25, inside the ±0.3 bands; flipped every 5 s, longer than the longest
                    // horizon measured (N·dt = 2 s), so that a plan sees at most one flip.
                    const SHAPE: [f64; JOINTS] = [-1.0, 0.0, 1.0, 1.0, 0.0, -1.0];
                    let flipped = (time / 5.0) as usize % 2 == 1;
                    0.25 * SHAPE[i] * if flipped { -1.0 } else { 1.0 }
                };
                r[k * 2 * JOINTS + 2 * i + 1] = 0.0;
            }
        }
        let t0 = Instant::now();
        if let Some(terms) = self.moving.as_mut() {
            breathe(terms, self.t);
            self.mpc.update_general(terms).expect("same structure");
        }
        let out = self
            .mpc
            .solve(&MpcInput {
                x0: &self.x,
                reference: r,
                u_prev: &self.u,
                first_step_scale: 1.0,
                input_reference: &[],
            })
            .expect("valid input");
        let us = t0.elapsed().as_secs_f64() * 1e6;
        if measure {
            self.times_us.push(us);
            self.iterations.push(f64::from(out.info.iterations));
            self.failures += usize::from(!out.info.status.is_optimal());
        }
        self.u.copy_from_slice(&self.mpc.inputs()[..JOINTS]);
        let st = model.stage(0);
        let next =
            st.a * DVector::from_column_slice(&self.x) + st.b * DVector::from_column_slice(&self.u);
        self.x.copy_from_slice(next.as_slice());
        self.t += 1;
    }
}

/// Cycle `t`'s values: each stage's position bands widen and narrow by 5 % and the effort
/// coefficient of the velocity–effort rows moves by 10 %, with the stage's time.
fn breathe(terms: &mut GeneralTerms, t: usize) {
    let rows = terms.rows.as_mut().expect("rows");
    for (k, (lo, hi)) in rows
        .lower
        .values_mut()
        .iter_mut()
        .zip(rows.upper.values_mut())
        .enumerate()
    {
        let phase = ((t + k) as f64 * DT).sin();
        for r in 0..JOINTS {
            (lo[r], hi[r]) = (-0.3 * (1.0 + 0.05 * phase), 0.3 * (1.0 + 0.05 * phase));
        }
    }
    let h = rows.h.as_mut().expect("H");
    for (k, hk) in h.values_mut().iter_mut().enumerate() {
        let phase = ((t + k) as f64 * DT).cos();
        for i in 0..JOINTS {
            hk[(JOINTS + i, i)] = 0.05 * (1.0 + 0.1 * phase);
        }
    }
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let i = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

fn main() {
    let cycles: usize = std::env::var("MPC_BENCH_CYCLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let horizons: Vec<usize> = env_list("MPC_BENCH_HORIZONS", vec![50, 100, 200]);
    let reference = std::env::var("MPC_BENCH_REFERENCE").unwrap_or_else(|_| "steps".into());
    let sine = match reference.as_str() {
        "steps" => false,
        "sine" => true,
        other => panic!("MPC_BENCH_REFERENCE: `{other}` is not steps | sine"),
    };
    let model = model();
    let mut variants: Vec<Variant> = horizons
        .iter()
        .flat_map(|&n| {
            [
                Variant::new(n, Kind::Riccati),
                Variant::new(n, Kind::RiccatiMoving),
            ]
        })
        .collect();
    variants.push(Variant::new(horizons[0], Kind::ActiveSet));
    for v in &mut variants {
        let mut r = vec![0.0; 2 * JOINTS * v.n];
        for _ in 0..WARMUP {
            v.cycle(&mut r, &model, false, sine);
        }
    }
    let mut done = 0;
    while done < cycles {
        let chunk = ROUND.min(cycles - done);
        for v in &mut variants {
            let mut r = vec![0.0; 2 * JOINTS * v.n];
            for _ in 0..chunk {
                v.cycle(&mut r, &model, true, sine);
            }
        }
        done += chunk;
    }
    let base = quantile(&variants[0].times_us, 0.5);
    let mut out = format!(
        "UR5-sized (nx 12, nu 6), 12 general rows per stage (4 soft), reference `{reference}`, {cycles} measured cycles per variant after {WARMUP} warm-up, closed loop.\n\n\
         | solver | N | median µs | p99 µs | median iterations | not optimal | median / riccati at N = {} |\n|---|---:|---:|---:|---:|---:|---:|\n",
        horizons[0]
    );
    for v in &variants {
        let med = quantile(&v.times_us, 0.5);
        out.push_str(&format!(
            "| {} | {} | {:.1} | {:.1} | {:.0} | {} | {:.2} |\n",
            v.label,
            v.n,
            med,
            quantile(&v.times_us, 0.99),
            quantile(&v.iterations, 0.5),
            v.failures,
            med / base
        ));
    }
    print!("{out}");
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-general-rows.md");
    let _ = std::fs::write(path, &out);
}
