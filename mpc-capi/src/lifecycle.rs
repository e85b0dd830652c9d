//! Creation, destruction, the lifecycle transitions, and the model and backend choice.

use crate::handle::{
    c_str, doubles, guarded, opt_c_str, report, require_unconfigured, with_handle, MpcHandle,
    WhenPoisoned,
};
use crate::status::{Failure, MpcStatus};
use model_urdf::UrdfModelSource;
use mpc_config::params::ParamValue;
use mpc_controller::{LifecycleState, MpcController};
use std::ffi::c_char;

/// The controller's lifecycle state, as ros2_control's primary states.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcLifecycleState {
    /// Created, not initialised (not reachable through the C ABI: `mpc_create` initialises).
    Uninitialized = 0,
    /// Parameters declared and settable; nothing allocated.
    Unconfigured = 1,
    /// Configured: model, solver and buffers allocated.
    Inactive = 2,
    /// Controlling.
    Active = 3,
    /// Shut down.
    Finalized = 4,
}

impl From<LifecycleState> for MpcLifecycleState {
    fn from(s: LifecycleState) -> Self {
        match s {
            LifecycleState::Uninitialized => Self::Uninitialized,
            LifecycleState::Unconfigured => Self::Unconfigured,
            LifecycleState::Inactive => Self::Inactive,
            LifecycleState::Active => Self::Active,
            LifecycleState::Finalized => Self::Finalized,
        }
    }
}

/// Creates a controller, runs `on_init` (every parameter declared with its default) and loads
/// the parameters from `params_yaml` — flat, or ros2_control's
/// `<controller_name>: ros__parameters: {…}` (`controller_name` picks one; null takes the only
/// one). Returns the unconfigured handle, or null with the message in `err`: a null or
/// non-UTF-8 argument (naming it), YAML that does not parse, a missing or ambiguous controller
/// section, an unknown parameter or a value of the wrong type (naming it), or a caught panic.
/// Values are checked against each other only at `mpc_on_configure`. Allocates: not
/// real-time.
///
/// # Safety
/// `params_yaml` is a NUL-terminated string; `controller_name` is null or one; `err` is null
/// or valid for `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_create(
    params_yaml: *const c_char,
    controller_name: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> *mut MpcHandle {
    let made = guarded(|| {
        // SAFETY: forwarded caller contract.
        let yaml = unsafe { c_str(params_yaml, "params_yaml") }?;
        let name = unsafe { opt_c_str(controller_name, "controller_name") }?;
        let mut c = MpcController::new();
        c.on_init()?;
        c.load_parameters_yaml(yaml, name)?;
        Ok(Box::new(MpcHandle::new(c)))
    });
    match made {
        Ok(h) => Box::into_raw(h),
        Err(f) => {
            report(err, err_len, f);
            std::ptr::null_mut()
        }
    }
}

/// Frees a controller made by `mpc_create` (null is ignored). Runs `on_shutdown` first when
/// the controller is not finalized, so nothing keeps running. A panic inside is caught and
/// dropped (there is no status to report it with). Deallocates: not real-time.
///
/// # Safety
/// `handle` is null or from `mpc_create`, not used again afterwards.
#[no_mangle]
pub unsafe extern "C" fn mpc_destroy(handle: *mut MpcHandle) {
    if handle.is_null() {
        return;
    }
    // SAFETY: from Box::into_raw in mpc_create, by contract not used again.
    let mut h = unsafe { Box::from_raw(handle) };
    let _ = mpc_controller::panic_boundary::catch_panic(move || {
        if h.controller.state() != LifecycleState::Finalized {
            let _ = h.controller.on_shutdown();
        }
        drop(h);
    });
}

/// The lifecycle state (`Finalized` for a null handle). No lock, no allocation.
///
/// # Safety
/// `handle` is null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_state(handle: *const MpcHandle) -> MpcLifecycleState {
    // SAFETY: by contract.
    match unsafe { handle.as_ref() } {
        Some(h) => h.controller.state().into(),
        None => MpcLifecycleState::Finalized,
    }
}

/// Whether a panic has poisoned the handle (see `MPC_STATUS_POISONED`); false for a null
/// handle. No lock, no allocation.
///
/// # Safety
/// `handle` is null or live.
#[no_mangle]
pub unsafe extern "C" fn mpc_is_poisoned(handle: *const MpcHandle) -> bool {
    // SAFETY: by contract.
    unsafe { handle.as_ref() }.is_some_and(|h| h.poisoned)
}

/// Selects the solver by name (the `solver` parameter: `riccati`, `activeset`, `clarabel`,
/// `osqp` — those compiled in). The name is checked at configure: `MPC_STATUS_CONFIG` naming
/// `solver` for one not registered (listing those that are), `MPC_STATUS_SOLVER` for a
/// built-in not compiled in. Refused here: `MPC_STATUS_INVALID_ARGUMENT` for a null
/// or non-UTF-8 `name`, `MPC_STATUS_REFUSED` while configured (it needs reconfigure),
/// `MPC_STATUS_WRONG_STATE` after shutdown, `MPC_STATUS_POISONED`. Takes the parameter lock;
/// allocates.
///
/// # Safety
/// `handle` live; `name` NUL-terminated; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_set_backend(
    handle: *mut MpcHandle,
    name: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Refuse, |h| {
            let name = c_str(name, "name")?;
            Ok(h.controller
                .set_parameter("solver", ParamValue::String(name.to_string()))?)
        })
    }
}

