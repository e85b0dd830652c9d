//! Real-time proof: 1,000 `update()` calls while another thread writes references (good and
//! bad), retunes Q/R/S (good and bad) and reads diagnostics — zero heap allocations and zero
//! deallocations on the real-time thread inside `update()`.
//!
//! The counting allocator is this test binary's own `#[global_allocator]`. It counts only
//! while a thread-local flag is set, and the flag is set only on the control thread around
//! each `update()` call, so the other thread's (legitimate) allocations are not counted.
//!
//! `unsafe` here is the unavoidable `unsafe impl GlobalAlloc` forwarding to `System`; the
//! library itself is `#![forbid(unsafe_code)]`.

mod common;

use common::{mock_controller, RRBOT_YAML};
use mpc_controller::backends::is_available;
use mpc_controller::{
    ControllerError, DefaultSolverBuilder, LoanedInterfaces, MpcController, ReturnType,
    SolverBuilder,
};
use mpc_traits::config::{MpcConfig, SolverKind};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{
    MpcDims, MpcInput, MpcOutcome, MpcSolver, WeightTuner, WeightUpdate, Weights,
};
use mpc_traits::params::ParamValue;
use mpc_traits::SolverError;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

struct Counting;

/// Per-thread counting state: tests run in parallel, and each must see only its own thread.
struct Counters {
    on: Cell<bool>,
    /// `PauseCountingInSolve` pauses only while this is set.
    pause_in_solve: Cell<bool>,
    allocs: Cell<usize>,
    frees: Cell<usize>,
}

thread_local! {
    static COUNTERS: Counters = const {
        Counters {
            on: Cell::new(false),
            pause_in_solve: Cell::new(true),
            allocs: Cell::new(0),
            frees: Cell::new(0),
        }
    };
}

fn note(free: bool) {
    // `try_with`: never touch a destroyed thread-local during thread teardown.
    let _ = COUNTERS.try_with(|c| {
        if c.on.get() {
            let n = if free { &c.frees } else { &c.allocs };
            n.set(n.get() + 1);
        }
    });
}

// SAFETY: every method forwards unchanged to `System`, which upholds the `GlobalAlloc`
// contract; the counting touches only const-initialised thread-local `Cell`s (no allocation,
// no destructor registration).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(false);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(false);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(false);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note(true);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with counting on for this thread.
fn counted<R>(f: impl FnOnce() -> R) -> R {
    COUNTERS.with(|c| c.on.set(true));
    let r = f();
    COUNTERS.with(|c| c.on.set(false));
    r
}

/// (allocations, deallocations) counted on this thread so far.
fn counts() -> (usize, usize) {
    COUNTERS.with(|c| (c.allocs.get(), c.frees.get()))
}

/// The counter itself works (otherwise a zero proves nothing).
#[test]
fn the_counter_sees_allocations_on_this_thread_only() {
    let before = counts();
    let v = counted(|| std::hint::black_box(vec![1u8; 64]));
    counted(|| drop(v));
    let after = counts();
    assert_eq!((after.0 - before.0, after.1 - before.1), (1, 1));
    std::thread::spawn(|| counted(|| std::hint::black_box(vec![1u8; 64])))
        .join()
        .unwrap();
    assert_eq!(
        counts(),
        after,
        "another thread's allocations are not counted here"
    );
}

