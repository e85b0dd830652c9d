//! Real-time proof: 1,000 `update()` calls while another thread writes references (good and
//! bad), retunes Q/R/S (good and bad) and reads diagnostics — zero heap allocations and zero
//! deallocations on the real-time thread inside `update()`; the same while another thread
//! sets joint trajectories (now, later, bad), cancels them and reads their feedback.
//!
//! `allocation_counter` is this test binary's global allocator. It counts per thread, inside
//! `measure(..)` only, and the control thread measures only around each `update()` call, so
//! the other thread's (legitimate) allocations are not counted. The first test below checks
//! that the counter sees what it must (it is the workspace's one self-test of the counter;
//! the other zero-allocation tests rely on it).
//!
//! "Nothing allocated, nothing freed" is `count_total == 0 && count_current == 0`:
//! `count_total` counts allocations in the window (a `realloc` is an allocation plus a
//! free, the trait's default the crate keeps) and `count_current` is allocations minus frees
//! there, so a free of memory allocated before the window makes it negative. Hence frees =
//! `count_total − count_current`.

mod common;

use allocation_counter::{measure, opt_out, AllocationInfo};
use common::{mock_controller, RRBOT_YAML};
use mpc_config::config::MpcConfig;
use mpc_config::params::ParamValue;
use mpc_controller::backends::BackendRegistry;
use mpc_controller::{
    ControllerError, DefaultSolverBuilder, LoanedInterfaces, MpcController, ReturnType,
    SolverBuilder,
};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{
    MpcDims, MpcInput, MpcOutcome, MpcSolver, WeightTuner, WeightUpdate, Weights,
};
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use mpc_traits::{ModelError, SolverError};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

thread_local! {
    /// `PauseCountingInSolve` pauses only while this is set (per thread: tests run in parallel).
    static PAUSE_IN_SOLVE: Cell<bool> = const { Cell::new(true) };
}

/// (allocations, frees) in a `measure` window.
fn allocs_frees(info: AllocationInfo) -> (u64, i64) {
    (
        info.count_total,
        info.count_total as i64 - info.count_current,
    )
}

