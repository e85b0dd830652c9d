//! The Riccati recursion of the unconstrained problem: one factorisation per model or weight
//! change — of the stages from the highest changed one down, stage `k` depending only on the
//! stages after it — then any number of `O(N)` solves.
//!
//! # Math
//!
//! The rate weight couples `u_k` and `u_{k−1}`, so the recursion runs on the augmented state
//! `x̃_k = [x_k; u_{k−1}]` (`n = nx + nu`), with
//!
//! ```text
//!   x̃_{k+1} = Ã_k x̃_k + B̃_k u_k + c̃_k,   Ã_k = [A_k 0; 0 0],  B̃_k = [B_k; I],  c̃_k = [c_k; 0]
//!   ℓ_k = ½ x_kᵀ Q_k x_k + ½ u_kᵀ R_k u_k + ½ (u_k − u_{k−1})ᵀ S_k (u_k − u_{k−1})
//!         + q_kᵀ x_k + r_kᵀ u_k,           ℓ_N = ½ x_Nᵀ Q_N x_N + q_Nᵀ x_N
//! ```
//!
//! (`Q_0 = 0`: `x₀` is measured). With the cost-to-go `V_{k+1}(x̃) = ½ x̃ᵀ P x̃ + pᵀ x̃`,
//! `P = [P_xx P_xu; P_ux P_uu]`, stage `k` needs only blocks of `P` (Ã has a zero column
//! block, so nothing is `n³`):
//!
//! ```text
//!   Y    = P_xx B + P_xu                               (nx × nu)
//!   H_uu = R + S + Bᵀ Y + P_ux B + P_uu = L Lᵀ         (Cholesky)
//!   G    = [Aᵀ Y; −S]                                   (n × nu, the x̃–u cross term)
//!   P_k  = [Q + Aᵀ P_xx A, 0; 0, S] − G H_uu⁻¹ Gᵀ,      K_k = −H_uu⁻¹ Gᵀ
//! ```
//!
//! and a solve for linear terms `q, r` and the affine terms is the backward sweep
//! `e = p + P c̃`, `d_k = −H_uu⁻¹ (r_k + B̃ᵀ e)`, `p ← [q_k; 0] + Ãᵀ e + G d_k`, then the
//! forward sweep `u_k = K_k x̃_k + d_k`. Per stage that is `O(nx² + nx·nu)`; the
//! factorisation is `O(nx³ + nx²·nu)` per stage.
//!
//! # Full blocks (the general terms of `mpc_traits::terms`)
//!
//! Beside the diagonals `Q_k`, `R_k`, `S_k` the recursion takes two optional dense blocks,
//! both in the `½`-form:
//!
//! * `S̄_k` (`nu × nu`, symmetric PSD), a full rate weight added to the diagonal `S_k`: it
//!   enters exactly where `S_k` does — `H_uu += S̄_k`, the lower block of `G` is
//!   `−(S_k + S̄_k)` and the `u`-block of `P_k` gains `S̄_k`;
//! * `W_k` (`n × n`, symmetric PSD) on `x̃_k = [x_k; u_{k−1}]`, `k = 1 … N`: every term of
//!   the project's stage `k − 1` (`u_{k−1}`, `x_k`) that is not diagonal — the output cost's
//!   `[2Q_xx, 2Q_xu; 2Q_xuᵀ, 2Q_uu]`, the terminal output folded into `W_N`. It is added to
//!   `P_k` (and to `P_N`): `P_k` is the Hessian of the cost-to-go from `x̃_k`, and these
//!   terms depend on `x̃_k` alone. Substituted through the dynamics of stage `k − 1` it gives
//!   what a cross term on `(x_k, u_{k−1})` must: `H_uu` of stage `k − 1` gains
//!   `2Q_uu + Bᵀ(2Q_xx)B + Bᵀ(2Q_xu) + (2Q_xu)ᵀB` through `Bᵀ Y + P_ux B + P_uu`, the
//!   `x̃–u` coupling `G` gains `Aᵀ(2Q_xx B + 2Q_xu)` through `Aᵀ Y`, and the affine term
//!   `c_{k−1}` enters through `e = p + P c̃` as every other weight on `x_k`.
//!
//! Their linear terms (the output reference's `−2L_x r`, `−2L_u r`) are the solve's `q` on
//! `x_k` and `r` on `u_{k−1}`. Without the blocks the recursion is the diagonal one above,
//! operation for operation.
//!
//! `H_uu ≻ 0` holds whenever `R + S ≻ 0` (validated: `R_diag` and `S_diag` are never both 0),
//! because `P ⪰ 0` (a sum of squares) and the blocks are PSD.

