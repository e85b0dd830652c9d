//! `cargo bench -p mpc-tests`: one MPC cycle (QP refresh + warm start + solve) for the RRBot
//! problem, every backend × formulation and the structured Riccati solver, at N = 20, 50, 100, in closed loop on the linearised
//! model tracking the demo's sine (0.05 rad, 0.5 Hz, both joints, reference preview, DARE
//! terminal weight).
//!
//! Per-cycle wall times are recorded (not averaged), so the table shows median and p99; each
//! variant runs `CYCLES` measured cycles after `WARMUP` unmeasured ones, variants interleaved in
//! rounds so that machine noise spreads over all of them. Writes the Markdown table to
//! `target/bench-cycle.md` as well as stdout. Set `MPC_BENCH_CYCLES` to change the count,
//! `MPC_BENCH_HORIZONS` (e.g. `20,50,100,200`) the horizons and `MPC_BENCH_ONLY` (e.g.
//! `activeset,riccati`) the solvers; `MPC_BENCH_PLOT=FILE.png` draws median and p99 against `N`
//! per solver (log–log).

use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::{backends, env_list, rrbot_model, rrbot_spec, Backend};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{MpcInput, MpcSolver, TerminalCost};
use mpc_traits::solver::QpSettings;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;
use std::time::Instant;

const WARMUP: usize = 200;
const ROUND: usize = 250;

struct Variant {
    label: String,
    n: usize,
    mpc: Box<dyn MpcSolver>,
    x: Vec<f64>,
    u: Vec<f64>,
    t: usize,
    times_us: Vec<f64>,
    iterations: Vec<f64>,
    failures: usize,
}

fn reference(n: usize, t: usize, dt: f64, out: &mut [f64]) {
    for k in 0..n {
        let s = 0.05 * (std::f64::consts::TAU * 0.5 * (t + k + 1) as f64 * dt).sin();
        out[k * 4..k * 4 + 4].copy_from_slice(&[s, 0.0, s, 0.0]);
    }
}

impl Variant {
    fn new(n: usize, backend: Option<(Backend, FormulationKind)>) -> Self {
        let dt = 0.01;
        let model = Arc::new(rrbot_model(dt));
        let spec = rrbot_spec(n, dt, TerminalCost::Dare);
        let settings = QpSettings {
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            ..QpSettings::default()
        };
        let (label, mpc): (String, Box<dyn MpcSolver>) = match backend {
            Some((backend, kind)) => (
                format!("{} / {}", backend.name, kind.name()),
                Box::new(
                    QpMpc::new(model, &spec, kind, |qp| backend.make(qp, &settings))
                        .expect("RRBot QP builds"),
                ),
            ),
            None => (
                "riccati / structured".into(),
                Box::new(
                    RiccatiMpc::new(model, &spec, Default::default(), &settings, false)
                        .expect("RRBot structured solver builds"),
                ),
            ),
        };
        Self {
            label,
            n,
            mpc,
            x: vec![0.0; 4],
            u: vec![0.0; 2],
            t: 0,
            times_us: Vec::new(),
            iterations: Vec::new(),
            failures: 0,
        }
    }

    fn cycle(&mut self, r: &mut [f64], model: &mpc_traits::model::LtiModel, measure: bool) {
        reference(self.n, self.t, 0.01, r);
        let t0 = Instant::now();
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
            self.iterations.push(out.info.iterations as f64);
            if !out.info.status.is_optimal() {
                self.failures += 1;
            }
        }
        self.u.copy_from_slice(&self.mpc.inputs()[..2]);
        let st = model.stage(0);
        let x = nalgebra::DVector::from_column_slice(&self.x);
        let u = nalgebra::DVector::from_column_slice(&self.u);
        let next = st.a * x + st.b * u + st.c;
        self.x.copy_from_slice(next.as_slice());
        self.t += 1;
    }
}

