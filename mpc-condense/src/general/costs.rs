//! The output cost's blocks per stage ([`StageCosts`]), written in place so that new output
//! values ([`StageCosts::refill`]) cost no allocation.

use crate::grid::PredictionGrid;
use crate::small::{mul_into, mul_tr_into};
use mpc_traits::mpc::MpcSpec;
use mpc_traits::terms::{OutputCost, ReferenceSpace};
use nalgebra::DMatrix;

/// The output cost's blocks of one stage (see the [module docs](super)), grid weight and
/// terminal output included.
#[derive(Debug, Clone, PartialEq)]
pub struct StageCost {
    /// `Qxx` (`nx × nx`, symmetric).
    pub qxx: DMatrix<f64>,
    /// `Qxu` (`nx × nu`).
    pub qxu: DMatrix<f64>,
    /// `Quu` (`nu × nu`, symmetric).
    pub quu: DMatrix<f64>,
    /// `Lx` (`nx × reference_dim`).
    pub lx: DMatrix<f64>,
    /// `Lu` (`nu × reference_dim`).
    pub lu: DMatrix<f64>,
    /// `K` (`reference_dim × reference_dim`).
    pub k: DMatrix<f64>,
}

impl StageCost {
    fn zeros(nx: usize, nu: usize, nr: usize) -> Self {
        Self {
            qxx: DMatrix::zeros(nx, nx),
            qxu: DMatrix::zeros(nx, nu),
            quu: DMatrix::zeros(nu, nu),
            lx: DMatrix::zeros(nx, nr),
            lu: DMatrix::zeros(nu, nr),
            k: DMatrix::zeros(nr, nr),
        }
    }
}

/// The products of one `(C, D, W)` before symmetrising (`ny` the most outputs of a stage or
/// the terminal).
#[derive(Debug, Clone, PartialEq)]
struct Scratch {
    /// `w CᵀW` (`nx × ny`), `w DᵀW` (`nu × ny`), `w EᵀW` (`nr × ny`).
    cw: DMatrix<f64>,
    dw: DMatrix<f64>,
    ew: DMatrix<f64>,
    /// The unsymmetrised blocks.
    raw: StageCost,
}

/// What a stage's blocks were computed from: its `(C, D, W)`, the grid weight, and (last
/// stage) the terminal output's `(C_N, W_N)`.
#[derive(Debug, Clone, PartialEq)]
struct StageInputs {
    c: DMatrix<f64>,
    d: Option<DMatrix<f64>>,
    w: DMatrix<f64>,
    scale: f64,
    terminal: Option<(DMatrix<f64>, DMatrix<f64>)>,
}

impl StageInputs {
    /// True when `output`'s stage `k` (on `grid`) is what these hold.
    fn holds(&self, output: &OutputCost, k: usize, last: bool, scale: f64) -> bool {
        let d = output.d.as_ref().map(|d| d.at(k));
        let terminal = if last { output.terminal.as_ref() } else { None };
        self.scale == scale
            && self.c == *output.c.at(k)
            && self.d.as_ref() == d
            && self.w == *output.w.at(k)
            && match (&self.terminal, terminal) {
                (None, None) => true,
                (Some((c, w)), Some(t)) => *c == t.c && *w == t.w,
                _ => false,
            }
    }

    /// Copies `output`'s stage `k` in (same shapes: no allocation).
    fn take(&mut self, output: &OutputCost, k: usize, last: bool, scale: f64) {
        self.c.copy_from(output.c.at(k));
        if let (Some(mine), Some(d)) = (self.d.as_mut(), output.d.as_ref()) {
            mine.copy_from(d.at(k));
        }
        self.w.copy_from(output.w.at(k));
        self.scale = scale;
        if let (Some((c, w)), Some(t), true) = (self.terminal.as_mut(), &output.terminal, last) {
            c.copy_from(&t.c);
            w.copy_from(&t.w);
        }
    }
}

/// The output cost of every stage. Built once; [`refill`](Self::refill) rewrites what changed.
#[derive(Debug, Clone, PartialEq)]
pub struct StageCosts {
    stages: Vec<StageCost>,
    /// Per stage, the values its blocks were last computed from (`NaN` scale: never).
    inputs: Vec<StageInputs>,
    /// Per stage, whether the last refill rewrote its blocks.
    changed: Vec<bool>,
    scratch: Scratch,
}

impl StageCosts {
    /// Expands `spec.general.output` on `grid` for a model of `nx` states, `nu` inputs.
    /// `None` without an output cost. `spec` must be validated. Allocates (build time); cost
    /// that of a [`refill`](Self::refill) of every stage.
    pub fn new(spec: &MpcSpec, grid: &PredictionGrid, nx: usize, nu: usize) -> Option<Self> {
        let o = spec.general.output.as_ref()?;
        let nr = o.reference_dim(nx);
        let ny = o.ny().max(o.terminal.as_ref().map_or(0, |t| t.c.nrows()));
        let n = spec.horizon;
        let inputs = (0..n)
            .map(|k| StageInputs {
                c: o.c.at(k).clone(),
                d: o.d.as_ref().map(|d| d.at(k).clone()),
                w: o.w.at(k).clone(),
                scale: f64::NAN,
                terminal: o
                    .terminal
                    .as_ref()
                    .filter(|_| k + 1 == n)
                    .map(|t| (t.c.clone(), t.w.clone())),
            })
            .collect();
        let mut costs = Self {
            stages: vec![StageCost::zeros(nx, nu, nr); n],
            inputs,
            changed: vec![true; n],
            scratch: Scratch {
                cw: DMatrix::zeros(nx, ny),
                dw: DMatrix::zeros(nu, ny),
                ew: DMatrix::zeros(nr, ny),
                raw: StageCost::zeros(nx, nu, nr),
            },
        };
        costs.refill(o, grid);
        Some(costs)
    }

