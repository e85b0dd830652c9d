//! Random MPC problems with the general terms of `mpc_traits::terms` (outputs with full,
//! possibly rank-deficient weights and optional feedthrough, both reference spaces, per-stage
//! values, terminal output, terminal set, full rate weight, general rows hard and soft), for
//! the agreement tests against the stacked reference (`general_agree`).
//!
//! Feasible by construction: a random input sequence inside the input and rate bounds
//! (`first_step_scale·Δ` for the first move, `(1+σ)/2·Δ` for the second) is simulated on the
//! prediction grid's stages, the hard state bounds are widened to hold it, and every hard row
//! is an interval around its value on that trajectory; soft rows are narrower intervals off
//! it, so their slacks are often positive. [`infeasible_case`] adds hard rows that no input
//! can meet.
// Index loops mirror the math (row i, stage k, input j).
#![allow(clippy::needless_range_loop)]

use crate::cases::{random_case, Case};
use crate::stacked::{Stacked, StageModel};
use crate::Rng;
use mpc_condense::grid::resample_stage;
use mpc_condense::PredictionGrid;
use mpc_traits::error::ConfigError;
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::{DMatrix, DVector};

/// A case with general terms, the grid it is posed on and a feasible trajectory.
#[derive(Debug, Clone)]
pub struct GeneralCase {
    /// Model, spec (with [`MpcSpec::general`](mpc_traits::mpc::MpcSpec::general)), `x₀`,
    /// the reference (`N · reference_dim` or one setpoint), `u₋₁`, `first_step_scale`.
    pub case: Case,
    /// The grid's σ (`1.0`: the uniform grid).
    pub grid_sigma: f64,
    /// The model's stages on the grid (stage 0 resampled when σ ≠ 1).
    pub stages: Vec<StageModel>,
    /// The trajectory the hard rows were built around: `u₀ … u_{N−1}`.
    pub u_feasible: Vec<f64>,
    /// … and `x₁ … x_N`.
    pub x_feasible: Vec<f64>,
}

impl GeneralCase {
    /// The prediction grid of this case.
    pub fn grid(&self) -> PredictionGrid {
        PredictionGrid::with_first_interval(self.grid_sigma).expect("σ > 0")
    }

    /// The stacked reference of this case's first cycle (`Err` when `P_N` cannot be
    /// computed, e.g. a `dare` the random system does not admit).
    pub fn stacked(&self) -> Result<Stacked, ConfigError> {
        let c = &self.case;
        Stacked::lti(
            &c.model,
            &c.spec,
            self.grid(),
            &c.x0,
            &c.u_prev,
            &c.reference,
            c.first_step_scale,
        )
    }
}

fn matrix(g: &mut Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| g.uniform())
}

/// A random symmetric PSD matrix, rank-deficient about a third of the time.
fn psd(g: &mut Rng, n: usize) -> DMatrix<f64> {
    let rank = if n > 1 && g.range(0.0, 1.0) < 0.35 {
        n - 1
    } else {
        n
    };
    let l = matrix(g, n, rank) * g.range(0.3, 1.5);
    let w = &l * l.transpose();
    (&w + w.transpose()) * 0.5
}

/// The same value at every stage (half the time) or one per stage.
fn per_stage<T>(g: &mut Rng, n: usize, mut f: impl FnMut(&mut Rng, usize) -> T) -> PerStage<T> {
    if g.range(0.0, 1.0) < 0.5 {
        PerStage::same(f(g, 0))
    } else {
        PerStage::each((0..n).map(|k| f(g, k)).collect())
    }
}

fn chance(g: &mut Rng, p: f64) -> bool {
    g.range(0.0, 1.0) < p
}

/// A soft row's penalty: `l1` sometimes 0, `l2 > 0`.
fn penalty(g: &mut Rng, row: usize) -> SoftRow {
    SoftRow {
        row,
        l1: if chance(g, 0.3) {
            0.0
        } else {
            g.range(0.1, 5.0)
        },
        l2: g.range(0.5, 5.0),
    }
}

