//! A stand-in condensed MPC problem of RRBot size, built here so that this crate's
//! tests and benches do not depend on `mpc-condense`.
//!
//! Model: a two-joint arm linearised about its hanging rest position,
//! `x = [q₁, q₂, q̇₁, q̇₂]`, `M q̈ = τ − K q − D q̇`, semi-implicit Euler with `dt`.
//! Cost `Σ_{k=1..N} (x_k − r)ᵀQ(x_k − r) + Σ_{k=0..N−1} u_kᵀRu_k + Δu_kᵀSΔu_k + ρ₁Σε + ρ₂Σε²`,
//! written as `½zᵀHz + fᵀz` with `z = [U, ε]` (stage-major blocks).
//!
//! Constraints (rows in four stage-major blocks, 2 per stage each, `m = 8N`):
//! hard position bounds (two-sided), soft velocity upper `q̇ − ε ≤ v̄`, soft velocity
//! lower `q̇ + ε ≥ −v̄`, rate bounds `Δu_min ≤ u_k − u_{k−1} ≤ Δu_max`; simple bounds
//! `|u| ≤ 3`, `ε ≥ 0`.

use super::Qp;
use solver_activeset::ActiveState;

pub const NX: usize = 4;
pub const NU: usize = 2;
pub const NS: usize = 2;
/// Rows per stage in each of the four row blocks.
const ROWS_PER_STAGE: usize = 2;
const BLOCKS: usize = 4;

#[derive(Debug, Clone)]
pub struct Limits {
    pub q_max: f64,
    pub v_max: f64,
    pub u_max: f64,
    pub du_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            q_max: 1.5,
            v_max: 1.0,
            u_max: 3.0,
            du_max: 0.5,
        }
    }
}

#[derive(Debug, Clone)]
pub struct CondensedMpc {
    pub horizon: usize,
    pub a: [[f64; NX]; NX],
    pub b: [[f64; NU]; NX],
    pub limits: Limits,
    q: [f64; NX],
    r: [f64; NU],
    s: [f64; NU],
    rho1: f64,
    /// Φ (N·nx × nx) and Γ (N·nx × N·nu), row-major.
    phi: Vec<f64>,
    gamma: Vec<f64>,
    pub qp: Qp,
}

fn model(dt: f64) -> ([[f64; NX]; NX], [[f64; NU]; NX]) {
    // M⁻¹ of M = [[1.2, 0.3], [0.3, 0.5]]
    let det = 1.2 * 0.5 - 0.3 * 0.3;
    let minv = [[0.5 / det, -0.3 / det], [-0.3 / det, 1.2 / det]];
    let k = [[4.0, 1.0], [1.0, 2.0]];
    let d = [[0.1, 0.0], [0.0, 0.1]];
    let mut mk = [[0.0; 2]; 2];
    let mut md = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            for l in 0..2 {
                mk[i][j] += minv[i][l] * k[l][j];
                md[i][j] += minv[i][l] * d[l][j];
            }
        }
    }
    // Semi-implicit Euler: v⁺ = v + dt(−MK q − MD v + M⁻¹u), q⁺ = q + dt v⁺.
    let mut a = [[0.0; NX]; NX];
    let mut b = [[0.0; NU]; NX];
    for i in 0..2 {
        for j in 0..2 {
            let av_q = -dt * mk[i][j];
            let av_v = if i == j { 1.0 } else { 0.0 } - dt * md[i][j];
            a[2 + i][j] = av_q;
            a[2 + i][2 + j] = av_v;
            a[i][j] = if i == j { 1.0 } else { 0.0 } + dt * av_q;
            a[i][2 + j] = dt * av_v;
            b[2 + i][j] = dt * minv[i][j];
            b[i][j] = dt * dt * minv[i][j];
        }
    }
    (a, b)
}

/// `Φ` (`nn·NX × NX`) and `Γ` (`nn·NX × nn·NU`), row-major, by powers of `A`.
fn prediction_matrices(
    a: &[[f64; NX]; NX],
    b: &[[f64; NU]; NX],
    nn: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut phi = vec![0.0; nn * NX * NX];
    let mut gamma = vec![0.0; nn * NX * nn * NU];
    let mut ak = [[0.0; NX]; NX];
    for (i, row) in ak.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let mut powers = Vec::new(); // A^k B for k = 0..N-1
    let mut akb = *b;
    for _ in 0..nn {
        powers.push(akb);
        let mut next = [[0.0; NU]; NX];
        for i in 0..NX {
            for j in 0..NU {
                next[i][j] = (0..NX).map(|l| a[i][l] * akb[l][j]).sum();
            }
        }
        akb = next;
    }
    for k in 0..nn {
        let mut next = [[0.0; NX]; NX];
        for i in 0..NX {
            for j in 0..NX {
                next[i][j] = (0..NX).map(|l| a[i][l] * ak[l][j]).sum();
            }
        }
        ak = next;
        for i in 0..NX {
            for j in 0..NX {
                phi[(k * NX + i) * NX + j] = ak[i][j];
            }
            for jst in 0..=k {
                for j in 0..NU {
                    gamma[(k * NX + i) * (nn * NU) + jst * NU + j] = powers[k - jst][i][j];
                }
            }
        }
    }
    (phi, gamma)
}

