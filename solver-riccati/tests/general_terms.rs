//! `RiccatiMpc` on the whole linear class (`mpc_traits::terms`) against an independent dense
//! solve: random problems with an output cost (a state- or output-space reference, with and
//! without feedthrough `D`, per-stage or shared `C`/`W`, a terminal output), a full rate
//! weight, general rows (hard and soft, with and without `H`) and a terminal set (hard and
//! soft), on LTI and stage-varying affine models.
//!
//! The reference stacks `z = [U; X; ε]` from the spec's own fields — nothing of
//! `mpc_condense::general` — builds the cost exactly as `mpc_traits::terms` states it (no `½`)
//! and every row, and solves the QP with Clarabel directly; the interior point's answer is
//! then polished on its active set (the equality-constrained KKT system of the rows it holds
//! at a bound, solved by SVD), kept only if the polished point is feasible and no worse. Plan
//! (inputs, states, slacks) and objective must agree to 1e-6; where Clarabel finds the
//! problem infeasible, riccati must not report an optimum, and rows that contradict each
//! other are reported `PrimalInfeasible`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus as ClStatus,
    SupportedConeT, ZeroConeT,
};
use mpc_condense::grid::PredictionGrid;
use mpc_traits::conformance::SplitMix64;
use mpc_traits::model::{LtiModel, LtvModel, ModelBase};
use mpc_traits::mpc::{MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::{QpSettings, SolverStatus};
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

struct Rng(SplitMix64);
impl Rng {
    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.uniform(lo, hi)
    }
    fn coin(&mut self, p: f64) -> bool {
        self.0.unit() < p
    }
    fn below(&mut self, n: usize) -> usize {
        self.0.below(n)
    }
    fn mat(&mut self, r: usize, c: usize, s: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.0.uniform(-s, s))
    }
    /// A random symmetric PSD matrix (rank deficient when `rank < n`).
    fn psd(&mut self, n: usize, rank: usize) -> DMatrix<f64> {
        let l = self.mat(n, rank, 1.0);
        let m = &l * l.transpose();
        (&m + m.transpose()) * 0.5
    }
}

/// What a case contains.
#[derive(Debug, Clone, Copy)]
struct Options {
    output: Option<(
        bool, /* output-space reference */
        bool, /* D */
        bool, /* terminal */
    )>,
    per_stage: bool,
    rate_full: bool,
    rows: Option<bool /* H */>,
    soft_rows: bool,
    terminal_set: Option<bool /* soft */>,
    varying: bool,
}

struct Case {
    spec: MpcSpec,
    /// `(A_k, B_k, c_k)` per stage.
    stages: Vec<(DMatrix<f64>, DMatrix<f64>, DVector<f64>)>,
    x0: Vec<f64>,
    u_prev: Vec<f64>,
    reference: Vec<f64>,
}

