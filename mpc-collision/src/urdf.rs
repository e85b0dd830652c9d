//! Link geometry from a URDF: every link's `<collision>` elements as capsules in the link
//! frame, and the link tree the pair rules need.
//!
//! How each geometry becomes a capsule (always one that contains it):
//!
//! * `sphere` radius `R` → the ball (a zero-length capsule) of radius `R`;
//! * `cylinder` radius `R`, length `L` (axis z) → segment `z ∈ [−L/2, L/2]`, radius `R`
//!   (the rims are covered; the caps add up to `R` beyond each end);
//! * `capsule` (an urdf-rs extension) → itself;
//! * `box` of size `(x, y, z)` → a segment along the longest edge, as long as that edge,
//!   with the half diagonal of the other two edges as radius (every corner on the surface);
//! * `mesh` → the [bounding capsule](crate::mesh::bounding_capsule) of its vertices (STL,
//!   binary or ASCII, scaled by the element's `scale`). Other formats (`.dae`, `.obj`) are
//!   refused naming the link and file; give such a link an
//!   [override](GeometryOptions::overrides) instead.
//!
//! Mesh file names: `package://NAME/rest` is looked up in
//! [`package_dirs`](GeometryOptions::package_dirs), `file://` is a path, an absolute path is
//! taken as it is and a relative one against [`base_dir`](GeometryOptions::base_dir) (the
//! URDF's directory when read from a file; without one, the working directory).

use crate::error::CollisionError;
use crate::mesh::{bounding_capsule, read_stl_vertices};
use crate::shapes::Capsule;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use urdf_rs::{Geometry, JointType, Robot};

/// How to read link geometry from a URDF.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GeometryOptions {
    /// ROS package name → its directory, for `package://` mesh names. For example-robot-data
    /// the package `example-robot-data` is the parent of its `robots/` directory.
    pub package_dirs: Vec<(String, PathBuf)>,
    /// Directory for relative mesh names (set to the URDF's directory by
    /// [`RobotGeometry::from_urdf_file`] unless given).
    pub base_dir: Option<PathBuf>,
    /// Capsules (link frame) that replace a link's `<collision>` elements, or give a link
    /// without them its geometry.
    pub overrides: Vec<(String, Vec<Capsule>)>,
    /// When set, only these links take part, and each must have geometry (an error names
    /// the first that has none); when `None`, every link with geometry takes part.
    pub links: Option<Vec<String>>,
}

/// A capsule of one link, in the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkCapsule {
    /// Index of the link (URDF document order).
    pub link: usize,
    /// The capsule in the link frame.
    pub capsule: Capsule,
}

/// The collision geometry of a robot: capsules per link (link frame) and the link tree.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotGeometry {
    robot: String,
    links: Vec<String>,
    /// For each link, its parent link and whether the joint between them moves.
    parents: Vec<Option<(usize, bool)>>,
    capsules: Vec<LinkCapsule>,
    /// For each link, its range in `capsules`.
    ranges: Vec<Range<usize>>,
}

