//! # solver-activeset
//!
//! A native, dense **dual active-set** QP solver of the Goldfarb–Idnani family, in the
//! form of DAQP (Arnström, Bemporad, Axehill, *A dual active-set solver for embedded
//! quadratic programming using recursive LDLᵀ updates*, IEEE TAC 2022), built for the
//! condensed MPC problem: a few dozen to a few hundred variables, hot-started every
//! cycle from the previous working set, allocation-free after setup.
//!
//! ```text
//!   minimise   ½ zᵀ H z + fᵀ z          H symmetric positive definite (n × n)
//!   subject to lb ≤ z  ≤ ub            simple bounds, entries may be ±∞
//!              l  ≤ Az ≤ u             m general rows, entries may be ±∞, l = u for equalities
//! ```
//!
//! Two entry points:
//! * [`Solver`] on a [`DenseQp`] (plain row-major `Vec<f64>` data): the full API —
//!   working-set flags in and out ([`ActiveState`]), multipliers, hot/cold start,
//!   typed [`SolverStatus`] and a [`SolveInfo`] with iterations, additions, removals.
//! * [`ActiveSetSolver`]: the framework's `mpc_traits::solver::QpSolver` trait on top of
//!   it (CSC data converted to dense once at setup and on a Hessian / matrix update;
//!   warm-start duals → working set and first iterate).
//!
//! ```
//! use solver_activeset::{ActiveState, DenseQp, Settings, Solver, SolverStatus};
//! let inf = f64::INFINITY;
//! // min ½(z0² + z1²) − z0 − 3 z1   s.t.  z0 + z1 ≤ 1,  z ≥ 0
//! let qp = DenseQp::new(
//!     vec![1.0, 0.0, 0.0, 1.0],   // H (n × n)
//!     vec![-1.0, -3.0],           // f
//!     vec![1.0, 1.0],             // A (m × n, row-major)
//!     vec![-inf], vec![1.0],      // l, u
//!     vec![0.0, 0.0], vec![inf, inf], // lb, ub
//! )?;
//! let mut solver = Solver::new(qp, Settings::default())?;
//! let info = solver.solve();
//! assert_eq!(info.status, SolverStatus::Solved);
//! let z = solver.solution();
//! assert!(z[0].abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12);
//! // Hz + f + Aᵀy + y_b = 0: the row is at its upper bound (y > 0), z0 at its lower
//! // bound (y_b < 0), in the OSQP sign convention.
//! assert!((solver.row_duals()[0] - 2.0).abs() < 1e-12);
//! assert!((solver.bound_duals()[0] + 1.0).abs() < 1e-12);
//! assert_eq!(solver.row_working_set(), &[ActiveState::Upper]);
//!
//! // Next cycle: a new linear term; the solve hot-starts from the last working set,
//! // which is still optimal, so it takes a single iteration.
//! solver.update_linear_term(&[-1.5, -3.0])?;
//! let info = solver.solve();
//! assert_eq!((info.status, info.iterations), (SolverStatus::Solved, 1));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## The method
//!
//! **Change of variables.** With the Cholesky factor `H = L Lᵀ = Rᵀ R` (`R = Lᵀ`),
//! computed once per setup or Hessian update, put `u = R z + R⁻ᵀ f`. Then
//! `½zᵀHz + fᵀz = ½‖u‖² − ½‖R⁻ᵀf‖²`, and every constraint becomes a row in `u`-space:
//! `a_cᵀ z = m_cᵀ u − m_cᵀ R⁻ᵀ f` with `m_cᵀ = a_cᵀ R⁻¹`. For a general row `m_c` is a row
//! of `M = A R⁻¹`; for the **simple bound** on `z_k` it is row `k` of the upper triangular
//! `R⁻¹ = L⁻ᵀ`, read straight from that matrix — bounds never become rows of `A`, and
//! their rows are short (row `k` of `R⁻¹` starts at column `k`; slack columns that are
//! decoupled in `H` give one-entry rows). All rows are stored once, with the segments
//! of their non-zeros, so every dot product below skips structural zeros.
//! A constraint held at bound `β` reads `m_cᵀ u = b̃_c` with the shifted bound
//! `b̃_c = β − a_cᵀ z_unc`, where `z_unc = −H⁻¹ f` is the unconstrained minimiser
//! (refreshed each solve: `n² + nnz(A)` flops).
//!
//! **Dual problem.** The QP is the least-distance problem `min ½‖u‖²` over a polyhedron;
//! its dual over the multipliers `λ` (one per constraint, signed: `λ ≥ 0` on an upper
//! side, `λ ≤ 0` on a lower side, free for an equality) is
//! `max −½‖Mᵀλ‖² − b̃ᵀλ` with `u = −Mᵀλ`, i.e. `z = −H⁻¹(f + Aᵀλ)`. So `λ` *is* the
//! primal multiplier vector in the OSQP convention (`Hz + f + Aᵀy + y_b = 0`).
//!
//! **Iteration** (primal active-set method applied to the dual). Keep a working set
//! `W` and a dual-feasible `λ` (zero off `W`). Each iteration solves the equality
//! subproblem on `W`,
//!
//! ```text
//!   M_W M_Wᵀ λ*_W = −b̃_W                         (via the LDLᵀ factors below)
//! ```
//!
//! * *Dual step* — if some `λ*_i` has the wrong sign, move `λ ← λ + α(λ* − λ)` with the
//!   largest `α ∈ [0, 1)` keeping every sign, and drop the constraint that reached
//!   zero first (ties: the most wrong-signed `λ*_i`).
//! * *Primal step* — otherwise `λ = λ*`; the primal iterate is
//!   `z = z_unc − R⁻¹(M_Wᵀλ)` and every constraint outside `W` is checked. If none is
//!   violated by more than `primal_tol`, `z` is optimal (stationarity holds by
//!   construction, complementarity because `λ = 0` off `W`). Otherwise the constraint
//!   with the largest violation *measured as a distance in `u`-space* (violation
//!   divided by `‖m_c‖`) enters `W` with `λ_c = 0`.
//!
//! The dual objective increases monotonically, which (with the rules below) excludes
//! cycling in exact arithmetic; an iteration cap and a time budget bound the rest.
//!
//! **The LDLᵀ updates.** `M_W M_Wᵀ = L D Lᵀ` is never refactored during a solve. A
//! constraint `c` enters by appending one row: the Gram entries `g = M_W m_c` (dot
//! products over shared segments), `L D l = g`, pivot `d = ‖m_c‖² − lᵀDl` — the squared
//! distance of `m_c` from the span of `M_W`. A constraint at position `k` leaves by
//! deleting its row and column; the trailing block becomes `L₃₃D₃L₃₃ᵀ + d_k l₃₂l₃₂ᵀ`,
//! a positive rank-one update done stably (Gill–Golub–Murray–Saunders), `O((|W|−k)²)`.
//! The factorisation also carries the forward-substituted right-hand side, so each
//! subproblem solve is one back substitution.
//!
//! **Degeneracy.** If the entering row is (numerically) dependent on the working set
//! (`d ≤ singular_tol·‖m_c‖²`; small pivots are first re-measured directly as
//! `‖m_c − M_Wᵀc‖²`, because the cancellation above loses digits with the condition of
//! the working set), there is `c` with `m_c = M_Wᵀ c`, and along the dual ray
//! `p = σ(−c, 1)` the dual objective grows linearly. The method walks along `p` until
//! a multiplier of the right sign reaches zero, drops that constraint, and adds the
//! entering one (DAQP's singular update). Duplicate rows and linearly dependent active
//! sets are handled this way; an equality that depends on the others is skipped.
//!
//! **Termination reasons** ([`SolverStatus`]): `Solved`; `PrimalInfeasible` — a
//! dependent constraint is violated and no multiplier can make room (the dual is
//! unbounded along `p`: a certificate; violations below `infeasibility_tol` are rounding
//! noise on a redundant row and are set aside instead); `MaxIterations` and
//! `TimeLimit` (checked once per iteration, one clock read) — the solution returned is
//! the last primal iterate, which minimises the Lagrangian for the current dual-feasible
//! multipliers; `NumericalError` — a non-finite value, a constraint that entered
//! leaving immediately without progress (impossible in exact arithmetic), or a final
//! iterate that misses a bound by more than `primal_tol + infeasibility_tol·(1 + |bound|)`
//! (multipliers grown through nearly dependent rows leave cancellation noise). After any
//! status but `Solved` the next solve starts cold (configurable).
//!
//! **Hot start.** [`Solver::set_working_set`] takes per-constraint flags (inactive /
//! lower / upper, bounds and rows separately); [`Solver::set_working_set_from_duals`]
//! takes multipliers, whose signs give the flags and whose values (sign-consistent,
//! hence dual feasible) become the first iterate. The MPC layer shifts the previous
//! cycle's duals along the horizon; without a new guess the previous solve's own
//! working set is kept. Flags that differ from the factored working set are applied by
//! the low-rank updates above (rebuilding only when more than half of it changes);
//! with the optimal working set the solve takes one iteration.
//!
//! **Real time.** [`Solver::new`] sizes every buffer (working-set factor for up to
//! `n` constraints, transformed rows, scratch); `solve`, the `update_*` methods (even
//! the Hessian refactorisation) and the warm starts never allocate or free — proved by
//! `tests/alloc_free.rs`, which counts this thread's heap operations with the
//! `allocation-counter` crate (a dev-dependency). No `unsafe`.
//!
//! ## Cost
//!
//! Setup / Hessian or matrix update: `n³/3 + nnz(A)·n/2`, and with the Gram cache
//! ([`Settings::gram_cache_bytes`]) `(n + m)²/2` products of transformed rows (each over
//! their shared non-zeros, at most `n`). Per solve: `n² + nnz(A)` to refresh.
//! Per iteration: `|W|²` for the subproblem, `O(|W|·n)` to enter a constraint,
//! `O((|W|−k)²)` to drop one, and on a primal step `n²/2 + nnz(A) + Σ_W |m_c|` to
//! evaluate the constraints. Measured numbers are in `benches/cycle.rs` and the
//! repository docs.
//!
//! ## Dependencies
//!
//! `mpc-traits` (the `QpSolver` trait the adapter implements) and `thiserror` (typed
//! errors naming the offending field). The dense kernels are hand-written loops over
//! slices: at these sizes they beat a BLAS call, and the crate stays dependency-light.
#![warn(missing_docs)]
// Index loops mirror the math (row i, column j) in this numerical code.
#![allow(clippy::needless_range_loop)]

mod backend;
mod info;
pub mod ldl;
mod linalg;
mod problem;
mod rows;
mod settings;
mod solver;
mod transform;
mod working_set;
mod workspace;

pub use backend::{settings_from, ActiveSetSolver, DUAL_ACTIVE_THRESHOLD};
pub use info::{SolveInfo, SolverStatus, StartKind};
pub use problem::{DenseQp, ProblemError};
pub use settings::{Settings, SettingsError};
pub use solver::{Solver, SolverError};
pub use working_set::ActiveState;
