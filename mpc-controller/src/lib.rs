//! # mpc-controller
//!
//! The MPC controller shaped like a ros2_control `ControllerInterface`, usable from any control
//! loop — the RRBot simulation, a ROS 2 node, C and C++ through `mpc-capi` — without knowing
//! which: the loop owns an [`MpcController`], drives its lifecycle and calls
//! [`update`](MpcController::update) with the loaned interface values.
//!
//! ```
//! use mpc_controller::{LoanedInterfaces, MpcController, ReturnType};
//! use std::time::Duration;
//!
//! let mut c = MpcController::new();
//! c.on_init().unwrap(); // declares every parameter with its default
//! c.load_parameters_yaml(r#"
//! mpc_controller:
//!   ros__parameters:
//!     joints: [joint1]
//!     solver: clarabel
//!     prediction_horizon: 10
//!     A_data: [1.0, 0.01, 0.0, 1.0]
//!     B_data: [0.00005, 0.01]
//!     Q_diag: [100.0, 1.0]
//!     R_diag: [0.1]
//!     input_lower: [-3.0]
//!     input_upper: [3.0]
//!     input_rate_lower: [-10.0]
//!     input_rate_upper: [10.0]
//! "#, None).unwrap();
//! c.on_configure().unwrap(); // validates, builds model + QP + backend, allocates everything
//! assert_eq!(c.state_interface_configuration().names, ["joint1/position", "joint1/velocity"]);
//! assert_eq!(c.command_interface_configuration().names, ["joint1/effort"]);
//!
//! let reference = c.reference_writer(); // Send: hand it to a non-real-time thread
//! let mut state = [0.0, 0.0];
//! c.on_activate(&state, None).unwrap(); // holds the current state, u₋₁ = 0
//! reference.write(&[0.1, 0.0]).unwrap();
//!
//! let mut effort = [0.0];
//! for _ in 0..100 {
//!     let io = LoanedInterfaces { state: &state, command: &mut effort };
//!     assert_eq!(c.update(Duration::ZERO, Duration::from_millis(10), io), ReturnType::Ok);
//!     // (a toy plant: the model itself)
//!     state = [state[0] + 0.01 * state[1] + 0.00005 * effort[0], state[1] + 0.01 * effort[0]];
//! }
//! assert!((state[0] - 0.1).abs() < 0.02);
//! let d = c.diagnostics().unwrap();
//! assert_eq!(d.as_slice().len(), 5 + 3 * 2 + 1 + 15);
//! ```
//!
//! # Lifecycle
//!
//! ```text
//!  new() → uninitialized
//!    on_init ─────────────► unconfigured   parameters declared with their defaults; set them
//!                                          (YAML, flat or ros2_control form, or one by one),
//!                                          supply a model in code (set_model) if not in YAML
//!    on_configure ────────► inactive       parameters validated (MpcConfig::from_parameters),
//!                                          model, formulation, backend, buffers allocated;
//!                                          failure: stays unconfigured, nothing kept
//!    on_activate(x, u) ───► active         x (or its outputs) becomes the reference, u (or 0)
//!                                          becomes u₋₁; refused if of the wrong length, not
//!                                          finite, x violates a hard state bound or u is
//!                                          outside the input limits
//!    update() …                            only while active
//!    on_deactivate ───────► inactive       nothing written; hardware keeps the last command
//!    on_cleanup ──────────► unconfigured   (from inactive) solver and buffers freed,
//!                                          parameters kept
//!    on_error ────────────► unconfigured   (from unconfigured, inactive, active) as cleanup
//!    on_shutdown ─────────► finalized      (from unconfigured, inactive, active) every later
//!                                          call refused
//! ```
//!
//! Any other call is [`ControllerError::WrongState`] (naming the call, the current state and
//! the states that allow it) and changes nothing; `update()` outside `active` returns
//! [`ReturnType::Error`] ([`UpdateError::WrongState`] from
//! [`try_update`](MpcController::try_update)). Nothing panics.
//!
//! `u₋₁` out of the input limits is an error, not clamped: the rate constraint would start
//! from a point the limits exclude and the fallback "hold" would hold an illegal effort. When
//! the current command is not known, `None` means 0, which must then be within the limits.
//!
//! # Threading model
//!
//! | who | what | how it reaches `update()` |
//! |---|---|---|
//! | control (RT) thread | owns the `MpcController`; `update()` every cycle | — |
//! | any thread | [`ReferenceWriter::write`] | validated on the writer's thread, then a wait-free triple buffer; `update()` takes the latest at the start of its cycle |
//! | any thread | [`ParameterHandle::set`] (Q/R/S and the noise covariances live) | validated, Hessian / DARE rebuilt by the solver's [`WeightTuner`](mpc_traits::mpc::WeightTuner) (or the Kalman gain redesigned) on the caller's thread into a preallocated slot of a triple buffer; `update()` applies it with `MpcSolver::apply_weights` (a copy) before the next solve |
//! | any thread | [`TrajectoryHandle`] (set, cancel, feedback) | validated and copied into a preallocated slot on the caller's thread, then a wait-free triple buffer; `update()` samples the trajectory onto the prediction grid, checks its tolerances and publishes its feedback into another ([`trajectory`] module) |
//! | any thread | [`DiagnosticsReader`] | `update()` copies its diagnostics into a triple buffer; the reader takes the latest |
//! | lifecycle caller | `on_*` transitions | configure, cleanup, error, shutdown (non-real-time) install / remove the buffers; `on_activate` / `on_deactivate` take no lock |
//!
//! The handles are `Send + Sync + Clone` and stay valid across reconfigurations. The locks
//! inside them serialise only non-real-time parties (several writers, the lifecycle
//! transitions); `update()` holds its ends of the triple buffers directly and never locks.
//!
//! **Real-time guarantee**: after `on_activate`, `update()` performs no heap allocation or
//! deallocation and takes no lock, references and retunes included — proved by
//! `tests/alloc_free.rs` (the real-time thread's heap operations counted with the
//! `allocation-counter` crate over 1,000 cycles while another thread writes references and
//! retunes), provided the solver's own `solve` does not allocate
//! ([`MpcSolver::allocates_in_solve`](mpc_traits::mpc::MpcSolver::allocates_in_solve):
//! Clarabel does, and OSQP with `polish: true`; riccati, the active set and OSQP without
//! polishing do not), nor a linearizer or stage-terms provider given in code.
//!
//! What the controller adds to a cycle (reference pick-up, guard, diagnostics, publication):
//! `O(nx·N + nu·N)` copies and checks, no solve; `benches/update_cycle.rs` measures it as the
//! ratio `controller.update / solver.solve` on the same closed loop (figures in
//! docs/benchmarks.md).
//!
//! # One cycle
//!
//! 1. apply a pending retune; take a pending reference;
//! 2. read the state from the state interfaces (nx values in model order); with joint
//!    trajectories ([`trajectory`]), take a pending one (or a cancel), check the tolerances
//!    of the one in force and sample it onto the prediction grid as the reference;
//! 3. solve with `u₋₁` = the last *applied* command, one expected period `T` ago: the first
//!    rate row allows `rate · T`, the rows between prediction steps `rate · dt`;
//! 4. decide the command ([`fallback`] module): `u₀` when optimal, or when the solver stopped
//!    early (max iterations, inaccurate, time limit) with primal and dual residuals under
//!    `approx_primal_tol` / `approx_dual_tol` (flagged approximate); otherwise the input the
//!    last good plan holds for now (`u_k`, `k = 1 + ⌊(c−1)·T/dt⌋` after `c` failed periods:
//!    `u₁`, `u₂`, … at 1/dt, each `u_k` for ten periods at 1 kHz with dt = 10 ms), else hold
//!    the last command — always projected onto the input limits and the rate limits relative
//!    to the last applied command (flagged hold);
//! 5. write the command (finite and within limits by construction), fill the diagnostics,
//!    compare the cycle's own compute time with the expected period (flag a miss), publish.
//!
//! With a time-varying prediction model (`prediction_model: at_state | along_plan`, a
//! [`Linearizer`](mpc_traits::model::Linearizer) given with
//! [`set_linearizer`](MpcController::set_linearizer), e.g. `model_urdf`'s for the robot's
//! URDF), `at_state` linearises every stage about the measured state before step 3, and
//! `along_plan` linearises stage `k` about the plan just solved, shifted to the next cycle,
//! **after** step 5 — so that the next cycle's latency from reading the state to writing the
//! command is the QP refresh and solve alone (a real-time-iteration scheme). With
//! `relinearize: per_step_batched` (the default) a loop faster than twice the prediction
//! rate (`T < dt/2`, e.g. 1 kHz with `dt = 10 ms`) re-linearises stage 0 and a window of the
//! later stages each cycle, every stage at least once per `dt`, and hands the later stages
//! to the solver together once per sweep (`per_step`: as they are refreshed);
//! `every_cycle` forces all stages every cycle. The formulation
//! re-condenses in preallocated storage and the backend takes the new matrices without a
//! setup; nothing allocates ([`CycleReport::feedback_time`] and
//! [`CycleReport::preparation_time`], diagnostics `feedback_time_us`, `preparation_time_us`;
//! docs/formulation.md says what is recomputed and what it costs).
//!
//! General terms whose values change every cycle — outputs and rows linearised along the
//! plan, bounds that move — come from a [`StageTerms`](mpc_traits::terms::StageTerms)
//! provider given with [`set_stage_terms`](MpcController::set_stage_terms): called after the
//! cycle's model and before step 3, it writes the cycle's values and the solver takes them
//! without allocating (riccati, or a QP backend on `formulation: sparse`; the condensed form
//! is refused at configure). A provider error falls back like a failed solve
//! ([`FallbackReason::StageTerms`]).
//!
//! A non-finite state value or a state slice of the wrong length: a fallback command is still
//! written (hold flag) and `update()` returns `Error`, so the caller learns its hardware data
//! is bad while the actuator gets a safe command. A command slice of the wrong length: `Error`,
//! nothing written.
//!
//! A failed solve is an expected, handled condition: `Ok`, with the fallback command. With
//! `max_consecutive_failures: K` (default 0 = never), the K-th failed cycle in a row and every
//! one after it return `Error` ([`UpdateError::ConsecutiveFailures`]), still writing the
//! fallback command; the first usable solve ends it. ros2_control's controller manager (Jazzy)
//! deactivates a controller whose update returns `ERROR` and activates the controllers listed
//! in its `fallback_controllers`, e.g. a joint-space PD that holds the arm: that is the way
//! to hand a robot over when the MPC cannot control it.
//!
//! # State estimation: offset-free MPC
//!
//! With `estimator: kalman` (module [`estimator`]) the MPC is not given the measured state: a
//! steady-state Kalman filter on the prediction model augmented with constant disturbances
//! (`disturbance: input | output | none`) estimates the state — a filtered velocity among it
//! — and the disturbance, and the MPC plans with the estimate (input disturbance: the QP plans
//! the total effort `u + d̂` with its input bounds shifted,
//! [`MpcSolver::set_input_offset`](mpc_traits::mpc::MpcSolver::set_input_offset); output:
//! the reference is shifted), so a constant disturbance or model error leaves no steady
//! offset. The gain comes from the filter's Riccati equation (mpc-condense's DARE solver) at
//! configure; the noise covariances are live parameters whose retune redesigns the gain on
//! the caller's thread, copied in by the next `update()`. Both filter steps are
//! allocation-free (`tests/alloc_free.rs` covers them); a disturbance that cannot be
//! estimated, a covariance that is not positive definite or out of range is a configuration
//! error naming the field. The diagnostics then carry the estimator's block
//! ([`DiagnosticsLayout::with_estimate`](mpc_diagnostics::DiagnosticsLayout::with_estimate)).
//!
//! # Parameters
//!
//! The table [`PARAMETERS`](mpc_config::params::PARAMETERS) (names, types, defaults,
//! descriptions) is the single source; [`parameter_reference_markdown`] renders it for
//! `docs/`. Q_diag, R_diag, S_diag and the estimator's noise covariances are *live*
//! (settable while active, in force from the next cycle); everything else needs reconfigure
//! (deactivate → cleanup → set → configure) and is refused while configured, with a message
//! saying so. See the [`tuning`] module.
//!
//! # Backends and solvers
//!
//! The `solver` parameter names a solver in a [`BackendRegistry`] (module [`backends`]): the
//! built-in ones are cargo features — the structured `riccati` and the QP backends
//! `activeset`, `clarabel` (all three on by default) and `osqp` (off); empty (the default)
//! selects the first compiled in, in that order, so riccati in the default build. A backend
//! of your own implements [`QpSolver`](mpc_traits::solver::QpSolver) and either
//! [`QpBackend`](mpc_traits::solver::QpBackend) (setup from a `QpProblem` in the trait) or a
//! [`BackendFactory`]; register it by name and hand the registry to
//! [`set_solver_builder`](MpcController::set_solver_builder):
//!
//! ```no_run
//! # fn my_factory(p: &mpc_traits::qp::QpProblem, s: &mpc_traits::solver::QpSettings)
//! #     -> Result<Box<dyn mpc_traits::solver::QpSolver>, mpc_traits::SolverError> { unimplemented!() }
//! let mut backends = mpc_controller::BackendRegistry::builtin();
//! backends.register_factory("mine", my_factory).unwrap(); // then `solver: mine` selects it
//! let mut c = mpc_controller::MpcController::new();
//! c.set_solver_builder(Box::new(backends)).unwrap();
//! ```
//!
//! The workspace's `examples/custom-backend` crate does this end to end with a counting
//! wrapper around the active-set solver and a cart model of its own. A solver that is not a QP
//! formulation implements [`MpcSolver`](mpc_traits::mpc::MpcSolver) and is built by a
//! [`SolverBuilder`] of its own.
//!
//! # Diagnostics
//!
//! Each cycle fills a preallocated [`Diagnostics`](mpc_diagnostics::Diagnostics)
//! array, self-describing (nx and nu first); for nx = 4, nu = 2 (RRBot) it has 34 values:
//!
//! | index | field | index | field |
//! |---|---|---|---|
//! | 0 | nx | j = 5+3nx+nu | objective (the full MPC cost, `MpcOutcome::cost`) |
//! | 1 | nu | j+1 | setup (QP refresh) time, µs |
//! | 2 | solve time, µs | j+2 | total cycle compute time, µs |
//! | 3 | solver iterations | j+3 | native solver status code |
//! | 4 | solved flag (1 = optimal) | j+4 | primal residual |
//! | 5 .. 5+nx | state | j+5 | dual residual |
//! | 5+nx .. 5+2nx | reference (first step) | j+6 | approximate flag |
//! | 5+2nx .. 5+3nx | tracking error r − x | j+7 | hold flag |
//! | 5+3nx .. 5+3nx+nu | command written | j+8 | cycle index since activation |
//! | | | j+9 | deadline-missed flag |
//! | | | j+10 | max slack |
//! | | | j+11 | slack L1 norm |
//! | | | j+12 | number of slacks > 1e-6 |
//! | | | j+13 | feedback time, µs (state read → command written) |
//! | | | j+14 | preparation time, µs (`along_plan`, after the command) |
//!
//! With the estimator the array continues with the disturbance model code, the estimated
//! state (nx) and the estimated disturbance (nu) — 41 values for the RRBot.
//!
//! Objective and residuals the solver could not give (NaN) are written as −1, so a healthy
//! stream never carries NaN; slack statistics are those of the applied solution, 0 on fallback
//! cycles. On a cycle where no solve ran because the state was bad (`update()` returned
//! `Error`) iterations, solve and setup times and status are 0, objective and residuals −1,
//! and the state block is what the interfaces gave (non-finite values included — that is the
//! fault being reported), or the last valid state when the slice had the wrong length.
//! [`diagnostics_reference_markdown`] renders the table for any size.
//!
//! # Dependencies
//!
//! `mpc-traits` (vocabulary), `mpc-config` (parameter table, validated configuration),
//! `mpc-diagnostics` (the diagnostics layout), `mpc-condense` (the default builder's QP
//! formulations), `solver-riccati` (the structured solver, cargo feature `riccati`, on by
//! default), `solver-activeset` / `solver-clarabel` / `solver-osqp` (optional QP backends,
//! cargo features `activeset` and `clarabel` on by default, `osqp` off: it builds OSQP's C
//! library with CMake), `nalgebra` (the estimator's design), `triple_buffer` (wait-free
//! latest-value buffers between threads), `thiserror` (typed errors), `thread-priority`
//! ([`realtime`]: `SCHED_FIFO` for the control thread, as ros2_control's controller manager
//! uses, without `unsafe` here).
// docs.rs (`--cfg docsrs`, nightly): badges naming the cargo feature each gated item needs.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod backends;
mod controller;
mod cycle;
pub mod docs;
pub mod error;
pub mod estimator;
pub mod fallback;
mod input_reference;
pub mod interfaces;
pub mod lifecycle;
mod model_request;
pub mod panic_boundary;
pub mod realtime;
pub mod reference;
mod relinearize;
mod retune_slot;
mod shared;
mod stage_terms;
pub mod telemetry;
pub mod trajectory;
pub mod tuning;

pub use backends::{BackendFactory, BackendRegistry, DefaultSolverBuilder, SolverBuilder};
pub use controller::MpcController;
pub use cycle::{CommandSource, ControllerStats, CycleReport, FallbackReason};
pub use docs::{diagnostics_reference_markdown, parameter_reference_markdown};
pub use error::{ControllerError, UpdateError};
pub use interfaces::{InterfaceConfiguration, InterfaceConfigurationType, LoanedInterfaces};
pub use lifecycle::{LifecycleState, ReturnType};
pub use model_request::ModelRequest;
pub use reference::{ReferenceError, ReferenceWriter};
pub use telemetry::DiagnosticsReader;
pub use trajectory::{JointTrajectory, TrajectoryHandle, TrajectoryPoint};
pub use tuning::{ParameterError, ParameterHandle, ParameterInfo};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