/// Bounds `(lower, upper)` of a hard row around the value `v`: two-sided, one-sided or (rarely)
/// an equality.
fn hard_interval(g: &mut Rng, v: f64) -> (f64, f64) {
    let (a, b) = (g.range(0.02, 0.6), g.range(0.02, 0.6));
    match g.range(0.0, 1.0) {
        p if p < 0.55 => (v - a, v + b),
        p if p < 0.75 => (f64::NEG_INFINITY, v + b),
        p if p < 0.95 => (v - a, f64::INFINITY),
        _ => (v, v),
    }
}

/// Bounds of a soft row: an interval off the trajectory's value (often violated by it).
fn soft_interval(g: &mut Rng, v: f64) -> (f64, f64) {
    let mid = v + g.range(-0.5, 0.5);
    let half = g.range(0.0, 0.3);
    match g.range(0.0, 1.0) {
        p if p < 0.7 => (mid - half, mid + half),
        p if p < 0.85 => (f64::NEG_INFINITY, mid),
        _ => (mid, f64::INFINITY),
    }
}

/// The model's stages on the grid of σ (`None` when stage 0 cannot be resampled).
pub fn grid_stages(c: &Case, grid_sigma: f64) -> Option<Vec<StageModel>> {
    let m = &c.model;
    let mut stages = vec![
        StageModel {
            a: m.a().clone(),
            b: m.b().clone(),
            c: m.c().clone(),
        };
        c.spec.horizon
    ];
    if grid_sigma != 1.0 {
        let (a, b, cc) = resample_stage(m.a(), m.b(), m.c(), grid_sigma).ok()?;
        stages[0] = StageModel { a, b, c: cc };
    }
    Some(stages)
}