/// The counter itself works (otherwise a zero proves nothing): on this thread it sees an
/// allocation, a free (also of memory allocated before the window), a `realloc`, and hides
/// what runs under `opt_out`; another thread allocating during the window is not counted.
#[test]
fn the_counter_sees_allocations_on_this_thread_only() {
    let info = measure(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert_eq!(allocs_frees(info), (1, 1), "allocate and free");
    let mut kept = Vec::new();
    let info = measure(|| kept = std::hint::black_box(vec![1u8; 64]));
    assert_eq!(allocs_frees(info), (1, 0), "allocate, keep");
    let info = measure(|| kept.reserve_exact(4096));
    assert_eq!(allocs_frees(info), (1, 1), "realloc");
    let info = measure(|| drop(kept));
    assert_eq!(allocs_frees(info), (0, 1), "free of older memory");
    let info = measure(|| opt_out(|| drop(std::hint::black_box(vec![1u8; 64]))));
    assert_eq!(allocs_frees(info), (0, 0), "opt_out");

    let stop = Arc::new(AtomicBool::new(false));
    let made = Arc::new(AtomicUsize::new(0));
    let (stop2, made2) = (stop.clone(), made.clone());
    let other = std::thread::spawn(move || {
        while !stop2.load(Ordering::Relaxed) {
            drop(std::hint::black_box(vec![1u8; 64]));
            made2.fetch_add(1, Ordering::Relaxed);
        }
    });
    let info = measure(|| {
        let start = made.load(Ordering::Relaxed);
        while made.load(Ordering::Relaxed) < start + 1000 {
            std::thread::yield_now();
        }
    });
    stop.store(true, Ordering::Relaxed);
    other.join().unwrap();
    assert_eq!(
        allocs_frees(info),
        (0, 0),
        "another thread's allocations are not counted here"
    );
}

/// 1,000 cycles with a busy non-RT thread; returns (what `update()` allocated and freed on
/// this thread, retunes, references). With an estimator configured the busy thread also
/// retunes its process noise (a new Kalman gain every time).
fn hammer(c: &mut MpcController, nx: usize, horizon: usize) -> (AllocationInfo, u64, u64) {
    let estimator = c.config().is_some_and(|cfg| cfg.estimator.is_some());
    let x0 = vec![0.05; nx];
    c.on_activate(&x0, None).unwrap();
    let writer = c.reference_writer();
    let params = c.parameter_handle();
    let reader = c.diagnostics_reader();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let q0 = c.weights().unwrap().q.clone();
    let nu = c.weights().unwrap().r.len();
    let busy = std::thread::spawn(move || {
        let mut i = 0u64;
        let mut published = 0u64;
        while !stop2.load(Ordering::Relaxed) {
            let a = 0.01 * (i % 7) as f64;
            let _ = writer.write(&vec![a; nx]);
            let _ = writer.write(&vec![a; nx * horizon]);
            assert!(writer.write(&vec![a; nx + 1]).is_err());
            assert!(writer.write(&vec![f64::NAN; nx]).is_err());
            let scale = 1.0 + (i % 3) as f64;
            let q: Vec<f64> = q0.iter().map(|w| w * scale).collect();
            params.set("Q_diag", ParamValue::DoubleArray(q)).unwrap();
            params
                .set("R_diag", ParamValue::DoubleArray(vec![0.1 * scale; nu]))
                .unwrap();
            params
                .set("S_diag", ParamValue::DoubleArray(vec![1.0; nu]))
                .unwrap();
            assert!(params
                .set("R_diag", ParamValue::DoubleArray(vec![-1.0; nu]))
                .is_err());
            assert!(params.set("dt", ParamValue::Double(0.02)).is_err());
            if estimator {
                let noise = vec![1e-8 * scale; nx];
                params
                    .set("estimator_process_noise", ParamValue::DoubleArray(noise))
                    .unwrap();
                assert!(params
                    .set(
                        "estimator_measurement_noise",
                        ParamValue::DoubleArray(vec![0.0; nx])
                    )
                    .is_err());
            }
            if reader.read_new(|d| d.len()).is_some() {
                published += 1;
            }
            i += 1;
            std::thread::sleep(Duration::from_micros(200));
        }
        published
    });

    let before = c.stats();
    let mut u = vec![0.0; nu];
    let mut state = x0.clone();
    let mut in_update = AllocationInfo::default();
    for k in 0..1000 {
        state[0] = 0.05 + 0.01 * ((k % 50) as f64 / 50.0);
        let mut r = ReturnType::Error;
        in_update += measure(|| {
            r = c.update(
                Duration::from_millis(k),
                Duration::from_millis(10),
                LoanedInterfaces {
                    state: &state,
                    command: &mut u,
                },
            )
        });
        assert_eq!(r, ReturnType::Ok);
        // Pace the loop (outside the counted window) so that references and retunes keep
        // arriving between cycles, as they would at 1 kHz.
        std::thread::sleep(Duration::from_micros(100));
    }
    stop.store(true, Ordering::Relaxed);
    let published = busy.join().unwrap();
    assert!(published > 0, "the reader saw diagnostics");
    let after = c.stats();
    assert!(u.iter().all(|v| v.is_finite()));
    (
        in_update,
        after.retunes_applied - before.retunes_applied,
        after.references_received - before.references_received,
    )
}

#[test]
fn a_thousand_cycles_with_references_and_retunes_allocate_nothing_mock_solver() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.on_configure().unwrap();
    let (in_update, retunes, refs) = hammer(&mut c, 4, 10);
    let (allocs, frees) = allocs_frees(in_update);
    println!("mock: {allocs} allocations, {frees} frees, {retunes} retunes and {refs} references applied in 1000 cycles");
    assert!(
        retunes > 0 && refs > 0,
        "retunes {retunes}, references {refs}"
    );
    assert_eq!(allocs, 0, "allocations inside update()");
    assert_eq!(frees, 0, "deallocations inside update()");
    // A node may deactivate / reactivate from its real-time thread (e.g. on stale joint
    // states): those transitions allocate nothing either (and take no lock).
    let info = measure(|| {
        c.on_deactivate().unwrap();
        c.on_activate(&[0.0; 4], Some(&[0.0, 0.0])).unwrap();
    });
    assert_eq!(
        allocs_frees(info),
        (0, 0),
        "on_deactivate + on_activate: (allocations, frees)"
    );
}

