//! # udq
//!
//! Task-space control of serial robot arms with unit dual quaternions. This crate is the
//! `udq` command line and the glue above the runtime: reading and writing reference case
//! files, and (re-exported) the runtime itself.

pub mod bound_sweep;
pub mod calibrate;
pub mod cases;
pub mod crosscheck;
pub mod experiment;
pub mod laws;
pub mod paper;
pub mod plots;
pub mod sweep;
pub mod track;
pub mod tune;

pub use udq_codegen as codegen;
pub use udq_generated as generated;
pub use udq_runtime as runtime;

/// A generated robot's registry entry and the generic model of the same chain, from the
/// constant model compiled into its module (no file is read).
pub fn generated_robot(
    name: &str,
) -> anyhow::Result<(&'static udq_generated::RobotInfo, udq_runtime::ChainModel)> {
    let info = udq_generated::info(name)?;
    Ok((info, (info.model)()))
}
