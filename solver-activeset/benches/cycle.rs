//! Closed-loop MPC cycle benchmark: RRBot-sized condensed QP (`tests/common/mpc.rs`),
//! horizons N = 20, 50, 100.
//!
//! A closed-loop run (600 cycles, reference steps that saturate inputs, rates and soft
//! velocity limits) is recorded once; every variant then replays the same sequence of
//! `(f, l, u)` so that all variants see identical problems. One cycle = the solver-side
//! refresh (`update_linear_term`, `update_row_bounds`, shifted working set) + `solve`.
//!
//! Besides criterion's mean-per-cycle, the bench prints a per-cycle distribution
//! (median, p99, max, iterations) measured with `Instant` around every single cycle,
//! because a real-time budget is about the tail, not the mean.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use common::mpc::{reference_at, CondensedMpc};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use mpc_traits::qp::{QpBounds, QpProblem};
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver};
use solver_activeset::{ActiveSetSolver, ActiveState, Settings, Solver, SolverStatus};
use solver_clarabel::ClarabelSolver;

const CYCLES: usize = 600;

struct Recorded {
    mpc: CondensedMpc,
    problem: QpProblem,
    f: Vec<Vec<f64>>,
    l: Vec<Vec<f64>>,
    u: Vec<Vec<f64>>,
}

fn record(horizon: usize) -> Recorded {
    let mut mpc = CondensedMpc::new(horizon);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    let (mut x, mut u_prev) = ([0.0; 4], [0.0; 2]);
    let (mut f, mut l, mut u) = (Vec::new(), Vec::new(), Vec::new());
    for cycle in 0..CYCLES {
        mpc.refresh(&x, &u_prev, &reference_at(cycle));
        f.push(mpc.qp.f.clone());
        l.push(mpc.qp.l.clone());
        u.push(mpc.qp.u.clone());
        solver.update_linear_term(&mpc.qp.f).unwrap();
        solver.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
        let info = solver.solve();
        assert_eq!(info.status, SolverStatus::Solved);
        let z = solver.solution();
        u_prev = [z[0], z[1]];
        x = mpc.step(&x, &u_prev);
    }
    let problem = mpc.qp.to_problem();
    Recorded {
        mpc,
        problem,
        f,
        l,
        u,
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Variant {
    /// Previous working set shifted one stage, as flags (`set_working_set`).
    HotFlags,
    /// Previous duals shifted one stage (`set_working_set_from_duals`): the working set
    /// from their signs and the first iterate from their values.
    HotDuals,
    /// As `HotDuals`, without the Gram cache (`gram_cache_bytes = 0`).
    HotDualsNoGram,
    /// Previous working set as is (no shift).
    HotUnshifted,
    /// Equalities only, every cycle.
    Cold,
    /// The `QpSolver` adapter driven as the MPC layer drives it (bounds update, shifted
    /// primal + duals warm start, dual residual computed).
    Adapter,
    /// Clarabel through the same trait (no warm start), for the ratio.
    Clarabel,
}

impl Variant {
    fn name(self) -> &'static str {
        match self {
            Variant::HotFlags => "hot-flags",
            Variant::HotDuals => "hot-duals",
            Variant::HotDualsNoGram => "hot-duals-nogram",
            Variant::HotUnshifted => "hot-unshifted",
            Variant::Cold => "cold",
            Variant::Adapter => "adapter",
            Variant::Clarabel => "clarabel",
        }
    }
}

enum Engine {
    Dense(Box<Solver>),
    Trait(Box<dyn QpSolver>),
}

struct Runner<'a> {
    rec: &'a Recorded,
    engine: Engine,
    bw: Vec<ActiveState>,
    rw: Vec<ActiveState>,
    yb: Vec<f64>,
    yr: Vec<f64>,
    z: Vec<f64>,
    next: usize,
}