/// Dense row-major Hessian `2 Γᵀ Q̄ Γ + 2 R̄ + 2 DᵀS̄D` on U and `2 ρ₂ I` on the slacks.
fn hessian(
    gamma: &[f64],
    q: &[f64; NX],
    r: &[f64; NU],
    s: &[f64; NU],
    rho2: f64,
    nn: usize,
) -> Vec<f64> {
    let nuu = NU * nn;
    let nv = NU * nn + NS * nn;
    let mut h = vec![0.0; nv * nv];
    // 2 Γᵀ Q̄ Γ
    for row in 0..nn * NX {
        let w = 2.0 * q[row % NX];
        let g = &gamma[row * nuu..(row + 1) * nuu];
        for i in 0..nuu {
            if g[i] == 0.0 {
                continue;
            }
            for j in 0..nuu {
                h[i * nv + j] += w * g[i] * g[j];
            }
        }
    }
    // 2 R̄ + 2 DᵀS̄D
    for k in 0..nn {
        for j in 0..NU {
            let i = k * NU + j;
            h[i * nv + i] += 2.0 * r[j] + 2.0 * s[j];
            if k + 1 < nn {
                let i2 = (k + 1) * NU + j;
                h[i * nv + i] += 2.0 * s[j];
                h[i * nv + i2] -= 2.0 * s[j];
                h[i2 * nv + i] -= 2.0 * s[j];
            }
        }
    }
    for e in nuu..nv {
        h[e * nv + e] = 2.0 * rho2;
    }
    h
}

/// Dense row-major constraint rows: positions, velocity upper/lower (softened), rates.
fn constraint_rows(gamma: &[f64], nn: usize) -> Vec<f64> {
    let nuu = NU * nn;
    let nv = NU * nn + NS * nn;
    let m = BLOCKS * ROWS_PER_STAGE * nn;
    let mut amat = vec![0.0; m * nv];
    let blk = ROWS_PER_STAGE * nn;
    for k in 0..nn {
        for i in 0..2 {
            let g_pos = &gamma[(k * NX + i) * nuu..(k * NX + i + 1) * nuu];
            let g_vel = &gamma[(k * NX + 2 + i) * nuu..(k * NX + 3 + i) * nuu];
            let r_pos = k * 2 + i;
            let r_vu = blk + k * 2 + i;
            let r_vl = 2 * blk + k * 2 + i;
            let r_du = 3 * blk + k * 2 + i;
            amat[r_pos * nv..r_pos * nv + nuu].copy_from_slice(g_pos);
            amat[r_vu * nv..r_vu * nv + nuu].copy_from_slice(g_vel);
            amat[r_vu * nv + nuu + k * NS + i] = -1.0;
            amat[r_vl * nv..r_vl * nv + nuu].copy_from_slice(g_vel);
            amat[r_vl * nv + nuu + k * NS + i] = 1.0;
            amat[r_du * nv + k * NU + i] = 1.0;
            if k > 0 {
                amat[r_du * nv + (k - 1) * NU + i] = -1.0;
            }
        }
    }
    amat
}

impl CondensedMpc {
    /// RRBot-sized problem with horizon `n` at `dt = 0.01 s`.
    pub fn new(horizon: usize) -> Self {
        Self::with_limits(horizon, Limits::default())
    }

    pub fn with_limits(horizon: usize, limits: Limits) -> Self {
        Self::with_dt(horizon, limits, 0.01)
    }

    /// Same problem with sampling time `dt` (the rate limit is per step, so it is kept).
    pub fn with_dt(horizon: usize, limits: Limits, dt: f64) -> Self {
        let (a, b) = model(dt);
        let nn = horizon;
        let nv = NU * nn + NS * nn;
        let m = BLOCKS * ROWS_PER_STAGE * nn;
        let (phi, gamma) = prediction_matrices(&a, &b, nn);
        let q = [100.0, 100.0, 1.0, 1.0];
        let r = [0.01, 0.01];
        let s = [0.1, 0.1];
        let (rho1, rho2) = (100.0, 10.0);
        let nuu = NU * nn;
        let h = hessian(&gamma, &q, &r, &s, rho2, nn);
        let amat = constraint_rows(&gamma, nn);
        let mut lb = vec![-limits.u_max; nv];
        let mut ub = vec![limits.u_max; nv];
        for e in nuu..nv {
            lb[e] = 0.0;
            ub[e] = f64::INFINITY;
        }
        let qp = Qp {
            n: nv,
            m,
            h,
            f: vec![0.0; nv],
            a: amat,
            l: vec![0.0; m],
            u: vec![0.0; m],
            lb,
            ub,
        };
        let mut mpc = Self {
            horizon,
            a,
            b,
            limits,
            q,
            r,
            s,
            rho1,
            phi,
            gamma,
            qp,
        };
        mpc.refresh(&[0.0; NX], &[0.0; NU], &[0.0; NX]);
        mpc
    }

