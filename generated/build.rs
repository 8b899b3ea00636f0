//! Generates one module per robot of the manifest into OUT_DIR (prost-build style).
//!
//! The manifest is `../robots/robots.toml`, or the file named by `UDQ_ROBOTS` (a relative
//! path is taken from the workspace root). Every URDF it names is a rerun trigger.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use udq_runtime::{Manifest, MANIFEST_ENV};

fn fail(msg: String) -> ExitCode {
    // One clear line, no backtrace; cargo prints it under "--- stderr".
    println!("cargo:warning={msg}");
    eprintln!("error: {msg}");
    ExitCode::FAILURE
}

fn main() -> ExitCode {
    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = crate_dir.parent().unwrap_or(&crate_dir).to_path_buf();
    println!("cargo:rerun-if-env-changed={MANIFEST_ENV}");
    println!("cargo:rerun-if-changed=build.rs");
    let manifest_path = match std::env::var_os(MANIFEST_ENV) {
        Some(p) if !p.is_empty() => {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                workspace.join(p)
            }
        }
        _ => workspace.join("robots").join("robots.toml"),
    };
    println!("cargo:rerun-if-changed={}", manifest_path.display());
    let manifest = match Manifest::load(&manifest_path) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    let mut registry = String::new();
    let mut entries = String::new();
    let mut arms = String::new();
    for entry in &manifest.robots {
        println!("cargo:rerun-if-changed={}", entry.urdf.display());
        let text = match std::fs::read_to_string(&entry.urdf) {
            Ok(t) => t,
            Err(e) => {
                return fail(format!(
                    "robot manifest {}, robot '{}': cannot read URDF {}: {e}",
                    manifest.path.display(),
                    entry.name,
                    entry.urdf.display()
                ))
            }
        };
        let model = match manifest.load_model(entry) {
            Ok(m) => m,
            Err(e) => return fail(e.to_string()),
        };
        let spec = udq_codegen::RobotSpec {
            name: entry.name.clone(),
            urdf_display: display_path(&entry.urdf),
            urdf_text: text,
            base: entry.base.clone(),
            tip: entry.tip.clone(),
        };
        let generated = match udq_codegen::generate_module(&spec, &model) {
            Ok(g) => g,
            Err(e) => return fail(format!("robot '{}': {e}", entry.name)),
        };
        let file = out_dir.join(format!("{}.rs", entry.name));
        if let Err(e) = std::fs::write(&file, generated.code) {
            return fail(format!("cannot write {}: {e}", file.display()));
        }
        let name = &entry.name;
        let _ = writeln!(
            registry,
            "#[doc = \"Generated from `{}` ({} -> {}).\"]\n#[allow(clippy::all)]\npub mod {name} {{ include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\")); }}",
            display_path(&entry.urdf).replace('\\', "/"),
            entry.base,
            entry.tip
        );
        let _ = writeln!(arms, "        \"{name}\" => Ok(f.call({name}::Robot)),");
        let _ = writeln!(
            entries,
            "    RobotInfo {{ name: {name}::NAME, urdf: {name}::URDF, base: {name}::BASE, tip: {name}::TIP, dof: {name}::DOF, joint_names: &{name}::JOINT_NAMES, op_counts: &{name}::OP_COUNTS, make: || Box::new({name}::Robot) }},"
        );
    }
    let _ = writeln!(
        registry,
        "/// Every generated robot, in manifest order.\npub static ROBOTS: &[RobotInfo] = &[\n{entries}];"
    );
    let _ = writeln!(
        registry,
        "/// Runs `f` on the generated robot `name` with its own type (no dynamic dispatch).\n\
         pub fn with_robot<F: RobotFn>(name: &str, f: F) -> Result<F::Output, UnknownRobot> {{\n\
         \x20   let _ = &f;\n\
         \x20   match name {{\n{arms}        _ => Err(UnknownRobot {{ name: name.to_string(), known: names() }}),\n    }}\n}}"
    );
    let reg = out_dir.join("registry.rs");
    if let Err(e) = std::fs::write(&reg, registry) {
        return fail(format!("cannot write {}: {e}", reg.display()));
    }
    ExitCode::SUCCESS
}

fn display_path(p: &Path) -> String {
    p.canonicalize()
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}
