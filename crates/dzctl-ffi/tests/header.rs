//! The committed header `include/dzctl.h` is what cbindgen generates from the crate today.
//! `DZCTL_BLESS=1 cargo test -p dzctl-ffi --test header` rewrites it.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let fresh = String::from_utf8(fresh).expect("header is UTF-8");
    let path = dir.join("../../include/dzctl.h");
    if std::env::var_os("DZCTL_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write include/dzctl.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/dzctl.h is out of date with crates/dzctl-ffi/src/lib.rs; regenerate it with \
         `DZCTL_BLESS=1 cargo test -p dzctl-ffi --test header` and commit it"
    );
}
