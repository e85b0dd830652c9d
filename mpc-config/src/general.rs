//! The general terms of the problem ([`mpc_traits::terms`]) from ros2_control-style
//! parameters: row-major flat arrays in the style of `A_data`, validated against `nx` and
//! `nu` with errors naming the parameter.
//!
//! | parameters | term |
//! |---|---|
//! | `C_data` (ny·nx), `D_data` (ny·nu, empty = 0), `W_data` (ny·ny) or `W_diag` (ny), `output_reference` | output cost `(C x + D u − ŷ)ᵀ W (…)` per stage |
//! | `output_offset` (ny, empty = none) | the outputs' affine offset `e`: `C x + D u + e` (output-space reference only) |
//! | `terminal_C_data` (nyN·nx), `terminal_W_data` / `terminal_W_diag` | terminal output cost |
//! | `Q_data` (nx·nx), `R_data` (nu·nu), `N_data` (nx·nu) | full state, input and cross weights, added to the diagonals: `(x−r)ᵀQ(x−r) + 2(x−r)ᵀN u + uᵀRu` |
//! | `S_data` (nu·nu) | full input-rate weight, added to `S_diag` |
//! | `G_data` (nc·nx), `H_data` (nc·nu, empty = 0), `constraint_lower` / `constraint_upper` (nc) | general rows `lower ≤ G x + H u ≤ upper` per stage |
//! | `constraint_soft_indices`, `constraint_soft_l1`, `constraint_soft_l2` | soft general rows and their penalties (empty = `slack_rho_1`, `slack_rho_2`) |
//! | `terminal_G_data` (nt·nx), `terminal_lower` / `terminal_upper`, `terminal_soft_*` | terminal set `lower ≤ G_N x_N ≤ upper` |
//!
//! Full weights are stacked under the outputs: `y = [C x + D u; x; u]`,
//! `W = blkdiag(W_out, [[Q, N], [Nᵀ, R]])`, so with an output-space reference (the outputs'
//! `ny` values per step) the full weights, like the diagonals, weigh `x` and `u` around 0, and
//! with a state reference around `r`.

use crate::params::Parameters;
use mpc_traits::error::ConfigError;
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::{DMatrix, DVector};

/// The default slack penalties of soft rows without their own (`slack_rho_1`, `slack_rho_2`).
pub(crate) struct DefaultPenalty {
    pub(crate) l1: f64,
    pub(crate) l2: f64,
}

/// Reads every general term's parameters. `Default` (no term) when none is given.
pub(crate) fn general_from_parameters(
    p: &Parameters,
    nx: usize,
    nu: usize,
    penalty: DefaultPenalty,
) -> Result<GeneralTerms, ConfigError> {
    Ok(GeneralTerms {
        output: output_cost(p, nx, nu)?,
        rate_weight: optional_matrix(p, "S_data", nu, nu)?,
        rows: general_rows(p, nx, nu, &penalty)?,
        terminal_set: terminal_set(p, nx, &penalty)?,
    })
}

/// Maps a field of [`MpcSpec::validate`](mpc_traits::mpc::MpcSpec::validate)'s errors (and
/// of what the formulations refuse at build) to the parameter it comes from.
pub(crate) fn parameter_of(field: &str) -> Option<&'static str> {
    let base = field.split('[').next().unwrap_or(field);
    Some(match base {
        "weights.q" => "Q_diag",
        "weights.r" => "R_diag",
        "weights.s" => "S_diag",
        "horizon" => "prediction_horizon",
        "delta_lower" => "input_rate_lower",
        "delta_upper" => "input_rate_upper",
        "soft_indices" => "velocity_indices",
        "slack.rho1" => "slack_rho_1",
        "slack.rho2" => "slack_rho_2",
        "terminal" => "terminal_cost",
        "terminal.scale" => "terminal_cost_scale",
        "general.output.c" => "C_data",
        "general.output.d" => "D_data",
        "general.output.w" => "W_data",
        "general.output.reference" => "output_reference",
        "general.output.offset" => "output_offset",
        "general.output.terminal.c" => "terminal_C_data",
        "general.output.terminal.w" => "terminal_W_data",
        "general.rate_weight" => "S_data",
        "general.rows.g" => "G_data",
        "general.rows.h" => "H_data",
        "general.rows.lower" => "constraint_lower",
        "general.rows.upper" => "constraint_upper",
        "general.rows.soft" => "constraint_soft_indices",
        "general.terminal_set.g" => "terminal_G_data",
        "general.terminal_set.lower" => "terminal_lower",
        "general.terminal_set.upper" => "terminal_upper",
        "general.terminal_set.soft" => "terminal_soft_indices",
        _ => return None,
    })
}

