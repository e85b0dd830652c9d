//! One type for either formulation, so that the MPC layer handles both the same way.

use crate::blocks::BlockLayout;
use crate::condensed::CondensedQp;
use crate::grid::PredictionGrid;
use crate::sparse::SparseQp;
use mpc_traits::error::{ConfigError, SolverError};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{MpcDims, MpcSpec, Weights};
use mpc_traits::qp::QpProblem;

/// A QP formulation of the MPC problem.
#[derive(Debug, Clone)]
pub enum Formulation {
    /// States substituted out.
    Condensed(CondensedQp),
    /// States kept, dynamics as equalities.
    Sparse(SparseQp),
}

macro_rules! each {
    ($self:expr, $f:ident => $e:expr) => {
        match $self {
            Formulation::Condensed($f) => $e,
            Formulation::Sparse($f) => $e,
        }
    };
}

impl Formulation {
    /// Builds the formulation of `kind` on the uniform grid. Refused as
    /// [`CondensedQp::new`] and [`SparseQp::new`] are (a [`ConfigError`] naming the field).
    /// Allocates (setup time).
    pub fn new(
        kind: FormulationKind,
        model: &dyn ModelBase,
        spec: &MpcSpec,
    ) -> Result<Self, ConfigError> {
        Self::on_grid(kind, model, spec, PredictionGrid::uniform())
    }

    /// Builds the formulation of `kind` on `grid` ([`crate::grid`]); `model` is the `dt` model.
    /// Refused as [`CondensedQp::on_grid`] and [`SparseQp::on_grid`] are. Allocates (setup
    /// time).
    pub fn on_grid(
        kind: FormulationKind,
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
    ) -> Result<Self, ConfigError> {
        Ok(match kind {
            FormulationKind::Condensed => Self::Condensed(CondensedQp::on_grid(model, spec, grid)?),
            FormulationKind::Sparse => Self::Sparse(SparseQp::on_grid(model, spec, grid)?),
        })
    }

    /// [`on_grid`](Self::on_grid) for a model that changes every cycle
    /// ([`update_model`](Self::update_model)): structural sparsity and the storage of the
    /// re-condensing are allocated here. Refused as [`CondensedQp::time_varying`] and
    /// [`SparseQp::time_varying`] are (the condensed form refuses general terms, naming
    /// `formulation`).
    pub fn time_varying(
        kind: FormulationKind,
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
    ) -> Result<Self, ConfigError> {
        Ok(match kind {
            FormulationKind::Condensed => {
                Self::Condensed(CondensedQp::time_varying(model, spec, grid)?)
            }
            FormulationKind::Sparse => Self::Sparse(SparseQp::time_varying(model, spec, grid)?),
        })
    }

    /// True when built by [`time_varying`](Self::time_varying).
    pub fn supports_model_update(&self) -> bool {
        each!(self, f => f.supports_model_update())
    }

    /// Takes a new model whose stage `k` is stage `k` on the grid (see
    /// [`CondensedQp::update_model`], [`SparseQp::update_model`]). Refused with
    /// [`SolverError::Dimension`] for a model of other sizes and [`SolverError::InvalidData`]
    /// unless built by [`time_varying`](Self::time_varying). No allocation; cost
    /// `O(N·nx³ + N²·nx·nu·(nx + nu))` condensed, `O(nnz(A) + N·nx)` sparse.
    pub fn update_model(&mut self, staged: &dyn ModelBase) -> Result<(), SolverError> {
        each!(self, f => f.update_model(staged))
    }

    /// True when [`update_general`](Self::update_general) can run: the sparse form. The
    /// condensed form substitutes the states out, so new general values would change `ΓᵀQ̄gΓ`
    /// and `GΓ` — a dense `O((nu·N)²·nx·N)` product per cycle — and it refuses them, as it
    /// refuses general terms with a model that changes.
    pub fn supports_general_update(&self) -> bool {
        matches!(self, Self::Sparse(_))
    }

    /// Takes new values of the general terms ([`SparseQp::update_general`]: refused, naming
    /// the field, when their structure differs or a value is not finite). No allocation. The
    /// condensed form refuses with [`SolverError::InvalidData`]
    /// ([`supports_general_update`](Self::supports_general_update)).
    pub fn update_general(
        &mut self,
        terms: &mpc_traits::terms::GeneralTerms,
    ) -> Result<(), SolverError> {
        match self {
            Self::Sparse(f) => f.update_general(terms),
            Self::Condensed(_) => Err(SolverError::InvalidData(
                "the condensed formulation cannot take new general-term values each cycle (use formulation: sparse, or the riccati solver)".into(),
            )),
        }
    }

