//! The polynomial of one segment between two knots, as joint_trajectory_controller's
//! "variable degree spline": the degree is chosen by the derivatives both ends give.
//!
//! With `T` the segment's duration, `s ∈ [0, T]` the time into it and `q₀, v₀, a₀` /
//! `q₁, v₁, a₁` the ends:
//!
//! - positions only (linear): `q(s) = q₀ + (q₁ − q₀)·s/T`, `v = (q₁ − q₀)/T`, `a = 0`;
//! - velocities at both ends (cubic): `q(s) = q₀ + v₀ s + c₂ s² + c₃ s³` with
//!   `c₂ = (3(q₁ − q₀) − (2v₀ + v₁)T)/T²`, `c₃ = (2(q₀ − q₁) + (v₀ + v₁)T)/T³`;
//! - velocities and accelerations at both ends (quintic): `q(s) = Σ cᵢ sⁱ`, `c₀ = q₀`,
//!   `c₁ = v₀`, `c₂ = a₀/2`,
//!   `c₃ = (20(q₁ − q₀) − (8v₁ + 12v₀)T − (3a₀ − a₁)T²)/(2T³)`,
//!   `c₄ = (30(q₀ − q₁) + (14v₁ + 16v₀)T + (3a₀ − 2a₁)T²)/(2T⁴)`,
//!   `c₅ = (12(q₁ − q₀) − 6(v₁ + v₀)T − (a₀ − a₁)T²)/(2T⁵)`.
//!
//! Each matches the given derivatives at both ends (docs/trajectories.md derives them). A time
//! outside `[0, T]` is clamped and sampled linearly (as joint_trajectory_controller does), a
//! segment of zero duration is its start. Nothing allocates.

/// One joint at a knot: the position and the derivatives given (`None`: not given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Position.
    pub q: f64,
    /// Velocity, if given.
    pub v: Option<f64>,
    /// Acceleration, if given.
    pub a: Option<f64>,
}

/// One joint sampled: position, velocity, acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Position.
    pub q: f64,
    /// Velocity.
    pub v: f64,
    /// Acceleration.
    pub a: f64,
}

/// The segment's polynomial from `a` to `b` over `duration` seconds, sampled `s` seconds
/// into it (degree, clamping and a zero duration as in the module docs). Never panics; no
/// allocation, `O(1)`.
pub fn interpolate(a: Knot, b: Knot, duration: f64, s: f64) -> Sample {
    let mut s = s;
    let mut vel = a.v.zip(b.v);
    let mut acc = a.a.zip(b.a);
    if s.is_nan() || s < 0.0 {
        s = 0.0;
        (vel, acc) = (None, None);
    }
    if s > duration {
        s = duration;
        (vel, acc) = (None, None);
    }
    if duration <= 0.0 {
        return Sample {
            q: a.q,
            v: 0.0,
            a: 0.0,
        };
    }
    let t = duration;
    let c = match (vel, acc) {
        (Some((v0, v1)), Some((a0, a1))) => {
            let dq = b.q - a.q;
            [
                a.q,
                v0,
                0.5 * a0,
                (20.0 * dq - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t * t)
                    / (2.0 * t.powi(3)),
                (-30.0 * dq + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t * t)
                    / (2.0 * t.powi(4)),
                (12.0 * dq - 6.0 * (v1 + v0) * t - (a0 - a1) * t * t) / (2.0 * t.powi(5)),
            ]
        }
        (Some((v0, v1)), None) => {
            let dq = b.q - a.q;
            [
                a.q,
                v0,
                (3.0 * dq - (2.0 * v0 + v1) * t) / (t * t),
                (-2.0 * dq + (v0 + v1) * t) / t.powi(3),
                0.0,
                0.0,
            ]
        }
        _ => [a.q, (b.q - a.q) / t, 0.0, 0.0, 0.0, 0.0],
    };
    polynomial(&c, s)
}

/// `Σ cᵢ sⁱ` and its first two derivatives (Horner).
fn polynomial(c: &[f64; 6], s: f64) -> Sample {
    let (mut q, mut v, mut half_a) = (c[5], 0.0, 0.0);
    for &ci in c[..5].iter().rev() {
        half_a = half_a * s + v;
        v = v * s + q;
        q = q * s + ci;
    }
    Sample {
        q,
        v,
        a: 2.0 * half_a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horner_gives_the_value_and_two_derivatives() {
        // 1 + 2s + 3s² + 4s³ + 5s⁴ + 6s⁵ at s = 0.5
        let c = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let s: f64 = 0.5;
        let q: f64 = (0..6).map(|i| c[i] * s.powi(i as i32)).sum();
        let v: f64 = (1..6).map(|i| i as f64 * c[i] * s.powi(i as i32 - 1)).sum();
        let a: f64 = (2..6)
            .map(|i| (i * (i - 1)) as f64 * c[i] * s.powi(i as i32 - 2))
            .sum();
        let p = polynomial(&c, s);
        assert!((p.q - q).abs() < 1e-12 && (p.v - v).abs() < 1e-12 && (p.a - a).abs() < 1e-12);
    }
}
