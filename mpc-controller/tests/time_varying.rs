//! Time-varying prediction models (`prediction_model: at_state | along_plan`) in closed loop
//! on a nonlinear plant: a damped pendulum swung ±1.2 rad, where the model linearised once at
//! the bottom is wrong by a quarter of the gravity torque. Re-linearising must track several
//! times better than the fixed model, `along_plan` must prepare after the command (its
//! feedback excludes the preparation), nothing may allocate in `update()`, and a missing or
//! mismatched linearizer is a configuration error naming `prediction_model`.

use allocation_counter::measure;
use mpc_controller::{
    CommandSource, ControllerError, CycleReport, LoanedInterfaces, MpcController,
};
use mpc_traits::model::{Linearizer, LtiModel, StageMut};
use mpc_traits::ModelError;
use nalgebra::{Matrix2, Matrix4, Vector2};
use std::time::Duration;

/// θ̈ = −(g/l) sin θ − c θ̇ + u / I  (θ = 0 hanging down).
const G_OVER_L: f64 = 19.62;
const DAMPING: f64 = 0.2;
const INERTIA: f64 = 0.25;
const DT: f64 = 0.01;
const HORIZON: usize = 20;

fn dynamics(x: Vector2<f64>, u: f64) -> Vector2<f64> {
    Vector2::new(x[1], -G_OVER_L * x[0].sin() - DAMPING * x[1] + u / INERTIA)
}

/// Exact ZOH of the pendulum linearised at `(x, u)`: `exp` of the augmented matrix by a
/// Taylor series (‖M·dt‖ < 0.3 here, so 20 terms are exact to rounding). Stack only.
fn discretize(x: Vector2<f64>, u: f64, dt: f64) -> (Matrix2<f64>, Vector2<f64>, Vector2<f64>) {
    let a = Matrix2::new(0.0, 1.0, -G_OVER_L * x[0].cos(), -DAMPING);
    let b = Vector2::new(0.0, 1.0 / INERTIA);
    let c = dynamics(x, u) - a * x - b * u;
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(a * dt));
    m.fixed_view_mut::<2, 1>(0, 2).copy_from(&(b * dt));
    m.fixed_view_mut::<2, 1>(0, 3).copy_from(&(c * dt));
    let (mut e, mut term) = (Matrix4::identity(), Matrix4::identity());
    for k in 1..20 {
        term = term * m / k as f64;
        e += term;
    }
    (
        e.fixed_view::<2, 2>(0, 0).into_owned(),
        e.fixed_view::<2, 1>(0, 2).into_owned(),
        e.fixed_view::<2, 1>(0, 3).into_owned(),
    )
}

struct Pendulum;

impl Linearizer for Pendulum {
    fn nx(&self) -> usize {
        2
    }
    fn nu(&self) -> usize {
        1
    }
    fn linearize(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), ModelError> {
        if x.iter().chain(u).any(|v| !v.is_finite()) {
            return Err(ModelError::Linearization {
                what: "non-finite state or input",
            });
        }
        let (a, b, c) = discretize(Vector2::new(x[0], x[1]), u[0], dt);
        for i in 0..2 {
            for j in 0..2 {
                out.a[(i, j)] = a[(i, j)];
            }
            out.b[(i, 0)] = b[i];
            out.c[i] = c[i];
        }
        Ok(())
    }
}

/// The model linearised once at the bottom, at rest.
fn bottom_model() -> LtiModel {
    let (a, b, c) = discretize(Vector2::zeros(), 0.0, DT);
    LtiModel::new(
        nalgebra::DMatrix::from_column_slice(2, 2, a.as_slice()),
        nalgebra::DMatrix::from_column_slice(2, 1, b.as_slice()),
        nalgebra::DVector::from_column_slice(c.as_slice()),
    )
    .unwrap()
}

fn yaml(prediction_model: &str) -> String {
    format!(
        "joints: [swing]\nprediction_horizon: {HORIZON}\ndt: {DT}\nQ_diag: [400.0, 1.0]\nR_diag: [0.01]\n\
         S_diag: [0.0]\ninput_lower: [-8.0]\ninput_upper: [8.0]\nterminal_cost: scaled_q\n\
         terminal_cost_scale: 5.0\nprediction_model: {prediction_model}\n"
    )
}

