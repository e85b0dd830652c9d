//! Where the URDFs of PyPI [`example-robot-data`](https://pypi.org/project/example-robot-data/)
//! are installed, for tests and examples that run real arms (UR5, xArm7, Kinova, Z1, Panda,
//! Talos, …) without copying third-party files into this repository.
//!
//! The package is installed with `python3 -m pip install --no-deps example-robot-data` (its
//! dependencies, Pinocchio among them, are not needed for the URDFs); the descriptions are
//! then under `site-packages/cmeel.prefix/share/example-robot-data/robots/`. The directory is
//! found by asking `python3`, or taken from the environment variable
//! `EXAMPLE_ROBOT_DATA_ROBOTS` when set.
//!
//! [`find`] only looks. With this crate's feature `testing`, `installed` and `load` apply the
//! workspace's one policy for a missing reference, `mpc_traits::conformance::reference_tool`
//! (a failed test under `CI`, `SKIPPED` with the install command elsewhere, written past the
//! test harness's output capture), and `load` builds the model:
//!
//! ```no_run
//! # #[cfg(feature = "testing")] {
//! use model_urdf::{example_robots as erd, ChainOptions};
//! // In a #[test]:
//! let Some(ur5) = erd::load(erd::UR5, &ChainOptions::default()) else {
//!     return; // SKIPPED (outside CI)
//! };
//! assert_eq!(ur5.dof(), 6);
//! # }
//! ```

use std::path::PathBuf;
use std::process::Command;

/// The command that installs the package.
pub const INSTALL: &str = "python3 -m pip install --no-deps example-robot-data";

/// UR5, relative to the robots directory.
pub const UR5: &str = "ur_description/urdf/ur5_robot.urdf";
/// UFactory xArm7.
pub const XARM7: &str = "xarm_description/urdf/xarm7.urdf";
/// Kinova Jaco j2s6s200.
pub const KINOVA: &str = "kinova_description/robots/kinova.urdf";
/// Unitree Z1 (with its gripper joint).
pub const Z1: &str = "z1_description/urdf/z1.urdf";
/// Franka Panda with its two fingers (the second mimics the first).
pub const PANDA: &str = "panda_description/urdf/panda.urdf";
/// PAL Talos, reduced model (a humanoid tree: legs, torso, arms, head).
pub const TALOS_REDUCED: &str = "talos_data/robots/talos_reduced.urdf";
/// PAL Talos, full model with mimic-joint grippers.
pub const TALOS_FULL: &str = "talos_data/robots/talos_full_v2.urdf";

const FIND: &str = r#"
import os, site, sys
paths = site.getsitepackages() + [site.getusersitepackages()] + sys.path
for p in paths:
    d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
    if os.path.isdir(d):
        print(d)
        break
"#;

/// The installed `robots/` directory, if any: `EXAMPLE_ROBOT_DATA_ROBOTS` when set (`None`
/// if that is not a directory), else asked of `python3` (one process per call). Allocates.
pub fn robots_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("EXAMPLE_ROBOT_DATA_ROBOTS") {
        return Some(PathBuf::from(dir)).filter(|d| d.is_dir());
    }
    let out = Command::new("python3").args(["-c", FIND]).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    let dir = PathBuf::from(text.trim());
    (out.status.success() && !text.trim().is_empty() && dir.is_dir()).then_some(dir)
}

/// The path of one description (e.g. [`UR5`]) if the package is installed and has it (looked
/// up by [`robots_dir`] on every call).
pub fn find(relative: &str) -> Option<PathBuf> {
    robots_dir()
        .map(|d| d.join(relative))
        .filter(|p| p.is_file())
}

/// [`find`] under the workspace's one policy for a missing reference
/// (`mpc_traits::conformance::reference_tool::require`): the path when installed; `None` after
/// printing `SKIPPED` and [`INSTALL`] outside CI; a panic (a failed test) under `CI`. Looks
/// the directory up once, as [`find`] does.
#[cfg(feature = "testing")]
pub fn installed(relative: &str) -> Option<PathBuf> {
    use mpc_traits::conformance::reference_tool;
    let found = find(relative);
    let why = format!("example-robot-data's `{relative}` was not found, so this check did not run");
    if reference_tool::require(found.is_some(), &why, INSTALL) {
        found
    } else {
        None
    }
}

/// The model of an installed description (e.g. [`UR5`]) read with `options`, under the policy
/// of [`installed`] (`None` = skipped). Panics, naming the file, when the description is
/// installed but does not load: a test of a real arm must not pass without it.
#[cfg(feature = "testing")]
pub fn load(relative: &str, options: &crate::ChainOptions) -> Option<crate::RigidBodyModel> {
    let path = installed(relative)?;
    let chain = crate::Chain::from_urdf_file_with(&path, options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(crate::RigidBodyModel::new(chain))
}
