//! Joint stops at the URDF position limits: an inelastic contact resolved through the mass
//! matrix, as a physics engine such as Gazebo's resolves joint-limit constraints.
//!
//! After a physics step, every joint past one of its limits is put back on it. Its velocity
//! into the stop must vanish, and the stop can only push (never pull): for the set `C` of
//! joints on a stop, with `sᵢ = +1` at a lower and `−1` at an upper limit, find impulses
//! `λᵢ` with
//!
//! ```text
//! q̇⁺ = q̇⁻ + M(q)⁻¹ Σᵢ eᵢ λᵢ,
//! sᵢ q̇⁺ᵢ ≥ 0,   sᵢ λᵢ ≥ 0,   λᵢ · q̇⁺ᵢ = 0    (i ∈ C)
//! ```
//!
//! a linear complementarity problem with matrix `(M⁻¹)_CC`, solved by projected Gauss–Seidel
//! (exact in one pass for a single joint, and a few sweeps for two). The impulse acts on the
//! stopped joint's generalised momentum only: `M q̇` changes in component `i` alone, so the
//! other joints' velocities change as the coupling in `M` says (a link stopping at its limit
//! jerks the link beyond it), and kinetic energy can only be lost.
//!
//! Allocates nothing after [`JointStops::new`].

use model_urdf::{DynamicsError, DynamicsWorkspace, RigidBodyModel};
use nalgebra::DMatrix;

/// Projected Gauss–Seidel stops when no impulse changes the velocity by more than this
/// (rad/s), or after [`MAX_SWEEPS`].
const VELOCITY_TOLERANCE: f64 = 1e-12;
/// Sweeps over the stopped joints; two coupled joints converge in a handful.
const MAX_SWEEPS: usize = 100;

/// The stops of every joint, which joints are on one, and the scratch the contact needs.
#[derive(Debug, Clone)]
pub struct JointStops {
    /// `(lower, upper)` per joint (±∞ where the URDF has none).
    limits: Vec<(f64, f64)>,
    /// Per joint: `+1` on the lower stop, `−1` on the upper, `0` free (after the last step).
    side: Vec<f64>,
    /// Accumulated `sᵢ λᵢ ≥ 0` of the current contact.
    push: Vec<f64>,
    hits: u64,
    ws: DynamicsWorkspace,
    inverse_mass: DMatrix<f64>,
}

impl JointStops {
    /// The stops of `model`'s joints from its URDF limits (±∞ where the URDF has none).
    /// Allocates (setup time): an `n × n` matrix for `n` joints.
    pub fn new(model: &RigidBodyModel) -> Self {
        let n = model.dof();
        let limits = model
            .chain()
            .joints
            .iter()
            .map(|j| {
                (
                    j.limits.lower.unwrap_or(f64::NEG_INFINITY),
                    j.limits.upper.unwrap_or(f64::INFINITY),
                )
            })
            .collect();
        Self {
            limits,
            side: vec![0.0; n],
            push: vec![0.0; n],
            hits: 0,
            ws: model.workspace(),
            inverse_mass: DMatrix::zeros(n, n),
        }
    }

    /// `(lower, upper)` of joint `i`; panics if there is no joint `i`.
    pub fn limits(&self, i: usize) -> (f64, f64) {
        self.limits[i]
    }

    /// Arrivals of a joint at one of its stops so far.
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// The first joint of `q` outside its limits, if any (a start state the stops refuse).
    pub fn first_outside(&self, q: &[f64]) -> Option<usize> {
        q.iter()
            .zip(&self.limits)
            .position(|(q, &(lo, hi))| !(lo..=hi).contains(q))
    }

