//! The errors: [`CollisionError`] for setup (shapes, obstacles, URDF geometry, pair rules, the
//! start check) and [`StageError`] for the per-stage evaluation, whose variants carry indexes
//! only so that reporting one allocates nothing.

/// What setup refuses; every variant names the shape field, obstacle, link or file at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// A shape's parameter is out of range.
    #[error("invalid {field}: {reason}")]
    InvalidShape {
        /// The parameter (e.g. `sphere radius`).
        field: &'static str,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// An obstacle's shape or velocity is out of range.
    #[error("obstacle `{obstacle}`: invalid {field}: {reason}")]
    InvalidObstacle {
        /// The obstacle's name.
        obstacle: String,
        /// The field (e.g. `velocity`).
        field: &'static str,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// Two obstacles share a name.
    #[error("two obstacles are named `{obstacle}`; names must be unique")]
    DuplicateObstacle {
        /// The name used twice.
        obstacle: String,
    },
    /// The URDF could not be read.
    #[error("URDF: {message}")]
    Urdf {
        /// The parser's message.
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A link name that the URDF does not declare.
    #[error("{context}: the URDF has no link `{link}`")]
    UnknownLink {
        /// The name asked for.
        link: String,
        /// Where it was asked for (e.g. `pair allow-list`).
        context: &'static str,
    },
    /// A link asked for (by name, in a pair list or an override) has no collision geometry.
    #[error("link `{link}` has no collision geometry ({context}); add a <collision> element or an override")]
    NoGeometry {
        /// The link.
        link: String,
        /// Where it was asked for.
        context: &'static str,
    },
    /// A `<collision>` element's geometry could not be turned into capsules.
    #[error("link `{link}`: collision geometry {geometry}: {reason}")]
    Geometry {
        /// The link.
        link: String,
        /// The geometry (a mesh's file name, or `box`, `cylinder`, …).
        geometry: String,
        /// What went wrong.
        reason: String,
    },
    /// An obstacle overlaps a link's capsule at the start poses.
    #[error("obstacle `{obstacle}` overlaps link `{link}` at the start (signed distance {distance:.4} m); move the obstacle or the arm's start")]
    ObstacleContainsLink {
        /// The obstacle.
        obstacle: String,
        /// The link it overlaps.
        link: String,
        /// The signed distance (negative: penetration).
        distance: f64,
    },
    /// An argument is out of range.
    #[error("invalid {field}: {reason}")]
    InvalidArgument {
        /// The argument.
        field: &'static str,
        /// What is wrong and what is expected.
        reason: String,
    },
}

/// What the per-stage evaluation refuses. Indexes only, so no allocation; name a link with
/// [`CollisionScene::link_name`](crate::CollisionScene::link_name).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StageError {
    /// The pose slice has the wrong length.
    #[error("link poses: expected {expected} (one per URDF link, in document order), got {got}")]
    PoseCount {
        /// The number of URDF links.
        expected: usize,
        /// The length handed in.
        got: usize,
    },
    /// A link's pose has a non-finite entry.
    #[error("link poses: the pose of link index {link} is not finite")]
    NonFinitePose {
        /// Index of the link (document order).
        link: usize,
    },
    /// A new obstacle shape or velocity is out of range (see
    /// [`ObstacleShape::check`](crate::ObstacleShape::check)).
    #[error("obstacle index {obstacle}: invalid {field}")]
    InvalidObstacle {
        /// Index of the obstacle.
        obstacle: usize,
        /// The field at fault.
        field: &'static str,
    },
    /// An obstacle index beyond the scene's obstacles.
    #[error("obstacle index {obstacle} is out of range (the scene has {count})")]
    UnknownObstacle {
        /// The index handed in.
        obstacle: usize,
        /// The number of obstacles.
        count: usize,
    },
    /// A configuration of the wrong length (collision rows: one position per model joint).
    #[error("joint positions: expected {expected} (one per model joint), got {got}")]
    StateLength {
        /// The model's joints.
        expected: usize,
        /// The length handed in.
        got: usize,
    },
    /// The kinematic model refused a query at a configuration it had accepted (a model and
    /// scene out of step: a bug, reported rather than a row left half-written).
    #[error("collision rows: the kinematic model refused a frame query")]
    Kinematics,
    /// The general rows handed in are too few or have the wrong width for the collision rows'
    /// range (`first_row + M` rows of the interleaved state, `2·dof` columns).
    #[error("collision rows: the stage's rows are {rows} × {columns}, need at least {needed_rows} rows of {needed_columns} columns")]
    RowStorage {
        /// Rows available.
        rows: usize,
        /// Columns available.
        columns: usize,
        /// Rows needed (`first_row + M`).
        needed_rows: usize,
        /// Columns needed (`2 · dof`).
        needed_columns: usize,
    },
    /// The general terms handed to the provider lack rows or have a per-stage count other
    /// than the horizon's.
    #[error("collision rows: {what}")]
    Terms {
        /// What is missing.
        what: &'static str,
    },
    /// The time or the activation distance is not finite.
    #[error("{field} must be finite, got {value}")]
    NonFinite {
        /// `time` or `activation distance`.
        field: &'static str,
        /// The value handed in.
        value: f64,
    },
}
