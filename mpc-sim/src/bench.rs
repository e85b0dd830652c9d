//! `rrbot bench` / `mpc-sim bench`: closed-loop A/B comparison of backends × formulations ×
//! scenarios × rates × prediction models × estimators.
//!
//! Variants run in **alternating order** —
//! `A B A B …` (or `A B C A B C …`), several runs each — so that a slow drift of the machine
//! (thermal state, another process) falls on every variant alike instead of on whichever ran
//! last. Every run is a full simulation recorded to its own bag; the table is computed by
//! mpc-report from those bags, one cycle-weighted aggregate per variant, side by side, with
//! each variant's difference and ratio to the first; the median and P99 of `update()`'s
//! compute time (the diagnostics' cycle time) and the same-instant tracking RMS are added
//! from the same runs. A task-space variant (a scenario with `sim.task`: `cartesian`,
//! `obstacle`, `table`, `self_collision`) shows `—` in the joint-space accuracy rows and its
//! tool's accuracy, obstacle distance and recovery, self-collision distance and table
//! clearance ([`TaskJudge`]) in rows of their own.

use crate::output::custom_data;
use crate::robot::Robot;
use crate::scenario::{Overrides, Scenario, ScenarioError};
use crate::settings::PredictionModel;
use crate::sim::{RunSummary, SimError, Simulation};
use crate::task::{TaskJudge, TaskMetrics};
use mpc_config::config::{FormulationKind, SolverKind};
use mpc_config::estimator::EstimatorKind;
use mpc_diagnostics::TailField;
use mpc_report::{percentile, Report, ReportError, ReportOptions, RunData, RunMetrics};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// Why the benchmark stopped.
#[derive(Debug, Error)]
pub enum BenchError {
    /// A scenario could not be loaded.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run failed.
    #[error("{variant}, run {run}: {error}")]
    Run {
        /// Variant label.
        variant: String,
        /// Run number (from 1).
        run: usize,
        /// What failed (boxed: a simulation error is large and this is a cold path).
        error: Box<SimError>,
    },
    /// Reading the bags back failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Nothing to run.
    #[error("{0}")]
    Options(String),
}

/// Where a variant's scenario comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScenarioSource {
    /// A built-in scenario of the robot.
    Builtin(String),
    /// A YAML file.
    File(PathBuf),
    /// The robot's defaults alone, under this name.
    Defaults(String),
}

impl ScenarioSource {
    /// A path if `s` looks like one (has a `/` or ends in `.yaml`/`.yml`), else a name.
    pub fn parse(s: &str) -> Self {
        if s.contains('/') || s.ends_with(".yaml") || s.ends_with(".yml") {
            Self::File(PathBuf::from(s))
        } else {
            Self::Builtin(s.to_string())
        }
    }

    fn load(&self, robot: &Arc<Robot>, overrides: &Overrides) -> Result<Scenario, ScenarioError> {
        match self {
            Self::Builtin(n) => Scenario::builtin(robot, n, overrides),
            Self::File(p) => Scenario::from_file(robot, p, overrides),
            Self::Defaults(n) => Scenario::defaults(robot, n, overrides),
        }
    }

    fn label(&self) -> String {
        match self {
            Self::Builtin(n) | Self::Defaults(n) => n.clone(),
            Self::File(p) => p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.display().to_string()),
        }
    }
}

/// One benchmarked combination.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Scenario.
    pub scenario: ScenarioSource,
    /// Backend, or `None` for the scenario's own `solver` parameter (e.g. `riccati`, the
    /// structured solver, which is not a QP backend; `bench --scenario-solver`).
    pub solver: Option<SolverKind>,
    /// Formulation.
    pub formulation: FormulationKind,
    /// Controller update rate (Hz) of this variant (`--rates`), else the options' or the
    /// scenario's.
    pub rate: Option<f64>,
    /// Prediction model of this variant (`--prediction-models`), else the scenario's.
    pub prediction_model: Option<PredictionModel>,
    /// Estimator of this variant (`--estimators`), else the scenario's.
    pub estimator: Option<EstimatorKind>,
}

