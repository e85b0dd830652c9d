//! Both formulations with the general terms (output cost with full per-stage weights in both
//! reference spaces, terminal output, full rate weight, general rows hard and soft, a terminal
//! set) against an independent evaluation of the documented cost and rows by forward
//! simulation (`mpc_traits::terms` docs), for random models, terms, states, references and
//! points `(U, ε)`.

#![allow(clippy::needless_range_loop)]

#[path = "common/qp_cost.rs"]
mod qp_cost;
use mpc_condense::Formulation;
use mpc_traits::model::{LtiModel, ModelBase};
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use qp_cost::qp_cost;

#[derive(Debug, Clone)]
struct Case {
    model: LtiModel,
    spec: MpcSpec,
    x0: Vec<f64>,
    r: Vec<f64>,
    u_prev: Vec<f64>,
    u: Vec<f64>,
    eps: Vec<f64>,
}

struct Rnd(u64);
impl Rnd {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % 20_000) as f64 / 10_000.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.next())
    }
    /// A random PSD matrix of rank ≤ `rank`.
    fn psd(&mut self, n: usize, rank: usize) -> DMatrix<f64> {
        let f = self.mat(n, rank);
        &f * f.transpose()
    }
    fn per_stage(
        &mut self,
        n: usize,
        each: bool,
        mut f: impl FnMut(&mut Self) -> DMatrix<f64>,
    ) -> PerStage<DMatrix<f64>> {
        if each {
            PerStage::each((0..n).map(|_| f(self)).collect())
        } else {
            PerStage::same(f(self))
        }
    }
}

fn case() -> impl Strategy<Value = Case> {
    (
        1usize..4,
        1usize..3,
        1usize..5,
        any::<u64>(),
        any::<[bool; 6]>(),
    )
        .prop_map(|(nx, nu, n, seed, flags)| {
            let mut g = Rnd(seed | 1);
            let [each, feedthrough, outputs_space, terminal, rate, soft] = flags;
            let model = LtiModel::new(
                g.mat(nx, nx) * 0.8,
                g.mat(nx, nu),
                DVector::from_fn(nx, |_, _| 0.0),
            )
            .unwrap();
            let ny = 1 + (seed as usize % 3);
            let nc = 1 + (seed as usize / 7 % 3);
            let output = OutputCost {
                offset: None,
                c: g.per_stage(n, each, |g| g.mat(ny, nx)),
                d: feedthrough.then(|| g.per_stage(n, each, |g| g.mat(ny, nu))),
                w: g.per_stage(n, each, |g| g.psd(ny, 1 + ny / 2)),
                reference: if outputs_space {
                    ReferenceSpace::Outputs {
                        dim: 1 + seed as usize % ny,
                    }
                } else {
                    ReferenceSpace::States
                },
                terminal: terminal.then(|| TerminalOutput {
                    c: g.mat(ny, nx),
                    w: g.psd(ny, ny),
                }),
            };
            let lo: Vec<f64> = (0..nc).map(|_| -0.5 - g.next().abs()).collect();
            let hi: Vec<f64> = (0..nc).map(|_| 0.5 + g.next().abs()).collect();
            let rows = GeneralRows {
                g: g.per_stage(n, each, |g| g.mat(nc, nx)),
                h: feedthrough.then(|| g.per_stage(n, each, |g| g.mat(nc, nu))),
                lower: PerStage::same(lo),
                upper: PerStage::same(hi),
                soft: if soft {
                    vec![SoftRow {
                        row: 0,
                        l1: 2.0,
                        l2: 3.0,
                    }]
                } else {
                    vec![]
                },
            };
            let terminal_set = terminal.then(|| TerminalSet {
                g: g.mat(2, nx),
                lower: vec![-1.0, f64::NEG_INFINITY],
                upper: vec![1.0, 0.5],
                soft: if soft {
                    vec![SoftRow {
                        row: 1,
                        l1: 1.0,
                        l2: 0.5,
                    }]
                } else {
                    vec![]
                },
            });
            let spec = MpcSpec {
                horizon: n,
                weights: Weights {
                    q: (0..nx).map(|_| g.next().abs()).collect(),
                    r: (0..nu).map(|_| g.next().abs() + 0.1).collect(),
                    s: (0..nu).map(|_| g.next().abs()).collect(),
                },
                terminal: TerminalCost::ScaledQ(2.0),
                state_lower: vec![-1.0; nx],
                state_upper: vec![1.0; nx],
                soft_indices: (0..nx).filter(|i| i % 2 == 1).collect(),
                slack: SlackPenalty {
                    rho1: 3.0,
                    rho2: 2.0,
                },
                input_lower: vec![-1.0; nu],
                input_upper: vec![1.0; nu],
                delta_lower: vec![-0.5; nu],
                delta_upper: vec![0.5; nu],
                general: GeneralTerms {
                    output: Some(output),
                    rate_weight: rate.then(|| g.psd(nu, nu)),
                    rows: Some(rows),
                    terminal_set,
                },
            };
            spec.validate(nx, nu).unwrap();
            let nr = spec.reference_dim(nx);
            let slacks = spec.dims(nx, nu).slack_len();
            Case {
                x0: (0..nx).map(|_| g.next()).collect(),
                r: (0..nr * n).map(|_| g.next()).collect(),
                u_prev: (0..nu).map(|_| g.next()).collect(),
                u: (0..nu * n).map(|_| g.next()).collect(),
                eps: (0..slacks).map(|_| g.next().abs()).collect(),
                model,
                spec,
            }
        })
}