/// 1,000 cycles with a busy non-RT thread; returns (allocations, frees, retunes, references).
fn hammer(c: &mut MpcController, nx: usize, horizon: usize) -> (usize, usize, u64, u64) {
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
    let (a0, f0) = counts();
    for k in 0..1000 {
        state[0] = 0.05 + 0.01 * ((k % 50) as f64 / 50.0);
        let r = counted(|| {
            c.update(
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
    let (a1, f1) = counts();
    stop.store(true, Ordering::Relaxed);
    let published = busy.join().unwrap();
    assert!(published > 0, "the reader saw diagnostics");
    let after = c.stats();
    assert!(u.iter().all(|v| v.is_finite()));
    (
        a1 - a0,
        f1 - f0,
        after.retunes_applied - before.retunes_applied,
        after.references_received - before.references_received,
    )
}

#[test]
fn a_thousand_cycles_with_references_and_retunes_allocate_nothing_mock_solver() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.on_configure().unwrap();
    let (allocs, frees, retunes, refs) = hammer(&mut c, 4, 10);
    println!("mock: {allocs} allocations, {frees} frees, {retunes} retunes and {refs} references applied in 1000 cycles");
    assert!(
        retunes > 0 && refs > 0,
        "retunes {retunes}, references {refs}"
    );
    assert_eq!(allocs, 0, "allocations inside update()");
    assert_eq!(frees, 0, "deallocations inside update()");
    // A node may deactivate / reactivate from its real-time thread (e.g. on stale joint
    // states): those transitions allocate nothing either (and take no lock).
    let before = counts();
    counted(|| {
        c.on_deactivate().unwrap();
        c.on_activate(&[0.0; 4], Some(&[0.0, 0.0])).unwrap();
    });
    assert_eq!(counts(), before, "on_deactivate + on_activate allocated");
}

/// Delegates to a real solver, with counting paused inside `solve()` only when the backend
/// declares that its solve allocates (Clarabel): the controller's own path, the real
/// formulation's `apply_weights` (Hessian value update) and everything else stay counted.
struct PauseCountingInSolve(Box<dyn MpcSolver>);

impl MpcSolver for PauseCountingInSolve {
    fn dims(&self) -> MpcDims {
        self.0.dims()
    }
    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError> {
        if !self.0.allocates_in_solve() || !COUNTERS.with(|c| c.pause_in_solve.get()) {
            return self.0.solve(input);
        }
        let was = COUNTERS.with(|c| c.on.replace(false));
        let r = self.0.solve(input);
        COUNTERS.with(|c| c.on.set(was));
        r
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
}

#[test]
fn a_thousand_cycles_allocate_nothing_on_the_real_stack() {
    for kind in [
        SolverKind::ActiveSet,
        SolverKind::Clarabel,
        SolverKind::Osqp,
    ] {
        if !is_available(kind) {
            continue;
        }
        for formulation in ["condensed", "sparse"] {
            let mut c = MpcController::new();
            c.on_init().unwrap();
            c.load_parameters_yaml(RRBOT_YAML, None).unwrap();
            c.set_parameter("solver", ParamValue::String(kind.name().into()))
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
            let paused = c.solver().unwrap().allocates_in_solve();
            let (allocs, frees, retunes, refs) = hammer(&mut c, 4, 10);
            println!(
                "{}/{formulation}: {allocs} allocations, {frees} frees in update() over 1000 cycles \
                 ({retunes} retunes, {refs} references applied){}",
                kind.name(),
                if paused { "; the backend's own solve() is excluded: it declares that it allocates" } else { "" }
            );
            assert!(retunes > 0 && refs > 0);
            assert_eq!((allocs, frees), (0, 0), "{}/{formulation}", kind.name());
            let before = counts();
            counted(|| {
                c.on_deactivate().unwrap();
                c.on_activate(&[0.0; 4], Some(&[0.0, 0.0])).unwrap();
            });
            let after = counts();
            println!(
                "  {}/{formulation} on_deactivate + on_activate: {} allocations, {} frees",
                kind.name(),
                after.0 - before.0,
                after.1 - before.1
            );
            if paused {
                // For the record: what the backend's solve allocates per cycle.
                let mut u = [0.0; 2];
                let x = [0.05, 0.0, 0.05, 0.0];
                COUNTERS.with(|c| c.pause_in_solve.set(false));
                let (a0, _) = counts();
                for _ in 0..100 {
                    counted(|| {
                        c.update(
                            Duration::ZERO,
                            Duration::ZERO,
                            LoanedInterfaces {
                                state: &x,
                                command: &mut u,
                            },
                        )
                    });
                }
                let (a1, _) = counts();
                COUNTERS.with(|c| c.pause_in_solve.set(true));
                println!(
                    "  {}/{formulation} solve() itself: {:.1} Rust-heap allocations per cycle \
                     (a C library's own malloc is not seen by this counter)",
                    kind.name(),
                    (a1 - a0) as f64 / 100.0
                );
            }
        }
    }
}