impl Variant {
    /// `scenario/solver/formulation` (`solver` = `scenario` for the scenario's own; no
    /// formulation for the structured solver, which has none), then `/<prediction model>`,
    /// `/estimator-<estimator>` and `@<rate>Hz` when the variant sets them. Allocates.
    pub fn label(&self) -> String {
        let solver = self.solver.map_or("scenario", SolverKind::name);
        let mut label = format!("{}/{solver}", self.scenario.label());
        if self.solver.is_none_or(SolverKind::is_qp_backend) {
            label.push_str(&format!("/{}", self.formulation.name()));
        }
        if let Some(kind) = self.prediction_model {
            label.push_str(&format!("/{kind}"));
        }
        if let Some(e) = self.estimator {
            label.push_str(&format!("/estimator-{e}"));
        }
        if let Some(hz) = self.rate {
            label.push_str(&format!("@{hz}Hz"));
        }
        label
    }
}

/// `values` as `Some` each, or one `None` when empty (the dimension is not varied).
fn or_unset<T: Copy>(values: &[T]) -> Vec<Option<T>> {
    if values.is_empty() {
        vec![None]
    } else {
        values.iter().copied().map(Some).collect()
    }
}

/// The dimensions a benchmark varies besides the scenario (each empty list: not varied).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dimensions<'a> {
    /// Backends (empty: each scenario's own `solver`).
    pub solvers: &'a [SolverKind],
    /// Formulations.
    pub formulations: &'a [FormulationKind],
    /// Prediction models (empty: the scenario's own).
    pub prediction_models: &'a [PredictionModel],
    /// Estimators (empty: the scenario's own).
    pub estimators: &'a [EstimatorKind],
    /// Update rates (empty: the scenario's own).
    pub rates: &'a [f64],
}

/// Every combination of `scenarios` and the dimensions of `d`: scenarios outermost, then
/// solvers, formulations, prediction models, estimators, rates innermost (an empty dimension
/// but `formulations`: the scenario's own; no formulation, no variant). The structured
/// solver runs once, with the first formulation (it ignores the parameter). Returns one
/// variant per combination; refuses nothing. Allocates.
pub fn variants(scenarios: &[ScenarioSource], d: &Dimensions<'_>) -> Vec<Variant> {
    let (models, rates) = (or_unset(d.prediction_models), or_unset(d.rates));
    let (estimators, solvers) = (or_unset(d.estimators), or_unset(d.solvers));
    let mut v = Vec::new();
    for s in scenarios {
        for &solver in &solvers {
            let formulations = if solver.is_none_or(SolverKind::is_qp_backend) {
                d.formulations
            } else {
                &d.formulations[..d.formulations.len().min(1)]
            };
            for &formulation in formulations {
                for &prediction_model in &models {
                    for &estimator in &estimators {
                        for &rate in &rates {
                            v.push(Variant {
                                scenario: s.clone(),
                                solver,
                                formulation,
                                rate,
                                prediction_model,
                                estimator,
                            });
                        }
                    }
                }
            }
        }
    }
    v
}

/// What to run.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// The robot every variant runs on.
    pub robot: Arc<Robot>,
    /// The variants, the first being the baseline `A`.
    pub variants: Vec<Variant>,
    /// Runs per variant.
    pub runs: usize,
    /// Overrides applied to every scenario (duration, rate, ...; solver and formulation are
    /// the variant's).
    pub overrides: Overrides,
    /// Pace every run to the wall clock.
    pub realtime: bool,
    /// The benchmark folder (bags in `<out>/<variant>/run_NN`).
    pub out: PathBuf,
}

/// One finished run.
#[derive(Debug, Clone)]
pub struct BenchRun {
    /// Index into the variants.
    pub variant: usize,
    /// Run number from 1.
    pub run: usize,
    /// The bag.
    pub bag: PathBuf,
    /// The simulation's counters.
    pub summary: RunSummary,
    /// A task-space scenario's accuracy, measured from the run's joints ([`TaskJudge`]);
    /// `None` for a joint-space one.
    pub task: Option<TaskMetrics>,
}

