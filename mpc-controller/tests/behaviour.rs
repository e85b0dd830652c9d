//! Reference channel, live retuning, fallback and diagnostics, against the deterministic mock
//! solver (so each decision of the controller can be forced and checked exactly).

mod common;

use common::{mock_controller, step, try_step, Mode, RRBOT_YAML};
use mpc_config::params::ParamValue;
use mpc_controller::{
    CommandSource, FallbackReason, LoanedInterfaces, ParameterError, ReferenceError, ReturnType,
    UpdateError,
};
use mpc_diagnostics::{DiagnosticsLayout, TailField};
use std::time::Duration;

const X0: [f64; 4] = [0.1, 0.0, -0.1, 0.0];

fn active() -> (
    mpc_controller::MpcController,
    std::sync::Arc<common::MockControl>,
) {
    let (mut c, m) = mock_controller(RRBOT_YAML);
    c.on_configure().unwrap();
    c.on_activate(&X0, None).unwrap();
    (c, m)
}

// ------------------------------------------------------------------ reference

#[test]
fn references_of_wrong_length_or_non_finite_are_rejected_with_a_reason() {
    let (mut c, mock) = active();
    let w = c.reference_writer();
    let mut u = [0.0; 2];
    w.write(&[0.5, 0.0, 0.5, 0.0]).unwrap();
    let e = w.write(&[1.0; 5]).unwrap_err();
    assert_eq!(
        e,
        ReferenceError::WrongLength {
            got: 5,
            nx: 4,
            horizon: 10,
            trajectory: 40
        }
    );
    assert!(e.to_string().contains("expected 4 values"), "{e}");
    assert!(e.to_string().contains("or 40 values"), "{e}");
    let e = w.write(&[0.0, f64::NAN, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, ReferenceError::NonFinite { index: 1, .. }));
    assert!(e.to_string().contains("not finite"));
    assert!(w.write(&[f64::INFINITY; 40]).is_err());

    let r = c
        .try_update(
            Duration::ZERO,
            Duration::ZERO,
            LoanedInterfaces {
                state: &X0,
                command: &mut u,
            },
        )
        .unwrap();
    assert!(r.reference_updated);
    assert_eq!(
        c.reference(),
        Some(&[0.5, 0.0, 0.5, 0.0][..]),
        "last good kept"
    );
    assert_eq!(mock.reference_len(), 4);
    assert_eq!(c.stats().references_received, 1);

    // A trajectory is passed whole with preview (the default).
    let traj: Vec<f64> = (0..40).map(|i| i as f64 * 0.01).collect();
    w.write(&traj).unwrap();
    step(&mut c, &X0, &mut u);
    assert_eq!(mock.reference_len(), 40);
    assert_eq!(c.reference().unwrap(), &traj[..]);
    let d = c.diagnostics().unwrap();
    let l = d.layout();
    assert_eq!(&d.as_slice()[l.reference()], &traj[..4], "diagnostics: r₁");
    // No new message: the same reference stays, not re-counted.
    let r = c
        .try_update(
            Duration::ZERO,
            Duration::ZERO,
            LoanedInterfaces {
                state: &X0,
                command: &mut u,
            },
        )
        .unwrap();
    assert!(!r.reference_updated);
    assert_eq!(c.stats().references_received, 2);
}

#[test]
fn without_preview_a_trajectory_uses_its_first_setpoint() {
    let (mut c, mock) = mock_controller(RRBOT_YAML);
    c.set_parameter("reference_preview", ParamValue::Bool(false))
        .unwrap();
    c.on_configure().unwrap();
    c.on_activate(&X0, None).unwrap();
    let traj: Vec<f64> = (0..40).map(|i| i as f64).collect();
    c.reference_writer().write(&traj).unwrap();
    let mut u = [0.0; 2];
    step(&mut c, &X0, &mut u);
    assert_eq!(mock.reference_len(), 4);
    assert_eq!(&c.reference().unwrap()[..4], &traj[..4]);
}