/// Delegates to a real solver, with counting paused (`opt_out`) inside `solve()` only when the
/// backend declares that its solve allocates (Clarabel): the controller's own path, the real
/// formulation's `apply_weights` (Hessian value update) and everything else stay counted.
struct PauseCountingInSolve(Box<dyn MpcSolver>);

impl MpcSolver for PauseCountingInSolve {
    fn dims(&self) -> MpcDims {
        self.0.dims()
    }
    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError> {
        if !self.0.allocates_in_solve() || !PAUSE_IN_SOLVE.get() {
            return self.0.solve(input);
        }
        let mut r = None;
        opt_out(|| r = Some(self.0.solve(input)));
        r.expect("opt_out runs its closure")
    }
    fn inputs(&self) -> &[f64] {
        self.0.inputs()
    }
    fn slacks(&self) -> &[f64] {
        self.0.slacks()
    }
    fn predicted_states(&self) -> &[f64] {
        self.0.predicted_states()
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn weights(&self) -> &Weights {
        self.0.weights()
    }
    fn tuner(&self) -> Box<dyn WeightTuner> {
        self.0.tuner()
    }
    fn apply_weights(&mut self, update: &WeightUpdate) -> Result<(), SolverError> {
        self.0.apply_weights(update)
    }
    fn backend(&self) -> &'static str {
        self.0.backend()
    }
    fn allocates_in_solve(&self) -> bool {
        self.0.allocates_in_solve()
    }
    fn supports_input_offset(&self) -> bool {
        self.0.supports_input_offset()
    }
    fn supports_general_update(&self) -> bool {
        self.0.supports_general_update()
    }
    fn update_general(&mut self, terms: &GeneralTerms) -> Result<(), SolverError> {
        self.0.update_general(terms)
    }
    fn set_input_offset(&mut self, offset: &[f64]) -> Result<(), SolverError> {
        self.0.set_input_offset(offset)
    }
}

#[test]
fn a_thousand_cycles_allocate_nothing_on_the_real_stack() {
    real_stack_allocates_nothing(&[], None);
}

/// The same with the Kalman filter on each disturbance model (input: the QP's shifted input
/// bounds; output: the shifted reference; none: the filter alone), its gain retuned from the
/// busy thread. (The RRBot file's model is two free joints, so `output` gets a spring.)
#[test]
fn a_thousand_cycles_with_the_estimator_allocate_nothing_on_the_real_stack() {
    for disturbance in ["input", "output", "none"] {
        let mut extra = vec![
            ("estimator", ParamValue::String("kalman".into())),
            ("disturbance", ParamValue::String(disturbance.into())),
        ];
        if disturbance == "output" {
            let a = [
                1.0, 0.01, 0.0, 0.0, -0.1, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.01, 0.0, 0.0, -0.1, 1.0,
            ];
            extra.push(("A_data", ParamValue::DoubleArray(a.to_vec())));
        }
        real_stack_allocates_nothing(&extra, None);
    }
}

/// The same with `input_reference: model` (the feed-forward solved from the model's stages
/// every cycle), alone and with the estimator's input disturbance.
#[test]
fn a_thousand_cycles_with_the_model_input_reference_allocate_nothing_on_the_real_stack() {
    let model = ("input_reference", ParamValue::String("model".into()));
    real_stack_allocates_nothing(std::slice::from_ref(&model), None);
    let kalman = ("estimator", ParamValue::String("kalman".into()));
    real_stack_allocates_nothing(&[model, kalman], None);
}

/// The same with the general terms (an output cost on both positions with a state-space
/// reference, so the busy thread's state references apply; full rate and cross weights; a
/// soft general row; a hard terminal set on the velocities): every solver takes them on the
/// real-time path without allocating.
#[test]
fn a_thousand_cycles_with_general_terms_allocate_nothing_on_the_real_stack() {
    real_stack_allocates_nothing(&general_terms(), None);
}

