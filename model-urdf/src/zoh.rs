//! Exact zero-order-hold discretisation of an affine continuous-time model.
//!
//! With the input held constant over each sampling interval, `u(t) = u_k` on
//! `[k dt, (k+1) dt)`, the affine model `ẋ = A_c x + B_c u + c_c` integrates exactly to
//!
//! ```text
//! x_{k+1} = A_d x_k + B_d u_k + c_d,
//! A_d = e^{A_c dt},   B_d = Γ B_c,   c_d = Γ c_c,   Γ = ∫₀^dt e^{A_c s} ds.
//! ```
//!
//! All three come out of one matrix exponential: the augmented state `z = [x; u; 1]` obeys
//! `ż = M z` exactly (`u` and `1` are constant over the interval), with
//!
//! ```text
//!       ⎡ A_c  B_c  c_c ⎤                  ⎡ A_d  B_d  c_d ⎤
//!   M = ⎢  0    0    0  ⎥ ,   e^{M dt}  =  ⎢  0    I    0  ⎥ .
//!       ⎣  0    0    0  ⎦                  ⎣  0    0    1  ⎦
//! ```
//!
//! For a linearisation at `(x₀, u₀)` with drift `f₀ = f(x₀, u₀)`, `c_c = f₀ − A_c x₀ − B_c u₀`
//! and the result is in **absolute** coordinates: feed it `x_k` and `u_k` as measured and
//! commanded, not deviations. (Since `Γ A_c = A_d − I`, the same model in deviation coordinates
//! `δx = x − x₀`, `δu = u − u₀` reads `δx_{k+1} = A_d δx_k + B_d δu_k + Γ f₀`.) At an
//! equilibrium (`f₀ = 0`) with `x₀ = 0`, `u₀ = 0`, `c_d = 0`.
//!
//! The exponential here is nalgebra's `exp()` (scaling and squaring with Padé approximants of
//! degree 3–13 after Al-Mohy and Higham, ported from SciPy's `expm`); the tests check it
//! against closed forms (double integrator, rotation, the defining series). It allocates; the
//! per-cycle path of a time-varying model uses [`ZohDiscretizer`](crate::ZohDiscretizer)
//! instead (same result, preallocated, see [`crate::expm`]), and the tests hold the two
//! together.

use crate::error::LinearizeError;
use mpc_traits::model::LtiModel;
use nalgebra::{DMatrix, DVector};

/// `(A_d, B_d, c_d)` of [`zoh_discretize`].
pub type ZohMatrices = (DMatrix<f64>, DMatrix<f64>, DVector<f64>);

/// Discretises `ẋ = a x + b u + c` exactly for a zero-order hold of `dt` seconds.
/// Returns `(A_d, B_d, c_d)`.
///
/// Refuses a `dt` that is not positive and finite ([`LinearizeError::InvalidSamplingTime`]),
/// an `a` that is not square or a `b`, `c` with another number of rows
/// ([`ModelError::Shape`](mpc_traits::ModelError::Shape) naming `A`, `B` or `c`), a
/// non-finite entry ([`ModelError::NonFinite`](mpc_traits::ModelError::NonFinite), with its
/// row and column) and a non-finite result ([`LinearizeError::NonFiniteExponential`]).
/// Allocates (setup time): nalgebra's `exp()` of the `(nx + nu + 1)`-square augmented matrix,
/// dense products of `O((nx + nu + 1)³)` each.
pub fn zoh_discretize(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DVector<f64>,
    dt: f64,
) -> Result<ZohMatrices, LinearizeError> {
    check_sampling_time(dt)?;
    let (nx, nu) = (a.nrows(), b.ncols());
    shape_check("A", a, nx, nx)?;
    shape_check("B", b, nx, nu)?;
    if c.len() != nx {
        return Err(mpc_traits::ModelError::Shape {
            name: "c",
            expected_rows: nx,
            expected_cols: 1,
            rows: c.len(),
            cols: 1,
        }
        .into());
    }
    for (name, m) in [
        ("A", a.as_slice()),
        ("B", b.as_slice()),
        ("c", c.as_slice()),
    ] {
        if let Some(k) = m.iter().position(|x| !x.is_finite()) {
            let rows = if name == "c" { nx } else { nx.max(1) };
            return Err(mpc_traits::ModelError::NonFinite {
                name,
                row: k % rows,
                col: k / rows,
            }
            .into());
        }
    }
    let size = nx + nu + 1;
    let mut m = DMatrix::zeros(size, size);
    m.view_mut((0, 0), (nx, nx)).copy_from(&(a * dt));
    m.view_mut((0, nx), (nx, nu)).copy_from(&(b * dt));
    m.view_mut((0, nx + nu), (nx, 1)).copy_from(&(c * dt));
    let e = m.exp();
    if e.iter().any(|x| !x.is_finite()) {
        return Err(LinearizeError::NonFiniteExponential { dt });
    }
    Ok((
        e.view((0, 0), (nx, nx)).into_owned(),
        e.view((0, nx), (nx, nu)).into_owned(),
        e.column(nx + nu).rows(0, nx).into_owned(),
    ))
}

