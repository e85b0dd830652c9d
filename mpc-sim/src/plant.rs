//! The simulated robot: an arm's nonlinear rigid-body dynamics from its URDF, integrated
//! with RK4 at a fixed physics step (the scenario's `sim.physics_rate`, 1 kHz in the arm and
//! RRBot defaults), substepped where the joint damping is stiff.
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + g(q) + D q̇ = τ,    τ = sat(τ_cmd, ±τ_max)
//! ```
//!
//! `D` is the URDF joint damping (0.7 N·m·s/rad on both RRBot joints), gravity is on, and the
//! effort is saturated at the URDF `<limit effort>`: that is what the drive can do, so a
//! larger command is cut there — counted in [`Plant::saturations`], never silently. The
//! effort is held constant over each physics step (zero-order hold, as a drive between two
//! commands).
//!
//! **Stiff damping.** Damping on a light joint is fast: xArm7's last joint (≈ 10⁻⁴ kg m²,
//! 2 N m s/rad) relaxes its velocity at `λ ≈ 1.5·10⁴ s⁻¹`, the Z1's at `≈ 3.3·10³ s⁻¹`,
//! and explicit RK4 is stable only for `h λ < 2.79` — below 0.19 ms and 0.84 ms, not at
//! 1 ms.
//! Each physics step therefore bounds `λ ≥ λ_max(M⁻¹ D)` at the current configuration
//! ([`RigidBodyModel::damping_rate_bound`]) and splits the step into
//! `⌈h λ / `[`MAX_STEP_TIMES_RATE`]`⌉` equal RK4 substeps: plain RK4 (one substep, results
//! unchanged) on a gently damped arm such as the RRBot, and stable, fourth-order accurate
//! integration on the stiff ones ([`Plant::substeps`] tells how many the last step took).
//!
//! The URDF position limits (`<limit lower upper>`, ±π on the RRBot) are **joint stops**, as
//! Gazebo enforces joint limits: a joint that would pass one after a step is put on it and
//! its velocity into the stop is removed by an impulse through the mass matrix (an inelastic
//! contact; it can move away freely, and the other joint feels the impact through `M`, see
//! [`crate::joint_stops`]). Each arrival at a stop is counted in [`Plant::stop_hits`].
//! Nothing here allocates after [`Plant::new`].

use crate::joint_stops::JointStops;
use model_urdf::{rk4_step, DynamicsError, DynamicsWorkspace, RigidBodyModel, Rk4Workspace};
use nalgebra::DMatrix;
use thiserror::Error;

/// The largest `substep × damping-rate bound`: well inside RK4's real-axis stability limit
/// (2.79) and accurate there (the damped mode's one-step factor is within 2 % of `e^{−hλ}`).
pub const MAX_STEP_TIMES_RATE: f64 = 1.0;

/// More substeps than this per physics step are refused as a modelling error (a damping
/// rate above ~10⁶ s⁻¹ at 1 ms: a massless joint with damping).
pub const MAX_SUBSTEPS: usize = 1000;

/// Why a plant could not be built or stepped.
#[derive(Debug, Error)]
pub enum PlantError {
    /// The URDF states no effort limit for a joint: the hardware limit is unknown.
    #[error("joint `{joint}` has no effort limit in the URDF (<limit effort=...>); the simulated drive needs one")]
    NoEffortLimit {
        /// Joint name.
        joint: String,
    },
    /// A vector has the wrong length or a non-finite value.
    #[error("{what}: {message}")]
    BadValue {
        /// What was passed.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The physics step is not a finite positive number.
    #[error("physics step must be a finite number > 0 s, got {0}")]
    BadStep(f64),
    /// The dynamics failed (singular mass matrix, non-finite state).
    #[error("plant dynamics: {0}")]
    Dynamics(DynamicsError),
    /// The joint damping is so stiff that a physics step would need more than
    /// [`MAX_SUBSTEPS`] substeps.
    #[error("the joint damping rate bound {rate:.3e} 1/s needs more than {MAX_SUBSTEPS} RK4 substeps per physics step of {step} s (a damped joint with almost no inertia?)")]
    TooStiff {
        /// The damping-rate bound (1/s).
        rate: f64,
        /// The physics step (s).
        step: f64,
    },
}

// `From` by hand, not `#[from]`: the message already shows the inner error, so it must not
// also be its `source()` (the CLI prints the source chain, which would repeat it).
impl From<DynamicsError> for PlantError {
    fn from(e: DynamicsError) -> Self {
        Self::Dynamics(e)
    }
}

/// The nonlinear plant: state, held effort, integrator workspace.
#[derive(Debug, Clone)]
pub struct Plant {
    model: RigidBodyModel,
    ws: Rk4Workspace,
    step: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    effort: Vec<f64>,
    /// An external torque on the joints (`sim.plant.disturbance`), added to the drives'.
    external: Vec<f64>,
    /// `effort + external`, what the dynamics get.
    applied: Vec<f64>,
    effort_limit: Vec<f64>,
    stops: JointStops,
    saturations: u64,
    steps: u64,
    /// Scratch of the stiffness bound.
    bound_ws: DynamicsWorkspace,
    inverse_mass: DMatrix<f64>,
    substeps: usize,
}

fn check(what: &'static str, v: &[f64], n: usize) -> Result<(), PlantError> {
    if v.len() != n {
        return Err(PlantError::BadValue {
            what,
            message: format!("expected {n} values (one per joint), got {}", v.len()),
        });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PlantError::BadValue {
            what,
            message: format!("value {i} is not finite ({})", v[i]),
        });
    }
    Ok(())
}