use mpc_condense::small::{cholesky_backward, cholesky_forward, cholesky_in_place};
use mpc_traits::model::ModelBase;

/// The stage matrices and cost of the unconstrained problem, and its Riccati factorisation.
#[derive(Debug, Clone)]
pub(crate) struct Riccati {
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) horizon: usize,
    /// `A_k`, row-major, `N · nx · nx`.
    a: Vec<f64>,
    /// `B_k`, row-major, `N · nx · nu`.
    b: Vec<f64>,
    /// `c_k`, `N · nx`.
    c: Vec<f64>,
    /// Diagonal of `Q_k` on `x_k`, `(N + 1) · nx` (`k = 0` unused).
    q: Vec<f64>,
    /// Dense extra weight on `x_N` (`2 P_N`), `nx · nx`.
    terminal: Vec<f64>,
    /// Whether any `c_k` is non-zero (else the affine products are skipped).
    affine: bool,
    /// The stages the stored factorisation is stale from: stages `0 ..= dirty` must be
    /// refactored (their `A_k`, `B_k` or a later stage's changed since the last
    /// factorisation), `None` when the factorisation is current. A weight change or a failed
    /// factorisation marks every stage.
    dirty: Option<usize>,
    /// Diagonal of `R_k`, `N · nu`.
    r: Vec<f64>,
    /// Diagonal of `S_k`, `N · nu`.
    s: Vec<f64>,
    /// The full rate weights `S̄_k` (`N · nu · nu`, row-major), or empty (none).
    s_full: Vec<f64>,
    /// The dense blocks `W_k` on `x̃_k` (`(N + 1) · n · n`, row-major, level 0 unused), or
    /// empty (none).
    blocks: Vec<f64>,
    // The factorisation.
    p: Vec<f64>,
    g: Vec<f64>,
    l: Vec<f64>,
    k: Vec<f64>,
    // Scratch.
    y: Vec<f64>,
    t: Vec<f64>,
    z: Vec<f64>,
    pv: Vec<f64>,
    e: Vec<f64>,
    gu: Vec<f64>,
    d: Vec<f64>,
    xt: Vec<f64>,
}

/// `H_uu` of a stage was not positive definite (a non-finite model or weight).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NotPositiveDefinite {
    pub(crate) stage: usize,
}

/// Linear terms and initial state of one solve (the outputs go to [`Trajectory`]).
pub(crate) struct SolveData<'a> {
    /// Linear term on `x_k`, `(N + 1) · nx` (`k = 0` ignored).
    pub(crate) q: &'a [f64],
    /// Linear term on `u_k`, `N · nu`.
    pub(crate) r: &'a [f64],
    /// `x₀` and `u₋₁`, or `None` for zero (a homogeneous solve).
    pub(crate) start: Option<(&'a [f64], &'a [f64])>,
    /// Whether the affine terms `c_k` enter.
    pub(crate) affine: bool,
    /// The last stage `s` whose linear terms may be non-zero: `r_k = 0` for `k > s` and
    /// `q_k = 0` for `k > s + 1` (`N − 1` for a full solve).
    pub(crate) last: usize,
}

/// Inputs `u₀ … u_{N−1}` and states `x₁ … x_N` of a solve.
#[derive(Debug, Clone)]
pub(crate) struct Trajectory {
    pub(crate) u: Vec<f64>,
    pub(crate) x: Vec<f64>,
}

impl Trajectory {
    pub(crate) fn new(nx: usize, nu: usize, horizon: usize) -> Self {
        Self {
            u: vec![0.0; nu * horizon],
            x: vec![0.0; nx * horizon],
        }
    }
}

/// The cost weights in the recursion's `½`-form (the MPC cost has no `½`, so each is `2×`).
pub(crate) struct StageWeights<'a> {
    /// `Q_k` diagonal per `x_k`, `(N + 1) · nx`.
    pub(crate) q: &'a [f64],
    /// `R_k` diagonal, `N · nu`.
    pub(crate) r: &'a [f64],
    /// `S_k` diagonal, `N · nu`.
    pub(crate) s: &'a [f64],
    /// Dense extra weight on `x_N`, `nx · nx`.
    pub(crate) terminal: &'a [f64],
}

