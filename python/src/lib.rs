//! # mpc-python
//!
//! The Python package `rust_mpc` (PyO3 + rust-numpy, built with maturin): the controller of
//! `mpc-controller`, the URDF dynamics of `model-urdf` and one cycle's whole plan
//! (`mpc-sim`'s `solve_config`) from Python, numpy in and numpy out. Installed with
//! `pip install ./python` from the repository: one abi3 wheel for every CPython ≥ 3.9.
//!
//! ```python
//! import numpy as np, rust_mpc
//! c = rust_mpc.Controller({"joints": ["j"], "dt": 0.01, "prediction_horizon": 10,
//!                          "A_data": [[1.0, 0.01], [0.0, 1.0]], "B_data": [[5e-5], [0.01]],
//!                          "Q_diag": [100.0, 1.0], "R_diag": [0.1],
//!                          "input_lower": [-3.0], "input_upper": [3.0]})
//! c.configure(); c.activate(np.zeros(2)); c.set_reference([0.1, 0.0])
//! u = c.update(np.zeros(2), t=0.0)           # numpy array (nu,)
//! print(c.diagnostics()["objective"])
//! ```
//!
//! The module's Python API (`python/rust_mpc.pyi` has the types and every docstring):
//!
//! - `Controller` ([`controller`]): parameter dict or YAML file (the controller's own table and
//!   validation; a refused value raises `ParameterError(ValueError)` whose `.parameter` names
//!   the field), a model from matrices (discrete, or continuous and discretised at `dt`) or a
//!   URDF (re-linearised every cycle by the URDF's own linearizer with `prediction_model:
//!   at_state | along_plan`, as the C ABI's) or a user's own Python model object
//!   ([`user_model`], not real time), a URDF frame's pose tracked along the plan ([`task`]:
//!   `set_task`, `set_task_pose`, `set_task_path`), the lifecycle,
//!   `update(x, t)` with the GIL released, references (setpoint or preview), joint
//!   trajectories ([`trajectory`]: set, cancel, feedback; a refusal raises `TrajectoryError`
//!   with the `FollowJointTrajectory` result code and the field, point and joint), live
//!   retuning, diagnostics by name, the solver by its registered name;
//! - `solve` ([`plan`]): one cycle from a cold start, the whole `Plan` (u, x, slacks, status,
//!   objective) as numpy arrays;
//! - `UrdfModel` ([`model`]): mass matrix, bias, gravity and Coriolis torques, forward and
//!   inverse dynamics, the linearisation and its ZOH discretisation, and the kinematics of
//!   any link frame by name (placement, Jacobian, velocity, classical acceleration);
//! - `simulate` ([`simulate`]): mpc-sim's closed loop of an arm from its URDF (defaults or a
//!   scenario YAML), the run as numpy arrays, optionally written as the CLI's bag or as the
//!   CLI's whole run folder (bag, scenario, report, plots);
//! - `solvers()`: the solvers compiled in; `parameter_table()`: the parameter table (names,
//!   types, defaults, live flags, descriptions).
//!
//! ## The boundary
//!
//! No panic crosses into Python: every call that changes or runs the controller (and
//! `trajectory_feedback()`), and `solve` and `simulate`, runs under
//! `mpc_controller::panic_boundary::catch_panic`, as the C ABI's calls do; a panic becomes
//! `PanicError`. It poisons the controller, which then refuses (`PanicError`) those calls but
//! `deactivate()`, `cleanup()`, `error()` (the latter two clear it) and `shutdown()`; the
//! read-only getters and inspection methods (`diagnostics()`, `plan()`, `stats()`, …) run
//! outside it and still answer (pyo3 would raise its own `PanicException` for a panic there).
//! Numpy inputs must be float64 (`TypeError` otherwise) of the documented shape (`ValueError`
//! naming the argument, the shape expected and the shape given); a C-contiguous array is read
//! in place, any other layout copied once ([`convert`]).
//!
//! ## Cost of a cycle
//!
//! `update()` validates and copies `x` into a buffer allocated at configure (the GIL is
//! released while Rust reads it, so Rust must not read Python's memory then), releases the
//! GIL, runs the controller's allocation-free cycle, and returns the command as a new numpy
//! array (one allocation on the Python side) or writes it into `out=`. What that adds to the
//! Rust cycle is measured in docs/benchmarks.md, never asserted in a test. A Python model
//! object (`set_python_model`) gives that up: with a time-varying `prediction_model` every
//! cycle takes the GIL back and calls Python, which allocates (prototyping only).
//!
//! ## Build
//!
//! The crate is a workspace member but not a default member: `cargo test` at the root does
//! not build it. It has no Rust tests (its tests are `python/tests/`, pytest against the
//! installed wheel, run by `.ci/python.sh`), so building it there would only add the compile
//! of pyo3, numpy, ndarray and the extension to every test run, and make a Python
//! interpreter a requirement of `cargo test` (pyo3's build script asks it for its version).
//! The examples `closed_loop_trace`, `urdf_trace` and `task_trace` (the Rust side of the
//! bit-for-bit tests: a model from matrices, a URDF's fixed and time-varying models, a task)
//! live here so that they are built with the wheel's crates, features and profile.
//!
//! ## Dependencies
//!
//! pyo3 (the extension module, abi3), numpy (numpy arrays without Python lists),
//! mpc-controller (the controller and its panic boundary), mpc-config (the parameter table and
//! configuration), mpc-traits (the model type, the configuration error), model-urdf (the URDF
//! dynamics and the prediction model from a URDF, shared with the C ABI), mpc-sim (the
//! one-shot solve, the simulator and, with its feature `report`, the CLI's run folder),
//! mpc-task (a frame's pose task: its stage-terms provider and path writer), mpc-robot (the
//! URDF model and the pose task handed to the controller by the C ABI's rule),
//! mpc-diagnostics (the field names of recorded diagnostics), nalgebra (matrices).
#![warn(missing_docs)]

pub mod controller;
pub mod convert;
pub mod errors;
pub mod model;
pub mod params;
pub mod plan;
pub mod simulate;
pub mod task;
pub mod trajectory;
pub mod user_model;

use pyo3::prelude::*;

/// The `rust_mpc` extension module.
#[pymodule]
fn rust_mpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<controller::Controller>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<model::UrdfModel>()?;
    m.add_function(wrap_pyfunction!(plan::solve, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(controller::solvers, m)?)?;
    m.add_function(wrap_pyfunction!(params::parameter_table, m)?)?;
    errors::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