/// A random problem with general terms (module docs), on the uniform grid or (`non_uniform`)
/// on the grid whose first interval is the case's `first_step_scale`. `None` when stage 0
/// cannot be resampled. At least one general term is present.
pub fn random_general_case(
    seed: u64,
    nx: usize,
    nu: usize,
    n: usize,
    terminal: u8,
    non_uniform: bool,
) -> Option<GeneralCase> {
    let mut c = random_case(seed, nx, nu, n, terminal);
    let mut g = Rng::new(seed ^ 0x5EED_0F6E_4E4A);
    let grid_sigma = if non_uniform {
        // A grid's σ away from 1 (the uniform grid is the other tests' case).
        let s = [0.1, 0.5, 2.0][(g.range(0.0, 3.0) as usize).min(2)];
        c.first_step_scale = s;
        s
    } else {
        1.0
    };
    let stages = grid_stages(&c, grid_sigma)?;
    let sp = &mut c.spec;

    // A trajectory inside the input and rate bounds.
    let mut u = Vec::with_capacity(n * nu);
    let mut prev = c.u_prev.clone();
    for k in 0..n {
        let scale = match k {
            0 => c.first_step_scale,
            1 => 0.5 * (1.0 + grid_sigma),
            _ => 1.0,
        };
        for j in 0..nu {
            let step = g.range(-0.5, 0.5) * scale * sp.delta_upper[j].min(-sp.delta_lower[j]);
            let v = (prev[j] + step).clamp(0.9 * sp.input_lower[j], 0.9 * sp.input_upper[j]);
            u.push(v);
            prev[j] = v;
        }
    }
    let mut x = Vec::with_capacity(n * nx);
    let mut xk = DVector::from_column_slice(&c.x0);
    for (k, st) in stages.iter().enumerate() {
        xk = &st.a * &xk + &st.b * DVector::from_column_slice(&u[k * nu..(k + 1) * nu]) + &st.c;
        x.extend(xk.iter().copied());
    }
    // Hard state bounds wide enough for it.
    for i in (0..nx).filter(|i| !sp.soft_indices.contains(i)) {
        let m = (0..n).map(|k| x[k * nx + i].abs()).fold(0.0, f64::max) + 0.1;
        sp.state_upper[i] = sp.state_upper[i].max(m);
        sp.state_lower[i] = sp.state_lower[i].min(-m);
    }
    let xs = |k: usize| DVector::from_column_slice(&x[k * nx..(k + 1) * nx]);
    let us = |k: usize| DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);

    let mut gen = GeneralTerms::default();
    let pick: [bool; 4] = loop {
        let p = [
            chance(&mut g, 0.75),
            chance(&mut g, 0.4),
            chance(&mut g, 0.7),
            chance(&mut g, 0.45),
        ];
        if p.iter().any(|b| *b) {
            break p;
        }
    };
    if pick[0] {
        let ny = 1 + (g.range(0.0, (nx + 1) as f64) as usize).min(nx);
        let cm = per_stage(&mut g, n, |g, _| matrix(g, ny, nx));
        let d = chance(&mut g, 0.5).then(|| per_stage(&mut g, n, |g, _| matrix(g, ny, nu)));
        let w = per_stage(&mut g, n, |g, _| psd(g, ny));
        let reference = if chance(&mut g, 0.5) {
            ReferenceSpace::States
        } else {
            ReferenceSpace::Outputs {
                dim: 1 + (g.range(0.0, ny as f64) as usize).min(ny - 1),
            }
        };
        let dim = match reference {
            ReferenceSpace::States => nx,
            ReferenceSpace::Outputs { dim } => dim,
        };
        let terminal = chance(&mut g, 0.5).then(|| {
            let nyn = dim.max(1 + (g.range(0.0, nx as f64) as usize).min(nx - 1));
            let nyn = if matches!(reference, ReferenceSpace::States) {
                1 + (g.range(0.0, nx as f64) as usize).min(nx - 1)
            } else {
                nyn
            };
            TerminalOutput {
                c: matrix(&mut g, nyn, nx),
                w: psd(&mut g, nyn),
            }
        });
        if chance(&mut g, 0.3) {
            sp.weights.q.iter_mut().for_each(|q| *q = 0.0); // the outputs alone
        }
        c.reference = if chance(&mut g, 0.3) {
            (0..dim).map(|_| g.range(-1.0, 1.0)).collect()
        } else {
            (0..n * dim).map(|_| g.range(-1.0, 1.0)).collect()
        };
        gen.output = Some(OutputCost {
            offset: None,
            c: cm,
            d,
            w,
            reference,
            terminal,
        });
    }
    if pick[1] {
        gen.rate_weight = Some(psd(&mut g, nu));
    }
    if pick[2] {
        let nc = 1 + (g.range(0.0, 3.0) as usize).min(2);
        let gm = per_stage(&mut g, n, |g, _| matrix(g, nc, nx));
        let h = chance(&mut g, 0.5).then(|| per_stage(&mut g, n, |g, _| matrix(g, nc, nu)));
        let soft: Vec<SoftRow> = (0..nc)
            .filter(|_| chance(&mut g, 0.4))
            .collect::<Vec<_>>()
            .into_iter()
            .map(|i| penalty(&mut g, i))
            .collect();
        let value = |k: usize| {
            let mut v = gm.at(k) * xs(k);
            if let Some(h) = &h {
                v += h.at(k) * us(k);
            }
            v
        };
        let values: Vec<DVector<f64>> = (0..n).map(value).collect();
        let shared = chance(&mut g, 0.4);
        let mut lower = vec![vec![0.0; nc]; n];
        let mut upper = vec![vec![0.0; nc]; n];
        for i in 0..nc {
            let is_soft = soft.iter().any(|s| s.row == i);
            if shared {
                let lo = values.iter().map(|v| v[i]).fold(f64::INFINITY, f64::min);
                let hi = values
                    .iter()
                    .map(|v| v[i])
                    .fold(f64::NEG_INFINITY, f64::max);
                let (l, h) = if is_soft {
                    soft_interval(&mut g, 0.5 * (lo + hi))
                } else {
                    let (l, _) = hard_interval(&mut g, lo);
                    let (_, h) = hard_interval(&mut g, hi);
                    (l.min(lo), h.max(hi))
                };
                for k in 0..n {
                    lower[k][i] = l;
                    upper[k][i] = h;
                }
            } else {
                for k in 0..n {
                    let (l, h) = if is_soft {
                        soft_interval(&mut g, values[k][i])
                    } else {
                        hard_interval(&mut g, values[k][i])
                    };
                    lower[k][i] = l;
                    upper[k][i] = h;
                }
            }
        }
        let (lower, upper) = if shared {
            (
                PerStage::same(lower.swap_remove(0)),
                PerStage::same(upper.swap_remove(0)),
            )
        } else {
            (PerStage::each(lower), PerStage::each(upper))
        };
        gen.rows = Some(GeneralRows {
            g: gm,
            h,
            lower,
            upper,
            soft,
        });
    }
    if pick[3] {
        let nt = 1 + (g.range(0.0, 2.0) as usize).min(1);
        let gm = matrix(&mut g, nt, nx);
        let v = &gm * xs(n - 1);
        let soft: Vec<SoftRow> = (0..nt)
            .filter(|_| chance(&mut g, 0.4))
            .collect::<Vec<_>>()
            .into_iter()
            .map(|i| penalty(&mut g, i))
            .collect();
        let (mut lower, mut upper) = (vec![0.0; nt], vec![0.0; nt]);
        for i in 0..nt {
            (lower[i], upper[i]) = if soft.iter().any(|s| s.row == i) {
                soft_interval(&mut g, v[i])
            } else {
                hard_interval(&mut g, v[i])
            };
        }
        gen.terminal_set = Some(TerminalSet {
            g: gm,
            lower,
            upper,
            soft,
        });
    }
    c.spec.general = gen;
    debug_assert!(
        c.spec.validate(nx, nu).is_ok(),
        "{:?}",
        c.spec.validate(nx, nu)
    );
    Some(GeneralCase {
        case: c,
        grid_sigma,
        stages,
        u_feasible: u,
        x_feasible: x,
    })
}

