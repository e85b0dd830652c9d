//! Spatial (6-D) vector algebra in Featherstone's conventions, on fixed-size nalgebra types so
//! that nothing here allocates; every operation is `O(1)` and none fails or panics.
//!
//! * A **motion** vector is `[ω; v]`: angular velocity, then the linear velocity of the body
//!   point at the frame origin.
//! * A **force** vector is `[n; f]`: moment about the frame origin, then force.
//! * A [`Transform`] from frame A to frame B stores `E` (rotates A coordinates into B
//!   coordinates) and `r` (B's origin in A coordinates). Its Plücker matrix acting on motion is
//!
//! ```text
//!        ⎡  E      0 ⎤
//!   X =  ⎣ −E r×   E ⎦ ,   and forces transform with X* = X⁻ᵀ.
//! ```
//!
//! * A spatial inertia about a frame's origin, for mass `m`, centre of mass `c` and rotational
//!   inertia `I_c` about the centre of mass (all in that frame), is
//!
//! ```text
//!        ⎡ I_c + m c× c×ᵀ   m c× ⎤
//!   I =  ⎣ m c×ᵀ            m 1  ⎦ .
//! ```

use nalgebra::{Matrix3, Matrix6, Rotation3, Unit, Vector3, Vector6};

/// A 6-D motion or force vector.
pub type SpatialVector = Vector6<f64>;

/// The angular (first) half of a spatial vector.
#[inline]
pub(crate) fn top(v: &SpatialVector) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The linear (second) half of a spatial vector.
#[inline]
pub(crate) fn bottom(v: &SpatialVector) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// Stacks two 3-vectors.
#[inline]
pub(crate) fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> SpatialVector {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

/// `v ×m`: spatial cross product of motion `v` with motion `m`.
#[inline]
pub(crate) fn cross_motion(v: &SpatialVector, m: &SpatialVector) -> SpatialVector {
    let (w, vl) = (top(v), bottom(v));
    let (mw, mv) = (top(m), bottom(m));
    stack(&w.cross(&mw), &(w.cross(&mv) + vl.cross(&mw)))
}

/// `v ×* f`: spatial cross product of motion `v` with force `f`.
#[inline]
pub(crate) fn cross_force(v: &SpatialVector, f: &SpatialVector) -> SpatialVector {
    let (w, vl) = (top(v), bottom(v));
    let (n, fl) = (top(f), bottom(f));
    stack(&(w.cross(&n) + vl.cross(&fl)), &w.cross(&fl))
}

/// The skew-symmetric matrix `a×` with `a× b = a × b`.
#[inline]
pub(crate) fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// A rigid coordinate transform from frame A to frame B (a Plücker transform).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// `E`: rotates A coordinates into B coordinates (`x_B = E x_A` for free vectors).
    pub rot: Matrix3<f64>,
    /// `r`: the origin of B in A coordinates.
    pub pos: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// The transform from a parent frame to a child frame given as a URDF `<origin>`: the
    /// child sits at `xyz` in the parent, rotated by fixed-axis roll, pitch, yaw
    /// (`R = Rz(yaw) Ry(pitch) Rx(roll)`, child axes in parent coordinates). Then `E = Rᵀ`.
    pub fn from_origin(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = rpy_matrix(rpy);
        Self {
            rot: r.transpose(),
            pos: Vector3::from(xyz),
        }
    }

    /// `self` then `next` (A→B then B→C gives A→C).
    pub fn then(&self, next: &Transform) -> Transform {
        Transform {
            rot: next.rot * self.rot,
            pos: self.pos + self.rot.transpose() * next.pos,
        }
    }

    /// A motion vector in A coordinates, expressed in B coordinates (`X m`).
    #[inline]
    pub fn motion(&self, m: &SpatialVector) -> SpatialVector {
        let w = top(m);
        let v = bottom(m) - self.pos.cross(&w);
        stack(&(self.rot * w), &(self.rot * v))
    }

    /// A motion vector in B coordinates, expressed in A coordinates (`X⁻¹ m`).
    #[inline]
    pub fn inv_motion(&self, m: &SpatialVector) -> SpatialVector {
        let w = self.rot.tr_mul(&top(m));
        let v = self.rot.tr_mul(&bottom(m)) + self.pos.cross(&w);
        stack(&w, &v)
    }

    /// A force vector in B coordinates, expressed in A coordinates (`Xᵀ f`).
    #[inline]
    pub fn inv_force(&self, f: &SpatialVector) -> SpatialVector {
        let fl = self.rot.tr_mul(&bottom(f));
        let n = self.rot.tr_mul(&top(f)) + self.pos.cross(&fl);
        stack(&n, &fl)
    }

    /// The 6×6 Plücker matrix `X` acting on motion vectors.
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-self.rot * skew(&self.pos)));
        x
    }

    /// Maps a point given in B coordinates to A coordinates.
    #[inline]
    pub fn inv_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.pos + self.rot.tr_mul(p)
    }
}

