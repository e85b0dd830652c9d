//! The controller on the real stack (mpc-condense formulations + every compiled-in backend):
//! closed-loop tracking, a retune that moves the solution the way the weights say (and equals
//! a fresh configure with those weights), forced solver failure with recovery.

mod common;

use common::RRBOT_YAML;
use mpc_config::config::SolverKind;
use mpc_config::params::ParamValue;
use mpc_controller::backends::is_available;
use mpc_controller::{CommandSource, LoanedInterfaces, MpcController, ReturnType};
use mpc_diagnostics::{DiagnosticsLayout, TailField};
use mpc_traits::solver::SolverStatus;
use std::time::Duration;

/// Compiled-in solvers, with the formulations to try them on (one for the structured
/// solver, which has none).
fn variants() -> Vec<(&'static str, &'static str)> {
    let mut v = Vec::new();
    for kind in SolverKind::ALL {
        if !is_available(kind) {
            continue;
        }
        v.push((kind.name(), "condensed"));
        if kind.is_qp_backend() {
            v.push((kind.name(), "sparse"));
        }
    }
    assert!(!v.is_empty(), "no backend compiled in");
    v
}

fn controller(yaml: &str, solver: &str, formulation: &str) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(yaml, None).unwrap();
    c.set_parameter("solver", ParamValue::String(solver.into()))
        .unwrap();
    c.set_parameter("formulation", ParamValue::String(formulation.into()))
        .unwrap();
    c.on_configure()
        .unwrap_or_else(|e| panic!("{solver}/{formulation}: {e}"));
    c
}

fn cycle(c: &mut MpcController, x: &[f64], u: &mut [f64]) -> ReturnType {
    c.update(
        Duration::ZERO,
        Duration::from_millis(10),
        LoanedInterfaces {
            state: x,
            command: u,
        },
    )
}

/// x⁺ = A x + B u of RRBOT_YAML (two decoupled double integrators, dt = 0.01).
fn plant(x: &mut [f64; 4], u: &[f64]) {
    let dt = 0.01;
    for j in 0..2 {
        let (q, v) = (x[2 * j], x[2 * j + 1]);
        x[2 * j] = q + dt * v + 0.5 * dt * dt * u[j];
        x[2 * j + 1] = v + dt * u[j];
    }
}

#[test]
fn closed_loop_tracks_a_setpoint_on_every_backend() {
    for (solver, formulation) in variants() {
        let mut c = controller(RRBOT_YAML, solver, formulation);
        let mut x = [0.0; 4];
        c.on_activate(&x, None).unwrap();
        c.reference_writer().write(&[0.2, 0.0, -0.1, 0.0]).unwrap();
        let mut u = [0.0; 2];
        for _ in 0..300 {
            assert_eq!(cycle(&mut c, &x, &mut u), ReturnType::Ok);
            assert!(u.iter().all(|v| v.abs() <= 3.0 + 1e-12));
            plant(&mut x, &u);
        }
        let s = c.stats();
        assert_eq!(s.fallbacks, 0, "{solver}/{formulation}: {s:?}");
        assert!(
            (x[0] - 0.2).abs() < 0.01 && (x[2] + 0.1).abs() < 0.01,
            "{solver}/{formulation}: x = {x:?}"
        );
    }
}

/// No rate limit and S = 0, so one cycle's solution depends only on (x, r, weights).
const FREE_YAML: &str = r#"
prediction_horizon: 10
dt: 0.01
A_data: [1.0, 0.01, 0.0, 1.0]
B_data: [0.00005, 0.01]
Q_diag: [100.0, 1.0]
R_diag: [0.01]
input_lower: [-50.0]
input_upper: [50.0]
"#;