/// A row-major `rows × cols` matrix from `name`, or `None` when the parameter is empty.
fn optional_matrix(
    p: &Parameters,
    name: &str,
    rows: usize,
    cols: usize,
) -> Result<Option<DMatrix<f64>>, ConfigError> {
    let v = p.doubles(name)?;
    if v.is_empty() {
        return Ok(None);
    }
    if v.len() != rows * cols {
        return Err(ConfigError::new(
            name,
            format!(
                "expected {rows}·{cols} = {} values (row-major), got {}",
                rows * cols,
                v.len()
            ),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ConfigError::new(format!("{name}[{i}]"), "is not finite"));
    }
    Ok(Some(DMatrix::from_row_slice(rows, cols, v)))
}

/// The number of rows of a row-major matrix with `cols` columns in `name` (0 when empty).
fn row_count(p: &Parameters, name: &str, cols: usize, what: &str) -> Result<usize, ConfigError> {
    let len = p.doubles(name)?.len();
    if len % cols != 0 {
        return Err(ConfigError::new(
            name,
            format!("expected {what}·{cols} values (row-major, {cols} per row), got {len}"),
        ));
    }
    Ok(len / cols)
}

/// A weight from `<name>_data` (`n·n`) or `<name>_diag` (`n`), exactly one of them.
fn weight(p: &Parameters, data: &str, diag: &str, n: usize) -> Result<DMatrix<f64>, ConfigError> {
    let full = optional_matrix(p, data, n, n)?;
    let d = p.doubles(diag)?;
    match (full, d.is_empty()) {
        (Some(_), false) => Err(ConfigError::new(
            data,
            format!("give {data} or {diag}, not both"),
        )),
        (Some(w), true) => Ok(w),
        (None, false) if d.len() == n => Ok(DMatrix::from_diagonal(
            &nalgebra::DVector::from_column_slice(d),
        )),
        (None, false) => Err(ConfigError::new(
            diag,
            format!("expected {n} values (one per output), got {}", d.len()),
        )),
        (None, true) => Err(ConfigError::new(
            data,
            format!("the outputs need a weight: {data} ({n}·{n}) or {diag} ({n})"),
        )),
    }
}

/// The output cost: `C_data` etc. stacked with the full weights `Q_data`/`R_data`/`N_data`.
fn output_cost(p: &Parameters, nx: usize, nu: usize) -> Result<Option<OutputCost>, ConfigError> {
    let ny = row_count(p, "C_data", nx, "ny")?;
    let full = full_weights(p, nx, nu)?;
    let outputs = if ny > 0 {
        let c = optional_matrix(p, "C_data", ny, nx)?.expect("ny > 0");
        let d = optional_matrix(p, "D_data", ny, nu)?.unwrap_or_else(|| DMatrix::zeros(ny, nu));
        Some((c, d, weight(p, "W_data", "W_diag", ny)?))
    } else {
        for name in [
            "D_data",
            "W_data",
            "W_diag",
            "terminal_C_data",
            "output_offset",
        ] {
            if !p.doubles(name)?.is_empty() {
                return Err(ConfigError::new(name, "given without C_data (the outputs)"));
            }
        }
        None
    };
    let reference = match (p.string("output_reference")?, &outputs) {
        ("outputs", Some(_)) => ReferenceSpace::Outputs { dim: ny },
        ("outputs", None) | ("states", _) => ReferenceSpace::States,
        (other, _) => {
            return Err(ConfigError::new(
                "output_reference",
                format!("unknown reference space `{other}`; expected outputs | states"),
            ))
        }
    };
    let (c, d, w) = match (outputs, full) {
        (None, None) => return Ok(None),
        (Some(o), None) => o,
        (o, Some(f)) => stack(o, f, nx, nu),
    };
    let terminal = terminal_output(p, nx)?;
    let offset = output_offset(p, ny)?;
    Ok(Some(OutputCost {
        offset,
        c: PerStage::same(c),
        d: Some(PerStage::same(d)),
        w: PerStage::same(w),
        reference,
        terminal,
    }))
}

/// `output_offset` (`ny` values, or empty for none), the same at every stage.
fn output_offset(p: &Parameters, ny: usize) -> Result<Option<PerStage<DVector<f64>>>, ConfigError> {
    let e = p.doubles("output_offset")?;
    if e.is_empty() {
        return Ok(None);
    }
    if e.len() != ny {
        return Err(ConfigError::new(
            "output_offset",
            format!(
                "expected ny = {ny} values (the rows of C_data), got {}",
                e.len()
            ),
        ));
    }
    Ok(Some(PerStage::same(DVector::from_column_slice(e))))
}

/// `[[Q, N], [Nᵀ, R]]` from `Q_data`, `R_data`, `N_data` (absent = 0), checked positive
/// semidefinite; `None` when none is given.
fn full_weights(p: &Parameters, nx: usize, nu: usize) -> Result<Option<DMatrix<f64>>, ConfigError> {
    let q = optional_matrix(p, "Q_data", nx, nx)?;
    let r = optional_matrix(p, "R_data", nu, nu)?;
    let n = optional_matrix(p, "N_data", nx, nu)?;
    if q.is_none() && r.is_none() && n.is_none() {
        return Ok(None);
    }
    let mut w = DMatrix::zeros(nx + nu, nx + nu);
    if let Some(q) = q {
        w.view_mut((0, 0), (nx, nx)).copy_from(&q);
    }
    if let Some(r) = r {
        w.view_mut((nx, nx), (nu, nu)).copy_from(&r);
    }
    if let Some(n) = n {
        w.view_mut((0, nx), (nx, nu)).copy_from(&n);
        w.view_mut((nx, 0), (nu, nx)).copy_from(&n.transpose());
    }
    let probe = GeneralTerms {
        rate_weight: Some(w.clone()),
        ..Default::default()
    };
    probe.validate(0, nx + nu, 1).map_err(|e| {
        ConfigError::new(
            "Q_data",
            format!("[[Q_data, N_data], [N_dataᵀ, R_data]] {}", e.message),
        )
    })?;
    Ok(Some(w))
}

/// The outputs (if any) stacked over `[x; u]` with the full weights.
fn stack(
    outputs: Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)>,
    full: DMatrix<f64>,
    nx: usize,
    nu: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let ny = outputs.as_ref().map_or(0, |o| o.0.nrows());
    let rows = ny + nx + nu;
    let mut c = DMatrix::zeros(rows, nx);
    let mut d = DMatrix::zeros(rows, nu);
    let mut w = DMatrix::zeros(rows, rows);
    if let Some((co, dout, wo)) = outputs {
        c.view_mut((0, 0), (ny, nx)).copy_from(&co);
        d.view_mut((0, 0), (ny, nu)).copy_from(&dout);
        w.view_mut((0, 0), (ny, ny)).copy_from(&wo);
    }
    c.view_mut((ny, 0), (nx, nx)).fill_with_identity();
    d.view_mut((ny + nx, 0), (nu, nu)).fill_with_identity();
    w.view_mut((ny, ny), (nx + nu, nx + nu)).copy_from(&full);
    (c, d, w)
}

