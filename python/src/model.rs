//! `rust_mpc.UrdfModel`: a URDF's rigid-body dynamics (model-urdf) from Python — mass
//! matrix, bias, gravity and Coriolis torques, forward and inverse dynamics, the
//! linearisation and its exact zero-order-hold discretisation — and the kinematics of any
//! link frame by name (placement, Jacobian, velocity, classical acceleration).

use crate::convert::{matrix_out, vector, vector_out};
use model_urdf::{
    zoh_discretize, Chain, ChainOptions, DerivativeMethod, DynamicsWorkspace, FrameId, FrameMotion,
    KinematicsWorkspace, ReferenceFrame, RigidBodyModel,
};
use nalgebra::{DMatrix, DVector};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;

/// `(A, B, c)` of an affine model as numpy arrays.
type Abc<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// A serial chain's rigid-body dynamics from its URDF: `M(q) q̈ + C(q, q̇) q̇ + g(q) + D q̇ = τ`
/// (D the URDF joint damping), gravity `(0, 0, -9.81)` in the root frame. Arrays in and out
/// are float64, one value per joint (`dof`); the linearised state is interleaved
/// `[q1, qd1, q2, qd2, …]`, as the controller's.
///
/// Every method raises `ValueError` naming the argument for an array of another length or a
/// non-finite value (and for a mass matrix that is not positive definite where it is
/// factored), `TypeError` for a dtype other than float64. Each call computes in a workspace
/// allocated with the model and allocates only its result arrays; for a serial chain the
/// torques and the kinematics cost `O(dof)` (plus finding the frame by name, `O(links)`),
/// `mass_matrix` `O(dof²)`, `forward_dynamics`, `linearize` and `discretize` `O(dof³)`.
#[pyclass(module = "rust_mpc", frozen)]
pub struct UrdfModel {
    model: RigidBodyModel,
    /// The preallocated workspace of the dynamics (one call at a time).
    ws: Mutex<DynamicsWorkspace>,
    /// The preallocated workspace of the kinematics (one call at a time).
    kin: Mutex<KinematicsWorkspace>,
}

/// A frame's placement as numpy: `(rotation (3, 3), position (3,))`.
type Placement<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

fn dynamics_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

impl UrdfModel {
    fn build(text: &str, tip_link: Option<String>, locked: Vec<(String, f64)>) -> PyResult<Self> {
        let options = ChainOptions { tip_link, locked };
        let chain = Chain::from_urdf_str_with(text, &options).map_err(dynamics_error)?;
        let model = RigidBodyModel::new(chain);
        let ws = Mutex::new(model.workspace());
        let kin = Mutex::new(model.kinematics_workspace());
        Ok(Self { model, ws, kin })
    }

    fn joints(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        vector(obj, what, Some(self.model.dof()))
    }

    fn joints_or_zeros(&self, obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vec<f64>> {
        match obj {
            Some(o) => self.joints(o, what),
            None => Ok(vec![0.0; self.model.dof()]),
        }
    }

    /// Runs `f` with the workspace and an output vector of `dof` values.
    fn torques<'py>(
        &self,
        py: Python<'py>,
        f: impl FnOnce(
            &RigidBodyModel,
            &mut DynamicsWorkspace,
            &mut [f64],
        ) -> Result<(), model_urdf::DynamicsError>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut out = vec![0.0; self.model.dof()];
        let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
        f(&self.model, &mut ws, &mut out).map_err(dynamics_error)?;
        Ok(vector_out(py, &out))
    }
}