fn random_case(seed: u64, nx: usize, nu: usize, n: usize, o: Options) -> Case {
    let mut g = Rng(SplitMix64::new(seed));
    let a0 = {
        let m = DMatrix::<f64>::identity(nx, nx) + g.mat(nx, nx, 0.3);
        let rho = m
            .complex_eigenvalues()
            .iter()
            .map(|e| e.norm())
            .fold(0.0, f64::max);
        if rho > 1.1 {
            m * (1.1 / rho)
        } else {
            m
        }
    };
    let b0 = g.mat(nx, nu, 0.5);
    let c0 = DVector::from_fn(nx, |_, _| 0.05 * g.u(-1.0, 1.0));
    let stages = (0..n)
        .map(|_| {
            if o.varying {
                let a = a0.map(|v| v * (1.0 + 0.1 * g.u(-1.0, 1.0)));
                let b = b0.map(|v| v * (1.0 + 0.1 * g.u(-1.0, 1.0)));
                let c = DVector::from_fn(nx, |_, _| 0.05 * g.u(-1.0, 1.0));
                (a, b, c)
            } else {
                (a0.clone(), b0.clone(), c0.clone())
            }
        })
        .collect();
    let mut state_lower = vec![f64::NEG_INFINITY; nx];
    let mut state_upper = vec![f64::INFINITY; nx];
    let mut soft_indices = vec![];
    for i in 0..nx {
        if g.coin(0.4) {
            state_lower[i] = -g.u(0.5, 2.0);
            state_upper[i] = g.u(0.5, 2.0);
            if g.coin(0.5) {
                soft_indices.push(i);
            }
        }
    }
    let ny = 1 + g.below(3);
    let output = o.output.map(|(outputs, d, terminal)| {
        let count = if o.per_stage { n } else { 1 };
        let each = |g: &mut Rng, f: &mut dyn FnMut(&mut Rng) -> DMatrix<f64>| {
            PerStage::each((0..count).map(|_| f(g)).collect())
        };
        let c = each(&mut g, &mut |g| g.mat(ny, nx, 1.0));
        let d = d.then(|| each(&mut g, &mut |g| g.mat(ny, nu, 1.0)));
        let w = each(&mut g, &mut |g| {
            let r = 1 + g.below(ny);
            g.psd(ny, r)
        });
        let dim = 1 + g.below(ny);
        let reference = if outputs {
            ReferenceSpace::Outputs { dim }
        } else {
            ReferenceSpace::States
        };
        let terminal = terminal.then(|| {
            let rows = dim.max(1 + g.below(3));
            TerminalOutput {
                c: g.mat(rows, nx, 1.0),
                w: g.psd(rows, rows),
            }
        });
        OutputCost {
            offset: None,
            c,
            d,
            w,
            reference,
            terminal,
        }
    });
    let soft = |g: &mut Rng, rows: usize, on: bool| -> Vec<SoftRow> {
        let mut out = vec![];
        for row in 0..rows {
            if on && g.coin(0.6) {
                out.push(SoftRow {
                    row,
                    l1: g.u(0.0, 5.0),
                    l2: g.u(0.2, 5.0),
                });
            }
        }
        out
    };
    let bounds = |g: &mut Rng, rows: usize| -> (Vec<f64>, Vec<f64>) {
        (0..rows)
            .map(|_| {
                let lo = if g.coin(0.2) {
                    f64::NEG_INFINITY
                } else {
                    -g.u(0.2, 1.5)
                };
                let hi = if g.coin(0.2) {
                    f64::INFINITY
                } else {
                    g.u(0.2, 1.5)
                };
                (lo, hi)
            })
            .unzip()
    };
    let rows = o.rows.map(|h| {
        let nc = 1 + g.below(3);
        let count = if o.per_stage { n } else { 1 };
        let gm = PerStage::each((0..count).map(|_| g.mat(nc, nx, 1.0)).collect());
        let hm = h.then(|| PerStage::each((0..count).map(|_| g.mat(nc, nu, 1.0)).collect()));
        let (mut lo, mut hi) = (vec![], vec![]);
        for _ in 0..count {
            let (l, u) = bounds(&mut g, nc);
            lo.push(l);
            hi.push(u);
        }
        let mut soft = soft(&mut g, nc, o.soft_rows);
        // Slack order is the list's order, not the rows': shuffle it once.
        if soft.len() > 1 && g.coin(0.5) {
            soft.reverse();
        }
        GeneralRows {
            g: gm,
            h: hm,
            lower: PerStage::each(lo),
            upper: PerStage::each(hi),
            soft,
        }
    });
    let terminal_set = o.terminal_set.map(|soft_on| {
        let nt = 1 + g.below(2);
        let (lower, upper) = bounds(&mut g, nt);
        TerminalSet {
            g: g.mat(nt, nx, 1.0),
            lower,
            upper,
            soft: soft(&mut g, nt, soft_on),
        }
    });
    let rate_weight = o.rate_full.then(|| {
        let r = 1 + g.below(nu);
        g.psd(nu, r)
    });
    let spec = MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx).map(|_| g.u(0.0, 2.0)).collect(),
            r: (0..nu).map(|_| g.u(0.1, 1.0)).collect(),
            s: (0..nu).map(|_| g.u(0.0, 0.5)).collect(),
        },
        terminal: if g.coin(0.5) {
            TerminalCost::ScaledQ(g.u(0.0, 5.0))
        } else {
            TerminalCost::None
        },
        state_lower,
        state_upper,
        soft_indices,
        slack: SlackPenalty {
            rho1: g.u(0.0, 5.0),
            rho2: g.u(0.2, 5.0),
        },
        input_lower: (0..nu).map(|_| -g.u(0.3, 2.0)).collect(),
        input_upper: (0..nu).map(|_| g.u(0.3, 2.0)).collect(),
        delta_lower: (0..nu).map(|_| -g.u(0.2, 1.0)).collect(),
        delta_upper: (0..nu).map(|_| g.u(0.2, 1.0)).collect(),
        general: GeneralTerms {
            output,
            rate_weight,
            rows,
            terminal_set,
        },
    };
    spec.validate(nx, nu).expect("a valid random spec");
    let nr = spec.reference_dim(nx);
    Case {
        x0: (0..nx).map(|_| g.u(-1.0, 1.0)).collect(),
        u_prev: (0..nu).map(|_| g.u(-0.3, 0.3)).collect(),
        reference: (0..n * nr).map(|_| g.u(-1.0, 1.0)).collect(),
        spec,
        stages,
    }
}