#[test]
fn a_reference_written_while_inactive_is_discarded_at_activation() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    let w = c.reference_writer();
    assert_eq!(w.write(&X0), Err(ReferenceError::NotConfigured));
    c.on_configure().unwrap();
    w.write(&[1.0, 0.0, 1.0, 0.0]).unwrap();
    c.on_activate(&X0, None).unwrap();
    let mut u = [0.0; 2];
    step(&mut c, &X0, &mut u);
    assert_eq!(c.reference(), Some(&X0[..]));
    assert_eq!(u, [0.0, 0.0], "at the reference: no effort");
}

// ------------------------------------------------------------------ retuning

#[test]
fn a_retune_from_another_thread_takes_effect_next_cycle_and_larger_r_shrinks_u() {
    let (mut c, _) = active();
    c.reference_writer().write(&[0.0; 4]).unwrap();
    let mut u = [0.0; 2];
    let x = [0.3, 0.0, 0.2, 0.0];
    // Rate limit 10 N·m/s · 0.01 s = 0.1 per step: 40 steps reach the unconstrained value.
    for _ in 0..40 {
        step(&mut c, &x, &mut u);
    }
    let before = u[0].abs();
    assert!(before > 0.0);
    let h = c.parameter_handle();
    std::thread::spawn(move || {
        h.set("R_diag", ParamValue::DoubleArray(vec![1000.0, 1000.0]))
            .unwrap()
    })
    .join()
    .unwrap();
    assert_eq!(
        c.weights().unwrap().r,
        [0.1, 0.1],
        "not before the next cycle"
    );
    let r = c
        .try_update(
            Duration::ZERO,
            Duration::ZERO,
            LoanedInterfaces {
                state: &x,
                command: &mut u,
            },
        )
        .unwrap();
    assert!(r.retune_applied);
    assert_eq!(c.weights().unwrap().r, [1000.0, 1000.0]);
    for _ in 0..40 {
        step(&mut c, &x, &mut u);
    }
    assert!(
        u[0].abs() < before,
        "|u| {} should shrink below {before}",
        u[0].abs()
    );
    assert_eq!(
        c.get_parameter("R_diag"),
        Some(ParamValue::DoubleArray(vec![1000.0, 1000.0]))
    );
    assert_eq!(c.stats().retunes_applied, 1);
    assert_eq!(c.parameter_handle().retunes_accepted(), 1);
}

#[test]
fn an_invalid_retune_is_refused_and_changes_nothing() {
    let (mut c, _) = active();
    let h = c.parameter_handle();
    let mut u = [0.0; 2];
    step(&mut c, &X0, &mut u);
    let w0 = c.weights().unwrap().clone();
    let p0 = c.parameters();
    for (name, value, field) in [
        ("R_diag", vec![-1.0, 0.1], "R_diag[0]"),
        ("Q_diag", vec![1.0, 1.0], "Q_diag"),
        ("S_diag", vec![f64::NAN, 1.0], "S_diag[0]"),
    ] {
        let e = h.try_set(name, ParamValue::DoubleArray(value)).unwrap_err();
        match &e {
            ParameterError::Invalid(ce) => assert_eq!(ce.field, field),
            e => panic!("{e}"),
        }
        assert!(e.to_string().contains(field), "{e}");
    }
    assert!(h.set("R_diag", ParamValue::String("big".into())).is_err());
    let r = c
        .try_update(
            Duration::ZERO,
            Duration::ZERO,
            LoanedInterfaces {
                state: &X0,
                command: &mut u,
            },
        )
        .unwrap();
    assert!(!r.retune_applied);
    assert_eq!(c.weights().unwrap(), &w0);
    assert_eq!(c.parameters(), p0);
    assert_eq!(h.retunes_accepted(), 0);
}

