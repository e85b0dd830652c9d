//! A fixed MPC case and a bit-exact text dump of its QPs (both formulations), so that the
//! QP of one version of the code can be compared with another's
//! (`tests/data/uniform_grid_qp.txt` was written by the code before the prediction grid).

use mpc_condense::condensed::CondensedQp;
use mpc_condense::sparse::SparseQp;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::qp::QpProblem;
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

/// ZOH over `h` of an upright-double-pendulum-shaped plant with drift: `(A, B, c)`.
pub fn plant(h: f64) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let ac = dmatrix![0.0, 1.0, 0.0, 0.0;
                      30.0, -0.5, -12.0, 0.1;
                      0.0, 0.0, 0.0, 1.0;
                      -25.0, 0.2, 40.0, -0.7];
    let bc = dmatrix![0.0, 0.0; 8.0, -11.0; 0.0, 0.0; -11.0, 25.0];
    let cc = dvector![0.0, 0.3, 0.0, -0.2];
    let mut m = DMatrix::zeros(7, 7);
    m.view_mut((0, 0), (4, 4)).copy_from(&(ac * h));
    m.view_mut((0, 4), (4, 2)).copy_from(&(bc * h));
    m.view_mut((0, 6), (4, 1)).copy_from(&(cc * h));
    let e = m.exp();
    (
        e.view((0, 0), (4, 4)).clone_owned(),
        e.view((0, 4), (4, 2)).clone_owned(),
        e.view((0, 6), (4, 1)).column(0).clone_owned(),
    )
}

/// The case's model at `dt = 0.01`.
pub fn model() -> LtiModel {
    let (a, b, c) = plant(0.01);
    LtiModel::new(a, b, c).unwrap()
}

/// The case's problem: soft velocity bounds, hard position bounds, a rate limit on input 0,
/// DARE terminal weight, every weight non-zero.
pub fn spec() -> MpcSpec {
    MpcSpec {
        horizon: 6,
        weights: Weights {
            q: vec![100.0, 1.0, 80.0, 2.0],
            r: vec![0.01, 0.02],
            s: vec![0.3, 0.1],
        },
        terminal: TerminalCost::Dare,
        state_lower: vec![-2.5, -4.0, -2.5, -4.0],
        state_upper: vec![2.5, 4.0, 2.5, 4.0],
        soft_indices: vec![1, 3],
        slack: SlackPenalty {
            rho1: 1000.0,
            rho2: 10.0,
        },
        input_lower: vec![-20.0, -15.0],
        input_upper: vec![20.0, 15.0],
        delta_lower: vec![-0.5, f64::NEG_INFINITY],
        delta_upper: vec![0.5, f64::INFINITY],
        general: Default::default(),
    }
}

/// The per-cycle data of the case.
pub fn cycle_data() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let x0 = vec![0.1, -0.2, -0.05, 0.3];
    let reference: Vec<f64> = (0..6 * 4).map(|i| 0.01 * (i as f64).sin()).collect();
    let u_prev = vec![1.5, -0.7];
    (x0, reference, u_prev)
}

fn bits(name: &str, v: &[f64], out: &mut String) {
    out.push_str(name);
    for x in v {
        out.push_str(&format!(" {:016x}", x.to_bits()));
    }
    out.push('\n');
}

fn ints(name: &str, v: &[usize], out: &mut String) {
    out.push_str(name);
    for x in v {
        out.push_str(&format!(" {x}"));
    }
    out.push('\n');
}

/// Every number of a QP, bit for bit.
pub fn dump(tag: &str, p: &QpProblem, constant: f64, out: &mut String) {
    ints(&format!("{tag}.P.colptr"), &p.p.colptr, out);
    ints(&format!("{tag}.P.rowval"), &p.p.rowval, out);
    bits(&format!("{tag}.P.nzval"), &p.p.nzval, out);
    ints(&format!("{tag}.A.colptr"), &p.a.colptr, out);
    ints(&format!("{tag}.A.rowval"), &p.a.rowval, out);
    bits(&format!("{tag}.A.nzval"), &p.a.nzval, out);
    bits(&format!("{tag}.q"), &p.q, out);
    bits(&format!("{tag}.l"), &p.l, out);
    bits(&format!("{tag}.u"), &p.u, out);
    bits(&format!("{tag}.lb"), &p.lb, out);
    bits(&format!("{tag}.ub"), &p.ub, out);
    bits(&format!("{tag}.constant"), &[constant], out);
}

/// The dump of both formulations of the case, built with `new` (a loop at `1/dt`) and
/// refreshed once with `first_step_scale = 1`.
pub fn dump_uniform_case() -> String {
    let (model, spec) = (model(), spec());
    let (x0, r, u_prev) = cycle_data();
    let mut out = String::new();
    let mut c = CondensedQp::new(&model, &spec).unwrap();
    c.refresh(&x0, &r, &u_prev, 1.0);
    dump("condensed", c.problem(), c.constant(), &mut out);
    let mut s = SparseQp::new(&model, &spec).unwrap();
    s.refresh(&x0, &r, &u_prev, 1.0);
    dump("sparse", s.problem(), s.constant(), &mut out);
    out
}
