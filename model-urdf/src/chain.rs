//! The kinematic chain read from a URDF: the controlled (independent) joints root first, each
//! with the rigid body it moves (fixed joints already folded in), plus the passive
//! [mimic joints](MimicJoint) that follow them, arranged as a [tree](TreeNode).
//!
//! A plain serial arm has no mimic joints and its tree is the chain itself. A gripper whose
//! second finger mimics the first (Franka Panda) adds one mimic body hanging from the hand:
//! its position is `q = k · q_leader + offset`, so it adds no state but its inertia enters
//! `M(q)`, `g(q)` and the Coriolis terms through the chain rule (`M = Gᵀ M_tree G` with
//! `G = ∂q_tree/∂q`).

use crate::error::UrdfError;
use crate::spatial::{BodyInertia, Transform};
use nalgebra::{Unit, Vector3};

/// The kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis with position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// True for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// Joint limits from the URDF `<limit>` element. `None` where the URDF gives no limit.
///
/// URDF ≤ 1.1 writes an absent effort/velocity as 0 and a continuous joint has no position
/// limits; both are read as `None` here ("no limit stated") rather than "must not move", as
/// are an infinite value and `lower = upper = 0` (what an absent `<limit>` reads as).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit (rad or m).
    pub upper: Option<f64>,
    /// Maximum speed magnitude (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Maximum effort magnitude (N m or N).
    pub effort: Option<f64>,
}

/// Joint friction from the URDF `<dynamics>` element.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping coefficient (N m s/rad or N s/m): torque `−damping · q̇`.
    pub damping: f64,
    /// Coulomb (dry) friction magnitude (N m or N).
    pub friction: f64,
}

/// One moving joint and the rigid body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// The joint's URDF name.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// The URDF link it moves (the first link of its rigid body).
    pub child_link: String,
    /// Transform from its parent body's frame (the root body for the first joint; see
    /// [`Chain::tree`]) to this joint's frame at `q = 0`, including any fixed (or folded)
    /// joints in between.
    pub origin: Transform,
    /// The unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// Damping and friction.
    pub dynamics: JointDynamics,
    /// Inertia of the rigid body moved by this joint (child link plus links fixed to it), in
    /// the child link's frame.
    pub body: BodyInertia,
}

/// A passive joint that follows an independent joint: `q = multiplier · q_leader + offset`
/// (URDF `<mimic>`, resolved through chains of mimics to an independent leader).
#[derive(Debug, Clone, PartialEq)]
pub struct MimicJoint {
    /// The joint and the body it moves (its limits and damping as in the URDF).
    pub joint: ChainJoint,
    /// Index in [`Chain::joints`] of the independent joint it follows.
    pub leader: usize,
    /// `k` in `q = k · q_leader + offset`.
    pub multiplier: f64,
    /// The offset (rad or m).
    pub offset: f64,
}

/// Which joint moves a node of the [kinematic tree](Chain::tree).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TreeJoint {
    /// `Chain::joints[i]`, an independent (controlled) joint.
    Independent(usize),
    /// `Chain::mimics[i]`, a passive mimic joint.
    Mimic(usize),
}

/// One moving body of the kinematic tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeNode {
    /// The index in [`Chain::tree`] of the body it hangs from; `None` for the root body.
    /// Always smaller than this node's own index (parents come first).
    pub parent: Option<usize>,
    /// The joint that moves it.
    pub joint: TreeJoint,
}

/// The moving joints of a robot: a serial chain of independent joints, root first, plus the
/// mimic joints that follow them.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The `<robot name>`.
    pub robot_name: String,
    /// The root link (fixed to the world; gravity is expressed in its frame).
    pub root_link: String,
    /// The independent (controlled) moving joints, from the root outward.
    pub joints: Vec<ChainJoint>,
    /// The mimic joints (empty for most arms).
    pub mimics: Vec<MimicJoint>,
    /// Every moving body, parents before children. Empty means the plain serial chain
    /// `joints[0] → joints[1] → …` (what a hand-built `Chain` may leave it as).
    pub tree: Vec<TreeNode>,
    /// Where every URDF link sits on the moving bodies, in the URDF's link order (links of
    /// folded branches and beyond a `tip_link` included, at their folded positions). Empty
    /// means each body's child link and the root link, each at its body frame (what a
    /// hand-built `Chain` may leave it as); see [`link_frames`](Self::link_frames).
    pub frames: Vec<LinkFrame>,
}