#[test]
fn a_retune_takes_effect_next_cycle_and_matches_a_fresh_configure() {
    let x = [0.3, 0.0];
    for (solver, formulation) in variants() {
        let mut c = controller(FREE_YAML, solver, formulation);
        c.on_activate(&[0.0, 0.0], None).unwrap();
        c.reference_writer().write(&[0.0, 0.0]).unwrap();
        let mut u = [0.0];
        cycle(&mut c, &x, &mut u);
        let u_small_r = u[0];
        assert!(
            u_small_r < -1.0,
            "{solver}: pushes back toward 0, u = {u_small_r}"
        );
        c.parameter_handle()
            .set("R_diag", ParamValue::DoubleArray(vec![1.0]))
            .unwrap();
        cycle(&mut c, &x, &mut u);
        assert!(c.last_cycle().unwrap().retune_applied);
        let u_big_r = u[0];
        assert!(
            u_big_r.abs() < 0.5 * u_small_r.abs(),
            "{solver}/{formulation}: larger R must shrink |u|: {u_small_r} → {u_big_r}"
        );
        // The same as configuring with R = 1 from the start.
        let fresh_yaml = FREE_YAML.replace("R_diag: [0.01]", "R_diag: [1.0]");
        let mut f = controller(&fresh_yaml, solver, formulation);
        f.on_activate(&[0.0, 0.0], None).unwrap();
        f.reference_writer().write(&[0.0, 0.0]).unwrap();
        let mut uf = [0.0];
        cycle(&mut f, &x, &mut uf);
        assert!(
            (uf[0] - u_big_r).abs() < 1e-4 * (1.0 + uf[0].abs()),
            "{solver}/{formulation}: retuned {u_big_r} vs fresh {}",
            uf[0]
        );
        // Larger Q on the position: more effort.
        c.parameter_handle()
            .set("Q_diag", ParamValue::DoubleArray(vec![10_000.0, 1.0]))
            .unwrap();
        cycle(&mut c, &x, &mut u);
        assert!(u[0].abs() > u_big_r.abs(), "{solver}: larger Q grows |u|");
    }
}

#[test]
fn infeasible_hard_bounds_hold_bounded_then_recover() {
    // Hard position bounds ±0.5; a measured position of 0.7 cannot get back inside in one step.
    let yaml = RRBOT_YAML
        .replace(
            "state_lower: [-3.1, -5.0, -3.1, -5.0]",
            "state_lower: [-0.5, -5.0, -0.5, -5.0]",
        )
        .replace(
            "state_upper: [3.1, 5.0, 3.1, 5.0]",
            "state_upper: [0.5, 5.0, 0.5, 5.0]",
        );
    for (solver, formulation) in variants() {
        let mut c = controller(&yaml, solver, formulation);
        let good = [0.1, 0.0, 0.0, 0.0];
        c.on_activate(&good, None).unwrap();
        c.reference_writer().write(&[0.3, 0.0, 0.0, 0.0]).unwrap();
        let mut u = [0.0; 2];
        for _ in 0..5 {
            cycle(&mut c, &good, &mut u);
            assert_eq!(c.last_cycle().unwrap().source, CommandSource::Optimal);
        }
        let mut last = u;
        let bad = [0.7, 0.0, 0.0, 0.0];
        for k in 1..=15 {
            assert_eq!(cycle(&mut c, &bad, &mut u), ReturnType::Ok);
            let r = c.last_cycle().unwrap();
            assert!(
                r.source.is_fallback(),
                "{solver}/{formulation} cycle {k}: {r:?}"
            );
            assert_ne!(r.status, SolverStatus::Solved);
            let d = c.diagnostics().unwrap();
            assert_eq!(d.get(TailField::HoldFlag), 1.0);
            assert_eq!(d.as_slice()[DiagnosticsLayout::SOLVED], 0.0);
            assert!(d.as_slice().iter().all(|v| v.is_finite()));
            for j in 0..2 {
                assert!(u[j].is_finite() && u[j].abs() <= 3.0);
                assert!((u[j] - last[j]).abs() <= 0.1 + 1e-9, "rate limit");
            }
            last = u;
        }
        cycle(&mut c, &good, &mut u);
        let r = c.last_cycle().unwrap();
        assert_eq!(
            r.source,
            CommandSource::Optimal,
            "{solver}/{formulation}: recovers: {r:?}"
        );
    }
}

#[test]
fn one_iteration_is_not_enough_then_reconfigure_recovers() {
    for (solver, formulation) in variants() {
        let mut c = controller(RRBOT_YAML, solver, formulation);
        c.on_cleanup().unwrap();
        c.set_parameter("max_iterations", ParamValue::Integer(1))
            .unwrap();
        c.on_configure().unwrap();
        let x = [0.3, 0.0, -0.2, 0.0];
        c.on_activate(&x, Some(&[0.5, -0.5])).unwrap();
        c.reference_writer().write(&[0.0; 4]).unwrap();
        let mut u = [0.0; 2];
        let mut held = 0;
        for _ in 0..10 {
            cycle(&mut c, &x, &mut u);
            let r = c.last_cycle().unwrap();
            if r.source.is_fallback() {
                held += 1;
                assert_eq!(c.diagnostics().unwrap().get(TailField::HoldFlag), 1.0);
            }
            assert!(u.iter().all(|v| v.is_finite() && v.abs() <= 3.0));
        }
        // An active-set method may finish a small problem in one iteration; an interior point
        // or ADMM method cannot.
        if solver != "activeset" {
            assert!(
                held > 0,
                "{solver}/{formulation}: max_iterations = 1 must fail"
            );
        }
        c.on_deactivate().unwrap();
        c.on_cleanup().unwrap();
        c.set_parameter("max_iterations", ParamValue::Integer(4000))
            .unwrap();
        c.on_configure().unwrap();
        c.on_activate(&x, Some(&u)).unwrap();
        cycle(&mut c, &x, &mut u);
        assert_eq!(c.last_cycle().unwrap().source, CommandSource::Optimal);
    }
}

