//! Rigid-body dynamics of a serial chain: RNEA (inverse dynamics), CRBA (mass matrix),
//! forward dynamics by Cholesky, energies. Everything works in a preallocated
//! [`DynamicsWorkspace`] and allocates nothing.
//!
//! The joint-space equation of motion is
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + g(q) + D q̇ + τ_c(q̇) = τ
//! ```
//!
//! with `D = diag(damping)` from the URDF `<dynamics>` and `τ_c` the optional smoothed Coulomb
//! friction ([`CoulombFriction`]).
//!
//! **RNEA** (recursive Newton–Euler), with `Xᵢ` the transform from body `i−1` to body `i`,
//! `Sᵢ` the joint's motion subspace (`[axis; 0]` revolute, `[0; axis]` prismatic) and the
//! gravity folded into the base acceleration `a₀ = [0; −g]`:
//!
//! ```text
//! vᵢ = Xᵢ vᵢ₋₁ + Sᵢ q̇ᵢ
//! aᵢ = Xᵢ aᵢ₋₁ + Sᵢ q̈ᵢ + vᵢ × Sᵢ q̇ᵢ
//! fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ                  (forward, root to tip)
//! τᵢ = Sᵢᵀ fᵢ ,  fᵢ₋₁ += Xᵢᵀ fᵢ              (backward, tip to root)
//! ```
//!
//! **CRBA** (composite rigid body): `Iᶜᵢ = Iᵢ + Xᵢ₊₁ᵀ Iᶜᵢ₊₁ Xᵢ₊₁` from the tip, then
//! `Mᵢᵢ = Sᵢᵀ Iᶜᵢ Sᵢ` and, walking `F = Iᶜᵢ Sᵢ` towards the root with `F ← Xⱼᵀ F`,
//! `Mᵢⱼ = Mⱼᵢ = Sⱼᵀ F` for `j < i`.
//!
//! **Forward dynamics**: `q̈ = M⁻¹ (τ − h)`, `h = RNEA(q, q̇, 0)` (Coriolis, gravity, damping,
//! friction), with `M = L Lᵀ` factored in place.
//!
//! **Trees and mimic joints**: the recursions run over every moving body of the
//! [tree](crate::chain::TreeNode), with `i−1` read as "the parent of `i`". A body moved by a
//! mimic joint has the tree coordinate `q_b = k q_c + o` of its leader `c`, so with
//! `G = ∂q_tree/∂q` (one entry `k` per row) the independent-coordinate dynamics are
//! `M = Gᵀ M_tree G`, `h = Gᵀ h_tree(q_tree, G q̇)`, `D = Gᵀ D_tree G`: each tree torque is
//! added to its leader's row times `k`, each `M_tree` entry to its leaders' entry times
//! `k_i k_j`. For a serial chain without mimics `G = I` and nothing changes.
//!
//! **Contract of the evaluations**: each checks its arguments before any work and refuses,
//! without allocating, a workspace sized for another model or a slice or matrix of the
//! wrong length ([`DynamicsError::Dimension`]) and a non-finite input
//! ([`DynamicsError::NonFinite`]), each naming the argument; those that factor `M(q)` also
//! refuse a mass matrix that is not positive definite
//! ([`DynamicsError::MassMatrixNotPositiveDefinite`]). None panics on a model read from a
//! URDF. Costs (sizes as in the [crate docs](crate)): RNEA `O(b)`, CRBA
//! `O(b d)` (`O(b²)` for a serial chain), Cholesky factorisation `O(n³)`.

use crate::chain::{Chain, JointKind, LinkFrame, TreeJoint};
use crate::cholesky;
use crate::error::{DynamicsError, UrdfError};
use crate::spatial::{
    cross_force, cross_motion, prismatic_transform, revolute_transform, stack, InertiaParts,
    SpatialVector, Transform,
};
use nalgebra::{DMatrix, Matrix6, Vector3};

/// Standard gravity, m/s², pointing along −z of the root link.
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// How the URDF's Coulomb `friction` enters the dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum CoulombFriction {
    /// Not modelled (the default: dry friction is discontinuous at rest and has no useful
    /// linearisation there).
    #[default]
    Ignored,
    /// `τ_c = friction · tanh(q̇ / velocity_scale)`: a smooth stand-in for `friction · sign(q̇)`.
    Smooth {
        /// Speed (rad/s or m/s) over which the friction torque builds up; must be positive.
        velocity_scale: f64,
    },
}