#[pymethods]
impl UrdfModel {
    /// Reads the URDF file at `path`. `tip_link` selects the chain from the root to that link
    /// of a tree (other branches become fixed bodies); `locked` maps joint names to positions
    /// at which they are held fixed (e.g. a gripper finger). Raises `ValueError` naming the
    /// link or joint when the URDF is not a supported serial chain, `OSError` when the file
    /// cannot be read.
    #[new]
    #[pyo3(signature = (path, *, tip_link = None, locked = None))]
    fn new(
        path: PathBuf,
        tip_link: Option<String>,
        locked: Option<Vec<(String, f64)>>,
    ) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PyOSError::new_err(format!("reading the URDF {}: {e}", path.display())))?;
        Self::build(&text, tip_link, locked.unwrap_or_default())
    }

    /// As the constructor, from the URDF text.
    #[staticmethod]
    #[pyo3(signature = (xml, *, tip_link = None, locked = None))]
    fn from_string(
        xml: &str,
        tip_link: Option<String>,
        locked: Option<Vec<(String, f64)>>,
    ) -> PyResult<Self> {
        Self::build(xml, tip_link, locked.unwrap_or_default())
    }

    /// The number of joints (degrees of freedom).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// The movable joints' names, in chain order (the state's order).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .chain()
            .joint_names()
            .into_iter()
            .map(str::to_string)
            .collect()
    }

    /// The joint-space mass matrix `M(q)`, shape (dof, dof).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joints(q, "q")?;
        let n = self.model.dof();
        let mut m = DMatrix::zeros(n, n);
        let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
        self.model
            .mass_matrix(&mut ws, &q, &mut m)
            .map_err(dynamics_error)?;
        Ok(matrix_out(py, &m))
    }

    /// The gravity torques `g(q)`: the efforts that hold the chain still at `q`.
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.joints(q, "q")?;
        self.torques(py, |m, ws, out| m.gravity_torques(ws, &q, out))
    }

    /// The bias torques `h = C(q, q̇) q̇ + g(q) + D q̇` (inverse dynamics at `q̈ = 0`).
    fn bias_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.joints(q, "q")?, self.joints(qd, "qd")?);
        self.torques(py, |m, ws, out| m.bias_torques(ws, &q, &qd, out))
    }

    /// The Coriolis and centrifugal torques `C(q, q̇) q̇` (no gravity, no damping).
    fn coriolis_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.joints(q, "q")?, self.joints(qd, "qd")?);
        self.torques(py, |m, ws, out| m.coriolis_torques(ws, &q, &qd, out))
    }

    /// Inverse dynamics (RNEA): `τ = M q̈ + C q̇ + g + D q̇`.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (
            self.joints(q, "q")?,
            self.joints(qd, "qd")?,
            self.joints(qdd, "qdd")?,
        );
        self.torques(py, |m, ws, out| m.inverse_dynamics(ws, &q, &qd, &qdd, out))
    }

    /// Forward dynamics: `q̈ = M⁻¹ (τ − C q̇ − g − D q̇)`.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (
            self.joints(q, "q")?,
            self.joints(qd, "qd")?,
            self.joints(tau, "tau")?,
        );
        self.torques(py, |m, ws, out| m.forward_dynamics(ws, &q, &qd, &tau, out))
    }

    /// The continuous-time linearisation of `ẋ = f(x, u)` at `(q, qd, u)` (analytic
    /// derivatives of the RNEA): `(A, B, c)` with `ẋ ≈ A x + B u + c` in absolute
    /// coordinates, A (2·dof, 2·dof), B (2·dof, dof), c (2·dof,). `qd` None: at rest; `u`
    /// None: the static-hold effort `g(q)` (an equilibrium at rest).
    #[pyo3(signature = (q, qd = None, u = None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Abc<'py>> {
        let (a, b, c) = self.continuous(q, qd, u)?;
        Ok((
            matrix_out(py, &a),
            matrix_out(py, &b),
            vector_out(py, c.as_slice()),
        ))
    }

    /// The linearisation at `(q, qd, u)` (as `linearize`) discretised exactly with a
    /// zero-order hold at `dt` seconds: `x⁺ = A x + B u + c`, what the controller predicts
    /// with. Raises `ValueError` for a `dt` that is not positive and finite.
    #[pyo3(signature = (dt, q, qd = None, u = None))]
    fn discretize<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Abc<'py>> {
        let (a, b, c) = self.continuous(q, qd, u)?;
        let (ad, bd, cd) = zoh_discretize(&a, &b, &c, dt).map_err(dynamics_error)?;
        Ok((
            matrix_out(py, &ad),
            matrix_out(py, &bd),
            vector_out(py, cd.as_slice()),
        ))
    }

    // ------------------------------------------------------------------ kinematics

    /// The URDF links that are frames (every link, those folded into a body by fixed or
    /// locked joints included), in URDF order: the names the kinematics accept.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names().map(str::to_string).collect()
    }

    /// Where the link frame `frame` is at the joint positions `q`: `(rotation, position)`,
    /// the frame's axes in world (root-link) coordinates, shape (3, 3), and its origin in the
    /// world, shape (3,) — Pinocchio's `oMf`. Raises `ValueError` naming an unknown frame (and
    /// the nearest link names) or a `q` of the wrong length or with a non-finite value.
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        frame: &str,
        q: &Bound<'_, PyAny>,
    ) -> PyResult<Placement<'py>> {
        let (id, q) = (self.frame(frame)?, self.joints(q, "q")?);
        let mut ws = self.kin.lock().unwrap_or_else(|e| e.into_inner());
        self.model
            .forward_kinematics(&mut ws, &q)
            .map_err(dynamics_error)?;
        let pose = self
            .model
            .frame_placement(&ws, id)
            .map_err(dynamics_error)?;
        let rotation = DMatrix::from_iterator(3, 3, pose.rotation.iter().copied());
        Ok((
            matrix_out(py, &rotation),
            vector_out(py, pose.position.as_slice()),
        ))
    }

    /// The geometric Jacobian of the link frame `frame` at `q`, shape (6, dof): rows
    /// `[v; ω]` (the frame origin's linear velocity first, Pinocchio's order), in world axes
    /// (`reference="local_world_aligned"`, the default: `ṗ = J[:3] q̇` for the origin `p`) or
    /// the frame's own axes (`"local"`). Raises `ValueError` for an unknown frame or
    /// reference, or a bad `q`.
    #[pyo3(signature = (frame, q, reference = "local_world_aligned"))]
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        frame: &str,
        q: &Bound<'_, PyAny>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (id, reference) = (self.frame(frame)?, reference_frame(reference)?);
        let q = self.joints(q, "q")?;
        let mut jac = DMatrix::zeros(6, self.model.dof());
        let mut ws = self.kin.lock().unwrap_or_else(|e| e.into_inner());
        self.model
            .forward_kinematics(&mut ws, &q)
            .map_err(dynamics_error)?;
        self.model
            .frame_jacobian(&ws, id, reference, &mut jac)
            .map_err(dynamics_error)?;
        Ok(matrix_out(py, &jac))
    }

    /// The velocity of the link frame `frame` at `(q, qd)`, shape (6,): `[v; ω]` (its
    /// origin's linear velocity, its angular velocity) in the axes of `reference` (as
    /// `frame_jacobian`), equal to `frame_jacobian(frame, q, reference) @ qd`. Raises as
    /// `frame_jacobian`.
    #[pyo3(signature = (frame, q, qd, reference = "local_world_aligned"))]
    fn frame_velocity<'py>(
        &self,
        py: Python<'py>,
        frame: &str,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (id, reference) = (self.frame(frame)?, reference_frame(reference)?);
        let (q, qd) = (self.joints(q, "q")?, self.joints(qd, "qd")?);
        let mut ws = self.kin.lock().unwrap_or_else(|e| e.into_inner());
        self.model
            .forward_kinematics_with_rates(&mut ws, &q, &qd, None)
            .map_err(dynamics_error)?;
        let v = self
            .model
            .frame_velocity(&ws, id, reference)
            .map_err(dynamics_error)?;
        Ok(motion_out(py, &v))
    }

    /// The classical acceleration of the link frame `frame` at `(q, qd, qdd)`, shape (6,):
    /// `[a; α]` (its origin's linear acceleration, its angular acceleration) in the axes of
    /// `reference`, `J q̈ + J̇ q̇` (`qdd` None: zero, so `J̇ q̇`). Raises as `frame_jacobian`.
    #[pyo3(signature = (frame, q, qd, qdd = None, reference = "local_world_aligned"))]
    fn frame_acceleration<'py>(
        &self,
        py: Python<'py>,
        frame: &str,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: Option<&Bound<'_, PyAny>>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (id, reference) = (self.frame(frame)?, reference_frame(reference)?);
        let (q, qd) = (self.joints(q, "q")?, self.joints(qd, "qd")?);
        let qdd = qdd.map(|a| self.joints(a, "qdd")).transpose()?;
        let mut ws = self.kin.lock().unwrap_or_else(|e| e.into_inner());
        self.model
            .forward_kinematics_with_rates(&mut ws, &q, &qd, qdd.as_deref())
            .map_err(dynamics_error)?;
        let a = self
            .model
            .frame_classical_acceleration(&ws, id, reference)
            .map_err(dynamics_error)?;
        Ok(motion_out(py, &a))
    }

    fn __repr__(&self) -> String {
        format!(
            "rust_mpc.UrdfModel(joints={:?})",
            self.model.chain().joint_names()
        )
    }
}

