//! URDF → [`Chain`]: checks the tree, resolves mimic joints, selects the chain to the
//! `tip_link` (folding every other branch in as fixed bodies), folds fixed joints into their
//! parent body and collects the moving joints root first.

use crate::chain::{
    Chain, ChainJoint, JointDynamics, JointKind, JointLimits, LinkFrame, MimicJoint, TreeJoint,
    TreeNode,
};
use crate::error::UrdfError;
use crate::spatial::{prismatic_transform, revolute_transform, rpy_matrix, BodyInertia, Transform};
use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use urdf_rs::{JointType, Robot};

/// How to read a URDF that is more than one serial chain.
///
/// ```
/// let options = model_urdf::ChainOptions::default()
///     .with_tip_link("panda_hand")
///     .with_locked("panda_finger_joint1", 0.02);
/// assert_eq!(options.tip_link.as_deref(), Some("panda_hand"));
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainOptions {
    /// The controlled chain runs from the root link to this link. Every moving joint off that
    /// path (other limbs, the subtree beyond the tip) is folded in as a fixed joint at its
    /// [`locked`](Self::locked) position, or 0, unless it mimics a joint of the chain (then it
    /// stays a mimic body). `None`: the whole robot, whose independent joints must then form
    /// one serial chain.
    pub tip_link: Option<String>,
    /// Joints held at a fixed position (rad or m) and folded in as fixed bodies — e.g. a
    /// mimic gripper finger that should not add its inertia's motion to the arm.
    pub locked: Vec<(String, f64)>,
}

impl ChainOptions {
    /// Sets [`tip_link`](Self::tip_link).
    pub fn with_tip_link(mut self, link: impl Into<String>) -> Self {
        self.tip_link = Some(link.into());
        self
    }

    /// Adds a joint to [`locked`](Self::locked).
    pub fn with_locked(mut self, joint: impl Into<String>, position: f64) -> Self {
        self.locked.push((joint.into(), position));
        self
    }
}

impl Chain {
    /// Reads a chain from URDF text: [`from_urdf_str_with`](Self::from_urdf_str_with) with
    /// the default [`ChainOptions`] (the whole robot, nothing locked).
    ///
    /// ```
    /// let urdf = r#"<robot name="pendulum">
    ///   <link name="base"/>
    ///   <joint name="hinge" type="continuous">
    ///     <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    ///   </joint>
    ///   <link name="arm">
    ///     <inertial><origin xyz="0 0 0.5"/><mass value="1"/>
    ///       <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
    ///   </link>
    /// </robot>"#;
    /// let chain = model_urdf::Chain::from_urdf_str(urdf).unwrap();
    /// assert_eq!(chain.joint_names(), ["hinge"]);
    /// ```
    pub fn from_urdf_str(text: &str) -> Result<Chain, UrdfError> {
        Chain::from_urdf_str_with(text, &ChainOptions::default())
    }

    /// Reads a chain from URDF text with [`ChainOptions`] (tip link, locked joints). Text that
    /// is not URDF XML is [`UrdfError::Malformed`]; the rest is refused as
    /// [`from_robot_with`](Self::from_robot_with) refuses it. Allocates (setup time): reading
    /// the XML, then the cost of `from_robot_with`.
    pub fn from_urdf_str_with(text: &str, options: &ChainOptions) -> Result<Chain, UrdfError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Malformed {
            message: e.to_string(),
        })?;
        Chain::from_robot_with(&robot, options)
    }

    /// Reads a chain from a URDF file with the default [`ChainOptions`]; see
    /// [`from_urdf_file_with`](Self::from_urdf_file_with).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Chain, UrdfError> {
        Chain::from_urdf_file_with(path, &ChainOptions::default())
    }

    /// Reads a chain from a URDF file with [`ChainOptions`]: an unreadable file is
    /// [`UrdfError::Io`] naming the path, the rest as
    /// [`from_urdf_str_with`](Self::from_urdf_str_with). Allocates (setup time).
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        options: &ChainOptions,
    ) -> Result<Chain, UrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Chain::from_urdf_str_with(&text, options)
    }

    /// Builds a chain from an already parsed [`urdf_rs::Robot`] with the default
    /// [`ChainOptions`]; see [`from_robot_with`](Self::from_robot_with).
    pub fn from_robot(robot: &Robot) -> Result<Chain, UrdfError> {
        Chain::from_robot_with(robot, &ChainOptions::default())
    }

    /// Builds a chain from an already parsed [`urdf_rs::Robot`] with [`ChainOptions`].
    ///
    /// Refuses, with a [`UrdfError`] naming the link or joint: no links, a repeated link or
    /// joint name, a joint naming an undeclared link, a link with two parents, a root count
    /// other than one, a link cut off from the root, a floating, planar or spherical joint, a
    /// mimic that cannot be followed or a cycle of mimics, an unknown `tip_link` or locked
    /// joint, independent joints that branch (without a `tip_link` that picks one path), a
    /// body moved by an independent joint without mass, an unphysical inertial, a zero or
    /// non-finite axis, an out-of-range number ([`UrdfError::InvalidJointValue`]) and a
    /// robot without a moving joint.
    ///
    /// Allocates (setup time); `O(l log l + j)` for `l` links and `j` joints, plus
    /// `O(n + c²)` per mimic joint (`c` the length of its chain of mimics).
    pub fn from_robot_with(robot: &Robot, options: &ChainOptions) -> Result<Chain, UrdfError> {
        let builder = Builder::new(robot)?;
        let roles = builder.roles(options)?;
        Walk::new(&builder, roles).run()
    }
}