/// The rigid-body model of a serial chain: the [`Chain`] plus gravity and friction options.
///
/// Build once (allocates), then evaluate with a [`DynamicsWorkspace`] from
/// [`workspace`](Self::workspace) (never allocates).
#[derive(Debug, Clone)]
pub struct RigidBodyModel {
    chain: Chain,
    gravity: Vector3<f64>,
    coulomb: CoulombFriction,
    /// Spatial inertia of each body about its frame origin.
    inertia: Vec<Matrix6<f64>>,
    /// The same by its parts (the tangent passes' inertia products).
    inertia_parts: Vec<InertiaParts>,
    /// Motion subspace of each joint in its child frame.
    subspace: Vec<SpatialVector>,
    /// How each body of the tree hangs and moves.
    bodies: Vec<TreeBody>,
    /// Every link frame, on the body it is fixed to (forward kinematics).
    frames: Vec<LinkFrame>,
}

/// One moving body of the tree, flattened for the recursions.
#[derive(Debug, Clone)]
struct TreeBody {
    parent: Option<usize>,
    /// The independent coordinate it follows, `q_b = k q[coord] + offset`.
    coord: usize,
    k: f64,
    offset: f64,
    kind: JointKind,
    axis: nalgebra::Unit<Vector3<f64>>,
    origin: Transform,
    damping: f64,
    friction: f64,
    /// Mass and centre of mass, for the potential energy.
    mass: f64,
    com: Vector3<f64>,
}

/// Preallocated scratch storage for one [`RigidBodyModel`]'s computations.
#[derive(Debug, Clone)]
pub struct DynamicsWorkspace {
    pub(crate) x: Vec<Transform>,
    pub(crate) v: Vec<SpatialVector>,
    pub(crate) a: Vec<SpatialVector>,
    pub(crate) f: Vec<SpatialVector>,
    /// Momenta `Iᵢ vᵢ` of the last RNEA (the tangent passes reuse them).
    pub(crate) h: Vec<SpatialVector>,
    pub(crate) composite: Vec<Matrix6<f64>>,
    pub(crate) dv: Vec<SpatialVector>,
    pub(crate) da: Vec<SpatialVector>,
    pub(crate) df: Vec<SpatialVector>,
    /// Mass matrix, or its Cholesky factor after a forward-dynamics call.
    pub(crate) mass: DMatrix<f64>,
    pub(crate) rhs: Vec<f64>,
    /// Tree coordinates: positions, velocities, accelerations of every body's joint.
    pub(crate) qb: Vec<f64>,
    pub(crate) qdb: Vec<f64>,
    pub(crate) qddb: Vec<f64>,
}

impl DynamicsWorkspace {
    /// The number of joints this workspace is sized for.
    pub fn dof(&self) -> usize {
        self.rhs.len()
    }
}

