//! `rust_mpc.Controller`: the ros2_control-shaped controller of `mpc-controller` behind a
//! Python class, with the C ABI's boundary rules (a caught panic poisons it).

use crate::convert::{copy_vector_into, matrix, rows_out, vector, vector_out};
use crate::errors::{
    controller_error, parameter_error, reference_error, refused_parameter, MpcError, PanicError,
    UpdateError as PyUpdateError,
};
use crate::params;
use crate::task::{self, Count};
use crate::trajectory;
use crate::user_model::{ErrorSlot, PythonModel};
use model_urdf::{zoh_discretize, UrdfModelSource};
use mpc_config::params::ParamValue;
use mpc_controller::panic_boundary::catch_panic;
use mpc_controller::{
    LoanedInterfaces, MpcController, ReferenceWriter, TrajectoryHandle, UpdateError,
};
use mpc_task::{ControllerTask, PoseTask, PoseTaskSpec};
use mpc_traits::model::LtiModel;
use nalgebra::{DMatrix, DVector};
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// Where the prediction model comes from, besides `A_data`/`B_data` in the parameters.
enum ModelSource {
    /// Only the parameters (or a discrete model already handed to the controller).
    Parameters,
    /// A URDF, linearised and discretised at `dt` at configure.
    Urdf(UrdfModelSource),
    /// `ẋ = A x + B u + c`, discretised exactly (ZOH) at `dt` at configure.
    Continuous(DMatrix<f64>, DMatrix<f64>, DVector<f64>),
    /// A user's Python object: evaluated at configure, and the linearizer of a time-varying
    /// `prediction_model` (not real time).
    Python(PythonModel),
}

/// Everything behind the Python object, used by one call at a time (the mutex).
struct Inner {
    controller: MpcController,
    model: ModelSource,
    reference: ReferenceWriter,
    trajectory: TrajectoryHandle,
    /// What a Python model raised inside the last cycle, for `update()` to raise.
    model_errors: ErrorSlot,
    /// A frame's pose tracked along the plan (`set_task`), built at configure.
    task: Option<ControllerTask>,
    /// Set when a panic was caught; cleared by a successful cleanup or error transition.
    poisoned: bool,
    /// The state and command of `update()`, sized at configure, so a cycle allocates nothing
    /// in Rust.
    x: Vec<f64>,
    u: Vec<f64>,
    #[cfg(feature = "fault-injection")]
    panic_next: bool,
}

/// Whether a call is accepted on a poisoned controller.
#[derive(Clone, Copy, PartialEq, Eq)]
enum WhenPoisoned {
    Refuse,
    Allow,
}

/// The MPC controller, ros2_control's lifecycle: `Controller(params)` → `configure()` →
/// `activate(x0)` → `update(x, t)` every cycle → `deactivate()` → `cleanup()`.
///
/// The parameters are the controller's parameter table (the same names, types, defaults and
/// validation as its YAML file); a refused one raises `ParameterError` naming it. Not for use
/// by several threads at once: calls are serialised by a lock; `update()` releases the GIL
/// while it solves.
#[pyclass(module = "rust_mpc")]
pub struct Controller {
    inner: Mutex<Inner>,
}

