//! One cycle of the OSQP backend: update the linear term and bounds, warm start, solve —
//! with and without polishing, and warm- against cold-started.
//!
//! Random feasible strictly convex QPs (`mpc_traits::conformance::random_qp`); the linear term
//! changes a little every iteration, as between MPC cycles, so the warm start is realistic.
//! The RRBot MPC benchmarks live in the workspace's bench suite; this one isolates the
//! backend's knobs.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use mpc_traits::conformance::{random_qp, SplitMix64};
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver};
use solver_osqp::OsqpSolver;

fn cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("osqp_cycle");
    for (n, m) in [(20, 30), (60, 90)] {
        let problem = random_qp(11, n, m);
        for (polish, warm) in [(false, true), (true, true), (false, false)] {
            let settings = QpSettings {
                polish,
                ..QpSettings::default()
            };
            let mut solver = OsqpSolver::setup(&problem, &settings).unwrap();
            solver.solve();
            let mut rng = SplitMix64::new(5);
            let mut q = problem.q.clone();
            let (mut z, mut yb, mut yr) = (
                solver.primal().to_vec(),
                solver.dual_bounds().to_vec(),
                solver.dual_rows().to_vec(),
            );
            let name = format!(
                "n{n}_m{m}_{}_{}",
                if polish { "polish" } else { "nopolish" },
                if warm { "warm" } else { "cold" }
            );
            group.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter(|| {
                    for (v, v0) in q.iter_mut().zip(&problem.q) {
                        *v = v0 + rng.uniform(-0.1, 0.1);
                    }
                    solver.update_linear_term(&q).unwrap();
                    solver.update_bounds(problem.bounds()).unwrap();
                    if warm {
                        let d = DualWarmStart {
                            bounds: &yb,
                            rows: &yr,
                        };
                        solver.warm_start(&z, Some(d)).unwrap();
                    } else {
                        solver.cold_start();
                    }
                    let info = solver.solve();
                    if info.status.is_optimal() {
                        z.copy_from_slice(solver.primal());
                        yb.copy_from_slice(solver.dual_bounds());
                        yr.copy_from_slice(solver.dual_rows());
                    }
                    black_box(info)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, cycle);
criterion_main!(benches);
