//! A user's own Python model object as the controller's prediction model — for prototyping,
//! **not real time**: every linearisation calls into Python under the GIL.
//!
//! The object has `discrete(x, u, dt) -> (A, B, c)` (`x⁺ ≈ A x + B u + c` over `dt` seconds,
//! about `(x, u)`) or `continuous(x, u) -> (A, B, c)` (`ẋ ≈ A x + B u + c`, discretised here
//! exactly with a zero-order hold). At configure it is evaluated once at the point the user
//! gave (the fixed model: the whole prediction with `prediction_model: fixed`, the first
//! cycle's and the `dare` terminal weight's otherwise); with `prediction_model: at_state |
//! along_plan` it is also the controller's [`Linearizer`], called every cycle from inside
//! `update()` (which takes the GIL back for it). An exception it raises, or a result of the
//! wrong shape, is a failed linearisation (the cycle it was for falls back) and is raised from
//! the `update()` call it happened in.

use crate::convert::{matrix, type_name, vector};
use model_urdf::zoh_discretize;
use mpc_traits::model::{Linearizer, LtiModel, StageMut};
use mpc_traits::ModelError;
use nalgebra::{DMatrix, DVector};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Arc, Mutex};

/// Which method the object offers.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    Discrete,
    Continuous,
}

/// The first error a Python model raised inside a cycle, kept for `update()` to raise.
pub(crate) type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// A Python model object and the point its fixed model is linearised at.
pub(crate) struct PythonModel {
    object: Arc<Py<PyAny>>,
    form: Form,
    x0: Vec<f64>,
    u0: Vec<f64>,
}

type Affine = (DMatrix<f64>, DMatrix<f64>, DVector<f64>);

impl PythonModel {
    /// Checks that `object` has a callable `discrete` (preferred) or `continuous`.
    pub(crate) fn new(object: &Bound<'_, PyAny>, x0: Vec<f64>, u0: Vec<f64>) -> PyResult<Self> {
        let callable = |name: &str| {
            object
                .getattr(name)
                .map(|m| m.is_callable())
                .unwrap_or(false)
        };
        let form = if callable("discrete") {
            Form::Discrete
        } else if callable("continuous") {
            Form::Continuous
        } else {
            return Err(PyTypeError::new_err(format!(
                "model: expected an object with a method discrete(x, u, dt) -> (A, B, c) or continuous(x, u) -> (A, B, c), got {}",
                type_name(object)
            )));
        };
        if x0.is_empty() || u0.is_empty() {
            return Err(PyValueError::new_err(
                "x0, u0: the model needs at least one state and one input",
            ));
        }
        Ok(Self {
            object: Arc::new(object.clone().unbind()),
            form,
            x0,
            u0,
        })
    }

    fn call_name(&self) -> &'static str {
        match self.form {
            Form::Discrete => "model.discrete(x, u, dt)",
            Form::Continuous => "model.continuous(x, u)",
        }
    }

    /// `(A, B, c)` of the discrete model over `dt` about `(x, u)`, shapes checked.
    fn evaluate(&self, py: Python<'_>, x: &[f64], u: &[f64], dt: f64) -> PyResult<Affine> {
        let (nx, nu) = (self.x0.len(), self.u0.len());
        let object = self.object.bind(py);
        let (xa, ua) = (
            crate::convert::vector_out(py, x),
            crate::convert::vector_out(py, u),
        );
        let result = match self.form {
            Form::Discrete => object.call_method1("discrete", (xa, ua, dt))?,
            Form::Continuous => object.call_method1("continuous", (xa, ua))?,
        };
        let what = self.call_name();
        let parts = result.cast::<PyTuple>().ok().filter(|t| t.len() == 3);
        let Some(parts) = parts else {
            return Err(PyTypeError::new_err(format!(
                "{what} must return a tuple (A, B, c), got {}",
                type_name(&result)
            )));
        };
        let a = matrix(
            &parts.get_item(0)?,
            &format!("{what}: A"),
            Some(nx),
            Some(nx),
        )?;
        let b = matrix(
            &parts.get_item(1)?,
            &format!("{what}: B"),
            Some(nx),
            Some(nu),
        )?;
        let c = vector(&parts.get_item(2)?, &format!("{what}: c"), Some(nx))?;
        if let Some(i) = c.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{what}: c[{i}] is not finite ({})",
                c[i]
            )));
        }
        let c = DVector::from_vec(c);
        match self.form {
            Form::Discrete => Ok((a, b, c)),
            Form::Continuous => zoh_discretize(&a, &b, &c, dt).map_err(|e| {
                PyValueError::new_err(format!("discretising {what} at dt = {dt}: {e}"))
            }),
        }
    }

    /// The fixed model: the object evaluated at `(x0, u0)` over `dt`.
    pub(crate) fn fixed_model(&self, py: Python<'_>, dt: f64) -> PyResult<LtiModel> {
        let (a, b, c) = self.evaluate(py, &self.x0, &self.u0, dt)?;
        LtiModel::new(a, b, c).map_err(|e| PyValueError::new_err(format!("model: {e}")))
    }

    /// The controller's linearizer over this object, reporting into `errors`.
    pub(crate) fn linearizer(&self, errors: ErrorSlot) -> Box<dyn Linearizer> {
        Box::new(PythonLinearizer {
            model: PythonModel {
                object: Arc::clone(&self.object),
                form: self.form,
                x0: self.x0.clone(),
                u0: self.u0.clone(),
            },
            errors,
        })
    }
}

/// The [`Linearizer`] that calls the Python object (takes the GIL; allocates).
struct PythonLinearizer {
    model: PythonModel,
    errors: ErrorSlot,
}

impl Linearizer for PythonLinearizer {
    fn nx(&self) -> usize {
        self.model.x0.len()
    }

    fn nu(&self) -> usize {
        self.model.u0.len()
    }

    fn linearize(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), ModelError> {
        let result = Python::attach(|py| self.model.evaluate(py, x, u, dt));
        match result {
            Ok((a, b, c)) => {
                out.a.copy_from(&a);
                out.b.copy_from(&b);
                out.c.copy_from(&c);
                Ok(())
            }
            Err(e) => {
                let mut slot = self.errors.lock().unwrap_or_else(|p| p.into_inner());
                // The first error of a cycle is the one raised; later ones repeat it.
                slot.get_or_insert(e);
                Err(ModelError::Linearization {
                    what: "the Python model raised an exception",
                })
            }
        }
    }
}
