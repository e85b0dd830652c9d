//! # model-urdf
//!
//! From a robot description to the prediction model of the MPC: read a URDF, compute the
//! rigid-body dynamics of its serial chain, linearise them at an operating point and
//! discretise exactly with a zero-order hold: the `A`/`B` matrices come from the URDF, not
//! from YAML typed by hand.
//!
//! The pipeline:
//!
//! 1. [`Chain`] — parse with urdf-rs, check that its independent joints form a serial chain
//!    of revolute, continuous or prismatic joints (fixed joints folded into their parent
//!    body), read origins, axes, inertials, limits and damping. `<mimic>` joints follow their
//!    leader (`q = k · q_leader + offset`) with their inertia in the dynamics, or are
//!    [locked](ChainOptions::locked); a [`tip_link`](ChainOptions::tip_link) selects the
//!    chain from the root to one link of a tree and folds every other branch in as fixed
//!    bodies. Anything else is a typed [`UrdfError`] naming the link or joint.
//! 2. [`RigidBodyModel`] — inverse dynamics (RNEA), mass matrix (CRBA), gravity, Coriolis,
//!    forward dynamics, energies and their analytic derivatives, all in a preallocated
//!    [`DynamicsWorkspace`]: nothing allocates after setup, so the plant simulation and any
//!    per-cycle use are real-time safe. [`rk4_step`] integrates the nonlinear plant.
//! 3. [`ContinuousLinearization`] — `ẋ = f(x, u)` with the controller's interleaved state
//!    `x = [q₁, q̇₁, q₂, q̇₂, …]` and `u = τ`, linearised at `(q₀, q̇₀, u₀)` into `A_c`, `B_c`
//!    and the drift `f₀` ([`RigidBodyModel::linearize`], or
//!    [`RigidBodyModel::linearize_static_hold`] with `u₀ = g(q₀)`).
//! 4. [`DiscreteLinearization`] — exact ZOH, `x_{k+1} = A_d x_k + B_d u_k + c_d` in absolute
//!    coordinates; as an [`mpc_traits::model::LtiModel`] for the formulations, or as the
//!    `A_data`/`B_data`/`c_data` YAML the configuration reads.
//! 5. [`validate`] — the configuration's bounds and initial state against the URDF limits,
//!    before the first cycle.
//! 6. [`kinematics`] — forward kinematics of any link frame: placement, geometric Jacobian,
//!    velocity, classical acceleration (`J̇ q̇`) and `∂(J q̇)/∂q`, allocation-free in a
//!    [`KinematicsWorkspace`]; frames looked up by link name ([`RigidBodyModel::frame_id`]).
//! 7. [`UrdfLinearizer`] — the same linearisation and exact ZOH about any `(x, u)`, every
//!    cycle and stage, without allocating: mpc-traits'
//!    [`Linearizer`](mpc_traits::model::Linearizer) for a time-varying prediction model
//!    (`prediction_model: at_state | along_plan`), built by [`RigidBodyModel::linearizer`].
//!    Its exponential is [`ZohDiscretizer`] (scaling and squaring with Padé approximants on
//!    the structure of the augmented matrix, see [`expm`]).
//!
//! ```
//! use model_urdf::{DerivativeMethod, RigidBodyModel};
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! // let urdf = std::fs::read_to_string("rrbot/description/rrbot.urdf")?;
//! let model = RigidBodyModel::from_urdf_str(urdf).unwrap();
//! assert_eq!(model.chain().joint_names(), ["joint1", "joint2"]);
//!
//! // Dynamics, allocation-free once the workspace exists.
//! let mut ws = model.workspace();
//! let mut g = [0.0; 2];
//! model.gravity_torques(&mut ws, &[std::f64::consts::FRAC_PI_2, 0.0], &mut g).unwrap();
//! assert!((g[0] + 17.658).abs() < 1e-9); // arm horizontal: 17.7 N m to hold it
//!
//! // Linearise upright at rest, discretise at 10 ms, hand on to the MPC.
//! let lin = model.linearize_static_hold(&[0.0, 0.0], DerivativeMethod::Analytic).unwrap();
//! let discrete = lin.discretize(0.01).unwrap();
//! let lti = discrete.to_lti_model().unwrap();
//! use mpc_traits::model::ModelBase;
//! assert_eq!((lti.nx(), lti.nu()), (4, 2));
//! assert!(discrete.yaml_fragment().contains("A_data: ["));
//! ```
//!
//! ## Conventions
//!
//! * Gravity is `(0, 0, −9.81)` m/s² in the root link's frame unless set with
//!   [`RigidBodyModel::with_gravity`]; the root link is taken as fixed to the world.
//! * The equation of motion is `M(q) q̈ + C(q, q̇) q̇ + g(q) + D q̇ + τ_c(q̇) = τ`; `g(q)` is the
//!   effort that *holds* the chain (for the horizontal RRBot it is −17.66 N m: gravity pulls
//!   joint 1 towards +q₁). `D` is the URDF damping; Coulomb friction is off unless
//!   [`CoulombFriction::Smooth`] is chosen.
//! * Spatial vectors follow Featherstone (`[angular; linear]`), see [`spatial`].
//! * Costs are stated in `n`, the independent joints, and `b`, the moving bodies
//!   ([`RigidBodyModel::body_count`]: the joints plus the mimic joints, `b = n` for a plain
//!   serial arm); `d ≤ b` is the depth of the tree of bodies.
//!
//! ## The math
//!
//! **RNEA** (inverse dynamics, `O(n)`): velocities and accelerations propagate from the root,
//! `vᵢ = Xᵢ vᵢ₋₁ + Sᵢ q̇ᵢ`, `aᵢ = Xᵢ aᵢ₋₁ + Sᵢ q̈ᵢ + vᵢ × Sᵢ q̇ᵢ` with `a₀ = [0; −g]` standing in
//! for gravity; each body needs `fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ`; forces accumulate back to the
//! root, `fᵢ₋₁ += Xᵢᵀ fᵢ`, and the joint torque is the projection `τᵢ = Sᵢᵀ fᵢ`. With
//! `q̈ = 0` it gives the bias `C q̇ + g`; with `q̇ = q̈ = 0`, `g(q)`.
//!
//! **CRBA** (mass matrix, `O(n²)`): composite inertias `Iᶜᵢ = Iᵢ + Xᵢ₊₁ᵀ Iᶜᵢ₊₁ Xᵢ₊₁` from the
//! tip; `Mᵢᵢ = Sᵢᵀ Iᶜᵢ Sᵢ` and `Mⱼᵢ = Sⱼᵀ (Xⱼ₊₁ᵀ ⋯ Xᵢᵀ) Iᶜᵢ Sᵢ` for `j < i`.
//!
//! **Forward dynamics**: `q̈ = M⁻¹ (τ − RNEA(q, q̇, 0) − D q̇ − τ_c)`, `M = L Lᵀ` by an in-place
//! Cholesky factorisation.
//!
//! **Derivatives** ([`derivatives`]): forward-mode differentiation of the RNEA gives
//! `∂τ/∂q`, `∂τ/∂q̇` exactly; then `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇`,
//! `∂q̈/∂τ = M⁻¹`. Central differences are available as a cross-check
//! ([`DerivativeMethod::CentralDifference`]); the tests hold the two within 10⁻⁸ relative,
//! and the analytic ones against closed forms.
//!
//! **ZOH** ([`zoh`]): for `ẋ = A_c x + B_c u + c_c` with `c_c = f₀ − A_c x₀ − B_c u₀`,
//!
//! ```text
//!       ⎛ ⎡ A_c  B_c  c_c ⎤    ⎞   ⎡ A_d  B_d  c_d ⎤
//!   exp ⎜ ⎢  0    0    0  ⎥ dt ⎟ = ⎢  0    I    0  ⎥ ,  A_d = e^{A_c dt}, [B_d c_d] = ∫₀^dt e^{A_c s} ds [B_c c_c].
//!       ⎝ ⎣  0    0    0  ⎦    ⎠   ⎣  0    0    1  ⎦
//! ```
//!
//! **ZOH without allocating** ([`expm`]): only the top block row `[Φ Ψ]` of the augmented
//! exponential is stored and squared (`[Φ, Ψ]² = [Φ², ΦΨ + Ψ]`); the Padé degree
//! (3, 5, 7, 9, 13) and the number of squarings come from `‖A_c dt‖₁` alone (a stiff arm
//! such as the xArm7 has `‖A_c dt‖ ≈ 146` at 10 ms: five squarings); the tests hold the result
//! to 10⁻¹⁰ relative against nalgebra's `exp()`.
//!
//! ## Dependencies
//!
//! * `urdf-rs` — the URDF reader (XML to typed links and joints);
//! * `nalgebra` — fixed-size 3/6-vectors and 3×3/6×6 matrices for the spatial algebra (on the
//!   stack, so the dynamics never allocate), `DMatrix` for the joint-space results, and the
//!   matrix exponential of the setup-time path;
//! * `thiserror` — the typed errors;
//! * `mpc-traits` — the model types ([`mpc_traits::model::LtiModel`], the
//!   [`Linearizer`](mpc_traits::model::Linearizer) trait) this crate feeds.
//!
//! No controller or configuration crate: [`validate::check_bounds`] takes the bounds as plain
//! slices, so the dynamics crate links no YAML parser.
//!
//! faer is not used: measured against nalgebra on this crate's sizes (`cargo bench -p mpc-tests
//! --features faer --bench dense_kernels`, numbers in the guide's `docs/benchmarks.md`), its
//! Cholesky is slower than the in-place one here for n ≤ 6, and it has no matrix exponential.
#![warn(missing_docs)]

