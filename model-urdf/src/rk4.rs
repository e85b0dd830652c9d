//! A classical fourth-order Runge–Kutta step of the nonlinear plant, allocation-free.
//!
//! The effort is held constant over the step (a zero-order hold, as a real drive does between
//! commands):
//!
//! ```text
//! k₁ = f(y),  k₂ = f(y + dt/2 k₁),  k₃ = f(y + dt/2 k₂),  k₄ = f(y + dt k₃),
//! y ← y + dt/6 (k₁ + 2k₂ + 2k₃ + k₄),   y = (q, q̇),  f(y) = (q̇, FD(q, q̇, τ)).
//! ```

use crate::dynamics::{check_arg, DynamicsWorkspace, RigidBodyModel};
use crate::error::DynamicsError;

/// Preallocated stages for [`rk4_step`].
#[derive(Debug, Clone)]
pub struct Rk4Workspace {
    dynamics: DynamicsWorkspace,
    /// Stage slopes of q (= velocities) and of q̇ (= accelerations).
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    /// The stage point.
    q_stage: Vec<f64>,
    qd_stage: Vec<f64>,
}

impl Rk4Workspace {
    /// Stages sized for `model`. Allocates; do it once.
    pub fn new(model: &RigidBodyModel) -> Self {
        let n = model.dof();
        let z = || vec![0.0; n];
        Self {
            dynamics: model.workspace(),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
            q_stage: z(),
            qd_stage: z(),
        }
    }
}

/// Advances `(q, qd)` by `dt` seconds under the constant effort `tau`.
///
/// Refuses a `dt` that is not positive and finite ([`DynamicsError::InvalidStep`]), a `q`,
/// `qd`, `tau` or workspace of the wrong length or a non-finite input
/// ([`DynamicsError::Dimension`], [`DynamicsError::NonFinite`], naming it) and a mass matrix
/// that is not positive definite at a stage point; on error `q` and `qd` are left unchanged.
/// Four forward dynamics, `O(b d + n³)`; allocates nothing.
pub fn rk4_step(
    model: &RigidBodyModel,
    ws: &mut Rk4Workspace,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    dt: f64,
) -> Result<(), DynamicsError> {
    let n = model.dof();
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(DynamicsError::InvalidStep { dt });
    }
    check_arg("q", q, n)?;
    check_arg("qd", qd, n)?;
    check_arg("tau", tau, n)?;
    if ws.q_stage.len() != n {
        return Err(DynamicsError::Dimension {
            argument: "workspace",
            expected: n,
            got: ws.q_stage.len(),
        });
    }
    let offsets = [0.0, 0.5 * dt, 0.5 * dt, dt];
    for (s, &offset) in offsets.iter().enumerate() {
        for i in 0..n {
            let (dq, dv) = if s == 0 {
                (0.0, 0.0)
            } else {
                (ws.kq[s - 1][i], ws.kv[s - 1][i])
            };
            ws.q_stage[i] = q[i] + offset * dq;
            ws.qd_stage[i] = qd[i] + offset * dv;
        }
        ws.kq[s].copy_from_slice(&ws.qd_stage);
        model.forward_dynamics(
            &mut ws.dynamics,
            &ws.q_stage,
            &ws.qd_stage,
            tau,
            &mut ws.kv[s],
        )?;
    }
    let w = dt / 6.0;
    for i in 0..n {
        q[i] += w * (ws.kq[0][i] + 2.0 * ws.kq[1][i] + 2.0 * ws.kq[2][i] + ws.kq[3][i]);
        qd[i] += w * (ws.kv[0][i] + 2.0 * ws.kv[1][i] + 2.0 * ws.kv[2][i] + ws.kv[3][i]);
    }
    Ok(())
}
