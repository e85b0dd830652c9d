//! A report over several runs: per-run metrics, the aggregate and the clean aggregate.

use std::path::{Path, PathBuf};

use crate::error::ReportError;
use crate::metrics::{PositionIndices, QualityGate, RunMetrics};
use crate::run::RunData;

/// How to compute a report.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReportOptions {
    /// Which state indices are positions (default: even indices).
    pub positions: PositionIndices,
    /// The quality gate (default: failed-cycle rate ≤ 10 %).
    pub gate: QualityGate,
}

/// Per-run metrics plus the cycle-weighted aggregates.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// One entry per run, in the order given.
    pub runs: Vec<RunMetrics>,
    /// Whether each run passed the gate (same order as `runs`).
    pub clean: Vec<bool>,
    /// Aggregate over all runs.
    pub aggregate: RunMetrics,
    /// Aggregate over the runs that passed the gate; `None` if none did.
    pub clean_aggregate: Option<RunMetrics>,
    /// The gate applied.
    pub gate: QualityGate,
}

impl Report {
    /// Computes the report of the given runs (at least one): O(total cycles × position
    /// indices), plus sorting each run's solve times for its P95.
    ///
    /// # Errors
    ///
    /// As [`RunMetrics::compute`] (the position indices), or
    /// [`ReportError::InvalidOption`] (`runs`) for an empty slice.
    pub fn new(runs: &[RunData], options: &ReportOptions) -> Result<Self, ReportError> {
        let metrics = runs
            .iter()
            .map(|r| RunMetrics::compute(r, &options.positions))
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_metrics(metrics, options.gate)
    }

    /// Builds the report from already computed per-run metrics (at least one); O(runs).
    ///
    /// # Errors
    ///
    /// [`ReportError::InvalidOption`] (`runs`) when `runs` is empty or has no cycle at all.
    pub fn from_metrics(runs: Vec<RunMetrics>, gate: QualityGate) -> Result<Self, ReportError> {
        let all: Vec<&RunMetrics> = runs.iter().collect();
        let aggregate =
            RunMetrics::aggregate("aggregate", &all).ok_or(ReportError::InvalidOption {
                field: "runs",
                problem: "a report needs at least one run with at least one cycle".to_string(),
            })?;
        let clean: Vec<bool> = runs.iter().map(|r| gate.passes(r)).collect();
        let passing: Vec<&RunMetrics> = runs
            .iter()
            .zip(&clean)
            .filter(|(_, c)| **c)
            .map(|(r, _)| r)
            .collect();
        let clean_aggregate = RunMetrics::aggregate("clean aggregate", &passing);
        Ok(Self {
            runs,
            clean,
            aggregate,
            clean_aggregate,
            gate,
        })
    }

    /// Loads every bag ([`RunData::load`]) and computes the report; returns the runs too, all
    /// held in memory. The first bag or run that fails is the error, as in
    /// [`RunData::load`] and [`new`](Self::new).
    pub fn from_bags<P: AsRef<Path>>(
        bags: &[P],
        options: &ReportOptions,
    ) -> Result<(Self, Vec<RunData>), ReportError> {
        let runs = bags
            .iter()
            .map(RunData::load)
            .collect::<Result<Vec<_>, _>>()?;
        Ok((Self::new(&runs, options)?, runs))
    }
}

/// Expands paths into bags: a path that is a bag (a folder with `metadata.yaml`, a `.mcap` or
/// `.db3` file) is taken as is; a folder that is not is searched one level deep for bags
/// (sorted by name; entries that cannot be read are skipped). Nothing is opened.
///
/// # Errors
///
/// [`ReportError::NoBags`] naming a path that yields no bag; [`ReportError::Io`] naming a
/// folder that cannot be listed.
pub fn find_bags<P: AsRef<Path>>(paths: &[P]) -> Result<Vec<PathBuf>, ReportError> {
    let mut found = Vec::new();
    for p in paths {
        let p = p.as_ref();
        if mpc_rosbag::is_bag(p) {
            found.push(p.to_path_buf());
            continue;
        }
        if !p.is_dir() {
            return Err(ReportError::NoBags {
                path: p.to_path_buf(),
            });
        }
        let entries = std::fs::read_dir(p).map_err(|source| ReportError::Io {
            path: p.to_path_buf(),
            source,
        })?;
        let mut here: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|c| mpc_rosbag::is_bag(c))
            .collect();
        if here.is_empty() {
            return Err(ReportError::NoBags {
                path: p.to_path_buf(),
            });
        }
        here.sort();
        found.extend(here);
    }
    Ok(found)
}