impl Controller {
    fn with_controller(controller: MpcController) -> Self {
        let reference = controller.reference_writer();
        let trajectory = controller.trajectory_handle();
        Self {
            inner: Mutex::new(Inner {
                controller,
                model: ModelSource::Parameters,
                reference,
                trajectory,
                model_errors: ErrorSlot::default(),
                task: None,
                poisoned: false,
                x: Vec::new(),
                u: Vec::new(),
                #[cfg(feature = "fault-injection")]
                panic_next: false,
            }),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic is caught inside the lock (`call`), so the mutex is never poisoned by one;
        // take it back anyway rather than panic here.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` with the boundary's rules: refused when poisoned (unless allowed), a panic
    /// caught and turned into `PanicError`, poisoning the controller.
    fn call<T>(
        &self,
        when_poisoned: WhenPoisoned,
        f: impl FnOnce(&mut Inner) -> PyResult<T>,
    ) -> PyResult<T> {
        let mut inner = self.lock();
        if inner.poisoned && when_poisoned == WhenPoisoned::Refuse {
            return Err(PanicError::new_err(
                "the controller is poisoned by an earlier panic; call cleanup() (from inactive) or error() first",
            ));
        }
        let inner = &mut *inner;
        let outcome = catch_panic(|| {
            #[cfg(feature = "fault-injection")]
            if std::mem::take(&mut inner.panic_next) {
                panic!("fault injection: Controller._debug_inject_panic");
            }
            f(inner)
        });
        match outcome {
            Ok(result) => result,
            Err(caught) => {
                inner.poisoned = true;
                Err(PanicError::new_err(format!(
                    "panic inside rust_mpc (the controller is now poisoned): {caught}"
                )))
            }
        }
    }
}

fn set_all(py: Python<'_>, c: &mut MpcController, params: &Bound<'_, PyDict>) -> PyResult<()> {
    for (key, value) in params.iter() {
        let name: String = key
            .extract()
            .map_err(|_| parameter_error(py, "", "parameter names must be strings".to_string()))?;
        let v = params::from_python(&name, &value)?;
        c.set_parameter(&name, v)
            .map_err(|e| controller_error(py, e))?;
    }
    Ok(())
}

fn seconds(what: &str, s: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(s)
        .map_err(|_| PyValueError::new_err(format!("{what}: {s} s is not a finite duration >= 0")))
}

/// The prediction model of a URDF or continuous-time source, at the parameters' `dt`.
fn model_from_source(
    py: Python<'_>,
    c: &MpcController,
    source: &ModelSource,
) -> PyResult<Option<LtiModel>> {
    let dt = || match c.get_parameter("dt") {
        Some(ParamValue::Double(dt)) => Ok(dt),
        _ => Err(parameter_error(py, "dt", "dt: not set".to_string())),
    };
    match source {
        ModelSource::Parameters => Ok(None),
        // The URDF's linearizer (time-varying models) is handed over by `configure` itself.
        ModelSource::Urdf(_) => Ok(None),
        ModelSource::Python(m) => m.fixed_model(py, dt()?).map(Some),
        ModelSource::Continuous(a, b, cc) => {
            let dt = dt()?;
            let (ad, bd, cd) = zoh_discretize(a, b, cc, dt).map_err(|e| {
                parameter_error(
                    py,
                    "dt",
                    format!("discretising the continuous model at dt = {dt}: {e}"),
                )
            })?;
            LtiModel::new(ad, bd, cd)
                .map(Some)
                .map_err(|e| PyValueError::new_err(format!("continuous model: {e}")))
        }
    }
}

/// Gives the (unconfigured) controller the prediction model of a URDF (mpc-robot's rule, the
/// C ABI's: the fixed linearisation at `linearize_at` and the `dt` parameter, and for a
/// time-varying `prediction_model` also the URDF's allocation-free linearizer, both from one
/// parse). Refusals name `robot_description`, `joints`, `linearize_at` or `dt`.
fn give_urdf_model(py: Python<'_>, c: &mut MpcController, urdf: &UrdfModelSource) -> PyResult<()> {
    mpc_robot::give_urdf_model(c, urdf).map_err(|e| task::setup_error(py, e))
}

#[pymethods]
impl Controller {
    /// Creates a controller (ros2_control's `on_init`: every parameter declared with its
    /// default) and sets the parameters of `params`, a dict name → value. An unknown name
    /// or a value of the wrong type raises `ParameterError`; the values as a whole are
    /// validated by `configure()`.
    #[new]
    #[pyo3(signature = (params = None))]
    fn new(py: Python<'_>, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut c = MpcController::new();
        c.on_init().map_err(|e| controller_error(py, e))?;
        if let Some(p) = params {
            set_all(py, &mut c, p)?;
        }
        Ok(Self::with_controller(c))
    }

    /// A controller with the parameters of a YAML file: flat, or ros2_control's
    /// `<controller_name>: ros__parameters: {…}` (`controller_name` picks one when there are
    /// several). Raises `ParameterError` for an unknown key or a value of the wrong type,
    /// `OSError`-like `ParameterError` when the file cannot be read.
    #[staticmethod]
    #[pyo3(signature = (path, controller_name = None))]
    fn from_yaml(py: Python<'_>, path: PathBuf, controller_name: Option<&str>) -> PyResult<Self> {
        let mut c = MpcController::new();
        c.on_init().map_err(|e| controller_error(py, e))?;
        c.load_parameters_file(&path, controller_name)
            .map_err(|e| controller_error(py, e))?;
        Ok(Self::with_controller(c))
    }

    /// As `from_yaml`, from the YAML text itself.
    #[staticmethod]
    #[pyo3(signature = (text, controller_name = None))]
    fn from_yaml_string(
        py: Python<'_>,
        text: &str,
        controller_name: Option<&str>,
    ) -> PyResult<Self> {
        let mut c = MpcController::new();
        c.on_init().map_err(|e| controller_error(py, e))?;
        c.load_parameters_yaml(text, controller_name)
            .map_err(|e| controller_error(py, e))?;
        Ok(Self::with_controller(c))
    }

    /// The lifecycle state: `"unconfigured"`, `"inactive"`, `"active"` or `"finalized"`.
    #[getter]
    fn state(&self) -> &'static str {
        self.lock().controller.state().name()
    }

    /// True once a caught panic has poisoned the controller (cleared by `cleanup()` or
    /// `error()`).
    #[getter]
    fn poisoned(&self) -> bool {
        self.lock().poisoned
    }

    // ------------------------------------------------------------------ parameters

    /// Sets one parameter. Unconfigured: any parameter (validated at `configure()`).
    /// Configured: only the live ones (`Q_diag`, `R_diag`, `S_diag`, the estimator's noise
    /// covariances), validated now and in force from the next `update()` (a live retune: the
    /// Hessian is rebuilt on this thread). Raises `ParameterError` naming the parameter.
    fn set_parameter(&self, py: Python<'_>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = params::from_python(name, value)?;
        self.call(WhenPoisoned::Refuse, |inner| {
            inner
                .controller
                .parameter_handle()
                .try_set(name, v)
                .map_err(|e| refused_parameter(py, e))
        })
    }

    /// The current value of a parameter (arrays as lists), or `None` for a required one
    /// not set yet. Raises `ParameterError` for an unknown name.
    fn get_parameter<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        if mpc_config::params::descriptor(name).is_none() {
            return Err(parameter_error(
                py,
                name,
                format!("parameter `{name}`: unknown parameter"),
            ));
        }
        match self.lock().controller.get_parameter(name) {
            Some(v) => params::to_python(py, &v).map(Some),
            None => Ok(None),
        }
    }