impl Riccati {
    /// Storage for `nx`, `nu`, `horizon` (all zero until [`Self::set_model`] and
    /// [`Self::set_weights`]).
    pub(crate) fn new(nx: usize, nu: usize, horizon: usize) -> Self {
        let n = nx + nu;
        let h = horizon;
        Self {
            nx,
            nu,
            horizon,
            a: vec![0.0; h * nx * nx],
            b: vec![0.0; h * nx * nu],
            c: vec![0.0; h * nx],
            q: vec![0.0; (h + 1) * nx],
            terminal: vec![0.0; nx * nx],
            affine: false,
            dirty: h.checked_sub(1),
            r: vec![0.0; h * nu],
            s: vec![0.0; h * nu],
            s_full: Vec::new(),
            blocks: Vec::new(),
            p: vec![0.0; (h + 1) * n * n],
            g: vec![0.0; h * n * nu],
            l: vec![0.0; h * nu * nu],
            k: vec![0.0; h * nu * n],
            y: vec![0.0; nx * nu],
            t: vec![0.0; nx * nx],
            z: vec![0.0; nu * n],
            pv: vec![0.0; n],
            e: vec![0.0; n],
            gu: vec![0.0; nu],
            d: vec![0.0; h * nu],
            xt: vec![0.0; n],
        }
    }

    /// Copies the stage matrices of `model` (its stage `k` for `k < N`) and marks the
    /// factorisation stale from the highest stage whose `A_k` or `B_k` differs from the stored
    /// copy (a change of `c_k` alone needs no refactorisation: it enters the solves only).
    /// Returns that stage, `None` when no `A_k`, `B_k` changed. No allocation.
    pub(crate) fn set_model(&mut self, model: &dyn ModelBase) -> Option<usize> {
        self.set_stages(model, 0..self.horizon)
    }

    /// [`Self::set_model`] for the stages `stages` of `model` only (the others keep their
    /// copies). No allocation.
    pub(crate) fn set_stages(
        &mut self,
        model: &dyn ModelBase,
        stages: std::ops::Range<usize>,
    ) -> Option<usize> {
        let (nx, nu) = (self.nx, self.nu);
        let mut changed = None;
        for k in stages {
            let st = model.stage(k);
            let mut differs = false;
            for i in 0..nx {
                for j in 0..nx {
                    let v = st.a[(i, j)];
                    let d = &mut self.a[k * nx * nx + i * nx + j];
                    // Bitwise, so that a NaN (never equal) and −0.0 vs 0.0 count as changes.
                    differs |= d.to_bits() != v.to_bits();
                    *d = v;
                }
                for j in 0..nu {
                    let v = st.b[(i, j)];
                    let d = &mut self.b[k * nx * nu + i * nu + j];
                    differs |= d.to_bits() != v.to_bits();
                    *d = v;
                }
                self.c[k * nx + i] = st.c[i];
            }
            if differs {
                changed = Some(k);
            }
        }
        self.affine = self.c.iter().any(|v| *v != 0.0);
        self.dirty = self.dirty.max(changed);
        changed
    }

    /// The highest stale stage (`None`: the factorisation is current).
    #[cfg(test)]
    pub(crate) fn stale_from(&self) -> Option<usize> {
        self.dirty
    }

    /// Copies the weights. No allocation.
    pub(crate) fn set_weights(&mut self, w: &StageWeights<'_>) {
        self.q.copy_from_slice(w.q);
        self.r.copy_from_slice(w.r);
        self.s.copy_from_slice(w.s);
        self.terminal.copy_from_slice(w.terminal);
        self.dirty = self.horizon.checked_sub(1);
    }

    /// Sets the dense blocks of the [module docs](self): `s_full` the full rate weights
    /// `S̄_k` (`N · nu · nu`), `blocks` the `W_k` on `x̃_k` (`(N + 1) · n · n`, level 0
    /// ignored), both in the `½`-form, symmetric; `None` for none. Marks every stage stale.
    /// Allocates (build time).
    pub(crate) fn set_blocks(&mut self, s_full: Option<&[f64]>, blocks: Option<&[f64]>) {
        self.s_full = s_full.map_or_else(Vec::new, <[f64]>::to_vec);
        self.blocks = blocks.map_or_else(Vec::new, <[f64]>::to_vec);
        debug_assert!(
            self.s_full.is_empty() || self.s_full.len() == self.horizon * self.nu * self.nu
        );
        debug_assert!(
            self.blocks.is_empty()
                || self.blocks.len() == (self.horizon + 1) * (self.nx + self.nu).pow(2)
        );
        self.dirty = self.horizon.checked_sub(1);
    }

