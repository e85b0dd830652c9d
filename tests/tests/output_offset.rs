//! The affine output offset `e_k` (`mpc_traits::terms::OutputCost::offset`) in every solver:
//! `(C x + D u + e − r)ᵀW(…)` is the cost of tracking `r − e`, so each solver (the active set
//! on the condensed and the sparse form, Clarabel and — with feature `osqp` — OSQP on the
//! sparse form, the structured Riccati solver) must plan with an offset exactly as it plans
//! without one for the reference shifted by hand. A plan that ignores the offset differs
//! (checked, so the first property cannot hold by accident), and an offset replaced by
//! `update_general` plans as a solver built with it.

use mpc_condense::PredictionGrid;
use mpc_tests::cases::{random_case, widen_bounds, Case};
use mpc_tests::{assert_every_kind_built, every_solver as solvers, Rng};
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::terms::{GeneralTerms, OutputCost, PerStage, ReferenceSpace, TerminalOutput};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn mat(g: &mut Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| g.range(-1.0, 1.0))
}

/// Symmetric positive definite (an offset then always moves the optimum).
fn pd(g: &mut Rng, n: usize) -> DMatrix<f64> {
    let l = mat(g, n, n);
    let m = &l * l.transpose() + DMatrix::identity(n, n) * 0.5;
    (&m + m.transpose()) * 0.5
}

/// An output cost tracking all `ny` outputs, with a per-stage offset, on `c`; the reference
/// `N · ny` random values. Returns the offsets.
fn add_output(c: &mut Case, seed: u64, feedthrough: bool, terminal: bool) -> Vec<DVector<f64>> {
    let mut g = Rng::new(seed ^ 0x0FF5_E7ED);
    let (nx, nu, n) = (c.x0.len(), c.u_prev.len(), c.spec.horizon);
    let ny = 1 + (g.uniform() * 2.99) as usize;
    let per = |g: &mut Rng, r, cc| PerStage::each((0..n).map(|_| mat(g, r, cc)).collect());
    let offsets: Vec<DVector<f64>> = (0..n)
        .map(|_| DVector::from_fn(ny, |_, _| g.range(-0.8, 0.8)))
        .collect();
    c.spec.general = GeneralTerms {
        output: Some(OutputCost {
            offset: Some(PerStage::each(offsets.clone())),
            c: per(&mut g, ny, nx),
            d: feedthrough.then(|| per(&mut g, ny, nu)),
            w: PerStage::same(pd(&mut g, ny)),
            reference: ReferenceSpace::Outputs { dim: ny },
            terminal: terminal.then(|| TerminalOutput {
                c: mat(&mut g, ny + 1, nx),
                w: pd(&mut g, ny + 1),
            }),
        }),
        ..Default::default()
    };
    c.spec.validate(nx, nu).unwrap();
    c.reference = (0..n * ny).map(|_| g.range(-1.0, 1.0)).collect();
    offsets
}

/// The same case without the offset.
fn without_offset(c: &Case) -> Case {
    let mut d = c.clone();
    d.spec.general.output.as_mut().unwrap().offset = None;
    d
}

/// `r_{k+1} − e_k`, by hand.
fn shifted(reference: &[f64], offsets: &[DVector<f64>]) -> Vec<f64> {
    let ny = offsets[0].len();
    reference
        .chunks(ny)
        .zip(offsets)
        .flat_map(|(r, e)| r.iter().zip(e.iter()).map(|(r, e)| r - e))
        .collect()
}

