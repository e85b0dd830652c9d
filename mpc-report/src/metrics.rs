//! Per-run metrics, the cycle-weighted aggregate and the quality gate.
//!
//! For a run of `n` cycles `k = 0..n` with diagnostics fields as in
//! [`mpc_diagnostics`]:
//!
//! - **optimal rate** = #{k : solved_k = 1} / n
//! - **approximate cycles** = #{k : approximate_k = 1}; **hold cycles** = #{k : hold_k = 1}
//! - **failed cycles** = #{k : solved_k ≠ 1 and approximate_k ≠ 1} (the solver gave nothing
//!   usable, so the controller fell back); **failed rate** = failed / n
//! - **mean solve time** = (1/n) Σ solve_time_k (µs); **mean cycle time** likewise for the total
//!   cycle time (µs); **mean iterations** likewise
//! - **P95 solve time**: with the solve times sorted ascending `s_(0) ≤ … ≤ s_(n−1)` and
//!   `h = 0.95 (n − 1)`, `P95 = s_(⌊h⌋) + (h − ⌊h⌋)(s_(⌈h⌉) − s_(⌊h⌋))` — linear interpolation
//!   between closest ranks (NumPy's default, Hyndman–Fan type 7)
//! - **deadline-miss rate** = #{k : deadline_missed_k = 1} / n
//! - **position RMS error** = sqrt( (1/(n·|P|)) Σ_k Σ_{i∈P} e_{k,i}² ) with `e = r − x` the
//!   tracking-error block and `P` the position indices of the state (default: the even
//!   indices, i.e. `[q1, q̇1, q2, q̇2] → {0, 2}`), over **all** cycles (hold cycles included);
//!   per joint: the same with `P = {i}`
//! - **max slack** = max_k max_slack_k
//!
//! A flag counts as set when the stored value equals 1.
//!
//! **Aggregate** over runs `r` with `n_r` cycles, `N = Σ n_r`: cycles and counts are summed;
//! every rate and mean is cycle-weighted, `Σ n_r m_r / N` (so it equals the rate or mean over
//! all cycles pooled); P95 is the cycle-weighted mean of the per-run P95s (not the P95 of the
//! pooled cycles); the RMS error is `sqrt(Σ n_r rms_r² / N)` (the pooled RMS); max slack is
//! the maximum.
//!
//! **Quality gate**: a run is clean when its failed rate ≤ the threshold (default 10 %); the
//! clean aggregate is the aggregate over clean runs only.

use mpc_diagnostics::{DiagnosticsLayout, TailField};

use crate::error::ReportError;
use crate::run::RunData;

/// Which state indices are positions (for the RMS error and the position plots).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum PositionIndices {
    /// The even state indices, `0, 2, 4, …` (interleaved `[q1, q̇1, q2, q̇2, …]`).
    #[default]
    Even,
    /// These state indices.
    Explicit(Vec<usize>),
}

impl PositionIndices {
    /// Resolves to concrete indices for a model with `nx` states, checking the range.
    ///
    /// # Errors
    ///
    /// [`ReportError::InvalidOption`] (`position indices`) for an empty explicit list;
    /// [`ReportError::BadPositionIndex`] naming the first index `≥ nx`.
    pub fn resolve(&self, nx: usize) -> Result<Vec<usize>, ReportError> {
        match self {
            Self::Even => Ok((0..nx).step_by(2).collect()),
            Self::Explicit(v) => {
                if v.is_empty() {
                    return Err(ReportError::InvalidOption {
                        field: "position indices",
                        problem: "at least one state index is needed".to_string(),
                    });
                }
                if let Some(&index) = v.iter().find(|&&i| i >= nx) {
                    return Err(ReportError::BadPositionIndex { index, nx });
                }
                Ok(v.clone())
            }
        }
    }
}

/// The quality gate separating clean runs from failed ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityGate {
    /// Largest failed-cycle rate (0..=1) a clean run may have. Default 0.10.
    pub max_failed_rate: f64,
}

impl Default for QualityGate {
    fn default() -> Self {
        Self {
            max_failed_rate: 0.10,
        }
    }
}

