//! Metrics tables and plots from rosbag2 recordings of the MPC controller.
//!
//! A *run* is one bag holding `/mpc_controller/diagnostics` (std_msgs/msg/Float64MultiArray, the
//! self-describing layout of [`mpc_diagnostics`]: `nx`, `nu` first, 34 values for the
//! RRBot); `/joint_states` and `/mpc_controller/reference` are optional. The bag may come from
//! this project's simulator or from a real `ros2 bag record` (MCAP; sqlite3 with
//! `mpc-rosbag`'s `sqlite` feature).
//!
//! - [`RunData`]: the validated diagnostics series of a run. Every array must be as long as its
//!   own `nx`/`nu` say, keep the same `nx`/`nu` for the whole run, and carry finite values in
//!   the fields used below; otherwise the error names the bag and the cycle.
//! - [`RunMetrics`]: cycles, optimal solve rate, mean and P95 solve time, mean cycle time,
//!   mean iterations, deadline-miss rate, position RMS error, hold / approximate / failed cycles,
//!   max slack. Exact definitions (P95 interpolation, which samples the RMS covers, how runs
//!   are aggregated) are in [`metrics`].
//! - [`Report`]: per-run metrics, the cycle-weighted aggregate and, after the
//!   [`QualityGate`] (failed-cycle rate ≤ 10 % by default), the clean-run aggregate.
//! - [`text_table`] / [`markdown_table`]: the report as aligned text or Markdown.
//! - [`plot`]: a 2×2 dashboard (positions vs reference, tracking error, solve time and
//!   iterations, control input with limits) and a solve-latency histogram with mean and P95,
//!   as PNG or SVG; for a task-space run ([`TaskData`]) its tool path and distances.
//!
//! # Example
//!
//! ```
//! use mpc_report::{markdown_table, plot, text_table, Report, ReportOptions, RunData};
//! use mpc_diagnostics::{Diagnostics, TailField};
//!
//! # fn main() -> Result<(), mpc_report::ReportError> {
//! // Ten cycles of a 4-state, 2-input controller (in practice: `RunData::load("bag_dir")`).
//! let arrays: Vec<(u64, Vec<f64>)> = (0..10u64)
//!     .map(|k| {
//!         let mut d = Diagnostics::new(4, 2);
//!         d.set_solver(100.0 + k as f64, 8, true);
//!         d.set_tracking(&[0.01, 0.0, -0.01, 0.0], &[0.0; 4]);
//!         d.set_control(&[0.5, -0.5]);
//!         d.set(TailField::CycleTimeUs, 150.0);
//!         (k * 10_000_000, d.as_slice().to_vec())
//!     })
//!     .collect();
//! let run = RunData::from_arrays("demo", arrays.iter().map(|(t, a)| (*t, a.as_slice())))?;
//! let report = Report::new(&[run.clone()], &ReportOptions::default())?;
//! assert_eq!(report.aggregate.cycles, 10);
//! assert!((report.runs[0].position_rms - 0.01).abs() < 1e-12);
//! println!("{}", text_table(&report));
//! let _md = markdown_table(&report);
//!
//! let opts = plot::PlotOptions { input_limits: vec![(-3.0, 3.0); 2], ..Default::default() };
//! let dir = std::env::temp_dir().join(format!("mpc_report_doc_{}", std::process::id()));
//! let files = plot::write_plots(&run, &opts, &dir)?;
//! assert_eq!(files.len(), 4);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok(()) }
//! ```
//!
//! # Dependencies
//!
//! `mpc-rosbag` (bags and messages), `mpc-diagnostics` (the diagnostics layout, shared with
//! the controller that writes it), `plotters` (SVG via `svg_backend`, `line_series`, text
//! metrics via `ab_glyph`), `resvg` (the SVG rasterised to PNG), `dejavu` (the embedded font,
//! so text renders without system fonts), `thiserror` (errors naming bag, cycle and field).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod error;
pub mod metrics;
pub mod plot;
mod report;
mod run;
mod table;
pub mod task;

pub use error::ReportError;
pub use metrics::{percentile, PositionIndices, QualityGate, RunMetrics};
pub use report::{find_bags, Report, ReportOptions};
pub use run::{RunData, DIAGNOSTICS_TOPIC, JOINT_STATES_TOPIC, REFERENCE_TOPIC};
pub use table::{markdown_table, text_table};
pub use task::TaskData;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
