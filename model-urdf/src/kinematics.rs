//! Forward kinematics of any link frame: its placement, geometric Jacobian, velocity,
//! classical acceleration (`J̇ q̇`) and the derivative of its velocity with respect to `q` —
//! what task-space outputs and Cartesian rows need to be linearised. Allocation-free in a
//! [`KinematicsWorkspace`] made once.
//!
//! Every URDF link is a frame, the links that fixed joints, locked joints and a `tip_link`
//! fold into a body included ([`Chain::frames`](crate::Chain::frames)); mimic bodies move
//! with their leader (`q_b = k q_leader + offset`), so their Jacobian columns land on the
//! leader's column times `k`.
//!
//! Use: look a frame up once ([`RigidBodyModel::frame_id`]), then per cycle call
//! [`RigidBodyModel::forward_kinematics`] (positions only) or
//! [`RigidBodyModel::forward_kinematics_with_rates`] (also velocities and accelerations) and
//! query as many frames as needed from the same workspace.
//!
//! Every query refuses, without allocating, a workspace sized for another model
//! ([`DynamicsError::Dimension`]), a [`FrameId`] out of the model's range
//! ([`DynamicsError::InvalidFrame`]) and a workspace whose last forward-kinematics call was
//! refused, or did not compute the rates the query needs ([`DynamicsError::NotComputed`]).
//!
//! ## Conventions
//!
//! * The world is the root link's frame. A [`FramePlacement`] is Pinocchio's `oMf`: the
//!   frame's axes in world coordinates (`rotation`) and its origin in the world
//!   (`position`).
//! * Jacobians and motions are **linear first**, `[v; ω]` (Pinocchio's order; the spatial
//!   algebra inside is Featherstone's `[ω; v]`). The linear part is the velocity of the point
//!   at the frame origin. [`ReferenceFrame::LocalWorldAligned`] expresses both parts in world
//!   axes (what task-space MPC wants: `ṗ = J_v q̇` with `p` the origin in the world),
//!   [`ReferenceFrame::Local`] in the frame's own axes (one extra rotation).
//!
//! ## The math
//!
//! With `Tᵢ` the transform from the world to body `i` and `Sᵢ` its joint's motion subspace,
//! the world-coordinate subspace is `Sᵢ⁰ = Tᵢ⁻¹ Sᵢ` (a motion at the world origin); a frame on
//! body `f` at world point `p` gets, for each body `i` from `f` to the root, the column
//! `k [vᵢ⁰ + ωᵢ⁰ × p; ωᵢ⁰]` (`Sᵢ⁰ = [ωᵢ⁰; vᵢ⁰]`) added to its leader's column.
//!
//! The velocities and accelerations are the RNEA's forward pass without gravity (the same
//! body step as the dynamics); with `q̈ = 0` the frame's classical acceleration
//! `[a_O + ω × v_O; α]` (`a_O`, `v_O` the spatial acceleration's and velocity's linear parts at
//! the frame origin) is exactly `J̇ q̇`.
//!
//! The velocity derivative uses `∂Sⱼ⁰/∂qᵢ = Sᵢ⁰ × Sⱼ⁰` for `i` an ancestor of `j`, so the
//! body's spatial velocity `V⁰ = Σⱼ Sⱼ⁰ q̇ⱼ` has `∂V⁰/∂qᵢ = Sᵢ⁰ × (V⁰ − Vᵢ⁰)`, and the point's
//! velocity `ṗ = v⁰ + ω⁰ × p` adds `ω⁰ × ∂p/∂qᵢ`: `O(n)` per frame, no finite differences.
//!
//! ```
//! use model_urdf::{ReferenceFrame, RigidBodyModel};
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let model = RigidBodyModel::from_urdf_str(urdf).unwrap();
//! let tool = model.frame_id("tool_link").unwrap();
//! let mut ws = model.kinematics_workspace();
//! model.forward_kinematics(&mut ws, &[0.0, 0.0]).unwrap();
//! let pose = model.frame_placement(&ws, tool).unwrap();
//! let mut jac = nalgebra::DMatrix::zeros(6, 2);
//! model.frame_jacobian(&ws, tool, ReferenceFrame::LocalWorldAligned, &mut jac).unwrap();
//! assert!(pose.position.z > 1.0); // the RRBot stands upright at q = 0
//! assert!(jac.fixed_view::<3, 2>(0, 0).norm() > 0.0);
//! assert!(model.frame_id("tool").unwrap_err().to_string().contains("tool_link"));
//! ```