/// Takes the prediction model from a URDF (e.g. `robot_description`): at configure it is
/// linearised at rest at the joint positions `q0` (`q0_len` values, one per joint; null and 0
/// mean all zero) and discretised at `dt`; `A_data`/`B_data` must then be empty. With the
/// parameter `prediction_model: at_state | along_plan` the controller also gets the URDF's
/// linearizer and re-linearises every cycle (about the measured state, or each stage along the
/// last plan, prepared after the command is written — the `preparation_time_us` diagnostic);
/// the model at `q0` is then the first cycle's and the one a `dare` terminal weight is computed
/// for. A null `urdf` removes a model given earlier. Only while unconfigured
/// (`MPC_STATUS_WRONG_STATE` otherwise); `MPC_STATUS_INVALID_ARGUMENT` for a `urdf` that is
/// not UTF-8 or a null `q0` with `q0_len > 0`. The URDF is only copied here (allocates): it is
/// parsed at configure, which refuses it with `MPC_STATUS_CONFIG` naming `robot_description`,
/// `joints`, `linearize_at` (a `q0` of the wrong length) or `dt`, and a model in
/// `A_data`/`B_data` beside it naming `A_data`.
///
/// # Safety
/// `handle` live; `urdf` null or NUL-terminated; `q0` null or `q0_len` values; `err` null or
/// `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_set_model_urdf(
    handle: *mut MpcHandle,
    urdf: *const c_char,
    q0: *const f64,
    q0_len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Refuse, |h| {
            require_unconfigured(h, "mpc_set_model_urdf: only while unconfigured")?;
            let urdf = opt_c_str(urdf, "urdf")?;
            let q0 = doubles(q0, q0_len, "q0 is null")?;
            h.urdf = urdf.map(|u| UrdfModelSource {
                urdf: u.to_string(),
                linearize_at: q0.to_vec(),
            });
            Ok(())
        })
    }
}

/// `on_configure`: validates the parameters, builds the model (from the URDF when one was
/// given), the task's provider (`mpc_set_task`) and the solver, allocates every buffer. On
/// error the controller stays unconfigured: `MPC_STATUS_WRONG_STATE` when not unconfigured,
/// `MPC_STATUS_CONFIG` naming the parameter (an invalid value, a model that does not fit, the
/// URDF or the task refused, a solver name not registered), `MPC_STATUS_SOLVER` when the
/// backend cannot be built or is not compiled in, `MPC_STATUS_REFUSED` for a task frame the URDF no longer has,
/// `MPC_STATUS_POISONED`. Costs the URDF's parse and linearisation, the task's terms and the
/// solver's set-up; takes the parameter and task locks; allocates: not real-time.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_configure(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { with_handle(handle, err, err_len, WhenPoisoned::Refuse, configure) }
}

fn configure(h: &mut MpcHandle) -> Result<(), Failure> {
    // The handle's URDF is the one source of a model in code: what an earlier configure gave
    // the controller goes, so a URDF removed (or a prediction model set back to `fixed`) does
    // not leave its model or linearizer behind.
    h.controller.clear_model()?;
    h.controller.clear_linearizer()?;
    if let Some(source) = &h.urdf {
        give_urdf_model(&mut h.controller, source)?;
    }
    if let Some(task) = crate::handle::lock_task(&h.task).as_mut() {
        crate::task::give_task(&mut h.controller, task, h.urdf.as_ref())?;
    }
    Ok(h.controller.on_configure()?)
}

/// Gives the controller (unconfigured) the prediction model of `source` (mpc-robot's rule:
/// the fixed linearisation at the `dt` parameter, and for a time-varying `prediction_model`
/// the URDF's linearizer). Refusals are `MPC_STATUS_CONFIG`, naming the field.
fn give_urdf_model(c: &mut MpcController, source: &UrdfModelSource) -> Result<(), Failure> {
    mpc_robot::give_urdf_model(c, source)
        .map_err(|e| crate::task::setup_failure("mpc_on_configure", e))
}

