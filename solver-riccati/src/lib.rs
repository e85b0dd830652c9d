//! # solver-riccati
//!
//! A structured MPC solver whose cost per cycle grows **linearly in the horizon** `N`: the
//! dual active-set method of `solver-activeset` (DAQP's), with every product by the inverse
//! Hessian done by a **Riccati recursion** over the stages instead of a dense Cholesky factor of
//! the condensed `(N·nu)²` Hessian.
//!
//! It solves the problem of [`mpc_traits::mpc`] exactly as the QP formulations state it — hard
//! state, input and rate bounds, soft state bounds with the L1 + L2 slack penalty, the terminal
//! weight (`dare` included), affine and stage-varying models, the prediction grid whose first
//! interval is the control period, and the general terms of [`mpc_traits::terms`] (an output
//! cost with full per-stage weights and a state- or output-space reference, a terminal output,
//! a full rate weight, general rows and a terminal set, hard or soft with their own L1/L2) —
//! and implements [`MpcSolver`](mpc_traits::mpc::MpcSolver)
//! directly from an [`MpcSpec`](mpc_traits::mpc::MpcSpec) and a model, so the controller
//! selects it like a QP backend (`solver: riccati`) without changing.
//!
//! The example of the README (it runs as a doctest) builds it for a double integrator.
//!
//! ## The method
//!
//! * Module `riccati`: the unconstrained problem on the augmented state
//!   `x̃_k = [x_k; u_{k−1}]` (the rate weight couples consecutive inputs), factored once per
//!   model or weight change, `O(N·(nx³ + nx²·nu))`, then solved for any linear terms in
//!   `O(N·(nx² + nx·nu))`. A new model is refactored only from its highest stage whose
//!   `A_k` or `B_k` changed down to stage 0 (a change of `c_k` alone: no refactorisation),
//!   bit-identical to a full factorisation. The output cost of stage `k` (`u_k`, `x_{k+1}`)
//!   is a dense block on `x̃_{k+1}` added to `P_{k+1}`, the full rate weight sits beside the
//!   diagonal `S`: without them the recursion is the diagonal one, operation for operation.
//! * The dual active set: the primal iterate for multipliers `λ` on the working set `W` is
//!   one Riccati solve with linear terms `f + A_Wᵀλ`; a constraint entering `W` costs the
//!   backward sweep of one homogeneous solve from its stage down, whose half-solved
//!   gradients `w_k = L_k⁻¹ g_k` give every Gram entry as `a_jᵀH⁻¹a_c = Σ_k w_k(j)·w_k(c)`
//!   (docs/formulation.md; each member keeps its `w`), and an `O(|W|²)` update of the `LDLᵀ` factor shared with
//!   `solver-activeset` ([`solver_activeset::ldl`]). The soft rows' slacks are eliminated:
//!   their bounds never enter the factor, each slack with its own penalties (module `das`).
//! * Hot start: the previous cycle's working set and multipliers, shifted by the steps the
//!   plan has aged, exactly as the QP formulations shift their warm start.
//!
//! Per cycle, for an LTI model: one solve for the unconstrained minimiser, `|W|` backward
//! sweeps to rebuild the hot-started factor, then per iteration one solve and a scan of the
//! `N·rows` constraints. For a time-varying model add one factorisation of the stages up to
//! the highest one that changed. Besides the working set's own `LDLᵀ` (`O(|W|²)` per change,
//! so `O(|W|³)` to rebuild it, `|W|` at most `N·(nu + n_soft)` plus the soft terminal rows)
//! and the members' gradients (`N·nu` each), nothing is `O(N²)`.
//!
//! [`footprint`] estimates the memory and work of a configuration from its sizes, for
//! configure's budget check.
//!
//! ## Dependencies
//!
//! `mpc-traits` (the problem and the `MpcSolver` trait), `mpc-condense` (the prediction grid,
//! the rows and the terminal weight, so both paths state the problem the same way),
//! `solver-activeset` (its working-set `LDLᵀ`), `nalgebra` (the model's matrix types).
#![warn(missing_docs)]
// Index loops mirror the math (row i, column j, step k) in this numerical code.
#![allow(clippy::needless_range_loop)]

mod constraints;
mod das;
pub mod footprint;
mod mpc;
mod riccati;

pub use mpc::{BuildError, RiccatiMpc, NAME};

// The README's example runs as a doctest, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