/// What becomes of a moving URDF joint.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    /// An independent joint of the controlled chain.
    Active,
    /// Follows the independent joint with this URDF index: `q = k q_leader + offset`.
    Mimic { leader: usize, k: f64, offset: f64 },
    /// Held at this position and folded in as a fixed joint.
    Folded(f64),
}

/// Indexes of the parsed robot, and the checks that need all of it.
struct Builder<'a> {
    robot: &'a Robot,
    /// Link name → index in `robot.links`.
    links: HashMap<&'a str, usize>,
    /// Parent link name → indexes of its joints, in document order.
    children: HashMap<&'a str, Vec<usize>>,
    /// Child link name → index of the joint it hangs from.
    parent_joint: HashMap<&'a str, usize>,
    /// Joint name → index in `robot.joints`.
    joint_index: HashMap<&'a str, usize>,
    root: &'a str,
}

impl<'a> Builder<'a> {
    fn new(robot: &'a Robot) -> Result<Self, UrdfError> {
        if robot.links.is_empty() {
            return Err(UrdfError::NoLinks {
                robot: robot.name.clone(),
            });
        }
        let mut links = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if links.insert(l.name.as_str(), i).is_some() {
                return Err(UrdfError::DuplicateLink {
                    link: l.name.clone(),
                });
            }
        }
        let mut joint_index = HashMap::new();
        let mut parent_joint: HashMap<&str, usize> = HashMap::new();
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (i, j) in robot.joints.iter().enumerate() {
            if joint_index.insert(j.name.as_str(), i).is_some() {
                return Err(UrdfError::DuplicateJoint {
                    joint: j.name.clone(),
                });
            }
            check_joint_type(j)?;
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(link.as_str()) {
                    return Err(UrdfError::UnknownLink {
                        joint: j.name.clone(),
                        role,
                        link: link.clone(),
                    });
                }
            }
            if let Some(first) = parent_joint.insert(j.child.link.as_str(), i) {
                return Err(UrdfError::TwoParents {
                    link: j.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: j.name.clone(),
                });
            }
            children.entry(j.parent.link.as_str()).or_default().push(i);
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_joint.contains_key(l))
            .collect();
        if roots.len() != 1 {
            return Err(UrdfError::RootCount {
                roots: roots.iter().map(|s| s.to_string()).collect(),
            });
        }
        Ok(Self {
            robot,
            links,
            children,
            parent_joint,
            joint_index,
            root: roots[0],
        })
    }

    /// Follows a `<mimic>` through mimics of mimics to an independent joint: returns its
    /// index and the composed `(k, offset)`, or `None` for a joint that mimics nothing.
    fn resolve_mimic(&self, joint: usize) -> Result<Option<(usize, f64, f64)>, UrdfError> {
        let (mut k, mut offset) = (1.0, 0.0);
        let mut path = vec![joint];
        let mut current = joint;
        while let Some(m) = &self.robot.joints[current].mimic {
            let j = &self.robot.joints[current];
            let bad = |reason: &str| UrdfError::MimicLeader {
                joint: j.name.clone(),
                leader: m.joint.clone(),
                reason: reason.to_owned(),
            };
            let Some(&leader) = self.joint_index.get(m.joint.as_str()) else {
                return Err(bad("no joint of that name is declared"));
            };
            if self.robot.joints[leader].joint_type == JointType::Fixed {
                return Err(bad("it is a fixed joint"));
            }
            let (mk, mo) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            if !(mk.is_finite() && mo.is_finite()) {
                return Err(bad("the multiplier and offset must be finite"));
            }
            // q_current = mk q_leader + mo, and q_joint = k q_current + offset.
            offset += k * mo;
            k *= mk;
            if path.contains(&leader) {
                let mut joints: Vec<String> = path
                    .iter()
                    .skip_while(|&&p| p != leader)
                    .map(|&p| self.robot.joints[p].name.clone())
                    .collect();
                joints.push(self.robot.joints[leader].name.clone());
                return Err(UrdfError::MimicCycle { joints });
            }
            path.push(leader);
            current = leader;
        }
        Ok((current != joint).then_some((current, k, offset)))
    }

    /// The links from the root to `tip`.
    fn path_to(&self, tip: &str) -> Result<HashSet<&'a str>, UrdfError> {
        let Some((&tip, _)) = self.links.get_key_value(tip) else {
            return Err(UrdfError::UnknownTipLink {
                link: tip.to_owned(),
                robot: self.robot.name.clone(),
            });
        };
        let mut path = HashSet::from([tip]);
        let mut link = tip;
        while let Some(&j) = self.parent_joint.get(link) {
            link = self.robot.joints[j].parent.link.as_str();
            if !path.insert(link) {
                break; // a cycle; the walk reports it as disconnected links
            }
        }
        Ok(path)
    }

    /// The role of every joint (fixed joints get `Folded(0)`, unused).
    fn roles(&self, options: &ChainOptions) -> Result<Vec<Role>, UrdfError> {
        let mut locked: HashMap<usize, f64> = HashMap::new();
        for (name, position) in &options.locked {
            let index = self.joint_index.get(name.as_str()).copied();
            let Some(i) = index.filter(|&i| self.robot.joints[i].joint_type != JointType::Fixed)
            else {
                return Err(UrdfError::UnknownLockedJoint {
                    joint: name.clone(),
                });
            };
            if !position.is_finite() {
                return Err(UrdfError::InvalidJointValue {
                    joint: name.clone(),
                    field: "locked position",
                    value: *position,
                    expected: "finite",
                });
            }
            locked.insert(i, *position);
        }
        let path = options
            .tip_link
            .as_deref()
            .map(|tip| self.path_to(tip))
            .transpose()?;
        // Independent joints first: mimics look their leader's role up.
        let independent = |i: usize| -> Role {
            if let Some(&p) = locked.get(&i) {
                return Role::Folded(p);
            }
            let child = self.robot.joints[i].child.link.as_str();
            match &path {
                Some(path) if !path.contains(child) => Role::Folded(0.0),
                _ => Role::Active,
            }
        };
        let mut roles = Vec::with_capacity(self.robot.joints.len());
        for (i, j) in self.robot.joints.iter().enumerate() {
            let role = if j.joint_type == JointType::Fixed {
                Role::Folded(0.0)
            } else if let Some(&p) = locked.get(&i) {
                Role::Folded(p)
            } else if let Some((leader, k, offset)) = self.resolve_mimic(i)? {
                match independent(leader) {
                    Role::Folded(p) => Role::Folded(k * p + offset),
                    _ => Role::Mimic { leader, k, offset },
                }
            } else {
                independent(i)
            };
            roles.push(role);
        }
        Ok(roles)
    }
}

