//! `rust_mpc.simulate`: mpc-sim's closed loop of a serial arm from its URDF (nonlinear plant,
//! simulated ros2_control hardware, the controller), the run as numpy arrays, optionally
//! written as the CLI's rosbag2 bag or as the CLI's whole run folder (bag, scenario, report,
//! plots: mpc-sim's `output`, the same code as `mpc-sim sim --out`).

use crate::convert::{rows_out, vector_out};
use model_urdf::{Chain, ChainOptions, RigidBodyModel};
use mpc_sim::arm::arm_robot;
use mpc_sim::output::{self, OutputError, RunOutputs};
use mpc_sim::record::RunLog;
use mpc_sim::scenario::{Overrides, Scenario};
use mpc_sim::sim::Simulation;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The scenario: the arm's defaults, or a scenario YAML over them (mpc-sim's `--config`).
fn scenario(
    urdf: &PathBuf,
    tip_link: Option<String>,
    config: Option<PathBuf>,
    over: &Overrides,
) -> PyResult<Scenario> {
    let text = std::fs::read_to_string(urdf)
        .map_err(|e| PyOSError::new_err(format!("reading the URDF {}: {e}", urdf.display())))?;
    let options = ChainOptions {
        tip_link,
        locked: Vec::new(),
    };
    let chain = Chain::from_urdf_str_with(&text, &options).map_err(value_error)?;
    let robot = arm_robot(RigidBodyModel::new(chain))
        .map_err(value_error)?
        .shared();
    match config {
        Some(path) => Scenario::from_file(&robot, &path, over).map_err(value_error),
        None => Scenario::defaults(&robot, "python", over).map_err(value_error),
    }
}

/// The run log as numpy arrays, one row per cycle.
fn run_arrays<'py>(py: Python<'py>, log: &RunLog, dof: usize) -> PyResult<Bound<'py, PyDict>> {
    let n = log.len();
    let time: Vec<f64> = log.times_ns().iter().map(|t| *t as f64 * 1e-9).collect();
    let mut position = Vec::with_capacity(n * dof);
    let mut velocity = Vec::with_capacity(n * dof);
    let mut effort = Vec::with_capacity(n * dof);
    for k in 0..n {
        let (q, qd, tau) = log.joint_state(k);
        position.extend_from_slice(q);
        velocity.extend_from_slice(qd);
        effort.extend_from_slice(tau);
    }
    let diag_len = if n > 0 { log.diagnostics(0).len() } else { 0 };
    let ref_len = if n > 0 { log.reference(0).len() } else { 0 };
    let d = PyDict::new(py);
    d.set_item("time", vector_out(py, &time))?;
    d.set_item("position", rows_out(py, &position, n, dof))?;
    d.set_item("velocity", rows_out(py, &velocity, n, dof))?;
    d.set_item("effort", rows_out(py, &effort, n, dof))?;
    let references: Vec<f64> = (0..n).flat_map(|k| log.reference(k)).copied().collect();
    d.set_item("reference", rows_out(py, &references, n, ref_len))?;
    let diagnostics: Vec<f64> = (0..n).flat_map(|k| log.diagnostics(k)).copied().collect();
    d.set_item("diagnostics", rows_out(py, &diagnostics, n, diag_len))?;
    Ok(d)
}