fn controller(prediction_model: &str, period: Duration) -> MpcController {
    controller_with(&yaml(prediction_model), period)
}

fn controller_with(yaml: &str, period: Duration) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(yaml, None).unwrap();
    c.set_model(Box::new(bottom_model())).unwrap();
    c.set_linearizer(Box::new(Pendulum)).unwrap();
    c.set_expected_period(period).unwrap();
    c.on_configure().unwrap();
    c
}

/// `θ_r(t) = 1.2 sin(2π·0.25·t)` and its derivative.
fn reference_at(t: f64) -> [f64; 2] {
    let w = 2.0 * std::f64::consts::PI * 0.25;
    [1.2 * (w * t).sin(), 1.2 * w * (w * t).cos()]
}

/// The reference preview on the prediction grid: `t + T`, then steps of `dt`.
fn preview(t: f64, period: f64, out: &mut [f64]) {
    for k in 0..HORIZON {
        let r = reference_at(t + period + k as f64 * DT);
        out[2 * k..2 * k + 2].copy_from_slice(&r);
    }
}

/// The plant over one period: RK4 in substeps of at most 1 ms.
fn advance(x: &mut Vector2<f64>, u: f64, period: f64) {
    let steps = (period / 1e-3).ceil() as usize;
    let h = period / steps as f64;
    for _ in 0..steps {
        let k1 = dynamics(*x, u);
        let k2 = dynamics(*x + k1 * (h / 2.0), u);
        let k3 = dynamics(*x + k2 * (h / 2.0), u);
        let k4 = dynamics(*x + k3 * h, u);
        *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
}

struct Run {
    rms: f64,
    reports: Vec<CycleReport>,
}

/// Closed loop for `seconds`, starting on the reference; position RMS after the first second.
fn run(prediction_model: &str, rate_hz: f64, seconds: f64) -> Run {
    run_with(&yaml(prediction_model), rate_hz, seconds)
}

fn run_with(yaml: &str, rate_hz: f64, seconds: f64) -> Run {
    let period = 1.0 / rate_hz;
    let mut c = controller_with(yaml, Duration::from_secs_f64(period));
    let mut x = Vector2::from(reference_at(0.0));
    c.on_activate(x.as_slice(), None).unwrap();
    let writer = c.reference_writer();
    let (mut r, mut u, mut reports) = (vec![0.0; 2 * HORIZON], [0.0], Vec::new());
    let (mut sq, mut count) = (0.0, 0usize);
    let cycles = (seconds * rate_hz).round() as usize;
    for i in 0..cycles {
        let t = i as f64 * period;
        preview(t, period, &mut r);
        writer.write(&r).unwrap();
        let io = LoanedInterfaces {
            state: x.as_slice(),
            command: &mut u,
        };
        reports.push(c.try_update(Duration::ZERO, Duration::ZERO, io).unwrap());
        advance(&mut x, u[0], period);
        if t + period >= 1.0 {
            let e = x[0] - reference_at(t + period)[0];
            sq += e * e;
            count += 1;
        }
    }
    Run {
        rms: (sq / count as f64).sqrt(),
        reports,
    }
}

fn all_optimal(run: &Run) -> bool {
    run.reports
        .iter()
        .all(|r| r.source == CommandSource::Optimal)
}

#[test]
fn relinearising_tracks_a_large_swing_several_times_better_than_the_fixed_model() {
    let fixed = run("fixed", 100.0, 6.0);
    let at_state = run("at_state", 100.0, 6.0);
    let along = run("along_plan", 100.0, 6.0);
    eprintln!(
        "pendulum ±1.2 rad at 100 Hz, position RMS: fixed {:.5}, at_state {:.5}, along_plan {:.5}",
        fixed.rms, at_state.rms, along.rms
    );
    assert!(all_optimal(&at_state) && all_optimal(&along));
    assert!(
        at_state.rms * 3.0 < fixed.rms,
        "at_state {} vs fixed {}",
        at_state.rms,
        fixed.rms
    );
    assert!(
        along.rms * 3.0 < fixed.rms,
        "along_plan {} vs fixed {}",
        along.rms,
        fixed.rms
    );
}

#[test]
fn every_backend_and_formulation_takes_the_changing_model() {
    let fixed = run("fixed", 100.0, 2.0);
    for backend in mpc_controller::BackendRegistry::builtin().names() {
        for formulation in ["condensed", "sparse"] {
            let config = format!(
                "{}solver: {}\nformulation: {formulation}\n",
                yaml("along_plan"),
                backend
            );
            let along = run_with(&config, 100.0, 2.0);
            let label = format!("{} / {formulation}", backend);
            eprintln!(
                "{label}: along_plan RMS {:.5} (fixed {:.5})",
                along.rms, fixed.rms
            );
            // OSQP (feature) may stop early within the approximate tolerances: usable too.
            assert!(
                along.reports.iter().all(|r| !r.source.is_fallback()),
                "{label}"
            );
            assert!(
                along.rms * 3.0 < fixed.rms,
                "{label}: {} vs {}",
                along.rms,
                fixed.rms
            );
        }
    }
}

#[test]
fn along_plan_prepares_after_the_command_and_at_state_does_not() {
    let along = run("along_plan", 100.0, 0.5);
    let at_state = run("at_state", 100.0, 0.5);
    for r in &along.reports[1..] {
        assert!(r.preparation_time > Duration::ZERO, "{r:?}");
        assert!(
            r.feedback_time + r.preparation_time <= r.compute_time,
            "{r:?}"
        );
    }
    assert!(at_state
        .reports
        .iter()
        .all(|r| r.preparation_time == Duration::ZERO));
}

/// Counts the stage linearisations of [`Pendulum`].
struct CountingPendulum(std::sync::Arc<std::sync::atomic::AtomicUsize>);

impl Linearizer for CountingPendulum {
    fn nx(&self) -> usize {
        2
    }
    fn nu(&self) -> usize {
        1
    }
    fn linearize(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), ModelError> {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Pendulum.linearize(x, u, dt, out)
    }
}

/// The first cycle after activation is prepared along a plan like every later one: the
/// activation linearises and solves ahead (not real time), so the first update() does no
/// linearisation before its solve — the same linearisations as the second, its preparation's
/// — and its command is optimal. At 1 kHz too (a sweep of windows).
#[test]
fn along_plan_prepares_the_first_cycle_at_activation() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    for rate in [100.0, 1000.0] {
        let period = 1.0 / rate;
        let calls = std::sync::Arc::new(AtomicUsize::new(0));
        let mut c = MpcController::new();
        c.on_init().unwrap();
        c.load_parameters_yaml(&yaml("along_plan"), None).unwrap();
        c.set_model(Box::new(bottom_model())).unwrap();
        c.set_linearizer(Box::new(CountingPendulum(calls.clone())))
            .unwrap();
        c.set_expected_period(Duration::from_secs_f64(period))
            .unwrap();
        c.on_configure().unwrap();
        let x = reference_at(0.0);
        c.on_activate(&x, None).unwrap();
        assert!(calls.load(Ordering::Relaxed) > 0, "{rate} Hz: activation");
        let (mut r, mut u) = (vec![0.0; 2 * HORIZON], [0.0]);
        let mut per_cycle = Vec::new();
        for i in 0..3 {
            preview(i as f64 * period, period, &mut r);
            c.reference_writer().write(&r).unwrap();
            let before = calls.load(Ordering::Relaxed);
            let io = LoanedInterfaces {
                state: &x,
                command: &mut u,
            };
            let report = c.try_update(Duration::ZERO, Duration::ZERO, io).unwrap();
            assert_eq!(
                report.source,
                CommandSource::Optimal,
                "{rate} Hz: {report:?}"
            );
            per_cycle.push(calls.load(Ordering::Relaxed) - before);
        }
        assert_eq!(per_cycle[0], per_cycle[1], "{rate} Hz: {per_cycle:?}");
    }
}