/// Appends hard rows to the case's general rows (made per stage): `rows(k)` gives stage `k`'s
/// new rows as `(g row, h row, lower, upper)`.
fn append_rows(
    gc: &mut GeneralCase,
    count: usize,
    mut rows: impl FnMut(usize) -> Vec<(DVector<f64>, DVector<f64>, f64, f64)>,
) {
    let sp = &mut gc.case.spec;
    let (nx, nu, n) = (sp.state_lower.len(), sp.input_lower.len(), sp.horizon);
    let old = sp.general.rows.take();
    let nc0 = old.as_ref().map_or(0, |r| r.nc());
    let nc = nc0 + count;
    let (mut gs, mut hs, mut los, mut his) = (vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let mut gm = DMatrix::zeros(nc, nx);
        let mut hm = DMatrix::zeros(nc, nu);
        let mut lo = vec![0.0; nc];
        let mut hi = vec![0.0; nc];
        if let Some(r) = &old {
            gm.rows_mut(0, nc0).copy_from(r.g.at(k));
            if let Some(h) = &r.h {
                hm.rows_mut(0, nc0).copy_from(h.at(k));
            }
            lo[..nc0].copy_from_slice(r.lower.at(k));
            hi[..nc0].copy_from_slice(r.upper.at(k));
        }
        for (i, (gr, hr, l, h)) in rows(k).into_iter().enumerate() {
            gm.row_mut(nc0 + i).copy_from(&gr.transpose());
            hm.row_mut(nc0 + i).copy_from(&hr.transpose());
            lo[nc0 + i] = l;
            hi[nc0 + i] = h;
        }
        gs.push(gm);
        hs.push(hm);
        los.push(lo);
        his.push(hi);
    }
    sp.general.rows = Some(GeneralRows {
        g: PerStage::each(gs),
        h: Some(PerStage::each(hs)),
        lower: PerStage::each(los),
        upper: PerStage::each(his),
        soft: old.map_or(vec![], |r| r.soft),
    });
}

/// How [`infeasible_case`] makes the hard rows impossible.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Infeasibility {
    /// A hard terminal set beyond what the input bounds can reach from `x₀`.
    UnreachableTerminalSet,
    /// Two hard rows at one stage, `row ≤ −c` and `row ≥ c`.
    ContradictoryRows,
    /// A hard row on an input beyond its bound at one stage.
    RowBeyondInputBound,
}

