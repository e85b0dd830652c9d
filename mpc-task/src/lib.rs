//! # mpc-task
//!
//! Task-space terms of a URDF arm for model predictive control, as plain numbers per stage:
//! a frame's position, orientation error, linear and angular velocity as outputs
//! `y = h(x)` of the state `x = [q; v]`, linearised at a state into `(y, C = ∂y/∂x)`, with
//! per-axis weights and their references (a [`PoseReference`] and a [`TwistReference`]); and
//! Cartesian limits on a frame's position (half-spaces, boxes) as rows `G x ≤ h`. Evaluated
//! per stage along a plan (or at the measured state), these are the time-varying `C_k` and
//! `G_k` of the MPC problem's output cost and general rows
//! (`mpc_traits::terms::OutputCost`, `GeneralRows`): `y_k(x) ≈ y_k + C_k (x − x̄_k)`, so the
//! output tracking `C_k x ≈ ŷ_k − y_k + C_k x̄_k`.
//!
//! Everything per cycle runs in a [`TaskWorkspace`] made once and writes into the caller's
//! buffers: nothing allocates after setup (proved by `tests/alloc.rs`). Costs are stated in
//! `n` joints, `b` moving bodies of the model (see `model-urdf`), `ny` outputs, `nc` rows and
//! `N` stages.
//!
//! ```
//! use mpc_task::{CartesianRows, FrameTask, HalfSpace, PoseReference, StateLayout, TaskTerm,
//!                TaskWorkspace, TwistReference};
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let model = model_urdf::RigidBodyModel::from_urdf_str(urdf).unwrap();
//! // Setup (allocates): the tool's position and orientation, and a table below it.
//! let task = FrameTask::new(&model, "tool_link", &[
//!     (TaskTerm::Position, [1e3, 1e3, 1e3]),
//!     (TaskTerm::Orientation, [10.0, 10.0, 10.0]),
//! ]).unwrap();
//! let table = CartesianRows::new(&model, "tool_link",
//!     &[HalfSpace::above([0.0, 0.0, 0.2], [0.0, 0.0, 1.0])]).unwrap();
//! let mut ws = TaskWorkspace::new(&model, StateLayout::Stacked);
//! let (ny, nx) = (task.ny(), ws.nx());
//! let (mut y, mut y_ref) = (vec![0.0; ny], vec![0.0; ny]);
//! let mut c = nalgebra::DMatrix::zeros(ny, nx);
//! let (mut g, mut h) = (nalgebra::DMatrix::zeros(1, nx), vec![0.0; 1]);
//!
//! // Per stage k (allocation-free): at the plan's state x̄_k and the stage's reference.
//! let pose = PoseReference::new([0.0, 0.1, 1.9], [1.0, 0.0, 0.0, 0.0]).unwrap();
//! ws.set_state(&model, &[0.1, -0.2, 0.0, 0.0]).unwrap();
//! task.linearize(&model, &mut ws, &pose, &mut y, &mut c).unwrap();
//! task.reference(&pose, &TwistReference::default(), &mut y_ref).unwrap();
//! table.linearize(&model, &mut ws, &mut g, &mut h).unwrap();
//! assert_eq!((c.nrows(), c.ncols()), (6, 4));
//! ```
//!
//! Conventions: positions and velocities in the world (the URDF's root link) frame; the
//! orientation error is `log(R_refᵀ R)` ([`so3::log3`]), a rotation vector in the frame's own
//! axes with `|e| ≤ π`, robust up to and at `π`; the velocity outputs are in world axes. The
//! state layout is [`StateLayout::Stacked`] (`[q; v]`) or [`StateLayout::Interleaved`] (the
//! controller's `[q₁, v₁, q₂, v₂, …]`).
//!
//! ## Dependencies
//!
//! * `model-urdf` — the forward kinematics, frame Jacobians and velocity derivatives (checked
//!   there against Pinocchio);
//! * `mpc-traits` — the controller's vocabulary for terms that change every cycle: the
//!   `StageTerms` trait, which [`TaskStageTerms`] implements, and the `GeneralTerms` it writes;
//! * `mpc-config` — the controller's parameter values a pose task writes and checks
//!   ([`ControllerTask`]: the output cost it owns, for the front ends that hand it over);
//! * `triple_buffer` — the wait-free hand-over of the path to track ([`TaskPathWriter`]);
//! * `nalgebra` — 3-vectors, rotations, and the `C`/`G` matrices handed to the caller;
//! * `thiserror` — the typed errors ([`TaskError`]), each naming its field.
#![warn(missing_docs)]

pub mod error;
pub mod output;
pub mod pose_task;
pub mod reference;
pub mod rows;
pub mod so3;
pub mod stage_terms;
pub mod workspace;

pub use error::{Size, TaskError};
pub use output::{FramePoint, FrameTask, TaskTerm};
pub use pose_task::{
    frame_pose, poses_from_values, ControllerTask, PoseTask, PoseTaskSpec, TaskParameters,
};
pub use reference::{PoseReference, TwistReference};
pub use rows::{CartesianRows, HalfSpace};
pub use stage_terms::{TaskPath, TaskPathWriter, TaskPlacement, TaskStageTerms, KEEP_TOLERANCE};
pub use workspace::{StateLayout, TaskWorkspace};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