#[test]
fn along_plan_at_1_khz_tracks_with_dt_10_ms() {
    let along = run("along_plan", 1000.0, 3.0);
    let fixed = run("fixed", 1000.0, 3.0);
    eprintln!(
        "pendulum ±1.2 rad at 1 kHz, position RMS: fixed {:.5}, along_plan {:.5}",
        fixed.rms, along.rms
    );
    assert!(all_optimal(&along));
    assert!(
        along.rms * 3.0 < fixed.rms,
        "along_plan {} vs fixed {}",
        along.rms,
        fixed.rms
    );
}

/// `relinearize`: at `T = dt` every mode re-linearises every stage every cycle (the same loop,
/// bit for bit); at 1 kHz `per_step` and `per_step_batched` refresh stage 0 and a window of
/// the later stages each cycle (the batched one handing them over once per sweep) and track
/// as well as re-linearising everything, with both solvers that take a model.
#[test]
fn per_step_is_every_cycle_at_t_equal_dt_and_tracks_as_well_at_1_khz() {
    let with = |solver: &str, refresh: &str| {
        format!(
            "{}solver: {solver}\nrelinearize: {refresh}\n",
            yaml("along_plan")
        )
    };
    // Those compiled in (CI also runs this file with only clarabel, whose solve allocates
    // and which is left out here as in the allocation tests).
    let registry = mpc_controller::BackendRegistry::builtin();
    for solver in ["activeset", "riccati"]
        .into_iter()
        .filter(|s| registry.contains(s))
    {
        let every = run_with(&with(solver, "every_cycle"), 100.0, 3.0);
        for refresh in ["per_step", "per_step_batched"] {
            let windowed = run_with(&with(solver, refresh), 100.0, 3.0);
            assert_eq!(
                every.rms.to_bits(),
                windowed.rms.to_bits(),
                "{solver}, {refresh} at 100 Hz"
            );
        }
        let every = run_with(&with(solver, "every_cycle"), 1000.0, 3.0);
        for refresh in ["per_step", "per_step_batched"] {
            let windowed = run_with(&with(solver, refresh), 1000.0, 3.0);
            eprintln!(
                "{solver}, pendulum at 1 kHz, position RMS: every_cycle {:.6}, {refresh} {:.6}",
                every.rms, windowed.rms
            );
            assert!(
                all_optimal(&every) && all_optimal(&windowed),
                "{solver}, {refresh}"
            );
            assert!(
                windowed.rms <= 1.1 * every.rms,
                "{solver}: {refresh} {} vs every_cycle {}",
                windowed.rms,
                every.rms
            );
        }
    }
}