/// Checks a joint-space argument's length and finiteness.
pub(crate) fn check_arg(argument: &'static str, s: &[f64], n: usize) -> Result<(), DynamicsError> {
    if s.len() != n {
        return Err(DynamicsError::Dimension {
            argument,
            expected: n,
            got: s.len(),
        });
    }
    match s.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DynamicsError::NonFinite {
            argument,
            index,
            value: s[index],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_out(argument: &'static str, s: &[f64], n: usize) -> Result<(), DynamicsError> {
    if s.len() != n {
        return Err(DynamicsError::Dimension {
            argument,
            expected: n,
            got: s.len(),
        });
    }
    Ok(())
}

pub(crate) fn check_square(
    argument: &'static str,
    m: &DMatrix<f64>,
    n: usize,
) -> Result<(), DynamicsError> {
    if m.nrows() != n || m.ncols() != n {
        return Err(DynamicsError::Dimension {
            argument,
            expected: n,
            got: if m.nrows() != n { m.nrows() } else { m.ncols() },
        });
    }
    Ok(())
}

impl RigidBodyModel {
    /// Builds the model with standard gravity `(0, 0, −9.81)` and Coulomb friction ignored.
    /// Allocates (setup time), `O(b + l)` for `l` links.
    ///
    /// # Panics
    ///
    /// A hand-built [`Chain`] must be consistent: `tree` and `mimics` indices in range,
    /// parents before children, every mimic `leader < n`. Otherwise `new` or the evaluations
    /// may panic on an index out of bounds. A chain read from a URDF always is.
    pub fn new(chain: Chain) -> Self {
        let bodies: Vec<TreeBody> = chain
            .tree_nodes()
            .iter()
            .map(|node| {
                let (j, coord, k, offset) = match node.joint {
                    TreeJoint::Independent(i) => (&chain.joints[i], i, 1.0, 0.0),
                    TreeJoint::Mimic(m) => {
                        let mimic = &chain.mimics[m];
                        (&mimic.joint, mimic.leader, mimic.multiplier, mimic.offset)
                    }
                };
                TreeBody {
                    parent: node.parent,
                    coord,
                    k,
                    offset,
                    kind: j.kind,
                    axis: j.axis,
                    origin: j.origin,
                    damping: j.dynamics.damping,
                    friction: j.dynamics.friction,
                    mass: j.body.mass,
                    com: j.body.com,
                }
            })
            .collect();
        let joint_of = |node: &crate::chain::TreeNode| match node.joint {
            TreeJoint::Independent(i) => &chain.joints[i],
            TreeJoint::Mimic(m) => &chain.mimics[m].joint,
        };
        let nodes = chain.tree_nodes();
        let inertia: Vec<Matrix6<f64>> = nodes.iter().map(|n| joint_of(n).body.spatial()).collect();
        let inertia_parts = inertia.iter().map(InertiaParts::of).collect();
        let subspace = nodes
            .iter()
            .map(|n| {
                let j = joint_of(n);
                let zero = Vector3::zeros();
                match j.kind {
                    JointKind::Revolute | JointKind::Continuous => stack(&j.axis, &zero),
                    JointKind::Prismatic => stack(&zero, &j.axis),
                }
            })
            .collect();
        let frames = chain.link_frames();
        Self {
            chain,
            frames,
            gravity: Vector3::from(STANDARD_GRAVITY),
            coulomb: CoulombFriction::Ignored,
            inertia,
            inertia_parts,
            subspace,
            bodies,
        }
    }

    /// Number of moving bodies (independent joints plus mimic joints).
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Reads the URDF text and builds the model; refuses what [`Chain::from_urdf_str`]
    /// refuses. Allocates (setup time).
    pub fn from_urdf_str(text: &str) -> Result<Self, UrdfError> {
        Chain::from_urdf_str(text).map(Self::new)
    }

    /// Reads the URDF file and builds the model; refuses what [`Chain::from_urdf_file`]
    /// refuses (an unreadable file: [`UrdfError::Io`]). Allocates (setup time).
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Self, UrdfError> {
        Chain::from_urdf_file(path).map(Self::new)
    }

    /// Sets the gravity vector (m/s², in the root link's frame); refuses a non-finite
    /// component ([`DynamicsError::NonFinite`], argument `gravity`).
    pub fn with_gravity(mut self, gravity: [f64; 3]) -> Result<Self, DynamicsError> {
        check_arg("gravity", &gravity, 3)?;
        self.gravity = Vector3::from(gravity);
        Ok(self)
    }

    /// Sets how Coulomb friction is modelled; refuses a `velocity_scale` that is not positive
    /// and finite ([`DynamicsError::InvalidParameter`]).
    pub fn with_coulomb_friction(
        mut self,
        coulomb: CoulombFriction,
    ) -> Result<Self, DynamicsError> {
        if let CoulombFriction::Smooth { velocity_scale } = coulomb {
            if !(velocity_scale > 0.0 && velocity_scale.is_finite()) {
                return Err(DynamicsError::InvalidParameter {
                    argument: "velocity_scale",
                    value: velocity_scale,
                    expected: "positive and finite",
                });
            }
        }
        self.coulomb = coulomb;
        Ok(self)
    }

    /// The chain this model was built from.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Gravity in the root frame.
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity.into()
    }

    /// The Coulomb friction setting.
    pub fn coulomb_friction(&self) -> CoulombFriction {
        self.coulomb
    }

    /// A workspace sized for this model. Allocates (`O(b + n²)`); do it once, at setup.
    pub fn workspace(&self) -> DynamicsWorkspace {
        let n = self.dof();
        let nb = self.body_count();
        let z = SpatialVector::zeros();
        DynamicsWorkspace {
            x: vec![Transform::identity(); nb],
            v: vec![z; nb],
            a: vec![z; nb],
            f: vec![z; nb],
            h: vec![z; nb],
            composite: vec![Matrix6::zeros(); nb],
            dv: vec![z; nb],
            da: vec![z; nb],
            df: vec![z; nb],
            mass: DMatrix::zeros(n, n),
            rhs: vec![0.0; n],
            qb: vec![0.0; nb],
            qdb: vec![0.0; nb],
            qddb: vec![0.0; nb],
        }
    }

    pub(crate) fn check_workspace(&self, ws: &DynamicsWorkspace) -> Result<(), DynamicsError> {
        if ws.dof() != self.dof() {
            return Err(DynamicsError::Dimension {
                argument: "workspace",
                expected: self.dof(),
                got: ws.dof(),
            });
        }
        if ws.qb.len() != self.body_count() {
            return Err(DynamicsError::Dimension {
                argument: "workspace bodies",
                expected: self.body_count(),
                got: ws.qb.len(),
            });
        }
        Ok(())
    }

    /// The parent body of body `i` (`None`: the root).
    pub(crate) fn parent(&self, i: usize) -> Option<usize> {
        self.bodies[i].parent
    }

    /// The independent coordinate body `i` follows and its multiplier `k`.
    pub(crate) fn coupling(&self, i: usize) -> (usize, f64) {
        (self.bodies[i].coord, self.bodies[i].k)
    }

    /// The link frames, on the bodies they are fixed to.
    pub(crate) fn frames(&self) -> &[LinkFrame] {
        &self.frames
    }

    pub(crate) fn subspace(&self, i: usize) -> &SpatialVector {
        &self.subspace[i]
    }

    /// Body `i`'s spatial inertia by its parts.
    pub(crate) fn body_inertia_parts(&self, i: usize) -> &InertiaParts {
        &self.inertia_parts[i]
    }

    /// The base acceleration that stands in for gravity, `[0; −g]`.
    pub(crate) fn base_acceleration(&self, with_gravity: bool) -> SpatialVector {
        if with_gravity {
            stack(&Vector3::zeros(), &(-self.gravity))
        } else {
            SpatialVector::zeros()
        }
    }

    /// `Xᵢ(q_b)`: from body `i`'s parent (the root body) to body `i`, at tree coordinate `q_b`.
    pub(crate) fn joint_transform(&self, i: usize, q_b: f64) -> Transform {
        let b = &self.bodies[i];
        let motion = match b.kind {
            JointKind::Revolute | JointKind::Continuous => revolute_transform(&b.axis, q_b),
            JointKind::Prismatic => prismatic_transform(&b.axis, q_b),
        };
        b.origin.then(&motion)
    }

    /// Fills the tree coordinates `ws.qb` and the transforms `ws.x` for configuration `q`.
    pub(crate) fn update_transforms(&self, ws: &mut DynamicsWorkspace, q: &[f64]) {
        self.tree_transforms(q, &mut ws.qb, &mut ws.x);
    }

    /// The tree coordinates `qb` and the parent-to-body transforms `x` of configuration `q`.
    pub(crate) fn tree_transforms(&self, q: &[f64], qb: &mut [f64], x: &mut [Transform]) {
        for (i, b) in self.bodies.iter().enumerate() {
            qb[i] = b.k * q[b.coord] + b.offset;
            x[i] = self.joint_transform(i, qb[i]);
        }
    }

    /// Fills the tree velocities (`None`: zero) and accelerations.
    fn update_rates(&self, ws: &mut DynamicsWorkspace, qd: Option<&[f64]>, qdd: Option<&[f64]>) {
        self.tree_rates(qd, &mut ws.qdb);
        self.tree_rates(qdd, &mut ws.qddb);
    }

    /// The tree rates `out` (velocities or accelerations) of joint-space rates `rates`
    /// (`None`: zero), `ṙ_b = k ṙ[coord]`.
    pub(crate) fn tree_rates(&self, rates: Option<&[f64]>, out: &mut [f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            out[i] = rates.map_or(0.0, |v| b.k * v[b.coord]);
        }
    }

    /// One body step of the forward recursion: body `i`'s velocity and acceleration from its
    /// parent's (`vp`, `ap`), its transform `x` and its joint's tree rates,
    /// `v = X vp + S q̇`, `a = X ap + S q̈ + v × S q̇`. Returns `(v, a)`.
    #[inline]
    pub(crate) fn body_motion(
        &self,
        i: usize,
        x: &Transform,
        (vp, ap): (&SpatialVector, &SpatialVector),
        (qd, qdd): (f64, f64),
    ) -> (SpatialVector, SpatialVector) {
        let s = &self.subspace[i];
        let vj = s * qd;
        let v = x.motion(vp) + vj;
        let a = x.motion(ap) + s * qdd + cross_motion(&v, &vj);
        (v, a)
    }

    /// The RNEA proper: rigid-body torques only (no damping/friction). `qd`/`qdd` = `None`
    /// means zero. Leaves `ws.x`, `ws.v`, `ws.a`, the momenta `ws.h` and the accumulated
    /// `ws.f` filled.
    pub(crate) fn rnea(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
        with_gravity: bool,
        tau: &mut [f64],
    ) {
        self.update_transforms(ws, q);
        self.rnea_at_transforms(ws, qd, qdd, with_gravity, tau);
    }

    /// [`rnea`](Self::rnea) with `ws.x` already holding the transforms of the configuration.
    pub(crate) fn rnea_at_transforms(
        &self,
        ws: &mut DynamicsWorkspace,
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
        with_gravity: bool,
        tau: &mut [f64],
    ) {
        let nb = self.body_count();
        self.update_rates(ws, qd, qdd);
        let a0 = self.base_acceleration(with_gravity);
        for i in 0..nb {
            let (vp, ap) = match self.bodies[i].parent {
                None => (SpatialVector::zeros(), a0),
                Some(p) => (ws.v[p], ws.a[p]),
            };
            let (v, a) = self.body_motion(i, &ws.x[i], (&vp, &ap), (ws.qdb[i], ws.qddb[i]));
            let inertia = &self.inertia[i];
            let h = inertia * v;
            ws.f[i] = inertia * a + cross_force(&v, &h);
            ws.h[i] = h;
            ws.v[i] = v;
            ws.a[i] = a;
        }
        tau.fill(0.0);
        for i in (0..nb).rev() {
            let b = &self.bodies[i];
            tau[b.coord] += b.k * self.subspace[i].dot(&ws.f[i]);
            if let Some(p) = b.parent {
                let fp = ws.x[i].inv_force(&ws.f[i]);
                ws.f[p] += fp;
            }
        }
    }

    /// Adds the joint-space damping and Coulomb friction torques for `qd` to `tau`.
    /// A mimic body's friction acts on its leader through `k`: `τ_c += k · τ_b(k q̇_c)`.
    fn add_joint_friction(&self, qd: &[f64], tau: &mut [f64]) {
        for b in &self.bodies {
            let qdb = b.k * qd[b.coord];
            let mut t = b.damping * qdb;
            if let CoulombFriction::Smooth { velocity_scale } = self.coulomb {
                t += b.friction * (qdb / velocity_scale).tanh();
            }
            tau[b.coord] += b.k * t;
        }
    }

    /// Adds `∂τ_friction/∂q̇` (diagonal: `Σ k² ·` damping plus the smoothed Coulomb slope of
    /// every body following a coordinate) to `out`.
    pub(crate) fn add_friction_slopes(&self, qd: &[f64], out: &mut DMatrix<f64>) {
        for b in &self.bodies {
            let qdb = b.k * qd[b.coord];
            let mut d = b.damping;
            if let CoulombFriction::Smooth { velocity_scale } = self.coulomb {
                let t = (qdb / velocity_scale).tanh();
                d += b.friction * (1.0 - t * t) / velocity_scale;
            }
            out[(b.coord, b.coord)] += b.k * b.k * d;
        }
    }

    /// The damping coefficient on the diagonal of `D = Gᵀ D_tree G` for joint `i`
    /// (N m s/rad): the URDF damping of the joint plus `k²` times that of its mimics (0 for
    /// an `i` out of range). `O(b)`, no allocation.
    pub fn joint_damping(&self, i: usize) -> f64 {
        self.bodies
            .iter()
            .filter(|b| b.coord == i)
            .map(|b| b.k * b.k * b.damping)
            .sum()
    }

    /// Inverse dynamics: `τ = M q̈ + C q̇ + g + D q̇ + τ_c` (writes `tau`). `O(b)`, no
    /// allocation; refuses bad lengths and non-finite inputs ([module docs](self)).
    pub fn inverse_dynamics(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        check_arg("qdd", qdd, n)?;
        check_out("tau", tau, n)?;
        self.rnea(ws, q, Some(qd), Some(qdd), true, tau);
        self.add_joint_friction(qd, tau);
        Ok(())
    }

    /// The bias torques `h = C q̇ + g + D q̇ + τ_c` (inverse dynamics at `q̈ = 0`) into `out`.
    /// `O(b)`, no allocation; refuses bad lengths and non-finite inputs ([module docs](self)).
    pub fn bias_torques(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        check_out("out", out, n)?;
        self.rnea(ws, q, Some(qd), None, true, out);
        self.add_joint_friction(qd, out);
        Ok(())
    }

    /// The gravity torques `g(q)` into `out`: the efforts that hold the chain still at `q`.
    /// `O(b)`, no allocation; refuses bad lengths and non-finite inputs ([module docs](self)).
    pub fn gravity_torques(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_out("out", out, n)?;
        self.rnea(ws, q, None, None, true, out);
        Ok(())
    }

    /// The Coriolis and centrifugal torques `C(q, q̇) q̇` (no gravity, damping or friction)
    /// into `out`. `O(b)`, no allocation; refuses bad lengths and non-finite inputs
    /// ([module docs](self)).
    pub fn coriolis_torques(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        check_out("out", out, n)?;
        self.rnea(ws, q, Some(qd), None, false, out);
        Ok(())
    }

    /// The CRBA into `ws.mass` (full symmetric matrix); `q` already checked.
    pub(crate) fn crba(&self, ws: &mut DynamicsWorkspace, q: &[f64]) {
        self.update_transforms(ws, q);
        self.crba_at_transforms(ws);
    }

    /// [`crba`](Self::crba) with `ws.x` already holding the transforms of the configuration.
    pub(crate) fn crba_at_transforms(&self, ws: &mut DynamicsWorkspace) {
        let nb = self.body_count();
        ws.composite.copy_from_slice(&self.inertia);
        for i in (0..nb).rev() {
            if let Some(p) = self.bodies[i].parent {
                let xm = ws.x[i].motion_matrix();
                let add = xm.transpose() * ws.composite[i] * xm;
                ws.composite[p] += add;
            }
        }
        ws.mass.fill(0.0);
        for i in 0..nb {
            let (ci, ki) = (self.bodies[i].coord, self.bodies[i].k);
            let mut f = ws.composite[i] * self.subspace[i];
            ws.mass[(ci, ci)] += ki * ki * self.subspace[i].dot(&f);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                f = ws.x[j].inv_force(&f);
                j = p;
                let (cj, kj) = (self.bodies[j].coord, self.bodies[j].k);
                let mij = ki * kj * self.subspace[j].dot(&f);
                ws.mass[(ci, cj)] += mij;
                ws.mass[(cj, ci)] += mij;
            }
        }
    }

    /// The joint-space mass matrix `M(q)` (written into `out`, `n × n`). `O(b d + n²)`, no
    /// allocation; refuses bad shapes and a non-finite `q` ([module docs](self)).
    pub fn mass_matrix(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        out: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_square("out", out, n)?;
        self.crba(ws, q);
        out.copy_from(&ws.mass);
        Ok(())
    }

    /// The inverse mass matrix `M(q)⁻¹` (written into `out`, `n × n`). Column `j` is the
    /// joint-velocity change a unit impulse on joint `j` causes, `Δq̇ = M⁻¹ eⱼ`: what a contact
    /// at a joint stop needs. `O(b d + n³)`, no allocation; refuses bad shapes, a non-finite
    /// `q` and a mass matrix that is not positive definite ([module docs](self)).
    pub fn inverse_mass_matrix(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        out: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        // Checks the arguments and leaves M(q) in the workspace (and, unused, in `out`).
        self.mass_matrix(ws, q, out)?;
        cholesky::factor_in_place(&mut ws.mass)?;
        out.fill_with_identity();
        for j in 0..self.dof() {
            // Columns of a column-major matrix are contiguous.
            cholesky::solve_in_place(&ws.mass, out.column_mut(j).as_mut_slice());
        }
        Ok(())
    }

    /// An upper bound on the damping rate `λ_max(M(q)⁻¹ D)` (1/s): how stiff the joint damping
    /// makes `q̈ = M⁻¹(τ − … − D q̇)` at `q`. An explicit integrator is stable only for steps
    /// `h ≲ c / λ` (`c ≈ 2.79` for RK4 on the negative real axis). xArm7's last joint
    /// (≈ 10⁻⁴ kg m², 2 N m s/rad) has `λ ≈ 1.5 · 10⁴ s⁻¹`.
    ///
    /// `M⁻¹D` is similar to the symmetric `D^½ M⁻¹ D^½`, whose largest eigenvalue is bounded
    /// by its largest Gershgorin row sum `maxᵢ Σⱼ √dᵢ |M⁻¹ᵢⱼ| √dⱼ`. Uses `minv` (`n × n`) as
    /// scratch; allocates nothing. `O(b d + n³ + n² b)`; refuses as
    /// [`inverse_mass_matrix`](Self::inverse_mass_matrix) does.
    pub fn damping_rate_bound(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        minv: &mut DMatrix<f64>,
    ) -> Result<f64, DynamicsError> {
        self.inverse_mass_matrix(ws, q, minv)?;
        let n = self.dof();
        let mut bound: f64 = 0.0;
        for i in 0..n {
            let di = self.joint_damping(i).sqrt();
            let row: f64 = (0..n)
                .map(|j| di * minv[(i, j)].abs() * self.joint_damping(j).sqrt())
                .sum();
            bound = bound.max(row);
        }
        Ok(bound)
    }

    /// Forward dynamics: `q̈ = M⁻¹ (τ − C q̇ − g − D q̇ − τ_c)` (writes `qdd`).
    ///
    /// Leaves the Cholesky factor of `M(q)` in the workspace. `O(b d + n³)`, no allocation;
    /// refuses bad lengths, non-finite inputs and a mass matrix that is not positive definite
    /// ([module docs](self)).
    pub fn forward_dynamics(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        check_arg("tau", tau, n)?;
        check_out("qdd", qdd, n)?;
        self.rnea(ws, q, Some(qd), None, true, qdd);
        self.add_joint_friction(qd, qdd);
        for i in 0..n {
            qdd[i] = tau[i] - qdd[i];
        }
        // The RNEA left the transforms of `q` in the workspace.
        self.crba_at_transforms(ws);
        cholesky::factor_in_place(&mut ws.mass)?;
        cholesky::solve_in_place(&ws.mass, qdd);
        Ok(())
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` (J), summed body by body as `½ vᵢᵀ Iᵢ vᵢ`. `O(b)`, no
    /// allocation; refuses bad lengths and non-finite inputs ([module docs](self)).
    pub fn kinetic_energy(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<f64, DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        self.update_transforms(ws, q);
        self.update_rates(ws, Some(qd), None);
        let mut e = 0.0;
        for i in 0..self.body_count() {
            let vp = self.bodies[i]
                .parent
                .map_or(SpatialVector::zeros(), |p| ws.v[p]);
            let v = ws.x[i].motion(&vp) + self.subspace[i] * ws.qdb[i];
            ws.v[i] = v;
            e += 0.5 * v.dot(&(self.inertia[i] * v));
        }
        Ok(e)
    }

    /// Gravitational potential energy `−Σ mᵢ g·pᵢ` (J), `pᵢ` the centre of mass of body `i` in
    /// the root frame (zero at the root origin). `O(b)`, no allocation; refuses a bad length
    /// or a non-finite `q` ([module docs](self)).
    pub fn potential_energy(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
    ) -> Result<f64, DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        // ws.x[i] becomes the transform from the root to body i (parents come first).
        self.update_transforms(ws, q);
        let mut e = 0.0;
        for i in 0..self.body_count() {
            if let Some(p) = self.bodies[i].parent {
                ws.x[i] = ws.x[p].then(&ws.x[i]);
            }
            let b = &self.bodies[i];
            let p = ws.x[i].inv_point(&b.com);
            e -= b.mass * self.gravity.dot(&p);
        }
        Ok(e)
    }
}