/// A URDF link's frame, fixed on one moving body of the [tree](Chain::tree) (or on the root
/// body): what forward kinematics needs to place any link, folded ones included.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkFrame {
    /// The link's URDF name.
    pub link: String,
    /// The index in [`Chain::tree_nodes`] of the body it is fixed to; `None`: the root body
    /// (fixed to the world).
    pub body: Option<usize>,
    /// Transform from that body's frame to the link's frame (identity for the body's own
    /// first link).
    pub offset: Transform,
}

impl Chain {
    /// Number of moving joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints' names, root first. Allocates, `O(n)`.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The index of the moving joint called `name`: `O(n)`, no allocation; a name the chain
    /// lacks is [`UrdfError::UnknownJoint`], listing its joints (the error allocates).
    pub fn joint_index(&self, name: &str) -> Result<usize, UrdfError> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| UrdfError::UnknownJoint {
                name: name.to_owned(),
                known: self.joints.iter().map(|j| j.name.clone()).collect(),
            })
    }

    /// The moving joint called `name`; refuses as [`joint_index`](Self::joint_index) does.
    pub fn joint(&self, name: &str) -> Result<&ChainJoint, UrdfError> {
        self.joint_index(name).map(|i| &self.joints[i])
    }

    /// The kinematic tree, with the serial default spelled out when [`tree`](Self::tree)
    /// is empty. Allocates (setup time), `O(b)`.
    pub fn tree_nodes(&self) -> Vec<TreeNode> {
        if !self.tree.is_empty() {
            return self.tree.clone();
        }
        (0..self.joints.len())
            .map(|i| TreeNode {
                parent: i.checked_sub(1),
                joint: TreeJoint::Independent(i),
            })
            .collect()
    }

    /// The link frames, with the default of [`frames`](Self::frames) spelled out when it is
    /// empty: the root link on the root body, each tree body's child link at its body frame.
    /// Allocates (setup time), `O(l)` in the links.
    pub fn link_frames(&self) -> Vec<LinkFrame> {
        if !self.frames.is_empty() {
            return self.frames.clone();
        }
        let root = LinkFrame {
            link: self.root_link.clone(),
            body: None,
            offset: Transform::identity(),
        };
        let bodies = self.tree_nodes().into_iter().enumerate().map(|(i, node)| {
            let joint = match node.joint {
                TreeJoint::Independent(j) => &self.joints[j],
                TreeJoint::Mimic(m) => &self.mimics[m].joint,
            };
            LinkFrame {
                link: joint.child_link.clone(),
                body: Some(i),
                offset: Transform::identity(),
            }
        });
        std::iter::once(root).chain(bodies).collect()
    }

    /// The URDF effort limit of every independent joint, root first, or an error naming the
    /// first joint whose URDF states none (`<limit effort>` absent or 0): a plant or a
    /// controller that bounds the effort by the URDF needs one for every joint
    /// ([`UrdfError::NoEffortLimit`]). Allocates, `O(n)`.
    pub fn effort_limits(&self) -> Result<Vec<f64>, UrdfError> {
        self.joints
            .iter()
            .map(|j| {
                j.limits.effort.ok_or_else(|| UrdfError::NoEffortLimit {
                    joint: j.name.clone(),
                })
            })
            .collect()
    }

    /// The middle of each independent joint's position range (0 where a limit is missing,
    /// e.g. a continuous joint): a neutral starting configuration. Allocates, `O(n)`.
    pub fn mid_range(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| match (j.limits.lower, j.limits.upper) {
                (Some(l), Some(u)) => 0.5 * (l + u),
                _ => 0.0,
            })
            .collect()
    }
}