/// Every compiled-in backend whose solve does not allocate (Clarabel's does, and says so:
/// it is left out, as in `alloc_free.rs`), both time-varying models.
#[test]
fn update_allocates_nothing_with_a_time_varying_model() {
    let mut checked = 0;
    for backend in mpc_controller::BackendRegistry::builtin().names() {
        for (model, estimator) in [
            ("at_state", "none"),
            ("along_plan", "none"),
            ("at_state", "kalman"),
            ("along_plan", "kalman"),
        ] {
            let config = format!(
                "{}solver: {}\nestimator: {estimator}\n",
                yaml(model),
                backend
            );
            let mut c = controller_with(&config, Duration::from_millis(10));
            if c.solver().unwrap().allocates_in_solve() {
                eprintln!("{}: its solve allocates (declared); not counted", backend);
                continue;
            }
            assert_eq!(
                allocations_in_update(&mut c),
                0,
                "{} / {model} / estimator {estimator}",
                backend
            );
            checked += 1;
        }
    }
    eprintln!("{checked} backend × model combinations counted zero allocations");
}

/// Holds the pendulum at 0.5 rad for 4 s at 100 Hz under a constant `push` on the plant (a
/// torque the model does not know); the final angle.
fn hold(yaml: &str, push: f64) -> f64 {
    let mut c = controller_with(yaml, Duration::from_millis(10));
    let mut x = Vector2::zeros();
    c.on_activate(x.as_slice(), None).unwrap();
    c.reference_writer().write(&[0.5, 0.0]).unwrap();
    let mut u = [0.0];
    for _ in 0..400 {
        let io = LoanedInterfaces {
            state: x.as_slice(),
            command: &mut u,
        };
        c.try_update(Duration::ZERO, Duration::ZERO, io).unwrap();
        advance(&mut x, u[0] + push, DT);
    }
    x[0]
}

/// With a time-varying model too, the estimator removes the offset a constant push leaves:
/// the pushed pendulum settles where the unpushed one does (holding 0.5 rad costs effort,
/// which R weighs, so neither sits exactly on the reference).
#[test]
fn a_constant_push_leaves_no_offset_with_the_estimator_on_a_time_varying_model() {
    for model in ["at_state", "along_plan"] {
        let nominal = hold(&yaml(model), 0.0);
        let with = hold(&format!("{}estimator: kalman\n", yaml(model)), 0.5);
        let without = hold(&yaml(model), 0.5);
        eprintln!("{model}: unpushed {nominal:.6}, pushed with the estimator {with:.6}, without {without:.6}");
        assert!(
            (with - nominal).abs() <= 1e-4,
            "{model}: {with} vs {nominal}"
        );
        assert!(
            (without - nominal).abs() > 1e-3,
            "{model}: {without} vs {nominal}"
        );
    }
}