    /// Linear term and row bounds for state `x0`, last input `u_prev`, setpoint `r`.
    pub fn refresh(&mut self, x0: &[f64; NX], u_prev: &[f64; NU], target: &[f64; NX]) {
        let nn = self.horizon;
        let nuu = NU * nn;
        let nv = self.qp.n;
        // Free response Φ x0.
        let mut free = vec![0.0; nn * NX];
        for (row, fr) in free.iter_mut().enumerate() {
            *fr = (0..NX).map(|j| self.phi[row * NX + j] * x0[j]).sum();
        }
        let f = &mut self.qp.f;
        f.fill(0.0);
        for row in 0..nn * NX {
            let w = 2.0 * self.q[row % NX] * (free[row] - target[row % NX]);
            let g = &self.gamma[row * nuu..(row + 1) * nuu];
            for i in 0..nuu {
                f[i] += w * g[i];
            }
        }
        for j in 0..NU {
            f[j] -= 2.0 * self.s[j] * u_prev[j];
        }
        let _ = self.r;
        for e in nuu..nv {
            f[e] = self.rho1;
        }
        let lim = &self.limits;
        let blk = ROWS_PER_STAGE * nn;
        for k in 0..nn {
            for i in 0..2 {
                let fp = free[k * NX + i];
                let fv = free[k * NX + 2 + i];
                let r_pos = k * 2 + i;
                self.qp.l[r_pos] = -lim.q_max - fp;
                self.qp.u[r_pos] = lim.q_max - fp;
                self.qp.l[blk + r_pos] = f64::NEG_INFINITY;
                self.qp.u[blk + r_pos] = lim.v_max - fv;
                self.qp.l[2 * blk + r_pos] = -lim.v_max - fv;
                self.qp.u[2 * blk + r_pos] = f64::INFINITY;
                let shift = if k == 0 { u_prev[i] } else { 0.0 };
                self.qp.l[3 * blk + r_pos] = -lim.du_max + shift;
                self.qp.u[3 * blk + r_pos] = lim.du_max + shift;
            }
        }
    }

    /// One plant step with the first input of `z`.
    pub fn step(&self, x: &[f64; NX], u: &[f64]) -> [f64; NX] {
        let mut out = [0.0; NX];
        for i in 0..NX {
            out[i] = (0..NX).map(|j| self.a[i][j] * x[j]).sum::<f64>()
                + (0..NU).map(|j| self.b[i][j] * u[j]).sum::<f64>();
        }
        out
    }

    /// Shifts a working set one stage along the horizon (the last stage repeats), the
    /// way the MPC layer shifts warm starts: each block of stage-major entries on its own.
    pub fn shift_working_set(
        &self,
        bounds: &[ActiveState],
        rows: &[ActiveState],
        out_bounds: &mut [ActiveState],
        out_rows: &mut [ActiveState],
    ) {
        self.shift(bounds, rows, out_bounds, out_rows);
    }

    /// Same shift for multipliers.
    pub fn shift_duals(
        &self,
        bounds: &[f64],
        rows: &[f64],
        out_bounds: &mut [f64],
        out_rows: &mut [f64],
    ) {
        self.shift(bounds, rows, out_bounds, out_rows);
    }

    /// Same shift for a primal vector `z = [U, ε]`.
    pub fn shift_primal(&self, z: &[f64], out: &mut [f64]) {
        let nn = self.horizon;
        shift_block(&z[..NU * nn], &mut out[..NU * nn], NU);
        shift_block(&z[NU * nn..], &mut out[NU * nn..], NS);
    }

    fn shift<T: Copy>(&self, bounds: &[T], rows: &[T], out_bounds: &mut [T], out_rows: &mut [T]) {
        let nn = self.horizon;
        let shift = shift_block::<T>;
        shift(&bounds[..NU * nn], &mut out_bounds[..NU * nn], NU);
        shift(&bounds[NU * nn..], &mut out_bounds[NU * nn..], NS);
        let blk = ROWS_PER_STAGE * nn;
        for b in 0..BLOCKS {
            shift(
                &rows[b * blk..(b + 1) * blk],
                &mut out_rows[b * blk..(b + 1) * blk],
                ROWS_PER_STAGE,
            );
        }
    }
}

fn shift_block<T: Copy>(src: &[T], dst: &mut [T], per: usize) {
    let len = src.len();
    dst[..len - per].copy_from_slice(&src[per..]);
    dst[len - per..].copy_from_slice(&src[len - per..]);
}

/// The reference schedule of the closed-loop scenario: steps that drive the joints
/// into their input, rate and velocity limits.
pub fn reference_at(cycle: usize) -> [f64; NX] {
    match (cycle / 150) % 4 {
        0 => [1.0, -0.6, 0.0, 0.0],
        1 => [-0.5, 0.4, 0.0, 0.0],
        2 => [1.3, 1.2, 0.0, 0.0],
        _ => [0.0, 0.0, 0.0, 0.0],
    }
}