/// A [`random_general_case`] whose hard rows no input can meet ([`Infeasibility`]).
pub fn infeasible_case(
    seed: u64,
    nx: usize,
    nu: usize,
    n: usize,
    non_uniform: bool,
    how: Infeasibility,
) -> Option<GeneralCase> {
    let mut gc = random_general_case(seed, nx, nu, n, 0, non_uniform)?;
    let mut g = Rng::new(seed ^ 0x1FEA_51B1);
    let stage = (g.range(0.0, n as f64) as usize).min(n - 1);
    match how {
        Infeasibility::UnreachableTerminalSet => {
            // x_N = Φ x₀ + Σ_k T_k (B_k u_k + c_k), T_k = A_{N−1} ⋯ A_{k+1}: the range of
            // a·x_N over the input box, widened by a margin.
            let sp = &gc.case.spec;
            let a = DVector::from_fn(nx, |_, _| g.uniform());
            let mut t = DMatrix::<f64>::identity(nx, nx);
            let (mut lo, mut hi) = (0.0, 0.0);
            for k in (0..n).rev() {
                let st = &gc.stages[k];
                let ab = (a.transpose() * &t * &st.b).transpose();
                let ac = (a.transpose() * &t * &st.c)[(0, 0)];
                lo += ac;
                hi += ac;
                for j in 0..nu {
                    let (p, q) = (ab[j] * sp.input_lower[j], ab[j] * sp.input_upper[j]);
                    lo += p.min(q);
                    hi += p.max(q);
                }
                t = &t * &st.a;
            }
            let free = (a.transpose() * &t * DVector::from_column_slice(&gc.case.x0))[(0, 0)];
            let margin = g.range(0.1, 1.0) * (1.0 + hi - lo);
            let (l, u) = if chance(&mut g, 0.5) {
                (free + hi + margin, free + hi + margin + g.range(0.0, 1.0))
            } else {
                (f64::NEG_INFINITY, free + lo - margin)
            };
            gc.case.spec.general.terminal_set = Some(TerminalSet {
                g: DMatrix::from_row_slice(1, nx, a.as_slice()),
                lower: vec![l],
                upper: vec![u],
                soft: vec![],
            });
        }
        Infeasibility::ContradictoryRows => {
            let gr = DVector::from_fn(nx, |_, _| g.uniform());
            let hr = DVector::from_fn(nu, |_, _| g.uniform());
            let c = g.range(0.05, 1.0);
            let inf = f64::INFINITY;
            append_rows(&mut gc, 2, |k| {
                if k == stage {
                    vec![
                        (gr.clone(), hr.clone(), -inf, -c),
                        (gr.clone(), hr.clone(), c, inf),
                    ]
                } else {
                    vec![
                        (gr.clone(), hr.clone(), -inf, inf),
                        (gr.clone(), hr.clone(), -inf, inf),
                    ]
                }
            });
        }
        Infeasibility::RowBeyondInputBound => {
            let j = (g.range(0.0, nu as f64) as usize).min(nu - 1);
            let hr = DVector::from_fn(nu, |i, _| if i == j { 1.0 } else { 0.0 });
            let over = gc.case.spec.input_upper[j] + g.range(0.05, 0.5);
            append_rows(&mut gc, 1, |k| {
                let lo = if k == stage { over } else { f64::NEG_INFINITY };
                vec![(DVector::zeros(nx), hr.clone(), lo, f64::INFINITY)]
            });
        }
    }
    debug_assert!(gc.case.spec.validate(nx, nu).is_ok());
    Some(gc)
}

