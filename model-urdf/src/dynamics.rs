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

use crate::chain::{Chain, JointKind};
use crate::cholesky;
use crate::error::{DynamicsError, UrdfError};
use crate::spatial::{
    cross_force, cross_motion, prismatic_transform, revolute_transform, stack, SpatialVector,
    Transform,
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
    /// Motion subspace of each joint in its child frame.
    subspace: Vec<SpatialVector>,
}

/// Preallocated scratch storage for one [`RigidBodyModel`]'s computations.
#[derive(Debug, Clone)]
pub struct DynamicsWorkspace {
    pub(crate) x: Vec<Transform>,
    pub(crate) v: Vec<SpatialVector>,
    pub(crate) a: Vec<SpatialVector>,
    pub(crate) f: Vec<SpatialVector>,
    pub(crate) composite: Vec<Matrix6<f64>>,
    pub(crate) dv: Vec<SpatialVector>,
    pub(crate) da: Vec<SpatialVector>,
    pub(crate) df: Vec<SpatialVector>,
    /// Mass matrix, or its Cholesky factor after a forward-dynamics call.
    pub(crate) mass: DMatrix<f64>,
    pub(crate) rhs: Vec<f64>,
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
    pub fn new(chain: Chain) -> Self {
        let inertia = chain.joints.iter().map(|j| j.body.spatial()).collect();
        let subspace = chain
            .joints
            .iter()
            .map(|j| {
                let zero = Vector3::zeros();
                match j.kind {
                    JointKind::Revolute | JointKind::Continuous => stack(&j.axis, &zero),
                    JointKind::Prismatic => stack(&zero, &j.axis),
                }
            })
            .collect();
        Self {
            chain,
            gravity: Vector3::from(STANDARD_GRAVITY),
            coulomb: CoulombFriction::Ignored,
            inertia,
            subspace,
        }
    }

    /// Reads the URDF text and builds the model (see [`Chain::from_urdf_str`]).
    pub fn from_urdf_str(text: &str) -> Result<Self, UrdfError> {
        Chain::from_urdf_str(text).map(Self::new)
    }

    /// Reads the URDF file and builds the model.
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Self, UrdfError> {
        Chain::from_urdf_file(path).map(Self::new)
    }

    /// Sets the gravity vector (m/s², in the root link's frame).
    pub fn with_gravity(mut self, gravity: [f64; 3]) -> Result<Self, DynamicsError> {
        check_arg("gravity", &gravity, 3)?;
        self.gravity = Vector3::from(gravity);
        Ok(self)
    }

    /// Sets how Coulomb friction is modelled.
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

