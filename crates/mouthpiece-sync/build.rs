//! Embeds the default model when `models/default.safetensors` exists at build time.

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let model = manifest.join("../../models/default.safetensors");
    println!("cargo:rerun-if-changed={}", model.display());
    println!("cargo::rustc-check-cfg=cfg(builtin_model)");
    if model.exists() {
        println!("cargo:rustc-cfg=builtin_model");
        println!(
            "cargo:rustc-env=MOUTHPIECE_BUILTIN_MODEL={}",
            model.canonicalize().unwrap().display()
        );
    }
}