    /// Rewrites the blocks of every stage whose values in `output` (or grid weight) differ
    /// from those they were computed from (the same structure as at [`new`](Self::new):
    /// sizes, reference space and terminal output); a stage whose values are the same keeps
    /// its blocks, bitwise. No allocation; `O(N·ny·(nx+nu+ny))` for the comparison, and
    /// `O((nx+nu)·ny·(nx+nu+ny))` per changed stage. Panics if a shape differs from the
    /// one at `new`.
    pub fn refill(&mut self, output: &OutputCost, grid: &PredictionGrid) {
        let n = self.stages.len();
        for k in 0..n {
            let (last, scale) = (k + 1 == n, grid.stage_scale(k));
            self.changed[k] = !self.inputs[k].holds(output, k, last, scale);
            if !self.changed[k] {
                continue;
            }
            self.inputs[k].take(output, k, last, scale);
            let (c, w) = (output.c.at(k), output.w.at(k));
            let d = output.d.as_ref().map(|d| d.at(k));
            let s = &mut self.scratch;
            s.expand(c, d, w, output.reference, grid.stage_scale(k));
            s.write(&mut self.stages[k], false);
            if k + 1 == n {
                if let Some(t) = &output.terminal {
                    // Not scaled: like P_N it is the tail past the horizon.
                    s.expand(&t.c, None, &t.w, output.reference, 1.0);
                    s.write(&mut self.stages[k], true);
                }
            }
        }
    }

    /// Per stage, whether the last [`refill`](Self::refill) (or [`new`](Self::new), every
    /// stage) rewrote its blocks: a consumer that copied them before copies these alone.
    pub fn changed(&self) -> &[bool] {
        &self.changed
    }

    /// The blocks of stage `k`. Panics if `k ≥ N`.
    pub fn stage(&self, k: usize) -> &StageCost {
        &self.stages[k]
    }
}

impl Scratch {
    /// The raw products `w·(CᵀWC, CᵀWD, DᵀWD, CᵀWE, DᵀWE, EᵀWE)` (`D = 0` when `None`).
    fn expand(
        &mut self,
        c: &DMatrix<f64>,
        d: Option<&DMatrix<f64>>,
        w: &DMatrix<f64>,
        space: ReferenceSpace,
        scale: f64,
    ) {
        let (ny, nx, nu) = (c.nrows(), c.ncols(), self.dw.nrows());
        let nr = self.ew.nrows();
        let mut cw = self.cw.view_mut((0, 0), (nx, ny));
        mul_tr_into(&mut cw, c, w);
        cw *= scale;
        let mut dw = self.dw.view_mut((0, 0), (nu, ny));
        match d {
            Some(d) => {
                mul_tr_into(&mut dw, d, w);
                dw *= scale;
            }
            None => dw.fill(0.0),
        }
        let mut ew = self.ew.view_mut((0, 0), (nr, ny));
        match space {
            // E = C: Eᵀ W = Cᵀ W.
            ReferenceSpace::States => ew.copy_from(&cw),
            // E = [I; 0]: Eᵀ W = the first `dim` rows of W.
            ReferenceSpace::Outputs { dim } => {
                ew.copy_from(&w.view((0, 0), (dim, ny)));
                ew *= scale;
            }
        }
        let r = &mut self.raw;
        mul_into(&mut r.qxx, &cw, c);
        match d {
            Some(d) => {
                mul_into(&mut r.qxu, &cw, d);
                mul_into(&mut r.quu, &dw, d);
            }
            None => {
                r.qxu.fill(0.0);
                r.quu.fill(0.0);
            }
        }
        match space {
            ReferenceSpace::States => {
                r.lx.copy_from(&r.qxx);
                mul_into(&mut r.lu, &dw, c);
                mul_into(&mut r.k, &ew, c);
            }
            ReferenceSpace::Outputs { dim } => {
                r.lx.copy_from(&cw.view((0, 0), (nx, dim)));
                r.lu.copy_from(&dw.view((0, 0), (nu, dim)));
                r.k.copy_from(&ew.view((0, 0), (nr, dim)));
            }
        }
    }

    /// Writes (or, with `add`, adds) the raw products into `out`, symmetrising `Qxx`, `Quu`
    /// and `K`.
    fn write(&self, out: &mut StageCost, add: bool) {
        let r = &self.raw;
        let put = |o: &mut DMatrix<f64>, m: &DMatrix<f64>, sym: bool| {
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    let v = if sym {
                        (m[(i, j)] + m[(j, i)]) * 0.5
                    } else {
                        m[(i, j)]
                    };
                    o[(i, j)] = if add { o[(i, j)] + v } else { v };
                }
            }
        };
        put(&mut out.qxx, &r.qxx, true);
        put(&mut out.qxu, &r.qxu, false);
        put(&mut out.quu, &r.quu, true);
        put(&mut out.lx, &r.lx, false);
        put(&mut out.lu, &r.lu, false);
        put(&mut out.k, &r.k, true);
    }
}
