//! Parameters: reading them (for ROS 2 parameter services) and changing them, including live
//! retuning of `Q_diag`, `R_diag`, `S_diag` and the estimator's noise covariances while
//! configured.
//!
//! # Who may change what, when
//!
//! | state | parameter with reload `Live` (Q/R/S, the estimator's noise covariances) | any other parameter |
//! |---|---|---|
//! | uninitialized, finalized | refused (not declared) | refused |
//! | unconfigured | stored; read at `on_configure` | stored; read at `on_configure` |
//! | inactive, active | validated, prepared, applied at the next `update()` (weights also at `on_activate`) | refused: needs reconfigure |
//!
//! # A live retune
//!
//! On the caller's (non-real-time) thread, [`ParameterHandle::set`]:
//! 1. builds the new [`Weights`] (the one changed diagonal, the others as in force) and
//!    validates them ([`Weights::validate`]): a refused value changes nothing;
//! 2. runs the solver's [`WeightTuner`] (Hessian rebuild, DARE terminal weight, …) writing
//!    straight into the back slot of a triple buffer of preallocated [`WeightUpdate`]s;
//! 3. publishes the slot (wait-free) and records the new value.
//!
//! The next `update()` sees the new slot and calls [`MpcSolver::apply_weights`] — a copy, no
//! allocation — before it solves. Several retunes between two cycles: the latest wins (each
//! slot holds the complete weight set, so nothing is lost).
//!
//! The estimator's noise covariances (`estimator_process_noise`, `…_disturbance_noise`,
//! `…_measurement_noise`) are retuned the same way: checked, the Kalman gain redesigned on
//! the caller's thread, published to the next `update()`, which copies it in. With
//! `estimator: none` a new value is only stored, for the next configure.
//!
//! [`MpcSolver::apply_weights`]: mpc_traits::mpc::MpcSolver::apply_weights

use crate::estimator::retune::GainSession;
use crate::lifecycle::LifecycleState;
use crate::retune_slot::{retune_slot, RetuneReader, RetuneWriter};
use crate::shared::lock;
use mpc_config::config::parameter_error;
use mpc_config::estimator::NoiseCovariances;
use mpc_config::params::{descriptor, ParamDescriptor, ParamValue, Parameters, Reload, PARAMETERS};
use mpc_traits::mpc::{WeightTuner, WeightUpdate, Weights};
use mpc_traits::ConfigError;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use thiserror::Error;

/// Why a parameter change was refused. Nothing was changed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParameterError {
    /// Parameters are not declared in this state (before `on_init`, after `on_shutdown`).
    #[error("parameter `{name}`: parameters are not declared while the controller is {state} (call on_init first)")]
    NotDeclared {
        /// Parameter name.
        name: String,
        /// Current state.
        state: LifecycleState,
    },
    /// Not a declared parameter.
    #[error("parameter `{0}`: unknown parameter (see the parameter reference)")]
    Unknown(String),
    /// The parameter cannot change while configured.
    #[error("parameter `{name}` cannot change while the controller is {state}: it needs reconfigure ({steps}); only Q_diag, R_diag, S_diag and the estimator_*_noise covariances change live")]
    NeedsReconfigure {
        /// Parameter name.
        name: String,
        /// Current state.
        state: LifecycleState,
        /// The transitions to go through.
        steps: &'static str,
    },
    /// The value is invalid (wrong type, length, negative weight, …).
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

/// One declared parameter with its current value, as a ROS 2 `ListParameters` /
/// `DescribeParameters` answer needs.
#[derive(Debug, Clone)]
pub struct ParameterInfo {
    /// Name, type, default, description, reload kind.
    pub descriptor: &'static ParamDescriptor,
    /// Current value (`None` for a required parameter not set yet).
    pub value: Option<ParamValue>,
    /// True when a `set` would be refused in the current state (ROS 2 `read_only` hint).
    pub read_only_now: bool,
}

/// The non-real-time end of a configured controller's retuning.
pub(crate) struct TuneSession {
    tuner: Box<dyn WeightTuner>,
    weights: Weights,
    nx: usize,
    nu: usize,
    /// The tuner's update for the weights in force.
    update: RetuneWriter<WeightUpdate>,
}

/// The controller's lifecycle state, mirrored for the handles. An atomic, so that
/// `on_activate` / `on_deactivate` (which a node may call from its real-time thread) never
/// wait for a retune in progress.
#[derive(Debug, Clone)]
pub(crate) struct StateMirror(Arc<AtomicU8>);

