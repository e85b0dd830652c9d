//! The committed C header is what cbindgen makes of the crate now: this test regenerates it
//! and fails when `include/mpc_capi.h` is stale (set `MPC_CAPI_UPDATE_HEADER=1` to rewrite it).

use std::path::Path;

#[test]
fn committed_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = dir.join("include/mpc_capi.h");
    if std::env::var_os("MPC_CAPI_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} is stale: regenerate it with `MPC_CAPI_UPDATE_HEADER=1 cargo test -p mpc-capi --test header` and commit it",
        path.display()
    );
}
