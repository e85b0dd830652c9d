//! # mpc-collision
//!
//! Collision geometry for task-space MPC: what a constraint row `d + ∇d·(x − x̄) ≥ d_safe`
//! needs from geometry. Links are capsules (segments swept by a ball) read from a URDF's
//! `<collision>` elements; obstacles are spheres, boxes and half-spaces, standing still or
//! moving with a constant velocity. For a capsule against each of those and against another
//! capsule (self-collision) the crate computes the exact signed distance (negative when they
//! overlap), the witness points, the unit normal and the gradient with respect to the
//! capsule's end points, so a caller with a point Jacobian forms `∇_q d = nᵀ J_p(q)`. It
//! selects the self-collision pairs the structure allows and, per stage, at most `M` closest
//! pairs within an activation distance into a preallocated buffer.
//!
//! The geometry knows no kinematics: link poses (one [`Isometry3`](nalgebra::Isometry3) per
//! URDF link, document order) are its inputs. [`CollisionLinearizer`] ties it to a
//! `model-urdf` model and turns the closest pairs at a configuration into linearised
//! constraint rows, and [`CollisionStageTerms`] writes them for every stage of the MPC
//! problem each cycle (see [`provider`]).
//!
//! ```
//! use mpc_collision::{
//!     ClosestPairs, CollisionScene, GeometryOptions, Obstacle, ObstacleShape, PairRules,
//!     RobotGeometry, Sphere,
//! };
//! use nalgebra::{Isometry3, Point3, Vector3};
//!
//! let urdf = r#"<robot name="two_links">
//!   <link name="base"><collision>
//!     <geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
//!   <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
//!     <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
//!     <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
//!   <link name="arm"><collision><origin xyz="0 0 0.25"/>
//!     <geometry><cylinder radius="0.04" length="0.5"/></geometry></collision></link>
//! </robot>"#;
//! let geometry = RobotGeometry::from_urdf_str(urdf, &GeometryOptions::default()).unwrap();
//! let ball = Sphere::new(Point3::new(0.3, 0.0, 0.4), 0.05).unwrap();
//! let obstacle = Obstacle::new("ball", ObstacleShape::Sphere(ball)).unwrap()
//!     .with_velocity(Vector3::new(-0.1, 0.0, 0.0)).unwrap();
//! let mut scene = CollisionScene::new(geometry, &PairRules::default(), vec![obstacle]).unwrap();
//!
//! // Link poses from forward kinematics (here: the arm upright above the base).
//! let poses = [Isometry3::identity(), Isometry3::translation(0.0, 0.0, 0.1)];
//! scene.check_start(&poses).unwrap();
//! let mut rows = ClosestPairs::with_capacity(4); // allocated once
//! scene.closest_pairs(&poses, 0.0, 0.5, &mut rows).unwrap(); // per stage, no allocation
//! let closest = &rows.as_slice()[0].contact;
//! // The arm's axis is x = 0, the ball's surface at x = 0.25: 0.25 − 0.04 apart.
//! assert!((closest.distance - 0.21).abs() < 1e-12);
//! assert!((closest.normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
//! let (grad_a, grad_b) = closest.gradient_wrt_ends(); // ∂d/∂a, ∂d/∂b
//! assert!((grad_a + grad_b - closest.normal).norm() < 1e-12);
//! ```
//!
//! ## Modules
//!
//! * [`shapes`] — the primitives, checked when made;
//! * [`distance`] — the signed distances with witnesses, normals and gradients;
//! * [`obstacle`] — named obstacles, optionally moving;
//! * [`mesh`] — bounding capsules of point sets, the STL reader;
//! * [`urdf`] — link capsules from `<collision>`, the link tree;
//! * [`pairs`] — the self-collision pair rules;
//! * [`scene`] — the scene, the per-stage closest pairs, the start check;
//! * [`rows`] — the scene tied to a kinematic model: the closest pairs at a configuration
//!   linearised into rows `∇_q d · q ≥ d_safe − d + ∇_q d · q̄` ([`CollisionLinearizer`]);
//! * [`provider`] — those rows for every stage along the plan, each cycle: a
//!   `StageTerms` provider for the controller ([`CollisionStageTerms`]).
//!
//! The math (the distances, the penetration depth, the gradients and why they are exact) is
//! written out in the workspace's `docs/collision.md`.
//!
//! ## Dependencies
//!
//! * `nalgebra` — points, rotations and rigid poses on the stack;
//! * `thiserror` — the typed errors naming the link, obstacle or field;
//! * `urdf-rs` — reads the URDF's links, joints and `<collision>` elements;
//! * `stl_io` — reads the STL meshes (binary and ASCII) of `<collision>` elements for their
//!   bounding capsules;
//! * `model-urdf` — the forward kinematics and link Jacobians the rows are chained through
//!   ([`rows`] only; the geometry takes poses);
//! * `mpc-traits` — the general rows, soft rows and the `StageTerms` trait the provider
//!   writes and implements.
#![warn(missing_docs)]

pub mod distance;
pub mod error;
pub mod mesh;
pub mod obstacle;
pub mod pairs;
pub mod provider;
pub mod rows;
pub mod scene;
pub mod shapes;
pub mod urdf;

pub use distance::{capsule_box, capsule_capsule, capsule_half_space, capsule_sphere, Contact};
pub use error::{CollisionError, StageError};
pub use obstacle::{Obstacle, ObstacleShape};
pub use pairs::PairRules;
pub use provider::CollisionStageTerms;
pub use rows::{
    CollisionLinearizer, LinearizedPairs, RowSettings, RowTemplate, Softness, INACTIVE_LOWER,
};
pub use scene::{ClosestPairs, CollisionScene, PairId, Proximity};
pub use shapes::{Capsule, HalfSpace, OrientedBox, Sphere};
pub use urdf::{GeometryOptions, LinkCapsule, RobotGeometry};
