//! `include/mouthpiece.h` is what cbindgen generates from the sources today.
//!
//! Regenerate it with `MOUTHPIECE_BLESS=1 cargo test --release -p mouthpiece-capi --test header`.

use std::path::Path;

#[test]
fn checked_in_header_is_current() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("cbindgen.toml is readable");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let header = crate_dir.join("include/mouthpiece.h");
    if std::env::var_os("MOUTHPIECE_BLESS").is_some() {
        std::fs::write(&header, &generated).expect("include/mouthpiece.h is writable");
        return;
    }
    let checked_in = std::fs::read(&header).unwrap_or_default();
    assert!(
        checked_in == generated,
        "{} is stale: regenerate it with MOUTHPIECE_BLESS=1 cargo test --release -p \
         mouthpiece-capi --test header",
        header.display()
    );
}
