//! `cargo bench -p mpc-tests --features faer --bench dense_kernels`: the framework's dense
//! linear algebra, nalgebra (what the crates use) against faer on the same data, same run.
//!
//! Where dense work happens, at the sizes it happens:
//!
//! - **condensing** (mpc-condense `CondensedQp::prepare_weights`, at configure and on every
//!   retune): `G = 2 ΓᵀQ̄` and `H = G Γ`, with Γ and Q̄ exactly as the crate builds them (Q̄ a
//!   dense block-diagonal matrix). A third variant keeps nalgebra but uses Q̄'s block-diagonal
//!   structure, to show what an algorithmic change would give compared with a faster kernel;
//! - **the DARE** (mpc-condense `dare::solve_dare`, the terminal weight): the crate's function
//!   against the same doubling iteration written with faer (LU inverse, products);
//! - **the mass-matrix factorisation** (model-urdf, forward dynamics and the plant's contact
//!   impulses): `inverse_mass_matrix` (CRBA + the crate's in-place Cholesky) against CRBA +
//!   nalgebra's and faer's Cholesky (`M⁻¹` from the factor);
//! - **the ZOH matrix exponential** (model-urdf `zoh_discretize`, per linearisation): nalgebra's
//!   `exp()` on the augmented `(nx+nu+1)²` matrix; faer has no matrix exponential, so its
//!   dominant kernel, the square product (Padé 13 needs six), is compared at that size.
//!
//! Models: the RRBot (nx = 4, nu = 2) and a 6-joint arm (nx = 12, nu = 6, a generated URDF
//! with UR-like link lengths and masses), both linearised upright by model-urdf and discretised
//! at 10 ms. Each variant's samples are single wall-clock timings, variants interleaved in
//! rounds so machine noise spreads over all of them; median and p99 (nearest rank).
//! faer runs sequentially (`Par::Seq`): the controller's machine is shared with the loop.
//! Writes the Markdown tables to `target/bench-dense.md` as well.

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::DenseSolveCore;
use faer::{Accum, Mat, MatRef, Par, Side};
use model_urdf::{DerivativeMethod, RigidBodyModel};
use mpc_condense::condensed::CondensedQp;
use mpc_condense::dare::solve_dare;
use mpc_tests::{rrbot_spec, RRBOT_URDF};
use mpc_traits::model::{LtiModel, ModelBase};
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use nalgebra::{DMatrix, DVector};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 0.01;

/// A 6-joint serial arm (z, y, y, z, y, z axes; UR5-like lengths and masses) as URDF text.
fn arm6_urdf() -> String {
    let joints = [
        ("0 0 1", "0 0 0.089", 3.7),
        ("0 1 0", "0 0.136 0", 8.4),
        ("0 1 0", "0 -0.120 0.425", 2.3),
        ("0 0 1", "0 0 0.392", 1.2),
        ("0 1 0", "0 0.093 0", 1.2),
        ("0 0 1", "0 0 0.095", 0.19),
    ];
    let mut s = String::from("<robot name=\"arm6\"><link name=\"link0\"/>\n");
    for (i, (axis, xyz, mass)) in joints.iter().enumerate() {
        let _ = write!(
            s,
            "<link name=\"link{c}\"><inertial><origin xyz=\"0 0 0.1\"/><mass value=\"{mass}\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.005\"/>\
             </inertial></link>\n<joint name=\"j{c}\" type=\"revolute\"><parent link=\"link{i}\"/>\
             <child link=\"link{c}\"/><origin xyz=\"{xyz}\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"150\" velocity=\"3\"/>\
             <dynamics damping=\"0.5\"/></joint>\n",
            c = i + 1,
        );
    }
    s + "</robot>"
}

struct Robot {
    name: &'static str,
    rigid: RigidBodyModel,
    model: LtiModel,
    /// The ZOH's augmented matrix `[A_c B_c c_c; 0 0 0] dt`.
    zoh_m: DMatrix<f64>,
}