/// The same with every general value replaced in every cycle (`set_stage_terms`: each
/// stage's `C_k` turned by an angle that moves with the state, the row's bounds opening and
/// closing): the provider and the solvers that take new values (riccati, and every QP backend
/// on the sparse form) allocate nothing.
#[test]
fn a_thousand_cycles_with_new_general_values_each_cycle_allocate_nothing() {
    real_stack_allocates_nothing(&general_terms(), Some(|| Box::new(Moving(0.0))));
}

/// New values for the terms of [`general_terms`] each cycle, from arithmetic alone.
struct Moving(f64);

impl StageTerms for Moving {
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        self.0 += 1e-3;
        let o = terms.output.as_mut().expect("configured");
        for (k, c) in o.c.values_mut().iter_mut().enumerate() {
            let x = at.plan_states.get(k * 4).copied().unwrap_or(at.x0[0]);
            let th = 0.1 * (self.0 + x + 0.01 * k as f64).sin();
            c[(0, 0)] = th.cos();
            c[(0, 1)] = th.sin();
        }
        let r = terms.rows.as_mut().expect("configured");
        for (k, (lo, hi)) in r
            .lower
            .values_mut()
            .iter_mut()
            .zip(r.upper.values_mut())
            .enumerate()
        {
            let w = 0.5 + 0.1 * (self.0 + k as f64).cos();
            (lo[0], hi[0]) = (-w, w);
        }
        Ok(())
    }
}