/// `on_activate`: the measured state (`state_len` values, the state interfaces' order) becomes
/// the reference to hold (with a task, its frame's pose too); `command` (`command_len` values,
/// or null for "all zero") is the command the hardware has now, `u₋₁`. A reference or
/// trajectory written while inactive is discarded. Refused, staying inactive:
/// `MPC_STATUS_WRONG_STATE` when not inactive; `MPC_STATUS_INVALID_ARGUMENT` for a null
/// `state` or a length other than nx / nu (the message names the argument) and, with a task,
/// a state whose positions are not finite; `MPC_STATUS_REFUSED` for another non-finite value
/// or a command outside the input limits; `MPC_STATUS_CONFIG` for a state outside a hard
/// state bound (naming `state_lower[i]`); `MPC_STATUS_POISONED`. Takes the task lock (which a
/// task writer holds only while it checks a pose); with a task it allocates the pose held,
/// without one it allocates nothing when the solver's solve allocates nothing. With
/// `prediction_model: along_plan` it also linearises along a first plan and solves once.
///
/// # Safety
/// `handle` live; `state` `state_len` values; `command` null or `command_len` values; `err`
/// null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_activate(
    handle: *mut MpcHandle,
    state: *const f64,
    state_len: usize,
    command: *const f64,
    command_len: usize,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Refuse, |h| {
            let x = doubles(state, state_len, "state is null")?;
            let u = if command.is_null() {
                None
            } else {
                Some(doubles(command, command_len, "command is null")?)
            };
            // The task's pose at x first (only from inactive): mpc-robot's rule.
            let mut task = crate::handle::lock_task(&h.task);
            mpc_robot::activate_with_task(&mut h.controller, task.as_mut(), x, u).map_err(|e| {
                match e {
                    mpc_robot::SetupError::Controller(e) => Failure::from(e),
                    e => Failure::text(
                        MpcStatus::InvalidArgument,
                        format!("state (the task frame's pose): {e}"),
                    ),
                }
            })
        })
    }
}

/// Runs a transition; `clears` ends a poisoned state when it succeeds.
///
/// # Safety
/// As the exported transitions.
unsafe fn transition(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
    clears: bool,
    call: fn(&mut MpcController) -> Result<(), mpc_controller::ControllerError>,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Allow, |h| {
            call(&mut h.controller)?;
            if clears {
                h.poisoned = false;
            }
            Ok(())
        })
    }
}

/// `on_deactivate`: stops controlling; nothing is written (the hardware keeps the last
/// command). `MPC_STATUS_WRONG_STATE` unless active; accepted on a poisoned handle (it stays
/// poisoned). No lock, no allocation.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_deactivate(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { transition(handle, err, err_len, false, MpcController::on_deactivate) }
}

/// `on_cleanup` (from inactive; `MPC_STATUS_WRONG_STATE` otherwise): frees the solver and
/// buffers, keeps the parameters, the URDF and the task, and clears a poisoned handle.
/// Deallocates and takes the controller's locks: not real-time.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_cleanup(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { transition(handle, err, err_len, true, MpcController::on_cleanup) }
}

/// `on_error`: back to unconfigured from unconfigured, inactive or active
/// (`MPC_STATUS_WRONG_STATE` otherwise), freeing what cleanup frees; clears a poisoned handle.
/// Not real-time, as cleanup.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_error(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { transition(handle, err, err_len, true, MpcController::on_error) }
}

/// `on_shutdown`: finalizes from unconfigured, inactive or active (`MPC_STATUS_WRONG_STATE`
/// otherwise), freeing what cleanup frees; every later transition and parameter change is
/// refused (`MPC_STATUS_WRONG_STATE`); free the handle with `mpc_destroy`. Not real-time.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_on_shutdown(
    handle: *mut MpcHandle,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe { transition(handle, err, err_len, false, MpcController::on_shutdown) }
}

/// Test-only (cargo feature `fault-injection`): the next call on this handle that goes
/// through the boundary panics inside the library, to show that the panic is caught.
///
/// # Safety
/// `handle` null or live.
#[cfg(feature = "fault-injection")]
#[no_mangle]
pub unsafe extern "C" fn mpc_debug_inject_panic(handle: *mut MpcHandle) {
    // SAFETY: by contract.
    if let Some(h) = unsafe { handle.as_mut() } {
        h.panic_next = true;
    }
}

/// Sets the control period `T` in seconds (controller_manager's `1 / update_rate`): the
/// deadline of every cycle and the time between two applied commands (see
/// `MpcController::set_expected_period`). Default `dt`. Refused: `MPC_STATUS_INVALID_ARGUMENT`
/// for a negative or non-finite `period_s`, `MPC_STATUS_CONFIG` for 0 (naming
/// `expected_period`), `MPC_STATUS_WRONG_STATE` while active or finalized,
/// `MPC_STATUS_POISONED`. While inactive a period that changes the prediction grid's first
/// interval rebuilds the solver and the estimator on this thread (allocates, as configure;
/// on error the previous period and solver stay): not real-time.
///
/// # Safety
/// `handle` live; `err` null or `err_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn mpc_set_expected_period(
    handle: *mut MpcHandle,
    period_s: f64,
    err: *mut c_char,
    err_len: usize,
) -> MpcStatus {
    // SAFETY: forwarded contract.
    unsafe {
        with_handle(handle, err, err_len, WhenPoisoned::Refuse, |h| {
            let period = std::time::Duration::try_from_secs_f64(period_s).map_err(|_| {
                Failure::text(
                    MpcStatus::InvalidArgument,
                    format!("expected_period: {period_s} s is not a positive finite duration"),
                )
            })?;
            Ok(h.controller.set_expected_period(period)?)
        })
    }
}