/// The benchmark's results.
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// The variants, in order.
    pub variants: Vec<Variant>,
    /// Every run, in the order run.
    pub runs: Vec<BenchRun>,
    /// Per variant: the report over its runs (read back from the bags).
    pub reports: Vec<Report>,
    /// Per variant: median and P99 of `update()`'s compute time over all its cycles (µs).
    pub update_times_us: Vec<(f64, f64)>,
    /// Per variant: median and P99 of the feedback time (state read to command written, µs;
    /// with `along_plan` the preparation of the next cycle runs after it).
    pub feedback_times_us: Vec<(f64, f64)>,
    /// The benchmark folder.
    pub out: PathBuf,
}

fn folder_name(label: &str) -> String {
    label.replace('/', "-")
}

/// Runs the benchmark: every variant's scenario loaded first, then the runs in
/// [`run_order`], each a full simulation recorded to `<out>/<variant>/run_NN`, then the
/// reports read back from the bags. `on_run` is called before (`None`) and after (`Some`)
/// each run, for progress output. Refuses no variant or `runs` 0
/// ([`BenchError::Options`]), a scenario that does not load ([`BenchError::Scenario`],
/// before any run), a run whose task, simulation or bag fails ([`BenchError::Run`], naming
/// the variant and run; a bag folder that exists is one) and bags that cannot be read back
/// ([`BenchError::Report`]). Cost: `variants × runs` simulations.
pub fn run_bench(
    opts: &BenchOptions,
    mut on_run: impl FnMut(usize, usize, &Variant, Option<&BenchRun>),
) -> Result<BenchResult, BenchError> {
    if opts.variants.is_empty() {
        return Err(BenchError::Options("no variant to run".into()));
    }
    if opts.runs == 0 {
        return Err(BenchError::Options("--runs must be at least 1".into()));
    }
    // Load every scenario first, so a bad name or file fails before any run.
    let scenarios = opts
        .variants
        .iter()
        .map(|v| {
            let o = Overrides {
                solver: v.solver.or(opts.overrides.solver),
                formulation: Some(v.formulation),
                rate: v.rate.or(opts.overrides.rate),
                prediction_model: v.prediction_model.or(opts.overrides.prediction_model),
                estimator: v.estimator.or(opts.overrides.estimator),
                ..opts.overrides.clone()
            };
            v.scenario.load(&opts.robot, &o)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut runs = Vec::new();
    for (vi, run) in run_order(opts.variants.len(), opts.runs) {
        {
            let (variant, scenario) = (&opts.variants[vi], &scenarios[vi]);
            on_run(vi, run, variant, None);
            let err = |error| BenchError::Run {
                variant: variant.label(),
                run,
                error: Box::new(error),
            };
            let judge = TaskJudge::new(scenario).map_err(err)?;
            let mut sim = Simulation::new(scenario.clone()).map_err(err)?;
            let summary = sim.run(opts.realtime, None).map_err(err)?;
            let task = judge.map(|j| j.record(sim.log()).metrics());
            let bag = opts
                .out
                .join(folder_name(&variant.label()))
                .join(format!("run_{run:02}"));
            sim.log()
                .write_bag(&bag, custom_data(scenario, opts.realtime))
                .map_err(|e| err(SimError::from(e)))?;
            let r = BenchRun {
                variant: vi,
                run,
                bag,
                summary,
                task,
            };
            on_run(vi, run, variant, Some(&r));
            runs.push(r);
        }
    }
    let (mut reports, mut update_times_us, mut feedback_times_us) =
        (Vec::new(), Vec::new(), Vec::new());
    for (vi, v) in opts.variants.iter().enumerate() {
        let data = runs
            .iter()
            .filter(|r| r.variant == vi)
            .map(|r| {
                RunData::load(&r.bag).map(|d| d.with_name(format!("{} run {}", v.label(), r.run)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        update_times_us.push(time_percentiles(&data, TailField::CycleTimeUs));
        feedback_times_us.push(time_percentiles(&data, TailField::FeedbackTimeUs));
        reports.push(Report::new(&data, &ReportOptions::default())?);
    }
    Ok(BenchResult {
        variants: opts.variants.clone(),
        runs,
        reports,
        update_times_us,
        feedback_times_us,
        out: opts.out.clone(),
    })
}

/// Median and P99 of a time field (µs) over every cycle of `runs`.
fn time_percentiles(runs: &[RunData], field: TailField) -> (f64, f64) {
    let times: Vec<f64> = runs.iter().flat_map(|r| r.tail_column(field)).collect();
    (percentile(&times, 0.5), percentile(&times, 0.99))
}

/// One row of the comparison: name, unit, value of a metrics record, decimals.
struct Row {
    name: &'static str,
    value: fn(&RunMetrics) -> f64,
    decimals: usize,
    /// Measured against a joint reference: `—` for a task-space variant, which has none.
    joint_space: bool,
}

const ROWS: &[Row] = &[
    Row {
        name: "runs",
        value: |m| m.runs as f64,
        decimals: 0,
        joint_space: false,
    },
    Row {
        name: "cycles",
        value: |m| m.cycles as f64,
        decimals: 0,
        joint_space: false,
    },
    Row {
        name: "optimal rate (%)",
        value: |m| 100.0 * m.optimal_rate,
        decimals: 2,
        joint_space: false,
    },
    Row {
        name: "failed rate (%)",
        value: |m| 100.0 * m.failed_rate,
        decimals: 2,
        joint_space: false,
    },
    Row {
        name: "hold cycles",
        value: |m| m.hold_cycles as f64,
        decimals: 0,
        joint_space: false,
    },
    Row {
        name: "mean solve (µs)",
        value: |m| m.mean_solve_us,
        decimals: 1,
        joint_space: false,
    },
    Row {
        name: "P95 solve (µs)",
        value: |m| m.p95_solve_us,
        decimals: 1,
        joint_space: false,
    },
    Row {
        name: "mean cycle (µs)",
        value: |m| m.mean_cycle_us,
        decimals: 1,
        joint_space: false,
    },
    Row {
        name: "mean iterations",
        value: |m| m.mean_iterations,
        decimals: 2,
        joint_space: false,
    },
    Row {
        name: "deadline-miss rate (%)",
        value: |m| 100.0 * m.deadline_miss_rate,
        decimals: 2,
        joint_space: false,
    },
    Row {
        name: "position RMS (rad)",
        value: |m| m.position_rms,
        decimals: 5,
        joint_space: true,
    },
    Row {
        name: "max slack",
        value: |m| m.max_slack,
        decimals: 4,
        joint_space: false,
    },
];

/// The side-by-side table: one column per variant (its aggregate over runs), then for every
/// variant after the first its difference `X − A` and ratio `X / A` to the first.
pub fn comparison_table(result: &BenchResult) -> String {
    let letters: Vec<String> = (0..result.variants.len())
        .map(|i| {
            let c = (b'A' + (i % 26) as u8) as char;
            if i < 26 {
                c.to_string()
            } else {
                format!("{c}{}", i / 26)
            }
        })
        .collect();
    let mut header = vec!["metric".to_string()];
    header.extend(letters.iter().cloned());
    for l in &letters[1..] {
        header.push(format!("{l}−A"));
        header.push(format!("{l}/A"));
    }
    let mut rows = vec![header];
    let is_task: Vec<bool> = (0..result.variants.len())
        .map(|vi| task_runs(result, vi).next().is_some())
        .collect();
    let metric_rows = ROWS.iter().map(|row| {
        let vals: Vec<f64> = result
            .reports
            .iter()
            .zip(&is_task)
            .map(|(r, &task)| {
                if task && row.joint_space {
                    f64::NAN
                } else {
                    (row.value)(&r.aggregate)
                }
            })
            .collect();
        (row.name, vals, row.decimals)
    });
    let aligned = (0..result.variants.len())
        .map(|vi| {
            if is_task[vi] {
                f64::NAN
            } else {
                aligned_rms(result, vi)
            }
        })
        .collect();
    let median = result.update_times_us.iter().map(|t| t.0).collect();
    let p99 = result.update_times_us.iter().map(|t| t.1).collect();
    let feedback_median = result.feedback_times_us.iter().map(|t| t.0).collect();
    let feedback_p99 = result.feedback_times_us.iter().map(|t| t.1).collect();
    let all = metric_rows.chain([
        ("median update (µs)", median, 1),
        ("P99 update (µs)", p99, 1),
        ("median feedback (µs)", feedback_median, 1),
        ("P99 feedback (µs)", feedback_p99, 1),
        ("same-instant RMS (rad)", aligned, 5),
    ]);
    let task_rows = is_task
        .iter()
        .any(|&t| t)
        .then(|| task_rows(result))
        .into_iter()
        .flatten();
    let all = all.chain(task_rows);
    for (name, vals, d) in all {
        let mut cells = vec![name.to_string()];
        cells.extend(vals.iter().map(|v| {
            if v.is_nan() {
                "—".to_string()
            } else {
                format!("{v:.d$}")
            }
        }));
        for v in &vals[1..] {
            if v.is_nan() || vals[0].is_nan() {
                cells.extend(["—".to_string(), "—".to_string()]);
                continue;
            }
            cells.push(format!("{:+.d$}", v - vals[0]));
            cells.push(if vals[0] != 0.0 {
                format!("{:.3}×", v / vals[0])
            } else if *v == 0.0 {
                "=".to_string()
            } else {
                "—".to_string()
            });
        }
        rows.push(cells);
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (i, r) in rows.iter().enumerate() {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let pad = widths[c] - s.chars().count();
                if c == 0 {
                    format!("{s}{}", " ".repeat(pad))
                } else {
                    format!("{}{s}", " ".repeat(pad))
                }
            })
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
        if i == 0 {
            out.push_str(&"-".repeat(widths.iter().sum::<usize>() + 2 * (widths.len() - 1)));
            out.push('\n');
        }
    }
    out.push('\n');
    for (l, v) in letters.iter().zip(&result.variants) {
        out.push_str(&format!(
            "{l} = {}  (bags: {})\n",
            v.label(),
            result.out.join(folder_name(&v.label())).display()
        ));
    }
    out
}

/// The task metrics of `variant`'s runs (none for a joint-space variant).
fn task_runs(result: &BenchResult, variant: usize) -> impl Iterator<Item = &TaskMetrics> {
    result
        .runs
        .iter()
        .filter(move |r| r.variant == variant)
        .filter_map(|r| r.task.as_ref())
}

/// The task-space rows: the tool's position RMS (runs weighted by cycles) and maximum, the
/// orientation RMS, the smallest link–obstacle distance, the longest recovery after the
/// obstacle, the smallest link–link distance and table clearance over the runs;
/// NaN (shown `—`) where a variant has no such quantity.
fn task_rows(result: &BenchResult) -> Vec<(&'static str, Vec<f64>, usize)> {
    let per_variant = |f: &dyn Fn(usize) -> f64| (0..result.variants.len()).map(f).collect();
    let weighted_rms = |vi: usize, pick: fn(&TaskMetrics) -> f64| {
        let (mut sum, mut cycles) = (0.0, 0.0);
        for r in result.runs.iter().filter(|r| r.variant == vi) {
            if let Some(m) = &r.task {
                let n = r.summary.cycles as f64;
                sum += n * pick(m).powi(2);
                cycles += n;
            }
        }
        if cycles > 0.0 {
            (sum / cycles).sqrt()
        } else {
            f64::NAN
        }
    };
    let extreme = |vi: usize, pick: fn(&TaskMetrics) -> Option<f64>, max: bool| {
        task_runs(result, vi)
            .filter_map(pick)
            .reduce(|a, b| if max { a.max(b) } else { a.min(b) })
            .unwrap_or(f64::NAN)
    };
    vec![
        (
            "tool position RMS (mm)",
            per_variant(&|vi| 1e3 * weighted_rms(vi, |m| m.position_rms)),
            4,
        ),
        (
            "tool position max (mm)",
            per_variant(&|vi| 1e3 * extreme(vi, |m| Some(m.position_max), true)),
            3,
        ),
        (
            "orientation RMS (mrad)",
            per_variant(&|vi| 1e3 * weighted_rms(vi, |m| m.orientation_rms)),
            4,
        ),
        (
            "min obstacle distance (mm)",
            per_variant(&|vi| 1e3 * extreme(vi, |m| m.min_obstacle_distance, false)),
            2,
        ),
        (
            "obstacle recovery (s)",
            per_variant(&|vi| extreme(vi, |m| m.recovery_time, true)),
            3,
        ),
        (
            "min self distance (mm)",
            per_variant(&|vi| 1e3 * extreme(vi, |m| m.min_self_distance, false)),
            2,
        ),
        (
            "min table clearance (mm)",
            per_variant(&|vi| 1e3 * extreme(vi, |m| m.min_table_clearance, false)),
            3,
        ),
    ]
}

/// A variant's position RMS with reference and position at the same instant (the
/// simulation's `aligned_position_rms`), combined over its runs weighted by cycles.
fn aligned_rms(result: &BenchResult, variant: usize) -> f64 {
    let (mut sum, mut cycles) = (0.0, 0.0);
    for r in result.runs.iter().filter(|r| r.variant == variant) {
        let n = r.summary.cycles as f64;
        sum += n * r.summary.aligned_position_rms.powi(2);
        cycles += n;
    }
    if cycles > 0.0 {
        (sum / cycles).sqrt()
    } else {
        f64::NAN
    }
}

/// The run order for `variants` × `runs` as `(variant, run)` pairs: `A1 B1 A2 B2 …`
/// (runs numbered from 1). Allocates.
pub fn run_order(variants: usize, runs: usize) -> Vec<(usize, usize)> {
    (1..=runs)
        .flat_map(|r| (0..variants).map(move |v| (v, r)))
        .collect()
}

/// The default benchmark folder under `root`: a fresh `bench-<UTC timestamp>` path
/// ([`fresh_dir`](crate::output::fresh_dir), not created).
pub fn default_out(root: &Path) -> PathBuf {
    crate::output::fresh_dir(root, "bench")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_alternates_variants() {
        assert_eq!(
            run_order(2, 3),
            [(0, 1), (1, 1), (0, 2), (1, 2), (0, 3), (1, 3)]
        );
    }

    #[test]
    fn sources_and_labels() {
        assert_eq!(
            ScenarioSource::parse("seed"),
            ScenarioSource::Builtin("seed".into())
        );
        assert_eq!(
            ScenarioSource::parse("my.yaml"),
            ScenarioSource::File("my.yaml".into())
        );
        let v = variants(
            &[ScenarioSource::Builtin("tracking".into())],
            &Dimensions {
                solvers: &[SolverKind::ActiveSet, SolverKind::Clarabel],
                formulations: &[FormulationKind::Condensed],
                ..Default::default()
            },
        );
        assert_eq!(v.len(), 2);
        assert_eq!(v[1].label(), "tracking/clarabel/condensed");
        let v = variants(
            &[ScenarioSource::Builtin("tracking".into())],
            &Dimensions {
                solvers: &[SolverKind::ActiveSet],
                formulations: &[FormulationKind::Condensed],
                rates: &[100.0, 1000.0],
                ..Default::default()
            },
        );
        assert_eq!(v.len(), 2);
        assert_eq!(v[1].label(), "tracking/activeset/condensed@1000Hz");
        let v = variants(
            &[ScenarioSource::Defaults("ur5".into())],
            &Dimensions {
                solvers: &[SolverKind::ActiveSet],
                formulations: &[FormulationKind::Condensed],
                prediction_models: &[PredictionModel::Fixed, PredictionModel::AlongPlan],
                rates: &[1000.0],
                ..Default::default()
            },
        );
        assert_eq!(v.len(), 2);
        assert_eq!(v[1].label(), "ur5/activeset/condensed/along_plan@1000Hz");
        // The structured solver has no formulation: it runs once and its label names none.
        let v = variants(
            &[ScenarioSource::Builtin("tracking".into())],
            &Dimensions {
                solvers: &[SolverKind::Riccati, SolverKind::ActiveSet],
                formulations: &[FormulationKind::Condensed, FormulationKind::Sparse],
                ..Default::default()
            },
        );
        let labels: Vec<String> = v.iter().map(Variant::label).collect();
        assert_eq!(
            labels,
            [
                "tracking/riccati",
                "tracking/activeset/condensed",
                "tracking/activeset/sparse"
            ]
        );
        let v = variants(
            &[ScenarioSource::File("riccati.yaml".into())],
            &Dimensions {
                formulations: &[FormulationKind::Condensed],
                ..Default::default()
            },
        );
        assert_eq!(v.len(), 1, "no backends: the scenario's own solver");
        assert_eq!(v[0].solver, None);
        assert_eq!(v[0].label(), "riccati/scenario/condensed");
    }
}