impl RobotGeometry {
    /// Reads the geometry from a URDF file; relative mesh names are resolved against the
    /// file's directory unless [`GeometryOptions::base_dir`] is set. An unreadable file is
    /// [`CollisionError::Io`]; the rest as [`from_urdf_str`](Self::from_urdf_str).
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        options: &GeometryOptions,
    ) -> Result<Self, CollisionError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| CollisionError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let mut options = options.clone();
        if options.base_dir.is_none() {
            options.base_dir = path.parent().map(Path::to_path_buf);
        }
        Self::from_urdf_str(&text, &options)
    }

    /// Reads the geometry from URDF text: text that is not URDF is [`CollisionError::Urdf`],
    /// the rest as [`from_robot`](Self::from_robot).
    pub fn from_urdf_str(text: &str, options: &GeometryOptions) -> Result<Self, CollisionError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| CollisionError::Urdf {
            message: e.to_string(),
        })?;
        Self::from_robot(&robot, options)
    }

    /// Builds the geometry from a parsed [`urdf_rs::Robot`]. Refuses a joint naming an
    /// unknown link, a link with two parents, a loop, an override or listed link that the
    /// URDF lacks, a listed link without geometry, and geometry that cannot be read (an
    /// invalid override or size, a mesh that is not a readable STL): each error names the
    /// link. Allocates (setup time); `O(l d + j + c)` for `l` links of depth at most `d`, `j`
    /// joints and `c` capsules, plus reading the meshes and `O(l)` per listed link.
    pub fn from_robot(robot: &Robot, options: &GeometryOptions) -> Result<Self, CollisionError> {
        let links: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let index: HashMap<&str, usize> = links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.as_str(), i))
            .collect();
        let find = |name: &str, context| {
            index
                .get(name)
                .copied()
                .ok_or_else(|| CollisionError::UnknownLink {
                    link: name.to_owned(),
                    context,
                })
        };
        let parents = link_parents(robot, &find)?;
        let mut overrides: HashMap<usize, &[Capsule]> = HashMap::new();
        for (name, capsules) in &options.overrides {
            for c in capsules {
                Capsule::new(c.a, c.b, c.radius).map_err(|e| CollisionError::Geometry {
                    link: name.clone(),
                    geometry: "override".into(),
                    reason: e.to_string(),
                })?;
            }
            overrides.insert(find(name, "geometry override")?, capsules.as_slice());
        }
        let selected: Option<Vec<usize>> = options
            .links
            .as_ref()
            .map(|names| names.iter().map(|n| find(n, "geometry links")).collect())
            .transpose()?;
        let mut capsules = Vec::new();
        let mut ranges = Vec::with_capacity(links.len());
        for (i, link) in robot.links.iter().enumerate() {
            let start = capsules.len();
            let wanted = selected.as_ref().is_none_or(|s| s.contains(&i));
            if wanted {
                let own = match overrides.get(&i) {
                    Some(c) => c.to_vec(),
                    None => link_capsules(link, options)?,
                };
                if own.is_empty() && selected.is_some() {
                    return Err(CollisionError::NoGeometry {
                        link: link.name.clone(),
                        context: "geometry links",
                    });
                }
                capsules.extend(
                    own.into_iter()
                        .map(|capsule| LinkCapsule { link: i, capsule }),
                );
            }
            ranges.push(start..capsules.len());
        }
        Ok(Self {
            robot: robot.name.clone(),
            links,
            parents,
            capsules,
            ranges,
        })
    }

    /// The robot's name.
    pub fn robot_name(&self) -> &str {
        &self.robot
    }

    /// All link names, in URDF document order (the order of the pose slices).
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// The index of a link; an error names a link the URDF lacks. `O(l)`; only the error
    /// allocates.
    pub fn link_index(&self, name: &str) -> Result<usize, CollisionError> {
        self.links
            .iter()
            .position(|l| l == name)
            .ok_or_else(|| CollisionError::UnknownLink {
                link: name.to_owned(),
                context: "link geometry",
            })
    }

    /// The capsules of a link (link frame); an error names a link that is unknown or has no
    /// geometry. `O(l)`; only the error allocates.
    pub fn capsules_of(&self, name: &str) -> Result<&[LinkCapsule], CollisionError> {
        let i = self.link_index(name)?;
        let c = &self.capsules[self.ranges[i].clone()];
        if c.is_empty() {
            return Err(CollisionError::NoGeometry {
                link: name.to_owned(),
                context: "capsules of a link",
            });
        }
        Ok(c)
    }

    /// Every capsule, grouped by link in document order.
    pub fn capsules(&self) -> &[LinkCapsule] {
        &self.capsules
    }

    /// The parent of link `i` and whether the joint to it moves (`None` for a root).
    ///
    /// # Panics
    ///
    /// If `i` is not a link index.
    pub fn parent(&self, i: usize) -> Option<(usize, bool)> {
        self.parents[i]
    }

    /// The number of moving joints on the tree path between links `i` and `j` (0: the same
    /// rigid body, joined by fixed joints only; `usize::MAX` for links of two separate trees).
    /// Allocates (setup time), `O(d²)` for the tree's depth `d`.
    ///
    /// # Panics
    ///
    /// If `i` or `j` is not a link index.
    pub fn joints_between(&self, i: usize, j: usize) -> usize {
        let up = |mut k: usize| {
            // (link, moving joints from the start link up to it)
            let mut path = vec![(k, 0usize)];
            let mut moving = 0;
            while let Some((p, m)) = self.parents[k] {
                moving += usize::from(m);
                path.push((p, moving));
                k = p;
            }
            path
        };
        let (pi, pj) = (up(i), up(j));
        pi.iter()
            .find_map(|&(l, mi)| pj.iter().find(|&&(m, _)| m == l).map(|&(_, mj)| mi + mj))
            .unwrap_or(usize::MAX)
    }
}

