//! Collision rows linearised at a configuration: for the closest `M` pairs within the
//! activation distance, the signed distance `d(q̄)` and its gradient `∇_q d(q̄)`, chained from
//! the witness points through the link Jacobians of `model-urdf`'s kinematics, and the rows
//!
//! ```text
//!   d(q̄) + ∇_q d · (q − q̄) ≥ d_safe     ⇔     ∇_q d · q ≥ d_safe − d(q̄) + ∇_q d · q̄
//! ```
//!
//! written into a caller-given range of a stage's general rows (`G_k`, `lower_k`) on the
//! position part of the interleaved state `x = [q₁, q̇₁, q₂, q̇₂, …]`. A stage with fewer pairs
//! than `M` writes the rest inactive (`G` row zero, lower bound [`INACTIVE_LOWER`]), so the row
//! count and which bounds are infinite never change, as the solvers require.
//!
//! The gradient of a pair's distance (docs/collision.md): with `n` the unit normal from the
//! other shape towards the link's capsule and `p` the point of the capsule's segment behind
//! the witness (fixed in the link, origin `o`), moving the link moves the distance by `n · ṗ`,
//! and `ṗ = J_v q̇ + ω × (p − o)`, so
//!
//! ```text
//!   ∇_q d = J_vᵀ n + J_ωᵀ ((p − o) × n)
//! ```
//!
//! (`J_v`, `J_ω` the link frame's world-aligned Jacobian). A self-collision pair adds the
//! first capsule's term and subtracts the second's (its normal is `−n`).

use crate::error::{CollisionError, StageError};
use crate::scene::{ClosestPairs, CollisionScene, PairId};
use model_urdf::{FrameId, KinematicsWorkspace, ReferenceFrame, RigidBodyModel};
use mpc_traits::terms::{GeneralRows, SoftRow};
use nalgebra::{DMatrix, Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The lower bound of an unused row (its `G` row is zero): `0 ≥ −1` holds for every `x`.
/// Finite, because the solvers fix at build which bounds are infinite.
pub const INACTIVE_LOWER: f64 = -1.0;

/// Whether the rows may be violated at a price.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Softness {
    /// Soft rows: one slack `ε ≥ 0` per row and stage costing `l1·ε + l2·ε²` (the general
    /// rows' soft mechanism, `mpc_traits::terms::SoftRow`); exact (no violation when one is
    /// avoidable) when `l1` exceeds the row's multiplier.
    Soft {
        /// Linear slack penalty (per metre), `≥ 0`.
        l1: f64,
        /// Quadratic slack penalty (per metre²), `> 0`.
        l2: f64,
    },
    /// Hard rows: a stage that cannot keep the distance makes the problem infeasible (the
    /// controller then falls back).
    Hard,
}

/// What the rows are: how many, where, how far apart and how soft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowSettings {
    /// `M`: the most pairs (rows) per stage, `≥ 1`. The closest pairs win.
    pub max_rows: usize,
    /// Pairs farther apart than this (m) make no row. Finite, above `safety`.
    pub activation: f64,
    /// `d_safe` (m): the distance every row keeps. Finite, `≥ 0`.
    pub safety: f64,
    /// The first of the stage's general rows these `M` rows are written into (rows before
    /// and after belong to other providers and are not touched).
    pub first_row: usize,
    /// Soft (default) or hard.
    pub softness: Softness,
}

impl Default for RowSettings {
    /// 8 rows from row 0, activation 0.1 m, safety 0.01 m, soft with `l1 = 10⁶`, `l2 = 10⁸`
    /// (per metre: above the rows' multipliers under position weights of ~10⁵ per rad², as
    /// mpc-sim's arm defaults have, so that the soft rows stay exact there).
    ///
    /// ```
    /// use mpc_collision::{RowSettings, Softness};
    /// let s = RowSettings::default();
    /// assert_eq!((s.max_rows, s.activation, s.safety, s.first_row), (8, 0.1, 0.01, 0));
    /// assert_eq!(s.softness, Softness::Soft { l1: 1e6, l2: 1e8 });
    /// ```
    fn default() -> Self {
        Self {
            max_rows: 8,
            activation: 0.1,
            safety: 0.01,
            first_row: 0,
            softness: Softness::Soft { l1: 1e6, l2: 1e8 },
        }
    }
}