/// The effort-rate limit spans one control period: at 1 kHz with dt = 0.01 the first command
/// moves at most 10 N·m/s · 1 ms = 0.01 from `u₋₁ = 0`, and so does every later one; at the
/// default period (dt) the first move may reach 0.1. A reference far away wants the full
/// effort, so the limit is what binds. The command is the QP's own (optimal, not a guard
/// rejection): the first rate row and the command guard bound the same interval. The period
/// is changed after configure, as a node does.
#[test]
fn the_first_command_moves_at_most_rate_times_the_period() {
    let x = [0.0; 4];
    for (solver, formulation) in variants() {
        let mut c = controller(RRBOT_YAML, solver, formulation);
        for (period, max_move) in [
            (Duration::from_millis(1), 0.01),
            (Duration::from_millis(10), 0.1),
            (Duration::from_millis(1), 0.01),
        ] {
            c.set_expected_period(period).unwrap();
            c.on_activate(&x, None).unwrap();
            c.reference_writer().write(&[1.0, 0.0, -1.0, 0.0]).unwrap();
            let (mut u, mut last) = ([0.0; 2], [0.0; 2]);
            for k in 0..5 {
                assert_eq!(cycle(&mut c, &x, &mut u), ReturnType::Ok);
                let r = c.last_cycle().unwrap();
                let what = format!("{solver}/{formulation} T = {period:?} cycle {k}");
                assert_eq!(r.source, CommandSource::Optimal, "{what}: {r:?}");
                for j in 0..2 {
                    let du = (u[j] - last[j]).abs();
                    assert!(du <= max_move * (1.0 + 1e-9), "{what}: |Δu| = {du}");
                    assert!(
                        du >= 0.99 * max_move,
                        "{what}: the limit binds, |Δu| = {du}"
                    );
                }
                last = u;
            }
            c.on_deactivate().unwrap();
        }
    }
}

/// A new period after configure rebuilds the solver on the new prediction grid, with the
/// weights of a retune made while inactive; the result is the same as configuring at that
/// period from the start with those weights.
#[test]
fn a_new_period_after_configure_rebuilds_the_grid_with_the_retuned_weights() {
    let x = [0.3, 0.0];
    for (solver, formulation) in variants() {
        let mut c = controller(FREE_YAML, solver, formulation);
        c.parameter_handle()
            .set("R_diag", ParamValue::DoubleArray(vec![1.0]))
            .unwrap();
        c.set_expected_period(Duration::from_millis(1)).unwrap();
        assert_eq!(c.weights().unwrap().r, [1.0], "{solver}/{formulation}");
        assert_eq!(c.config().unwrap().control_period, 0.001);
        c.on_activate(&[0.0, 0.0], None).unwrap();
        c.reference_writer().write(&[0.0, 0.0]).unwrap();
        let mut u = [0.0];
        cycle(&mut c, &x, &mut u);
        assert_eq!(c.last_cycle().unwrap().source, CommandSource::Optimal);

        let fresh_yaml = FREE_YAML.replace("R_diag: [0.01]", "R_diag: [1.0]");
        let mut f = MpcController::new();
        f.on_init().unwrap();
        f.load_parameters_yaml(&fresh_yaml, None).unwrap();
        f.set_parameter("solver", ParamValue::String(solver.into()))
            .unwrap();
        f.set_parameter("formulation", ParamValue::String(formulation.into()))
            .unwrap();
        f.set_expected_period(Duration::from_millis(1)).unwrap();
        f.on_configure().unwrap();
        f.on_activate(&[0.0, 0.0], None).unwrap();
        f.reference_writer().write(&[0.0, 0.0]).unwrap();
        let mut uf = [0.0];
        cycle(&mut f, &x, &mut uf);
        assert!(
            (uf[0] - u[0]).abs() < 1e-6 * (1.0 + uf[0].abs()),
            "{solver}/{formulation}: rebuilt {} vs configured at 1 kHz {}",
            u[0],
            uf[0]
        );
    }
}