/// Runs mpc-sim's closed loop on the serial arm of the URDF at `urdf`: the nonlinear plant
/// (RK4, effort limits, joint stops) behind simulated ros2_control hardware and the MPC
/// controller, with the arm's defaults (mid-range start, a sine on every joint) or the
/// scenario YAML `config` over them, on a simulated clock (not paced) with the GIL released.
/// `duration` (s) and `rate` (Hz) override the scenario's. `bag`: a folder (which must not
/// exist) the run is written to as the CLI's rosbag2 bag. `report`: a folder the run is
/// written to as `mpc-sim sim --out` writes one — `bag/`, `scenario.yaml`, `report.md` (the
/// metrics table mpc-report computes from that bag and the simulation's counters) and, with
/// `plots` (default True), the dashboard and latency plots (PNG and SVG); refused when it
/// already holds a `bag/`.
///
/// Returns a dict: `time` (cycles,), `position`, `velocity`, `effort` (cycles, dof),
/// `reference` (cycles, reference message length), `diagnostics` (cycles, fields) with
/// `diagnostics_fields` naming its columns, `joints`, and `summary` (cycles, optimal,
/// approximate, holds, deadline_misses, update_errors, saturations, stop_hits, all_finite);
/// with `report`, `outputs` too: `dir`, `bag`, `report_md` (paths as str), `plots` (a list of
/// them) and `report_text` (the contents of `report.md`).
/// The whole run is held in memory (O(cycles · diagnostics length)) and copied into the
/// arrays. Raises `ValueError` for a URDF or scenario that is refused (the message names the
/// field) or a run that fails, `OSError` for a file that cannot be read or written (and a
/// `report` folder that already holds a `bag/`), `PanicError` for a panic caught inside.
#[pyfunction]
#[pyo3(signature = (urdf, config = None, *, duration = None, rate = None, tip_link = None, bag = None, report = None, plots = true))]
#[allow(clippy::too_many_arguments)] // keyword arguments of one Python function
pub fn simulate<'py>(
    py: Python<'py>,
    urdf: PathBuf,
    config: Option<PathBuf>,
    duration: Option<f64>,
    rate: Option<f64>,
    tip_link: Option<String>,
    bag: Option<PathBuf>,
    report: Option<PathBuf>,
    plots: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let over = Overrides {
        duration,
        rate,
        ..Default::default()
    };
    let scenario = scenario(&urdf, tip_link, config, &over)?;
    let joints: Vec<String> = scenario
        .robot
        .model
        .chain()
        .joint_names()
        .into_iter()
        .map(str::to_string)
        .collect();
    let mut sim = Simulation::new(scenario).map_err(value_error)?;
    let summary = py
        .detach(|| mpc_controller::panic_boundary::catch_panic(|| sim.run(false, None)))
        .map_err(|p| {
            crate::errors::PanicError::new_err(format!("panic inside rust_mpc.simulate: {p}"))
        })?
        .map_err(value_error)?;
    let log = sim.log();
    if let Some(dir) = bag {
        let mut meta = BTreeMap::new();
        meta.insert("scenario".to_string(), sim.scenario().name.clone());
        log.write_bag(&dir, meta)
            .map_err(|e| PyOSError::new_err(format!("writing the bag {}: {e}", dir.display())))?;
    }
    let d = run_arrays(py, log, joints.len())?;
    if let Some(dir) = report {
        let outputs = write_run(&sim, &summary, &dir, plots)?;
        d.set_item("outputs", outputs_dict(py, &outputs)?)?;
    }
    let fields: Vec<String> = match log.len() {
        0 => Vec::new(),
        _ => {
            let layout = mpc_diagnostics_layout(log.diagnostics(0))?;
            (0..log.diagnostics(0).len())
                .map(|i| layout.field_name(i).unwrap_or_default())
                .collect()
        }
    };
    d.set_item("diagnostics_fields", fields)?;
    d.set_item("joints", joints)?;
    let s = PyDict::new(py);
    s.set_item("cycles", summary.cycles)?;
    s.set_item("optimal", summary.optimal)?;
    s.set_item("approximate", summary.approximate)?;
    s.set_item("holds", summary.holds)?;
    s.set_item("deadline_misses", summary.deadline_misses)?;
    s.set_item("update_errors", summary.update_errors)?;
    s.set_item("saturations", summary.saturations)?;
    s.set_item("stop_hits", summary.stop_hits)?;
    s.set_item("all_finite", log.all_finite())?;
    d.set_item("summary", s)?;
    Ok(d)
}

/// The layout a recorded diagnostics array describes (its header says nx, nu and the blocks).
fn mpc_diagnostics_layout(data: &[f64]) -> PyResult<mpc_diagnostics::DiagnosticsLayout> {
    mpc_diagnostics::DiagnosticsLayout::from_array(data).map_err(value_error)
}

/// The CLI's run folder (mpc-sim's `output::write_run`), its errors as `OSError` (a file) or
/// `ValueError` (the bag could not be read back).
fn write_run(
    sim: &Simulation,
    summary: &mpc_sim::sim::RunSummary,
    dir: &std::path::Path,
    plots: bool,
) -> PyResult<RunOutputs> {
    output::write_run(sim, summary, dir, plots).map_err(|e| match e {
        OutputError::Exists { .. } | OutputError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => PyValueError::new_err(format!(
            "writing the report into {}: {other}",
            dir.display()
        )),
    })
}

/// What the run folder holds, as a dict of paths.
fn outputs_dict<'py>(py: Python<'py>, o: &RunOutputs) -> PyResult<Bound<'py, PyDict>> {
    let text = |p: &std::path::Path| p.display().to_string();
    let d = PyDict::new(py);
    d.set_item("dir", text(&o.dir))?;
    d.set_item("bag", text(&o.bag))?;
    d.set_item("report_md", text(&o.report_md))?;
    d.set_item("plots", o.plots.iter().map(|p| text(p)).collect::<Vec<_>>())?;
    let report_text = std::fs::read_to_string(&o.report_md)
        .map_err(|e| PyOSError::new_err(format!("reading {}: {e}", o.report_md.display())))?;
    d.set_item("report_text", report_text)?;
    Ok(d)
}