#[test]
fn other_parameters_need_reconfigure_while_configured() {
    let (mut c, _) = active();
    let h = c.parameter_handle();
    let e = h
        .set("prediction_horizon", ParamValue::Integer(5))
        .unwrap_err();
    assert!(e.contains("needs reconfigure"), "{e}");
    assert!(e.contains("deactivate → cleanup"), "{e}");
    assert_eq!(h.get("prediction_horizon"), Some(ParamValue::Integer(10)));
    let listed = h.list();
    let dt = listed.iter().find(|p| p.descriptor.name == "dt").unwrap();
    assert!(dt.read_only_now);
    let q = listed
        .iter()
        .find(|p| p.descriptor.name == "Q_diag")
        .unwrap();
    assert!(!q.read_only_now);
    assert_eq!(
        q.value,
        Some(ParamValue::DoubleArray(vec![100.0, 1.0, 100.0, 1.0]))
    );
    c.on_deactivate().unwrap();
    let e = h.try_set("dt", ParamValue::Double(0.02)).unwrap_err();
    assert!(matches!(e, ParameterError::NeedsReconfigure { .. }));
    // A retune while inactive is applied at activation.
    h.set("Q_diag", ParamValue::DoubleArray(vec![1.0, 1.0, 1.0, 1.0]))
        .unwrap();
    c.on_activate(&X0, None).unwrap();
    assert_eq!(c.weights().unwrap().q, [1.0; 4]);
    // After cleanup everything may change again, and is kept for the next configure.
    c.on_deactivate().unwrap();
    c.on_cleanup().unwrap();
    h.set("prediction_horizon", ParamValue::Integer(5)).unwrap();
    c.on_configure().unwrap();
    assert_eq!(c.config().unwrap().spec.horizon, 5);
    assert_eq!(c.config().unwrap().spec.weights.q, [1.0; 4]);
}

// ------------------------------------------------------------------ fallback

#[test]
fn failed_solves_step_through_the_plan_then_hold_then_recover() {
    let (mut c, mock) = active();
    c.reference_writer().write(&[0.0; 4]).unwrap();
    let mut u = [0.0; 2];
    for _ in 0..5 {
        step(&mut c, &X0, &mut u);
    }
    assert_eq!(c.last_cycle().unwrap().source, CommandSource::Optimal);
    let plan: Vec<f64> = c.solver().unwrap().inputs().to_vec();
    let mut last = u;
    mock.set(Mode::Fail);
    for k in 1..=12 {
        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
        let r = c.last_cycle().unwrap();
        let d = c.diagnostics().unwrap();
        assert_eq!(d.get(TailField::HoldFlag), 1.0);
        assert_eq!(d.get(TailField::ApproximateFlag), 0.0);
        assert_eq!(d.as_slice()[DiagnosticsLayout::SOLVED], 0.0);
        assert_eq!(
            r.fallback_reason,
            Some(FallbackReason::Solver(
                mpc_traits::solver::SolverStatus::MaxIterations
            ))
        );
        if k < 10 {
            assert_eq!(r.source, CommandSource::PlanStep(k));
            assert_eq!(
                u,
                [plan[2 * k], plan[2 * k + 1]],
                "u_{k} of the last good plan"
            );
        } else {
            assert_eq!(r.source, CommandSource::Hold);
            assert_eq!(u, last, "hold once the plan is used up");
        }
        for j in 0..2 {
            assert!(u[j].is_finite() && u[j].abs() <= 3.0);
            assert!(
                (u[j] - last[j]).abs() <= 0.1 + 1e-12,
                "rate limit from the last command"
            );
        }
        last = u;
    }
    assert_eq!(c.stats().fallbacks, 12);
    mock.set(Mode::Normal);
    step(&mut c, &X0, &mut u);
    assert_eq!(c.last_cycle().unwrap().source, CommandSource::Optimal);
    assert_eq!(c.diagnostics().unwrap().get(TailField::HoldFlag), 0.0);
}

