//! The input reference `ū` (`MpcInput::input_reference`) in every solver: the stage cost
//! `w_k (u_k − ū_k)ᵀ R (u_k − ū_k)`. Checked against an independent formulation of the same
//! cost — no diagonal `R`, and an output cost `y = u` (`C = 0`, `D = I`, `W = R`) tracking `ū`
//! as an output-space reference — on random constrained problems, for the active set
//! (condensed and sparse), Clarabel, OSQP with feature `osqp`, and the structured Riccati
//! solver; the objective they report is the same full cost. A plan that ignores `ū` differs
//! (checked, so the agreement cannot hold by accident), `nu` values mean the same `ū` at every
//! stage, and a wrong length or a NaN is refused, naming the field.

use mpc_condense::PredictionGrid;
use mpc_tests::cases::{random_case, widen_bounds, Case};
use mpc_tests::{assert_every_kind_built, every_solver, Rng};
use mpc_traits::error::SolverError;
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::terms::{GeneralTerms, OutputCost, PerStage, ReferenceSpace};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// A case whose state reference is 0 (so that the output-space formulation, whose diagonal
/// state weight weighs `x` around 0, states the same problem) and whose terminal weight is
/// not the DARE (the other formulation has no diagonal `R` to solve it with).
fn case(seed: u64, nx: usize, nu: usize, n: usize, pick: u8) -> Case {
    let mut c = random_case(seed, nx, nu, n, pick % 2);
    if pick & 4 != 0 {
        c.first_step_scale = 1.0;
    }
    c.reference.iter_mut().for_each(|r| *r = 0.0);
    c
}

/// `c` restated: `R_diag = 0` and `y_k = u_k` weighed by `diag(R)` around `ū_k`.
fn as_output_cost(c: &Case) -> Case {
    let (nx, nu) = (c.x0.len(), c.u_prev.len());
    let mut d = c.clone();
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&c.spec.weights.r));
    d.spec.weights.r.iter_mut().for_each(|r| *r = 0.0);
    for (s, r) in d.spec.weights.s.iter_mut().zip(&c.spec.weights.r) {
        // R = 0 needs S > 0 (an input weighed by nothing); S is the same in both cases.
        if *s == 0.0 {
            *s = *r;
        }
    }
    d.spec.general = GeneralTerms {
        output: Some(OutputCost {
            c: PerStage::same(DMatrix::zeros(nu, nx)),
            d: Some(PerStage::same(DMatrix::identity(nu, nu))),
            w: PerStage::same(r),
            reference: ReferenceSpace::Outputs { dim: nu },
            terminal: None,
            offset: None,
        }),
        ..Default::default()
    };
    d.spec.validate(nx, nu).unwrap();
    d
}

/// The case with `S` as [`as_output_cost`] leaves it (so both state the same problem).
fn with_same_rates(c: &Case) -> Case {
    let mut d = c.clone();
    for (s, r) in d.spec.weights.s.iter_mut().zip(&c.spec.weights.r) {
        if *s == 0.0 {
            *s = *r;
        }
    }
    d
}