/// `terminal_C_data` with its weight (with an output-space reference the terminal outputs
/// track its first values: [`GeneralTerms::validate`] checks they have that many rows).
fn terminal_output(p: &Parameters, nx: usize) -> Result<Option<TerminalOutput>, ConfigError> {
    let nyn = row_count(p, "terminal_C_data", nx, "nyN")?;
    if nyn == 0 {
        for name in ["terminal_W_data", "terminal_W_diag"] {
            if !p.doubles(name)?.is_empty() {
                return Err(ConfigError::new(name, "given without terminal_C_data"));
            }
        }
        return Ok(None);
    }
    Ok(Some(TerminalOutput {
        c: optional_matrix(p, "terminal_C_data", nyn, nx)?.expect("nyN > 0"),
        w: weight(p, "terminal_W_data", "terminal_W_diag", nyn)?,
    }))
}

/// Soft rows from `<prefix>_soft_indices` with their `_l1` / `_l2` (empty = the defaults).
fn soft_rows(
    p: &Parameters,
    prefix: &str,
    penalty: &DefaultPenalty,
) -> Result<Vec<SoftRow>, ConfigError> {
    let idx_name = format!("{prefix}_soft_indices");
    let indices = p.integers(&idx_name)?;
    let weights = |suffix: &str, default: f64| -> Result<Vec<f64>, ConfigError> {
        let name = format!("{prefix}_soft_{suffix}");
        let v = p.doubles(&name)?;
        match v.len() {
            0 => Ok(vec![default; indices.len()]),
            n if n == indices.len() => Ok(v.to_vec()),
            n => Err(ConfigError::new(
                name,
                format!(
                    "expected {} values (one per soft index), or none; got {n}",
                    indices.len()
                ),
            )),
        }
    };
    let (l1, l2) = (weights("l1", penalty.l1)?, weights("l2", penalty.l2)?);
    indices
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let row = usize::try_from(i).map_err(|_| {
                ConfigError::new(format!("{idx_name}[{k}]"), format!("must be ≥ 0, got {i}"))
            })?;
            Ok(SoftRow {
                row,
                l1: l1[k],
                l2: l2[k],
            })
        })
        .collect()
}