/// At a control period of dt/4 the plan lives on the grid `t₁ = T`, `t_k = T + (k−1)·dt`:
/// `u₀` was for the period just over, and each later step covers four periods. The fallback
/// follows the plan in time (u₁ for four periods, then u₂ for four, ...), not a step a
/// period.
#[test]
fn at_a_faster_rate_the_fallback_follows_the_plan_in_time() {
    let (mut c, m) = mock_controller(RRBOT_YAML);
    let dt = 0.01; // RRBOT_YAML's
    c.set_expected_period(Duration::from_secs_f64(dt / 4.0))
        .unwrap();
    c.on_configure().unwrap();
    assert_eq!(c.config().unwrap().dt, dt);
    c.on_activate(&X0, None).unwrap();
    c.reference_writer().write(&[0.0; 4]).unwrap();
    let mut u = [0.0; 2];
    for _ in 0..5 {
        step(&mut c, &X0, &mut u);
    }
    m.set(Mode::Fail);
    let sources: Vec<CommandSource> = (0..10)
        .map(|_| {
            step(&mut c, &X0, &mut u);
            c.last_cycle().unwrap().source
        })
        .collect();
    use CommandSource::PlanStep as P;
    assert_eq!(
        sources,
        [P(1), P(1), P(1), P(1), P(2), P(2), P(2), P(2), P(3), P(3)]
    );
}

#[test]
fn an_approximate_solution_is_used_and_flagged() {
    let (mut c, mock) = active();
    mock.set(Mode::Approximate);
    let mut u = [0.0; 2];
    step(&mut c, &[0.5, 0.0, 0.5, 0.0], &mut u);
    let r = c.last_cycle().unwrap();
    assert_eq!(r.source, CommandSource::Approximate);
    let d = c.diagnostics().unwrap();
    assert_eq!(d.get(TailField::ApproximateFlag), 1.0);
    assert_eq!(d.get(TailField::HoldFlag), 0.0);
    assert_eq!(d.as_slice()[DiagnosticsLayout::SOLVED], 0.0);
    assert!(u[0] != 0.0);
}

#[test]
fn nan_or_out_of_limit_solutions_never_reach_the_command() {
    for (mode, reason) in [
        (Mode::NanSolution, FallbackReason::NonFiniteSolution),
        (Mode::OutOfLimits, FallbackReason::OutsideLimits),
        (
            Mode::Infeasible,
            FallbackReason::Solver(mpc_traits::solver::SolverStatus::PrimalInfeasible),
        ),
    ] {
        let (mut c, mock) = active();
        mock.set(mode);
        let mut u = [0.0; 2];
        assert_eq!(step(&mut c, &[0.5, 0.0, 0.5, 0.0], &mut u), ReturnType::Ok);
        let r = c.last_cycle().unwrap();
        assert_eq!(r.source, CommandSource::Hold, "{mode:?}");
        assert_eq!(r.fallback_reason, Some(reason));
        assert_eq!(u, [0.0, 0.0]);
        let d = c.diagnostics().unwrap();
        assert!(
            d.as_slice().iter().all(|v| v.is_finite()),
            "{mode:?}: {:?}",
            d.as_slice()
        );
    }
}

#[test]
fn a_non_finite_state_returns_error_and_holds() {
    let (mut c, _) = active();
    c.reference_writer().write(&[0.0; 4]).unwrap();
    let mut u = [0.0; 2];
    for _ in 0..3 {
        step(&mut c, &X0, &mut u);
    }
    let before = u;
    let r = c.try_update(
        Duration::ZERO,
        Duration::ZERO,
        LoanedInterfaces {
            state: &[0.1, f64::NAN, 0.0, 0.0],
            command: &mut u,
        },
    );
    assert_eq!(r, Err(UpdateError::NonFiniteState { index: 1 }));
    assert!(u.iter().all(|v| v.is_finite()));
    assert_eq!(
        c.last_cycle().unwrap().fallback_reason,
        Some(FallbackReason::NonFiniteState)
    );
    // The plan's next step, within the rate limit of the last command.
    assert_eq!(c.last_cycle().unwrap().source, CommandSource::PlanStep(1));
    for j in 0..2 {
        assert!((u[j] - before[j]).abs() <= 0.1 + 1e-12);
    }
    assert_eq!(c.diagnostics().unwrap().get(TailField::HoldFlag), 1.0);
    assert_eq!(c.stats().faults, 1);
    assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok, "recovers");
}

// ------------------------------------------------------------------ diagnostics & deadline