/// Allocations inside 300 closed-loop `update()` calls after 3 warm-up cycles.
fn allocations_in_update(c: &mut MpcController) -> u64 {
    let mut x = Vector2::from(reference_at(0.0));
    c.on_activate(x.as_slice(), None).unwrap();
    let writer = c.reference_writer();
    let (mut r, mut u) = (vec![0.0; 2 * HORIZON], [0.0]);
    let mut total = 0;
    for i in 0..303 {
        preview(i as f64 * DT, DT, &mut r);
        writer.write(&r).unwrap();
        let info = measure(|| {
            let io = LoanedInterfaces {
                state: x.as_slice(),
                command: &mut u,
            };
            c.try_update(Duration::ZERO, Duration::ZERO, io).unwrap();
        });
        if i >= 3 {
            total += info.count_total;
        }
        advance(&mut x, u[0], DT);
    }
    total
}

/// A linearizer for a different robot (three states).
struct WrongSize;

impl Linearizer for WrongSize {
    fn nx(&self) -> usize {
        3
    }
    fn nu(&self) -> usize {
        1
    }
    fn linearize(
        &mut self,
        _: &[f64],
        _: &[f64],
        _: f64,
        _: StageMut<'_>,
    ) -> Result<(), ModelError> {
        Ok(())
    }
}

#[test]
fn a_time_varying_model_needs_a_matching_linearizer() {
    let configure = |prediction_model: &str, linearizer: Option<Box<dyn Linearizer>>| {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        c.load_parameters_yaml(&yaml(prediction_model), None)?;
        c.set_model(Box::new(bottom_model())).unwrap();
        if let Some(l) = linearizer {
            c.set_linearizer(l).unwrap();
        }
        c.on_configure()
    };
    let message = |r: Result<(), ControllerError>| r.unwrap_err().to_string();
    let e = message(configure("along_plan", None));
    assert!(
        e.contains("prediction_model") && e.contains("set_linearizer"),
        "{e}"
    );
    let e = message(configure("at_state", Some(Box::new(WrongSize))));
    assert!(
        e.contains("prediction_model") && e.contains("nx = 3"),
        "{e}"
    );
    let e = message(configure("sometimes", Some(Box::new(Pendulum))));
    assert!(
        e.contains("prediction_model") && e.contains("along_plan"),
        "{e}"
    );
    // A fixed model ignores a linearizer it was given.
    assert!(configure("fixed", Some(Box::new(WrongSize))).is_ok());
}

#[test]
fn the_linearizer_survives_cleanup_and_a_failed_configure() {
    let mut c = controller("at_state", Duration::from_millis(10));
    c.on_cleanup().unwrap();
    c.on_configure().unwrap();
    c.on_cleanup().unwrap();
    // A failed configure (bad weights) keeps the linearizer for the next try.
    c.set_parameter(
        "R_diag",
        mpc_config::params::ParamValue::DoubleArray(vec![-1.0]),
    )
    .unwrap();
    assert!(c.on_configure().is_err());
    c.set_parameter(
        "R_diag",
        mpc_config::params::ParamValue::DoubleArray(vec![0.01]),
    )
    .unwrap();
    c.on_configure().unwrap();
}

#[test]
fn a_cleared_linearizer_is_gone_for_the_next_configure() {
    let mut c = controller("at_state", Duration::from_millis(10));
    assert!(c.clear_linearizer().is_err(), "only before configure");
    c.on_cleanup().unwrap();
    c.clear_linearizer().unwrap();
    // The model alone no longer makes a time-varying prediction: refused, not the old one.
    let e = c.on_configure().unwrap_err().to_string();
    assert!(
        e.contains("prediction_model") && e.contains("set_linearizer"),
        "{e}"
    );
    c.set_linearizer(Box::new(Pendulum)).unwrap();
    c.on_configure().unwrap();
}