    /// Replaces the values of the dense blocks set by [`Self::set_blocks`] (the same ones
    /// present, the same lengths) and marks the factorisation stale from the highest stage
    /// whose block differs bitwise (`W_k` enters stage `k`'s factorisation, `W_N` and `S̄_{N−1}`
    /// the last). With `stages` (one flag per stage), the output cost's blocks of a stage
    /// whose flag is false are taken to be the ones held already and not compared. Returns
    /// that stage, `None` when nothing changed. No allocation.
    pub(crate) fn update_blocks(
        &mut self,
        s_full: Option<&[f64]>,
        blocks: Option<&[f64]>,
        stages: Option<&[bool]>,
    ) -> Option<usize> {
        let (nu, h) = (self.nu, self.horizon);
        let n = self.nx + nu;
        let mut changed = None;
        let mut copy = |into: &mut [f64],
                        from: &[f64],
                        per: usize,
                        stage_of: &dyn Fn(usize) -> usize,
                        skip: &dyn Fn(usize) -> bool| {
            for (level, (d, s)) in into.chunks_mut(per).zip(from.chunks(per)).enumerate() {
                if skip(level) {
                    continue;
                }
                if d.iter().zip(s).any(|(a, b)| a.to_bits() != b.to_bits()) {
                    d.copy_from_slice(s);
                    changed = changed.max(Some(stage_of(level)));
                }
            }
        };
        if let Some(sf) = s_full.filter(|_| !self.s_full.is_empty()) {
            copy(&mut self.s_full, sf, nu * nu, &|k| k, &|_| false);
        }
        if let Some(w) = blocks.filter(|_| !self.blocks.is_empty()) {
            // Level 0 is unused; level N enters P_N, factored with stage N − 1. Level `l` holds
            // stage `l − 1`'s output cost.
            let kept = |level: usize| {
                stages.is_some_and(|s| level == 0 || s.get(level - 1).is_some_and(|&c| !c))
            };
            copy(&mut self.blocks, w, n * n, &|level| level.min(h - 1), &kept);
        }
        self.dirty = self.dirty.max(changed);
        changed
    }

    /// The backward recursion for `P_k`, `K_k` and the Cholesky factors of `H_uu`, from the
    /// highest stale stage down to stage 0 ([`Self::set_model`] and [`Self::set_weights`]
    /// mark them): stage `k` needs only `P_{k+1}`, so the stages above the highest changed
    /// one keep their factors and the result equals a full recursion bit for bit. Nothing is
    /// done when no stage is stale. On failure every stage stays stale. No allocation.
    pub(crate) fn factor(&mut self) -> Result<(), NotPositiveDefinite> {
        self.factor_down_to(0)
    }

    /// [`Self::factor`] for the stale stages down to `lowest` only: the stages below it stay
    /// stale (they depend on `P_lowest`), to be factored by a later call. No allocation.
    pub(crate) fn factor_down_to(&mut self, lowest: usize) -> Result<(), NotPositiveDefinite> {
        let Some(top) = self.dirty else {
            return Ok(());
        };
        if top < lowest {
            return Ok(());
        }
        let (nx, nu, h) = (self.nx, self.nu, self.horizon);
        let n = nx + nu;
        if top + 1 >= h {
            // P_N = [Q_N + terminal, 0; 0, 0].
            let pn = &mut self.p[h * n * n..(h + 1) * n * n];
            pn.fill(0.0);
            for i in 0..nx {
                for j in 0..nx {
                    pn[i * n + j] = self.terminal[i * nx + j];
                }
                pn[i * n + i] += self.q[h * nx + i];
            }
            if !self.blocks.is_empty() {
                let w = &self.blocks[h * n * n..(h + 1) * n * n];
                pn.iter_mut().zip(w).for_each(|(p, w)| *p += w);
            }
        }
        for k in (lowest..=top.min(h - 1)).rev() {
            if self.factor_stage(k).is_err() {
                self.dirty = h.checked_sub(1);
                return Err(NotPositiveDefinite { stage: k });
            }
        }
        self.dirty = lowest.checked_sub(1);
        Ok(())
    }

