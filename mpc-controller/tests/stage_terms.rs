//! General terms whose values change every cycle (`MpcController::set_stage_terms`), end to
//! end: a hard row whose bound moves with time (a wall that recedes) is met by the closed loop
//! in every cycle while the arm presses against it, with each solver that takes new values;
//! the configurations that cannot take them are refused with the parameter named (and the
//! provider kept); a provider that fails makes the cycle fall back with its reason.

mod common;

use common::RRBOT_YAML;
use mpc_config::config::MpcConfig;
use mpc_config::params::ParamValue;
use mpc_controller::backends;
use mpc_controller::{
    ControllerError, DefaultSolverBuilder, FallbackReason, LoanedInterfaces, MpcController,
    SolverBuilder,
};
use mpc_traits::model::ModelBase;
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use mpc_traits::ModelError;
use std::sync::Arc;
use std::time::Duration;

const DT: f64 = 0.01;

/// The wall `x₀ ≤ 0.2 + 0.2 t` at time `t`.
fn wall(t: f64) -> f64 {
    0.2 + 0.2 * t
}

/// Writes the wall at each stage's time (stage `k` is the state one step `k + 1` ahead).
struct Wall {
    cycle: u64,
}

impl StageTerms for Wall {
    fn update(&mut self, _at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        let t = self.cycle as f64 * DT;
        self.cycle += 1;
        let rows = terms.rows.as_mut().expect("a row is configured");
        for (k, upper) in rows.upper.values_mut().iter_mut().enumerate() {
            upper[0] = wall(t + (k + 1) as f64 * DT);
        }
        Ok(())
    }
}

/// Fails every cycle.
struct Broken;

impl StageTerms for Broken {
    fn update(&mut self, _: &StagePoint<'_>, _: &mut GeneralTerms) -> Result<(), ModelError> {
        Err(ModelError::NonFinite {
            name: "the provider's data",
            row: 0,
            col: 0,
        })
    }
}

/// The RRBot file with one hard row on the first joint's position, its upper bound the wall
/// at `t = 0` (the provider moves it), the speeds bounded, and `solver` / `formulation`.
fn controller(solver: &str, formulation: &str, provider: Box<dyn StageTerms>) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
    let d = |v: &[f64]| ParamValue::DoubleArray(v.to_vec());
    c.set_parameter("G_data", d(&[1.0, 0.0, 0.0, 0.0])).unwrap();
    c.set_parameter("constraint_lower", d(&[f64::NEG_INFINITY]))
        .unwrap();
    c.set_parameter("constraint_upper", d(&[wall(0.0)]))
        .unwrap();
    // A horizon that sees the wall before the braking distance at the speeds allowed
    // (|u| ≤ 3: 0.8²/6 m), the input free to change at once: the problem stays feasible cycle
    // after cycle (with the file's 10 steps the arm comes too fast to stop in time).
    c.set_parameter("prediction_horizon", ParamValue::Integer(30))
        .unwrap();
    c.set_parameter("state_lower", d(&[-3.1, -0.8, -3.1, -0.8]))
        .unwrap();
    c.set_parameter("state_upper", d(&[3.1, 0.8, 3.1, 0.8]))
        .unwrap();
    c.set_parameter("input_rate_lower", d(&[-1e4, -1e4]))
        .unwrap();
    c.set_parameter("input_rate_upper", d(&[1e4, 1e4])).unwrap();
    c.set_parameter("solver", ParamValue::String(solver.into()))
        .unwrap();
    c.set_parameter("formulation", ParamValue::String(formulation.into()))
        .unwrap();
    c.set_stage_terms(provider).unwrap();
    c
}

/// The model of the RRBot file, `x⁺ = A x + B u`.
fn step(x: &mut [f64; 4], u: &[f64]) {
    for (j, uj) in u.iter().enumerate() {
        let (p, v) = (2 * j, 2 * j + 1);
        x[p] += DT * x[v] + 0.00005 * uj;
        x[v] += 0.01 * uj;
    }
}

#[test]
fn a_receding_wall_is_met_in_every_cycle_while_the_arm_presses_on_it() {
    let mut ran = 0;
    for kind in backends::available().into_iter().rev() {
        let name = kind.name();
        let formulation = if name == "riccati" {
            "condensed" // not used by riccati
        } else {
            "sparse"
        };
        let mut c = controller(name, formulation, Box::new(Wall { cycle: 0 }));
        c.on_configure().unwrap();
        let mut x = [0.0; 4];
        c.on_activate(&x, None).unwrap();
        c.reference_writer().write(&[1.0, 0.0, 0.0, 0.0]).unwrap();
        // OSQP (first-order, to its tolerances) may stop a few cycles at its iteration cap,
        // which the controller covers with the plan's next step; the exact solvers solve
        // every cycle, each to its primal tolerance (`abs_tol`).
        let first_order = name == "osqp";
        let tolerance = if first_order { 1e-3 } else { 1e-5 };
        let (mut u, mut pressed, mut fallbacks) = ([0.0; 2], 0, 0);
        for k in 0..200 {
            let report = c
                .try_update(
                    Duration::ZERO,
                    Duration::from_secs_f64(DT),
                    LoanedInterfaces {
                        state: &x,
                        command: &mut u,
                    },
                )
                .unwrap();
            if report.fallback_reason.is_some() {
                assert!(first_order, "{name} cycle {k}: {report:?}");
                fallbacks += 1;
            }
            step(&mut x, &u);
            // The state one step ahead is the first stage's, bounded by the wall then.
            let limit = wall((k + 1) as f64 * DT);
            assert!(
                x[0] <= limit + tolerance,
                "{name} cycle {k}: x₀ = {} beyond the wall at {limit}",
                x[0]
            );
            if x[0] > limit - 0.02 {
                pressed += 1;
            }
        }
        // The reference (1.0) is beyond the wall for the whole run: the arm follows it.
        assert!(
            pressed > 60,
            "{name}: pressed the wall in {pressed} of 200 cycles"
        );
        assert!(
            fallbacks <= 10,
            "{name}: {fallbacks} of 200 cycles fell back"
        );
        ran += 1;
    }
    assert!(ran > 0);
}