pub mod chain;
mod cholesky;
pub mod derivatives;
pub mod dynamics;
pub mod error;
pub mod example_robots;
pub mod expm;
pub mod kinematics;
pub mod linearize;
pub mod linearizer;
mod parse;
pub mod prediction;
pub mod rk4;
pub mod spatial;
pub mod validate;
pub mod zoh;

pub use chain::{
    Chain, ChainJoint, JointDynamics, JointKind, JointLimits, LinkFrame, MimicJoint, TreeJoint,
    TreeNode,
};
pub use dynamics::{CoulombFriction, DynamicsWorkspace, RigidBodyModel, STANDARD_GRAVITY};
pub use error::{DynamicsError, LinearizeError, UrdfError};
pub use expm::{ExpmScaling, ZohDiscretizer};
pub use kinematics::{FrameId, FrameMotion, FramePlacement, KinematicsWorkspace, ReferenceFrame};
pub use linearize::{deinterleave, interleave, ContinuousLinearization, DerivativeMethod};
pub use linearizer::UrdfLinearizer;
pub use parse::ChainOptions;
pub use prediction::{
    urdf_prediction_model, urdf_time_varying_model, UrdfModelError, UrdfModelSource,
};
pub use rk4::{rk4_step, Rk4Workspace};
pub use validate::{check_bounds, BoundsCheck, Finding, Severity};
pub use zoh::{zoh_discretize, DiscreteLinearization};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