/// The depth-first walk from the root that builds the tree of moving bodies.
struct Walk<'b, 'a> {
    builder: &'b Builder<'a>,
    roles: Vec<Role>,
    visited: HashSet<&'a str>,
    tree: Vec<TreeNode>,
    joints: Vec<ChainJoint>,
    /// URDF index of each entry of `joints`.
    joint_urdf: Vec<usize>,
    /// The mimic joints with their leader's URDF index (resolved at the end).
    mimics: Vec<(ChainJoint, usize, f64, f64)>,
    /// Every link visited, on the body it was folded into (sorted into URDF order at the end).
    frames: Vec<LinkFrame>,
}

impl<'b, 'a> Walk<'b, 'a> {
    fn new(builder: &'b Builder<'a>, roles: Vec<Role>) -> Self {
        Self {
            builder,
            roles,
            visited: HashSet::new(),
            tree: Vec::new(),
            joints: Vec::new(),
            joint_urdf: Vec::new(),
            mimics: Vec::new(),
            frames: Vec::new(),
        }
    }

    fn run(mut self) -> Result<Chain, UrdfError> {
        let robot = self.builder.robot;
        self.body(self.builder.root, None)?;
        if let Some(l) = robot
            .links
            .iter()
            .find(|l| !self.visited.contains(l.name.as_str()))
        {
            return Err(UrdfError::Disconnected {
                link: l.name.clone(),
                root: self.builder.root.to_owned(),
            });
        }
        if self.joints.is_empty() {
            return Err(UrdfError::NoMovingJoints {
                robot: robot.name.clone(),
            });
        }
        let index_of = |urdf: usize| self.joint_urdf.iter().position(|&u| u == urdf);
        let mut mimics = Vec::with_capacity(self.mimics.len());
        for (joint, leader_urdf, multiplier, offset) in std::mem::take(&mut self.mimics) {
            // A mimic's leader is Active by construction of the roles, so it was walked.
            let leader = index_of(leader_urdf).ok_or_else(|| UrdfError::MimicLeader {
                joint: joint.name.clone(),
                leader: robot.joints[leader_urdf].name.clone(),
                reason: "it is not reachable from the root".into(),
            })?;
            mimics.push(MimicJoint {
                joint,
                leader,
                multiplier,
                offset,
            });
        }
        let mut frames = std::mem::take(&mut self.frames);
        frames.sort_by_key(|f| self.builder.links[f.link.as_str()]);
        Ok(Chain {
            robot_name: robot.name.clone(),
            root_link: self.builder.root.to_owned(),
            joints: self.joints,
            mimics,
            tree: self.tree,
            frames,
        })
    }

