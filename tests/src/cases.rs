//! Random MPC problems shared by the agreement tests (`backends_agree`, `riccati_agree`).

use crate::Rng;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use nalgebra::DMatrix;

/// One random problem and the data of its first cycle.
#[derive(Debug, Clone)]
pub struct Case {
    /// The prediction model (LTI, no affine term).
    pub model: LtiModel,
    /// Horizon, weights and bounds.
    pub spec: MpcSpec,
    /// Measured state of the first cycle.
    pub x0: Vec<f64>,
    /// A trajectory reference, `N · nx`.
    pub reference: Vec<f64>,
    /// The last applied input.
    pub u_prev: Vec<f64>,
    /// Control period / dt (the first rate row's scale): at, above or below 1.
    pub first_step_scale: f64,
}

/// Random controllable systems (scaled random A with spectral radius around 1, random B),
/// random weights, bounds (odd states soft), a start inside the hard bounds, a control period
/// from a tenth of the prediction step to twice it.
pub fn random_case(seed: u64, nx: usize, nu: usize, n: usize, terminal: u8) -> Case {
    let mut g = Rng::new(seed);
    let mut a = DMatrix::from_fn(nx, nx, |_, _| g.uniform());
    let rho = a
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    a *= g.range(0.8, 1.1) / rho.max(1e-3);
    let b = DMatrix::from_fn(nx, nu, |_, _| g.uniform());
    let model = LtiModel::linear(a, b).unwrap();
    let hi: Vec<f64> = (0..nx).map(|_| g.range(1.0, 3.0)).collect();
    let umax: Vec<f64> = (0..nu).map(|_| g.range(0.5, 2.0)).collect();
    let rate: Vec<f64> = (0..nu).map(|_| g.range(0.2, 1.0)).collect();
    let spec = MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx).map(|_| g.range(0.1, 10.0)).collect(),
            r: (0..nu).map(|_| g.range(0.1, 1.0)).collect(),
            s: (0..nu).map(|_| g.range(0.0, 1.0)).collect(),
        },
        terminal: match terminal {
            0 => TerminalCost::None,
            1 => TerminalCost::ScaledQ(5.0),
            _ => TerminalCost::Dare,
        },
        state_lower: hi.iter().map(|h| -h).collect(),
        state_upper: hi.clone(),
        soft_indices: (0..nx).filter(|i| i % 2 == 1).collect(),
        slack: SlackPenalty {
            rho1: 50.0,
            rho2: 5.0,
        },
        input_lower: umax.iter().map(|u| -u).collect(),
        input_upper: umax.clone(),
        delta_lower: rate.iter().map(|r| -r).collect(),
        delta_upper: rate,
        general: Default::default(),
    };
    Case {
        x0: hi.iter().map(|h| g.range(-0.6, 0.6) * h).collect(),
        reference: (0..nx * n).map(|_| g.range(-1.0, 1.0)).collect(),
        u_prev: umax.iter().map(|u| g.range(-0.9, 0.9) * u).collect(),
        first_step_scale: match g.range(0.0, 3.0) {
            s if s < 1.0 => 1.0,
            s if s < 2.0 => g.range(0.1, 1.0),
            _ => g.range(1.0, 2.0),
        },
        model,
        spec,
    }
}

/// Puts every box of `c` out of the way (±1e6 on the states, inputs and input moves), so that a
/// change of the cost moves the plan of every solver.
pub fn widen_bounds(c: &mut Case) {
    let s = &mut c.spec;
    for v in [&mut s.input_lower, &mut s.delta_lower, &mut s.state_lower] {
        v.iter_mut().for_each(|b| *b = -1e6);
    }
    for v in [&mut s.input_upper, &mut s.delta_upper, &mut s.state_upper] {
        v.iter_mut().for_each(|b| *b = 1e6);
    }
}