fn simulate(c: &Case) -> Vec<DVector<f64>> {
    let nu = c.model.nu();
    let mut x = DVector::from_column_slice(&c.x0);
    (0..c.spec.horizon)
        .map(|k| {
            x = c.model.a() * &x
                + c.model.b() * DVector::from_column_slice(&c.u[k * nu..(k + 1) * nu]);
            x.clone()
        })
        .collect()
}

/// The documented cost, term by term, from the spec's own fields.
fn direct_cost(c: &Case) -> f64 {
    let (nx, nu, n) = (c.model.nx(), c.model.nu(), c.spec.horizon);
    let (w, gen) = (&c.spec.weights, &c.spec.general);
    let o = gen.output.as_ref().unwrap();
    let nr = c.spec.reference_dim(nx);
    let xs = simulate(c);
    let tracks = matches!(o.reference, ReferenceSpace::States);
    let mut j = 0.0;
    let mut up = DVector::from_column_slice(&c.u_prev);
    for k in 0..n {
        let x = &xs[k];
        let u = DVector::from_column_slice(&c.u[k * nu..(k + 1) * nu]);
        let r = DVector::from_column_slice(&c.r[k * nr..(k + 1) * nr]);
        let e = if tracks { x - &r } else { x.clone() };
        j += (0..nx).map(|i| w.q[i] * e[i] * e[i]).sum::<f64>();
        if k + 1 == n {
            j += 2.0 * (0..nx).map(|i| w.q[i] * e[i] * e[i]).sum::<f64>(); // P_N = 2Q
        }
        let du = &u - &up;
        j += (0..nu)
            .map(|i| w.r[i] * u[i] * u[i] + w.s[i] * du[i] * du[i])
            .sum::<f64>();
        if let Some(s) = &gen.rate_weight {
            j += du.dot(&(s * &du));
        }
        let ck = o.c.at(k);
        let yref = |rows: usize, c: &DMatrix<f64>| {
            if tracks {
                c * &r
            } else {
                DVector::from_fn(rows, |i, _| if i < nr { r[i] } else { 0.0 })
            }
        };
        let mut y = ck * x - yref(ck.nrows(), ck);
        if let Some(d) = &o.d {
            y += d.at(k) * &u;
        }
        j += y.dot(&(o.w.at(k) * &y));
        if k + 1 == n {
            if let Some(t) = &o.terminal {
                let y = &t.c * x - yref(t.c.nrows(), &t.c);
                j += y.dot(&(&t.w * &y));
            }
        }
        up = u;
    }
    let (per, term) = (gen.soft_rows(), gen.soft_terminal_rows());
    let ns = c.spec.n_soft();
    let ns_x = c.spec.soft_indices.len();
    for k in 0..n {
        for s in 0..ns {
            let e = c.eps[k * ns + s];
            let (l1, l2) = if s < ns_x {
                (3.0, 2.0)
            } else {
                (per[s - ns_x].l1, per[s - ns_x].l2)
            };
            j += l1 * e + l2 * e * e;
        }
    }
    for (s, row) in term.iter().enumerate() {
        let e = c.eps[n * ns + s];
        j += row.l1 * e + row.l2 * e * e;
    }
    j
}