/// The stacked QP: `cost = zᵀ H z + fᵀ z + c0` (no `½`), `A_eq z = b_eq`, `A_in z ≤ b_in`.
struct Dense {
    nz: usize,
    h: DMatrix<f64>,
    f: DVector<f64>,
    c0: f64,
    eq: Vec<(DVector<f64>, f64)>,
    ineq: Vec<(DVector<f64>, f64)>,
}

impl Dense {
    /// `s · (M z + m)ᵀ W (M z + m)`.
    fn add_square(&mut self, m: &DMatrix<f64>, m0: &DVector<f64>, w: &DMatrix<f64>, s: f64) {
        let mtw = m.transpose() * w;
        self.h += &mtw * m * s;
        self.f += &mtw * m0 * (2.0 * s);
        self.c0 += s * (m0.transpose() * w * m0)[(0, 0)];
    }

    /// `lo ≤ a z ≤ hi` as up to two `≤` rows (infinite sides dropped).
    fn range(&mut self, a: DVector<f64>, lo: f64, hi: f64) {
        if hi.is_finite() {
            self.ineq.push((a.clone(), hi));
        }
        if lo.is_finite() {
            self.ineq.push((-a, -lo));
        }
    }

    fn cost(&self, z: &DVector<f64>) -> f64 {
        (z.transpose() * &self.h * z)[(0, 0)] + self.f.dot(z) + self.c0
    }

    fn max_violation(&self, z: &DVector<f64>) -> f64 {
        let e = self.eq.iter().map(|(a, b)| (a.dot(z) - b).abs());
        let i = self.ineq.iter().map(|(a, b)| a.dot(z) - b);
        e.chain(i).fold(0.0, f64::max)
    }
}

struct Layout {
    nx: usize,
    nu: usize,
    n: usize,
    ns: usize,
}
impl Layout {
    fn u(&self, k: usize, j: usize) -> usize {
        k * self.nu + j
    }
    fn x(&self, k: usize, i: usize) -> usize {
        self.n * self.nu + k * self.nx + i // x_{k+1}
    }
    fn e(&self, k: usize, s: usize) -> usize {
        self.n * (self.nu + self.nx) + k * self.ns + s
    }
    fn et(&self, t: usize) -> usize {
        self.n * (self.nu + self.nx + self.ns) + t
    }
}