    /// True when a model update changes the Hessian (condensed) and not only `A` (sparse).
    pub fn model_changes_hessian(&self) -> bool {
        matches!(self, Self::Condensed(_))
    }

    /// The prediction grid it was built on.
    pub fn grid(&self) -> PredictionGrid {
        each!(self, f => f.grid())
    }

    /// Which kind.
    pub fn kind(&self) -> FormulationKind {
        match self {
            Self::Condensed(_) => FormulationKind::Condensed,
            Self::Sparse(_) => FormulationKind::Sparse,
        }
    }
    /// Problem sizes.
    pub fn dims(&self) -> MpcDims {
        each!(self, f => f.dims())
    }
    /// The general terms with their current values (those of the last general update).
    pub fn general(&self) -> &mpc_traits::terms::GeneralTerms {
        each!(self, f => f.general())
    }
    /// The QP with the data of the last refresh.
    pub fn problem(&self) -> &QpProblem {
        each!(self, f => f.problem())
    }
    /// Variable blocks.
    pub fn variable_layout(&self) -> &BlockLayout {
        each!(self, f => f.variable_layout())
    }
    /// Row blocks.
    pub fn row_layout(&self) -> &BlockLayout {
        each!(self, f => f.row_layout())
    }
    /// Constant of the cost at the last refresh.
    pub fn constant(&self) -> f64 {
        each!(self, f => f.constant())
    }
    /// Refreshes for a state, an expanded reference trajectory (`reference_dim·N`), `u₋₁` and
    /// the scale of the first rate row (control period / dt). No allocation; cost as
    /// [`CondensedQp::refresh`], [`SparseQp::refresh`]. Panics if a slice is shorter than
    /// that.
    pub fn refresh(
        &mut self,
        x0: &[f64],
        reference: &[f64],
        u_prev: &[f64],
        first_step_scale: f64,
    ) {
        each!(self, f => f.refresh(x0, reference, u_prev, first_step_scale))
    }
    /// Length of a weight update's data ([`prepare_weights`](Self::prepare_weights)).
    pub fn weight_data_len(&self) -> usize {
        each!(self, f => f.weight_data_len())
    }
    /// Computes the weight-dependent data for `weights` into `out`
    /// ([`weight_data_len`](Self::weight_data_len) values), to run off the real-time thread.
    /// Refused as [`CondensedQp::prepare_weights`] and [`SparseQp::prepare_weights`] are
    /// (naming `weights.*` or `terminal`). Allocates; cost as theirs.
    pub fn prepare_weights(
        &self,
        model: &dyn ModelBase,
        weights: &Weights,
        out: &mut [f64],
    ) -> Result<(), ConfigError> {
        each!(self, f => f.prepare_weights(model, weights, out))
    }
    /// Installs prepared weight data and the weight vectors. No allocation; `O(len(data))`.
    /// Panics unless `data` has [`weight_data_len`](Self::weight_data_len) values and
    /// `weights` the problem's lengths.
    pub fn apply_weights(&mut self, weights: &Weights, data: &[f64]) {
        each!(self, f => { f.apply_weights(data); f.set_weight_vectors(weights) })
    }
    /// Range of `U` in `z`.
    pub fn input_range(&self) -> std::ops::Range<usize> {
        each!(self, f => f.input_range())
    }
    /// Range of `ε` in `z`.
    pub fn slack_range(&self) -> std::ops::Range<usize> {
        each!(self, f => f.slack_range())
    }
    /// Predicted states `x₁ … x_N` (`nx·N` values into `out`) for `z`. No allocation;
    /// `O(N²·nx·nu)` condensed, `O(nx·N)` sparse. Panics if `out` is not `nx·N` long (sparse)
    /// or shorter (condensed), or `z` is shorter than the QP's `n`.
    pub fn predicted_states(&self, z: &[f64], out: &mut [f64]) {
        match self {
            Self::Condensed(f) => f.predict_states(z, out),
            Self::Sparse(f) => out.copy_from_slice(&z[f.state_range()]),
        }
    }
}