impl RowSettings {
    /// Refuses, naming the field and the range expected, a value out of range
    /// ([`CollisionError::InvalidArgument`]): `max_rows` 0, `safety` not finite and `≥ 0`,
    /// `activation` not finite and above `safety`, a soft `l1` not finite and `≥ 0` or `l2`
    /// not finite and `> 0`. `O(1)`; only the error allocates.
    pub fn check(&self) -> Result<(), CollisionError> {
        let bad = |field, reason: String| Err(CollisionError::InvalidArgument { field, reason });
        if self.max_rows == 0 {
            return bad("max_rows", "must be at least 1 (rows per stage)".into());
        }
        if !(self.safety.is_finite() && self.safety >= 0.0) {
            return bad(
                "safety",
                format!("{} must be finite and ≥ 0 (m)", self.safety),
            );
        }
        if !(self.activation.is_finite() && self.activation > self.safety) {
            return bad(
                "activation",
                format!(
                    "{} must be finite and above the safety distance {} (m)",
                    self.activation, self.safety
                ),
            );
        }
        if let Softness::Soft { l1, l2 } = self.softness {
            if !(l1.is_finite() && l1 >= 0.0) {
                return bad("softness.l1", format!("{l1} must be finite and ≥ 0"));
            }
            if !(l2.is_finite() && l2 > 0.0) {
                return bad("softness.l2", format!("{l2} must be finite and > 0"));
            }
        }
        Ok(())
    }

    /// The structure of the `M` rows for a solver's build (`nx` the state size): `G` zero,
    /// lower bounds [`INACTIVE_LOWER`], upper `+inf`, and the soft rows (indexes counted from
    /// [`first_row`](Self::first_row), as in the caller's whole set of rows). The caller puts
    /// them at rows `first_row …` of its general rows (alone: `first_row = 0`, and
    /// [`RowTemplate::into_general_rows`]). Allocates (setup), `O(M nx)`.
    pub fn template(&self, nx: usize) -> RowTemplate {
        let m = self.max_rows;
        let soft = match self.softness {
            Softness::Soft { l1, l2 } => (0..m)
                .map(|i| SoftRow {
                    row: self.first_row + i,
                    l1,
                    l2,
                })
                .collect(),
            Softness::Hard => Vec::new(),
        };
        RowTemplate {
            g: DMatrix::zeros(m, nx),
            lower: vec![INACTIVE_LOWER; m],
            upper: vec![f64::INFINITY; m],
            soft,
        }
    }
}

/// The build-time values of the collision rows ([`RowSettings::template`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RowTemplate {
    /// `G` (`M × nx`, zero).
    pub g: DMatrix<f64>,
    /// Lower bounds (`M`, finite).
    pub lower: Vec<f64>,
    /// Upper bounds (`M`, `+inf`).
    pub upper: Vec<f64>,
    /// The soft rows (empty when hard), indexes from `first_row`.
    pub soft: Vec<SoftRow>,
}

impl RowTemplate {
    /// These rows as the whole set of general rows (shared by every stage, no `H`): right
    /// when the collision rows are the only ones and start at row 0.
    pub fn into_general_rows(self) -> GeneralRows {
        use mpc_traits::terms::PerStage;
        GeneralRows {
            g: PerStage::same(self.g),
            h: None,
            lower: PerStage::same(self.lower),
            upper: PerStage::same(self.upper),
            soft: self.soft,
        }
    }
}