/// The stacked problem of `c` on the uniform grid (every stage and move weight 1).
fn stack(c: &Case) -> (Dense, Layout) {
    let sp = &c.spec;
    let (nx, nu, n) = (c.x0.len(), c.u_prev.len(), sp.horizon);
    let gen = &sp.general;
    let n_gen_soft = gen.rows.as_ref().map_or(0, |r| r.soft.len());
    let ns = sp.soft_indices.len() + n_gen_soft;
    let nst = gen.terminal_set.as_ref().map_or(0, |t| t.soft.len());
    let lay = Layout { nx, nu, n, ns };
    let nz = n * (nu + nx + ns) + nst;
    let mut d = Dense {
        nz,
        h: DMatrix::zeros(nz, nz),
        f: DVector::zeros(nz),
        c0: 0.0,
        eq: vec![],
        ineq: vec![],
    };
    let unit = |i: usize| {
        let mut v = DVector::zeros(nz);
        v[i] = 1.0;
        v
    };
    let sel = |idx: &dyn Fn(usize) -> usize, len: usize| {
        let mut m = DMatrix::zeros(len, nz);
        for i in 0..len {
            m[(i, idx(i))] = 1.0;
        }
        m
    };
    let tracks = !matches!(
        gen.output.as_ref().map(|o| o.reference),
        Some(ReferenceSpace::Outputs { .. })
    );
    let nr = sp.reference_dim(nx);
    let r_of = |k: usize| DVector::from_column_slice(&c.reference[k * nr..(k + 1) * nr]);
    let qd = DMatrix::from_diagonal(&DVector::from_column_slice(&sp.weights.q));
    let rd = DMatrix::from_diagonal(&DVector::from_column_slice(&sp.weights.r));
    let mut sd = DMatrix::from_diagonal(&DVector::from_column_slice(&sp.weights.s));
    if let Some(sf) = &gen.rate_weight {
        sd += sf;
    }
    let up = DVector::from_column_slice(&c.u_prev);
    for k in 0..n {
        let xs = sel(&|i| lay.x(k, i), nx);
        let us = sel(&|j| lay.u(k, j), nu);
        let target = if tracks { -r_of(k) } else { DVector::zeros(nx) };
        d.add_square(&xs, &target, &qd, 1.0);
        d.add_square(&us, &DVector::zeros(nu), &rd, 1.0);
        let (du, du0) = if k == 0 {
            (us.clone(), -up.clone())
        } else {
            (&us - sel(&|j| lay.u(k - 1, j), nu), DVector::zeros(nu))
        };
        d.add_square(&du, &du0, &sd, 1.0);
        if let Some(o) = &gen.output {
            let ck = o.c.at(k);
            let mut m = ck * &xs;
            if let Some(dm) = &o.d {
                m += dm.at(k) * &us;
            }
            let yref = match o.reference {
                ReferenceSpace::States => ck * r_of(k),
                ReferenceSpace::Outputs { .. } => {
                    let mut y = DVector::zeros(ck.nrows());
                    y.rows_mut(0, nr).copy_from(&r_of(k));
                    y
                }
            };
            d.add_square(&m, &-yref, o.w.at(k), 1.0);
        }
        // Dynamics.
        let (a, b, cc) = &c.stages[k];
        for i in 0..nx {
            let mut row = unit(lay.x(k, i));
            for j in 0..nu {
                row[lay.u(k, j)] -= b[(i, j)];
            }
            let mut rhs = cc[i];
            if k == 0 {
                for j in 0..nx {
                    rhs += a[(i, j)] * c.x0[j];
                }
            } else {
                for j in 0..nx {
                    row[lay.x(k - 1, j)] -= a[(i, j)];
                }
            }
            d.eq.push((row, rhs));
        }
        // Boxes and rates.
        for i in 0..nx {
            let (lo, hi) = (sp.state_lower[i], sp.state_upper[i]);
            match sp.soft_indices.iter().position(|&s| s == i) {
                None => d.range(unit(lay.x(k, i)), lo, hi),
                Some(s) => {
                    d.range(unit(lay.x(k, i)) + unit(lay.e(k, s)), lo, f64::INFINITY);
                    d.range(unit(lay.x(k, i)) - unit(lay.e(k, s)), f64::NEG_INFINITY, hi);
                }
            }
        }
        for j in 0..nu {
            d.range(unit(lay.u(k, j)), sp.input_lower[j], sp.input_upper[j]);
            let (lo, hi) = (sp.delta_lower[j], sp.delta_upper[j]);
            if k == 0 {
                d.range(unit(lay.u(0, j)), lo + c.u_prev[j], hi + c.u_prev[j]);
            } else {
                d.range(unit(lay.u(k, j)) - unit(lay.u(k - 1, j)), lo, hi);
            }
        }
        if let Some(gr) = &gen.rows {
            let (gk, lo, hi) = (gr.g.at(k), gr.lower.at(k), gr.upper.at(k));
            for r in 0..gr.nc() {
                let mut row = DVector::zeros(nz);
                for i in 0..nx {
                    row[lay.x(k, i)] = gk[(r, i)];
                }
                if let Some(h) = &gr.h {
                    for j in 0..nu {
                        row[lay.u(k, j)] = h.at(k)[(r, j)];
                    }
                }
                match gr.soft.iter().position(|s| s.row == r) {
                    None => d.range(row, lo[r], hi[r]),
                    Some(s) => {
                        let e = unit(lay.e(k, sp.soft_indices.len() + s));
                        d.range(&row + &e, lo[r], f64::INFINITY);
                        d.range(&row - &e, f64::NEG_INFINITY, hi[r]);
                    }
                }
            }
        }
        // Slack penalties.
        for (s, _) in sp.soft_indices.iter().enumerate() {
            d.f[lay.e(k, s)] += sp.slack.rho1;
            d.h[(lay.e(k, s), lay.e(k, s))] += sp.slack.rho2;
        }
        for (s, row) in gen.rows.iter().flat_map(|r| r.soft.iter()).enumerate() {
            let e = lay.e(k, sp.soft_indices.len() + s);
            d.f[e] += row.l1;
            d.h[(e, e)] += row.l2;
        }
    }
    // The last stage: P_N, the terminal output, the terminal set.
    let xn = sel(&|i| lay.x(n - 1, i), nx);
    let pn = match sp.terminal {
        TerminalCost::ScaledQ(f) => &qd * f,
        _ => DMatrix::zeros(nx, nx),
    };
    let target = if tracks {
        -r_of(n - 1)
    } else {
        DVector::zeros(nx)
    };
    d.add_square(&xn, &target, &pn, 1.0);
    if let Some(t) = gen.output.as_ref().and_then(|o| o.terminal.as_ref()) {
        let o = gen.output.as_ref().unwrap();
        let yref = match o.reference {
            ReferenceSpace::States => &t.c * r_of(n - 1),
            ReferenceSpace::Outputs { .. } => {
                let mut y = DVector::zeros(t.c.nrows());
                y.rows_mut(0, nr).copy_from(&r_of(n - 1));
                y
            }
        };
        d.add_square(&(&t.c * &xn), &-yref, &t.w, 1.0);
    }
    if let Some(ts) = &gen.terminal_set {
        for r in 0..ts.g.nrows() {
            let row = (ts.g.row(r) * &xn).transpose();
            match ts.soft.iter().position(|s| s.row == r) {
                None => d.range(row, ts.lower[r], ts.upper[r]),
                Some(s) => {
                    let e = unit(lay.et(s));
                    d.range(&row + &e, ts.lower[r], f64::INFINITY);
                    d.range(&row - &e, f64::NEG_INFINITY, ts.upper[r]);
                    d.f[lay.et(s)] += ts.soft[s].l1;
                    d.h[(lay.et(s), lay.et(s))] += ts.soft[s].l2;
                }
            }
        }
    }
    for e in n * (nu + nx)..nz {
        d.range(unit(e), 0.0, f64::INFINITY);
    }
    (d, lay)
}

