//! What a configuration costs before anything is built: the memory (bytes) and the work
//! (floating-point operations at setup and per cycle) that a formulation and a backend imply,
//! from the problem sizes alone. Configure uses it to refuse a configuration that would not
//! fit (a `prediction_horizon` of 10 000 asks for tens of gigabytes) with an error, instead of
//! an allocation failure that aborts the process or an OOM kill.
//!
//! # What is counted
//!
//! With `N` the horizon, `nuu = nu·N`, `n` variables and `m` rows of the QP ([`QpShape`]),
//! 8 bytes per `f64` or index; memory in `f64`s, work in floating-point operations:
//!
//! - condensed, kept (twice: the solver's and the retuning copy): `Φ`, `Γ`, `G = 2ΓᵀQ̄` and
//!   the `nx·N` vectors, `2·(nx·N·nx + 2·nuu·nx·N + 4·nx·N)`; setup `nx²·nu·N²` (`Φ`, `Γ`);
//!   cycle `2·(nx²·N + nuu·nx·N) + 4·(n + m)` (the refresh);
//! - condensed, while building (peak, freed): `A` dense, `Q̄`, `G`, the `nuu²` products and
//!   `P` dense, `m·n + (nx·N)² + nuu·nx·N + 8·nuu² + n²`; setup
//!   `2·nuu·(nx·N)² + 2·nuu²·nx·N + 4·nuu³`;
//! - sparse, while building (peak, freed): `A` dense with a one-byte mask, then `P` dense,
//!   `max(1.125·m·n, n²)`; setup `m·n + n²`; cycle `2·nx²·N + 4·(n + m)` (the refresh);
//! - either, kept: the QP in CSC (values + row indices), its vectors and the retuning copy,
//!   `2·(2·nnz(P) + 2·nnz(A) + 5·(n + m))`;
//! - [`BackendClass::DenseActiveSet`]: `H`, `A` dense (twice: adapter and solver), `R⁻¹`,
//!   `M = A R⁻¹`, the working-set factor and vectors, `6·n² + 4·m·n + 12·(n + m)`, and the
//!   CSC data, `2·(nnz(P) + nnz(A))`; setup `n³/3 + m·n²/2`; cycle `2·(n² + nnz(A))` (one
//!   iteration);
//! - [`BackendClass::InteriorPoint`] / [`BackendClass::Admm`]: the KKT matrix `K`
//!   (`n + m + n` rows, `nnz(K) = nnz(P) + nnz(A) + n + K`) and its LDLᵀ factor `L`, values
//!   and indices with their permuted / scaled copies, and vectors,
//!   `4·(nnz(K) + nnz(L)) + 20·K`; setup condensed `n³/3 + nnz(A)·n`, sparse `K·w²`; cycle:
//!   IPM the factorisation again, ADMM `4·nnz(L)` (one iteration).
//!
//! The factor of a sparse KKT matrix is estimated from its structure under a fill-reducing
//! ordering: the condensed problem's dense Hessian block fills in (`n²/2`) and its rows keep
//! their entries; the sparse one is block-banded in stage order, `nnz(L) ≈ K·w` with
//! `w ≈ 2·K/N`. What a part keeps adds up; the building temporaries of the formulation and
//! of the backend are not held at the same time ([`Footprint::transient_bytes`]). Cycle work
//! counts the refresh and **one** backend iteration
//! (the number of iterations depends on the data, not on the shape). The construction peaks
//! are real: both formulations assemble their constraint matrix densely before compressing
//! it, so even the sparse formulation needs `m·n` values for a moment.
//!
//! `mpc-controller`'s `tests/configure_budget.rs` checks, with `allocation-counter`, that the
//! estimate is within a factor of 2 of what `on_configure` allocates at its peak, for every
//! formulation and backend.

use crate::rows::{rate_inputs, state_rows_per_step, StateRowKind};
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::MpcSpec;

const F64: f64 = 8.0;