/// One stage's pairs, linearised: pair, distance and `∇_q d` of each, closest first.
#[derive(Debug, Clone)]
pub struct LinearizedPairs {
    count: usize,
    dof: usize,
    pairs: Vec<PairId>,
    distances: Vec<f64>,
    /// Row-major, `M × dof`.
    gradients: Vec<f64>,
}

impl LinearizedPairs {
    fn new(max_rows: usize, dof: usize) -> Self {
        Self {
            count: 0,
            dof,
            pairs: vec![
                PairId::Obstacle {
                    capsule: 0,
                    obstacle: 0
                };
                max_rows
            ],
            distances: vec![0.0; max_rows],
            gradients: vec![0.0; max_rows * dof],
        }
    }

    /// Pairs within the activation distance (`≤ M`).
    pub fn len(&self) -> usize {
        self.count
    }

    /// True when no pair is within the activation distance.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Pair `i`. Panics unless `i < len`.
    pub fn pair(&self, i: usize) -> PairId {
        self.pairs[..self.count][i]
    }

    /// The signed distance of pair `i` at the configuration (m). Panics unless `i < len`.
    pub fn distance(&self, i: usize) -> f64 {
        self.distances[..self.count][i]
    }

    /// `∇_q d` of pair `i` (one entry per joint, m/rad or m/m). Panics unless `i < len`.
    pub fn gradient(&self, i: usize) -> &[f64] {
        assert!(i < self.count, "pair {i} of {}", self.count);
        &self.gradients[i * self.dof..(i + 1) * self.dof]
    }
}

/// A robot's collision scene tied to its kinematic model: configurations in, linearised
/// pairs and rows out. Made once (allocates); every per-stage call is allocation-free.
#[derive(Debug, Clone)]
pub struct CollisionLinearizer {
    model: RigidBodyModel,
    scene: CollisionScene,
    settings: RowSettings,
    /// The model's frame of each URDF link with capsules (document order), `None` otherwise.
    frames: Vec<Option<FrameId>>,
    poses: Vec<Isometry3<f64>>,
    ws: KinematicsWorkspace,
    closest: ClosestPairs,
    jacobian: DMatrix<f64>,
    out: LinearizedPairs,
}

impl CollisionLinearizer {
    /// Ties `scene` (whose URDF links are `model`'s) to `model` and checks the start: refuses
    /// settings out of range (naming the field), a link with capsules that `model` lacks
    /// ([`CollisionError::UnknownLink`], e.g. a link beyond a `tip_link`), a `q_start` of the
    /// wrong length or not finite (field `q_start`), and an obstacle overlapping a link at
    /// `q_start` ([`CollisionError::ObstacleContainsLink`], naming both). Allocates (setup
    /// time), `O(c l + b + M n)` for `c` capsules and `l` links, plus one start check.
    pub fn new(
        model: RigidBodyModel,
        scene: CollisionScene,
        settings: RowSettings,
        q_start: &[f64],
    ) -> Result<Self, CollisionError> {
        settings.check()?;
        let frames = link_frames(&model, &scene)?;
        let dof = model.dof();
        let mut this = Self {
            poses: vec![Isometry3::identity(); frames.len()],
            frames,
            ws: model.kinematics_workspace(),
            closest: ClosestPairs::with_capacity(settings.max_rows),
            jacobian: DMatrix::zeros(6, dof),
            out: LinearizedPairs::new(settings.max_rows, dof),
            settings,
            model,
            scene,
        };
        this.place(q_start)
            .map_err(|e| CollisionError::InvalidArgument {
                field: "q_start",
                reason: format!("{e} (one joint position per model joint, finite)"),
            })?;
        this.scene.check_start(&this.poses)?;
        Ok(this)
    }

    /// The scene (obstacles, pairs, capsules in the world at the last configuration).
    pub fn scene(&self) -> &CollisionScene {
        &self.scene
    }