fn robot(name: &'static str, urdf: &str) -> Robot {
    let rigid = RigidBodyModel::from_urdf_str(urdf).expect("URDF parses");
    let n = rigid.dof();
    let lin = rigid
        .linearize_static_hold(&vec![0.0; n], DerivativeMethod::Analytic)
        .expect("linearisation");
    let disc = lin.discretize(DT).expect("ZOH");
    let (nx, nu) = (2 * n, n);
    let mut zoh_m = DMatrix::zeros(nx + nu + 1, nx + nu + 1);
    zoh_m.view_mut((0, 0), (nx, nx)).copy_from(&(&lin.a * DT));
    zoh_m.view_mut((0, nx), (nx, nu)).copy_from(&(&lin.b * DT));
    Robot {
        name,
        rigid,
        model: disc.to_lti_model().expect("finite model"),
        zoh_m,
    }
}

/// The RRBot problem's shape for any nx = 2·nu: Q = [100, 1, …], R = 0.1, S = 1, DARE terminal.
fn spec_for(nx: usize, n: usize) -> MpcSpec {
    if nx == 4 {
        return rrbot_spec(n, DT, TerminalCost::Dare);
    }
    let nu = nx / 2;
    MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx)
                .map(|i| if i % 2 == 0 { 100.0 } else { 1.0 })
                .collect(),
            r: vec![0.1; nu],
            s: vec![1.0; nu],
        },
        terminal: TerminalCost::Dare,
        state_lower: vec![-3.0; nx],
        state_upper: vec![3.0; nx],
        soft_indices: vec![],
        slack: SlackPenalty {
            rho1: 100.0,
            rho2: 10.0,
        },
        input_lower: vec![-150.0; nu],
        input_upper: vec![150.0; nu],
        delta_lower: vec![f64::NEG_INFINITY; nu],
        delta_upper: vec![f64::INFINITY; nu],
        general: Default::default(),
    }
}

fn faer_ref(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

fn to_nalgebra(m: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / a.norm().max(1e-300)
}

/// One timed variant: a closure run once per sample.
struct Variant<'a> {
    label: String,
    run: Box<dyn FnMut() + 'a>,
    times_us: Vec<f64>,
}

fn variant<'a>(label: impl Into<String>, run: impl FnMut() + 'a) -> Variant<'a> {
    Variant {
        label: label.into(),
        run: Box::new(run),
        times_us: Vec::new(),
    }
}