/// `"local_world_aligned"` or `"local"` as the kinematics' reference frame.
fn reference_frame(name: &str) -> PyResult<ReferenceFrame> {
    match name {
        "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        "local" => Ok(ReferenceFrame::Local),
        other => Err(PyValueError::new_err(format!(
            "reference: expected \"local_world_aligned\" or \"local\", got {other:?}"
        ))),
    }
}

/// A frame motion as numpy `[linear; angular]`, shape (6,).
fn motion_out<'py>(py: Python<'py>, m: &FrameMotion) -> Bound<'py, PyArray1<f64>> {
    let v: Vec<f64> = m.linear.iter().chain(m.angular.iter()).copied().collect();
    vector_out(py, &v)
}

impl UrdfModel {
    /// The frame of the link called `name`, or a `ValueError` naming it and the nearest links.
    fn frame(&self, name: &str) -> PyResult<FrameId> {
        self.model.frame_id(name).map_err(dynamics_error)
    }

    fn continuous(
        &self,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(DMatrix<f64>, DMatrix<f64>, DVector<f64>)> {
        let q = self.joints(q, "q")?;
        let qd = self.joints_or_zeros(qd, "qd")?;
        let u = match u {
            Some(u) => self.joints(u, "u")?,
            None => self
                .model
                .static_hold(&q)
                .map_err(dynamics_error)?
                .as_slice()
                .to_vec(),
        };
        let lin = self
            .model
            .linearize(&q, &qd, &u, DerivativeMethod::Analytic)
            .map_err(dynamics_error)?;
        let c = lin.affine_term();
        Ok((lin.a, lin.b, c))
    }
}