fn plan(s: &mut dyn MpcSolver, c: &Case, reference: &[f64]) -> Option<Vec<f64>> {
    let input = MpcInput {
        x0: &c.x0,
        reference,
        u_prev: &c.u_prev,
        first_step_scale: c.first_step_scale,
        input_reference: &[],
    };
    let out = s.solve(&input).unwrap();
    out.info.status.is_optimal().then(|| s.inputs().to_vec())
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The case for a seed, on the grid of its first interval.
fn case(seed: u64, nx: usize, nu: usize, n: usize, pick: u8) -> (Case, Vec<DVector<f64>>) {
    let mut c = random_case(seed, nx, nu, n, pick % 3);
    if pick & 16 != 0 {
        c.first_step_scale = 1.0; // the uniform grid (half the cases): every random A fits it
    }
    let offsets = add_output(&mut c, seed, pick & 4 != 0, pick & 8 != 0);
    (c, offsets)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn every_solver_plans_an_offset_as_the_shifted_reference(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3, 4]),
        nu in 1usize..3,
        n in 2usize..10,
        pick in any::<u8>(),
    ) {
        let (c, offsets) = case(seed, nx, nu, n, pick);
        let grid = PredictionGrid::with_first_interval(c.first_step_scale).unwrap();
        let plain = without_offset(&c);
        let moved = shifted(&c.reference, &offsets);
        let with = solvers(&c, grid);
        let by_hand = solvers(&plain, grid);
        prop_assert_eq!(with.len(), by_hand.len());
        if c.first_step_scale == 1.0 && pick % 3 != 2 {
            prop_assert!(with.len() >= 3, "on the uniform grid without DARE every solver builds: {}", with.len());
        }
        for ((name, mut a), (_, mut b)) in with.into_iter().zip(by_hand) {
            let (Some(pa), Some(pb)) = (plan(a.as_mut(), &c, &c.reference), plan(b.as_mut(), &plain, &moved)) else {
                continue; // a cycle this solver does not certify (input bounds may cut it)
            };
            // The same QP data up to rounding: the plans agree to the solver's own accuracy.
            let tol = if name.starts_with("osqp") { 1e-4 } else { 1e-8 };
            prop_assert!(max_diff(&pa, &pb) <= tol, "{}: offset vs shifted reference differ by {}", name, max_diff(&pa, &pb));
        }
    }

    #[test]
    fn an_offset_given_each_cycle_plans_as_one_built_in(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3]),
        nu in 1usize..3,
        n in 2usize..8,
        pick in any::<u8>(),
    ) {
        let (c, _) = case(seed, nx, nu, n, pick);
        let grid = PredictionGrid::with_first_interval(c.first_step_scale).unwrap();
        let mut g = Rng::new(seed ^ 0xC0FFEE);
        let mut next = c.clone();
        let o = next.spec.general.output.as_mut().unwrap();
        for e in o.offset.as_mut().unwrap().values_mut() {
            e.iter_mut().for_each(|v| *v = g.range(-0.8, 0.8));
        }
        let fresh = solvers(&next, grid);
        for ((name, mut s), (_, mut f)) in solvers(&c, grid).into_iter().zip(fresh) {
            if !s.supports_general_update() {
                continue; // the condensed form refuses new values (its own test)
            }
            s.update_general(&next.spec.general).unwrap();
            let (Some(pa), Some(pb)) = (plan(s.as_mut(), &next, &c.reference), plan(f.as_mut(), &next, &c.reference)) else {
                continue;
            };
            let tol = if name.starts_with("osqp") { 1e-4 } else { 1e-7 };
            prop_assert!(max_diff(&pa, &pb) <= tol, "{}: updated vs built differ by {}", name, max_diff(&pa, &pb));
        }
    }
}

/// Without bounds in the way, a plan that ignores the offset is a different plan: the
/// agreement above cannot hold because the offset does nothing.
#[test]
fn ignoring_the_offset_changes_every_solvers_plan() {
    for seed in 0..8u64 {
        let (mut c, _) = case(seed, 3, 2, 6, 12); // feedthrough, a terminal output, no DARE
        widen_bounds(&mut c);
        c.first_step_scale = 1.0; // the uniform grid: every random A resamples
        let grid = PredictionGrid::uniform();
        let plain = without_offset(&c);
        let mut checked = Vec::new();
        for ((name, mut a), (_, mut b)) in solvers(&c, grid).into_iter().zip(solvers(&plain, grid))
        {
            let pa = plan(a.as_mut(), &c, &c.reference).expect("unbounded problem solves");
            let pb = plan(b.as_mut(), &plain, &c.reference).expect("unbounded problem solves");
            assert!(
                max_diff(&pa, &pb) > 1e-6,
                "{name}, seed {seed}: the offset did not change the plan"
            );
            checked.push(name);
        }
        assert_every_kind_built(&checked, &format!("seed {seed}"));
    }
}

#[test]
fn an_offset_needs_an_output_reference_of_every_output() {
    let (mut c, _) = case(7, 3, 1, 4, 0);
    let o = c.spec.general.output.as_mut().unwrap();
    o.reference = ReferenceSpace::States;
    let e = c.spec.validate(3, 1).unwrap_err();
    assert_eq!(e.field, "general.output.offset", "{e:?}");
    let (mut c, _) = case(7, 3, 1, 4, 0);
    let o = c.spec.general.output.as_mut().unwrap();
    let ny = o.ny();
    o.offset = Some(PerStage::same(DVector::from_element(ny + 1, 0.0)));
    let e = c.spec.validate(3, 1).unwrap_err();
    assert_eq!(e.field, "general.output.offset", "{e:?}");
    assert!(e.message.contains("one per reference value"), "{e:?}");
    let o = c.spec.general.output.as_mut().unwrap();
    o.offset = Some(PerStage::same(DVector::from_element(ny, f64::NAN)));
    let e = c.spec.validate(3, 1).unwrap_err();
    assert_eq!(e.field, "general.output.offset[0]", "{e:?}");
}