/// The general and terminal rows hold at `(U, ε)`, evaluated directly.
fn direct_rows_hold(c: &Case) -> bool {
    let (nu, n) = (c.model.nu(), c.spec.horizon);
    let gen = &c.spec.general;
    let xs = simulate(c);
    let ns = c.spec.n_soft();
    let ns_x = c.spec.soft_indices.len();
    let within = |v: f64, lo: f64, hi: f64, e: f64| v >= lo - e - 1e-9 && v <= hi + e + 1e-9;
    let rows = gen.rows.as_ref().unwrap();
    for k in 0..n {
        let u = DVector::from_column_slice(&c.u[k * nu..(k + 1) * nu]);
        let mut v = rows.g.at(k) * &xs[k];
        if let Some(h) = &rows.h {
            v += h.at(k) * &u;
        }
        for i in 0..rows.nc() {
            let e = rows
                .soft
                .iter()
                .position(|s| s.row == i)
                .map_or(0.0, |s| c.eps[k * ns + ns_x + s]);
            if !within(v[i], rows.lower.at(k)[i], rows.upper.at(k)[i], e) {
                return false;
            }
        }
    }
    if let Some(t) = &gen.terminal_set {
        let v = &t.g * &xs[n - 1];
        for i in 0..t.g.nrows() {
            let e = t
                .soft
                .iter()
                .position(|s| s.row == i)
                .map_or(0.0, |s| c.eps[n * ns + s]);
            if !within(v[i], t.lower[i], t.upper[i], e) {
                return false;
            }
        }
    }
    true
}

fn points(c: &Case, f: &Formulation) -> Vec<f64> {
    match f.kind() {
        FormulationKind::Condensed => c.u.iter().chain(&c.eps).copied().collect(),
        FormulationKind::Sparse => {
            let xs: Vec<f64> = simulate(c)
                .iter()
                .flat_map(|x| x.iter().copied().collect::<Vec<_>>())
                .collect();
            c.u.iter().chain(&xs).chain(&c.eps).copied().collect()
        }
    }
}

/// The rows of the general blocks (every block after the rate rows) hold at `z`.
fn general_blocks_hold(f: &Formulation, z: &[f64]) -> bool {
    let p = f.problem();
    let mut az = vec![0.0; p.m()];
    p.a.mul_add(z, &mut az);
    let blocks = f.row_layout().blocks();
    let start = blocks[blocks.len() - 2].start;
    (start..p.m()).all(|i| az[i] >= p.l[i] - 1e-9 && az[i] <= p.u[i] + 1e-9)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Both QP objectives equal the documented cost at any point.
    #[test]
    fn both_formulations_evaluate_the_documented_cost(c in case()) {
        let want = direct_cost(&c);
        for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
            let mut f = Formulation::new(kind, &c.model, &c.spec).unwrap();
            f.refresh(&c.x0, &c.r, &c.u_prev, 1.0);
            let got = qp_cost(&f, &points(&c, &f));
            prop_assert!((got - want).abs() <= 1e-8 * (1.0 + want.abs()), "{:?}: {} vs {}", kind, got, want);
        }
    }

    /// A point satisfies the general and terminal rows of each form iff it satisfies them as
    /// documented.
    #[test]
    fn both_formulations_encode_the_documented_rows(c in case()) {
        let want = direct_rows_hold(&c);
        for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
            let mut f = Formulation::new(kind, &c.model, &c.spec).unwrap();
            f.refresh(&c.x0, &c.r, &c.u_prev, 1.0);
            prop_assert_eq!(general_blocks_hold(&f, &points(&c, &f)), want, "{:?}", kind);
        }
    }
}

#[test]
fn the_condensed_form_refuses_general_terms_with_a_time_varying_model() {
    let model = LtiModel::linear(DMatrix::identity(1, 1), DMatrix::identity(1, 1)).unwrap();
    let spec = MpcSpec {
        horizon: 2,
        weights: Weights {
            q: vec![1.0],
            r: vec![1.0],
            s: vec![0.0],
        },
        terminal: TerminalCost::None,
        state_lower: vec![f64::NEG_INFINITY],
        state_upper: vec![f64::INFINITY],
        soft_indices: vec![],
        slack: SlackPenalty {
            rho1: 0.0,
            rho2: 1.0,
        },
        input_lower: vec![-1.0],
        input_upper: vec![1.0],
        delta_lower: vec![f64::NEG_INFINITY],
        delta_upper: vec![f64::INFINITY],
        general: GeneralTerms {
            output: Some(OutputCost::tracking(
                DMatrix::identity(1, 1),
                DMatrix::identity(1, 1),
            )),
            ..Default::default()
        },
    };
    let grid = mpc_condense::PredictionGrid::uniform();
    let e = Formulation::time_varying(FormulationKind::Condensed, &model, &spec, grid).unwrap_err();
    assert_eq!(e.field, "formulation");
    assert!(Formulation::time_varying(FormulationKind::Sparse, &model, &spec, grid).is_ok());
}