impl StateMirror {
    pub(crate) fn get(&self) -> LifecycleState {
        LifecycleState::from_u8(self.0.load(Ordering::Acquire))
    }
    pub(crate) fn set(&self, s: LifecycleState) {
        self.0.store(s.to_u8(), Ordering::Release);
    }
}

/// Everything behind a [`ParameterHandle`], shared with the controller's lifecycle calls.
pub(crate) struct ParamShared {
    pub(crate) state: StateMirror,
    pub(crate) params: Parameters,
    pub(crate) session: Option<TuneSession>,
    /// The Kalman filter's retune channel (`estimator: kalman`, configured).
    pub(crate) estimator: Option<GainSession>,
}

pub(crate) type ParamSharedRef = Arc<Mutex<ParamShared>>;

pub(crate) fn new_shared() -> (ParamSharedRef, StateMirror) {
    let state = StateMirror(Arc::new(AtomicU8::new(
        LifecycleState::Uninitialized.to_u8(),
    )));
    let shared = Arc::new(Mutex::new(ParamShared {
        state: state.clone(),
        params: Parameters::default(),
        session: None,
        estimator: None,
    }));
    (shared, state)
}

/// Builds the retune channel for a freshly configured solver: the session (installed in the
/// shared state) and the real-time end.
impl TuneSession {
    /// The weights of the latest accepted retune (the configured ones before any).
    pub(crate) fn weights(&self) -> &Weights {
        &self.weights
    }
}

pub(crate) fn channel(
    tuner: Box<dyn WeightTuner>,
    weights: Weights,
) -> (TuneSession, RetuneReader<WeightUpdate>) {
    let (update, reader) = retune_slot(tuner.new_update());
    let (nx, nu) = (weights.q.len(), weights.r.len());
    (
        TuneSession {
            tuner,
            weights,
            nx,
            nu,
            update,
        },
        reader,
    )
}

fn steps_for(state: LifecycleState) -> &'static str {
    match state {
        LifecycleState::Active => "deactivate → cleanup → set → configure → activate",
        _ => "cleanup → set → configure",
    }
}

impl ParamShared {
    pub(crate) fn set(&mut self, name: &str, value: ParamValue) -> Result<(), ParameterError> {
        let state = self.state.get();
        if matches!(
            state,
            LifecycleState::Uninitialized | LifecycleState::Finalized
        ) {
            return Err(ParameterError::NotDeclared {
                name: name.to_string(),
                state,
            });
        }
        let d = descriptor(name).ok_or_else(|| ParameterError::Unknown(name.to_string()))?;
        let value = value.coerce(name, d.ty)?;
        let Some(session) = self.session.as_mut() else {
            // Unconfigured: stored, validated as a whole at on_configure.
            self.params.set(name, value)?;
            return Ok(());
        };
        if d.reload != Reload::Live {
            return Err(ParameterError::NeedsReconfigure {
                name: name.to_string(),
                state,
                steps: steps_for(state),
            });
        }
        let ParamValue::DoubleArray(v) = &value else {
            return Err(ConfigError::new(name, "expected a list of numbers").into());
        };
        if NoiseCovariances::PARAMETERS.contains(&name) {
            // Without a filter (estimator: none) the value is only stored, for the next
            // configure.
            if let Some(est) = self.estimator.as_mut() {
                est.retune(name, v)?;
            }
            self.params.set(name, value)?;
            return Ok(());
        }
        let mut w = session.weights.clone();
        match name {
            "Q_diag" => w.q = v.clone(),
            "R_diag" => w.r = v.clone(),
            // S_diag: empty means zeros, as in the configuration.
            "S_diag" if v.is_empty() => w.s = vec![0.0; session.nu],
            "S_diag" => w.s = v.clone(),
            _ => {
                return Err(ConfigError::new(name, "is live but not a weight (internal)").into());
            }
        }
        // The weights' and the tuner's errors name the spec's fields: say the parameter's.
        w.validate(session.nx, session.nu)
            .map_err(parameter_error)?;
        let tuner = &mut session.tuner;
        session
            .update
            .publish_with(|update| tuner.prepare(&w, update))
            .map_err(parameter_error)?;
        session.weights = w;
        self.params.set(name, value)?;
        Ok(())
    }
}