impl QualityGate {
    /// A gate with the given threshold, which must be in `0..=1`.
    ///
    /// # Errors
    ///
    /// [`ReportError::InvalidOption`] (`quality gate max failed rate`) for a value outside
    /// `0..=1`, NaN included.
    pub fn new(max_failed_rate: f64) -> Result<Self, ReportError> {
        if !(0.0..=1.0).contains(&max_failed_rate) {
            return Err(ReportError::InvalidOption {
                field: "quality gate max failed rate",
                problem: format!("{max_failed_rate} is not a fraction in 0..=1 (e.g. 0.1 for 10%)"),
            });
        }
        Ok(Self { max_failed_rate })
    }

    /// Whether a run passes.
    pub fn passes(&self, m: &RunMetrics) -> bool {
        m.failed_rate <= self.max_failed_rate
    }
}

/// The metrics of one run, or of an aggregate of runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// Run name, or `aggregate` / `clean aggregate`.
    pub name: String,
    /// Number of runs summarised (1 for a single run).
    pub runs: usize,
    /// Cycles.
    pub cycles: usize,
    /// Fraction of cycles solved to optimality.
    pub optimal_rate: f64,
    /// Cycles whose non-optimal solution was accepted as approximate.
    pub approximate_cycles: usize,
    /// Cycles neither optimal nor approximate.
    pub failed_cycles: usize,
    /// `failed_cycles / cycles`.
    pub failed_rate: f64,
    /// Cycles where the fallback (hold) command was applied.
    pub hold_cycles: usize,
    /// Mean solve time, µs.
    pub mean_solve_us: f64,
    /// 95th percentile of the solve time, µs.
    pub p95_solve_us: f64,
    /// Mean total cycle time, µs.
    pub mean_cycle_us: f64,
    /// Mean solver iterations.
    pub mean_iterations: f64,
    /// Fraction of cycles that missed their deadline.
    pub deadline_miss_rate: f64,
    /// RMS of the position tracking error over all cycles and position indices (state units).
    pub position_rms: f64,
    /// RMS per position index, in the order of the position indices.
    pub position_rms_per_joint: Vec<f64>,
    /// Largest slack over the run.
    pub max_slack: f64,
}

fn flag(v: f64) -> bool {
    v == 1.0
}

fn mean(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    values.sum::<f64>() / n as f64
}