    /// The scene, to move obstacles ([`CollisionScene::set_obstacle_motion`], allocation-free).
    pub fn scene_mut(&mut self) -> &mut CollisionScene {
        &mut self.scene
    }

    /// The kinematic model.
    pub fn model(&self) -> &RigidBodyModel {
        &self.model
    }

    /// The row settings.
    pub fn settings(&self) -> &RowSettings {
        &self.settings
    }

    /// Places every link with capsules at `q` (forward kinematics). No allocation.
    fn place(&mut self, q: &[f64]) -> Result<(), StageError> {
        let dof = self.model.dof();
        if q.len() != dof {
            return Err(StageError::StateLength {
                expected: dof,
                got: q.len(),
            });
        }
        if let Some(&value) = q.iter().find(|v| !v.is_finite()) {
            return Err(StageError::NonFinite {
                field: "joint position",
                value,
            });
        }
        self.model
            .forward_kinematics(&mut self.ws, q)
            .map_err(|_| StageError::Kinematics)?;
        for (pose, frame) in self.poses.iter_mut().zip(&self.frames) {
            let Some(frame) = *frame else { continue };
            let f = self
                .model
                .frame_placement(&self.ws, frame)
                .map_err(|_| StageError::Kinematics)?;
            let rotation = Rotation3::from_matrix_unchecked(f.rotation);
            *pose = Isometry3::from_parts(
                Translation3::from(f.position),
                UnitQuaternion::from_rotation_matrix(&rotation),
            );
        }
        Ok(())
    }

    /// The closest `M` pairs within the activation distance at joint positions `q` (one per
    /// model joint) and time `t` (s, for moving obstacles), each with its signed distance and
    /// `∇_q d`. Refuses a `q` of the wrong length ([`StageError::StateLength`]) or not
    /// finite ([`StageError::NonFinite`]) and a non-finite `t`. Cost: one forward kinematics
    /// (`O(b)`), the scene's [`closest_pairs`](CollisionScene::closest_pairs), one frame
    /// Jacobian (`O(n + d)`) per row, two for a self-collision row; no allocation.
    pub fn linearize(&mut self, q: &[f64], t: f64) -> Result<&LinearizedPairs, StageError> {
        self.place(q)?;
        self.scene
            .closest_pairs(&self.poses, t, self.settings.activation, &mut self.closest)?;
        let dof = self.model.dof();
        self.out.count = self.closest.as_slice().len();
        self.out.gradients.fill(0.0);
        for (i, p) in self.closest.as_slice().iter().enumerate() {
            self.out.pairs[i] = p.pair;
            self.out.distances[i] = p.contact.distance;
            let n = p.contact.normal;
            let world = self.scene.world_capsules();
            let caps = self.scene.geometry().capsules();
            let grad = &mut self.out.gradients[i * dof..(i + 1) * dof];
            let mut add = |capsule: usize, s: f64, sign: f64| -> Result<(), StageError> {
                let link = caps[capsule].link;
                let point = world[capsule].point_at(s);
                let frame = self.frames[link].expect("a link with capsules has a frame");
                add_point_gradient(
                    (&self.model, &self.ws, frame),
                    &mut self.jacobian,
                    (&point, &self.poses[link]),
                    &(n * sign),
                    grad,
                )
            };
            match p.pair {
                PairId::Obstacle { capsule, .. } => add(capsule, p.contact.s, 1.0)?,
                PairId::SelfCollision { first, second } => {
                    add(first, p.contact.s, 1.0)?;
                    add(second, p.contact.other_s.unwrap_or(0.5), -1.0)?;
                }
            }
        }
        Ok(&self.out)
    }