use crate::dynamics::{check_arg, RigidBodyModel};
use crate::error::{DynamicsError, UrdfError};
use crate::spatial::{bottom, cross_motion, top, SpatialVector, Transform};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// A link frame of one [`RigidBodyModel`], from [`RigidBodyModel::frame_id`]. Cheap to copy;
/// valid only with the model that made it (others answer [`DynamicsError::InvalidFrame`]
/// when it is out of their range).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(usize);

impl FrameId {
    /// The frame's index in the model's frame list ([`RigidBodyModel::frame_names`]).
    pub fn index(self) -> usize {
        self.0
    }
}

/// The axes Jacobian rows and motions are expressed in (the linear part is always the
/// velocity of the frame origin).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceFrame {
    /// World axes (Pinocchio's `LOCAL_WORLD_ALIGNED`): `ṗ = J_v q̇` for the frame origin `p` in
    /// the world, `ω` in the world.
    #[default]
    LocalWorldAligned,
    /// The frame's own axes (Pinocchio's `LOCAL`).
    Local,
}

/// Where a frame is: Pinocchio's `oMf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePlacement {
    /// The frame's axes in world coordinates (`x_world = rotation · x_frame + position`).
    pub rotation: Matrix3<f64>,
    /// The frame origin in the world (m).
    pub position: Vector3<f64>,
}

/// A frame's velocity or acceleration, split into its linear part (of the frame origin) and
/// its angular part, in the axes of the [`ReferenceFrame`] asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    /// Linear velocity (m/s) or acceleration (m/s²) of the frame origin.
    pub linear: Vector3<f64>,
    /// Angular velocity (rad/s) or acceleration (rad/s²).
    pub angular: Vector3<f64>,
}

/// What the last forward-kinematics call left in a workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Filled {
    Nothing,
    Positions,
    Rates,
}

/// Scratch storage for one model's kinematics, from [`RigidBodyModel::kinematics_workspace`]
/// (allocates once); the queries read what the last forward-kinematics call left in it.
#[derive(Debug, Clone)]
pub struct KinematicsWorkspace {
    dof: usize,
    qb: Vec<f64>,
    qdb: Vec<f64>,
    qddb: Vec<f64>,
    /// Parent-to-body transforms.
    x: Vec<Transform>,
    /// World-to-body transforms.
    world: Vec<Transform>,
    /// Body velocities and accelerations (no gravity), in body coordinates.
    v: Vec<SpatialVector>,
    a: Vec<SpatialVector>,
    filled: Filled,
}

impl KinematicsWorkspace {
    /// Forgets the last forward-kinematics call: queries answer
    /// [`DynamicsError::NotComputed`] until the next one (for a caller whose own checks
    /// refused a state, so that nothing reads the previous one as current).
    pub fn clear(&mut self) {
        self.filled = Filled::Nothing;
    }
}

impl RigidBodyModel {
    /// The frame of the URDF link called `link`, or [`UrdfError::UnknownFrame`] listing the
    /// nearest link names (those containing it or contained in it first, then by edit
    /// distance). `O(l)` in the links, no allocation on success; the error allocates and
    /// ranks every link name (setup time).
    pub fn frame_id(&self, link: &str) -> Result<FrameId, UrdfError> {
        if let Some(i) = self.frames().iter().position(|f| f.link == link) {
            return Ok(FrameId(i));
        }
        // Names that contain the one asked for (or are contained in it) first, then by edit
        // distance: `tool` should suggest `tool_link` before `world`.
        let mut ranked: Vec<(bool, usize, &str)> = self
            .frames()
            .iter()
            .map(|f| {
                let name = f.link.as_str();
                let related = name.contains(link) || link.contains(name);
                (!related, edit_distance(link, name), name)
            })
            .collect();
        ranked.sort_by_key(|&(unrelated, d, _)| (unrelated, d));
        Err(UrdfError::UnknownFrame {
            frame: link.to_owned(),
            robot: self.chain().robot_name.clone(),
            nearby: ranked.iter().take(5).map(|(.., n)| n.to_string()).collect(),
        })
    }