    /// A workspace sized for this model. Allocates; do it once, at setup.
    pub fn workspace(&self) -> DynamicsWorkspace {
        let n = self.dof();
        let z = SpatialVector::zeros();
        DynamicsWorkspace {
            x: vec![Transform::identity(); n],
            v: vec![z; n],
            a: vec![z; n],
            f: vec![z; n],
            composite: vec![Matrix6::zeros(); n],
            dv: vec![z; n],
            da: vec![z; n],
            df: vec![z; n],
            mass: DMatrix::zeros(n, n),
            rhs: vec![0.0; n],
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
        Ok(())
    }

    pub(crate) fn subspace(&self, i: usize) -> &SpatialVector {
        &self.subspace[i]
    }

    pub(crate) fn body_inertia(&self, i: usize) -> &Matrix6<f64> {
        &self.inertia[i]
    }

    /// The base acceleration that stands in for gravity, `[0; −g]`.
    pub(crate) fn base_acceleration(&self, with_gravity: bool) -> SpatialVector {
        if with_gravity {
            stack(&Vector3::zeros(), &(-self.gravity))
        } else {
            SpatialVector::zeros()
        }
    }

    /// `Xᵢ(qᵢ)`: from body `i−1` (the root for `i = 0`) to body `i`.
    pub(crate) fn joint_transform(&self, i: usize, q: f64) -> Transform {
        let j = &self.chain.joints[i];
        let motion = match j.kind {
            JointKind::Revolute | JointKind::Continuous => revolute_transform(&j.axis, q),
            JointKind::Prismatic => prismatic_transform(&j.axis, q),
        };
        j.origin.then(&motion)
    }

    /// Fills `ws.x` for configuration `q`.
    pub(crate) fn update_transforms(&self, ws: &mut DynamicsWorkspace, q: &[f64]) {
        for (i, &qi) in q.iter().enumerate() {
            ws.x[i] = self.joint_transform(i, qi);
        }
    }

    /// The RNEA proper: rigid-body torques only (no damping/friction). `qd`/`qdd` = `None`
    /// means zero. Leaves `ws.x`, `ws.v`, `ws.a` and the accumulated `ws.f` filled.
    pub(crate) fn rnea(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
        with_gravity: bool,
        tau: &mut [f64],
    ) {
        let n = self.dof();
        self.update_transforms(ws, q);
        let a0 = self.base_acceleration(with_gravity);
        for i in 0..n {
            let s = &self.subspace[i];
            let qdi = qd.map_or(0.0, |v| v[i]);
            let qddi = qdd.map_or(0.0, |v| v[i]);
            let (vp, ap) = if i == 0 {
                (SpatialVector::zeros(), a0)
            } else {
                (ws.v[i - 1], ws.a[i - 1])
            };
            let x = &ws.x[i];
            let vj = s * qdi;
            let v = x.motion(&vp) + vj;
            let a = x.motion(&ap) + s * qddi + cross_motion(&v, &vj);
            let inertia = &self.inertia[i];
            ws.f[i] = inertia * a + cross_force(&v, &(inertia * v));
            ws.v[i] = v;
            ws.a[i] = a;
        }
        for i in (0..n).rev() {
            tau[i] = self.subspace[i].dot(&ws.f[i]);
            if i > 0 {
                let fp = ws.x[i].inv_force(&ws.f[i]);
                ws.f[i - 1] += fp;
            }
        }
    }

    /// Adds the joint-space damping and Coulomb friction torques for `qd` to `tau`.
    fn add_joint_friction(&self, qd: &[f64], tau: &mut [f64]) {
        for (i, j) in self.chain.joints.iter().enumerate() {
            tau[i] += j.dynamics.damping * qd[i];
            if let CoulombFriction::Smooth { velocity_scale } = self.coulomb {
                tau[i] += j.dynamics.friction * (qd[i] / velocity_scale).tanh();
            }
        }
    }

    /// `∂τ_friction/∂q̇ᵢ` (diagonal): damping plus the smoothed Coulomb slope.
    pub(crate) fn joint_friction_slope(&self, i: usize, qd: f64) -> f64 {
        let j = &self.chain.joints[i];
        let mut d = j.dynamics.damping;
        if let CoulombFriction::Smooth { velocity_scale } = self.coulomb {
            let t = (qd / velocity_scale).tanh();
            d += j.dynamics.friction * (1.0 - t * t) / velocity_scale;
        }
        d
    }

    /// Inverse dynamics: `τ = M q̈ + C q̇ + g + D q̇ + τ_c` (writes `tau`).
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

    /// The bias torques `h = C q̇ + g + D q̇ + τ_c` (inverse dynamics at `q̈ = 0`).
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

    /// The gravity torques `g(q)`: the efforts that hold the chain still at `q`.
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

    /// The Coriolis and centrifugal torques `C(q, q̇) q̇` (no gravity, damping or friction).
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
        let n = self.dof();
        self.update_transforms(ws, q);
        ws.composite.copy_from_slice(&self.inertia);
        for i in (1..n).rev() {
            let xm = ws.x[i].motion_matrix();
            let add = xm.transpose() * ws.composite[i] * xm;
            ws.composite[i - 1] += add;
        }
        for i in 0..n {
            let mut f = ws.composite[i] * self.subspace[i];
            ws.mass[(i, i)] = self.subspace[i].dot(&f);
            let mut j = i;
            while j > 0 {
                f = ws.x[j].inv_force(&f);
                j -= 1;
                let mij = self.subspace[j].dot(&f);
                ws.mass[(i, j)] = mij;
                ws.mass[(j, i)] = mij;
            }
        }
    }

    /// The joint-space mass matrix `M(q)` (written into `out`, `n × n`).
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
    /// at a joint stop needs. Allocates nothing.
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

    /// Forward dynamics: `q̈ = M⁻¹ (τ − C q̇ − g − D q̇ − τ_c)` (writes `qdd`).
    ///
    /// Leaves the Cholesky factor of `M(q)` in the workspace.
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
        self.crba(ws, q);
        cholesky::factor_in_place(&mut ws.mass)?;
        cholesky::solve_in_place(&ws.mass, qdd);
        Ok(())
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` (J), summed body by body as `½ vᵢᵀ Iᵢ vᵢ`.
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
        let mut v = SpatialVector::zeros();
        let mut e = 0.0;
        for (i, &qdi) in qd.iter().enumerate() {
            v = ws.x[i].motion(&v) + self.subspace[i] * qdi;
            e += 0.5 * v.dot(&(self.inertia[i] * v));
        }
        Ok(e)
    }

    /// Gravitational potential energy `−Σ mᵢ g·pᵢ` (J), `pᵢ` the centre of mass of body `i` in
    /// the root frame (zero at the root origin).
    pub fn potential_energy(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
    ) -> Result<f64, DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        let mut to_body = Transform::identity();
        let mut e = 0.0;
        for (i, &qi) in q.iter().enumerate() {
            to_body = to_body.then(&self.joint_transform(i, qi));
            let body = &self.chain.joints[i].body;
            let p = to_body.inv_point(&body.com);
            e -= body.mass * self.gravity.dot(&p);
        }
        Ok(e)
    }
}
