//! Plant-side realism: what the simulated robot has and the controller's model does not, and
//! what its sensors do to the state they report. Two optional parts of the `sim:` section:
//!
//! ```yaml
//! sim:
//!   plant:                   # the plant's truth (the prediction model keeps the URDF's)
//!     link_mass_scale: 1.2   # every link's mass and inertia × 1.2
//!     payload: { mass: 2.0, at: [0.0, 0.0, 0.1] }  # a point mass fixed to the last link
//!                                                  # (m, in its frame)
//!     coulomb_friction: [0.05, 0.05]   # N·m per joint, smoothed over friction_velocity_scale
//!     friction_velocity_scale: 0.001   # rad/s
//!     viscous_friction: [0.0, 0.0]     # N·m·s/rad per joint, on top of the URDF damping
//!     disturbance: { effort: [0.3, 0.0], start: 5.0 }  # an external torque from t = start
//!                                                      # (0: constant)
//!   sensors:
//!     position_resolution: 0.0     # rad per encoder count (0 = exact positions)
//!     velocity_noise: 0.01         # σ of white Gaussian noise on each velocity, rad/s
//!     delay_steps: 0               # the state read is k physics steps old
//!     seed: 1                      # of the noise (the same seed, the same run)
//! ```
//!
//! Every key is optional and defaults to "none" (scale 1, no payload, no friction, no
//! disturbance, exact and immediate sensors). The plant part changes the plant's
//! [`RigidBodyModel`] ([`PlantErrors::apply`]) and sets the external effort at the start of
//! each controller cycle, held over its physics steps
//! ([`crate::plant::Plant::set_external_effort`]); the sensor part is applied by the simulated
//! hardware's `read` ([`Sensors`]). The run log and its bag record the plant's true state.

use model_urdf::spatial::BodyInertia;
use model_urdf::{CoulombFriction, DynamicsError, RigidBodyModel};
use nalgebra::Vector3;
use serde::Deserialize;

/// An unmodelled point mass fixed to the last link.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// kg.
    pub mass: f64,
    /// Where, in the last link's frame (m). Default: the link's own centre of mass.
    #[serde(default)]
    pub at: Option<[f64; 3]>,
}

/// An external torque on the joints from `start` on.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// N·m per joint.
    pub effort: Vec<f64>,
    /// From this time on (s): from the first controller cycle starting at or after it; 0 = a
    /// constant disturbance.
    #[serde(default)]
    pub start: f64,
}

/// `sim.plant`: the plant's differences from the model.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantErrors {
    /// Every link's mass and rotational inertia times this.
    pub link_mass_scale: f64,
    /// A point mass on the last link.
    pub payload: Option<Payload>,
    /// Coulomb friction per joint (N·m; empty = none).
    pub coulomb_friction: Vec<f64>,
    /// The speed over which the Coulomb friction builds up (`τ_c tanh(q̇ / v)`), rad/s.
    pub friction_velocity_scale: f64,
    /// Viscous friction per joint added to the URDF damping (N·m·s/rad; empty = none).
    pub viscous_friction: Vec<f64>,
    /// An external torque.
    pub disturbance: Option<Disturbance>,
}

impl Default for PlantErrors {
    fn default() -> Self {
        Self {
            link_mass_scale: 1.0,
            payload: None,
            coulomb_friction: Vec::new(),
            friction_velocity_scale: 1e-3,
            viscous_friction: Vec::new(),
            disturbance: None,
        }
    }
}

/// `sim.sensors`: what the state interfaces report.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSettings {
    /// Encoder resolution (rad per count); positions are rounded to it. 0 = exact.
    pub position_resolution: f64,
    /// σ of the Gaussian noise on each velocity (rad/s). 0 = exact.
    pub velocity_noise: f64,
    /// The state read is this many physics steps old.
    pub delay_steps: usize,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorSettings {
    fn default() -> Self {
        Self {
            position_resolution: 0.0,
            velocity_noise: 0.0,
            delay_steps: 0,
            seed: 1,
        }
    }
}

/// The largest measurement delay accepted (physics steps).
pub const MAX_DELAY_STEPS: usize = 10_000;

/// A field of `sim.plant` / `sim.sensors` with a bad value: (path, message).
pub type RealismError = (String, String);

fn non_negative_list(field: &str, v: &[f64], dof: usize) -> Result<(), RealismError> {
    if !v.is_empty() && v.len() != dof {
        return Err((
            field.into(),
            format!(
                "expected {dof} values (one per joint) or none, got {}",
                v.len()
            ),
        ));
    }
    match v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        Some(i) => Err((
            format!("{field}[{i}]"),
            format!("must be finite and ≥ 0, got {}", v[i]),
        )),
        None => Ok(()),
    }
}