    /// Puts every joint past a stop back on it and applies the contact impulses (module docs).
    /// On error (a mass matrix that is not positive definite) positions are already clamped
    /// and velocities unchanged. No allocation; `O(n)` without a contact, else the inverse
    /// mass matrix and at most 100 sweeps of `O(n)` per stopped joint. Panics if `q` or `qd`
    /// is shorter than the model's joints.
    pub fn resolve(
        &mut self,
        model: &RigidBodyModel,
        q: &mut [f64],
        qd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let mut any = false;
        for (i, &(lo, hi)) in self.limits.iter().enumerate() {
            let side = if q[i] >= hi {
                q[i] = hi;
                -1.0
            } else if q[i] <= lo {
                q[i] = lo;
                1.0
            } else {
                0.0
            };
            self.hits += (side != 0.0 && self.side[i] == 0.0) as u64;
            self.side[i] = side;
            any |= side != 0.0;
        }
        if !any {
            return Ok(());
        }
        model.inverse_mass_matrix(&mut self.ws, q, &mut self.inverse_mass)?;
        self.push.fill(0.0);
        for _ in 0..MAX_SWEEPS {
            let mut largest_change = 0.0_f64;
            for i in 0..q.len() {
                let s = self.side[i];
                if s == 0.0 {
                    continue;
                }
                let w = self.inverse_mass[(i, i)];
                // The push that makes sᵢ q̇ᵢ zero, kept ≥ 0 in total (a stop cannot pull).
                let pushed = (self.push[i] - s * qd[i] / w).max(0.0);
                let delta = pushed - self.push[i];
                if delta == 0.0 {
                    continue;
                }
                self.push[i] = pushed;
                let impulse = s * delta;
                for (v, m) in qd.iter_mut().zip(self.inverse_mass.column(i).iter()) {
                    *v += m * impulse;
                }
                largest_change = largest_change.max((w * delta).abs());
            }
            if largest_change <= VELOCITY_TOLERANCE {
                break;
            }
        }
        // Exactly on the stop: the last sweep leaves a residual of rounding size.
        for (v, &s) in qd.iter_mut().zip(&self.side) {
            if s * *v < 0.0 {
                *v = 0.0;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rrbot() -> RigidBodyModel {
        RigidBodyModel::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap()
    }

    fn momentum(model: &RigidBodyModel, q: &[f64], qd: &[f64]) -> [f64; 2] {
        let mut m = DMatrix::zeros(2, 2);
        model
            .mass_matrix(&mut model.workspace(), q, &mut m)
            .unwrap();
        [
            m[(0, 0)] * qd[0] + m[(0, 1)] * qd[1],
            m[(1, 0)] * qd[0] + m[(1, 1)] * qd[1],
        ]
    }

    fn energy(model: &RigidBodyModel, q: &[f64], qd: &[f64]) -> f64 {
        model.kinetic_energy(&mut model.workspace(), q, qd).unwrap()
    }

    #[test]
    fn a_joint_hitting_its_stop_changes_only_its_own_momentum() {
        let model = rrbot();
        let mut stops = JointStops::new(&model);
        let hi = stops.limits(0).1;
        for q2 in [0.0, 0.7, -1.5, 2.8] {
            let mut q = [hi + 1e-3, q2];
            let mut qd = [2.0, -0.5];
            let p0 = momentum(&model, &[hi, q2], &qd);
            let e0 = energy(&model, &[hi, q2], &qd);
            stops.resolve(&model, &mut q, &mut qd).unwrap();
            assert_eq!(q[0], hi);
            assert!(
                qd[0].abs() < 1e-12,
                "still moving into the stop at q2 = {q2}"
            );
            let p1 = momentum(&model, &q, &qd);
            // Joint 2's generalised momentum is untouched: the stop only acts on joint 1.
            assert!((p1[1] - p0[1]).abs() < 1e-12, "q2 = {q2}: {p0:?} → {p1:?}");
            // Joint 2's velocity changes through the coupling M₁₂ (which vanishes only
            // near q2 = ±2.36 on the RRBot, none of these).
            assert!(
                (qd[1] + 0.5).abs() > 1e-3,
                "q2 = {q2}: joint 2 kept {}",
                qd[1]
            );
            assert!(energy(&model, &q, &qd) < e0);
        }
        assert_eq!(stops.hits(), 1);
    }

    #[test]
    fn moving_away_from_a_stop_is_free_and_a_stop_never_pulls() {
        let model = rrbot();
        let mut stops = JointStops::new(&model);
        let lo = stops.limits(1).0;
        let mut q = [0.3, lo - 1e-4];
        let mut qd = [-1.0, 0.4];
        stops.resolve(&model, &mut q, &mut qd).unwrap();
        assert_eq!(q[1], lo);
        assert_eq!(qd, [-1.0, 0.4]);
        assert_eq!(
            stops.side,
            [0.0, 1.0],
            "joint 2 on its lower stop, joint 1 free"
        );
    }

    #[test]
    fn both_joints_on_stops_satisfy_the_complementarity_conditions() {
        let model = rrbot();
        let mut stops = JointStops::new(&model);
        let (lo0, hi0) = stops.limits(0);
        let (lo1, hi1) = stops.limits(1);
        let cases = [
            ([hi0 + 1e-3, hi1 + 1e-3], [1.0, 3.0]),
            ([hi0 + 1e-3, lo1 - 1e-3], [1.0, -3.0]),
            ([lo0 - 1e-3, hi1 + 1e-3], [-0.2, 5.0]),
            ([lo0 - 1e-3, lo1 - 1e-3], [-4.0, 1.0]),
        ];
        for (mut q, mut qd) in cases {
            let before = qd;
            let e0 = energy(&model, &[q[0].clamp(lo0, hi0), q[1].clamp(lo1, hi1)], &qd);
            stops.resolve(&model, &mut q, &mut qd).unwrap();
            for i in 0..2 {
                let s = if q[i] == stops.limits(i).0 { 1.0 } else { -1.0 };
                assert!(
                    s * qd[i] >= 0.0,
                    "{before:?} → {qd:?}: joint {i} into its stop"
                );
            }
            assert!(energy(&model, &q, &qd) <= e0 + 1e-12, "{before:?} → {qd:?}");
        }
    }
}