    /// Every parameter with a value, as a dict name → value.
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in self.lock().controller.parameters().iter() {
            d.set_item(name, params::to_python(py, v)?)?;
        }
        Ok(d)
    }

    // ------------------------------------------------------------------ model

    /// The prediction model from matrices: discrete `x⁺ = A x + B u + c` (A: nx × nx,
    /// B: nx × nu, c: nx or None for 0), or with `continuous=True` `ẋ = A x + B u + c`,
    /// discretised exactly (zero-order hold) at the parameter `dt` when configured.
    /// `A_data`/`B_data` must then be empty. Only while unconfigured.
    #[pyo3(signature = (a, b, c = None, *, continuous = false))]
    fn set_model(
        &self,
        py: Python<'_>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        c: Option<&Bound<'_, PyAny>>,
        continuous: bool,
    ) -> PyResult<()> {
        let a = matrix(a, "A", None, None)?;
        let nx = a.nrows();
        if a.ncols() != nx {
            return Err(PyValueError::new_err(format!(
                "A: expected a square matrix, got shape ({nx}, {})",
                a.ncols()
            )));
        }
        let b = matrix(b, "B", Some(nx), None)?;
        let c = match c {
            Some(c) => DVector::from_vec(vector(c, "c", Some(nx))?),
            None => DVector::zeros(nx),
        };
        if let Some(i) = c.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "c[{i}] is not finite ({})",
                c[i]
            )));
        }
        self.call(WhenPoisoned::Refuse, |inner| {
            if continuous {
                require_unconfigured(&inner.controller, "set_model")?;
                inner
                    .controller
                    .clear_model()
                    .map_err(|e| controller_error(py, e))?;
                inner.model = ModelSource::Continuous(a, b, c);
                return Ok(());
            }
            let model =
                LtiModel::new(a, b, c).map_err(|e| PyValueError::new_err(format!("model: {e}")))?;
            inner
                .controller
                .set_model(Box::new(model))
                .map_err(|e| controller_error(py, e))?;
            inner.model = ModelSource::Parameters;
            Ok(())
        })
    }

    /// The prediction model from a Python object of your own — for prototyping, **not real
    /// time** (every evaluation takes the GIL inside `update()`). `model` has a method
    /// `discrete(x, u, dt) -> (A, B, c)` (`x⁺ ≈ A x + B u + c` over `dt` seconds about
    /// `(x, u)`) or `continuous(x, u) -> (A, B, c)` (`ẋ ≈ A x + B u + c`, discretised exactly
    /// with a zero-order hold); `x`, `u` are float64 arrays, the results float64 arrays (or
    /// lists) of shapes (nx, nx), (nx, nu), (nx,).
    ///
    /// At `configure()` it is evaluated at `(x0, u0)` (nx and nu values) over `dt`: the
    /// prediction model with `prediction_model: fixed`, otherwise the first cycle's and the
    /// `dare` terminal weight's. With `prediction_model: at_state | along_plan` it is also
    /// evaluated in every `update()` (about the measured state, or along the last plan, over
    /// each stage's interval). An exception it raises, or a result of the wrong shape, is
    /// raised from the `update()` that called it (at configure: from `configure()`, nothing
    /// configured) — with `at_state` that cycle falls back as for a failed solve (its
    /// fallback command written); with `along_plan` it happened in the preparation after the
    /// command (or in `activate()`'s, then raised from the first `update()`) and the next
    /// cycle linearises at its measured state instead. It must not call
    /// this controller. `A_data`/`B_data` must be empty. Only while unconfigured; raises
    /// `TypeError` for an object without either method.
    fn set_python_model(
        &self,
        py: Python<'_>,
        model: &Bound<'_, PyAny>,
        x0: &Bound<'_, PyAny>,
        u0: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let model = PythonModel::new(model, vector(x0, "x0", None)?, vector(u0, "u0", None)?)?;
        self.call(WhenPoisoned::Refuse, |inner| {
            require_unconfigured(&inner.controller, "set_python_model")?;
            inner
                .controller
                .clear_model()
                .map_err(|e| controller_error(py, e))?;
            inner.model = ModelSource::Python(model);
            Ok(())
        })
    }

    /// The prediction model from a URDF file: at `configure()` linearised at rest at the joint
    /// positions `linearize_at` (one per joint; None: all zero) with the static-hold effort,
    /// and discretised exactly at `dt`, the state interleaved `[q1, qd1, q2, qd2, …]`. With
    /// `prediction_model: at_state | along_plan` the controller also gets the URDF's
    /// linearizer (allocation-free, in Rust, the GIL not taken): the fixed model is then the
    /// first cycle's and the one a `dare` terminal weight is computed for, and every
    /// `update()` re-linearises the URDF about the measured state (`at_state`) or along the
    /// last plan (`along_plan`, prepared after the command). The URDF's movable joints must be
    /// the `joints` parameter, in order. Only while unconfigured; a refusal at `configure()`
    /// raises `ParameterError` naming `robot_description`, `joints`, `linearize_at` or `dt`.
    #[pyo3(signature = (path, linearize_at = None))]
    fn set_urdf(
        &self,
        py: Python<'_>,
        path: PathBuf,
        linearize_at: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "reading the URDF {}: {e}",
                path.display()
            ))
        })?;
        self.set_urdf_string(py, &text, linearize_at)
    }

    /// As `set_urdf`, from the URDF text (e.g. a `robot_description`).
    #[pyo3(signature = (xml, linearize_at = None))]
    fn set_urdf_string(
        &self,
        py: Python<'_>,
        xml: &str,
        linearize_at: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let q0 = match linearize_at {
            Some(q) => vector(q, "linearize_at", None)?,
            None => Vec::new(),
        };
        self.call(WhenPoisoned::Refuse, |inner| {
            require_unconfigured(&inner.controller, "set_urdf")?;
            inner
                .controller
                .clear_model()
                .map_err(|e| controller_error(py, e))?;
            inner.model = ModelSource::Urdf(UrdfModelSource {
                urdf: xml.to_string(),
                linearize_at: q0,
            });
            Ok(())
        })
    }

    /// Tracks a URDF link frame's pose along the plan (task space): the frame's position
    /// and orientation error become the controller's outputs, linearised at every stage's
    /// planned state each cycle (in Rust, allocation-free, the GIL not taken), so the output
    /// cost is `Σ_k |p(q_{k+1}) − p_ref,k|²_Wp + |log(R_ref,kᵀ R(q_{k+1}))|²_Wo`.
    /// `position_weight` (1/m²) and `orientation_weight` (1/rad²): one number for the three
    /// axes, or three. Needs the model from a URDF (`set_urdf`, called first) and a solver
    /// that takes new terms every cycle (`solver: riccati`, or `formulation: sparse`).
    ///
    /// The task owns the output cost: `configure()` writes `C_data`, `W_diag`,
    /// `output_offset` and `output_reference: outputs` for it and refuses (`ParameterError`
    /// naming it) a value of yours in those or in `D_data`/`W_data`. The controller's
    /// reference is then the outputs' (all 0: the pose is folded into the offset); the state
    /// weight `Q_diag` still weighs `x` around 0, so give the positions 0 and the velocities a
    /// small weight. `prediction_model: along_plan` follows the arm's nonlinearity best.
    /// `activate(x0)` holds the frame's pose at `x0`; `set_task_pose` / `set_task_path`
    /// replace it. Only while unconfigured; raises `ValueError` for an unknown frame (naming
    /// the nearest links) or a negative or non-finite weight, `MpcError` without a URDF.
    /// None for a weight: 1e6 (position), 1e4 (orientation).
    #[pyo3(signature = (frame, position_weight = None, orientation_weight = None))]
    fn set_task(
        &self,
        frame: &str,
        position_weight: Option<&Bound<'_, PyAny>>,
        orientation_weight: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let spec = PoseTaskSpec {
            frame: frame.to_string(),
            position_weight: task::axis_weights(
                position_weight,
                "position_weight",
                mpc_task::pose_task::DEFAULT_POSITION_WEIGHT,
            )?,
            orientation_weight: task::axis_weights(
                orientation_weight,
                "orientation_weight",
                mpc_task::pose_task::DEFAULT_ORIENTATION_WEIGHT,
            )?,
        };
        self.call(WhenPoisoned::Refuse, |inner| {
            require_unconfigured(&inner.controller, "set_task")?;
            let ModelSource::Urdf(urdf) = &inner.model else {
                return Err(MpcError::new_err(
                    "set_task needs the prediction model from a URDF: call set_urdf first",
                ));
            };
            task::check_spec(&spec, &task::robot(urdf)?)?;
            // A task given again keeps the record of what the earlier one wrote.
            ControllerTask::set_in(&mut inner.task, spec);
            Ok(())
        })
    }

    /// The pose the `set_task` frame tracks at every stage from the next `update()`:
    /// `position` (3,) in metres in the URDF's root frame, `quaternion` (4,) a unit
    /// quaternion `[w, x, y, z]` (scalar first, as Pinocchio; ROS messages are `x, y, z, w`).
    /// Raises `ValueError` for another shape (naming the argument and the shape expected), a
    /// non-finite value or a quaternion whose norm is further than 1e-6 from 1 (nothing
    /// changes), `TypeError` for a dtype other than float64, `MpcError` when not configured
    /// or without a task. Not real time (validates on this thread); the hand-over is
    /// wait-free.
    fn set_task_pose(
        &self,
        position: &Bound<'_, PyAny>,
        quaternion: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let poses = task::poses(position, quaternion, Count::One)?;
        self.call(WhenPoisoned::Refuse, |inner| {
            publish(live_task(inner, "set_task_pose")?, &poses)
        })
    }

    /// A path of poses for the `set_task` frame, one per stage, in force from the next
    /// `update()`: row `k` is the pose for the state `x_{k+1}`, at the prediction grid's time
    /// `t + T + k·dt` (`t` the next update's time, `T` the control period). `positions`
    /// (N, 3) in metres in the URDF's root frame, `quaternions` (N, 4) unit quaternions
    /// `[w, x, y, z]`. Refusals as `set_task_pose`, naming the row (`quaternions[3]`).
    fn set_task_path(
        &self,
        positions: &Bound<'_, PyAny>,
        quaternions: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let n = {
            let mut inner = self.lock();
            live_task(&mut inner, "set_task_path")?.horizon()
        };
        let poses = task::poses(positions, quaternions, Count::Path(n))?;
        self.call(WhenPoisoned::Refuse, |inner| {
            let live = live_task(inner, "set_task_path")?;
            if live.horizon() != n {
                return Err(MpcError::new_err(
                    "set_task_path: the controller was reconfigured meanwhile",
                ));
            }
            publish(live, &poses)
        })
    }

    /// The control period `T` in seconds (the loop's `1/rate`): the deadline of every cycle
    /// and the first interval of the prediction grid. Default `dt`. Not while active.
    fn set_expected_period(&self, py: Python<'_>, seconds_: f64) -> PyResult<()> {
        let period = seconds("expected_period", seconds_)?;
        self.call(WhenPoisoned::Refuse, |inner| {
            inner
                .controller
                .set_expected_period(period)
                .map_err(|e| controller_error(py, e))
        })
    }

    // ------------------------------------------------------------------ lifecycle

    /// `on_configure`: validates the parameters (`ParameterError` naming the first one at
    /// fault), builds the model (from the URDF or continuous matrices when given), the solver
    /// named by `solver` and every buffer. On error the controller stays unconfigured.
    fn configure(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Refuse, |inner| {
            // A linearizer of an earlier configure (a Python model since replaced) must not
            // outlive its model: the current source gives one again below, or none.
            inner
                .controller
                .clear_linearizer()
                .map_err(|e| controller_error(py, e))?;
            if let Some(model) = model_from_source(py, &inner.controller, &inner.model)? {
                inner
                    .controller
                    .set_model(Box::new(model))
                    .map_err(|e| controller_error(py, e))?;
            }
            match &inner.model {
                ModelSource::Python(m) => {
                    let linearizer = m.linearizer(inner.model_errors.clone());
                    inner
                        .controller
                        .set_linearizer(linearizer)
                        .map_err(|e| controller_error(py, e))?;
                }
                ModelSource::Urdf(urdf) => give_urdf_model(py, &mut inner.controller, urdf)?,
                ModelSource::Parameters | ModelSource::Continuous(..) => {}
            }
            if let Some(t) = inner.task.as_mut() {
                let ModelSource::Urdf(urdf) = &inner.model else {
                    return Err(MpcError::new_err(
                        "set_task needs the prediction model from a URDF (set_urdf); the model was replaced since",
                    ));
                };
                let robot = task::robot(urdf)?;
                task::give_task(py, &mut inner.controller, t, robot, &urdf.linearize_at)?;
            }
            inner
                .controller
                .on_configure()
                .map_err(|e| controller_error(py, e))?;
            let config = inner.controller.config().expect("configured");
            inner.x = vec![0.0; config.nx()];
            inner.u = vec![0.0; config.nu()];
            Ok(())
        })
    }

    /// `on_activate`: `x0` (nx values) becomes the reference to hold, `u` (nu values, None
    /// for 0) the command applied last. Refused (`ValueError`) when a value is not finite,
    /// `x0` violates a hard state bound or `u` is outside the input limits.
    #[pyo3(signature = (x0, u = None))]
    fn activate(
        &self,
        py: Python<'_>,
        x0: &Bound<'_, PyAny>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        self.call(WhenPoisoned::Refuse, |inner| {
            let (nx, nu) = (inner.x.len(), inner.u.len());
            require_configured(&inner.controller, "activate")?;
            let x0 = vector(x0, "x0", Some(nx))?;
            let u = u.map(|u| vector(u, "u", Some(nu))).transpose()?;
            // The task's pose at x0 first (only from inactive): mpc-robot's rule.
            let task = inner.task.as_mut();
            mpc_robot::activate_with_task(&mut inner.controller, task, &x0, u.as_deref()).map_err(
                |e| match e {
                    mpc_robot::SetupError::Controller(e) => controller_error(py, e),
                    e => PyValueError::new_err(format!("the task frame's pose: {e}")),
                },
            )
        })
    }

    /// `on_deactivate`: stops controlling (the hardware keeps the last command).
    fn deactivate(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Allow, |inner| {
            inner
                .controller
                .on_deactivate()
                .map_err(|e| controller_error(py, e))
        })
    }

    /// `on_cleanup` (from inactive): frees the solver and buffers, keeps the parameters and
    /// the model source; clears a poisoned controller.
    fn cleanup(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Allow, |inner| {
            inner
                .controller
                .on_cleanup()
                .map_err(|e| controller_error(py, e))?;
            inner.poisoned = false;
            Ok(())
        })
    }

    /// `on_error`: back to unconfigured from any working state, as cleanup; clears a
    /// poisoned controller.
    fn error(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Allow, |inner| {
            inner
                .controller
                .on_error()
                .map_err(|e| controller_error(py, e))?;
            inner.poisoned = false;
            Ok(())
        })
    }

    /// `on_shutdown`: finalizes; every later call is refused.
    fn shutdown(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Allow, |inner| {
            inner
                .controller
                .on_shutdown()
                .map_err(|e| controller_error(py, e))
        })
    }

    // ------------------------------------------------------------------ the cycle

    /// One control cycle: reads the state `x` (nx float64 values, the state interfaces'
    /// order `[q1, qd1, …]`), solves with the GIL released, returns the command (nu values,
    /// a new array, or written into `out`, a float64 array of shape (nu,)). `t` and `period`
    /// (seconds) are ros2_control's time and period, accepted for compatibility (the
    /// deadline is the expected period).
    ///
    /// A failed solve is not an error (the fallback command is returned and flagged in the
    /// diagnostics). Raises `UpdateError` (with `.command`, the fallback command written)
    /// for a non-finite state or `max_consecutive_failures` reached; `MpcError` when not
    /// active; `ValueError` / `TypeError` for an `x` of the wrong shape or dtype (nothing
    /// run).
    #[pyo3(signature = (x, t = 0.0, period = None, out = None))]
    fn update<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        period: Option<f64>,
        out: Option<Bound<'py, PyArray1<f64>>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let time = seconds("t", t)?;
        let period = period.map(|p| seconds("period", p)).transpose()?;
        let u = self.call(WhenPoisoned::Refuse, |inner| {
            if inner.controller.state() != mpc_controller::LifecycleState::Active {
                return Err(MpcError::new_err(format!(
                    "`update` is not allowed while the controller is {}; it requires the controller to be active",
                    inner.controller.state()
                )));
            }
            copy_vector_into(x, "x", &mut inner.x)?;
            // Before the cycle: a bad `out` refused after it would lose a command applied to
            // nothing while the controller moved on.
            if let Some(out) = &out {
                check_out(out, inner.u.len())?;
            }
            let period = period
                .or_else(|| inner.controller.expected_period())
                .unwrap_or_default();
            let Inner { controller, x, u, model_errors, .. } = inner;
            let result = py.detach(|| {
                let io = LoanedInterfaces { state: x, command: u };
                controller.try_update(time, period, io).map(|_| ())
            });
            let command = write_command(py, u, out)?;
            // A Python model's exception: the cycle fell back (its command is written); the
            // caller sees the exception itself.
            let raised = model_errors.lock().unwrap_or_else(|p| p.into_inner()).take();
            if let Some(e) = raised {
                return Err(e);
            }
            match result {
                Ok(()) => Ok(command),
                Err(UpdateError::WrongState { .. } | UpdateError::InterfaceLength { .. }) => {
                    Err(MpcError::new_err(result.unwrap_err().to_string()))
                }
                Err(e) => {
                    let err = PyUpdateError::new_err(e.to_string());
                    err.value(py).setattr("command", &command)?;
                    Err(err)
                }
            }
        })?;
        Ok(u)
    }

    /// Publishes a reference, in force from the next `update()`: a setpoint (nr values: nx, or
    /// the output dimension with `C_data`), or an N-step preview `r_1 … r_N` as an (N, nr)
    /// array or its N·nr values row-major. Raises `ValueError` for another shape or a
    /// non-finite value (the last good reference stays in force), `MpcError` when not
    /// configured.
    fn set_reference(&self, r: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = match crate::convert::matrix(r, "r", None, None) {
            Ok(m) => m.transpose().as_slice().to_vec(),
            Err(_) => vector(r, "r", None)?,
        };
        self.call(WhenPoisoned::Refuse, |inner| {
            inner.reference.write(&values).map_err(reference_error)
        })
    }

    /// Hands a joint trajectory to the controller (a `FollowJointTrajectory` goal, with
    /// joint_trajectory_controller's rules): `joint_names` (the `joints` parameter's names, any
    /// order; a subset with `allow_partial_joints_goal`), `times` (P,) the points'
    /// `time_from_start` in seconds, strictly increasing, `positions` (P, J) one row per point
    /// and one column per name, `velocities` and `accelerations` (P, J) or None, the last point
    /// at rest. `start_time` (s, on the clock of `update`'s `t`; 0 = the next `update()`),
    /// `path_tolerance` / `goal_tolerance` (`{joint: position}` or `{joint: (position,
    /// velocity[, acceleration])}`, 0 or -1 = none) and `goal_time` (s; 0 = wait
    /// indefinitely) as the action's goal carries them. It replaces what is in force from its
    /// start time; the MPC sees it over its whole horizon from the next `update()`.
    ///
    /// Returns its id (named by `trajectory_feedback()`). Raises `TrajectoryError` (with
    /// `.code`, `.code_name`, `.field`, `.point`, `.joint`) when refused — nothing changes —,
    /// `TypeError` for a dtype other than float64, `MpcError` when not configured. Not real
    /// time: validates and copies into the controller's preallocated storage on this thread.
    #[pyo3(signature = (joint_names, times, positions, velocities = None, accelerations = None, *, start_time = 0.0, path_tolerance = None, goal_tolerance = None, goal_time = 0.0))]
    #[allow(clippy::too_many_arguments)] // the action goal's fields, by keyword
    fn set_trajectory(
        &self,
        py: Python<'_>,
        joint_names: Vec<String>,
        times: &Bound<'_, PyAny>,
        positions: &Bound<'_, PyAny>,
        velocities: Option<&Bound<'_, PyAny>>,
        accelerations: Option<&Bound<'_, PyAny>>,
        start_time: f64,
        path_tolerance: Option<&Bound<'_, PyDict>>,
        goal_tolerance: Option<&Bound<'_, PyDict>>,
        goal_time: f64,
    ) -> PyResult<u64> {
        let args = trajectory::TrajectoryArgs {
            joint_names,
            times,
            positions,
            velocities,
            accelerations,
            start_time,
            path_tolerance,
            goal_tolerance,
            goal_time,
        };
        let goal = trajectory::build(py, &args)?;
        let tolerances = trajectory::tolerances(py, &args)?;
        self.call(WhenPoisoned::Refuse, |inner| {
            inner
                .trajectory
                .set_trajectory_with_tolerances(&goal, &tolerances)
                .map(|id| id.0)
                .map_err(|e| trajectory::trajectory_error(py, e, &goal.joint_names))
        })
    }

    /// Cancels the trajectory in force (and a waiting one): from the next `update()` the
    /// controller holds the positions it measures then, at rest; the trajectory's outcome
    /// becomes `"cancelled"`. Raises `MpcError` when not configured, `TrajectoryError` when
    /// this configuration takes no trajectories.
    fn cancel_trajectory(&self, py: Python<'_>) -> PyResult<()> {
        self.call(WhenPoisoned::Refuse, |inner| {
            inner
                .trajectory
                .cancel()
                .map_err(|e| trajectory::trajectory_error(py, e, &[]))
        })
    }

    /// The latest trajectory feedback of the control cycle, None when not configured or
    /// trajectories are unavailable: a dict with `time` (the cycle's `t`), `joints` (the
    /// order of every array), `active` / `queued` (trajectory ids or None), `holding`,
    /// `time_from_start`, `last_outcome` (None, or a dict `id`, `outcome` — `"succeeded"`,
    /// `"path_tolerance_violated"`, `"goal_tolerance_violated"`, `"replaced"`, `"cancelled"`
    /// —, `code` and `code_name` the `FollowJointTrajectory` result, `joint` the joint at
    /// fault or None), and the arrays `desired_positions`, `desired_velocities`,
    /// `desired_accelerations`, `actual_positions`, `actual_velocities`, `error_positions`,
    /// `error_velocities` (desired minus actual).
    fn trajectory_feedback<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.call(WhenPoisoned::Refuse, |inner| {
            let joints = inner.trajectory.joints().unwrap_or_default();
            inner
                .trajectory
                .with_feedback(|f| trajectory::feedback_dict(py, f, &joints))
                .transpose()
        })
    }

    /// The reference in force (a setpoint, or N·nr preview values), None before configure.
    fn reference<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.lock()
            .controller
            .reference()
            .map(|r| vector_out(py, r))
    }

    // ------------------------------------------------------------------ inspection

    /// The last cycle's diagnostics by name (`solve_time_us`, `iterations`, `solved`,
    /// `state[i]`, `reference[i]`, `tracking_error[i]`, `control[i]`, `objective`, `hold`, …:
    /// the fields of the bag's diagnostics array, docs/diagnostics.md), as floats. None
    /// before configure.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let inner = self.lock();
        let Some(d) = inner.controller.diagnostics() else {
            return Ok(None);
        };
        let layout = d.layout();
        let out = PyDict::new(py);
        for (i, v) in d.as_slice().iter().enumerate() {
            let name = layout.field_name(i).unwrap_or_else(|| format!("[{i}]"));
            out.set_item(name, *v)?;
        }
        Ok(Some(out))
    }

    /// The last cycle's diagnostics as the raw array (the bag's message data), None before
    /// configure. `diagnostics_fields()` names its entries.
    fn diagnostics_array<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.lock()
            .controller
            .diagnostics()
            .map(|d| vector_out(py, d.as_slice()))
    }

    /// The names of the diagnostics array's entries, in order (empty before configure).
    fn diagnostics_fields(&self) -> Vec<String> {
        let inner = self.lock();
        let Some(d) = inner.controller.diagnostics() else {
            return Vec::new();
        };
        let layout = d.layout();
        (0..d.as_slice().len())
            .map(|i| layout.field_name(i).unwrap_or_default())
            .collect()
    }

    /// The last solve's plan: `u` (N, nu), `x` (N, nx) the predicted states `x_1 … x_N`,
    /// `slacks` (the soft rows' slacks, flat). None before configure.
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let inner = self.lock();
        let Some(s) = inner.controller.solver() else {
            return Ok(None);
        };
        let dims = s.dims();
        let d = PyDict::new(py);
        d.set_item("u", rows_out(py, s.inputs(), dims.horizon, dims.nu))?;
        d.set_item(
            "x",
            rows_out(py, s.predicted_states(), dims.horizon, dims.nx),
        )?;
        d.set_item("slacks", vector_out(py, s.slacks()))?;
        Ok(Some(d))
    }

    /// Counters since activation: `cycles`, `optimal`, `approximate`, `fallbacks`,
    /// `deadline_misses`, `faults`, `references_received`, `retunes_applied`,
    /// `retune_errors`.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.lock().controller.stats();
        let d = PyDict::new(py);
        d.set_item("cycles", s.cycles)?;
        d.set_item("optimal", s.optimal)?;
        d.set_item("approximate", s.approximate)?;
        d.set_item("fallbacks", s.fallbacks)?;
        d.set_item("deadline_misses", s.deadline_misses)?;
        d.set_item("faults", s.faults)?;
        d.set_item("references_received", s.references_received)?;
        d.set_item("retunes_applied", s.retunes_applied)?;
        d.set_item("retune_errors", s.retune_errors)?;
        Ok(d)
    }

    /// The state interfaces read, in order (`<joint>/position`, `<joint>/velocity`, …).
    #[getter]
    fn state_interfaces(&self) -> Vec<String> {
        self.lock().controller.state_interface_configuration().names
    }

    /// The command interfaces written, in order (`<joint>/effort`, …).
    #[getter]
    fn command_interfaces(&self) -> Vec<String> {
        self.lock()
            .controller
            .command_interface_configuration()
            .names
    }

    /// `(nx, nu, N)` of the configured problem, None before configure.
    #[getter]
    fn dims(&self) -> Option<(usize, usize, usize)> {
        let inner = self.lock();
        inner
            .controller
            .config()
            .map(|c| (c.nx(), c.nu(), c.spec.horizon))
    }

    /// The solver in use (its registered name), None before configure.
    #[getter]
    fn solver(&self) -> Option<String> {
        self.lock()
            .controller
            .solver()
            .map(|s| s.backend().to_string())
    }

    fn __repr__(&self) -> String {
        let inner = self.lock();
        format!(
            "rust_mpc.Controller(state={:?}, solver={:?}, poisoned={})",
            inner.controller.state().name(),
            inner.controller.solver().map(|s| s.backend()),
            inner.poisoned
        )
    }

    /// Test-only (cargo feature `fault-injection`): the next call into the controller panics
    /// inside Rust, to show that the panic becomes `PanicError` and poisons the controller.
    #[cfg(feature = "fault-injection")]
    fn _debug_inject_panic(&self) {
        self.lock().panic_next = true;
    }
}