/// The `p`-quantile (`p` clamped to `0..=1`) by linear interpolation between closest ranks
/// (NumPy default). `values` need not be sorted; NaN-free input expected. Empty input gives 0.
/// Sorts a copy: one allocation, O(n log n).
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let h = p.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl RunMetrics {
    /// Computes the metrics of one run (definitions in the module docs): O(cycles × position
    /// indices), plus sorting a copy of the solve times, O(cycles · log cycles).
    ///
    /// # Errors
    ///
    /// As [`PositionIndices::resolve`] for the run's `nx`.
    pub fn compute(run: &RunData, positions: &PositionIndices) -> Result<Self, ReportError> {
        let l = run.layout();
        let positions = positions.resolve(l.nx())?;
        let n = run.cycles();
        let count = |field: TailField| run.tail_column(field).filter(|v| flag(*v)).count();
        let solved: Vec<bool> = run.column(DiagnosticsLayout::SOLVED).map(flag).collect();
        let approximate: Vec<bool> = run
            .tail_column(TailField::ApproximateFlag)
            .map(flag)
            .collect();
        let failed_cycles = solved
            .iter()
            .zip(&approximate)
            .filter(|(s, a)| !**s && !**a)
            .count();
        let solve: Vec<f64> = run.column(DiagnosticsLayout::SOLVE_TIME_US).collect();
        let err_start = l.tracking_error().start;
        let per_joint_sq: Vec<f64> = positions
            .iter()
            .map(|&i| run.column(err_start + i).map(|e| e * e).sum::<f64>())
            .collect();
        let total_sq: f64 = per_joint_sq.iter().sum();
        let denom = (n * positions.len()).max(1) as f64;
        Ok(Self {
            name: run.name().to_string(),
            runs: 1,
            cycles: n,
            optimal_rate: solved.iter().filter(|s| **s).count() as f64 / n.max(1) as f64,
            approximate_cycles: approximate.iter().filter(|a| **a).count(),
            failed_cycles,
            failed_rate: failed_cycles as f64 / n.max(1) as f64,
            hold_cycles: count(TailField::HoldFlag),
            mean_solve_us: mean(solve.iter().copied()),
            p95_solve_us: percentile(&solve, 0.95),
            mean_cycle_us: mean(run.tail_column(TailField::CycleTimeUs)),
            mean_iterations: mean(run.column(DiagnosticsLayout::ITERATIONS)),
            deadline_miss_rate: count(TailField::DeadlineMissed) as f64 / n.max(1) as f64,
            position_rms: (total_sq / denom).sqrt(),
            position_rms_per_joint: per_joint_sq
                .iter()
                .map(|s| (s / n.max(1) as f64).sqrt())
                .collect(),
            max_slack: run.tail_column(TailField::MaxSlack).fold(0.0f64, f64::max),
        })
    }

    /// The cycle-weighted aggregate of several runs (see the module docs); `None` if empty or
    /// without a cycle. Per-joint RMS values are kept for the joints every run has. O(runs ×
    /// joints).
    pub fn aggregate(name: impl Into<String>, runs: &[&RunMetrics]) -> Option<Self> {
        let total: usize = runs.iter().map(|r| r.cycles).sum();
        if runs.is_empty() || total == 0 {
            return None;
        }
        let w = |f: fn(&RunMetrics) -> f64| {
            runs.iter().map(|r| r.cycles as f64 * f(r)).sum::<f64>() / total as f64
        };
        let sum = |f: fn(&RunMetrics) -> usize| runs.iter().map(|r| f(r)).sum::<usize>();
        let joints = runs
            .iter()
            .map(|r| r.position_rms_per_joint.len())
            .min()
            .unwrap_or(0);
        let failed_cycles = sum(|r| r.failed_cycles);
        Some(Self {
            name: name.into(),
            runs: runs.iter().map(|r| r.runs).sum(),
            cycles: total,
            optimal_rate: w(|r| r.optimal_rate),
            approximate_cycles: sum(|r| r.approximate_cycles),
            failed_cycles,
            failed_rate: failed_cycles as f64 / total as f64,
            hold_cycles: sum(|r| r.hold_cycles),
            mean_solve_us: w(|r| r.mean_solve_us),
            p95_solve_us: w(|r| r.p95_solve_us),
            mean_cycle_us: w(|r| r.mean_cycle_us),
            mean_iterations: w(|r| r.mean_iterations),
            deadline_miss_rate: w(|r| r.deadline_miss_rate),
            position_rms: w(|r| r.position_rms * r.position_rms).sqrt(),
            position_rms_per_joint: (0..joints)
                .map(|j| {
                    (runs
                        .iter()
                        .map(|r| r.cycles as f64 * r.position_rms_per_joint[j].powi(2))
                        .sum::<f64>()
                        / total as f64)
                        .sqrt()
                })
                .collect(),
            max_slack: runs.iter().map(|r| r.max_slack).fold(0.0, f64::max),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy() {
        // numpy.percentile([1..10], 95) = 9.55; of [5] = 5; of [1, 2] = 1.95
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert!((percentile(&v, 0.95) - 9.55).abs() < 1e-12);
        assert_eq!(percentile(&[5.0], 0.95), 5.0);
        assert!((percentile(&[2.0, 1.0], 0.95) - 1.95).abs() < 1e-12);
        assert_eq!(percentile(&[], 0.95), 0.0);
    }

    #[test]
    fn position_indices_are_checked() {
        assert_eq!(PositionIndices::Even.resolve(4).unwrap(), vec![0, 2]);
        assert_eq!(PositionIndices::Even.resolve(3).unwrap(), vec![0, 2]);
        let err = PositionIndices::Explicit(vec![0, 4])
            .resolve(4)
            .unwrap_err();
        assert!(err.to_string().contains("position index 4"), "{err}");
        assert!(PositionIndices::Explicit(vec![]).resolve(4).is_err());
    }

    #[test]
    fn gate_threshold_must_be_a_fraction() {
        assert!(QualityGate::new(0.1).is_ok());
        let err = QualityGate::new(10.0).unwrap_err();
        assert!(err.to_string().contains("0..=1"), "{err}");
        assert!(QualityGate::new(f64::NAN).is_err());
    }
}
