//! # mpc-condense
//!
//! Turns an MPC problem ([`MpcSpec`](mpc_traits::mpc::MpcSpec) + a
//! [`ModelBase`](mpc_traits::model::ModelBase)) into a QP for any
//! [`QpSolver`](mpc_traits::solver::QpSolver) backend, two ways:
//!
//! - [`condensed::CondensedQp`]: states substituted out, `z = [U, ε]` (nu·N + n_soft·N
//!   variables, and one per soft terminal row), Hessian computed once and cached; per cycle
//!   only the linear term and the bounds are refreshed;
//! - [`sparse::SparseQp`]: states kept, dynamics as equality rows, `z = [U, X, ε]`.
//!
//! Both give the same optimum (tested). [`QpMpc`] pairs a formulation with a backend and
//! implements [`MpcSolver`](mpc_traits::mpc::MpcSolver): partitioned warm start, NaN-proof
//! reset, the full cost (constants included), retuning through a
//! [`WeightTuner`](mpc_traits::mpc::WeightTuner) that runs off the real-time thread.
//!
//! The terminal weight can be the DARE solution ([`dare`]). [`footprint`] estimates the
//! memory and work a formulation and a backend imply from the sizes alone, before building
//! anything (configure refuses what does not fit).
//! Both forms are built on a
//! [`PredictionGrid`] ([`grid`]): first interval the controller's period `T`, then `dt`, with
//! stage 0's model resampled to `T` and the weights scaled so that the cost is the same
//! continuous-time cost at every rate (at `T = dt`, the uniform grid, bit-identical).
//!
//! ```
//! use mpc_condense::condensed::CondensedQp;
//! use mpc_traits::model::LtiModel;
//! use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
//! use nalgebra::{dmatrix, dvector};
//!
//! let model = LtiModel::linear(dmatrix![1.0, 0.1; 0.0, 1.0], dmatrix![0.005; 0.1]).unwrap();
//! let spec = MpcSpec {
//!     horizon: 10,
//!     weights: Weights { q: vec![1.0, 0.1], r: vec![0.01], s: vec![0.0] },
//!     terminal: TerminalCost::Dare,
//!     state_lower: vec![-1.0, -0.5],
//!     state_upper: vec![1.0, 0.5],
//!     soft_indices: vec![1],
//!     slack: SlackPenalty { rho1: 100.0, rho2: 10.0 },
//!     input_lower: vec![-1.0],
//!     input_upper: vec![1.0],
//!     delta_lower: vec![f64::NEG_INFINITY],
//!     delta_upper: vec![f64::INFINITY],
//!     general: Default::default(),
//! };
//! let mut qp = CondensedQp::new(&model, &spec).unwrap();
//! // x₀, the reference trajectory, u₋₁, and the first rate row's scale (period / dt).
//! qp.refresh(&[0.5, 0.0], &vec![0.0; 20], &[0.0], 1.0);
//! let p = qp.problem();
//! // 10 inputs + 10 slacks; hard position rows (10) and two soft velocity rows per step (20).
//! assert_eq!((p.n(), p.m()), (20, 30));
//! ```
//!
//! Dense algebra is nalgebra's: at these sizes (nx ≤ 12) faer does not beat it for the
//! condensed Hessian or the DARE, so it is not a dependency (`cargo bench -p mpc-tests
//! --features faer --bench dense_kernels`; the guide's `docs/benchmarks.md`).
//!
//! ## Dependencies
//!
//! `mpc-traits` (the problem, the QP and the backend trait) and `nalgebra` (dense algebra),
//! nothing else.
#![warn(missing_docs)]
// Index loops mirror the math (row i, column j, step k) in this numerical code.
#![allow(clippy::needless_range_loop)]

pub mod blocks;
pub mod condensed;
pub mod dare;
pub mod footprint;
pub mod formulation;
pub mod general;
pub mod grid;
pub mod qp_mpc;
mod quad;
pub mod rows;
pub mod small;
pub mod sparse;
pub mod weights;

pub use formulation::Formulation;
pub use grid::PredictionGrid;
pub use qp_mpc::{BuildError, QpMpc};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