/// The box-only case `c` written, in part and at random, with general terms that state the
/// same problem (the same optimum, slacks and cost): part of `Q` and `R` as an output cost
/// `y = T [x; u]` with `W = T⁻ᵀ blkdiag(Q₂, R₂) T⁻¹` (a state-space reference; or, with all of
/// `Q` moved and `T = I`, an output-space one tracking `[r; 0]`), `P_N` as the terminal output
/// (`C_N = I`, `W_N = P_N`, `terminal = none`), part of `S` as the full rate weight, hard state
/// bounds as scaled general rows (the last stage's, sometimes, as a terminal set) and the soft
/// state bounds, all or none, as soft general rows with `l1 = ρ₁`, `l2 = ρ₂`. `None` when `P_N`
/// cannot be computed (or is not PSD to the validation's rounding).
pub fn as_general_terms(c: &Case, seed: u64) -> Option<Case> {
    let mut g = Rng::new(seed ^ 0x0E0A_11CE);
    let sp = &c.spec;
    let (nx, nu, n) = (sp.state_lower.len(), sp.input_lower.len(), sp.horizon);
    let p_n = mpc_condense::weights::terminal_weight(&c.model, n, sp.terminal, &sp.weights).ok()?;
    let mut out = c.clone();
    let o = &mut out.spec;
    o.terminal = mpc_traits::mpc::TerminalCost::None;
    let outputs_space = chance(&mut g, 0.3);
    let a = if outputs_space {
        1.0
    } else {
        g.range(0.0, 1.0)
    };
    let b = g.range(0.0, 0.8);
    let ny = nx + nu;
    let mut w = DMatrix::zeros(ny, ny);
    for i in 0..nx {
        w[(i, i)] = a * sp.weights.q[i];
        o.weights.q[i] = (1.0 - a) * sp.weights.q[i];
    }
    for j in 0..nu {
        w[(nx + j, nx + j)] = b * sp.weights.r[j];
        o.weights.r[j] = (1.0 - b) * sp.weights.r[j];
    }
    let mut cm = DMatrix::zeros(ny, nx);
    cm.view_mut((0, 0), (nx, nx)).fill_with_identity();
    let mut dm = DMatrix::zeros(ny, nu);
    dm.view_mut((nx, 0), (nu, nu)).fill_with_identity();
    if !outputs_space {
        // A well-conditioned T = I + 0.3·random.
        let t = DMatrix::identity(ny, ny) + matrix(&mut g, ny, ny) * (0.3 / ny as f64);
        let ti = t.clone().try_inverse()?;
        cm = &t * cm;
        dm = &t * dm;
        w = ti.transpose() * w * &ti;
        w = (&w + w.transpose()) * 0.5;
    }
    let terminal = TerminalOutput {
        c: DMatrix::identity(nx, nx),
        w: (&p_n + p_n.transpose()) * 0.5,
    };
    o.general.output = Some(OutputCost {
        offset: None,
        c: PerStage::same(cm),
        d: Some(PerStage::same(dm)),
        w: PerStage::same(w),
        reference: if outputs_space {
            ReferenceSpace::Outputs { dim: nx }
        } else {
            ReferenceSpace::States
        },
        terminal: Some(terminal),
    });
    if chance(&mut g, 0.5) {
        let f = g.range(0.0, 1.0);
        o.general.rate_weight = Some(DMatrix::from_fn(nu, nu, |i, j| {
            if i == j {
                f * sp.weights.s[i]
            } else {
                0.0
            }
        }));
        o.weights.s.iter_mut().for_each(|s| *s *= 1.0 - f);
    }
    // State bounds as rows: the soft ones all or none, hard ones at random.
    let soft_too = chance(&mut g, 0.5);
    let mut rows: Vec<(usize, f64, bool)> = Vec::new(); // (state, scale, soft)
    if soft_too {
        rows.extend(sp.soft_indices.iter().map(|&i| (i, 1.0, true)));
    }
    for i in (0..nx).filter(|i| !sp.soft_indices.contains(i)) {
        if chance(&mut g, 0.6) {
            let s = g.range(0.5, 2.0);
            rows.push((i, if chance(&mut g, 0.3) { -s } else { s }, false));
        }
    }
    if rows.is_empty() {
        o.validate(nx, nu).ok()?;
        return Some(out);
    }
    let nc = rows.len();
    let gm = DMatrix::from_fn(
        nc,
        nx,
        |r, col| if rows[r].0 == col { rows[r].1 } else { 0.0 },
    );
    let bounds = |r: usize| {
        let (i, s, _) = rows[r];
        let (lo, hi) = (sp.state_lower[i] * s, sp.state_upper[i] * s);
        if s > 0.0 {
            (lo, hi)
        } else {
            (hi, lo)
        }
    };
    let lower: Vec<f64> = (0..nc).map(|r| bounds(r).0).collect();
    let upper: Vec<f64> = (0..nc).map(|r| bounds(r).1).collect();
    let soft: Vec<SoftRow> = (0..nc)
        .filter(|&r| rows[r].2)
        .map(|r| SoftRow {
            row: r,
            l1: sp.slack.rho1,
            l2: sp.slack.rho2,
        })
        .collect();
    for &(i, _, _) in &rows {
        o.state_lower[i] = f64::NEG_INFINITY;
        o.state_upper[i] = f64::INFINITY;
    }
    if soft_too {
        o.soft_indices.clear();
    }
    // The hard rows of the last stage as a terminal set, sometimes.
    let (lower, upper) = if chance(&mut g, 0.4) {
        let hard: Vec<usize> = (0..nc).filter(|&r| !rows[r].2).collect();
        let mut lo_n = lower.clone();
        let mut hi_n = upper.clone();
        for &r in &hard {
            lo_n[r] = f64::NEG_INFINITY;
            hi_n[r] = f64::INFINITY;
        }
        if !hard.is_empty() {
            o.general.terminal_set = Some(TerminalSet {
                g: DMatrix::from_fn(hard.len(), nx, |t, col| gm[(hard[t], col)]),
                lower: hard.iter().map(|&r| lower[r]).collect(),
                upper: hard.iter().map(|&r| upper[r]).collect(),
                soft: vec![],
            });
        }
        let mut lo = vec![lower; n];
        let mut hi = vec![upper; n];
        lo[n - 1] = lo_n;
        hi[n - 1] = hi_n;
        (PerStage::each(lo), PerStage::each(hi))
    } else {
        (PerStage::same(lower), PerStage::same(upper))
    };
    o.general.rows = Some(GeneralRows {
        g: PerStage::same(gm),
        h: None,
        lower,
        upper,
        soft,
    });
    o.validate(nx, nu).ok()?;
    Some(out)
}

