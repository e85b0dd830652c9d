//! The reference tables in docs/ are generated from the single sources of truth (the
//! parameter table, the diagnostics layout, the workspace's manifests). This test fails when
//! they drift; run it with `MPC_BLESS=1` to rewrite the generated parts.

use std::path::PathBuf;
use std::process::Command;

const BEGIN: &str = "<!-- BEGIN GENERATED: do not edit, see tests/tests/docs_current.rs -->\n";
const END: &str = "<!-- END GENERATED -->";

fn check(file: &str, generated: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../docs")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (Some(b), Some(e)) = (text.find(BEGIN), text.find(END)) else {
        panic!("{} has no generated section markers", path.display());
    };
    let current = &text[b + BEGIN.len()..e];
    if current != generated {
        if std::env::var_os("MPC_BLESS").is_some() {
            let new = format!("{}{BEGIN}{generated}{}", &text[..b], &text[e..]);
            std::fs::write(&path, new).unwrap();
        } else {
            panic!(
                "{} is out of date: run `MPC_BLESS=1 cargo test -p mpc-tests --test docs_current`",
                path.display()
            );
        }
    }
}

#[test]
fn configuration_reference_is_current() {
    check(
        "configuration.md",
        &mpc_controller::parameter_reference_markdown(),
    );
}

#[test]
fn diagnostics_reference_is_current() {
    let mut s = mpc_controller::diagnostics_reference_markdown(4, 2);
    s.push('\n');
    s.push_str(&mpc_controller::diagnostics_reference_markdown(8, 4));
    check("diagnostics.md", &s);
}

/// Every workspace crate with the workspace crates it depends on directly (normal
/// dependencies; optional ones marked with the feature that enables them), from `cargo
/// metadata`, sorted by name.
fn workspace_dependencies_markdown() -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("cargo metadata JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: Vec<&str> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("a package name"))
        .collect();
    let mut rows: Vec<(String, String)> = packages
        .iter()
        .map(|p| {
            let features = p["features"].as_object().expect("features");
            let deps: Vec<String> = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].is_null())
                .filter_map(|d| {
                    let name = d["name"].as_str().expect("a dependency name");
                    if !names.contains(&name) {
                        return None;
                    }
                    if d["optional"].as_bool() != Some(true) {
                        return Some(format!("`{name}`"));
                    }
                    // The features that enable it (`dep:name`, `name/feature` or `name`).
                    let mut by: Vec<&str> = features
                        .iter()
                        .filter(|(_, enables)| {
                            enables.as_array().expect("feature list").iter().any(|e| {
                                let e = e.as_str().expect("a feature entry");
                                e == format!("dep:{name}")
                                    || e == name
                                    || e.starts_with(&format!("{name}/"))
                            })
                        })
                        .map(|(f, _)| f.as_str())
                        .collect();
                    by.sort_unstable();
                    Some(format!("`{name}` ({})", by.join(", ")))
                })
                .collect();
            let name = p["name"].as_str().expect("a package name").to_string();
            let deps = if deps.is_empty() {
                "—".to_string()
            } else {
                deps.join(", ")
            };
            (name, deps)
        })
        .collect();
    rows.sort();
    let mut s = String::from(
        "| crate | workspace crates it depends on (normal dependencies; optional: (features)) |\n|---|---|\n",
    );
    for (name, deps) in rows {
        s.push_str(&format!("| `{name}` | {deps} |\n"));
    }
    s
}

#[test]
fn architecture_dependency_table_is_current() {
    check("architecture.md", &workspace_dependencies_markdown());
}