enum Reference {
    Infeasible,
    /// The minimiser and whether it was polished (exact) or the interior point's own.
    Solved(DVector<f64>, bool),
    Unknown,
}

/// Clarabel on the stacked QP, then the polish of the module docs.
fn dense_solve(d: &Dense) -> Reference {
    let nz = d.nz;
    let mut trip = (vec![], vec![], vec![]);
    for j in 0..nz {
        for i in 0..=j {
            let v = d.h[(i, j)] + d.h[(j, i)];
            if v != 0.0 {
                trip.0.push(i);
                trip.1.push(j);
                trip.2.push(v);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nz, nz, trip.0, trip.1, trip.2);
    let rows: Vec<&(DVector<f64>, f64)> = d.eq.iter().chain(&d.ineq).collect();
    let mut at = (vec![], vec![], vec![]);
    for (r, (a, _)) in rows.iter().enumerate() {
        for (j, &v) in a.iter().enumerate() {
            if v != 0.0 {
                at.0.push(r);
                at.1.push(j);
                at.2.push(v);
            }
        }
    }
    let a = CscMatrix::new_from_triplets(rows.len(), nz, at.0, at.1, at.2);
    let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
    let cones: Vec<SupportedConeT<f64>> =
        vec![ZeroConeT(d.eq.len()), NonnegativeConeT(d.ineq.len())];
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 400,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        tol_ktratio: 1e-9,
        ..DefaultSettings::default()
    };
    let f: Vec<f64> = d.f.iter().copied().collect();
    let mut solver = DefaultSolver::new(&p, &f, &a, &b, &cones, settings).unwrap();
    solver.solve();
    match solver.solution.status {
        ClStatus::PrimalInfeasible | ClStatus::AlmostPrimalInfeasible => {
            return Reference::Infeasible
        }
        ClStatus::Solved | ClStatus::AlmostSolved => {}
        _ => return Reference::Unknown,
    }
    let z = DVector::from_column_slice(&solver.solution.x);
    // Polish: the equalities and the inequalities held within 1e-7, as equalities.
    let active: Vec<&(DVector<f64>, f64)> =
        d.eq.iter()
            .chain(d.ineq.iter().filter(|(a, b)| a.dot(&z) - b > -1e-7))
            .collect();
    let m = active.len();
    let mut kkt = DMatrix::zeros(nz + m, nz + m);
    let mut rhs = DVector::zeros(nz + m);
    kkt.view_mut((0, 0), (nz, nz))
        .copy_from(&(&d.h + d.h.transpose()));
    rhs.rows_mut(0, nz).copy_from(&-&d.f);
    for (r, (a, b)) in active.iter().enumerate() {
        for j in 0..nz {
            kkt[(nz + r, j)] = a[j];
            kkt[(j, nz + r)] = a[j];
        }
        rhs[nz + r] = *b;
    }
    let polished = kkt
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .ok()
        .map(|s| s.rows(0, nz).into_owned());
    match polished {
        Some(zp)
            if d.max_violation(&zp) <= 1e-9
                && d.cost(&zp) <= d.cost(&z) + 1e-10 * (1.0 + d.cost(&z).abs()) =>
        {
            Reference::Solved(zp, true)
        }
        _ => Reference::Solved(z, false),
    }
}

fn riccati(c: &Case) -> RiccatiMpc {
    let (nx, nu) = (c.x0.len(), c.u_prev.len());
    let lti = |k: usize| {
        let (a, b, cc) = &c.stages[k];
        LtiModel::new(a.clone(), b.clone(), cc.clone()).unwrap()
    };
    let settings = QpSettings {
        eps_abs: 1e-9,
        max_iter: 2000,
        ..QpSettings::default()
    };
    let varying = c.stages.iter().any(|s| s.0 != c.stages[0].0);
    let mut s = RiccatiMpc::new(
        Arc::new(lti(0)),
        &c.spec,
        PredictionGrid::uniform(),
        &settings,
        varying,
    )
    .expect("riccati builds");
    if varying {
        let ltv = LtvModel::new((0..c.spec.horizon).map(lti).collect()).unwrap();
        assert_eq!((ltv.nx(), ltv.nu()), (nx, nu));
        s.update_model(&ltv).unwrap();
    }
    s
}

/// Three cycles of a closed loop (the second and third hot-started from the shifted working
/// set, terminal rows included), each against the dense solve.
fn check(c: &Case) -> Result<(), TestCaseError> {
    let mut s = riccati(c);
    let mut c = Case {
        spec: c.spec.clone(),
        stages: c.stages.clone(),
        x0: c.x0.clone(),
        u_prev: c.u_prev.clone(),
        reference: c.reference.clone(),
    };
    for cycle in 0..3 {
        if !check_cycle(&c, &mut s, cycle)? {
            break;
        }
        let nu = c.u_prev.len();
        let (a, b, cc) = &c.stages[0];
        let u0 = DVector::from_column_slice(&s.inputs()[..nu]);
        let x1 = a * DVector::from_column_slice(&c.x0) + b * &u0 + cc;
        c.x0 = x1.iter().copied().collect();
        c.u_prev = u0.iter().copied().collect();
    }
    Ok(())
}

/// One cycle; `Ok(false)` when there is nothing to go on from (infeasible, no reference).
fn check_cycle(c: &Case, s: &mut RiccatiMpc, cycle: usize) -> Result<bool, TestCaseError> {
    let (d, lay) = stack(c);
    let out = s
        .solve(&MpcInput {
            x0: &c.x0,
            reference: &c.reference,
            u_prev: &c.u_prev,
            first_step_scale: 1.0,
            input_reference: &[],
        })
        .unwrap();
    let (z, polished) = match dense_solve(&d) {
        Reference::Unknown => return Ok(false),
        Reference::Infeasible => {
            prop_assert!(
                !out.info.status.is_optimal(),
                "cycle {cycle}: dense: infeasible, riccati {:?}",
                out.info.status
            );
            return Ok(false);
        }
        Reference::Solved(z, p) => (z, p),
    };
    prop_assert!(
        out.info.status.is_optimal(),
        "cycle {cycle}: riccati {:?}, dense cost {}",
        out.info.status,
        d.cost(&z)
    );
    // The interior point's own answer (no polish) is only as accurate as its tolerance.
    let tol = if polished { 1e-6 } else { 1e-4 };
    let cost = d.cost(&z);
    prop_assert!(
        (out.cost - cost).abs() <= 1e-6 * (1.0 + cost.abs()),
        "cycle {cycle}: cost {} vs dense {cost} (polished {polished})",
        out.cost
    );
    let (nx, nu, n) = (lay.nx, lay.nu, lay.n);
    for k in 0..n {
        for j in 0..nu {
            let (a, b) = (s.inputs()[k * nu + j], z[lay.u(k, j)]);
            prop_assert!(
                (a - b).abs() <= tol * (1.0 + b.abs()),
                "cycle {cycle}: u[{k}][{j}] {a} vs {b}"
            );
        }
        for i in 0..nx {
            let (a, b) = (s.predicted_states()[k * nx + i], z[lay.x(k, i)]);
            prop_assert!(
                (a - b).abs() <= tol * (1.0 + b.abs()),
                "cycle {cycle}: x[{k}][{i}] {a} vs {b}"
            );
        }
    }
    prop_assert_eq!(s.slacks().len(), d.nz - n * (nu + nx));
    for (i, &a) in s.slacks().iter().enumerate() {
        let b = z[n * (nu + nx) + i];
        prop_assert!(
            (a - b).abs() <= tol * (1.0 + b.abs()),
            "cycle {cycle}: slack[{i}] {a} vs {b}"
        );
    }
    Ok(true)
}

fn options() -> impl Strategy<Value = Options> {
    (
        prop::option::of((any::<bool>(), any::<bool>(), any::<bool>())),
        any::<bool>(),
        any::<bool>(),
        prop::option::of(any::<bool>()),
        any::<bool>(),
        prop::option::of(any::<bool>()),
        any::<bool>(),
    )
        .prop_map(
            |(output, per_stage, rate_full, rows, soft_rows, terminal_set, varying)| Options {
                output,
                per_stage,
                rate_full,
                rows,
                soft_rows,
                terminal_set,
                varying,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(384))]

    #[test]
    fn riccati_solves_the_general_class_as_the_stacked_qp(
        seed in any::<u64>(),
        nx in 2usize..5,
        nu in 1usize..3,
        n in 2usize..9,
        o in options(),
    ) {
        check(&random_case(seed, nx, nu, n, o))?;
    }
}

/// Two hard general rows that contradict each other at one stage (`g·x ≥ 0.5` and
/// `−g·x ≥ 0.5`), and a hard terminal set that does (`lo > hi` is refused by validation, so
/// the same pair on `x_N`): reported infeasible, never relaxed.
#[test]
fn contradictory_hard_rows_are_reported_infeasible() {
    for terminal in [false, true] {
        let o = Options {
            output: Some((true, true, false)),
            per_stage: false,
            rate_full: true,
            rows: Some(true),
            soft_rows: false,
            terminal_set: terminal.then_some(false),
            varying: false,
        };
        let mut c = random_case(11, 3, 2, 6, o);
        let g = DMatrix::from_row_slice(2, 3, &[1.0, -0.5, 0.2, -1.0, 0.5, -0.2]);
        if terminal {
            let t = c.spec.general.terminal_set.as_mut().unwrap();
            t.g = g;
            t.lower = vec![0.5, 0.5];
            t.upper = vec![f64::INFINITY; 2];
            t.soft.clear();
        } else {
            let r = c.spec.general.rows.as_mut().unwrap();
            r.g = PerStage::same(g);
            r.h = None;
            r.lower = PerStage::same(vec![0.5, 0.5]);
            r.upper = PerStage::same(vec![f64::INFINITY; 2]);
        }
        c.spec.validate(3, 2).unwrap();
        assert!(matches!(dense_solve(&stack(&c).0), Reference::Infeasible));
        let mut s = riccati(&c);
        let out = s
            .solve(&MpcInput {
                x0: &c.x0,
                reference: &c.reference,
                u_prev: &c.u_prev,
                first_step_scale: 1.0,
                input_reference: &[],
            })
            .unwrap();
        assert_eq!(
            out.info.status,
            SolverStatus::PrimalInfeasible,
            "terminal {terminal}"
        );
    }
}

/// The same comparison on a fixed set of 400 cases, and the mix of references they give:
/// most must be polished (compared to 1e-6), the rest to the interior point's accuracy, and
/// infeasible cases must occur (the random hard rows reach them).
#[test]
fn most_references_are_polished_and_some_cases_are_infeasible() {
    let mut counts = [0usize; 4];
    let mut hot = 0;
    let mut g = Rng(SplitMix64::new(5));
    for seed in 0..400u64 {
        let o = Options {
            output: g.coin(0.7).then(|| (g.coin(0.5), g.coin(0.5), g.coin(0.5))),
            per_stage: g.coin(0.5),
            rate_full: g.coin(0.5),
            rows: g.coin(0.7).then(|| g.coin(0.5)),
            soft_rows: g.coin(0.5),
            terminal_set: g.coin(0.5).then(|| g.coin(0.5)),
            varying: g.coin(0.5),
        };
        let c = random_case(seed, 2 + g.below(3), 1 + g.below(2), 2 + g.below(7), o);
        let (d, _) = stack(&c);
        let i = match dense_solve(&d) {
            Reference::Infeasible => 0,
            Reference::Unknown => 1,
            Reference::Solved(_, true) => 2,
            Reference::Solved(_, false) => 3,
        };
        counts[i] += 1;
        check(&c).unwrap();
        let mut s = riccati(&c);
        let input = MpcInput {
            x0: &c.x0,
            reference: &c.reference,
            u_prev: &c.u_prev,
            first_step_scale: 1.0,
            input_reference: &[],
        };
        s.solve(&input).unwrap();
        if s.solve(&input).unwrap().warm_start == mpc_traits::mpc::WarmStart::Shifted {
            hot += 1;
        }
    }
    let [infeasible, unknown, polished, raw] = counts;
    assert!(
        polished >= 300 && raw + unknown <= 40 && infeasible >= 20,
        "{counts:?}"
    );
    assert!(hot >= 300, "{hot} of 400 second solves hot-started");
}
