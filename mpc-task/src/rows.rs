//! Cartesian limits on a frame's position, `a·p(q) ≤ b`, linearised into rows `G x ≤ h`.

use crate::error::{check_len, check_shape, check_values, TaskError};
use crate::workspace::TaskWorkspace;
use model_urdf::{FrameId, ReferenceFrame, RigidBodyModel};
use nalgebra::{DMatrix, Vector3};

/// The half-space `normal · p ≤ offset` of positions `p` (world frame, m). `normal` need not
/// be unit; with a unit normal `offset − normal·p` is the distance to the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    /// The outward normal (the side that is refused).
    pub normal: Vector3<f64>,
    /// The offset, m (times `|normal|`).
    pub offset: f64,
}

impl HalfSpace {
    /// "Above the plane through `point` with upward normal `up`": `up·p ≥ up·point`, stored
    /// as `−up·p ≤ −up·point` (e.g. a tool kept above a table). Not checked here: a zero or
    /// non-finite `up` or a non-finite `point` is refused by [`CartesianRows::new`].
    pub fn above(point: [f64; 3], up: [f64; 3]) -> Self {
        let up = Vector3::from(up);
        Self {
            normal: -up,
            offset: -up.dot(&Vector3::from(point)),
        }
    }

    /// The sides of the box `lower ≤ p ≤ upper` (per axis; a side that is not finite, ±∞ or
    /// NaN, gives no row), in the order `x ≤`, `x ≥`, `y ≤`, … Allocates (setup time).
    pub fn boxed(lower: [f64; 3], upper: [f64; 3]) -> Vec<HalfSpace> {
        let mut rows = Vec::new();
        for axis in 0..3 {
            let e = Vector3::ith(axis, 1.0);
            if upper[axis].is_finite() {
                rows.push(HalfSpace {
                    normal: e,
                    offset: upper[axis],
                });
            }
            if lower[axis].is_finite() {
                rows.push(HalfSpace {
                    normal: -e,
                    offset: -lower[axis],
                });
            }
        }
        rows
    }
}

/// Limits on one frame's position as linear rows on the state:
/// `a·(p̄ + J_v (q − q̄)) ≤ b`, i.e. `G x ≤ h` with `G = [aᵀ J_v, 0]`, `h = b − a·p̄ + aᵀ J_v q̄`
/// (as general rows: lower `−∞`, upper `h`).
///
/// ```
/// use mpc_task::{CartesianRows, HalfSpace, StateLayout, TaskWorkspace};
/// # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
/// let model = model_urdf::RigidBodyModel::from_urdf_str(urdf).unwrap();
/// // The tool stays above z = 0.5 m.
/// let table = HalfSpace::above([0.0, 0.0, 0.5], [0.0, 0.0, 1.0]);
/// let rows = CartesianRows::new(&model, "tool_link", &[table]).unwrap();
/// let mut ws = TaskWorkspace::new(&model, StateLayout::Stacked);
/// ws.set_state(&model, &[0.2, 0.1, 0.0, 0.0]).unwrap();
/// let (mut g, mut h) = (nalgebra::DMatrix::zeros(1, 4), vec![0.0; 1]);
/// rows.linearize(&model, &mut ws, &mut g, &mut h).unwrap();
/// let x = nalgebra::DVector::from_vec(vec![0.2, 0.1, 0.0, 0.0]);
/// assert!((&g * x)[0] < h[0]); // satisfied at the linearisation point
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianRows {
    frame: FrameId,
    rows: Vec<HalfSpace>,
}

impl CartesianRows {
    /// Rows `rows` on the position of the URDF link `frame`. Refuses an unknown link (field
    /// `frame`), no rows (field `rows`), and a non-finite or zero normal or a non-finite
    /// offset (field `rows[i].normal` / `rows[i].offset`). Allocates (setup time).
    pub fn new(model: &RigidBodyModel, frame: &str, rows: &[HalfSpace]) -> Result<Self, TaskError> {
        let id = model
            .frame_id(frame)
            .map_err(|source| TaskError::UnknownFrame {
                field: "frame".into(),
                source,
            })?;
        if rows.is_empty() {
            return Err(TaskError::Empty {
                field: "rows".into(),
                expected: "half-space",
            });
        }
        for (i, r) in rows.iter().enumerate() {
            check_values(&format!("rows[{i}].normal"), r.normal.as_slice(), false)?;
            check_values(&format!("rows[{i}].offset"), &[r.offset], false)?;
            if r.normal.norm() == 0.0 {
                return Err(TaskError::ZeroNormal {
                    field: format!("rows[{i}].normal"),
                });
            }
        }
        Ok(Self {
            frame: id,
            rows: rows.to_vec(),
        })
    }

    /// The number of rows.
    pub fn nc(&self) -> usize {
        self.rows.len()
    }

    /// The half-spaces, in row order.
    pub fn rows(&self) -> &[HalfSpace] {
        &self.rows
    }

    /// The rows linearised at the workspace's state: `G` into `g` (`nc × nx`, columns in the
    /// workspace's layout) and `h` into `h` (`nc`). `O(nc n + d)` (`d` the frame's depth in
    /// the tree), allocates nothing; refuses wrong shapes ([`TaskError::Dimension`] naming `g`
    /// or `h`) and a workspace without a state or sized for another model
    /// ([`TaskError::Kinematics`]).
    pub fn linearize(
        &self,
        model: &RigidBodyModel,
        ws: &mut TaskWorkspace,
        g: &mut DMatrix<f64>,
        h: &mut [f64],
    ) -> Result<(), TaskError> {
        check_shape("g", g, self.nc(), ws.nx())?;
        check_len("h", h, self.nc())?;
        let p = model.frame_placement(&ws.kinematics, self.frame)?.position;
        let lwa = ReferenceFrame::LocalWorldAligned;
        model.frame_jacobian(&ws.kinematics, self.frame, lwa, &mut ws.jacobian)?;
        g.fill(0.0);
        let n = ws.jacobian.ncols();
        for (i, r) in self.rows.iter().enumerate() {
            let mut gq = 0.0;
            for j in 0..n {
                let a_j: f64 = (0..3).map(|k| r.normal[k] * ws.jacobian[(k, j)]).sum();
                g[(i, ws.layout().q_index(j))] = a_j;
                gq += a_j * ws.q[j];
            }
            h[i] = r.offset - r.normal.dot(&p) + gq;
        }
        Ok(())
    }
}
