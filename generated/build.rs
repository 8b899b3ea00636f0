//! Generates one module per robot of the manifest into OUT_DIR, with a registry: a thin
//! caller of `udq_codegen::configure()`.
//!
//! The manifest is `../robots/robots.toml`, or the file named by `UDQ_ROBOTS` (a relative
//! path is taken from the workspace root).

use std::path::PathBuf;
use std::process::ExitCode;
use udq_codegen::MANIFEST_ENV;

fn main() -> ExitCode {
    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = crate_dir.parent().unwrap_or(&crate_dir).to_path_buf();
    println!("cargo:rerun-if-env-changed={MANIFEST_ENV}");
    println!("cargo:rerun-if-changed=build.rs");
    let manifest = match std::env::var_os(MANIFEST_ENV) {
        Some(p) if !p.is_empty() => workspace.join(PathBuf::from(p)),
        _ => workspace.join("robots").join("robots.toml"),
    };
    match udq_codegen::configure()
        .manifest(manifest)
        .registry(true)
        .compile()
    {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            // One clear line, no backtrace; cargo prints it under "--- stderr".
            println!("cargo:warning={e}");
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