    fn factor_stage(&mut self, k: usize) -> Result<(), ()> {
        let (nx, nu) = (self.nx, self.nu);
        let n = nx + nu;
        let (p_lo, p_hi) = self.p.split_at_mut((k + 1) * n * n);
        let pk = &mut p_lo[k * n * n..];
        let pn = &p_hi[..n * n];
        let a = &self.a[k * nx * nx..(k + 1) * nx * nx];
        let b = &self.b[k * nx * nu..(k + 1) * nx * nu];
        let s = &self.s[k * nu..(k + 1) * nu];
        let r = &self.r[k * nu..(k + 1) * nu];
        // The products below are written as row updates (`row_i += coefficient · row_l`,
        // contiguous and independent across the row) rather than as one dot product per
        // entry: a dot product is a chain of dependent additions, bound by their latency,
        // where a row update vectorises. Each entry still sums its terms in the same order
        // (`l` ascending), so the result is the dot-product form's bit for bit.
        // Y = P_xx B + P_xu.
        for i in 0..nx {
            let yi = &mut self.y[i * nu..(i + 1) * nu];
            yi.copy_from_slice(&pn[i * n + nx..(i + 1) * n]);
            for l in 0..nx {
                axpy(yi, pn[i * n + l], &b[l * nu..(l + 1) * nu]);
            }
        }
        // H_uu (lower triangle into l) = R + S + Bᵀ Y + P_ux B + P_uu.
        let lk = &mut self.l[k * nu * nu..(k + 1) * nu * nu];
        for i in 0..nu {
            lk[i * nu..i * nu + i + 1]
                .copy_from_slice(&pn[(nx + i) * n + nx..(nx + i) * n + nx + i + 1]);
        }
        for l in 0..nx {
            let (bl, yl) = (&b[l * nu..(l + 1) * nu], &self.y[l * nu..(l + 1) * nu]);
            let pl = &pn[l * n + nx..(l + 1) * n];
            for i in 0..nu {
                let (bi, pi) = (bl[i], pl[i]);
                let row = &mut lk[i * nu..i * nu + i + 1];
                for ((h, &y), &bj) in row.iter_mut().zip(yl).zip(bl) {
                    *h += bi * y + pi * bj;
                }
            }
        }
        for i in 0..nu {
            lk[i * nu + i] += r[i] + s[i];
        }
        let sf = if self.s_full.is_empty() {
            None
        } else {
            Some(&self.s_full[k * nu * nu..(k + 1) * nu * nu])
        };
        if let Some(sf) = sf {
            for i in 0..nu {
                for j in 0..=i {
                    lk[i * nu + j] += sf[i * nu + j];
                }
            }
        }
        cholesky_in_place(lk, nu).map_err(|_| ())?;
        // G = [Aᵀ Y; −S].
        let gk = &mut self.g[k * n * nu..(k + 1) * n * nu];
        gk[..nx * nu].fill(0.0);
        for l in 0..nx {
            let yl = &self.y[l * nu..(l + 1) * nu];
            for i in 0..nx {
                axpy(&mut gk[i * nu..(i + 1) * nu], a[l * nx + i], yl);
            }
        }
        for i in 0..nu {
            for j in 0..nu {
                gk[(nx + i) * nu + j] = if i == j { -s[i] } else { 0.0 };
            }
        }
        if let Some(sf) = sf {
            for i in 0..nu {
                for j in 0..nu {
                    gk[(nx + i) * nu + j] -= sf[i * nu + j];
                }
            }
        }
        // Z = L⁻¹ Gᵀ (nu × n), a row at a time: row i of Gᵀ minus the earlier rows.
        for i in 0..nu {
            let (done, rest) = self.z.split_at_mut(i * n);
            let zi = &mut rest[..n];
            for (c, v) in zi.iter_mut().enumerate() {
                *v = gk[c * nu + i];
            }
            for l in 0..i {
                axpy(zi, -lk[i * nu + l], &done[l * n..(l + 1) * n]);
            }
            let d = lk[i * nu + i];
            zi.iter_mut().for_each(|v| *v /= d);
        }
        // K = −L⁻ᵀ Z, a row at a time from the last.
        let kk = &mut self.k[k * nu * n..(k + 1) * nu * n];
        for i in (0..nu).rev() {
            let (head, done) = kk.split_at_mut((i + 1) * n);
            let ki = &mut head[i * n..];
            ki.copy_from_slice(&self.z[i * n..(i + 1) * n]);
            for l in i + 1..nu {
                let row = &done[(l - i - 1) * n..(l - i) * n];
                axpy(ki, -lk[l * nu + i], row);
            }
            let d = lk[i * nu + i];
            ki.iter_mut().for_each(|v| *v /= d);
        }
        for v in kk.iter_mut() {
            *v = -*v;
        }
        if k == 0 {
            // x̃₀ is measured: P₀ is never used.
            return Ok(());
        }
        // T = P_xx A.
        self.t.fill(0.0);
        for i in 0..nx {
            let ti = &mut self.t[i * nx..(i + 1) * nx];
            for l in 0..nx {
                axpy(ti, pn[i * n + l], &a[l * nx..(l + 1) * nx]);
            }
        }
        // P_k = [Q + Aᵀ T, 0; 0, S] − Zᵀ Z (upper triangle, then mirrored).
        let q = &self.q[k * nx..(k + 1) * nx];
        for i in 0..n {
            pk[i * n + i..(i + 1) * n].fill(0.0);
        }
        for l in 0..nx {
            let tl = &self.t[l * nx..(l + 1) * nx];
            for i in 0..nx {
                axpy(&mut pk[i * n + i..i * n + nx], a[l * nx + i], &tl[i..]);
            }
        }
        for i in 0..nx {
            pk[i * n + i] += q[i];
        }
        for i in nx..n {
            pk[i * n + i] += s[i - nx];
        }
        if let Some(sf) = sf {
            for i in 0..nu {
                for j in i..nu {
                    pk[(nx + i) * n + nx + j] += sf[i * nu + j];
                }
            }
        }
        if !self.blocks.is_empty() {
            let w = &self.blocks[k * n * n..(k + 1) * n * n];
            for i in 0..n {
                for j in i..n {
                    pk[i * n + j] += w[i * n + j];
                }
            }
        }
        for l in 0..nu {
            let zl = &self.z[l * n..(l + 1) * n];
            for i in 0..n {
                axpy(&mut pk[i * n + i..(i + 1) * n], -zl[i], &zl[i..]);
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                pk[j * n + i] = pk[i * n + j];
            }
        }
        Ok(())
    }