/// The rotation `Rz(yaw) Ry(pitch) Rx(roll)` of a URDF `rpy` triple.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

/// The coordinate transform of a revolute joint turned by `q` about the unit `axis`
/// (child frame rotated by `q` relative to the joint frame).
#[inline]
pub(crate) fn revolute_transform(axis: &Unit<Vector3<f64>>, q: f64) -> Transform {
    // E = R(axis, q)ᵀ = R(axis, −q).
    let e = Rotation3::from_axis_angle(axis, -q).into_inner();
    Transform {
        rot: e,
        pos: Vector3::zeros(),
    }
}

/// The coordinate transform of a prismatic joint slid by `q` along the unit `axis`.
#[inline]
pub(crate) fn prismatic_transform(axis: &Unit<Vector3<f64>>, q: f64) -> Transform {
    Transform {
        rot: Matrix3::identity(),
        pos: axis.into_inner() * q,
    }
}

/// The inertia of a rigid body: mass, centre of mass and rotational inertia about the centre
/// of mass, all in the body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body-frame axes, kg m².
    pub inertia_com: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// The same body described in the coordinates of a frame P, where `x` is the transform
    /// from P to the body's frame.
    pub fn expressed_in_parent(&self, x: &Transform) -> BodyInertia {
        BodyInertia {
            mass: self.mass,
            com: x.inv_point(&self.com),
            inertia_com: x.rot.transpose() * self.inertia_com * x.rot,
        }
    }

    /// The union of two bodies given in the same frame (parallel-axis theorem).
    pub fn combine(&self, other: &BodyInertia) -> BodyInertia {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return BodyInertia::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &BodyInertia| {
            let d = b.com - com;
            // Parallel axis: I + m (|d|² 1 − d dᵀ).
            b.inertia_com + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        BodyInertia {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }

    /// The 6×6 spatial inertia about the frame origin.
    pub fn spatial(&self) -> Matrix6<f64> {
        let cx = skew(&self.com);
        let m = self.mass;
        let mut i = Matrix6::zeros();
        i.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(self.inertia_com + cx * cx.transpose() * m));
        i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
        i.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(cx.transpose() * m));
        i.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * m));
        i
    }
}

/// A spatial inertia about a frame origin by its parts, `I = [[Ī, m c×], [m c×ᵀ, m 1]]`
/// (`Ī = I_c + m c× c×ᵀ`), so that `I [ω; v] = [Ī ω + (m c) × v; m v − (m c) × ω]` costs 24
/// multiplications instead of the 36 of the 6 × 6 product.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InertiaParts {
    rotational: Matrix3<f64>,
    first_moment: Vector3<f64>,
    mass: f64,
}

impl InertiaParts {
    /// The parts of a spatial inertia built as [`BodyInertia::spatial`] builds it.
    pub(crate) fn of(i: &Matrix6<f64>) -> Self {
        Self {
            rotational: i.fixed_view::<3, 3>(0, 0).into_owned(),
            // The upper right block is (m c)×.
            first_moment: Vector3::new(i[(2, 4)], i[(0, 5)], i[(1, 3)]),
            mass: i[(3, 3)],
        }
    }