/// The size of the QP a formulation builds: exact for a problem without general terms
/// ([`mpc_traits::terms`]), whose rows, terminal slacks and entries it does not count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpShape {
    /// Variables `n`.
    pub n: f64,
    /// Constraint rows `m`.
    pub m: f64,
    /// Stored entries of `P` (upper triangle), an upper bound.
    pub nnz_p: f64,
    /// Stored entries of `A`, an upper bound.
    pub nnz_a: f64,
    /// Horizon `N`.
    pub horizon: f64,
}

/// Memory and work of a part, or of the whole configuration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Footprint {
    /// Heap bytes kept once built.
    pub bytes: f64,
    /// Heap bytes needed only while building (freed before the next part is built).
    pub transient_bytes: f64,
    /// Floating-point operations to build everything (configure, and again on a retune).
    pub setup_flops: f64,
    /// Floating-point operations per control cycle: the refresh and one backend iteration.
    pub cycle_flops: f64,
}

impl Footprint {
    /// The most heap this part holds at once: what it keeps plus its building temporaries.
    pub fn peak_bytes(&self) -> f64 {
        self.bytes + self.transient_bytes
    }
}

/// Parts built one after the other, `self` first: what they keep adds up, and each part's
/// temporaries exist only while it is built, so the peak is the larger of `self`'s peak and
/// `self`'s kept memory plus `o`'s peak. The sum's transient is what makes its
/// [`peak_bytes`](Footprint::peak_bytes) exactly that.
impl std::ops::Add for Footprint {
    type Output = Footprint;
    fn add(self, o: Footprint) -> Footprint {
        Footprint {
            bytes: self.bytes + o.bytes,
            transient_bytes: (self.transient_bytes - o.bytes)
                .max(o.transient_bytes)
                .max(0.0),
            setup_flops: self.setup_flops + o.setup_flops,
            cycle_flops: self.cycle_flops + o.cycle_flops,
        }
    }
}

/// How a backend stores and factors the QP (what its memory and work grow with).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendClass {
    /// Dense `n × n` Hessian factor and dense constraint rows (`solver-activeset`).
    DenseActiveSet,
    /// Sparse LDLᵀ of the KKT matrix, refactored every iteration (Clarabel).
    InteriorPoint,
    /// Sparse LDLᵀ of the KKT matrix, factored at setup and again only when `ρ`, the
    /// equality rows or the matrices change (OSQP).
    Admm,
}

/// The estimate of a configuration: the QP's shape and the parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The QP.
    pub shape: QpShape,
    /// The formulation (prediction matrices, the QP, construction temporaries, the copy kept
    /// for retuning).
    pub formulation: Footprint,
    /// The backend's workspace (`None` when the backend's class is not known).
    pub backend: Option<Footprint>,
}

impl Estimate {
    /// Formulation and backend together ([`Footprint::peak_bytes`] of it is the estimate of
    /// configure's peak).
    pub fn total(&self) -> Footprint {
        self.formulation + self.backend.unwrap_or_default()
    }
}

/// The shape of the QP that `kind` builds for `spec` with `nx` states and `nu` inputs
/// (general terms not counted: [`QpShape`]). Allocates two short row lists;
/// `O(nx·soft_indices.len() + nu)`.
pub fn qp_shape(kind: FormulationKind, nx: usize, nu: usize, spec: &MpcSpec) -> QpShape {
    let n_h = spec.horizon as f64;
    let (nxf, nuf, ns) = (nx as f64, nu as f64, spec.n_soft() as f64);
    let nrate = rate_inputs(spec).len() as f64;
    let nuu = nuf * n_h;
    let rate_nnz = nrate * (2.0 * n_h - 1.0).max(0.0);
    match kind {
        FormulationKind::Condensed => {
            let rows = state_rows_per_step(spec, true);
            let soft = rows.iter().filter(|r| r.kind != StateRowKind::Hard).count() as f64;
            let nsr = rows.len() as f64;
            QpShape {
                n: nuu + ns * n_h,
                m: (nsr + nrate) * n_h,
                nnz_p: nuu * (nuu + 1.0) / 2.0 + ns * n_h,
                // A state row of step k reads Γ's row: nu·(k+1) entries, plus its slack.
                nnz_a: nsr * nuf * n_h * (n_h + 1.0) / 2.0 + soft * n_h + rate_nnz,
                horizon: n_h,
            }
        }
        FormulationKind::Sparse => {
            let soft = state_rows_per_step(spec, false).len() as f64;
            QpShape {
                n: (nuf + nxf + ns) * n_h,
                m: (nxf + soft + nrate) * n_h,
                nnz_p: nuu + nuf * (n_h - 1.0) + nxf * n_h + nxf * (nxf - 1.0) / 2.0 + ns * n_h,
                nnz_a: nxf * n_h
                    + nxf * nuf * n_h
                    + nxf * nxf * (n_h - 1.0)
                    + 2.0 * soft * n_h
                    + rate_nnz,
                horizon: n_h,
            }
        }
    }
}