    /// Solves the unconstrained problem for `data` into `out`. No allocation.
    pub(crate) fn solve(&mut self, data: &SolveData<'_>, out: &mut Trajectory) {
        let (nx, nu, h) = (self.nx, self.nu, self.horizon);
        let n = nx + nu;
        let last = data.last.min(h - 1);
        // p at level last + 1.
        self.pv.fill(0.0);
        self.pv[..nx].copy_from_slice(&data.q[(last + 1) * nx..(last + 2) * nx]);
        self.d[(last + 1) * nu..].fill(0.0);
        for k in (0..=last).rev() {
            self.backward_stage(k, data, None);
        }
        // Forward.
        match data.start {
            Some((x0, up)) => {
                self.xt[..nx].copy_from_slice(x0);
                self.xt[nx..].copy_from_slice(up);
            }
            None => self.xt.fill(0.0),
        }
        let affine = data.affine && self.affine;
        for k in 0..h {
            let kk = &self.k[k * nu * n..(k + 1) * nu * n];
            let uk = &mut out.u[k * nu..(k + 1) * nu];
            for i in 0..nu {
                let mut acc = self.d[k * nu + i];
                for j in 0..n {
                    acc += kk[i * n + j] * self.xt[j];
                }
                uk[i] = acc;
            }
            let a = &self.a[k * nx * nx..(k + 1) * nx * nx];
            let b = &self.b[k * nx * nu..(k + 1) * nx * nu];
            let xk = &mut out.x[k * nx..(k + 1) * nx];
            for i in 0..nx {
                let mut acc = if affine { self.c[k * nx + i] } else { 0.0 };
                for j in 0..nx {
                    acc += a[i * nx + j] * self.xt[j];
                }
                for j in 0..nu {
                    acc += b[i * nu + j] * uk[j];
                }
                xk[i] = acc;
            }
            self.xt[..nx].copy_from_slice(xk);
            self.xt[nx..].copy_from_slice(uk);
        }
    }