/// New values for `terms` with the same structure (what a per-cycle update may bring): every
/// `C`, `D`, `G`, `H`, `G_N` entry moved by up to `±scale` (relative to 1 + |entry|), every
/// `W` and the full rate weight scaled by a factor in `[0.5, 1.5]` plus a small PSD term,
/// every finite bound moved outward by up to `scale` (so the trajectory the hard rows were
/// built around stays nearly feasible; the sides that are infinite stay infinite, an equality
/// moves as a whole).
pub fn perturbed_values(terms: &GeneralTerms, seed: u64, scale: f64) -> GeneralTerms {
    let mut g = Rng::new(seed ^ 0x0BAD_5EED_7E57);
    let mut out = terms.clone();
    let nudge = |m: &mut DMatrix<f64>, g: &mut Rng| {
        m.iter_mut()
            .for_each(|v| *v += scale * (1.0 + v.abs()) * g.range(-1.0, 1.0));
    };
    let psd = |m: &mut DMatrix<f64>, g: &mut Rng| {
        let n = m.nrows();
        let f = g.range(0.5, 1.5);
        let v = DMatrix::from_fn(n, 1, |_, _| g.range(-1.0, 1.0));
        *m *= f;
        *m += &v * v.transpose() * (scale * m.amax().max(1.0));
    };
    // An equality stays one (a backend fixes which rows are equalities), moved as a whole.
    let widen = |lo: &mut [f64], hi: &mut [f64], g: &mut Rng| {
        for (l, h) in lo.iter_mut().zip(hi.iter_mut()) {
            if l == h {
                let d = scale * g.range(-1.0, 1.0);
                (*l, *h) = (*l + d, *h + d);
                continue;
            }
            if l.is_finite() {
                *l -= scale * g.uniform();
            }
            if h.is_finite() {
                *h += scale * g.uniform();
            }
        }
    };
    if let Some(o) = &mut out.output {
        o.c.values_mut().iter_mut().for_each(|m| nudge(m, &mut g));
        if let Some(d) = &mut o.d {
            d.values_mut().iter_mut().for_each(|m| nudge(m, &mut g));
        }
        o.w.values_mut().iter_mut().for_each(|m| psd(m, &mut g));
        if let Some(t) = &mut o.terminal {
            nudge(&mut t.c, &mut g);
            psd(&mut t.w, &mut g);
        }
    }
    if let Some(s) = &mut out.rate_weight {
        psd(s, &mut g);
    }
    if let Some(r) = &mut out.rows {
        r.g.values_mut().iter_mut().for_each(|m| nudge(m, &mut g));
        if let Some(h) = &mut r.h {
            h.values_mut().iter_mut().for_each(|m| nudge(m, &mut g));
        }
        let stages = r.lower.values().len().max(r.upper.values().len());
        if r.lower.values().len() == r.upper.values().len() {
            for k in 0..stages {
                widen(
                    &mut r.lower.values_mut()[k],
                    &mut r.upper.values_mut()[k],
                    &mut g,
                );
            }
        }
    }
    if let Some(t) = &mut out.terminal_set {
        nudge(&mut t.g, &mut g);
        widen(&mut t.lower, &mut t.upper, &mut g);
    }
    out
}
