//! The committed header is what cbindgen generates from the crate now: a
//! change of the ABI that is not in `include/hitl_formation.h` fails here.
//! A test rather than a build script, so that building the library (for
//! firmware too) never runs cbindgen; `HITL_WRITE_HEADER=1 cargo test -p
//! hitl-formation-c --test header` rewrites the header.

use std::path::Path;

#[test]
fn committed_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let fresh = String::from_utf8(fresh).expect("the header is UTF-8");
    let path = dir.join("include").join("hitl_formation.h");
    if std::env::var_os("HITL_WRITE_HEADER").is_some() {
        std::fs::write(&path, &fresh).expect("write the header");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/hitl_formation.h is not what cbindgen generates now: rerun with \
         HITL_WRITE_HEADER=1 and commit the result"
    );
}
