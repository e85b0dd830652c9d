//! URDF → [`Chain`]: checks the tree, folds fixed joints into their parent body and collects
//! the moving joints root first.

use crate::chain::{Chain, ChainJoint, JointDynamics, JointKind, JointLimits};
use crate::error::UrdfError;
use crate::spatial::{rpy_matrix, BodyInertia, Transform};
use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use urdf_rs::{JointType, Robot};

impl Chain {
    /// Reads a chain from URDF text.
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
        let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Malformed {
            message: e.to_string(),
        })?;
        Chain::from_robot(&robot)
    }

    /// Reads a chain from a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Chain, UrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Chain::from_urdf_str(&text)
    }

    /// Builds a chain from an already parsed [`urdf_rs::Robot`].
    pub fn from_robot(robot: &Robot) -> Result<Chain, UrdfError> {
        Builder::new(robot)?.build()
    }
}

/// Indexes of the parsed robot, and the checks that need all of it.
struct Builder<'a> {
    robot: &'a Robot,
    /// Link name → index in `robot.links`.
    links: HashMap<&'a str, usize>,
    /// Parent link name → indexes of its joints, in document order.
    children: HashMap<&'a str, Vec<usize>>,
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
        let mut joint_names = HashSet::new();
        let mut parent_of: HashMap<&str, &str> = HashMap::new();
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (i, j) in robot.joints.iter().enumerate() {
            if !joint_names.insert(j.name.as_str()) {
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
            if let Some(first) = parent_of.insert(j.child.link.as_str(), j.name.as_str()) {
                return Err(UrdfError::TwoParents {
                    link: j.child.link.clone(),
                    first: first.to_owned(),
                    second: j.name.clone(),
                });
            }
            children.entry(j.parent.link.as_str()).or_default().push(i);
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_of.contains_key(l))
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
            root: roots[0],
        })
    }

    fn build(self) -> Result<Chain, UrdfError> {
        let mut visited = HashSet::new();
        let mut joints: Vec<ChainJoint> = Vec::new();
        let mut body_link = self.root;
        loop {
            let (inertia, moving) = self.collect_body(body_link, &mut visited)?;
            if let Some(last) = joints.last_mut() {
                if inertia.mass <= 0.0 {
                    return Err(UrdfError::MissingInertial {
                        link: last.child_link.clone(),
                        joint: last.name.clone(),
                    });
                }
                last.body = inertia;
            }
            let Some((index, to_parent_link)) = moving else {
                break;
            };
            let j = &self.robot.joints[index];
            joints.push(moving_joint(j, to_parent_link)?);
            body_link = j.child.link.as_str();
        }
        if let Some(l) = self
            .robot
            .links
            .iter()
            .find(|l| !visited.contains(l.name.as_str()))
        {
            return Err(UrdfError::Disconnected {
                link: l.name.clone(),
                root: self.root.to_owned(),
            });
        }
        if joints.is_empty() {
            return Err(UrdfError::NoMovingJoints {
                robot: self.robot.name.clone(),
            });
        }
        Ok(Chain {
            robot_name: self.robot.name.clone(),
            root_link: self.root.to_owned(),
            joints,
        })
    }

    /// Walks the rigid body that starts at `start` through fixed joints. Returns its inertia
    /// (in `start`'s frame) and the one moving joint hanging from it, with the transform from
    /// `start`'s frame to that joint's parent link frame.
    #[allow(clippy::type_complexity)]
    fn collect_body(
        &self,
        start: &'a str,
        visited: &mut HashSet<&'a str>,
    ) -> Result<(BodyInertia, Option<(usize, Transform)>), UrdfError> {
        let mut inertia = BodyInertia::zero();
        let mut moving: Option<(usize, Transform)> = None;
        let mut stack = vec![(start, Transform::identity())];
        while let Some((link, to_link)) = stack.pop() {
            visited.insert(link);
            let l = &self.robot.links[self.links[link]];
            inertia = inertia.combine(&link_inertia(l)?.expressed_in_parent(&to_link));
            for &ji in self.children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
                let j = &self.robot.joints[ji];
                if j.joint_type == JointType::Fixed {
                    let origin = joint_origin(j)?;
                    stack.push((j.child.link.as_str(), to_link.then(&origin)));
                } else if let Some((first, _)) = moving {
                    return Err(UrdfError::Branch {
                        link: start.to_owned(),
                        first: self.robot.joints[first].name.clone(),
                        second: j.name.clone(),
                    });
                } else {
                    moving = Some((ji, to_link));
                }
            }
        }
        Ok((inertia, moving))
    }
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
    if let Some(m) = &j.mimic {
        return Err(UrdfError::MimicJoint {
            joint: j.name.clone(),
            mimicked: m.joint.clone(),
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
        // `collect_body` only hands over moving joints, and `check_joint_type` rejected the
        // rest; answer with an error rather than a panic all the same.
        ref other => {
            return Err(UrdfError::UnsupportedJointType {
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            })
        }
    };
    let axis_xyz = j.axis.xyz.0;
    let axis = Vector3::from(axis_xyz);
    if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 1e-12 {
        return Err(UrdfError::InvalidAxis {
            joint: j.name.clone(),
            axis: axis_xyz,
        });
    }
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
        axis: Unit::new_normalize(axis),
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