    /// The backward sweep alone of a homogeneous solve ([`Self::solve`] with `start: None`,
    /// `affine: false`) for linear terms `q`, `r` that are zero past stage `last`, keeping of
    /// each stage `k ≤ last` the half-solved gradient `w_k = L_k⁻¹ g_k` (`L_k` the Cholesky
    /// factor of the stage's input Hessian, `g_k` the gradient the sweep meets there) in
    /// `w[k·nu .. (k+1)·nu]`. The dynamic-programming value of the problem is `−½ Σ_k ‖w_k‖²`,
    /// so for two right-hand sides `a`, `b` the product `aᵀ H⁻¹ b` of the eliminated problem's
    /// Hessian is `Σ_k w_k(a)·w_k(b)`: the dual active set's Gram entries without a forward
    /// sweep. `O((last + 1) · n²)`, no allocation. Panics if `w` holds fewer than
    /// `(last + 1) · nu` values.
    pub(crate) fn half_solve(&mut self, q: &[f64], r: &[f64], last: usize, w: &mut [f64]) {
        let (nx, nu) = (self.nx, self.nu);
        let last = last.min(self.horizon - 1);
        self.pv.fill(0.0);
        self.pv[..nx].copy_from_slice(&q[(last + 1) * nx..(last + 2) * nx]);
        let data = SolveData {
            q,
            r,
            start: None,
            affine: false,
            last,
        };
        for k in (0..=last).rev() {
            self.backward_stage(k, &data, Some(&mut w[k * nu..(k + 1) * nu]));
        }
    }

    /// One step of the backward sweep: `pv` holds `p_{k+1}` on entry, `p_k` on exit; `w`, if
    /// given, receives `L_k⁻¹ g_k` ([`Self::half_solve`]).
    fn backward_stage(&mut self, k: usize, data: &SolveData<'_>, w: Option<&mut [f64]>) {
        let (nx, nu) = (self.nx, self.nu);
        let n = nx + nu;
        // e = p + P c̃.
        self.e.copy_from_slice(&self.pv);
        if data.affine && self.affine {
            let pn = &self.p[(k + 1) * n * n..(k + 2) * n * n];
            let c = &self.c[k * nx..(k + 1) * nx];
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..nx {
                    acc += pn[i * n + j] * c[j];
                }
                self.e[i] += acc;
            }
        }
        // g_u = r + Bᵀ e_x + e_u; d = −H_uu⁻¹ g_u.
        let b = &self.b[k * nx * nu..(k + 1) * nx * nu];
        for j in 0..nu {
            self.gu[j] = data.r[k * nu + j] + self.e[nx + j];
        }
        for i in 0..nx {
            axpy(&mut self.gu, self.e[i], &b[i * nu..(i + 1) * nu]);
        }
        let lk = &self.l[k * nu * nu..(k + 1) * nu * nu];
        // (L Lᵀ)⁻¹ in two halves, the first kept when asked for.
        cholesky_forward(lk, nu, &mut self.gu);
        if let Some(w) = w {
            w.copy_from_slice(&self.gu[..nu]);
        }
        cholesky_backward(lk, nu, &mut self.gu);
        let dk = &mut self.d[k * nu..(k + 1) * nu];
        for j in 0..nu {
            dk[j] = -self.gu[j];
        }
        if k == 0 {
            return;
        }
        // p = [q_k; 0] + [Aᵀ e_x; 0] + G d.
        let a = &self.a[k * nx * nx..(k + 1) * nx * nx];
        let gk = &self.g[k * n * nu..(k + 1) * n * nu];
        // Row updates, each entry summed in the dot-product order (see `factor_stage`).
        self.pv[nx..].fill(0.0);
        self.pv[..nx].copy_from_slice(&data.q[k * nx..(k + 1) * nx]);
        for l in 0..nx {
            axpy(&mut self.pv[..nx], self.e[l], &a[l * nx..(l + 1) * nx]);
        }
        for (i, v) in self.pv.iter_mut().enumerate() {
            for (g, d) in gk[i * nu..(i + 1) * nu].iter().zip(dk.iter()) {
                *v += g * d;
            }
        }
    }
}

/// `y ← y + α x` over the common length.
#[inline]
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}