#[test]
fn diagnostics_layout_every_index_for_nx4_nu2() {
    let (mut c, _) = active();
    let reader = c.diagnostics_reader();
    assert_eq!(reader.latest(), None, "nothing before the first cycle");
    let r = [0.2, 0.0, -0.2, 0.0];
    c.reference_writer().write(&r).unwrap();
    let mut u = [0.0; 2];
    step(&mut c, &X0, &mut u);
    step(&mut c, &X0, &mut u);
    let d = c.diagnostics().unwrap().as_slice().to_vec();
    assert_eq!(d.len(), 34);
    assert_eq!(d[0], 4.0);
    assert_eq!(d[1], 2.0);
    assert!((d[2] - 11.0).abs() < 1e-9, "solve time µs");
    assert_eq!(d[3], 7.0, "iterations");
    assert_eq!(d[4], 1.0, "solved");
    assert_eq!(&d[5..9], &X0);
    assert_eq!(&d[9..13], &r);
    for i in 0..4 {
        assert_eq!(d[13 + i], r[i] - X0[i], "tracking error = r − x");
    }
    assert_eq!(&d[17..19], &u);
    assert_eq!(d[19], 2.5, "objective = MpcOutcome.cost");
    assert!((d[20] - 2.0).abs() < 1e-9, "setup = refresh time µs");
    assert!(d[21] > 0.0 && d[21] < 1e6, "cycle time µs");
    assert_eq!(
        d[22],
        mpc_traits::solver::SolverStatus::Solved as i64 as f64
    );
    assert_eq!(d[23], 1e-9);
    assert_eq!(d[24], 1e-9);
    assert_eq!(d[25], 0.0, "approximate");
    assert_eq!(d[26], 0.0, "hold");
    assert_eq!(d[27], 1.0, "cycle index (second cycle)");
    assert_eq!(d[28], 0.0, "deadline");
    assert_eq!(d[29], 0.25, "max slack");
    assert_eq!(d[30], 0.25, "slack L1");
    assert_eq!(d[31], 1.0, "slacks > 1e-6");
    assert!(
        d[32] > 0.0 && d[32] <= d[21],
        "feedback time µs, within the cycle"
    );
    assert_eq!(d[33], 0.0, "no preparation with a fixed model");
    assert_eq!(
        reader.latest(),
        Some(d.clone()),
        "reader sees the same array"
    );
    assert_eq!(DiagnosticsLayout::from_array(&d).unwrap().len(), 34);
}

const TWO_STATE_YAML: &str = r#"
prediction_horizon: 5
dt: 0.1
A_data: [1.0, 0.1, 0.0, 1.0]
B_data: [0.005, 0.1]
Q_diag: [1.0, 0.5]
R_diag: [0.01]
input_lower: [-1.0]
input_upper: [1.0]
"#;

#[test]
fn diagnostics_layout_every_index_for_nx2_nu1_raw_interfaces() {
    let (mut c, mock) = mock_controller(TWO_STATE_YAML);
    c.on_configure().unwrap();
    assert!(c.state_interface_configuration().names.is_empty());
    c.on_activate(&[1.0, 0.0], None).unwrap();
    c.reference_writer().write(&[0.0, 0.0]).unwrap();
    let mut u = [0.0; 1];
    step(&mut c, &[1.0, 0.0], &mut u);
    mock.set(Mode::Infeasible);
    step(&mut c, &[1.0, 0.0], &mut u);
    let d = c.diagnostics().unwrap().as_slice().to_vec();
    let l = DiagnosticsLayout::new(2, 1);
    assert_eq!(d.len(), 5 + 3 * 2 + 1 + 15);
    assert_eq!(d.len(), l.len());
    assert_eq!((d[0], d[1]), (2.0, 1.0));
    assert_eq!(d[4], 0.0, "not solved");
    assert_eq!(&d[5..7], &[1.0, 0.0], "state");
    assert_eq!(&d[7..9], &[0.0, 0.0], "reference");
    assert_eq!(&d[9..11], &[-1.0, 0.0], "error");
    assert_eq!(d[11], u[0], "control");
    let j = 12;
    assert_eq!(l.tail_start(), j);
    assert_eq!(d[j], -1.0, "objective not available (NaN cost) → −1");
    assert_eq!(
        d[j + 3],
        mpc_traits::solver::SolverStatus::PrimalInfeasible as i64 as f64
    );
    assert_eq!(d[j + 4], -1.0, "NaN residual → −1");
    assert_eq!(d[j + 5], -1.0);
    assert_eq!(d[j + 6], 0.0);
    assert_eq!(d[j + 7], 1.0, "hold");
    assert_eq!(d[j + 8], 1.0, "cycle index");
    assert_eq!(d[j + 10], 0.0, "no slacks reported on a hold cycle");
    assert_eq!(d[j + 11], 0.0);
    assert_eq!(d[j + 12], 0.0);
    assert!(d.iter().all(|v| v.is_finite()));
}