    /// Walks the rigid body that starts at `start` (moved by tree node `node`), then the
    /// bodies hanging from it. Returns whether an independent joint moves anything in it.
    fn body(&mut self, start: &'a str, node: Option<usize>) -> Result<bool, UrdfError> {
        let (inertia, hanging) = self.collect_body(start, node)?;
        if let Some(n) = node {
            let joint = match self.tree[n].joint {
                TreeJoint::Independent(i) => &mut self.joints[i],
                TreeJoint::Mimic(i) => &mut self.mimics[i].0,
            };
            if inertia.mass <= 0.0 && matches!(self.tree[n].joint, TreeJoint::Independent(_)) {
                return Err(UrdfError::MissingInertial {
                    link: joint.child_link.clone(),
                    joint: joint.name.clone(),
                });
            }
            joint.body = inertia;
        }
        let robot = self.builder.robot;
        let mut active_branch: Option<usize> = None;
        for (ji, to_parent_link) in hanging {
            let j = &robot.joints[ji];
            let joint = moving_joint(j, to_parent_link)?;
            let index = self.tree.len();
            let tree_joint = match self.roles[ji] {
                Role::Mimic { leader, k, offset } => {
                    self.mimics.push((joint, leader, k, offset));
                    TreeJoint::Mimic(self.mimics.len() - 1)
                }
                _ => {
                    self.joints.push(joint);
                    self.joint_urdf.push(ji);
                    TreeJoint::Independent(self.joints.len() - 1)
                }
            };
            self.tree.push(TreeNode {
                parent: node,
                joint: tree_joint,
            });
            let active = self.body(j.child.link.as_str(), Some(index))?
                || matches!(tree_joint, TreeJoint::Independent(_));
            if active {
                if let Some(first) = active_branch {
                    return Err(UrdfError::Branch {
                        link: start.to_owned(),
                        first: robot.joints[first].name.clone(),
                        second: j.name.clone(),
                    });
                }
                active_branch = Some(ji);
            }
        }
        Ok(active_branch.is_some())
    }