    /// The link names that are frames, in URDF order (a [`FrameId`]'s index is its place here).
    /// No allocation.
    pub fn frame_names(&self) -> impl Iterator<Item = &str> {
        self.frames().iter().map(|f| f.link.as_str())
    }

    /// A workspace for this model's kinematics. Allocates (`O(b)`); do it once, at setup.
    pub fn kinematics_workspace(&self) -> KinematicsWorkspace {
        let nb = self.body_count();
        let z = SpatialVector::zeros();
        KinematicsWorkspace {
            dof: self.dof(),
            qb: vec![0.0; nb],
            qdb: vec![0.0; nb],
            qddb: vec![0.0; nb],
            x: vec![Transform::identity(); nb],
            world: vec![Transform::identity(); nb],
            v: vec![z; nb],
            a: vec![z; nb],
            filled: Filled::Nothing,
        }
    }

    /// Places every body at configuration `q` (one entry per independent joint): enough for
    /// [`frame_placement`](Self::frame_placement) and [`frame_jacobian`](Self::frame_jacobian).
    /// `O(b)`, allocates nothing; refuses a wrong length or a non-finite entry
    /// ([`DynamicsError::Dimension`], [`DynamicsError::NonFinite`], naming `q`) and a workspace
    /// sized for another model, and then leaves the workspace empty (queries answer
    /// [`DynamicsError::NotComputed`]).
    pub fn forward_kinematics(
        &self,
        ws: &mut KinematicsWorkspace,
        q: &[f64],
    ) -> Result<(), DynamicsError> {
        // A refused call leaves nothing to read: no query answers from an older state.
        ws.filled = Filled::Nothing;
        self.check_kinematics_workspace(ws)?;
        check_arg("q", q, self.dof())?;
        self.tree_transforms(q, &mut ws.qb, &mut ws.x);
        for i in 0..self.body_count() {
            ws.world[i] = match self.parent(i) {
                Some(p) => ws.world[p].then(&ws.x[i]),
                None => ws.x[i],
            };
        }
        ws.filled = Filled::Positions;
        Ok(())
    }

    /// [`forward_kinematics`](Self::forward_kinematics) plus the body velocities at `qd` and
    /// accelerations at `qdd` (`None`: zero, so that the classical acceleration is `J̇ q̇`),
    /// for [`frame_velocity`](Self::frame_velocity),
    /// [`frame_classical_acceleration`](Self::frame_classical_acceleration) and
    /// [`frame_velocity_derivative`](Self::frame_velocity_derivative). `O(b)`, allocates
    /// nothing; refuses as `forward_kinematics` does, and a `qd` or `qdd` of the wrong length
    /// or not finite, leaving the workspace empty.
    pub fn forward_kinematics_with_rates(
        &self,
        ws: &mut KinematicsWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: Option<&[f64]>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        ws.filled = Filled::Nothing;
        check_arg("qd", qd, n)?;
        if let Some(qdd) = qdd {
            check_arg("qdd", qdd, n)?;
        }
        self.forward_kinematics(ws, q)?;
        self.tree_rates(Some(qd), &mut ws.qdb);
        self.tree_rates(qdd, &mut ws.qddb);
        let zero = SpatialVector::zeros();
        for i in 0..self.body_count() {
            let (vp, ap) = match self.parent(i) {
                Some(p) => (ws.v[p], ws.a[p]),
                None => (zero, zero),
            };
            (ws.v[i], ws.a[i]) = self.body_motion(i, &ws.x[i], (&vp, &ap), (ws.qdb[i], ws.qddb[i]));
        }
        ws.filled = Filled::Rates;
        Ok(())
    }

    /// Where `frame` is, at the configuration of the last forward-kinematics call. `O(1)`, no
    /// allocation; refuses as every query does ([module docs](self)).
    pub fn frame_placement(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
    ) -> Result<FramePlacement, DynamicsError> {
        let t = self.frame_transform(ws, frame, "frame_placement")?;
        Ok(FramePlacement {
            rotation: t.rot.transpose(),
            position: t.pos,
        })
    }

