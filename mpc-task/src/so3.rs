//! The rotation-vector (SO(3) logarithm) orientation error and its Jacobian, accurate over
//! the whole range `0 ≤ θ ≤ π`.
//!
//! * [`log3`]: `R = exp([ω]×)` → `ω` (angle `θ = |ω| ∈ [0, π]`). From the antisymmetric part
//!   `R − Rᵀ = 2 sin θ [a]×` while `cos θ > 0`; beyond `π/2`, where `sin θ` runs out of digits,
//!   the axis comes from the symmetric part `(R + Rᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ` (its
//!   largest column) and only its sign from the antisymmetric part; `θ = atan2(sin θ, cos θ)`
//!   throughout. At exactly `θ = π` either sign is a logarithm.
//! * [`right_jacobian_inverse`]: `J_r⁻¹(φ)`, with `log(exp([φ]) exp([δ])) ≈ φ + J_r⁻¹(φ) δ`
//!   for a small rotation `δ` in the rotated frame's axes:
//!   `J_r⁻¹ = I + ½[φ]× + (1/θ² − cot(θ/2)/(2θ)) [φ]×²`, a series near 0, finite at `π`.

use nalgebra::{Matrix3, Vector3};

/// The rotation vector `ω` (axis times angle, `|ω| ≤ π`) of the rotation matrix `r`.
/// `r` is taken as orthonormal (not checked; the kinematics produce one to rounding).
/// Allocates nothing.
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// let w = Vector3::new(0.3, -1.2, 2.0);
/// let r = Rotation3::new(w).into_inner();
/// assert!((mpc_task::so3::log3(&r) - w).norm() < 1e-14);
/// ```
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    // 2 sin θ a.
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = 0.5 * w.norm();
    let theta = s.atan2(c);
    if c > 0.0 {
        // θ / (2 sin θ), by its series where the quotient loses digits.
        let f = if theta < 1e-4 {
            0.5 * (1.0 + theta * theta / 6.0)
        } else {
            0.5 * theta / s
        };
        return w * f;
    }
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let i = b.diagonal().imax();
    let column = b.column(i).into_owned();
    let mut axis = column / column.norm();
    if axis.dot(&w) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// `exp([ω]×)`, the rotation by `|ω|` about `ω` (Rodrigues). Allocates nothing.
pub fn exp3(w: &Vector3<f64>) -> Matrix3<f64> {
    nalgebra::Rotation3::new(*w).into_inner()
}

/// The inverse right Jacobian `J_r⁻¹(φ)` of SO(3) (see the [module docs](self)): how the
/// rotation vector of `exp([φ]) exp([δ])` moves with `δ`. Allocates nothing.
pub fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt();
    let k = phi.cross_matrix();
    // 1/θ² − cot(θ/2)/(2θ) = 1/12 + θ²/720 + θ⁴/30240 + …
    let coefficient = if theta < 1e-3 {
        1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0
    } else {
        1.0 / theta2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    };
    Matrix3::identity() + k * 0.5 + k * k * coefficient
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, UnitQuaternion};

    /// The quaternion route, independent of [`log3`]'s: `2 atan2(|v|, w) v/|v|`, `w ≥ 0`.
    fn log_by_quaternion(r: &Matrix3<f64>) -> Vector3<f64> {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
        let (w, v) = (q.w, q.imag());
        let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
        let n = v.norm();
        if n == 0.0 {
            return Vector3::zeros();
        }
        v * (2.0 * n.atan2(w) / n)
    }

    fn axes() -> Vec<Vector3<f64>> {
        [
            (1.0, 0.0, 0.0),
            (0.0, 0.0, -1.0),
            (0.3, -0.5, 0.8),
            (-0.9, 0.2, 0.1),
            (0.577, 0.577, -0.577),
        ]
        .iter()
        .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
        .collect()
    }

    #[test]
    // Angles just either side of π/2 (the branch switch) and near π are the point.
    #[allow(clippy::approx_constant)]
    fn log3_inverts_exp3_over_the_whole_range() {
        let pi = std::f64::consts::PI;
        let angles = [
            0.0,
            1e-12,
            1e-7,
            1e-4,
            0.3,
            1.0,
            1.5707,
            1.5709,
            2.5,
            3.0,
            3.14,
            pi - 1e-6,
            pi - 1e-9,
        ];
        for a in axes() {
            for &t in &angles {
                let w = a * t;
                let r = exp3(&w);
                let got = log3(&r);
                assert!((got - w).norm() < 1e-12, "θ = {t}: {got} vs {w}");
                assert!((got - log_by_quaternion(&r)).norm() < 1e-9, "θ = {t}");
                assert!((exp3(&got) - r).norm() < 1e-14, "θ = {t}");
            }
        }
    }

    #[test]
    fn log3_at_exactly_pi_is_a_logarithm() {
        for a in axes() {
            let r = exp3(&(a * std::f64::consts::PI));
            let w = log3(&r);
            assert!((w.norm() - std::f64::consts::PI).abs() < 1e-12);
            assert!((exp3(&w) - r).norm() < 1e-12, "{w}");
        }
    }

    #[test]
    fn right_jacobian_inverse_matches_central_differences() {
        let h = 1e-6;
        for a in axes() {
            for t in [0.0, 1e-5, 0.4, 2.0, 3.1, std::f64::consts::PI - 1e-4] {
                let phi = a * t;
                let j = right_jacobian_inverse(&phi);
                let r = exp3(&phi);
                for c in 0..3 {
                    let mut d = Vector3::zeros();
                    d[c] = h;
                    let fd = (log3(&(r * exp3(&d))) - log3(&(r * exp3(&-d)))) / (2.0 * h);
                    assert!(
                        (j.column(c) - fd).norm() < 1e-6,
                        "θ = {t}, column {c}: {} vs {fd}",
                        j.column(c)
                    );
                }
            }
        }
    }
}