    /// `I m` for a motion vector `m`: the momentum.
    #[inline]
    pub(crate) fn apply(&self, m: &SpatialVector) -> SpatialVector {
        let (w, v) = (top(m), bottom(m));
        stack(
            &(self.rotational * w + self.first_moment.cross(&v)),
            &(v * self.mass - self.first_moment.cross(&w)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Matrix6<f64>, b: &Matrix6<f64>) -> bool {
        (a - b).abs().max() < 1e-12
    }

    #[test]
    fn transform_methods_agree_with_the_plucker_matrix() {
        let x = Transform::from_origin([0.3, -0.2, 0.5], [0.4, -0.7, 1.1]);
        let m = Vector6::new(0.1, -0.4, 0.9, 1.5, 0.2, -0.6);
        let xm = x.motion_matrix();
        assert!((x.motion(&m) - xm * m).norm() < 1e-12);
        assert!((x.inv_motion(&x.motion(&m)) - m).norm() < 1e-12);
        assert!((x.inv_force(&m) - xm.transpose() * m).norm() < 1e-12);
    }

    #[test]
    fn composition_matches_matrix_product() {
        let a = Transform::from_origin([0.3, -0.2, 0.5], [0.4, -0.7, 1.1]);
        let b = Transform::from_origin([-1.0, 0.1, 0.2], [-0.3, 0.2, 0.5]);
        let ab = a.then(&b);
        assert!(close(
            &ab.motion_matrix(),
            &(b.motion_matrix() * a.motion_matrix())
        ));
    }

    #[test]
    fn inertia_transform_matches_congruence() {
        let body = BodyInertia {
            mass: 2.0,
            com: Vector3::new(0.1, 0.2, -0.3),
            inertia_com: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        };
        let x = Transform::from_origin([0.3, -0.2, 0.5], [0.4, -0.7, 1.1]);
        let xm = x.motion_matrix();
        let expected = xm.transpose() * body.spatial() * xm;
        assert!(close(&body.expressed_in_parent(&x).spatial(), &expected));
        // Combining is adding spatial inertias.
        let other = BodyInertia {
            mass: 0.5,
            com: Vector3::new(-0.4, 0.0, 0.2),
            inertia_com: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)),
        };
        assert!(close(
            &body.combine(&other).spatial(),
            &(body.spatial() + other.spatial())
        ));
    }

    #[test]
    fn inertia_parts_apply_the_spatial_inertia() {
        let body = BodyInertia {
            mass: 2.5,
            com: Vector3::new(0.1, -0.2, 0.35),
            inertia_com: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        };
        let i = body.spatial();
        let m = Vector6::new(0.1, -0.4, 0.9, 1.5, 0.2, -0.6);
        let parts = InertiaParts::of(&i);
        assert!((parts.apply(&m) - i * m).norm() < 1e-14 * (i * m).norm());
    }

    #[test]
    fn cross_products_match_their_matrices() {
        let v = Vector6::new(0.1, -0.4, 0.9, 1.5, 0.2, -0.6);
        let m = Vector6::new(-0.3, 0.8, 0.2, -0.1, 0.7, 0.4);
        let mut crm = Matrix6::zeros();
        crm.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&top(&v)));
        crm.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&top(&v)));
        crm.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&skew(&bottom(&v)));
        assert!((cross_motion(&v, &m) - crm * m).norm() < 1e-12);
        // crf(v) = −crm(v)ᵀ
        assert!((cross_force(&v, &m) + crm.transpose() * m).norm() < 1e-12);
    }

    #[test]
    fn revolute_transform_rotates_child_by_q() {
        let axis = Unit::new_normalize(Vector3::new(0.0, 1.0, 0.0));
        let x = revolute_transform(&axis, std::f64::consts::FRAC_PI_2);
        // The child's z axis, in parent coordinates, is Ry(π/2) ẑ = x̂.
        let z_child_in_parent = x.rot.transpose() * Vector3::z();
        assert!((z_child_in_parent - Vector3::x()).norm() < 1e-12);
    }
}