    /// Walks the rigid body that starts at `start` through fixed and folded joints. Returns
    /// its inertia (in `start`'s frame) and the moving joints hanging from it, each with the
    /// transform from `start`'s frame to that joint's parent link frame. Records each link's
    /// frame on tree node `node`.
    #[allow(clippy::type_complexity)]
    fn collect_body(
        &mut self,
        start: &'a str,
        node: Option<usize>,
    ) -> Result<(BodyInertia, Vec<(usize, Transform)>), UrdfError> {
        let b = self.builder;
        let mut inertia = BodyInertia::zero();
        let mut moving = Vec::new();
        let mut stack = vec![(start, Transform::identity())];
        while let Some((link, to_link)) = stack.pop() {
            self.visited.insert(link);
            self.frames.push(LinkFrame {
                link: link.to_owned(),
                body: node,
                offset: to_link,
            });
            let l = &b.robot.links[b.links[link]];
            inertia = inertia.combine(&link_inertia(l)?.expressed_in_parent(&to_link));
            for &ji in b.children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
                let j = &b.robot.joints[ji];
                match self.roles[ji] {
                    Role::Folded(position) => {
                        let to_child = to_link.then(&folded_transform(j, position)?);
                        stack.push((j.child.link.as_str(), to_child));
                    }
                    _ => moving.push((ji, to_link)),
                }
            }
        }
        Ok((inertia, moving))
    }
}

/// Origin and joint motion of a fixed joint, or of a moving joint held at `position`.
fn folded_transform(j: &urdf_rs::Joint, position: f64) -> Result<Transform, UrdfError> {
    let origin = joint_origin(j)?;
    let motion = match j.joint_type {
        JointType::Fixed => return Ok(origin),
        JointType::Prismatic => prismatic_transform(&joint_axis(j)?, position),
        _ => revolute_transform(&joint_axis(j)?, position),
    };
    Ok(origin.then(&motion))
}

fn joint_axis(j: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>, UrdfError> {
    let axis_xyz = j.axis.xyz.0;
    let axis = Vector3::from(axis_xyz);
    if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 1e-12 {
        return Err(UrdfError::InvalidAxis {
            joint: j.name.clone(),
            axis: axis_xyz,
        });
    }
    Ok(Unit::new_normalize(axis))
}

fn check_joint_type(j: &urdf_rs::Joint) -> Result<(), UrdfError> {
    let unsupported = match j.joint_type {
        JointType::Revolute | JointType::Continuous | JointType::Prismatic | JointType::Fixed => {
            None
        }
        JointType::Floating => Some("floating"),
        JointType::Planar => Some("planar"),
        JointType::Spherical => Some("spherical"),
    };
    if let Some(kind) = unsupported {
        return Err(UrdfError::UnsupportedJointType {
            joint: j.name.clone(),
            kind: kind.to_owned(),
        });
    }
    Ok(())
}

/// The largest magnitude accepted for a length (m), a mass (kg) or an inertia entry
/// (kg m²). Finite values far beyond any robot's (a centre of mass 10²⁸⁴ m away, found by
/// `tests/fuzz_urdf.rs`) overflow the dynamics to NaN; they are refused instead.
pub(crate) const MAX_MAGNITUDE: f64 = 1e9;

/// Finite and at most [`MAX_MAGNITUDE`] in magnitude.
fn sane(x: f64) -> bool {
    x.is_finite() && x.abs() <= MAX_MAGNITUDE
}

fn finite3(joint: &str, field: &'static str, v: [f64; 3]) -> Result<[f64; 3], UrdfError> {
    match v.iter().find(|x| !sane(**x)) {
        Some(&value) => Err(UrdfError::InvalidJointValue {
            joint: joint.to_owned(),
            field,
            value,
            expected: "finite, magnitude at most 1e9",
        }),
        None => Ok(v),
    }
}

fn joint_origin(j: &urdf_rs::Joint) -> Result<Transform, UrdfError> {
    let xyz = finite3(&j.name, "origin xyz", j.origin.xyz.0)?;
    let rpy = finite3(&j.name, "origin rpy", j.origin.rpy.0)?;
    Ok(Transform::from_origin(xyz, rpy))
}

/// A non-negative finite attribute; `None` for 0 or +∞ ("not stated").
fn optional_magnitude(
    joint: &str,
    field: &'static str,
    value: f64,
) -> Result<Option<f64>, UrdfError> {
    if value.is_nan() || value < 0.0 {
        return Err(UrdfError::InvalidJointValue {
            joint: joint.to_owned(),
            field,
            value,
            expected: "non-negative",
        });
    }
    Ok((value > 0.0 && value.is_finite()).then_some(value))
}

fn non_negative(joint: &str, field: &'static str, value: f64) -> Result<f64, UrdfError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(UrdfError::InvalidJointValue {
            joint: joint.to_owned(),
            field,
            value,
            expected: "finite and non-negative",
        })
    }
}