/// Bounds of `rows` rows from `name` (empty = `default` each).
fn bounds(p: &Parameters, name: &str, rows: usize, default: f64) -> Result<Vec<f64>, ConfigError> {
    let v = p.doubles(name)?;
    match v.len() {
        0 => Ok(vec![default; rows]),
        n if n == rows => Ok(v.to_vec()),
        n => Err(ConfigError::new(
            name,
            format!("expected {rows} values (one per row), or none; got {n}"),
        )),
    }
}

fn general_rows(
    p: &Parameters,
    nx: usize,
    nu: usize,
    penalty: &DefaultPenalty,
) -> Result<Option<GeneralRows>, ConfigError> {
    let nc = row_count(p, "G_data", nx, "nc")?;
    if nc == 0 {
        for name in ["H_data", "constraint_lower", "constraint_upper"] {
            if !p.doubles(name)?.is_empty() {
                return Err(ConfigError::new(name, "given without G_data (the rows)"));
            }
        }
        if !p.integers("constraint_soft_indices")?.is_empty() {
            return Err(ConfigError::new(
                "constraint_soft_indices",
                "given without G_data (the rows)",
            ));
        }
        return Ok(None);
    }
    let inf = f64::INFINITY;
    Ok(Some(GeneralRows {
        g: PerStage::same(optional_matrix(p, "G_data", nc, nx)?.expect("nc > 0")),
        h: optional_matrix(p, "H_data", nc, nu)?.map(PerStage::same),
        lower: PerStage::same(bounds(p, "constraint_lower", nc, -inf)?),
        upper: PerStage::same(bounds(p, "constraint_upper", nc, inf)?),
        soft: soft_rows(p, "constraint", penalty)?,
    }))
}

fn terminal_set(
    p: &Parameters,
    nx: usize,
    penalty: &DefaultPenalty,
) -> Result<Option<TerminalSet>, ConfigError> {
    let nt = row_count(p, "terminal_G_data", nx, "nt")?;
    if nt == 0 {
        for name in ["terminal_lower", "terminal_upper"] {
            if !p.doubles(name)?.is_empty() {
                return Err(ConfigError::new(name, "given without terminal_G_data"));
            }
        }
        return Ok(None);
    }
    let inf = f64::INFINITY;
    Ok(Some(TerminalSet {
        g: optional_matrix(p, "terminal_G_data", nt, nx)?.expect("nt > 0"),
        lower: bounds(p, "terminal_lower", nt, -inf)?,
        upper: bounds(p, "terminal_upper", nt, inf)?,
        soft: soft_rows(p, "terminal", penalty)?,
    }))
}
