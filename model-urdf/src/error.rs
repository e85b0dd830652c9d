//! Error types, one per stage: reading the description ([`UrdfError`]), evaluating the
//! dynamics ([`DynamicsError`]) and linearising/discretising ([`LinearizeError`]).
//!
//! Every variant names the link, joint or argument at fault, so that a message alone tells
//! the user what to fix.
//!
//! A [`LinearizeError`] converts into mpc-traits' [`ModelError`] (what the
//! [`Linearizer`](mpc_traits::model::Linearizer) trait returns) without allocating: lengths
//! become [`ModelError::Shape`], non-finite arguments [`ModelError::NonFinite`] (both naming
//! the argument), everything else [`ModelError::Linearization`] with a static message.

use mpc_traits::ModelError;
use thiserror::Error;

/// The URDF could not be read, or describes something this crate cannot model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF file `{path}`: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not well-formed URDF XML (urdf-rs' message is kept).
    #[error("malformed URDF: {message}")]
    Malformed {
        /// What the XML/URDF parser reported.
        message: String,
    },
    /// The robot has no links at all.
    #[error("URDF robot `{robot}` has no links")]
    NoLinks {
        /// The `<robot name>`.
        robot: String,
    },
    /// Two links share one name.
    #[error("link name `{link}` is used more than once")]
    DuplicateLink {
        /// The repeated name.
        link: String,
    },
    /// Two joints share one name.
    #[error("joint name `{joint}` is used more than once")]
    DuplicateJoint {
        /// The repeated name.
        joint: String,
    },
    /// A joint refers to a link that is not declared.
    #[error("joint `{joint}` refers to {role} link `{link}`, which is not declared")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link name.
        link: String,
    },
    /// A link is the child of two joints (the graph is not a tree).
    #[error(
        "link `{link}` is the child of two joints, `{first}` and `{second}`: a URDF must be a tree"
    )]
    TwoParents {
        /// The link.
        link: String,
        /// First joint naming it as child.
        first: String,
        /// Second joint naming it as child.
        second: String,
    },
    /// Not exactly one link is without a parent joint.
    #[error("a URDF must have exactly one root link (a link that is no joint's child); found {}: [{}]", roots.len(), roots.join(", "))]
    RootCount {
        /// The links that are no joint's child (empty when the joints form a cycle).
        roots: Vec<String>,
    },
    /// A link that cannot be reached from the root (its joints form a cycle).
    #[error(
        "link `{link}` is not connected to the root link `{root}` (do its joints form a cycle?)"
    )]
    Disconnected {
        /// The unreachable link.
        link: String,
        /// The root link.
        root: String,
    },
    /// A body carries two moving joints: the robot is a tree, not a serial chain.
    #[error("the kinematic tree branches at link `{link}`: moving joints `{first}` and `{second}` both hang from it; set `tip_link` to choose the chain from the root to one link (the other branches are then folded in as fixed bodies)")]
    Branch {
        /// The link (or the first link of the rigid body formed by fixed joints) that branches.
        link: String,
        /// One moving joint below it.
        first: String,
        /// Another moving joint below it.
        second: String,
    },
    /// A floating, planar or spherical joint.
    #[error("joint `{joint}` has type `{kind}`, which is not supported (only revolute, continuous, prismatic and fixed joints)")]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A `<mimic>` element that cannot be followed: its leader is unknown, not a moving
    /// joint, or the multiplier/offset is not finite.
    #[error("joint `{joint}` mimics `{leader}`, which cannot be followed: {reason}")]
    MimicLeader {
        /// The mimicking joint.
        joint: String,
        /// The joint named in its `<mimic joint=…>`.
        leader: String,
        /// What is wrong.
        reason: String,
    },
    /// Mimic joints that follow each other round in a circle.
    #[error("the mimic joints form a cycle: {}", joints.join(" → "))]
    MimicCycle {
        /// The joints of the cycle, each mimicking the next (the first repeated at the end).
        joints: Vec<String>,
    },
    /// The `tip_link` option names a link the URDF does not declare.
    #[error("`tip_link` = `{link}` is not a link of URDF robot `{robot}`")]
    UnknownTipLink {
        /// The link asked for.
        link: String,
        /// The `<robot name>`.
        robot: String,
    },
    /// A joint named in the `locked` option is not a moving joint of the URDF.
    #[error("`locked` names joint `{joint}`, which is not a moving joint of the URDF")]
    UnknownLockedJoint {
        /// The name given.
        joint: String,
    },
    /// A joint whose URDF `<limit effort>` is absent or 0, where an effort limit is required.
    #[error("joint `{joint}` has no effort limit (`<limit effort=…>` absent or 0); the plant and the controller's effort bounds need one")]
    NoEffortLimit {
        /// The joint.
        joint: String,
    },
    /// The rigid body moved by a joint has no mass (no `<inertial>`, or mass 0).
    #[error("link `{link}`, moved by joint `{joint}`, has no inertial (mass 0): add an <inertial> with positive mass")]
    MissingInertial {
        /// The child link of the joint.
        link: String,
        /// The joint that moves it.
        joint: String,
    },
    /// An inertial that is not physical: a mass that is negative, not finite or above 10⁹ kg,
    /// a tensor or origin entry that is not finite or above 10⁹ in magnitude, or an inertia
    /// tensor that is not positive semi-definite.
    #[error("link `{link}` has an invalid inertial: {reason}")]
    InvalidInertial {
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A moving joint's axis has zero length or non-finite components.
    #[error("joint `{joint}` has an invalid axis {axis:?}: it must be a finite, non-zero vector")]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A number in the description out of its range (`expected` says which): an origin entry
    /// not finite or above 10⁹ in magnitude, a NaN or inverted position limit, a NaN or
    /// negative effort/velocity limit, a damping or friction that is negative or not finite,
    /// a non-finite locked position.
    #[error("joint `{joint}`: `{field}` = {value} is invalid ({expected})")]
    InvalidJointValue {
        /// The joint.
        joint: String,
        /// The attribute (`origin xyz`, `limit lower`, `dynamics damping`, ...).
        field: &'static str,
        /// The value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The description has no revolute, continuous or prismatic joint.
    #[error("URDF robot `{robot}` has no moving (revolute, continuous or prismatic) joint")]
    NoMovingJoints {
        /// The `<robot name>`.
        robot: String,
    },
    /// A joint name that the chain does not contain.
    #[error("joint `{name}` is not a moving joint of this chain (known: [{}])", known.join(", "))]
    UnknownJoint {
        /// The name asked for.
        name: String,
        /// The chain's moving joints, root first.
        known: Vec<String>,
    },
    /// A frame name that is not a link of the URDF.
    #[error("frame `{frame}` is not a link of robot `{robot}` (nearest link names: [{}])", nearby.join(", "))]
    UnknownFrame {
        /// The name asked for.
        frame: String,
        /// The `<robot name>`.
        robot: String,
        /// The link names closest to it, closest first, at most five.
        nearby: Vec<String>,
    },
}

/// Bad arguments to, or a singular result from, a dynamics computation.
///
/// These are returned before any work is done (lengths, finiteness) or when the mass matrix
/// cannot be factored. Building one never allocates (all fields are `'static` or `Copy`), so
/// the real-time path stays allocation-free even when it fails.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum DynamicsError {
    /// A slice has the wrong length.
    #[error("`{argument}` must have length {expected} (one entry per moving joint), got {got}")]
    Dimension {
        /// The argument (`q`, `qd`, `qdd`, `tau`, `out`, ...).
        argument: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input contains NaN or infinity.
    #[error("`{argument}[{index}]` is not finite ({value})")]
    NonFinite {
        /// The argument.
        argument: &'static str,
        /// The first bad index.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// The mass matrix is not positive definite (a massless chain end, or non-finite state).
    #[error("the mass matrix is not positive definite (pivot {pivot} is {value})")]
    MassMatrixNotPositiveDefinite {
        /// The Cholesky pivot at which it failed.
        pivot: usize,
        /// The value of that pivot before the square root.
        value: f64,
    },
    /// A model parameter out of its range.
    #[error("`{argument}` = {value} is invalid: it must be {expected}")]
    InvalidParameter {
        /// The parameter.
        argument: &'static str,
        /// The value given.
        value: f64,
        /// The range expected.
        expected: &'static str,
    },
    /// A step size that is not a positive finite number.
    #[error("the step `dt` = {dt} must be positive and finite")]
    InvalidStep {
        /// The step given.
        dt: f64,
    },
    /// A kinematics query needs a rate the last forward-kinematics call was not given.
    #[error("`{quantity}` needs the joint {missing} in the last forward kinematics call")]
    NotComputed {
        /// What was asked for.
        quantity: &'static str,
        /// The argument that was `None` (`qd` or `qdd`).
        missing: &'static str,
    },
    /// A frame id that does not belong to this model (from another model's lookup).
    #[error("frame id {index} is not one of this model's {count} link frames")]
    InvalidFrame {
        /// The id's index.
        index: usize,
        /// The number of frames of this model.
        count: usize,
    },
}

/// Linearisation or discretisation failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinearizeError {
    /// Evaluating the dynamics at the operating point failed.
    #[error("at the operating point: {0}")]
    Dynamics(#[from] DynamicsError),
    /// The sampling time is not a positive finite number.
    #[error("the sampling time `dt` = {dt} must be positive and finite")]
    InvalidSamplingTime {
        /// The sampling time given.
        dt: f64,
    },
    /// A finite-difference step that is not a positive finite number.
    #[error("the finite-difference step {step} must be positive and finite")]
    InvalidStep {
        /// The step given.
        step: f64,
    },
    /// The matrix exponential produced a non-finite entry (`A_c dt` far too large).
    #[error("the matrix exponential of the augmented matrix is not finite (is `dt` = {dt} far too large?)")]
    NonFiniteExponential {
        /// The sampling time.
        dt: f64,
    },
    /// `‖A_c‖₁ dt` is so large that scaling and squaring would need more than 64 squarings
    /// (see [`crate::expm`]).
    #[error("‖A_c‖₁ dt = {norm:e} is out of range for the matrix exponential (is `dt` = {dt} or a damping rate absurd?)")]
    ExponentialOutOfRange {
        /// `‖A_c‖₁ dt`.
        norm: f64,
        /// The sampling time.
        dt: f64,
    },
    /// The result could not be turned into an mpc-traits model.
    #[error("building the LTI model: {0}")]
    Model(#[from] ModelError),
}

impl From<DynamicsError> for ModelError {
    fn from(e: DynamicsError) -> Self {
        match e {
            DynamicsError::Dimension {
                argument,
                expected,
                got,
            } => ModelError::Shape {
                name: argument,
                expected_rows: expected,
                expected_cols: 1,
                rows: got,
                cols: 1,
            },
            DynamicsError::NonFinite {
                argument, index, ..
            } => ModelError::NonFinite {
                name: argument,
                row: index,
                col: 0,
            },
            DynamicsError::MassMatrixNotPositiveDefinite { .. } => ModelError::Linearization {
                what: "the mass matrix is not positive definite at this state",
            },
            DynamicsError::InvalidParameter { .. } => ModelError::Linearization {
                what: "a parameter of the rigid-body model is out of range",
            },
            DynamicsError::InvalidStep { .. } => ModelError::Linearization {
                what: "the step `dt` must be positive and finite",
            },
            DynamicsError::NotComputed { .. } => ModelError::Linearization {
                what: "a kinematics query ran before the forward kinematics it needs",
            },
            DynamicsError::InvalidFrame { .. } => ModelError::Linearization {
                what: "a frame id of another model was used",
            },
        }
    }
}

impl From<LinearizeError> for ModelError {
    fn from(e: LinearizeError) -> Self {
        let what = match e {
            LinearizeError::Model(m) => return m,
            LinearizeError::Dynamics(d) => return d.into(),
            LinearizeError::InvalidSamplingTime { .. } => {
                "the sampling time `dt` must be positive and finite"
            }
            LinearizeError::InvalidStep { .. } => {
                "the finite-difference step must be positive and finite"
            }
            LinearizeError::NonFiniteExponential { .. } => {
                "the discrete model is not finite (is `dt` far too large?)"
            }
            LinearizeError::ExponentialOutOfRange { .. } => {
                "‖A_c‖ dt is out of range for the matrix exponential (is `dt` absurd?)"
            }
        };
        ModelError::Linearization { what }
    }
}
