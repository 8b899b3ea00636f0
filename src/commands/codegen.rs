//! `udq codegen`: the robot-specific module for any URDF chain, outside the build.

use super::parse_vec3;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct CodegenArgs {
    #[arg(long)]
    pub(crate) urdf: PathBuf,
    #[arg(long)]
    pub(crate) base: String,
    #[arg(long)]
    pub(crate) tip: String,
    /// Module name [default: the URDF file stem].
    #[arg(long)]
    pub(crate) name: Option<String>,
    /// Output file [default: standard output].
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Take rpy angles within this distance (rad) of a multiple of pi/2 as exact.
    #[arg(long)]
    pub(crate) snap_angles: Option<f64>,
    /// The path by which the generated code names the runtime crate.
    #[arg(long, default_value = "udq_runtime")]
    pub(crate) runtime_crate: String,
    /// Gravity in the base frame, m/s^2 [default: 0,0,-9.81], built into the code.
    #[arg(long, value_name = "GX,GY,GZ", allow_hyphen_values = true, value_parser = parse_vec3)]
    pub(crate) gravity: Option<[f64; 3]>,
}

pub(crate) fn run_codegen(a: &CodegenArgs) -> Result<()> {
    let name = a.name.clone().unwrap_or_else(|| {
        a.urdf
            .file_stem()
            .map(|s| {
                s.to_string_lossy()
                    .replace(['-', '.', ' '], "_")
                    .to_lowercase()
            })
            .unwrap_or_else(|| "robot".into())
    });
    let cwd = std::env::current_dir().context("the current directory")?;
    let mut b = udq::codegen::configure()
        .base_dir(cwd)
        .robot(name, &a.urdf, &a.base, &a.tip)
        .runtime_crate(&a.runtime_crate)
        .emit_rerun_if_changed(false);
    if let Some(t) = a.snap_angles {
        b = b.snap_angles(t);
    }
    if let Some(g) = a.gravity {
        b = b.gravity(g);
    }
    let g = b.generate()?;
    let code = &g[0].code;
    match &a.out {
        Some(p) => {
            std::fs::write(p, code).with_context(|| format!("cannot write {}", p.display()))?;
            eprintln!("wrote {} ({} lines)", p.display(), code.lines().count());
            Ok(())
        }
        None => {
            print!("{code}");
            Ok(())
        }
    }
}