fn finite_at_least(field: &str, v: f64, min: f64, strict: bool) -> Result<(), RealismError> {
    let ok = v.is_finite() && if strict { v > min } else { v >= min };
    if ok {
        Ok(())
    } else {
        let rel = if strict { ">" } else { "≥" };
        Err((
            field.into(),
            format!("must be finite and {rel} {min}, got {v}"),
        ))
    }
}

impl PlantErrors {
    /// True when the plant is the model's.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every value for a robot of `dof` joints: a mass scale or friction velocity
    /// scale that is not finite and positive, a payload mass or friction that is negative or
    /// not finite, a payload position or disturbance effort that is not finite, a list of the
    /// wrong length (friction: `dof` values or none; the disturbance: `dof`) and a start that
    /// is negative or not finite are refused as `(field path, message)`, the path naming the
    /// entry (`sim.plant.coulomb_friction[1]`).
    pub fn validate(&self, dof: usize) -> Result<(), RealismError> {
        finite_at_least("sim.plant.link_mass_scale", self.link_mass_scale, 0.0, true)?;
        if let Some(p) = &self.payload {
            finite_at_least("sim.plant.payload.mass", p.mass, 0.0, false)?;
            if p.at.is_some_and(|a| a.iter().any(|x| !x.is_finite())) {
                return Err(("sim.plant.payload.at".into(), "must be finite".into()));
            }
        }
        non_negative_list("sim.plant.coulomb_friction", &self.coulomb_friction, dof)?;
        non_negative_list("sim.plant.viscous_friction", &self.viscous_friction, dof)?;
        finite_at_least(
            "sim.plant.friction_velocity_scale",
            self.friction_velocity_scale,
            0.0,
            true,
        )?;
        if let Some(d) = &self.disturbance {
            if d.effort.len() != dof {
                return Err((
                    "sim.plant.disturbance.effort".into(),
                    format!(
                        "expected {dof} values (one per joint), got {}",
                        d.effort.len()
                    ),
                ));
            }
            if let Some(i) = d.effort.iter().position(|x| !x.is_finite()) {
                return Err((
                    format!("sim.plant.disturbance.effort[{i}]"),
                    "must be finite".into(),
                ));
            }
            finite_at_least("sim.plant.disturbance.start", d.start, 0.0, false)?;
        }
        Ok(())
    }

    /// The plant's model: `model` with the masses scaled (mimic bodies too), the payload
    /// added to the last link, the friction set (smooth Coulomb friction when any is
    /// positive); `model` itself when [`is_none`](Self::is_none). Refuses what
    /// `RigidBodyModel::with_gravity` and `with_coulomb_friction` refuse. Allocates (setup
    /// time): a copy of the chain and a new model.
    pub fn apply(&self, model: &RigidBodyModel) -> Result<RigidBodyModel, DynamicsError> {
        if self.is_none() {
            return Ok(model.clone());
        }
        let mut chain = model.chain().clone();
        let s = self.link_mass_scale;
        let scale = |b: &mut BodyInertia| {
            b.mass *= s;
            b.inertia_com *= s;
        };
        chain.joints.iter_mut().for_each(|j| scale(&mut j.body));
        chain
            .mimics
            .iter_mut()
            .for_each(|m| scale(&mut m.joint.body));
        if let (Some(p), Some(last)) = (&self.payload, chain.joints.last_mut()) {
            let at = p.at.map(Vector3::from).unwrap_or(last.body.com);
            let point = BodyInertia {
                mass: p.mass,
                com: at,
                inertia_com: nalgebra::Matrix3::zeros(),
            };
            last.body = last.body.combine(&point);
        }
        for (i, j) in chain.joints.iter_mut().enumerate() {
            j.dynamics.friction = self.coulomb_friction.get(i).copied().unwrap_or(0.0);
            j.dynamics.damping += self.viscous_friction.get(i).copied().unwrap_or(0.0);
        }
        let coulomb = if self.coulomb_friction.iter().any(|&f| f > 0.0) {
            CoulombFriction::Smooth {
                velocity_scale: self.friction_velocity_scale,
            }
        } else {
            CoulombFriction::Ignored
        };
        RigidBodyModel::new(chain)
            .with_gravity(model.gravity())?
            .with_coulomb_friction(coulomb)
    }

    /// The external torque at time `t` into `out` (zeros before the start or without one;
    /// `out` entries beyond the disturbance's stay zero). No allocation.
    pub fn disturbance_at(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        if let Some(d) = &self.disturbance {
            if t >= d.start {
                for (o, e) in out.iter_mut().zip(&d.effort) {
                    *o = *e;
                }
            }
        }
    }
}