    /// Writes the rows of [`linearize`](Self::linearize)'s last result into rows
    /// `first_row … first_row + M` of `g` (`nc × 2·dof`, the interleaved state) and `lower`,
    /// about the joint positions `q_bar` (`dof` values) it was linearised at; unused rows
    /// inactive. `h` (when the rows have an input part) gets zeros in those rows. Refuses,
    /// writing nothing, a `q_bar` of another length ([`StageError::StateLength`]) and a `g`,
    /// `lower` or `h` with fewer rows than the range or a `g` without `2·dof` columns
    /// ([`StageError::RowStorage`]). `O(M n)`, no allocation either way.
    pub fn write_rows(
        &self,
        q_bar: &[f64],
        g: &mut DMatrix<f64>,
        h: Option<&mut DMatrix<f64>>,
        lower: &mut [f64],
    ) -> Result<(), StageError> {
        let (first, m, dof) = (
            self.settings.first_row,
            self.settings.max_rows,
            self.model.dof(),
        );
        if g.nrows() < first + m || lower.len() < first + m || g.ncols() != 2 * dof {
            return Err(StageError::RowStorage {
                rows: g.nrows().min(lower.len()),
                columns: g.ncols(),
                needed_rows: first + m,
                needed_columns: 2 * dof,
            });
        }
        if q_bar.len() != dof {
            return Err(StageError::StateLength {
                expected: dof,
                got: q_bar.len(),
            });
        }
        if let Some(h) = h {
            if h.nrows() < first + m {
                return Err(StageError::RowStorage {
                    rows: h.nrows(),
                    columns: h.ncols(),
                    needed_rows: first + m,
                    needed_columns: h.ncols(),
                });
            }
            h.rows_mut(first, m).fill(0.0);
        }
        let out = &self.out;
        for i in 0..m {
            let r = first + i;
            g.row_mut(r).fill(0.0);
            if i >= out.count {
                lower[r] = INACTIVE_LOWER;
                continue;
            }
            let grad = out.gradient(i);
            let mut offset = 0.0;
            for (j, (&gj, &qj)) in grad.iter().zip(q_bar).enumerate() {
                g[(r, 2 * j)] = gj;
                offset += gj * qj;
            }
            lower[r] = self.settings.safety - out.distances[i] + offset;
        }
        Ok(())
    }
}

/// Adds `nᵀ J_p` of the point `p` fixed in a link (pose `link`) to `grad`:
/// `J_vᵀ n + J_ωᵀ ((p − o) × n)`.
fn add_point_gradient(
    (model, ws, frame): (&RigidBodyModel, &KinematicsWorkspace, FrameId),
    jacobian: &mut DMatrix<f64>,
    (p, link): (&Point3<f64>, &Isometry3<f64>),
    n: &Vector3<f64>,
    grad: &mut [f64],
) -> Result<(), StageError> {
    model
        .frame_jacobian(ws, frame, ReferenceFrame::LocalWorldAligned, jacobian)
        .map_err(|_| StageError::Kinematics)?;
    let rn = (p.coords - link.translation.vector).cross(n);
    for (j, g) in grad.iter_mut().enumerate() {
        let c = jacobian.column(j);
        *g += c[0] * n.x + c[1] * n.y + c[2] * n.z + c[3] * rn.x + c[4] * rn.y + c[5] * rn.z;
    }
    Ok(())
}

/// The model's frame of each URDF link with capsules (document order), `None` for the others;
/// refuses a link with capsules the model lacks.
fn link_frames(
    model: &RigidBodyModel,
    scene: &CollisionScene,
) -> Result<Vec<Option<FrameId>>, CollisionError> {
    let geometry = scene.geometry();
    let mut frames = vec![None; geometry.link_names().len()];
    for c in geometry.capsules() {
        let name = &geometry.link_names()[c.link];
        let frame = model
            .frame_id(name)
            .map_err(|_| CollisionError::UnknownLink {
                link: name.clone(),
                context: "kinematic model (a link with collision geometry the model's chain lacks; restrict GeometryOptions::links to the model's links)",
            })?;
        frames[c.link] = Some(frame);
    }
    Ok(frames)
}