/// Bytes of the QP itself in CSC form with its vectors, and of the copy the retuning session
/// keeps ([`QpMpc::tuner`](crate::QpMpc) clones the formulation).
fn qp_storage(s: &QpShape) -> f64 {
    2.0 * F64 * (2.0 * s.nnz_p + 2.0 * s.nnz_a + 5.0 * (s.n + s.m))
}

/// Memory and work of the formulation `kind` on a QP of shape `s` (the module's table).
/// Arithmetic only: `O(1)`, no allocation.
pub fn formulation_footprint(
    kind: FormulationKind,
    nx: usize,
    nu: usize,
    s: &QpShape,
) -> Footprint {
    let (n, m, n_h) = (s.n, s.m, s.horizon);
    let (nxf, nuf) = (nx as f64, nu as f64);
    match kind {
        FormulationKind::Condensed => {
            let nxn = nxf * n_h;
            let nuu = nuf * n_h;
            // Kept (twice: the solver's and the retuning copy): Φ, Γ, G.
            let kept = 2.0 * F64 * (nxn * nxf + 2.0 * nuu * nxn + 4.0 * nxn);
            // Peak while building: dense A, then Q̄, G, the nuu² products and the dense P.
            let building = F64 * (m * n + nxn * nxn + nuu * nxn + 8.0 * nuu * nuu + n * n);
            Footprint {
                bytes: kept + qp_storage(s),
                transient_bytes: building,
                setup_flops: 2.0 * nuu * nxn * nxn
                    + 2.0 * nuu * nuu * nxn
                    + 4.0 * nuu * nuu * nuu
                    + nxf * nxf * nuf * n_h * n_h,
                cycle_flops: 2.0 * (nxf * nxn + nuu * nxn) + 4.0 * (n + m),
            }
        }
        FormulationKind::Sparse => Footprint {
            bytes: qp_storage(s),
            // Dense A with its keep mask (one byte per entry) while the rows are built, then
            // (A already freed) the dense Hessian while the weights are applied.
            transient_bytes: F64 * (1.125 * m * n).max(n * n),
            setup_flops: m * n + n * n,
            cycle_flops: 2.0 * nxf * nxf * n_h + 4.0 * (n + m),
        },
    }
}

/// Memory and work of a backend of `class` on a QP of shape `s` built by `kind` (the
/// module's table). Arithmetic only: `O(1)`, no allocation.
pub fn backend_footprint(class: BackendClass, kind: FormulationKind, s: &QpShape) -> Footprint {
    let (n, m) = (s.n, s.m);
    match class {
        BackendClass::DenseActiveSet => Footprint {
            bytes: F64 * (6.0 * n * n + 4.0 * m * n + 12.0 * (n + m)) + 16.0 * (s.nnz_p + s.nnz_a),
            transient_bytes: 0.0,
            setup_flops: n * n * n / 3.0 + m * n * n / 2.0,
            cycle_flops: 2.0 * (n * n + s.nnz_a),
        },
        BackendClass::InteriorPoint | BackendClass::Admm => {
            // KKT: P, A, the bound rows (≤ n) and a diagonal.
            let k = n + m + n;
            let nnz_k = s.nnz_p + s.nnz_a + n + k;
            let (nnz_l, factor) = match kind {
                // The dense Hessian block fills in completely, the rows keep their entries
                // (eliminated first by the fill-reducing ordering).
                FormulationKind::Condensed => (
                    n * (n + 1.0) / 2.0 + s.nnz_a + k,
                    n * n * n / 3.0 + s.nnz_a * n,
                ),
                // Block-banded in stage order: bandwidth about two stages.
                FormulationKind::Sparse => {
                    let w = (2.0 * k / s.horizon.max(1.0)).min(k);
                    ((k * w).max(nnz_k), k * w * w)
                }
            };
            Footprint {
                // Values and indices of K and L, and their permuted / scaled copies.
                bytes: 2.0 * 16.0 * (nnz_k + nnz_l) + F64 * 20.0 * k,
                transient_bytes: 0.0,
                setup_flops: factor,
                cycle_flops: match class {
                    BackendClass::InteriorPoint => factor,
                    _ => 4.0 * nnz_l,
                },
            }
        }
    }
}