/// The command as a numpy array: written into `out` when given (shape (nu,)), else new.
/// Refuses an `out` that is not a writable float64 array of `nu` values (`ValueError` naming
/// `out` and the shape). No allocation.
fn check_out(out: &Bound<'_, PyArray1<f64>>, nu: usize) -> PyResult<()> {
    let w = out
        .try_readwrite()
        .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
    let len = w.as_array().len();
    if len != nu {
        return Err(PyValueError::new_err(format!(
            "out: expected shape ({nu},), got ({len},)"
        )));
    }
    Ok(())
}

fn write_command<'py>(
    py: Python<'py>,
    u: &[f64],
    out: Option<Bound<'py, PyArray1<f64>>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let Some(out) = out else {
        return Ok(vector_out(py, u));
    };
    {
        let mut w = out
            .try_readwrite()
            .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
        let mut view = w.as_array_mut();
        if view.len() != u.len() {
            return Err(PyValueError::new_err(format!(
                "out: expected shape ({},), got ({},)",
                u.len(),
                view.len()
            )));
        }
        view.iter_mut().zip(u).for_each(|(o, v)| *o = *v);
    }
    Ok(out)
}

fn require_unconfigured(c: &MpcController, call: &str) -> PyResult<()> {
    match c.state() {
        mpc_controller::LifecycleState::Unconfigured => Ok(()),
        s => Err(MpcError::new_err(format!(
            "`{call}` is not allowed while the controller is {s}; it requires the controller to be unconfigured"
        ))),
    }
}