impl<'a> Runner<'a> {
    fn new(rec: &'a Recorded, variant: Variant) -> Self {
        let (n, m) = (rec.mpc.qp.n, rec.mpc.qp.m);
        let engine = match variant {
            Variant::Adapter => Engine::Trait(Box::new(
                ActiveSetSolver::setup(&rec.problem, &QpSettings::default()).unwrap(),
            )),
            Variant::Clarabel => Engine::Trait(Box::new(
                ClarabelSolver::setup(&rec.problem, &QpSettings::default()).unwrap(),
            )),
            Variant::HotDualsNoGram => Engine::Dense(Box::new(
                Solver::new(
                    rec.mpc.qp.dense(),
                    Settings {
                        gram_cache_bytes: 0,
                        ..Settings::default()
                    },
                )
                .unwrap(),
            )),
            _ => Engine::Dense(Box::new(
                Solver::new(rec.mpc.qp.dense(), Settings::default()).unwrap(),
            )),
        };
        Self {
            rec,
            engine,
            bw: vec![ActiveState::Inactive; n],
            rw: vec![ActiveState::Inactive; m],
            yb: vec![0.0; n],
            yr: vec![0.0; m],
            z: vec![0.0; n],
            next: 0,
        }
    }

    /// One cycle; returns the iterations.
    #[inline]
    fn cycle(&mut self, variant: Variant) -> usize {
        let k = self.next;
        self.next = (self.next + 1) % CYCLES;
        let rec = self.rec;
        match &mut self.engine {
            Engine::Dense(s) => {
                if k == 0 {
                    s.cold_start();
                }
                s.update_linear_term(&rec.f[k]).unwrap();
                s.update_row_bounds(&rec.l[k], &rec.u[k]).unwrap();
                match variant {
                    Variant::HotFlags if k > 0 => {
                        rec.mpc.shift_working_set(
                            s.bound_working_set(),
                            s.row_working_set(),
                            &mut self.bw,
                            &mut self.rw,
                        );
                        s.set_working_set(&self.bw, &self.rw).unwrap();
                    }
                    Variant::HotDuals | Variant::HotDualsNoGram if k > 0 => {
                        rec.mpc.shift_duals(
                            s.bound_duals(),
                            s.row_duals(),
                            &mut self.yb,
                            &mut self.yr,
                        );
                        s.set_working_set_from_duals(&self.yb, &self.yr, 0.0)
                            .unwrap();
                    }
                    Variant::Cold => s.cold_start(),
                    _ => {}
                }
                let info = s.solve();
                debug_assert!(info.status.is_solved());
                info.iterations
            }
            Engine::Trait(s) => {
                s.update_linear_term(&rec.f[k]).unwrap();
                let p = &rec.mpc.qp;
                s.update_bounds(QpBounds {
                    lb: &p.lb,
                    ub: &p.ub,
                    l: &rec.l[k],
                    u: &rec.u[k],
                })
                .unwrap();
                if k == 0 {
                    s.cold_start();
                } else {
                    rec.mpc.shift_primal(s.primal(), &mut self.z);
                    rec.mpc
                        .shift_duals(s.dual_bounds(), s.dual_rows(), &mut self.yb, &mut self.yr);
                    s.warm_start(
                        &self.z,
                        Some(DualWarmStart {
                            bounds: &self.yb,
                            rows: &self.yr,
                        }),
                    )
                    .unwrap();
                }
                let info = s.solve();
                debug_assert!(info.status.is_optimal());
                info.iterations as usize
            }
        }
    }
}

/// CPU time consumed by this thread: unlike wall time it does not count the time
/// the thread spends preempted, so the distribution stays meaningful on a loaded machine.
fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer we pass.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let idx = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[idx]
}

struct Stats {
    wall: [Duration; 3],
    cpu: [Duration; 3],
    /// Per cycle the least CPU time over the passes, then median / p99 / max over cycles.
    cpu_min: [Duration; 3],
    mean_iters: f64,
    median_iters: usize,
    max_iters: usize,
}

fn summary(mut v: Vec<Duration>) -> [Duration; 3] {
    v.sort();
    [
        percentile(&v, 0.5),
        percentile(&v, 0.99),
        *v.last().unwrap(),
    ]
}