/// A variant's label with its (N, median) and (N, p99) points, for the plot.
type Curve = (String, Vec<(f64, f64)>, Vec<(f64, f64)>);

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    // Nearest-rank quantile.
    let i = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

fn main() {
    let cycles: usize = std::env::var("MPC_BENCH_CYCLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let horizons: Vec<usize> = env_list("MPC_BENCH_HORIZONS", vec![20, 50, 100]);
    let model = rrbot_model(0.01);
    let mut out = String::new();
    let mut curves: Vec<Curve> = Vec::new();
    out.push_str(&format!(
        "RRBot cycle (refresh + warm start + solve), {cycles} measured cycles per variant after {WARMUP} warm-up, closed loop on the linearised model.\n\n"
    ));
    let only = std::env::var("MPC_BENCH_ONLY").ok();
    for &n in &horizons {
        let wanted = |name: &str| {
            only.as_deref()
                .is_none_or(|o| o.split(',').any(|w| w == name))
        };
        let mut variants: Vec<Variant> = backends()
            .into_iter()
            .filter(|b| wanted(b.name))
            .flat_map(|b| {
                [FormulationKind::Condensed, FormulationKind::Sparse]
                    .into_iter()
                    .map(move |k| (b, k))
            })
            .map(|bk| Variant::new(n, Some(bk)))
            .collect();
        if wanted(solver_riccati::NAME) {
            variants.push(Variant::new(n, None));
        }
        let mut r = vec![0.0; 4 * n];
        for v in &mut variants {
            for _ in 0..WARMUP {
                v.cycle(&mut r, &model, false);
            }
        }
        let mut done = 0;
        while done < cycles {
            let chunk = ROUND.min(cycles - done);
            for v in &mut variants {
                for _ in 0..chunk {
                    v.cycle(&mut r, &model, true);
                }
            }
            done += chunk;
        }
        let slowest = variants
            .iter()
            .map(|v| quantile(&v.times_us, 0.5))
            .fold(0.0, f64::max);
        out.push_str(&format!("### N = {n}\n\n| backend / formulation | median µs | p99 µs | median iterations | not optimal | median vs slowest |\n|---|---:|---:|---:|---:|---:|\n"));
        for v in &variants {
            let med = quantile(&v.times_us, 0.5);
            let p99 = quantile(&v.times_us, 0.99);
            match curves.iter_mut().find(|c| c.0 == v.label) {
                Some(c) => {
                    c.1.push((n as f64, med));
                    c.2.push((n as f64, p99));
                }
                None => curves.push((
                    v.label.clone(),
                    vec![(n as f64, med)],
                    vec![(n as f64, p99)],
                )),
            }
            out.push_str(&format!(
                "| {} | {:.1} | {:.1} | {:.0} | {} | {:.3} |\n",
                v.label,
                med,
                p99,
                quantile(&v.iterations, 0.5),
                v.failures,
                med / slowest
            ));
        }
        out.push('\n');
    }
    print!("{out}");
    if let Ok(plot) = std::env::var("MPC_BENCH_PLOT") {
        let series: Vec<mpc_report::plot::ScalingSeries> = curves
            .into_iter()
            .flat_map(|(label, med, p99)| {
                [
                    mpc_report::plot::ScalingSeries {
                        label: format!("{label} median"),
                        points: med,
                    },
                    mpc_report::plot::ScalingSeries {
                        label: format!("{label} p99"),
                        points: p99,
                    },
                ]
            })
            .collect();
        let title = format!("RRBot MPC cycle against the horizon ({cycles} cycles per point)");
        match mpc_report::plot::scaling_chart(
            &series,
            &title,
            ("horizon N", "cycle time [µs]"),
            std::path::Path::new(&plot),
        ) {
            Ok(()) => eprintln!("wrote {plot}"),
            Err(e) => eprintln!("plot: {e}"),
        }
    }
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let path = std::path::Path::new(&target).join("bench-cycle.md");
    if std::fs::write(&path, &out).is_ok() {
        eprintln!("wrote {}", path.display());
    }
}
