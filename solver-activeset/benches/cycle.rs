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
use solver_activeset::{ActiveState, Settings, Solver, SolverStatus};

const CYCLES: usize = 600;

struct Recorded {
    mpc: CondensedMpc,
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
    Recorded { mpc, f, l, u }
}

#[derive(Clone, Copy, PartialEq)]
enum Variant {
    /// Previous working set shifted one stage (what the MPC layer does).
    HotShifted,
    /// Previous working set as is (no shift).
    HotUnshifted,
    /// Equalities only, every cycle.
    Cold,
}

impl Variant {
    fn name(self) -> &'static str {
        match self {
            Variant::HotShifted => "hot-shifted",
            Variant::HotUnshifted => "hot-unshifted",
            Variant::Cold => "cold",
        }
    }
}

struct Runner<'a> {
    rec: &'a Recorded,
    solver: Solver,
    bw: Vec<ActiveState>,
    rw: Vec<ActiveState>,
    next: usize,
}

impl<'a> Runner<'a> {
    fn new(rec: &'a Recorded) -> Self {
        let solver = Solver::new(rec.mpc.qp.dense(), Settings::default()).unwrap();
        Self {
            rec,
            bw: vec![ActiveState::Inactive; rec.mpc.qp.n],
            rw: vec![ActiveState::Inactive; rec.mpc.qp.m],
            solver,
            next: 0,
        }
    }

    /// One cycle; returns the iterations.
    #[inline]
    fn cycle(&mut self, variant: Variant) -> usize {
        let k = self.next;
        self.next = (self.next + 1) % CYCLES;
        if k == 0 {
            self.solver.cold_start();
        }
        let s = &mut self.solver;
        s.update_linear_term(&self.rec.f[k]).unwrap();
        s.update_row_bounds(&self.rec.l[k], &self.rec.u[k]).unwrap();
        match variant {
            Variant::HotShifted if k > 0 => {
                self.rec.mpc.shift_working_set(
                    s.bound_working_set(),
                    s.row_working_set(),
                    &mut self.bw,
                    &mut self.rw,
                );
                s.set_working_set(&self.bw, &self.rw).unwrap();
            }
            Variant::Cold => s.cold_start(),
            _ => {}
        }
        let info = s.solve();
        debug_assert!(info.status.is_solved());
        info.iterations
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
    let mut runner = Runner::new(rec);
    // Warm-up pass.
    for _ in 0..CYCLES {
        runner.cycle(variant);
    }
    let mut wall = Vec::with_capacity(passes * CYCLES);
    let mut cpu = Vec::with_capacity(passes * CYCLES);
    let mut iters = Vec::with_capacity(passes * CYCLES);
    for _ in 0..passes * CYCLES {
        let c0 = thread_cpu_time();
        let t = Instant::now();
        let it = runner.cycle(variant);
        wall.push(t.elapsed());
        cpu.push(thread_cpu_time() - c0);
        iters.push(it);
    }
    let mean_iters = iters.iter().sum::<usize>() as f64 / iters.len() as f64;
    iters.sort();
    Stats {
        wall: summary(wall),
        cpu: summary(cpu),
        mean_iters,
        median_iters: iters[iters.len() / 2],
        max_iters: *iters.last().unwrap(),
    }
}

fn bench(c: &mut Criterion) {
    let horizons = [20usize, 50, 100];
    let variants = [Variant::HotShifted, Variant::HotUnshifted, Variant::Cold];
    let recs: Vec<Recorded> = horizons.iter().map(|&n| record(n)).collect();
    println!("\nper-cycle distribution ({CYCLES}-cycle closed loop, replayed):");
    println!("(µs; wall = Instant around the cycle, cpu = thread CPU time of the cycle)");
    println!(
        "{:>4} {:>4} {:>4} {:>14} | {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9} | {:>6} {:>6} {:>6}",
        "N",
        "n",
        "m",
        "variant",
        "wall med",
        "wall p99",
        "wall max",
        "cpu med",
        "cpu p99",
        "cpu max",
        "it mean",
        "it med",
        "it max"
    );
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    for rec in &recs {
        for &v in &variants {
            let passes = if rec.mpc.horizon >= 100 { 1 } else { 3 };
            let s = distribution(rec, v, passes);
            println!(
                "{:>4} {:>4} {:>4} {:>14} | {:>9.1} {:>9.1} {:>9.1} | {:>9.1} {:>9.1} {:>9.1} | {:>6.2} {:>6} {:>6}",
                rec.mpc.horizon,
                rec.mpc.qp.n,
                rec.mpc.qp.m,
                v.name(),
                us(s.wall[0]), us(s.wall[1]), us(s.wall[2]),
                us(s.cpu[0]), us(s.cpu[1]), us(s.cpu[2]),
                s.mean_iters, s.median_iters, s.max_iters
            );
        }
    }
    if std::env::var_os("CYCLE_TABLE_ONLY").is_some() {
        return;
    }
    let mut group = c.benchmark_group("cycle");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(3));
    for rec in &recs {
        for &v in &variants {
            let mut runner = Runner::new(rec);
            group.bench_function(BenchmarkId::new(v.name(), rec.mpc.horizon), |b| {
                b.iter(|| runner.cycle(v))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