fn distribution(rec: &Recorded, variant: Variant, passes: usize) -> Stats {
    let mut runner = Runner::new(rec, variant);
    // Warm-up pass.
    for _ in 0..CYCLES {
        runner.cycle(variant);
    }
    let mut wall = Vec::with_capacity(passes * CYCLES);
    let mut cpu = Vec::with_capacity(passes * CYCLES);
    let mut iters = Vec::with_capacity(passes * CYCLES);
    let mut best = vec![Duration::MAX; CYCLES];
    for i in 0..passes * CYCLES {
        let c0 = thread_cpu_time();
        let t = Instant::now();
        let it = runner.cycle(variant);
        wall.push(t.elapsed());
        let c = thread_cpu_time() - c0;
        cpu.push(c);
        best[i % CYCLES] = best[i % CYCLES].min(c);
        iters.push(it);
    }
    let mean_iters = iters.iter().sum::<usize>() as f64 / iters.len() as f64;
    iters.sort();
    Stats {
        wall: summary(wall),
        cpu: summary(cpu),
        cpu_min: summary(best),
        mean_iters,
        median_iters: iters[iters.len() / 2],
        max_iters: *iters.last().unwrap(),
    }
}

/// Prints the per-cycle distribution table of every variant on every recorded loop.
fn print_distribution_table(recs: &[Recorded], variants: &[Variant]) {
    println!("\nper-cycle distribution ({CYCLES}-cycle closed loop, replayed):");
    println!(
        "(µs; wall = Instant around the cycle, cpu = thread CPU time of the cycle, \
         best = per cycle the least CPU time over the passes, which filters other load)"
    );
    println!(
        "{:>4} {:>4} {:>4} {:>16} | {:>9} {:>9} | {:>9} {:>9} | {:>9} {:>9} {:>9} | {:>6} {:>6} {:>6}",
        "N",
        "n",
        "m",
        "variant",
        "wall med",
        "wall p99",
        "cpu med",
        "cpu p99",
        "best med",
        "best p99",
        "best max",
        "it mean",
        "it med",
        "it max"
    );
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    for rec in recs {
        for &v in variants {
            // Per-cycle minimum over the passes filters the other load on a shared machine.
            let passes = match rec.mpc.horizon {
                h if v == Variant::Clarabel => {
                    if h >= 50 {
                        1
                    } else {
                        2
                    }
                }
                h if h >= 100 => 2,
                h if h >= 50 => 3,
                _ => 5,
            };
            let s = distribution(rec, v, passes);
            println!(
                "{:>4} {:>4} {:>4} {:>16} | {:>9.1} {:>9.1} | {:>9.1} {:>9.1} | {:>9.1} {:>9.1} {:>9.1} | {:>6.2} {:>6} {:>6}",
                rec.mpc.horizon,
                rec.mpc.qp.n,
                rec.mpc.qp.m,
                v.name(),
                us(s.wall[0]), us(s.wall[1]),
                us(s.cpu[0]), us(s.cpu[1]),
                us(s.cpu_min[0]), us(s.cpu_min[1]), us(s.cpu_min[2]),
                s.mean_iters, s.median_iters, s.max_iters
            );
        }
    }
}

fn bench(c: &mut Criterion) {
    let horizons = [20usize, 50, 100];
    let variants = [
        Variant::HotFlags,
        Variant::HotDuals,
        Variant::HotDualsNoGram,
        Variant::HotUnshifted,
        Variant::Cold,
        Variant::Adapter,
        Variant::Clarabel,
    ];
    let recs: Vec<Recorded> = horizons.iter().map(|&n| record(n)).collect();
    print_distribution_table(&recs, &variants);
    if std::env::var_os("CYCLE_TABLE_ONLY").is_some() {
        return;
    }
    let mut group = c.benchmark_group("cycle");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(3));
    for rec in &recs {
        for &v in &variants {
            if v == Variant::Clarabel && rec.mpc.horizon > 20 {
                continue;
            }
            let mut runner = Runner::new(rec, v);
            group.bench_function(BenchmarkId::new(v.name(), rec.mpc.horizon), |b| {
                b.iter(|| runner.cycle(v))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