impl Plant {
    /// A plant at `(q0, qd0)` with zero effort, integrated with physics step `step` seconds.
    /// Refuses a `step` that is not finite and positive ([`PlantError::BadStep`]), a joint
    /// without an effort limit ([`PlantError::NoEffortLimit`], naming it), and initial
    /// positions or velocities of the wrong length, not finite, or (positions) outside the
    /// URDF limits ([`PlantError::BadValue`], naming which and the joint). Allocates
    /// (setup time): workspaces and two `n × n` matrices for `n` joints.
    pub fn new(
        model: RigidBodyModel,
        step: f64,
        q0: &[f64],
        qd0: &[f64],
    ) -> Result<Self, PlantError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(PlantError::BadStep(step));
        }
        let n = model.dof();
        check("initial positions", q0, n)?;
        check("initial velocities", qd0, n)?;
        let effort_limit = model.chain().effort_limits().map_err(|e| match e {
            model_urdf::UrdfError::NoEffortLimit { joint } => PlantError::NoEffortLimit { joint },
            other => PlantError::BadValue {
                what: "effort limits",
                message: other.to_string(),
            },
        })?;
        let stops = JointStops::new(&model);
        if let Some(i) = stops.first_outside(q0) {
            let (lo, hi) = stops.limits(i);
            return Err(PlantError::BadValue {
                what: "initial positions",
                message: format!(
                    "joint {i} starts at {} rad, outside its URDF limits [{lo}, {hi}]",
                    q0[i]
                ),
            });
        }
        Ok(Self {
            ws: Rk4Workspace::new(&model),
            step,
            q: q0.to_vec(),
            qd: qd0.to_vec(),
            effort: vec![0.0; n],
            external: vec![0.0; n],
            applied: vec![0.0; n],
            effort_limit,
            stops,
            saturations: 0,
            steps: 0,
            bound_ws: model.workspace(),
            inverse_mass: DMatrix::zeros(n, n),
            substeps: 1,
            model,
        })
    }

    /// RK4 substeps the last physics step took (1 unless the damping is stiff).
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// The rigid-body model.
    pub fn model(&self) -> &RigidBodyModel {
        &self.model
    }

    /// Physics step (s).
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// Joint positions (rad).
    pub fn position(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities (rad/s).
    pub fn velocity(&self) -> &[f64] {
        &self.qd
    }

    /// The effort being applied (after saturation), N·m.
    pub fn effort(&self) -> &[f64] {
        &self.effort
    }

    /// The drive limits `τ_max` (URDF `<limit effort>`), N·m.
    pub fn effort_limit(&self) -> &[f64] {
        &self.effort_limit
    }

    /// Commands (per joint) that exceeded the drive limit and were cut to it.
    pub fn saturations(&self) -> u64 {
        self.saturations
    }

    /// Arrivals of a joint at one of its stops (URDF position limits).
    pub fn stop_hits(&self) -> u64 {
        self.stops.hits()
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Sets the effort held from now on, saturated at `±τ_max`, each cut counted in
    /// [`saturations`](Self::saturations). A non-finite entry or a wrong length is refused
    /// ([`PlantError::BadValue`], the held effort unchanged); it never reaches the dynamics.
    /// No allocation on success.
    pub fn set_effort(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        check("effort command", tau, self.dof())?;
        for ((held, &cmd), &lim) in self.effort.iter_mut().zip(tau).zip(&self.effort_limit) {
            if cmd.abs() > lim {
                self.saturations += 1;
            }
            *held = cmd.clamp(-lim, lim);
        }
        Ok(())
    }

    /// Sets the external torque on the joints from now on (a disturbance the controller does
    /// not know; not saturated: it is not the drives'). A non-finite entry or a wrong length
    /// is refused ([`PlantError::BadValue`], the torque unchanged). No allocation on success.
    pub fn set_external_effort(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        check("external effort", tau, self.dof())?;
        self.external.copy_from_slice(tau);
        Ok(())
    }

    /// The external torque in force (N·m).
    pub fn external_effort(&self) -> &[f64] {
        &self.external
    }

    /// Advances one physics step under the held effort plus the external torque, resolving
    /// the joint stops. Refuses a step that would need more than [`MAX_SUBSTEPS`] substeps
    /// ([`PlantError::TooStiff`], the state unchanged) and a dynamics failure
    /// ([`PlantError::Dynamics`]: a mass matrix that is not positive definite, a non-finite
    /// state); on the latter the state is that of the last substep that succeeded, with its
    /// positions put on the stops when the contact failed.
    ///
    /// The step is split into [`substeps`](Self::substeps) equal RK4 steps as the damping's
    /// stiffness at the current configuration requires (see the [module docs](self)); the
    /// stops are resolved after each. No allocation; `4 · substeps` forward-dynamics
    /// evaluations (`O(b d + n³)` each for `b` bodies of chain depth `d`, model-urdf) plus one
    /// damping-rate bound, and at a stop the inverse mass matrix ([`crate::joint_stops`]).
    pub fn advance(&mut self) -> Result<(), PlantError> {
        let rate =
            self.model
                .damping_rate_bound(&mut self.bound_ws, &self.q, &mut self.inverse_mass)?;
        let needed = (self.step * rate / MAX_STEP_TIMES_RATE).ceil();
        if needed.is_nan() || needed > MAX_SUBSTEPS as f64 {
            return Err(PlantError::TooStiff {
                rate,
                step: self.step,
            });
        }
        self.substeps = (needed as usize).max(1);
        let h = self.step / self.substeps as f64;
        for ((a, e), x) in self
            .applied
            .iter_mut()
            .zip(&self.effort)
            .zip(&self.external)
        {
            *a = e + x;
        }
        for _ in 0..self.substeps {
            rk4_step(
                &self.model,
                &mut self.ws,
                &mut self.q,
                &mut self.qd,
                &self.applied,
                h,
            )?;
            self.stops.resolve(&self.model, &mut self.q, &mut self.qd)?;
        }
        self.steps += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rrbot() -> RigidBodyModel {
        RigidBodyModel::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap()
    }

    #[test]
    fn efforts_are_saturated_and_counted() {
        let mut p = Plant::new(rrbot(), 1e-3, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
        p.set_effort(&[5.0, -1.0]).unwrap();
        assert_eq!(p.effort(), &[3.0, -1.0]);
        assert_eq!(p.saturations(), 1);
        assert!(p.set_effort(&[f64::NAN, 0.0]).is_err());
        assert_eq!(p.effort(), &[3.0, -1.0]);
    }

    #[test]
    fn upright_arm_falls_without_effort_and_damping_bleeds_energy() {
        // Unstable equilibrium: a small tilt grows.
        let mut p = Plant::new(rrbot(), 1e-3, &[0.01, 0.0], &[0.0, 0.0]).unwrap();
        for _ in 0..1000 {
            p.advance().unwrap();
        }
        assert!(p.position()[0] > 0.05, "q1 = {}", p.position()[0]);
        // Hanging down (q1 = π) is stable: after a long damped run it is at rest near π.
        let mut p = Plant::new(rrbot(), 1e-3, &[3.0, 0.0], &[0.0, 0.0]).unwrap();
        for _ in 0..60_000 {
            p.advance().unwrap();
        }
        assert!((p.position()[0] - std::f64::consts::PI).abs() < 1e-2);
        assert!(p.velocity().iter().all(|v| v.abs() < 1e-2));
    }

    #[test]
    fn joints_stop_at_their_urdf_limits_and_leave_them_freely() {
        // Joint 1 driven hard towards +π: it arrives at the stop, stays on it, never passes.
        let mut p = Plant::new(rrbot(), 1e-3, &[3.0, 0.0], &[4.0, 0.0]).unwrap();
        let upper = p.model().chain().joints[0].limits.upper.unwrap(); // 3.14159 in the URDF
        assert!((upper - std::f64::consts::PI).abs() < 1e-5);
        for _ in 0..200 {
            p.advance().unwrap();
            assert!(p.position()[0] <= upper);
        }
        assert_eq!(p.position()[0], upper);
        assert!(p.velocity()[0] <= 0.0);
        assert_eq!(p.stop_hits(), 1);
        // The impact went through the mass matrix: link 2, which was at rest relative to
        // link 1, swings on (about 5 rad/s), and its swing keeps link 1 pressed on the stop.
        assert!(p.velocity()[1] > 1.0, "{:?}", p.velocity());
        // At rest on the stop and pushed away, it leaves it.
        let mut p = Plant::new(rrbot(), 1e-3, &[upper, 0.0], &[0.0, 0.0]).unwrap();
        p.set_effort(&[-3.0, 0.0]).unwrap();
        for _ in 0..100 {
            p.advance().unwrap();
        }
        assert!(p.position()[0] < upper);
        assert_eq!(p.stop_hits(), 0);
        assert!(Plant::new(rrbot(), 1e-3, &[3.2, 0.0], &[0.0, 0.0]).is_err());
    }
}