fn nearest_rank(sorted: &[f64], p: f64) -> f64 {
    let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// Runs the variants interleaved, one sample each per round, until each has `samples`
/// (or the time budget is spent), and appends a table row per variant to `out`.
fn measure(title: &str, mut vs: Vec<Variant<'_>>, budget_s: f64, out: &mut String) {
    for v in vs.iter_mut() {
        (v.run)(); // warm-up
    }
    let start = Instant::now();
    let max_samples = 2000;
    while vs[0].times_us.len() < max_samples
        && (vs[0].times_us.len() < 20 || start.elapsed().as_secs_f64() < budget_s)
    {
        for v in vs.iter_mut() {
            let t = Instant::now();
            (v.run)();
            v.times_us.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    let medians: Vec<f64> = vs
        .iter_mut()
        .map(|v| {
            v.times_us.sort_by(f64::total_cmp);
            nearest_rank(&v.times_us, 0.5)
        })
        .collect();
    let base = medians[0];
    let _ = writeln!(out, "\n### {title}\n");
    let _ = writeln!(
        out,
        "| variant | samples | median µs | p99 µs | median vs first |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|");
    for (v, m) in vs.iter().zip(&medians) {
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {:.1} | {:.2} |",
            v.label,
            v.times_us.len(),
            m,
            nearest_rank(&v.times_us, 0.99),
            m / base
        );
    }
}

/// Q̄ as mpc-condense builds it: blkdiag(Q, …, Q, Q + P_N), dense.
fn qbar(q: &[f64], terminal: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    let nx = q.len();
    let mut m = DMatrix::zeros(nx * n, nx * n);
    for k in 0..n {
        for i in 0..nx {
            m[(k * nx + i, k * nx + i)] = q[i];
        }
    }
    let last = (n - 1) * nx;
    let mut block = m.view_mut((last, last), (nx, nx));
    block += terminal;
    m
}

fn bench_condensing(r: &Robot, n: usize, out: &mut String) {
    let (nx, nu) = (r.model.nx(), r.model.nu());
    let spec = spec_for(nx, n);
    let qp = CondensedQp::new(&r.model, &spec).expect("QP builds");
    let gamma = qp.gamma().clone();
    let terminal =
        mpc_condense::weights::terminal_weight(&r.model, n, spec.terminal, &spec.weights)
            .expect("DARE");
    let qb = qbar(&spec.weights.q, &terminal, n);

    // Reference result and agreement check.
    let g_na = gamma.transpose() * &qb * 2.0;
    let h_na = &g_na * &gamma;
    let (g_fa, h_fa) = condense_faer(&gamma, &qb);
    let (g_bd, h_bd) = condense_block_diagonal(&gamma, &qb, nx);
    let agree = [
        rel_diff(&g_na, &g_fa),
        rel_diff(&h_na, &h_fa),
        rel_diff(&h_na, &h_bd),
        rel_diff(&g_na, &g_bd),
    ]
    .into_iter()
    .fold(0.0, f64::max);

    let title = format!(
        "Condensing G = 2ΓᵀQ̄, H = GΓ — {}, N = {n} (Γ {}×{}), max rel. difference {agree:.1e}",
        r.name,
        nx * n,
        nu * n
    );
    let vs = vec![
        variant("nalgebra (as mpc-condense)", || {
            let g = gamma.transpose() * &qb * 2.0;
            black_box(&g * &gamma);
        }),
        variant("faer (Par::Seq)", || {
            black_box(condense_faer(&gamma, &qb));
        }),
        variant("nalgebra, block-diagonal Q̄", || {
            black_box(condense_block_diagonal(&gamma, &qb, nx));
        }),
    ];
    measure(&title, vs, 3.0, out);
}

fn condense_faer(gamma: &DMatrix<f64>, qb: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (rows, cols) = gamma.shape();
    let mut g = Mat::<f64>::zeros(cols, rows);
    let mut h = Mat::<f64>::zeros(cols, cols);
    let gm = faer_ref(gamma);
    matmul(
        g.as_mut(),
        Accum::Replace,
        gm.transpose(),
        faer_ref(qb),
        2.0,
        Par::Seq,
    );
    matmul(h.as_mut(), Accum::Replace, g.as_ref(), gm, 1.0, Par::Seq);
    (to_nalgebra(&g), to_nalgebra(&h))
}

/// `G` block column by block column: `G_{:,k} = 2 Γ_kᵀ Q̄_kk` (Q̄ is block diagonal).
fn condense_block_diagonal(
    gamma: &DMatrix<f64>,
    qb: &DMatrix<f64>,
    nx: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (rows, cols) = gamma.shape();
    let mut g = DMatrix::zeros(cols, rows);
    for k in 0..rows / nx {
        let gk = gamma.rows(k * nx, nx);
        let qk = qb.view((k * nx, k * nx), (nx, nx));
        g.columns_mut(k * nx, nx).gemm_tr(2.0, &gk, &qk, 0.0);
    }
    let h = &g * gamma;
    (g, h)
}

/// The doubling iteration of `mpc_condense::dare`, with faer's LU and products.
fn dare_faer(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Mat<f64> {
    let n = a.nrows();
    let r_inv = faer_ref(r).llt(Side::Lower).expect("R ≻ 0").inverse();
    let bf = faer_ref(b);
    let mut ak = faer_ref(a).to_owned();
    let mut gk = bf * &r_inv * bf.transpose();
    let mut hk = faer_ref(q).to_owned();
    let eye = Mat::<f64>::identity(n, n);
    for _ in 0..200 {
        let w = (&eye + &gk * &hk).partial_piv_lu().inverse();
        let aw = &ak * &w;
        let a_next = &aw * &ak;
        let g_next = &gk + &aw * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        let change = (&h_next - &hk).norm_l2() / h_next.norm_l2().max(1e-300);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * faer::Scale(0.5);
        hk = (&h_next + h_next.transpose()) * faer::Scale(0.5);
        if change < 1e-13 {
            break;
        }
    }
    hk
}

fn bench_dare(r: &Robot, out: &mut String) {
    let (nx, nu) = (r.model.nx(), r.model.nu());
    let spec = spec_for(nx, 20);
    let st = r.model.stage(0);
    let q = DMatrix::from_diagonal(&DVector::from_column_slice(&spec.weights.q));
    let rr = DMatrix::from_diagonal(&DVector::from_column_slice(&spec.weights.r));
    let p_na = solve_dare(st.a, st.b, &q, &rr).expect("DARE");
    let p_fa = to_nalgebra(&dare_faer(st.a, st.b, &q, &rr));
    let title = format!(
        "DARE (doubling) — {}, nx = {nx}, nu = {nu}, rel. difference {:.1e}",
        r.name,
        rel_diff(&p_na, &p_fa)
    );
    let vs = vec![
        variant("nalgebra (mpc_condense::dare::solve_dare)", || {
            black_box(solve_dare(st.a, st.b, &q, &rr).ok());
        }),
        variant("faer, same iteration", || {
            black_box(dare_faer(st.a, st.b, &q, &rr));
        }),
    ];
    measure(&title, vs, 2.0, out);
}

fn bench_cholesky(r: &Robot, out: &mut String) {
    let n = r.rigid.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let mut ws = r.rigid.workspace();
    let mut m = DMatrix::zeros(n, n);
    let mut inv = DMatrix::zeros(n, n);
    r.rigid.mass_matrix(&mut ws, &q, &mut m).expect("M(q)");
    let inv_faer = to_nalgebra(&faer_ref(&m).llt(Side::Lower).expect("M ≻ 0").inverse());
    r.rigid
        .inverse_mass_matrix(&mut ws, &q, &mut inv)
        .expect("M⁻¹");
    let title = format!(
        "Mass matrix M(q)⁻¹ by Cholesky — {}, n = {n}, rel. difference {:.1e}",
        r.name,
        rel_diff(&inv, &inv_faer)
    );
    let ws = std::cell::RefCell::new(ws);
    let (m, inv) = (std::cell::RefCell::new(m), std::cell::RefCell::new(inv));
    let vs = vec![
        variant(
            "CRBA + model-urdf in-place Cholesky (inverse_mass_matrix)",
            || {
                let _ =
                    r.rigid
                        .inverse_mass_matrix(&mut ws.borrow_mut(), &q, &mut inv.borrow_mut());
            },
        ),
        variant("CRBA + nalgebra Cholesky", || {
            let _ = r
                .rigid
                .mass_matrix(&mut ws.borrow_mut(), &q, &mut m.borrow_mut());
            black_box(m.borrow().clone().cholesky().map(|c| c.inverse()));
        }),
        variant("CRBA + faer Cholesky (llt)", || {
            let _ = r
                .rigid
                .mass_matrix(&mut ws.borrow_mut(), &q, &mut m.borrow_mut());
            black_box(
                faer_ref(&m.borrow())
                    .llt(Side::Lower)
                    .map(|c| c.inverse())
                    .ok(),
            );
        }),
        variant("CRBA alone (mass_matrix)", || {
            let _ = r
                .rigid
                .mass_matrix(&mut ws.borrow_mut(), &q, &mut m.borrow_mut());
        }),
    ];
    measure(&title, vs, 1.5, out);
}

fn bench_expm(r: &Robot, out: &mut String) {
    let m = &r.zoh_m;
    let s = m.nrows();
    let title = format!(
        "ZOH exponential and its kernel — {}, augmented matrix {s}×{s}",
        r.name
    );
    let mf = faer_ref(m);
    let mut prod = Mat::<f64>::zeros(s, s);
    let prod = std::cell::RefCell::new(&mut prod);
    let vs = vec![
        variant("nalgebra exp() (as model-urdf zoh)", || {
            black_box(m.clone().exp());
        }),
        variant("nalgebra product M·M", || {
            black_box(m * m);
        }),
        variant("faer product M·M (Par::Seq)", || {
            let mut p = prod.borrow_mut();
            matmul(p.as_mut(), Accum::Replace, mf, mf, 1.0, Par::Seq);
            black_box(&*p);
        }),
    ];
    measure(&title, vs, 1.5, out);
}

fn main() {
    // `cargo bench` passes `--bench`; nothing to parse.
    let robots = [
        robot("RRBot", RRBOT_URDF),
        robot("6-joint arm", &arm6_urdf()),
    ];
    let mut out = String::from("## Dense kernels: nalgebra vs faer (same run)\n");
    for (r, horizons) in robots.iter().zip([&[20, 50, 100][..], &[20, 50][..]]) {
        for &n in horizons {
            bench_condensing(r, n, &mut out);
        }
    }
    for r in &robots {
        bench_dare(r, &mut out);
    }
    for r in &robots {
        bench_cholesky(r, &mut out);
    }
    for r in &robots {
        bench_expm(r, &mut out);
    }
    println!("{out}");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-dense.md");
    if let Err(e) = std::fs::write(&path, &out) {
        eprintln!("could not write {}: {e}", path.display());
    }
}