fn require_configured(c: &MpcController, call: &str) -> PyResult<()> {
    match c.state() {
        mpc_controller::LifecycleState::Inactive => Ok(()),
        s => Err(MpcError::new_err(format!(
            "`{call}` is not allowed while the controller is {s}; it requires the controller to be inactive"
        ))),
    }
}

/// The names of the solvers compiled in, in the order an empty `solver` parameter picks
/// from (the first is the default).
#[pyfunction]
pub fn solvers() -> Vec<String> {
    mpc_controller::BackendRegistry::builtin()
        .names()
        .into_iter()
        .map(str::to_string)
        .collect()
}

/// The configured task's writer, or `MpcError` naming the call.
fn live_task<'a>(inner: &'a mut Inner, call: &str) -> PyResult<&'a mut PoseTask> {
    if !matches!(
        inner.controller.state(),
        mpc_controller::LifecycleState::Inactive | mpc_controller::LifecycleState::Active
    ) {
        return Err(MpcError::new_err(format!(
            "`{call}` is not allowed while the controller is {}; it requires the controller to be configured",
            inner.controller.state()
        )));
    }
    inner
        .task
        .as_mut()
        .and_then(ControllerTask::live)
        .ok_or_else(|| MpcError::new_err(format!("`{call}`: no task (set_task before configure)")))
}

/// Publishes poses already checked for the live task's horizon (`MpcError` otherwise).
fn publish(live: &mut PoseTask, poses: &[mpc_task::PoseReference]) -> PyResult<()> {
    live.publish(poses)
        .map_err(|e| MpcError::new_err(format!("the task's path: {e}")))
}
