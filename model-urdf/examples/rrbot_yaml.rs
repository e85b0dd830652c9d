//! Prints the RRBot's discrete model as the controller configuration's `A_data`, `B_data`
//! and `c_data` keys, linearised upright at rest with a 10 ms zero-order hold:
//!
//! ```text
//! cargo run -p model-urdf --example rrbot_yaml [-- Q1 Q2 DT]
//! ```

use model_urdf::{DerivativeMethod, RigidBodyModel};

const RRBOT_URDF: &str = include_str!("../../rrbot/description/rrbot.urdf");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let (q, dt) = match args.as_slice() {
        [] => ([0.0, 0.0], 0.01),
        [q1, q2] => ([*q1, *q2], 0.01),
        [q1, q2, dt] => ([*q1, *q2], *dt),
        _ => return Err("usage: rrbot_yaml [Q1 Q2 [DT]]".into()),
    };
    let model = RigidBodyModel::from_urdf_str(RRBOT_URDF)?;
    let discrete = model
        .linearize_static_hold(&q, DerivativeMethod::Analytic)?
        .discretize(dt)?;
    print!("{}", discrete.yaml_fragment());
    Ok(())
}