impl SensorSettings {
    /// True when the sensors report the true state at once.
    pub fn is_none(&self) -> bool {
        self.position_resolution == 0.0 && self.velocity_noise == 0.0 && self.delay_steps == 0
    }

    /// Checks every value: a resolution or noise that is negative or not finite, and a delay
    /// above [`MAX_DELAY_STEPS`], are refused as `(field path, message)`.
    pub fn validate(&self) -> Result<(), RealismError> {
        finite_at_least(
            "sim.sensors.position_resolution",
            self.position_resolution,
            0.0,
            false,
        )?;
        finite_at_least(
            "sim.sensors.velocity_noise",
            self.velocity_noise,
            0.0,
            false,
        )?;
        if self.delay_steps > MAX_DELAY_STEPS {
            return Err((
                "sim.sensors.delay_steps".into(),
                format!(
                    "must be at most {MAX_DELAY_STEPS}, got {}",
                    self.delay_steps
                ),
            ));
        }
        Ok(())
    }
}

/// A seeded source of standard normal numbers (xorshift64* and Box–Muller): the same seed
/// gives the same sequence, with no state from the OS or a global generator. No allocation.
#[derive(Debug, Clone)]
pub struct GaussianNoise {
    state: u64,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A generator from `seed` (any value, 0 included: the seed is mixed by splitmix64
    /// first).
    pub fn new(seed: u64) -> Self {
        // splitmix64 of the seed, so that nearby seeds give unrelated streams.
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        Self {
            state: if z == 0 { 0x2545_F491_4F6C_DD1D } else { z },
            spare: None,
        }
    }

    /// A uniform number in (0, 1].
    fn uniform(&mut self) -> f64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        let bits = x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// A standard normal number.
    pub fn next_normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = std::f64::consts::TAU * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// The sensors between the plant and the state interfaces: a delay line of the true state
/// (one entry per physics step), encoder quantisation and velocity noise. Allocation-free
/// after [`new`](Self::new).
#[derive(Debug, Clone)]
pub struct Sensors {
    settings: SensorSettings,
    /// `delay_steps + 1` interleaved states, `head` the newest.
    ring: Vec<Vec<f64>>,
    head: usize,
    noise: GaussianNoise,
}

impl Sensors {
    /// Sensors for `settings`, the delay line filled with the initial state `x0`
    /// (interleaved `[q₁, q̇₁, …]`). Allocates `delay_steps + 1` states.
    pub fn new(settings: SensorSettings, x0: &[f64]) -> Self {
        Self {
            ring: vec![x0.to_vec(); settings.delay_steps + 1],
            head: 0,
            noise: GaussianNoise::new(settings.seed),
            settings,
        }
    }

    /// Records the true state after a physics step. No allocation; panics if `x` is not as
    /// long as `x0` was.
    pub fn record(&mut self, x: &[f64]) {
        self.head = (self.head + 1) % self.ring.len();
        self.ring[self.head].copy_from_slice(x);
    }

    /// What the sensors report now into `out`: the state `delay_steps` steps old, positions
    /// rounded to the encoder resolution, velocities with noise (a new sample each call). No
    /// allocation; panics if `out` is not as long as `x0` was.
    pub fn measure(&mut self, out: &mut [f64]) {
        // The oldest entry: the one after the newest.
        let oldest = (self.head + 1) % self.ring.len();
        out.copy_from_slice(&self.ring[oldest]);
        let (res, sigma) = (
            self.settings.position_resolution,
            self.settings.velocity_noise,
        );
        for pair in out.chunks_exact_mut(2) {
            if res > 0.0 {
                pair[0] = (pair[0] / res).round() * res;
            }
            if sigma > 0.0 {
                pair[1] += sigma * self.noise.next_normal();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_is_seeded_and_standard_normal() {
        let mut a = GaussianNoise::new(7);
        let mut b = GaussianNoise::new(7);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let x = a.next_normal();
            assert_eq!(x, b.next_normal());
            sum += x;
            sq += x * x;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
        assert_ne!(
            GaussianNoise::new(8).next_normal(),
            GaussianNoise::new(7).next_normal()
        );
    }

    #[test]
    fn sensors_delay_quantise_and_add_noise() {
        let settings = SensorSettings {
            position_resolution: 0.01,
            velocity_noise: 0.0,
            delay_steps: 2,
            seed: 1,
        };
        let mut s = Sensors::new(settings, &[0.0, 0.0]);
        let mut out = [0.0; 2];
        for k in 1..=5u32 {
            s.record(&[0.1234 * f64::from(k), f64::from(k)]);
            s.measure(&mut out);
            // Two steps old (the initial state before that).
            let old = f64::from(k.saturating_sub(2));
            assert!((out[0] - (0.1234_f64 * old / 0.01).round() * 0.01).abs() < 1e-12);
            assert_eq!(out[1], old);
        }
        let mut noisy = Sensors::new(
            SensorSettings {
                velocity_noise: 0.01,
                ..SensorSettings::default()
            },
            &[0.0, 0.0],
        );
        noisy.measure(&mut out);
        assert!(out[1] != 0.0 && out[1].abs() < 0.1);
        assert_eq!(out[0], 0.0);
    }

    #[test]
    fn bad_values_name_the_field() {
        let p = PlantErrors {
            link_mass_scale: 0.0,
            ..PlantErrors::default()
        };
        assert_eq!(p.validate(2).unwrap_err().0, "sim.plant.link_mass_scale");
        let p = PlantErrors {
            coulomb_friction: vec![0.05, -1.0],
            ..PlantErrors::default()
        };
        assert_eq!(
            p.validate(2).unwrap_err().0,
            "sim.plant.coulomb_friction[1]"
        );
        let p = PlantErrors {
            disturbance: Some(Disturbance {
                effort: vec![0.3],
                start: 5.0,
            }),
            ..PlantErrors::default()
        };
        assert_eq!(p.validate(2).unwrap_err().0, "sim.plant.disturbance.effort");
        let s = SensorSettings {
            velocity_noise: f64::NAN,
            ..SensorSettings::default()
        };
        assert_eq!(s.validate().unwrap_err().0, "sim.sensors.velocity_noise");
    }

    fn rrbot() -> RigidBodyModel {
        RigidBodyModel::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap()
    }

    #[test]
    fn heavier_links_scale_the_mass_matrix_and_gravity_and_a_payload_adds_its_weight() {
        let model = rrbot();
        let q = [0.3, -0.2];
        let mut ws = model.workspace();
        let (mut m, mut g) = (nalgebra::DMatrix::zeros(2, 2), [0.0; 2]);
        model.mass_matrix(&mut ws, &q, &mut m).unwrap();
        model.gravity_torques(&mut ws, &q, &mut g).unwrap();
        let heavy = PlantErrors {
            link_mass_scale: 1.2,
            ..PlantErrors::default()
        }
        .apply(&model)
        .unwrap();
        let (mut mh, mut gh) = (nalgebra::DMatrix::zeros(2, 2), [0.0; 2]);
        heavy.mass_matrix(&mut ws, &q, &mut mh).unwrap();
        heavy.gravity_torques(&mut ws, &q, &mut gh).unwrap();
        assert!((&mh - &m * 1.2).norm() < 1e-12 * m.norm());
        assert!((gh[0] - 1.2 * g[0]).abs() < 1e-12 && (gh[1] - 1.2 * g[1]).abs() < 1e-12);
        // 1 kg at 1 m along the last link's z axis, the arm upright but for joint 2 at
        // 90°: joint 2 carries its weight on a 1 m lever (the sign is the model's convention).
        let payload = PlantErrors {
            payload: Some(Payload {
                mass: 1.0,
                at: Some([0.0, 0.0, 1.0]),
            }),
            ..PlantErrors::default()
        }
        .apply(&model)
        .unwrap();
        let q = [0.0, std::f64::consts::FRAC_PI_2];
        model.gravity_torques(&mut ws, &q, &mut g).unwrap();
        let mut gp = [0.0; 2];
        payload.gravity_torques(&mut ws, &q, &mut gp).unwrap();
        assert!(
            ((gp[1] - g[1]).abs() - 9.81).abs() < 1e-9,
            "{gp:?} vs {g:?}"
        );
        // Friction lands in the joints' dynamics, modelled smooth.
        let rough = PlantErrors {
            coulomb_friction: vec![0.05, 0.05],
            viscous_friction: vec![0.1, 0.0],
            ..PlantErrors::default()
        }
        .apply(&model)
        .unwrap();
        assert_eq!(rough.chain().joints[0].dynamics.friction, 0.05);
        assert!((rough.joint_damping(0) - model.joint_damping(0) - 0.1).abs() < 1e-12);
        assert!(matches!(
            rough.coulomb_friction(),
            CoulombFriction::Smooth { .. }
        ));
    }

    #[test]
    fn a_step_disturbance_starts_at_its_time() {
        let p = PlantErrors {
            disturbance: Some(Disturbance {
                effort: vec![0.3, 0.0],
                start: 5.0,
            }),
            ..PlantErrors::default()
        };
        let mut out = [9.0; 2];
        p.disturbance_at(4.999, &mut out);
        assert_eq!(out, [0.0, 0.0]);
        p.disturbance_at(5.0, &mut out);
        assert_eq!(out, [0.3, 0.0]);
    }
}