#[test]
fn a_cycle_longer_than_the_expected_period_is_flagged() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.set_expected_period(Duration::from_nanos(1)).unwrap();
    c.on_configure().unwrap();
    assert_eq!(c.expected_period(), Some(Duration::from_nanos(1)));
    c.on_activate(&X0, None).unwrap();
    let mut u = [0.0; 2];
    step(&mut c, &X0, &mut u);
    assert!(c.last_cycle().unwrap().deadline_missed);
    assert_eq!(c.diagnostics().unwrap().get(TailField::DeadlineMissed), 1.0);
    assert_eq!(c.stats().deadline_misses, 1);
    c.on_deactivate().unwrap();
    c.set_expected_period(Duration::from_secs(1)).unwrap();
    c.on_activate(&X0, None).unwrap();
    step(&mut c, &X0, &mut u);
    assert!(!c.last_cycle().unwrap().deadline_missed);
    assert_eq!(c.diagnostics().unwrap().get(TailField::DeadlineMissed), 0.0);
}

// ------------------------------------------------------------------ giving up

#[test]
fn after_max_consecutive_failures_update_returns_error_but_still_writes_the_fallback() {
    let (mut c, mock) = mock_controller(RRBOT_YAML);
    c.set_parameter("max_consecutive_failures", ParamValue::Integer(3))
        .unwrap();
    c.on_configure().unwrap();
    c.on_activate(&X0, None).unwrap();
    let mut u = [0.0; 2];
    assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
    mock.set(Mode::Infeasible);
    // Two failed cycles are handled (plan steps, flagged) and are not errors.
    for _ in 0..2 {
        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
        assert!(c.last_cycle().unwrap().source.is_fallback());
    }
    // The third gives up: ERROR for the controller manager, a safe command all the same.
    let before = u;
    assert_eq!(
        try_step(&mut c, &X0, &mut u).unwrap_err(),
        UpdateError::ConsecutiveFailures { count: 3, limit: 3 }
    );
    assert!(c.last_cycle().unwrap().source.is_fallback());
    assert!(u.iter().all(|v| v.is_finite()));
    for j in 0..2 {
        assert!(
            (u[j] - before[j]).abs() <= 0.1 + 1e-12,
            "within the rate limit"
        );
    }
    assert_eq!(c.diagnostics().unwrap().get(TailField::HoldFlag), 1.0);
    assert_eq!(
        step(&mut c, &X0, &mut u),
        ReturnType::Error,
        "and every failed cycle after"
    );
    assert_eq!(c.stats().faults, 2);
    // The first usable solve ends it, and the count starts again.
    mock.set(Mode::Normal);
    assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
    mock.set(Mode::Fail);
    assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
}

#[test]
fn by_default_failures_never_make_update_an_error() {
    let (mut c, mock) = active();
    mock.set(Mode::Infeasible);
    let mut u = [0.0; 2];
    for _ in 0..100 {
        assert_eq!(step(&mut c, &X0, &mut u), ReturnType::Ok);
    }
    assert_eq!(c.last_cycle().unwrap().source, CommandSource::Hold);
}

#[test]
fn a_negative_max_consecutive_failures_is_refused_by_name() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.set_parameter("max_consecutive_failures", ParamValue::Integer(-1))
        .unwrap();
    let e = c.on_configure().unwrap_err().to_string();
    assert!(
        e.contains("max_consecutive_failures") && e.contains("≥ 0"),
        "{e}"
    );
}