/// A sampling time must be a positive finite number of seconds.
pub(crate) fn check_sampling_time(dt: f64) -> Result<(), LinearizeError> {
    if dt > 0.0 && dt.is_finite() {
        Ok(())
    } else {
        Err(LinearizeError::InvalidSamplingTime { dt })
    }
}

fn shape_check(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LinearizeError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(mpc_traits::ModelError::Shape {
            name,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        }
        .into());
    }
    Ok(())
}

/// The discrete-time affine model `x_{k+1} = A_d x_k + B_d u_k + c_d` (absolute coordinates,
/// interleaved state) from a zero-order-hold discretisation.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLinearization {
    /// Sampling time (s).
    pub dt: f64,
    /// `A_d`, `2n × 2n`.
    pub a: DMatrix<f64>,
    /// `B_d`, `2n × n`.
    pub b: DMatrix<f64>,
    /// `c_d`, length `2n`.
    pub c: DVector<f64>,
    /// The operating-point state the model was linearised at.
    pub x0: DVector<f64>,
    /// The operating-point input.
    pub u0: DVector<f64>,
}

impl DiscreteLinearization {
    /// One step of the model. Allocates, `O(n²)`; panics if `x` or `u` has the wrong length.
    pub fn predict(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.a * x + &self.b * u + &self.c
    }

    /// The model as mpc-traits' [`LtiModel`], ready for the MPC formulations; refuses what
    /// [`LtiModel::new`] refuses ([`LinearizeError::Model`]). Allocates (copies the matrices).
    pub fn to_lti_model(&self) -> Result<LtiModel, LinearizeError> {
        Ok(LtiModel::new(
            self.a.clone(),
            self.b.clone(),
            self.c.clone(),
        )?)
    }

    /// The model as the controller configuration's YAML keys `A_data`, `B_data` (row-major)
    /// and `c_data`, with a comment naming the operating point. Every number is written with
    /// Rust's shortest round-trip formatting, so reading it back gives the same `f64`s.
    /// Allocates, `O(n²)`.
    pub fn yaml_fragment(&self) -> String {
        let list = |v: &mut dyn Iterator<Item = f64>| {
            let items: Vec<String> = v.map(|x| format!("{x:?}")).collect();
            format!("[{}]", items.join(", "))
        };
        let (nx, nu) = (self.a.nrows(), self.b.ncols());
        let mut a_rows = (0..nx).flat_map(|r| (0..nx).map(move |c| (r, c)));
        let mut b_rows = (0..nx).flat_map(|r| (0..nu).map(move |c| (r, c)));
        format!(
            "# Zero-order-hold model, dt = {dt:?} s, linearised at x0 = {x0}, u0 = {u0}\n\
             # x_(k+1) = A x_k + B u_k + c, state interleaved [q1, qd1, q2, qd2, ...]\n\
             A_data: {a}\nB_data: {b}\nc_data: {c}\n",
            dt = self.dt,
            x0 = list(&mut self.x0.iter().copied()),
            u0 = list(&mut self.u0.iter().copied()),
            a = list(&mut a_rows.by_ref().map(|(r, c)| self.a[(r, c)])),
            b = list(&mut b_rows.by_ref().map(|(r, c)| self.b[(r, c)])),
            c = list(&mut self.c.iter().copied()),
        )
    }
}
