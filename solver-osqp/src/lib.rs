//! # solver-osqp
//!
//! The OSQP backend of the MPC framework: [`OsqpSolver`] implements
//! [`mpc_traits::solver::QpSolver`] on top of [OSQP](https://osqp.org) 0.6 (ADMM). ADMM
//! warm-starts well from the previous cycle's shifted solution, and after setup an update +
//! warm start + unpolished solve cycle allocates nothing, which makes it a real-time backend.
//! Downstream crates build it only behind their cargo feature `osqp` (the C library needs
//! CMake < 4; `.ci/install-osqp-deps.sh` installs it).
//!
//! ```
//! use mpc_traits::qp::{CscMatrix, QpProblem};
//! use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver, SolverStatus};
//! use solver_osqp::OsqpSolver;
//!
//! // min ½(z0² + z1²) − z0 − 3 z1   s.t.  z0 + z1 ≤ 1,  z ≥ 0
//! let inf = f64::INFINITY;
//! let problem = QpProblem {
//!     p: CscMatrix::from_fn_pattern(2, 2, |r, c| r == c, |_, _| 1.0),
//!     q: vec![-1.0, -3.0],
//!     a: CscMatrix::from_fn_pattern(1, 2, |_, _| true, |_, _| 1.0),
//!     l: vec![-inf],
//!     u: vec![1.0],
//!     lb: vec![0.0, 0.0],
//!     ub: vec![inf, inf],
//! };
//! let settings = QpSettings { eps_abs: 1e-7, eps_rel: 1e-7, ..QpSettings::default() };
//! let mut solver = OsqpSolver::setup(&problem, &settings)?;
//! assert_eq!(solver.solve().status, SolverStatus::Solved);
//! let z = solver.primal();
//! assert!(z[0].abs() < 1e-6 && (z[1] - 1.0).abs() < 1e-6);
//! // Row at its upper bound: y > 0; z0 at its lower bound: y_b0 < 0.
//! assert!((solver.dual_rows()[0] - 2.0).abs() < 1e-6);
//! assert!((solver.dual_bounds()[0] + 1.0).abs() < 1e-6);
//!
//! // Next cycle: new linear term, warm start from the last solution (primal and duals).
//! let (z, yb, yr) = (solver.primal().to_vec(), solver.dual_bounds().to_vec(), solver.dual_rows().to_vec());
//! solver.update_linear_term(&[-3.0, -1.0])?;
//! solver.warm_start(&z, Some(DualWarmStart { bounds: &yb, rows: &yr }))?;
//! assert_eq!(solver.solve().status, SolverStatus::Solved);
//! assert!((solver.primal()[0] - 1.0).abs() < 1e-6);
//! # Ok::<(), mpc_traits::SolverError>(())
//! ```
//!
//! ## Bounds → OSQP rows
//!
//! OSQP has one constraint block `l ≤ A_s z ≤ u`. The general rows and the simple bounds are
//! stacked with a fixed sparsity:
//!
//! ```text
//! A_s = [ A ]   l_s = [ l  ]   u_s = [ u  ]      rows or bounds with both sides infinite
//!       [ I ]         [ lb ]         [ ub ]      are left out (they constrain nothing)
//! ```
//!
//! `±∞` becomes `±OSQP_INFTY` (1e30), OSQP's own infinity (IEEE infinities would produce NaN in
//! its infeasibility test). Which sides are infinite is fixed at setup
//! ([`mpc_traits::pattern::BoundPattern`]): a bound update that changes it is an
//! [`mpc_traits::SolverError::InvalidData`] naming the entry. Equalities and intervals may
//! change into each other freely (OSQP treats `l = u` rows with a larger step size, decided
//! from the values at each update).
//!
//! ## Dual sign convention
//!
//! OSQP's own: `P z + q + A_sᵀ y_s = 0`, `y_s > 0` at an active upper side, `< 0` at an active
//! lower side. That is exactly the convention of [`mpc_traits::qp`]; the stacked `y_s` is split
//! into `dual_rows()` (first block) and `dual_bounds()` (identity block), with 0 for left-out
//! constraints. Warm-start duals are joined the same way.
//!
//! ## Status mapping
//!
//! | OSQP (`status_val`)                       | [`SolverStatus`](mpc_traits::solver::SolverStatus) | iterate |
//! |-------------------------------------------|------------------|--------------------------|
//! | `Solved` (1)                              | `Solved`         | solution (polished if on) |
//! | `SolvedInaccurate` (2)                    | `SolvedInaccurate` | best iterate           |
//! | `MaxIterationsReached` (−2)               | `MaxIterations`  | best iterate             |
//! | `TimeLimitReached` (−6)                   | `TimeLimit`      | best iterate             |
//! | `PrimalInfeasible` (−3), `…Inaccurate` (3) | `PrimalInfeasible` | NaN                  |
//! | `DualInfeasible` (−4), `…Inaccurate` (4)  | `DualInfeasible` | NaN                      |
//! | `NonConvex` (−7)                          | `NumericalError` | NaN                      |
//! | any of the first four with a non-finite iterate | `NumericalError` | NaN            |
//!
//! `Status::x()` of the `osqp` crate is `None` except for `Solved`; this backend matches the
//! variant instead, so the best iterate is kept for the inaccurate / capped / timed-out cases.
//! `native_status` is OSQP's `status_val`. `objective`, `primal_residual`, `dual_residual` are
//! OSQP's (unscaled ∞-norms), NaN when there is no iterate (`objective` also when the iterate
//! is not finite).
//!
//! ## Warm start and iterate reset
//!
//! OSQP starts every solve from its current iterate: the previous solution, or what
//! [`QpSolver::warm_start`] set (primal and, if given, duals; without duals they start at
//! zero, so stale duals are never mixed with a new primal), or zero after
//! [`QpSolver::cold_start`]. After a solve that leaves no finite iterate (infeasible,
//! non-convex, a non-finite value) the backend resets the iterate to zero itself, so a
//! diverged iterate cannot seed the next cycle.
//!
//! ## Settings
//!
//! | `QpSettings`   | OSQP           |
//! |----------------|----------------|
//! | `max_iter`     | `max_iter`     |
//! | `eps_abs`, `eps_rel` | `eps_abs`, `eps_rel` |
//! | `time_limit`   | `time_limit` (`None` = off) |
//! | `polish`       | `polish`       |
//! | `adaptive_rho` | `adaptive_rho` |
//! | `rho`          | `rho`          |
//! | `scaling`      | `scaling` (0 = off) |
//! | `verbose`      | `verbose`      |
//! | —              | `warm_start` always on |
//!
//! ## Allocation
//!
//! Everything after [`OsqpSolver::setup`] works in preallocated memory: the updates write our
//! stacked copies in place and hand OSQP borrowed views; the solution is copied into our own
//! buffers, so `primal()` and the duals are plain slices. OSQP's `solve` allocates nothing —
//! **except polishing**: OSQP 0.6 `malloc`s the reduced KKT system in C each time it polishes a
//! `Solved` result. [`QpSolver::allocates_in_solve`] therefore returns the `polish` setting:
//! **turn polishing off on a real-time thread.** The crate's allocation test
//! (`tests/allocations.rs`) counts both sides of a cycle (linear-term and bound updates, warm
//! start, solve): Rust's heap with `allocation-counter`, and C's by interposing
//! `malloc`/`calloc`/`realloc`/`free` in the test binary (a self-check first proves it sees
//! OSQP's own C allocations at setup). On a 40-variable, 60-row problem it requires, without
//! polish, **zero** heap calls per cycle, C included; with polish, none on the Rust side and
//! C allocations in every polished solve, all freed.
//!
//! ## Cost
//!
//! Setup allocates: the stacked `A_s` (`nnz(A)` entries plus one per variable bound with a
//! finite side), our copies of the bounds and the iterate (`O(n + m)`), and OSQP's workspace
//! with the `LDLᵀ` factor of its KKT matrix (`n + m_s` square, `m_s` the
//! [`stacked_rows`](OsqpSolver::stacked_rows)).
//! A linear-term or bound update is `O(n + m)` (a bound update refactors when a row switches
//! between equality and interval); a Hessian or constraint-matrix update rewrites the values
//! and refactors the KKT matrix numerically. A solve runs ADMM iterations, each a solve with
//! the factor and products with `P` and `A_s` (`O(nnz(L) + nnz(P) + nnz(A_s))`), refactoring
//! when adaptive ρ changes ρ.
//!
//! ## Dependencies
//!
//! - `mpc-traits`: the QP type and the backend trait implemented here.
//! - `osqp` (0.6.3): safe Rust bindings to OSQP 0.6; builds the C library with CMake (< 4).
//! - `osqp-sys` (0.6.3, already a dependency of `osqp`): only for OSQP's status-code
//!   constants, so `native_status` is OSQP's real `status_val`.
//!
//! [`QpSolver::warm_start`]: mpc_traits::solver::QpSolver::warm_start
//! [`QpSolver::cold_start`]: mpc_traits::solver::QpSolver::cold_start
//! [`QpSolver::allocates_in_solve`]: mpc_traits::solver::QpSolver::allocates_in_solve
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod settings;
mod solver;
mod stacking;
mod status;

pub use solver::OsqpSolver;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
