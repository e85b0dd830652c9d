//! The reference tables in docs/ are generated from the single sources of truth (the
//! parameter table, the diagnostics layout). This test fails when they drift; run it with
//! `MPC_BLESS=1` to rewrite the generated parts.

use std::path::PathBuf;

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