fn moving_joint(j: &urdf_rs::Joint, to_parent_link: Transform) -> Result<ChainJoint, UrdfError> {
    let kind = match j.joint_type {
        JointType::Revolute => JointKind::Revolute,
        JointType::Continuous => JointKind::Continuous,
        JointType::Prismatic => JointKind::Prismatic,
        // The walk only hands over moving joints, and `check_joint_type` rejected the
        // rest; answer with an error rather than a panic all the same.
        ref other => {
            return Err(UrdfError::UnsupportedJointType {
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            })
        }
    };
    let axis = joint_axis(j)?;
    let lim = &j.limit;
    let mut limits = JointLimits {
        lower: None,
        upper: None,
        velocity: optional_magnitude(&j.name, "limit velocity", lim.velocity)?,
        effort: optional_magnitude(&j.name, "limit effort", lim.effort)?,
    };
    if kind != JointKind::Continuous {
        for (field, v) in [("limit lower", lim.lower), ("limit upper", lim.upper)] {
            if v.is_nan() {
                return Err(UrdfError::InvalidJointValue {
                    joint: j.name.clone(),
                    field,
                    value: v,
                    expected: "a number",
                });
            }
        }
        if lim.lower > lim.upper {
            return Err(UrdfError::InvalidJointValue {
                joint: j.name.clone(),
                field: "limit lower",
                value: lim.lower,
                expected: "not above `limit upper`",
            });
        }
        // lower = upper = 0 is what an absent <limit> reads as.
        if !(lim.lower == 0.0 && lim.upper == 0.0) {
            limits.lower = lim.lower.is_finite().then_some(lim.lower);
            limits.upper = lim.upper.is_finite().then_some(lim.upper);
        }
    }
    let dynamics = match &j.dynamics {
        Some(d) => JointDynamics {
            damping: non_negative(&j.name, "dynamics damping", d.damping)?,
            friction: non_negative(&j.name, "dynamics friction", d.friction)?,
        },
        None => JointDynamics::default(),
    };
    Ok(ChainJoint {
        name: j.name.clone(),
        kind,
        child_link: j.child.link.clone(),
        origin: to_parent_link.then(&joint_origin(j)?),
        axis,
        limits,
        dynamics,
        body: BodyInertia::zero(),
    })
}

/// A link's `<inertial>` in the link frame (zero when absent), checked for physical sense.
fn link_inertia(l: &urdf_rs::Link) -> Result<BodyInertia, UrdfError> {
    let inertial = &l.inertial;
    let bad = |reason: String| UrdfError::InvalidInertial {
        link: l.name.clone(),
        reason,
    };
    let mass = inertial.mass.value;
    if !sane(mass) || mass < 0.0 {
        return Err(bad(format!(
            "mass {mass} must be finite, non-negative and at most 1e9 kg"
        )));
    }
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    if !tensor.iter().all(|x| sane(*x)) {
        return Err(bad(
            "the inertia tensor has a non-finite entry or one above 1e9 kg m^2".into(),
        ));
    }
    let scale = tensor.abs().max();
    let min_eig = SymmetricEigen::new(tensor).eigenvalues.min();
    if min_eig < -1e-9 * scale.max(1e-12) {
        return Err(bad(format!(
            "the inertia tensor is not positive semi-definite (smallest principal moment {min_eig})"
        )));
    }
    let xyz = inertial.origin.xyz.0;
    let rpy = inertial.origin.rpy.0;
    if !xyz.iter().chain(rpy.iter()).all(|x| sane(*x)) {
        return Err(bad(
            "the inertial origin has a non-finite entry or one above 1e9 m".into(),
        ));
    }
    // The tensor is given in the inertial frame, rotated by rpy from the link frame.
    let r = rpy_matrix(rpy);
    Ok(BodyInertia {
        mass,
        com: Vector3::from(xyz),
        inertia_com: r * tensor * r.transpose(),
    })
}