/// Solves one cycle; the plan and the reported cost when optimal.
fn plan(
    s: &mut dyn MpcSolver,
    c: &Case,
    reference: &[f64],
    input_reference: &[f64],
) -> Option<(Vec<f64>, f64)> {
    let input = MpcInput {
        x0: &c.x0,
        reference,
        u_prev: &c.u_prev,
        first_step_scale: c.first_step_scale,
        input_reference,
    };
    let out = s.solve(&input).unwrap();
    out.info
        .status
        .is_optimal()
        .then(|| (s.inputs().to_vec(), out.cost))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn random_input_reference(seed: u64, len: usize) -> Vec<f64> {
    let mut g = Rng::new(seed ^ 0x1A9E_7EF5);
    (0..len).map(|_| g.range(-1.5, 1.5)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn every_solver_plans_an_input_reference_as_an_output_cost_on_the_input(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3, 4]),
        nu in 1usize..3,
        n in 2usize..10,
        pick in any::<u8>(),
    ) {
        let c = with_same_rates(&case(seed, nx, nu, n, pick));
        let other = as_output_cost(&c);
        let grid = PredictionGrid::with_first_interval(c.first_step_scale).unwrap();
        let u_ref = random_input_reference(seed, if pick & 8 != 0 { nu } else { n * nu });
        // The output-space reference: ū_k for every stage.
        let y_ref: Vec<f64> = (0..n).flat_map(|k| {
            let k = if u_ref.len() == nu { 0 } else { k };
            u_ref[k * nu..(k + 1) * nu].to_vec()
        }).collect();
        let with = every_solver(&c, grid);
        let restated = every_solver(&other, grid);
        prop_assert_eq!(with.len(), restated.len());
        if c.first_step_scale == 1.0 {
            prop_assert!(with.len() >= 3, "on the uniform grid every solver builds: {}", with.len());
        }
        for ((name, mut a), (_, mut b)) in with.into_iter().zip(restated) {
            let (Some((pa, ca)), Some((pb, cb))) = (
                plan(a.as_mut(), &c, &c.reference, &u_ref),
                plan(b.as_mut(), &other, &y_ref, &[]),
            ) else {
                continue; // a cycle this solver does not certify
            };
            let tol = if name.starts_with("osqp") { 1e-4 } else { 1e-7 };
            prop_assert!(max_diff(&pa, &pb) <= tol, "{}: plans differ by {}", name, max_diff(&pa, &pb));
            prop_assert!((ca - cb).abs() <= tol * (1.0 + cb.abs()), "{}: costs {} vs {}", name, ca, cb);
        }
    }
}

/// With the bounds out of the way, `ū` moves every solver's plan; and `nu` values are the same
/// `ū` repeated at every stage.
#[test]
fn an_input_reference_moves_every_plan_and_one_value_per_input_is_every_stages() {
    for seed in 0..6u64 {
        let mut c = case(seed, 3, 2, 6, 4);
        widen_bounds(&mut c);
        let grid = PredictionGrid::uniform();
        let u_ref = random_input_reference(seed, 2);
        let repeated: Vec<f64> = u_ref.iter().copied().cycle().take(12).collect();
        let mut names = Vec::new();
        for (name, mut s) in every_solver(&c, grid) {
            let (zero, _) = plan(s.as_mut(), &c, &c.reference, &[]).expect("solves");
            let (one, _) = plan(s.as_mut(), &c, &c.reference, &u_ref).expect("solves");
            let (each, _) = plan(s.as_mut(), &c, &c.reference, &repeated).expect("solves");
            assert!(
                max_diff(&zero, &one) > 1e-4,
                "{name}, seed {seed}: ū did nothing"
            );
            let tol = if name.starts_with("osqp") { 1e-4 } else { 1e-8 };
            assert!(
                max_diff(&one, &each) <= tol,
                "{name}: nu values vs N·nu differ"
            );
            names.push(name);
        }
        assert_every_kind_built(&names, &format!("seed {seed}"));
    }
}

#[test]
fn a_wrong_length_or_a_nan_is_refused_naming_the_input_reference() {
    let c = case(3, 2, 2, 4, 4);
    for (name, mut s) in every_solver(&c, PredictionGrid::uniform()) {
        let input = |u: &'static [f64]| MpcInput {
            x0: &c.x0,
            reference: &c.reference,
            u_prev: &c.u_prev,
            first_step_scale: 1.0,
            input_reference: u,
        };
        match s.solve(&input(&[1.0, 2.0, 3.0])) {
            Err(SolverError::Dimension { what, got: 3, .. }) => {
                assert!(what.starts_with("input_reference"), "{name}: {what}")
            }
            other => panic!("{name}: three values for nu = 2, N = 4: {other:?}"),
        }
        match s.solve(&input(&[0.0, f64::NAN])) {
            Err(SolverError::InvalidData(m)) => {
                assert!(m.contains("input_reference[1]"), "{name}: {m}")
            }
            other => panic!("{name}: a NaN: {other:?}"),
        }
    }
}