/// An output cost on both positions with a state-space reference, full weights, a soft general
/// row and a hard terminal set on the velocities (the RRBot file's 4 states, 2 inputs).
fn general_terms() -> Vec<(&'static str, ParamValue)> {
    let d = |v: &[f64]| ParamValue::DoubleArray(v.to_vec());
    vec![
        ("C_data", d(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0])),
        ("W_data", d(&[10.0, 1.0, 1.0, 10.0])),
        ("output_reference", ParamValue::String("states".into())),
        ("N_data", d(&[0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.01])),
        (
            "Q_data",
            d(&[
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ]),
        ),
        ("R_data", d(&[0.1, 0.0, 0.0, 0.1])),
        ("S_data", d(&[0.5, 0.1, 0.1, 0.5])),
        ("G_data", d(&[1.0, 0.0, -1.0, 0.0])),
        ("constraint_lower", d(&[-0.5])),
        ("constraint_upper", d(&[0.5])),
        ("constraint_soft_indices", ParamValue::IntegerArray(vec![0])),
        (
            "terminal_G_data",
            d(&[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        ),
        ("terminal_lower", d(&[-5.0, -5.0])),
        ("terminal_upper", d(&[5.0, 5.0])),
    ]
}

/// What makes a stage-terms provider for a test.
type MakeStageTerms = fn() -> Box<dyn StageTerms>;

fn real_stack_allocates_nothing(extra: &[(&str, ParamValue)], stage_terms: Option<MakeStageTerms>) {
    // At the default period (dt = 10 ms, the uniform grid) and at 1 kHz (the grid's first
    // interval 1 ms, set after configure as a node does: the solver is rebuilt for it).
    // Every built-in solver: the QP backends and the structured `riccati`.
    let names = BackendRegistry::builtin().names().join(" ");
    for (name, period) in names
        .split(' ')
        .flat_map(|k| [(k, None), (k, Some(Duration::from_millis(1)))])
    {
        for formulation in ["condensed", "sparse"] {
            if stage_terms.is_some() && formulation == "condensed" && name != "riccati" {
                continue; // refused at configure (stage_terms.rs tests it)
            }
            let mut c = MpcController::new();
            c.on_init().unwrap();
            if let Some(make) = stage_terms {
                c.set_stage_terms(make()).unwrap();
            }
            c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
            for (name, value) in extra {
                c.set_parameter(name, value.clone()).unwrap();
            }
            c.set_parameter("solver", ParamValue::String(name.into()))
                .unwrap();
            c.set_parameter("formulation", ParamValue::String(formulation.into()))
                .unwrap();
            c.set_parameter("terminal_cost", ParamValue::String("dare".into()))
                .unwrap();
            c.set_solver_builder(Box::new(
                |m: Arc<dyn ModelBase>,
                 cfg: &MpcConfig|
                 -> Result<Box<dyn MpcSolver>, ControllerError> {
                    Ok(Box::new(PauseCountingInSolve(
                        DefaultSolverBuilder.build(m, cfg)?,
                    )))
                },
            ))
            .unwrap();
            c.on_configure().unwrap();
            if let Some(p) = period {
                c.set_expected_period(p).unwrap();
            }
            let paused = c.solver().unwrap().allocates_in_solve();
            let (in_update, retunes, refs) = hammer(&mut c, 4, 10);
            let (allocs, frees) = allocs_frees(in_update);
            println!(
                "{}/{formulation} period {period:?} {extra:?}: {allocs} allocations, {frees} frees in update() over 1000 cycles \
                 ({retunes} retunes, {refs} references applied){}",
                name,
                if paused { "; the backend's own solve() is excluded: it declares that it allocates" } else { "" }
            );
            assert!(retunes > 0 && refs > 0);
            assert_eq!((allocs, frees), (0, 0), "{}/{formulation}", name);
            if stage_terms.is_some() {
                // The new values were taken: the cycles solved, none fell back.
                let st = c.stats();
                assert_eq!(st.fallbacks, 0, "{name}/{formulation}: {st:?}");
            }
            let (allocs, frees) = allocs_frees(measure(|| {
                c.on_deactivate().unwrap();
                c.on_activate(&[0.0; 4], Some(&[0.0, 0.0])).unwrap();
            }));
            println!(
                "  {}/{formulation} on_deactivate + on_activate: {allocs} allocations, {frees} frees",
                name,
            );
            if paused {
                // For the record: what the backend's solve allocates per cycle.
                let mut u = [0.0; 2];
                let x = [0.05, 0.0, 0.05, 0.0];
                PAUSE_IN_SOLVE.set(false);
                let info = measure(|| {
                    for _ in 0..100 {
                        c.update(
                            Duration::ZERO,
                            Duration::ZERO,
                            LoanedInterfaces {
                                state: &x,
                                command: &mut u,
                            },
                        );
                    }
                });
                PAUSE_IN_SOLVE.set(true);
                println!(
                    "  {}/{formulation} solve() itself: {:.1} Rust-heap allocations per cycle \
                     (a C library's own malloc is not seen by this counter)",
                    name,
                    info.count_total as f64 / 100.0
                );
            }
        }
    }
}

/// A planner-like trajectory of `points` waypoints with velocities and accelerations for the
/// RRBot's two joints, starting at `start` (0 = now).
fn planned(points: usize, amplitude: f64, start: Duration) -> mpc_controller::JointTrajectory {
    use mpc_controller::trajectory::TrajectoryPoint;
    let pts = (1..=points)
        .map(|k| {
            let s = k as f64 / points as f64;
            let (q, v, a) = if k == points {
                (amplitude, 0.0, 0.0)
            } else {
                (amplitude * s, amplitude, 0.0)
            };
            TrajectoryPoint {
                positions: vec![q, -q],
                velocities: vec![v, -v],
                accelerations: vec![a, -a],
                time_from_start: Duration::from_millis(20 * k as u64),
            }
        })
        .collect();
    mpc_controller::JointTrajectory {
        joint_names: vec!["joint2".into(), "joint1".into()],
        points: pts,
        start_time: start,
    }
}

/// 1,000 cycles while another thread sets trajectories (now, later, partial, bad), cancels
/// and reads the feedback: `update()` samples, replaces, promotes, checks tolerances and
/// publishes without allocating or freeing. Returns how many distinct trajectories were in
/// force.
fn trajectory_hammer(c: &mut MpcController) -> (AllocationInfo, usize) {
    use mpc_controller::trajectory::{JointTolerance, TrajectoryTolerances};
    c.on_activate(&[0.0; 4], None).unwrap();
    let handle = c.trajectory_handle();
    let reader = handle.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let busy = std::thread::spawn(move || {
        let tolerances = TrajectoryTolerances {
            path: vec![JointTolerance {
                name: "joint1".into(),
                position: 10.0,
                ..Default::default()
            }],
            goal: vec![JointTolerance {
                name: "joint2".into(),
                position: 1e-3,
                velocity: 1e-2,
                ..Default::default()
            }],
            goal_time: Duration::from_millis(50),
        };
        let mut i = 0u64;
        while !stop2.load(Ordering::Relaxed) {
            let amplitude = 0.05 * (1 + i % 5) as f64;
            if i % 3 == 0 {
                // a later start (the controller's clock: the cycle index in ms); it waits
                let now = reader.with_feedback(|f| f.time).unwrap_or(0.0);
                let later = Duration::from_secs_f64(now + 0.05);
                let _ = handle.set_trajectory(&planned(4, -amplitude, later));
            } else {
                let now = planned(8, amplitude, Duration::ZERO);
                let _ = handle.set_trajectory_with_tolerances(&now, &tolerances);
            }
            if i % 7 == 0 {
                handle.cancel().unwrap();
            }
            let mut bad = planned(3, amplitude, Duration::ZERO);
            bad.points[1].positions[0] = f64::NAN;
            assert!(handle.set_trajectory(&bad).is_err());
            i += 1;
            std::thread::sleep(Duration::from_micros(300));
        }
    });
    let mut seen = std::collections::BTreeSet::new();
    let mut waited = false;
    let mut u = [0.0; 2];
    let mut x = [0.0; 4];
    let mut in_update = AllocationInfo::default();
    for k in 0..1000u64 {
        let mut r = ReturnType::Error;
        in_update += measure(|| {
            r = c.update(
                Duration::from_millis(k),
                Duration::from_millis(1),
                LoanedInterfaces {
                    state: &x,
                    command: &mut u,
                },
            )
        });
        assert_eq!(r, ReturnType::Ok);
        // the model itself as the plant, at 1 ms
        for j in 0..2 {
            x[2 * j] += 0.001 * x[2 * j + 1] + 0.5e-6 * u[j];
            x[2 * j + 1] += 0.001 * u[j];
        }
        if let Some((active, waiting)) = active_and_waiting(c) {
            seen.extend(active);
            waited |= waiting;
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    stop.store(true, Ordering::Relaxed);
    busy.join().unwrap();
    assert!(
        waited,
        "a trajectory with a later start waited in some cycle"
    );
    (in_update, seen.len())
}

/// The trajectory in force and whether one waits (read outside the counted window).
fn active_and_waiting(c: &MpcController) -> Option<(Option<u64>, bool)> {
    c.trajectory_handle()
        .with_feedback(|f| (f.active.map(|id| id.0), f.queued.is_some()))
}

#[test]
fn a_thousand_cycles_sampling_and_replacing_trajectories_allocate_nothing() {
    // the mock solver, and every built-in solver on the real stack, at 1 kHz
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.on_configure().unwrap();
    c.set_expected_period(Duration::from_millis(1)).unwrap();
    let (info, trajectories) = trajectory_hammer(&mut c);
    println!(
        "mock: {:?} allocations/frees, {trajectories} trajectories in force",
        allocs_frees(info)
    );
    assert!(trajectories > 5, "{trajectories} trajectories taken");
    assert_eq!(
        allocs_frees(info),
        (0, 0),
        "mock: (allocations, frees) inside update()"
    );
    for name in BackendRegistry::builtin().names() {
        let mut c = MpcController::new();
        c.on_init().unwrap();
        c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
        c.set_parameter("solver", ParamValue::String(name.to_string()))
            .unwrap();
        // The feed-forward along the sampled trajectory, too.
        c.set_parameter("input_reference", ParamValue::String("model".into()))
            .unwrap();
        c.set_solver_builder(Box::new(
            |m: Arc<dyn ModelBase>,
             cfg: &MpcConfig|
             -> Result<Box<dyn MpcSolver>, ControllerError> {
                Ok(Box::new(PauseCountingInSolve(
                    DefaultSolverBuilder.build(m, cfg)?,
                )))
            },
        ))
        .unwrap();
        c.on_configure().unwrap();
        c.set_expected_period(Duration::from_millis(1)).unwrap();
        let (info, trajectories) = trajectory_hammer(&mut c);
        println!(
            "{name}: {:?} allocations/frees in update(), {trajectories} trajectories in force",
            allocs_frees(info)
        );
        assert!(trajectories > 5, "{name}: {trajectories}");
        assert_eq!(
            allocs_frees(info),
            (0, 0),
            "{name}: (allocations, frees) inside update()"
        );
    }
}
