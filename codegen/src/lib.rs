//! # udq-codegen
//!
//! Generates robot-specific, allocation-free Rust for the kinematics and dynamics of a
//! serial arm from its URDF, at build time, the way prost-build does for protobuf. In
//! your crate's `build.rs`:
//!
//! ```no_run
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     udq_codegen::configure()
//!         .robot("my_arm", "urdf/my_arm.urdf", "base_link", "tool0") // paths relative to CARGO_MANIFEST_DIR
//!         .manifest("robots.toml")                                    // optional, more robots
//!         .compile()?;                                                // writes OUT_DIR/my_arm.rs, rerun-if-changed lines
//!     Ok(())
//! }
//! ```
//!
//! and in `src/lib.rs` (or `main.rs`):
//!
//! ```ignore
//! pub mod my_arm {
//!     include!(concat!(env!("OUT_DIR"), "/my_arm.rs"));
//! }
//! ```
//!
//! with `udq-runtime` as a dependency and `udq-codegen` as a build dependency. The module
//! then holds, for that one chain:
//!
//! - straight-line functions generic over `udq_runtime::Scalar`, one per entry of
//!   `udq_runtime::FUNCTIONS` (`fk`, `jacobian`, ..., `mass_matrix_inverse`) (no
//!   loops, no allocation, no indexing that can fail, no panics; `aba_derivatives` ends
//!   with one call to the runtime's dense `-M^-1 D` product, its
//!   `udq_runtime::functions::Epilogue`);
//! - `DOF`, `JOINT_NAMES`, `JOINT_KINDS`, `JOINT_LIMITS`, the operation counts, and `MODEL`,
//!   the constant chain model (`udq_runtime::ChainModel::from_const(&my_arm::MODEL)` gives
//!   the generic path the same chain without reading the URDF);
//! - `Robot`, which implements `udq_runtime::Kinodynamics`, so the controllers of
//!   `udq_runtime::control` run on it: `ResolvedAcceleration::new(my_arm::Robot, law, ..)`.
//!
//! Options: [`Builder::out_dir`], [`Builder::runtime_crate`] (the path generated code names
//! the runtime by), [`Builder::snap_angles`] (exact quarter turns for URDFs that write
//! them short), [`Builder::gravity`] (a gravity other than `(0, 0, -9.81)` in the base
//! frame, for a wall- or ceiling-mounted arm), [`Builder::registry`] (a `ROBOTS` table and `with_robot` for choosing a
//! robot by name at run time). Errors are [`BuildError`]s that name the robot and the
//! file. The output is reproducible: no absolute path is written into it, so the same URDF
//! gives byte-identical modules wherever the crate is built.
//!
//! How it works: the runtime's own generic algorithms run on a symbolic scalar ([`Sym`])
//! with the robot's URDF constants, which unrolls every loop and folds every structural
//! zero; the resulting expression graph is emitted as pretty-printed Rust.

pub mod builder;
pub mod emit;
pub mod graph;
pub mod manifest;
pub mod module;
pub mod sym;
pub mod trace;

pub use builder::{configure, BuildError, Builder, CompiledRobot, LARGE_CHAIN_DOF};
pub use graph::{Graph, InputKind, Node, OpCount};
pub use manifest::{Manifest, ManifestError, RobotEntry, MANIFEST_ENV};
pub use module::{
    generate_module, generate_module_with, sha256_hex, CodegenError, Generated, ModuleOptions,
    RobotSpec,
};
pub use sym::{Sym, Trace};