/// The first QP backend compiled in (not the structured solver), if any.
fn first_qp_backend() -> Option<&'static str> {
    backends::available()
        .into_iter()
        .map(|k| k.name())
        .find(|&name| name != "riccati")
}

#[test]
fn configurations_that_cannot_take_new_values_are_refused_by_name() {
    let Some(qp) = first_qp_backend() else {
        return; // a riccati-only build: nothing refuses
    };
    let mut c = controller(qp, "condensed", Box::new(Wall { cycle: 0 }));
    match c.on_configure() {
        Err(ControllerError::Config(e)) => assert_eq!(e.field, "formulation", "{e}"),
        other => panic!("expected a refusal naming formulation, got {other:?}"),
    }
    // The provider was kept: with the sparse form the same controller configures.
    c.set_parameter("formulation", ParamValue::String("sparse".into()))
        .unwrap();
    c.on_configure().unwrap();

    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
    c.set_stage_terms(Box::new(Wall { cycle: 0 })).unwrap();
    match c.on_configure() {
        Err(ControllerError::Config(e)) => assert_eq!(e.field, "G_data", "{e}"),
        other => panic!("expected a refusal naming G_data, got {other:?}"),
    }
}

#[test]
fn a_failing_provider_makes_the_cycle_fall_back_with_its_reason() {
    let name = backends::available()[0].name();
    let mut c = controller(name, "sparse", Box::new(Broken));
    c.on_configure().unwrap();
    let x = [0.0; 4];
    c.on_activate(&x, None).unwrap();
    let mut u = [9.0; 2];
    let report = c
        .try_update(
            Duration::ZERO,
            Duration::from_secs_f64(DT),
            LoanedInterfaces {
                state: &x,
                command: &mut u,
            },
        )
        .unwrap();
    assert_eq!(report.fallback_reason, Some(FallbackReason::StageTerms));
    assert!(u.iter().all(|v| v.is_finite() && v.abs() <= 3.0), "{u:?}");
}

/// The RRBot file's own matrices as a linearizer (what `at_state` needs to configure).
struct Fixed;

impl mpc_traits::model::Linearizer for Fixed {
    fn nx(&self) -> usize {
        4
    }
    fn nu(&self) -> usize {
        2
    }
    fn linearize(
        &mut self,
        _: &[f64],
        _: &[f64],
        dt: f64,
        out: mpc_traits::model::StageMut<'_>,
    ) -> Result<(), ModelError> {
        out.a.fill_with_identity();
        out.b.fill(0.0);
        for j in 0..2 {
            out.a[(2 * j, 2 * j + 1)] = dt;
            out.b[(2 * j + 1, j)] = dt;
        }
        out.c.fill(0.0);
        Ok(())
    }
}

#[test]
fn a_configure_refused_for_the_provider_keeps_the_linearizer() {
    let Some(qp) = first_qp_backend() else {
        return; // a riccati-only build: nothing refuses
    };
    let mut c = controller(qp, "condensed", Box::new(Wall { cycle: 0 }));
    c.set_parameter("prediction_model", ParamValue::String("at_state".into()))
        .unwrap();
    c.set_linearizer(Box::new(Fixed)).unwrap();
    // The condensed form built without the general terms takes new models but no new
    // general terms: the refusal then comes after the re-linearisation took the linearizer.
    let without_general = |model: Arc<dyn ModelBase>, config: &MpcConfig| {
        let mut config = config.clone();
        config.spec.general = Default::default();
        DefaultSolverBuilder.build(model, &config)
    };
    c.set_solver_builder(Box::new(without_general)).unwrap();
    match c.on_configure() {
        Err(ControllerError::Config(e)) => assert_eq!(e.field, "formulation", "{e}"),
        other => panic!("expected a refusal naming formulation, got {other:?}"),
    }
    // What was given in code is still there: with the default builder and the sparse form
    // the same controller configures.
    c.set_solver_builder(Box::new(DefaultSolverBuilder))
        .unwrap();
    c.set_parameter("formulation", ParamValue::String("sparse".into()))
        .unwrap();
    c.on_configure().unwrap();
}
