//! Building the C++ test programs of `tests/cpp/` against this build's static library.

use mpc_traits::conformance::reference_tool;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (the RRBot's URDF and configurations live there).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The static library cargo built with this test: `cargo test` leaves it in
/// `target/<profile>/deps/libmpc_capi-<hash>.a` without copying it up, so the newest one there
/// is this build's (it has the test-only fault injection, which the link then needs).
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let newest = std::fs::read_dir(deps)
        .expect("read deps")
        .filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("libmpc_capi-") && n.ends_with(".a")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok());
    newest.map(|e| e.path()).unwrap_or_else(|| {
        panic!(
            "no libmpc_capi-*.a in {}: the crate-type list must include staticlib",
            deps.display()
        )
    })
}

/// Whether `g++` runs, by the workspace's one reference-tool policy (a failure in CI, SKIPPED
/// with the install command elsewhere).
pub fn gxx_available() -> bool {
    reference_tool::require(
        reference_tool::program_runs("g++", &["--version"]),
        "g++ is not available, so the C++ test program did not run",
        "apt-get install g++",
    )
}

/// Compiles `tests/cpp/<name>.cpp` with `g++ -std=c++17 -Wall -Wextra -Werror` against the
/// header, the RRBot plant (`ros2/mpc_ros2_control/include/mpc_ros2_control/rrbot_plant.hpp`)
/// and the static library into `out_dir/<name>`.
pub fn build_program(name: &str, out_dir: &Path) -> PathBuf {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = out_dir.join(name);
    let status = Command::new("g++")
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O1"])
        .arg("-DMPC_CAPI_FAULT_INJECTION")
        .arg("-I")
        .arg(crate_dir.join("include"))
        // The RRBot plant, the ros2_control plugin's simulated hardware.
        .arg("-I")
        .arg(workspace().join("ros2/mpc_ros2_control/include"))
        .arg(crate_dir.join(format!("tests/cpp/{name}.cpp")))
        .arg(staticlib())
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .status()
        .expect("run g++");
    assert!(status.success(), "g++ failed to build {name}.cpp");
    exe
}

/// A fresh scratch directory for one test.
pub fn scratch_dir(what: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-capi-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