/// The non-real-time handle for reading and changing parameters (a ROS 2 node's parameter
/// services, a tuning GUI). Cheap to clone; valid for the controller's whole life.
#[derive(Clone)]
pub struct ParameterHandle {
    shared: ParamSharedRef,
    state: StateMirror,
}

impl std::fmt::Debug for ParameterHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParameterHandle")
            .field("state", &self.state())
            .finish()
    }
}

impl ParameterHandle {
    pub(crate) fn new(shared: ParamSharedRef, state: StateMirror) -> Self {
        Self { shared, state }
    }

    /// Sets a parameter (see the [module docs](self) for what is allowed when). While active,
    /// a weight change takes effect at the next `update()`. On `Err` nothing changed; the
    /// message names the parameter and says what to do (the cases of [`ParameterError`]).
    ///
    /// Not real-time: takes the parameter lock (which a configure in progress holds) and, for
    /// a live retune, runs the solver's tuner (Hessian rebuild, DARE) or the Kalman design on
    /// this thread, at their cost; allocates. Never waits for `update()`.
    pub fn set(&self, name: &str, value: ParamValue) -> Result<(), String> {
        self.try_set(name, value).map_err(|e| e.to_string())
    }

    /// [`set`](Self::set) with a typed error; the same rules and costs.
    pub fn try_set(&self, name: &str, value: ParamValue) -> Result<(), ParameterError> {
        lock(&self.shared).set(name, value)
    }

    /// The current value of a parameter (`None` before `on_init`, for an unknown name or a
    /// required one not set). Takes the parameter lock; allocates the copy.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        lock(&self.shared).params.get(name).cloned()
    }

    /// A snapshot of all values (empty before `on_init`). Takes the parameter lock; allocates
    /// the copy.
    pub fn values(&self) -> Parameters {
        lock(&self.shared).params.clone()
    }

    /// Every declared parameter, in [`PARAMETERS`] order, with its value and whether it is
    /// read-only in the current state. Empty before `on_init` and after `on_shutdown`. Takes
    /// the parameter lock; allocates, `O(parameters)`.
    pub fn list(&self) -> Vec<ParameterInfo> {
        let g = lock(&self.shared);
        if matches!(
            g.state.get(),
            LifecycleState::Uninitialized | LifecycleState::Finalized
        ) {
            return Vec::new();
        }
        let configured = g.session.is_some();
        PARAMETERS
            .iter()
            .map(|d| ParameterInfo {
                descriptor: d,
                value: g.params.get(d.name).cloned(),
                read_only_now: configured && d.reload != Reload::Live,
            })
            .collect()
    }

    /// The controller's lifecycle state as last seen by the lifecycle calls (an atomic
    /// load: no lock).
    pub fn state(&self) -> LifecycleState {
        self.state.get()
    }

    /// How many live weight retunes (Q/R/S) were accepted since configure, or since a new
    /// expected period rebuilt the solver; noise-covariance retunes are not counted. 0 when
    /// not configured.
    pub fn retunes_accepted(&self) -> u64 {
        lock(&self.shared)
            .session
            .as_ref()
            .map_or(0, |s| s.update.published())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn before_init_nothing_is_declared() {
        let (shared, state) = new_shared();
        let h = ParameterHandle::new(shared, state);
        assert!(matches!(
            h.try_set("dt", ParamValue::Double(0.1)),
            Err(ParameterError::NotDeclared { .. })
        ));
        assert!(h.list().is_empty());
    }

    #[test]
    fn unconfigured_stores_values_with_type_coercion() {
        let (shared, state) = new_shared();
        state.set(LifecycleState::Unconfigured);
        shared.lock().unwrap().params = Parameters::with_defaults();
        let h = ParameterHandle::new(shared, state);
        h.set("prediction_horizon", ParamValue::Integer(5)).unwrap();
        h.set("Q_diag", ParamValue::IntegerArray(vec![1, 2]))
            .unwrap();
        assert_eq!(
            h.get("Q_diag"),
            Some(ParamValue::DoubleArray(vec![1.0, 2.0]))
        );
        assert!(h.set("dt", ParamValue::String("fast".into())).is_err());
        assert!(matches!(
            h.try_set("no_such", ParamValue::Bool(true)),
            Err(ParameterError::Unknown(_))
        ));
        let list = h.list();
        assert_eq!(list.len(), PARAMETERS.len());
        assert!(list.iter().all(|p| !p.read_only_now));
    }
}