/// The estimate for formulation `kind` and a backend of `class` (`None` when unknown: only
/// the formulation is counted). Nothing is built: [`qp_shape`] and arithmetic.
pub fn estimate(
    kind: FormulationKind,
    class: Option<BackendClass>,
    nx: usize,
    nu: usize,
    spec: &MpcSpec,
) -> Estimate {
    let shape = qp_shape(kind, nx, nu, spec);
    Estimate {
        shape,
        formulation: formulation_footprint(kind, nx, nu, &shape),
        backend: class.map(|c| backend_footprint(c, kind, &shape)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formulation::Formulation;
    use mpc_traits::model::LtiModel;
    use mpc_traits::mpc::{SlackPenalty, TerminalCost, Weights};
    use nalgebra::DMatrix;

    fn spec(horizon: usize) -> MpcSpec {
        let inf = f64::INFINITY;
        MpcSpec {
            horizon,
            weights: Weights {
                q: vec![1.0; 4],
                r: vec![0.1; 2],
                s: vec![0.01; 2],
            },
            terminal: TerminalCost::None,
            state_lower: vec![-1.0, -2.0, -1.0, -2.0],
            state_upper: vec![1.0, 2.0, 1.0, 2.0],
            soft_indices: vec![1, 3],
            slack: SlackPenalty {
                rho1: 100.0,
                rho2: 10.0,
            },
            input_lower: vec![-5.0; 2],
            input_upper: vec![5.0; 2],
            delta_lower: vec![-1.0, -inf],
            delta_upper: vec![1.0, inf],
            general: Default::default(),
        }
    }

    #[test]
    fn the_shape_is_the_built_qp_s() {
        let a = DMatrix::from_fn(4, 4, |r, c| if r == c { 1.0 } else { 0.01 });
        let b = DMatrix::from_fn(4, 2, |r, c| 0.1 * (r + c + 1) as f64);
        let model = LtiModel::linear(a, b).unwrap();
        for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
            let sp = spec(7);
            let f = Formulation::new(kind, &model, &sp).unwrap();
            let s = qp_shape(kind, 4, 2, &sp);
            let p = f.problem();
            assert_eq!((s.n, s.m), (p.n() as f64, p.m() as f64), "{kind:?}");
            // Entry counts are upper bounds (a zero of Γ or B is not stored), and close.
            assert_eq!(s.nnz_p, p.p.nnz() as f64, "{kind:?} P");
            let nnz_a = p.a.nnz() as f64;
            assert!(
                nnz_a <= s.nnz_a && s.nnz_a <= 1.5 * nnz_a,
                "{kind:?} A: {nnz_a} vs {}",
                s.nnz_a
            );
        }
    }

    #[test]
    fn a_horizon_of_ten_thousand_is_tens_of_gigabytes_condensed() {
        let e = estimate(
            FormulationKind::Condensed,
            Some(BackendClass::DenseActiveSet),
            4,
            2,
            &spec(10_000),
        );
        // The dense A alone that aborted `rrbot solve`: 80 000 × 40 000 f64 = 25.6 GB.
        assert!(e.total().peak_bytes() > 25.6e9, "{:?}", e.total());
        let small = estimate(
            FormulationKind::Sparse,
            Some(BackendClass::Admm),
            4,
            2,
            &spec(20),
        );
        assert!(small.total().peak_bytes() < 10e6, "{:?}", small.total());
    }
}
