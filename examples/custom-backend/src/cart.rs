//! A user-defined prediction model: a cart on a rail with viscous friction.

use mpc_traits::model::{ModelBase, Stage};
use mpc_traits::ConfigError;
use nalgebra::{DMatrix, DVector};

/// A cart of mass `m` on a rail with viscous friction `b`, pushed by a force `u`:
///
/// ```text
/// ṗ = v,   v̇ = (u − b·v) / m,   state x = [p, v], input u = [force]
/// ```
///
/// discretised exactly (zero-order hold over `dt`). With `a = b/m` and `g = (1 − e^{−a·dt})/a`:
///
/// ```text
/// A = [1, g; 0, e^{−a·dt}],   B = [(dt − g)/(a·m); g/m]
/// ```
///
/// and, without friction (`b = 0`), the double integrator `A = [1, dt; 0, 1]`,
/// `B = [dt²/(2m); dt/m]`.
///
/// ```
/// use custom_backend::Cart;
/// use mpc_traits::model::ModelBase;
/// let cart = Cart::new(2.0, 0.0, 0.1).unwrap();
/// let s = cart.stage(0);
/// assert_eq!((s.a[(0, 1)], s.b[(1, 0)]), (0.1, 0.05));
/// ```
#[derive(Debug, Clone)]
pub struct Cart {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DVector<f64>,
}

fn check(field: &str, value: f64, allow_zero: bool) -> Result<(), ConfigError> {
    let ok = value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0));
    if ok {
        Ok(())
    } else {
        let bound = if allow_zero { "≥ 0" } else { "> 0" };
        Err(ConfigError::new(
            field,
            format!("must be a finite number {bound}, got {value}"),
        ))
    }
}

impl Cart {
    /// The cart of `mass` (kg) with viscous `friction` (N·s/m), sampled every `dt` (s).
    /// Errors name the argument that is not a finite positive number (friction may be 0).
    pub fn new(mass: f64, friction: f64, dt: f64) -> Result<Self, ConfigError> {
        check("mass", mass, false)?;
        check("friction", friction, true)?;
        check("dt", dt, false)?;
        let rate = friction / mass;
        let (g, decay, b_p) = if rate == 0.0 {
            (dt, 1.0, dt * dt / (2.0 * mass))
        } else {
            // 1 − e^{−a·dt} without cancellation for small a·dt.
            let g = -(-rate * dt).exp_m1() / rate;
            (g, (-rate * dt).exp(), (dt - g) / (rate * mass))
        };
        Ok(Self {
            a: DMatrix::from_row_slice(2, 2, &[1.0, g, 0.0, decay]),
            b: DMatrix::from_row_slice(2, 1, &[b_p, g / mass]),
            c: DVector::zeros(2),
        })
    }

    /// One exact step of the cart from `x` under the force `u` (the simulated plant).
    pub fn step(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        let (a, b) = (&self.a, &self.b);
        [
            a[(0, 0)] * x[0] + a[(0, 1)] * x[1] + b[(0, 0)] * u,
            a[(1, 0)] * x[0] + a[(1, 1)] * x[1] + b[(1, 0)] * u,
        ]
    }
}

impl ModelBase for Cart {
    fn nx(&self) -> usize {
        2
    }
    fn nu(&self) -> usize {
        1
    }
    fn stage(&self, _k: usize) -> Stage<'_> {
        Stage {
            a: &self.a,
            b: &self.b,
            c: &self.c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact discretisation against a fine explicit integration of the ODE.
    #[test]
    fn zoh_matches_the_integrated_dynamics() {
        let (m, b, dt) = (1.5, 0.8, 0.05);
        let cart = Cart::new(m, b, dt).unwrap();
        let (x0, u) = ([0.3, -0.2], 2.0);
        let (mut p, mut v) = (x0[0], x0[1]);
        let steps = 100_000;
        let h = dt / steps as f64;
        for _ in 0..steps {
            // Midpoint rule.
            let vm = v + 0.5 * h * (u - b * v) / m;
            p += h * vm;
            v += h * (u - b * vm) / m;
        }
        let x1 = cart.step(x0, u);
        assert!(
            (x1[0] - p).abs() < 1e-9 && (x1[1] - v).abs() < 1e-9,
            "{x1:?} vs [{p}, {v}]"
        );
    }

    #[test]
    fn bad_arguments_are_named() {
        assert_eq!(Cart::new(0.0, 1.0, 0.1).unwrap_err().field, "mass");
        assert_eq!(Cart::new(1.0, -1.0, 0.1).unwrap_err().field, "friction");
        assert_eq!(Cart::new(1.0, 1.0, f64::NAN).unwrap_err().field, "dt");
    }
}
