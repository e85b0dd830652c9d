//! One cycle of the Clarabel backend: update the linear term and bounds, solve.
//!
//! Random feasible strictly convex QPs (`mpc_traits::conformance::random_qp`) of two sizes; the
//! linear term changes every iteration so no solve is a repeat. The RRBot MPC benchmarks
//! (formulation × backend × horizon) live in the workspace's bench suite; this one isolates
//! the backend.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use mpc_traits::conformance::{random_qp, SplitMix64};
use mpc_traits::solver::{QpSettings, QpSolver};
use solver_clarabel::ClarabelSolver;

fn cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("clarabel_cycle");
    for (n, m) in [(20, 30), (60, 90)] {
        let problem = random_qp(11, n, m);
        let mut solver = ClarabelSolver::setup(&problem, &QpSettings::default()).unwrap();
        let mut rng = SplitMix64::new(5);
        let mut q = problem.q.clone();
        group.bench_function(BenchmarkId::from_parameter(format!("n{n}_m{m}")), |b| {
            b.iter(|| {
                for (v, v0) in q.iter_mut().zip(&problem.q) {
                    *v = v0 + rng.uniform(-0.1, 0.1);
                }
                solver.update_linear_term(&q).unwrap();
                solver.update_bounds(problem.bounds()).unwrap();
                black_box(solver.solve())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, cycle);
criterion_main!(benches);