/// Each link's parent and whether the joint moves; refuses unknown links, two parents, loops.
fn link_parents(
    robot: &Robot,
    find: &dyn Fn(&str, &'static str) -> Result<usize, CollisionError>,
) -> Result<Vec<Option<(usize, bool)>>, CollisionError> {
    let mut parents = vec![None; robot.links.len()];
    for j in &robot.joints {
        let p = find(&j.parent.link, "joint parent")?;
        let c = find(&j.child.link, "joint child")?;
        if parents[c].is_some() {
            return Err(CollisionError::Urdf {
                message: format!("link `{}` has two parent joints", j.child.link),
            });
        }
        parents[c] = Some((p, j.joint_type != JointType::Fixed));
    }
    for start in 0..parents.len() {
        let (mut k, mut steps) = (start, 0);
        while let Some((p, _)) = parents[k] {
            (k, steps) = (p, steps + 1);
            if steps > parents.len() {
                return Err(CollisionError::Urdf {
                    message: format!("link `{}` is on a loop of joints", robot.links[start].name),
                });
            }
        }
    }
    Ok(parents)
}

fn origin_pose(link: &str, o: &urdf_rs::Pose) -> Result<Isometry3<f64>, CollisionError> {
    let (xyz, rpy) = (o.xyz.0, o.rpy.0);
    if !xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
        return Err(CollisionError::Geometry {
            link: link.to_owned(),
            geometry: "origin".into(),
            reason: format!("xyz {xyz:?} rpy {rpy:?} must be finite"),
        });
    }
    // URDF rpy: fixed-axis roll, pitch, yaw: R = Rz(y) Ry(p) Rx(r), as nalgebra's.
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// The capsules of a link's `<collision>` elements, in the link frame.
fn link_capsules(
    link: &urdf_rs::Link,
    options: &GeometryOptions,
) -> Result<Vec<Capsule>, CollisionError> {
    link.collision
        .iter()
        .map(|c| {
            let pose = origin_pose(&link.name, &c.origin)?;
            let local = geometry_capsule(&link.name, &c.geometry, options)?;
            Ok(local.transformed(&pose))
        })
        .collect()
}

/// One geometry as a capsule in its `<collision>` frame.
fn geometry_capsule(
    link: &str,
    geometry: &Geometry,
    options: &GeometryOptions,
) -> Result<Capsule, CollisionError> {
    let bad = |geometry: &str, reason: String| CollisionError::Geometry {
        link: link.to_owned(),
        geometry: geometry.to_owned(),
        reason,
    };
    let positive = |name: &str, what: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(bad(
                name,
                format!("{what} {v} must be finite and non-negative"),
            ))
        }
    };
    let along_z = |half: f64, radius: f64| Capsule {
        a: Point3::new(0.0, 0.0, -half),
        b: Point3::new(0.0, 0.0, half),
        radius,
    };
    match geometry {
        Geometry::Sphere { radius } => {
            let r = positive("sphere", "radius", *radius)?;
            Ok(Capsule {
                a: Point3::origin(),
                b: Point3::origin(),
                radius: r,
            })
        }
        Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
            let name = if matches!(geometry, Geometry::Cylinder { .. }) {
                "cylinder"
            } else {
                "capsule"
            };
            let r = positive(name, "radius", *radius)?;
            let l = positive(name, "length", *length)?;
            Ok(along_z(0.5 * l, r))
        }
        Geometry::Box { size } => {
            for &s in size.0.iter() {
                positive("box", "size", s)?;
            }
            Ok(box_capsule(&Vector3::from(size.0)))
        }
        Geometry::Mesh { filename, scale } => {
            mesh_capsule(link, filename, scale.map(|s| s.0), options)
        }
    }
}

/// The capsule along a box's longest edge that holds its corners.
pub(crate) fn box_capsule(size: &Vector3<f64>) -> Capsule {
    let k = size.imax();
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let radius = 0.5 * (size[i] * size[i] + size[j] * size[j]).sqrt();
    let mut a = Point3::origin();
    let mut b = Point3::origin();
    a[k] = -0.5 * size[k];
    b[k] = 0.5 * size[k];
    Capsule { a, b, radius }
}

fn mesh_capsule(
    link: &str,
    filename: &str,
    scale: Option<[f64; 3]>,
    options: &GeometryOptions,
) -> Result<Capsule, CollisionError> {
    let bad = |reason: String| CollisionError::Geometry {
        link: link.to_owned(),
        geometry: format!("mesh `{filename}`"),
        reason,
    };
    if !filename.to_ascii_lowercase().ends_with(".stl") {
        return Err(bad(
            "only STL meshes are read; give this link an override capsule".into(),
        ));
    }
    let path = resolve_mesh(filename, options).map_err(bad)?;
    let scale = Vector3::from(scale.unwrap_or([1.0; 3]));
    if !scale.iter().all(|s| s.is_finite()) {
        return Err(bad(format!("scale {scale:?} must be finite")));
    }
    let points: Vec<Point3<f64>> = read_stl_vertices(&path)
        .map_err(|e| bad(e.to_string()))?
        .into_iter()
        .map(|p| Point3::from(p.coords.component_mul(&scale)))
        .collect();
    bounding_capsule(&points).ok_or_else(|| bad("the mesh has no (finite) vertices".into()))
}

fn resolve_mesh(filename: &str, options: &GeometryOptions) -> Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        return options
            .package_dirs
            .iter()
            .find(|(name, _)| name == package)
            .map(|(_, dir)| dir.join(inner))
            .ok_or_else(|| {
                format!("package `{package}` is not in the geometry options' package_dirs")
            });
    }
    if let Some(path) = filename.strip_prefix("file://") {
        return Ok(PathBuf::from(path));
    }
    let path = Path::new(filename);
    Ok(match &options.base_dir {
        Some(dir) if path.is_relative() => dir.join(path),
        _ => path.to_path_buf(),
    })
}
