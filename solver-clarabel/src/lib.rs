//! # solver-clarabel
//!
//! A QP backend of the MPC framework (`solver: clarabel`, compiled into `mpc-controller` by
//! default): [`ClarabelSolver`] implements [`mpc_traits::solver::QpSolver`] on top of
//! [Clarabel](https://clarabel.org), a pure Rust interior point solver. It needs no C
//! toolchain, is robust on badly scaled problems and certifies infeasibility reliably; it
//! has no warm start, and it allocates inside `solve()` (so it is not the choice for a hard
//! real-time loop; see `solver-osqp` and `solver-activeset`).
//!
//! Set up once with a fixed sparsity, then update values in place every cycle — Clarabel's
//! data-update API rewrites its internal (equilibrated) copy and refactors numerically at the
//! next solve; no setup is re-run, no new solver object is built, not even for a Hessian update:
//!
//! ```
//! use mpc_traits::qp::{CscMatrix, QpProblem};
//! use mpc_traits::solver::{QpSettings, QpSolver, SolverStatus};
//! use solver_clarabel::ClarabelSolver;
//!
//! // min ½(z0² + z1²) − z0 − 3 z1   s.t.  z0 + z1 ≤ 1,  0 ≤ z ≤ ∞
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
//! let mut solver = ClarabelSolver::setup(&problem, &QpSettings::default())?;
//! let info = solver.solve();
//! assert_eq!(info.status, SolverStatus::Solved);
//! let z = solver.primal();
//! assert!(z[0].abs() < 1e-5 && (z[1] - 1.0).abs() < 1e-5);
//! // P z + q + Aᵀy + y_b = 0 with the row at its upper bound (y > 0) and z0 at its lower
//! // bound (y_b0 < 0): y = 2, y_b = (−1, 0).
//! assert!((solver.dual_rows()[0] - 2.0).abs() < 1e-5);
//! assert!((solver.dual_bounds()[0] + 1.0).abs() < 1e-5);
//!
//! // Next cycle: new linear term, same structure.
//! solver.update_linear_term(&[-3.0, -1.0])?;
//! assert_eq!(solver.solve().status, SolverStatus::Solved);
//! assert!((solver.primal()[0] - 1.0).abs() < 1e-5);
//! # Ok::<(), mpc_traits::SolverError>(())
//! ```
//!
//! ## Bounds → cones
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  A_c x + s = b,  s ∈ K`. Every *finite* side of every
//! bound becomes one row of `A_c`; infinite sides produce no row at all:
//!
//! | our constraint                  | row of `A_c` | `b`    | cone            |
//! |---------------------------------|--------------|--------|-----------------|
//! | `a_iᵀz ≤ u_i`                   | `a_iᵀ`       | `u_i`  | non-negative    |
//! | `a_iᵀz ≥ l_i`                   | `−a_iᵀ`      | `−l_i` | non-negative    |
//! | `a_iᵀz = l_i = u_i`             | `a_iᵀ`       | `u_i`  | zero (equality) |
//! | `z_j ≤ ub_j` / `≥ lb_j` / `= …` | `±e_jᵀ`      | same   | same            |
//!
//! Equality rows come first (one `ZeroConeT`), then all one-sided rows (one
//! `NonnegativeConeT`). An index map remembers which bound each row came from, so a bound update
//! writes only the finite entries into `b`, and the structure is checked on every update (with
//! [`mpc_traits::pattern::BoundPattern`]): a side that was infinite at setup must stay infinite
//! and vice versa, and an equality must stay an equality — otherwise the update is an
//! [`mpc_traits::SolverError::InvalidData`] naming the entry, and you set up again. An interval
//! may narrow to an equality (its two rows still describe it).
//!
//! ## Dual sign convention
//!
//! Clarabel's duals `z ∈ K*` satisfy `P x + q + A_cᵀ z = 0`. Summing the rows of one original
//! constraint `a` (row of `A`, or `e_j`):
//!
//! ```text
//! a z_up − a z_lo + a z_eq      →   P x + q + Σ a (z_up − z_lo + z_eq) = 0
//! ```
//!
//! which is our stationarity `P z + q + Aᵀ y + y_b = 0` with `y = z_up − z_lo + z_eq`. Since
//! `z_up, z_lo ≥ 0` with `z_up · s_up = 0` and `s_up = u − aᵀx`, a positive `y` needs
//! `z_up > 0`, hence `s_up = 0`: the upper side is active; symmetrically `y < 0` means the lower
//! side is active. This is the convention of [`mpc_traits::qp`] (OSQP's); the tests check it
//! with [`mpc_traits::kkt`] on problems with active upper and lower bounds.
//!
//! ## Status mapping
//!
//! | Clarabel (native code)        | [`SolverStatus`](mpc_traits::solver::SolverStatus) | iterate |
//! |-------------------------------|----------------------|------------------------------|
//! | `Solved` (1)                  | `Solved`             | solution                     |
//! | `AlmostSolved` (4)            | `SolvedInaccurate`   | solution at reduced accuracy |
//! | `MaxIterations` (7)           | `MaxIterations`      | last iterate                 |
//! | `MaxTime` (8)                 | `TimeLimit`          | last iterate                 |
//! | `PrimalInfeasible` (2), `AlmostPrimalInfeasible` (5) | `PrimalInfeasible` | NaN |
//! | `DualInfeasible` (3), `AlmostDualInfeasible` (6)     | `DualInfeasible`   | NaN |
//! | `NumericalError` (9), `InsufficientProgress` (10)    | `NumericalError`   | last iterate |
//! | `CallbackTerminated` (11, never: no callbacks)        | `NumericalError`   | last iterate |
//!
//! On infeasibility Clarabel's iterate is a certificate, not a point, so `primal()` and the
//! duals are NaN (a controller cannot mistake them for a command). `native_status` is Clarabel's
//! enum discriminant.
//!
//! ## Outcome details
//!
//! - `objective`, `primal_residual`, `dual_residual` are computed by this crate from the
//!   unscaled data at the returned iterate, as absolute ∞-norms ([`mpc_traits::kkt`]), so they
//!   compare directly with OSQP's. They are NaN on infeasibility.
//! - `setup_time` is the time spent in setup and data updates since the previous solve;
//!   `solve_time` is the wall-clock time of Clarabel's `solve()`.
//! - Settings: see the list below. `warm_start` is checked (lengths, finite values) and
//!   **ignored**: Clarabel has no warm start. `allocates_in_solve()` is `true`.
//!
//! `QpSettings` → Clarabel:
//!
//! - `max_iter` → `max_iter`; `time_limit` → `time_limit` (seconds; `None` → ∞);
//!   `verbose` → `verbose`;
//! - `eps_abs` → `tol_gap_abs`, `eps_rel` → `tol_gap_rel`;
//! - both → `tol_feas = min⁺(eps_abs, eps_rel)` (the smaller positive one): when both are
//!   positive, Clarabel's relative residual test `t·max(1, s)` is then at least as strict
//!   as OSQP's `eps_abs + eps_rel·s`;
//! - `polish`, `adaptive_rho`, `rho`, `scaling`: ignored (OSQP knobs).
//!
//! The "reduced" tolerances behind `AlmostSolved` are Clarabel's defaults, loosened to the
//! requested ones when those are looser. Presolve and zero-dropping are off: Clarabel refuses
//! data updates when either has changed the problem's structure.
//!
//! ## Cost
//!
//! Setup allocates: a copy of the problem, `A_c` (one row per finite side, at most
//! `2·(n + m)` rows and `2·(nnz(A) + n)` entries) and Clarabel's solver with its KKT system
//! and symbolic factorisation. The updates write values in place (no allocation; `O` of
//! their count, the bounds `O(n + m)`). A solve allocates; it runs Clarabel's interior-point
//! iterations, each a numerical `LDLᵀ` factorisation of the KKT matrix, then this crate's
//! residuals and objective (`O(nnz(P) + nnz(A) + n + m)`).
//!
//! ## Dependencies
//!
//! - `mpc-traits`: the QP type and the backend trait implemented here.
//! - `clarabel`, default features off (no SDP/BLAS, no faer or Pardiso linear solvers; the
//!   built-in QDLDL factorisation is used, the build stays pure Rust) except `serde`, without
//!   which clarabel 0.11.1 does not compile (its error type names `serde_json`
//!   unconditionally); its JSON I/O is not used.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod layout;
mod settings;
mod solver;
mod status;

pub use solver::ClarabelSolver;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