    /// The geometric Jacobian of `frame` into `out` (`6 × n`, rows `[v; ω]` in the axes of
    /// `reference`; columns of joints that do not move the frame are zero). `O(n + d)`,
    /// allocates nothing; refuses an `out` of another shape ([`DynamicsError::Dimension`]) and
    /// as every query does ([module docs](self)).
    pub fn frame_jacobian(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        reference: ReferenceFrame,
        out: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let t = self.frame_transform(ws, frame, "frame_jacobian")?;
        check_six_by(out, self.dof())?;
        out.fill(0.0);
        let p = t.pos;
        self.for_each_ancestor(frame, |i| {
            let (c, k) = self.coupling(i);
            let s0 = ws.world[i].inv_motion(self.subspace(i));
            let w = top(&s0);
            let (lin, ang) = express(&t, reference, (bottom(&s0) + w.cross(&p)) * k, w * k);
            add_column(out, c, &lin, &ang);
        });
        Ok(())
    }

    /// The velocity of `frame` (its origin's linear velocity and its angular velocity, in the
    /// axes of `reference`), `J q̇`. Needs
    /// [`forward_kinematics_with_rates`](Self::forward_kinematics_with_rates) (else
    /// [`DynamicsError::NotComputed`]). `O(1)`, no allocation.
    pub fn frame_velocity(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        reference: ReferenceFrame,
    ) -> Result<FrameMotion, DynamicsError> {
        let (t, v, _) = self.frame_rates(ws, frame, "frame_velocity")?;
        let (linear, angular) = express_local(&t, reference, bottom(&v), top(&v));
        Ok(FrameMotion { linear, angular })
    }

    /// The classical acceleration of `frame`: its origin's linear acceleration and its angular
    /// acceleration, in the axes of `reference`; `J q̈ + J̇ q̇`, so `J̇ q̇` when the last
    /// [`forward_kinematics_with_rates`](Self::forward_kinematics_with_rates) had `qdd = None`.
    /// Needs that call (else [`DynamicsError::NotComputed`]). `O(1)`, no allocation.
    pub fn frame_classical_acceleration(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        reference: ReferenceFrame,
    ) -> Result<FrameMotion, DynamicsError> {
        let (t, v, a) = self.frame_rates(ws, frame, "frame_classical_acceleration")?;
        let linear = bottom(&a) + top(&v).cross(&bottom(&v));
        let (linear, angular) = express_local(&t, reference, linear, top(&a));
        Ok(FrameMotion { linear, angular })
    }

    /// `∂(J(q) q̇)/∂q` of `frame` in world axes into `out` (`6 × n`, rows `[∂ṗ/∂q; ∂ω/∂q]`):
    /// with `J` ([`ReferenceFrame::LocalWorldAligned`]) it linearises the frame's velocity
    /// `[ṗ; ω] = J(q) q̇` in both `q` and `q̇`. Needs
    /// [`forward_kinematics_with_rates`](Self::forward_kinematics_with_rates) (else
    /// [`DynamicsError::NotComputed`]); refuses an `out` of another shape. `O(n + d)`,
    /// allocates nothing.
    pub fn frame_velocity_derivative(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        out: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let (t, _, _) = self.frame_rates(ws, frame, "frame_velocity_derivative")?;
        check_six_by(out, self.dof())?;
        out.fill(0.0);
        let Some(body) = self.frames()[frame.0].body else {
            return Ok(()); // on the root body: never moves
        };
        let p = t.pos;
        let vf = ws.world[body].inv_motion(&ws.v[body]);
        let wf = top(&vf);
        self.for_each_ancestor(frame, |i| {
            let (c, k) = self.coupling(i);
            let s0 = ws.world[i].inv_motion(self.subspace(i)) * k;
            let vi = ws.world[i].inv_motion(&ws.v[i]);
            let d = cross_motion(&s0, &(vf - vi));
            let dp = bottom(&s0) + top(&s0).cross(&p);
            let lin = bottom(&d) + top(&d).cross(&p) + wf.cross(&dp);
            add_column(out, c, &lin, &top(&d));
        });
        Ok(())
    }

