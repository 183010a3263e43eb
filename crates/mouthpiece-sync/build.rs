//! Embeds the built-in models that exist at build time: `models/default.safetensors` (the live
//! lip-sync model), `models/offline.safetensors` (the offline one, for files) and
//! `models/phones.safetensors` (the transcript aligner's phone model).

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    for (file, cfg, env) in [
        ("default", "builtin_model", "MOUTHPIECE_BUILTIN_MODEL"),
        (
            "offline",
            "builtin_offline_model",
            "MOUTHPIECE_BUILTIN_OFFLINE_MODEL",
        ),
        (
            "phones",
            "builtin_phone_model",
            "MOUTHPIECE_BUILTIN_PHONE_MODEL",
        ),
    ] {
        let model = manifest.join(format!("../../models/{file}.safetensors"));
        println!("cargo:rerun-if-changed={}", model.display());
        println!("cargo::rustc-check-cfg=cfg({cfg})");
        if model.exists() {
            println!("cargo:rustc-cfg={cfg}");
            println!(
                "cargo:rustc-env={env}={}",
                model.canonicalize().unwrap().display()
            );
        }
    }
}
