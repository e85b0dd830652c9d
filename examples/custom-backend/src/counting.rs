//! A user-defined QP backend: a wrapper around any [`QpBackend`] that counts the calls the
//! controller makes (setups, solves, warm and cold starts, iterations), shared with whoever
//! registered it.

use mpc_controller::backends::BackendFactory;
use mpc_traits::qp::{QpBounds, QpProblem};
use mpc_traits::solver::{DualWarmStart, QpBackend, QpSettings, QpSolver, SolveInfo};
use mpc_traits::SolverError;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// What a [`Counting`] backend has seen. Atomic counters: the solver runs on the controller's
/// real-time thread, the reader anywhere; an atomic add neither allocates nor locks.
#[derive(Debug, Default)]
pub struct CallCounts {
    setups: AtomicU64,
    solves: AtomicU64,
    iterations: AtomicU64,
    warm_starts: AtomicU64,
    cold_starts: AtomicU64,
}

impl CallCounts {
    /// Backends set up (one per configure).
    pub fn setups(&self) -> u64 {
        self.setups.load(Ordering::Relaxed)
    }
    /// Solves run.
    pub fn solves(&self) -> u64 {
        self.solves.load(Ordering::Relaxed)
    }
    /// Iterations over all solves.
    pub fn iterations(&self) -> u64 {
        self.iterations.load(Ordering::Relaxed)
    }
    /// Warm starts given.
    pub fn warm_starts(&self) -> u64 {
        self.warm_starts.load(Ordering::Relaxed)
    }
    /// Cold starts asked for.
    pub fn cold_starts(&self) -> u64 {
        self.cold_starts.load(Ordering::Relaxed)
    }
}

fn bump(c: &AtomicU64, by: u64) {
    c.fetch_add(by, Ordering::Relaxed);
}

/// The backend `B`, with every call counted into shared [`CallCounts`].
pub struct Counting<B> {
    inner: B,
    counts: Arc<CallCounts>,
}

impl<B: QpBackend> Counting<B> {
    /// Sets `B` up for `problem` and counts into `counts`.
    pub fn setup(
        problem: &QpProblem,
        settings: &QpSettings,
        counts: Arc<CallCounts>,
    ) -> Result<Self, SolverError> {
        let inner = B::setup(problem, settings)?;
        bump(&counts.setups, 1);
        Ok(Self { inner, counts })
    }

    /// The factory to register (`BackendRegistry::register_factory`): each configure sets up
    /// a new `Counting<B>` counting into `counts`.
    pub fn factory(counts: Arc<CallCounts>) -> impl BackendFactory {
        CountingFactory::<B> {
            counts,
            backend: PhantomData,
        }
    }

    /// The wrapped backend.
    pub fn inner(&self) -> &B {
        &self.inner
    }
}

/// A factory object (rather than a closure) to show the trait: setup lives in `setup`.
struct CountingFactory<B> {
    counts: Arc<CallCounts>,
    backend: PhantomData<fn() -> B>,
}

impl<B: QpBackend> BackendFactory for CountingFactory<B> {
    fn setup(
        &self,
        problem: &QpProblem,
        settings: &QpSettings,
    ) -> Result<Box<dyn QpSolver>, SolverError> {
        Ok(Box::new(Counting::<B>::setup(
            problem,
            settings,
            self.counts.clone(),
        )?))
    }
}

impl<B: QpSolver> QpSolver for Counting<B> {
    fn backend(&self) -> &'static str {
        "counting"
    }
    fn dimensions(&self) -> (usize, usize) {
        self.inner.dimensions()
    }
    fn update_linear_term(&mut self, q: &[f64]) -> Result<(), SolverError> {
        self.inner.update_linear_term(q)
    }
    fn update_bounds(&mut self, bounds: QpBounds<'_>) -> Result<(), SolverError> {
        self.inner.update_bounds(bounds)
    }
    fn update_hessian(&mut self, p_values: &[f64]) -> Result<(), SolverError> {
        self.inner.update_hessian(p_values)
    }
    fn update_constraint_matrix(&mut self, a_values: &[f64]) -> Result<(), SolverError> {
        self.inner.update_constraint_matrix(a_values)
    }
    fn warm_start(
        &mut self,
        primal: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), SolverError> {
        bump(&self.counts.warm_starts, 1);
        self.inner.warm_start(primal, dual)
    }
    fn cold_start(&mut self) {
        bump(&self.counts.cold_starts, 1);
        self.inner.cold_start()
    }
    fn solve(&mut self) -> SolveInfo {
        let info = self.inner.solve();
        bump(&self.counts.solves, 1);
        bump(&self.counts.iterations, u64::from(info.iterations));
        info
    }
    fn primal(&self) -> &[f64] {
        self.inner.primal()
    }
    fn dual_bounds(&self) -> &[f64] {
        self.inner.dual_bounds()
    }
    fn dual_rows(&self) -> &[f64] {
        self.inner.dual_rows()
    }
    fn allocates_in_solve(&self) -> bool {
        self.inner.allocates_in_solve()
    }
}
