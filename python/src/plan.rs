//! `rust_mpc.solve`: one MPC cycle outside any loop, the whole plan as numpy arrays
//! (mpc-sim's `solve_config`, the solver built exactly as the controller builds it).

use crate::convert::{rows_out, vector, vector_out};
use crate::errors::{config_error, controller_error};
use crate::params;
use mpc_config::config::{parameter_error, MpcConfig};
use mpc_config::params::Parameters;
use mpc_controller::ControllerError;
use mpc_sim::solve::{solve_config, PlanReport, SolveError};
use numpy::prelude::*;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The plan of one MPC cycle, as `rust_mpc.solve` returns it.
#[pyclass(module = "rust_mpc", frozen, get_all)]
pub struct Plan {
    /// The planned inputs `u_0 … u_{N-1}`, shape (N, nu).
    u: Py<PyArray2<f64>>,
    /// The states `x_0 … x_N`, shape (N+1, nx) (`x_0` the given state).
    x: Py<PyArray2<f64>>,
    /// The per-step slacks of the soft rows, shape (N, n_soft): the soft state indices
    /// (`velocity_indices`), then the soft general rows.
    slacks: Py<PyArray2<f64>>,
    /// The slacks of the soft terminal rows, shape (n_soft_terminal,).
    terminal_slacks: Py<numpy::PyArray1<f64>>,
    /// The typed solver status: `"Solved"`, `"MaxIterations"`, `"PrimalInfeasible"`, ….
    status: String,
    /// True when the status is optimal.
    optimal: bool,
    /// The MPC objective: the full cost with its constants (docs/formulation.md).
    objective: f64,
    /// Solver iterations.
    iterations: u32,
    /// The solver that solved it (its registered name).
    solver: String,
}

#[pymethods]
impl Plan {
    fn __repr__(&self, py: Python<'_>) -> String {
        let u = self.u.bind(py);
        format!(
            "rust_mpc.Plan(status={:?}, objective={}, iterations={}, solver={:?}, u.shape={:?})",
            self.status,
            self.objective,
            self.iterations,
            self.solver,
            u.shape()
        )
    }
}

fn plan(py: Python<'_>, r: PlanReport, nu: usize, nx: usize, n_soft: usize) -> Plan {
    let flat = |rows: &[Vec<f64>]| rows.concat();
    Plan {
        u: rows_out(py, &flat(&r.u), r.u.len(), nu).unbind(),
        x: rows_out(py, &flat(&r.x), r.x.len(), nx).unbind(),
        slacks: rows_out(py, &flat(&r.slacks), r.u.len(), n_soft).unbind(),
        terminal_slacks: vector_out(py, &r.terminal_slacks).unbind(),
        status: r.status,
        optimal: r.optimal,
        objective: r.objective,
        iterations: r.iterations,
        solver: r.solver,
    }
}

/// The validated configuration of a parameter dict (defaults for the rest).
pub(crate) fn config_from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<MpcConfig> {
    let mut p = Parameters::with_defaults();
    for (key, value) in d.iter() {
        let name: String = key.extract()?;
        let v = params::from_python(&name, &value)?;
        p.set(&name, v).map_err(|e| config_error(py, e))?;
    }
    MpcConfig::from_parameters(&p).map_err(|e| config_error(py, e))
}

fn solve_error(py: Python<'_>, e: SolveError) -> PyErr {
    match e {
        SolveError::Build(ControllerError::Config(c)) => config_error(py, parameter_error(c)),
        SolveError::Build(other) => controller_error(py, other),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// Solves one cycle of the MPC that `params` describes (the controller's parameter dict,
/// its model in `A_data`/`B_data`/`c_data`, which may be 2-D arrays) from a cold start, at
/// the state `x0`, with `reference` (a setpoint of nr values or an (N, nr) preview; None:
/// hold `x0`) and the previous input `u_prev` (None: 0), at the loop rate 1/dt. Returns the
/// whole `Plan`. Builds the solver on every call, as `configure()` does (allocates); the GIL
/// is released during the solve. Raises `ParameterError` naming the parameter at fault,
/// `ValueError` / `TypeError` for arguments of the wrong shape or type, `ValueError` for a
/// configuration without a model or an input the solver refuses, `MpcError` for a solver
/// that cannot be built, `PanicError` for a panic caught inside.
#[pyfunction]
#[pyo3(signature = (params, x0, reference = None, u_prev = None))]
pub fn solve(
    py: Python<'_>,
    params: &Bound<'_, PyDict>,
    x0: &Bound<'_, PyAny>,
    reference: Option<&Bound<'_, PyAny>>,
    u_prev: Option<&Bound<'_, PyAny>>,
) -> PyResult<Plan> {
    let config = config_from_dict(py, params)?;
    let (nx, nu) = (config.nx(), config.nu());
    let x0 = vector(x0, "x0", Some(nx))?;
    let reference = match reference {
        Some(r) => match crate::convert::matrix(r, "reference", None, None) {
            Ok(m) => m.transpose().as_slice().to_vec(),
            Err(_) => vector(r, "reference", None)?,
        },
        None => x0.clone(),
    };
    let u_prev = match u_prev {
        Some(u) => vector(u, "u_prev", Some(nu))?,
        None => vec![0.0; nu],
    };
    let n_soft = config.spec.dims(nx, nu).n_soft;
    let report = py
        .detach(|| {
            mpc_controller::panic_boundary::catch_panic(|| {
                solve_config(&config, &x0, &reference, &u_prev)
            })
        })
        .map_err(|p| {
            crate::errors::PanicError::new_err(format!("panic inside rust_mpc.solve: {p}"))
        })?
        .map_err(|e| solve_error(py, e))?;
    Ok(plan(py, report, nu, nx, n_soft))
}