    fn check_kinematics_workspace(&self, ws: &KinematicsWorkspace) -> Result<(), DynamicsError> {
        if ws.dof != self.dof() || ws.qb.len() != self.body_count() {
            return Err(DynamicsError::Dimension {
                argument: "kinematics workspace",
                expected: self.dof(),
                got: ws.dof,
            });
        }
        Ok(())
    }

    /// The world-to-frame transform, after the checks every query makes.
    fn frame_transform(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        quantity: &'static str,
    ) -> Result<Transform, DynamicsError> {
        self.check_kinematics_workspace(ws)?;
        let count = self.frames().len();
        let f = self
            .frames()
            .get(frame.0)
            .ok_or(DynamicsError::InvalidFrame {
                index: frame.0,
                count,
            })?;
        if ws.filled == Filled::Nothing {
            return Err(DynamicsError::NotComputed {
                quantity,
                missing: "forward_kinematics",
            });
        }
        Ok(match f.body {
            Some(b) => ws.world[b].then(&f.offset),
            None => f.offset,
        })
    }

    /// The world-to-frame transform and the frame's spatial velocity and acceleration in its
    /// own coordinates (zero on the root body).
    fn frame_rates(
        &self,
        ws: &KinematicsWorkspace,
        frame: FrameId,
        quantity: &'static str,
    ) -> Result<(Transform, SpatialVector, SpatialVector), DynamicsError> {
        let t = self.frame_transform(ws, frame, quantity)?;
        if ws.filled != Filled::Rates {
            return Err(DynamicsError::NotComputed {
                quantity,
                missing: "forward_kinematics_with_rates",
            });
        }
        let f = &self.frames()[frame.0];
        Ok(match f.body {
            Some(b) => (t, f.offset.motion(&ws.v[b]), f.offset.motion(&ws.a[b])),
            None => (t, SpatialVector::zeros(), SpatialVector::zeros()),
        })
    }

    /// Calls `visit` with every body from the frame's own to the root (none for the root body).
    fn for_each_ancestor(&self, frame: FrameId, mut visit: impl FnMut(usize)) {
        let mut body = self.frames()[frame.0].body;
        while let Some(i) = body {
            visit(i);
            body = self.parent(i);
        }
    }
}

/// World-axes vectors re-expressed in the axes of `reference` (`t`: world to frame).
fn express(
    t: &Transform,
    reference: ReferenceFrame,
    linear: Vector3<f64>,
    angular: Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match reference {
        ReferenceFrame::LocalWorldAligned => (linear, angular),
        ReferenceFrame::Local => (t.rot * linear, t.rot * angular),
    }
}

/// Frame-axes vectors re-expressed in the axes of `reference` (`t`: world to frame).
fn express_local(
    t: &Transform,
    reference: ReferenceFrame,
    linear: Vector3<f64>,
    angular: Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match reference {
        ReferenceFrame::LocalWorldAligned => (t.rot.tr_mul(&linear), t.rot.tr_mul(&angular)),
        ReferenceFrame::Local => (linear, angular),
    }
}

fn add_column(out: &mut DMatrix<f64>, c: usize, linear: &Vector3<f64>, angular: &Vector3<f64>) {
    for r in 0..3 {
        out[(r, c)] += linear[r];
        out[(r + 3, c)] += angular[r];
    }
}

fn check_six_by(out: &DMatrix<f64>, n: usize) -> Result<(), DynamicsError> {
    if out.nrows() != 6 || out.ncols() != n {
        return Err(DynamicsError::Dimension {
            argument: "out (6 x n)",
            expected: n,
            got: if out.nrows() != 6 {
                out.nrows()
            } else {
                out.ncols()
            },
        });
    }
    Ok(())
}

/// Levenshtein distance over characters (setup-time error messages only).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitute = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitute.min(row[j] + 1).min(diagonal + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("tool0", "tool0"), 0);
        assert_eq!(edit_distance("tool", "tool0"), 1);
        assert_eq!(edit_distance("link_3", "link3"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
