//! The prost-build style entry point: [`configure`] a [`Builder`] in your `build.rs`, name
//! your robots (one by one or through a manifest), and [`Builder::compile`] writes one
//! module per robot into `OUT_DIR` and tells cargo when to run again.

use crate::manifest::RobotEntry;
use crate::manifest::{check_snap, display_relative, is_identifier, Manifest, ManifestError};
use crate::module::{generate_module_with, ModuleOptions, RobotSpec};
use crate::OpCount;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Above this many joints the builder warns: generated code for longer chains grows
/// faster than it pays back (see the README's scaling table).
pub const LARGE_CHAIN_DOF: usize = 12;

/// Why [`Builder::compile`] failed. Each variant names the robot and the file involved.
///
/// Its `Debug` is its message (as `anyhow`'s is), so that the usual build script,
/// `fn main() -> Result<(), Box<dyn std::error::Error>>` with `.compile()?`, fails with one
/// readable line, `Error: robot 'ur5' (urdf/ur5.urdf): the tip link 'tool_0' is not
/// defined in the URDF (did you mean 'tool0'? its 11 links: ...)`, and not a dump of the
/// variant's fields. Match on the variants
/// for the structure.
#[derive(thiserror::Error)]
pub enum BuildError {
    #[error("{var} is not set (run the builder from a build script, or set .out_dir(..))")]
    Env { var: &'static str },
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    #[error("robot '{robot}': {message}")]
    Robot { robot: String, message: String },
    #[error("robot '{robot}': cannot read URDF {path}: {source}")]
    ReadUrdf {
        robot: String,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("robot '{robot}' ({path}): {source}")]
    Model {
        robot: String,
        path: PathBuf,
        #[source]
        source: Box<udq_runtime::ModelError>,
    },
    #[error("robot '{robot}': {source}")]
    Codegen {
        robot: String,
        #[source]
        source: crate::CodegenError,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl std::fmt::Debug for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
    }
}

/// One module the builder wrote (or would write).
#[derive(Clone, Debug)]
pub struct CompiledRobot {
    pub name: String,
    /// Where the module was written ([`Builder::compile`]); empty from
    /// [`Builder::generate`].
    pub file: PathBuf,
    pub dof: usize,
    /// The pretty-printed module.
    pub code: String,
    pub op_counts: Vec<(&'static str, OpCount)>,
}

/// Configures code generation; made by [`configure`].
#[derive(Clone, Debug)]
pub struct Builder {
    robots: Vec<PendingRobot>,
    manifests: Vec<PathBuf>,
    out_dir: Option<PathBuf>,
    base_dir: Option<PathBuf>,
    runtime_crate: String,
    snap_angles: Option<f64>,
    gravity: Option<[f64; 3]>,
    registry: bool,
    rerun: bool,
    fma_kernels: bool,
}

#[derive(Clone, Debug)]
struct PendingRobot {
    name: String,
    urdf: PathBuf,
    base: String,
    tip: String,
}

/// A new [`Builder`]: no robots, modules to `OUT_DIR`, the runtime crate named
/// `udq_runtime`, no angle snapping, no registry, `cargo:rerun-if-changed` lines on.
pub fn configure() -> Builder {
    Builder {
        robots: Vec::new(),
        manifests: Vec::new(),
        out_dir: None,
        base_dir: None,
        runtime_crate: "udq_runtime".into(),
        snap_angles: None,
        gravity: None,
        registry: false,
        rerun: true,
        fma_kernels: true,
    }
}

impl Builder {
    /// A robot: the chain `base -> tip` of the URDF `urdf` (relative paths are taken from
    /// the crate's folder, `CARGO_MANIFEST_DIR`), generated as module `name` (a lower-case
    /// identifier) into `OUT_DIR/name.rs`.
    pub fn robot(
        mut self,
        name: impl Into<String>,
        urdf: impl AsRef<Path>,
        base: impl Into<String>,
        tip: impl Into<String>,
    ) -> Self {
        self.robots.push(PendingRobot {
            name: name.into(),
            urdf: urdf.as_ref().to_path_buf(),
            base: base.into(),
            tip: tip.into(),
        });
        self
    }

    /// Every robot of a manifest (`[[robot]]` entries with `name`, `urdf` relative to the
    /// manifest, `base`, `tip` and an optional `snap_angles`), after those named by
    /// [`Self::robot`]. A relative manifest path is taken from the crate's folder.
    pub fn manifest(mut self, path: impl AsRef<Path>) -> Self {
        self.manifests.push(path.as_ref().to_path_buf());
        self
    }

    /// Where the modules go (default: `OUT_DIR`).
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// The folder relative paths are taken from (default: `CARGO_MANIFEST_DIR`, else the
    /// current directory).
    pub fn base_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.base_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// The path by which generated code names the runtime crate (default `udq_runtime`;
    /// `::udq::runtime` for a crate that depends on `udq` only).
    pub fn runtime_crate(mut self, path: impl Into<String>) -> Self {
        self.runtime_crate = path.into();
        self
    }

    /// Take every URDF rpy angle within `tol` rad of a multiple of pi/2 as exactly that
    /// multiple, for every robot that does not set its own `snap_angles` in a manifest.
    /// Off by default: it changes the model (Baxter: by up to 5e-12 rad per joint frame)
    /// to give the generator exact zeros to fold.
    pub fn snap_angles(mut self, tol: f64) -> Self {
        self.snap_angles = Some(tol);
        self
    }

    /// The gravity acceleration in the base frame, m/s^2, for every robot that does not
    /// set its own `gravity` in a manifest (default `[0, 0, -9.81]`: the base's z axis
    /// up). A constant of the generated code: an arm on a wall (`[0, 9.81, 0]`, say), a
    /// ceiling (`[0, 0, 9.81]`) or a tilted base. Every component must be finite.
    pub fn gravity(mut self, gravity: [f64; 3]) -> Self {
        self.gravity = Some(gravity);
        self
    }

    /// Also write `OUT_DIR/registry.rs`: a module per robot (`pub mod NAME { include!(..) }`),
    /// `pub static ROBOTS: &[RobotInfo]` and `pub fn with_robot(name, f)` (static dispatch
    /// on a robot chosen by name). Include it once, at a crate's top level.
    pub fn registry(mut self, on: bool) -> Self {
        self.registry = on;
        self
    }

    /// Also compile every function for AVX2 + FMA in a build without FMA (default on):
    /// a default build (no `target-cpu` flag) then calls those kernels where the CPU has
    /// the features, so its single calls fuse their products as a native build does
    /// (1.2-1.5x faster on baxter_right, docs/generator.md). They cost build time (a
    /// release build of the workspace's four arms: 204 s against 168 s without, on 2
    /// cores, measured before the `f64` instances moved out of `eval`; docs/speed.md has
    /// the present figures); off, the module has only the plain scalar code and the lane
    /// kernels.
    pub fn fma_kernels(mut self, on: bool) -> Self {
        self.fma_kernels = on;
        self
    }

    /// Print `cargo:rerun-if-changed` for every URDF and manifest read (default on).
    pub fn emit_rerun_if_changed(mut self, on: bool) -> Self {
        self.rerun = on;
        self
    }

    fn base(&self) -> PathBuf {
        self.base_dir
            .clone()
            .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR").map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from("."))
    }

    /// Every robot to generate, resolved: those of [`Self::robot`], then each manifest's.
    pub fn entries(&self) -> Result<Vec<RobotEntry>, BuildError> {
        let base = self.base();
        if let Some(t) = self.snap_angles {
            check_snap(t).map_err(|message| BuildError::Robot {
                robot: "(all)".into(),
                message,
            })?;
        }
        if let Some(g) = self.gravity {
            udq_runtime::model::check_gravity(g).map_err(|e| BuildError::Robot {
                robot: "(all)".into(),
                message: e.to_string(),
            })?;
        }
        let mut out: Vec<RobotEntry> = Vec::new();
        for r in &self.robots {
            let err = |message: String| BuildError::Robot {
                robot: r.name.clone(),
                message,
            };
            if !is_identifier(&r.name) {
                return Err(err(
                    "a robot name must be a lower-case identifier ([a-z_][a-z0-9_]*)".into(),
                ));
            }
            out.push(RobotEntry {
                name: r.name.clone(),
                urdf: base.join(&r.urdf),
                urdf_display: display_relative(&r.urdf),
                base: r.base.clone(),
                tip: r.tip.clone(),
                snap_angles: self.snap_angles,
                gravity: self.gravity,
            });
        }
        for m in &self.manifests {
            let path = base.join(m);
            if self.rerun {
                println!("cargo:rerun-if-changed={}", path.display());
            }
            let manifest = Manifest::load(&path)?;
            for mut e in manifest.robots {
                e.snap_angles = e.snap_angles.or(self.snap_angles);
                e.gravity = e.gravity.or(self.gravity);
                out.push(e);
            }
        }
        for (i, e) in out.iter().enumerate() {
            if out[..i].iter().any(|o| o.name == e.name) {
                return Err(BuildError::Robot {
                    robot: e.name.clone(),
                    message: "two robots have this name".into(),
                });
            }
        }
        Ok(out)
    }

    /// Generates every module without writing anything.
    pub fn generate(&self) -> Result<Vec<CompiledRobot>, BuildError> {
        let opts = ModuleOptions {
            runtime_crate: self.runtime_crate.clone(),
            fma_kernels: self.fma_kernels,
        };
        let mut out = Vec::new();
        for e in self.entries()? {
            if self.rerun {
                println!("cargo:rerun-if-changed={}", e.urdf.display());
            }
            let text = std::fs::read_to_string(&e.urdf).map_err(|source| BuildError::ReadUrdf {
                robot: e.name.clone(),
                path: e.urdf.clone(),
                source,
            })?;
            let model = e.load_model().map_err(|source| BuildError::Model {
                robot: e.name.clone(),
                path: e.urdf.clone(),
                source: Box::new(source),
            })?;
            if model.dof() > LARGE_CHAIN_DOF {
                let msg = format!(
                    "robot '{}' has {} joints: above {LARGE_CHAIN_DOF}, generated code compiles slowly and gains little over the generic path (README, \"How it scales\")",
                    e.name,
                    model.dof()
                );
                if std::env::var_os("OUT_DIR").is_some() {
                    println!("cargo:warning={msg}");
                } else {
                    eprintln!("warning: {msg}");
                }
            }
            // with snapping, the chain as written too, for the module's comparison data
            let as_written = match e.snap_angles {
                Some(_) => Some(
                    RobotEntry {
                        snap_angles: None,
                        ..e.clone()
                    }
                    .load_model()
                    .map_err(|source| BuildError::Model {
                        robot: e.name.clone(),
                        path: e.urdf.clone(),
                        source: Box::new(source),
                    })?,
                ),
                None => None,
            };
            let spec = RobotSpec {
                name: e.name.clone(),
                urdf_display: e.urdf_display.clone(),
                urdf_text: text,
                snap_angles: e.snap_angles,
            };
            let g =
                generate_module_with(&spec, &model, as_written.as_ref(), &opts).map_err(|c| {
                    BuildError::Codegen {
                        robot: e.name.clone(),
                        source: c,
                    }
                })?;
            out.push(CompiledRobot {
                name: e.name,
                file: PathBuf::new(),
                dof: model.dof(),
                code: g.code,
                op_counts: g.op_counts,
            });
        }
        Ok(out)
    }

    /// Generates and writes every module (and the registry, if asked for); returns what
    /// it wrote.
    pub fn compile(self) -> Result<Vec<CompiledRobot>, BuildError> {
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(BuildError::Env { var: "OUT_DIR" })?,
        };
        let mut robots = self.generate()?;
        for r in &mut robots {
            r.file = dir.join(format!("{}.rs", r.name));
            write_if_changed(&r.file, &r.code)?;
        }
        if self.registry {
            let reg = registry_code(&robots, &self.runtime_crate);
            write_if_changed(&dir.join("registry.rs"), &reg)?;
        }
        Ok(robots)
    }
}

/// Writes `text` unless the file already holds it (so that an unchanged module does not
/// make cargo recompile its crate).
fn write_if_changed(path: &Path, text: &str) -> Result<(), BuildError> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    std::fs::write(path, text).map_err(|source| BuildError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The registry: the modules, `ROBOTS` and `with_robot`.
fn registry_code(robots: &[CompiledRobot], rt: &str) -> String {
    let mut s = String::from("// @generated by udq-codegen: the registry of generated robots.\n\n");
    let mut entries = String::new();
    let mut arms = String::new();
    for r in robots {
        let name = &r.name;
        let _ = writeln!(
            s,
            "#[allow(clippy::all)]\npub mod {name} {{ include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\")); }}"
        );
        let _ = writeln!(
            entries,
            "    {rt}::registry::RobotInfo {{ name: {name}::NAME, urdf: {name}::URDF, urdf_sha256: {name}::URDF_SHA256, base: {name}::BASE, tip: {name}::TIP, dof: {name}::DOF, joint_names: &{name}::JOINT_NAMES, op_counts: &{name}::OP_COUNTS, make: || Box::new({name}::Robot), model: || {rt}::ChainModel::from_const(&{name}::MODEL), snap_angles: {name}::SNAP_ANGLES, model_as_written: &{name}::MODEL_AS_WRITTEN, op_counts_as_written: match &{name}::OP_COUNTS_AS_WRITTEN {{ Some(c) => Some(c), None => None }} }},"
        );
        let _ = writeln!(arms, "        \"{name}\" => Ok(f.call({name}::Robot)),");
    }
    let _ = writeln!(
        s,
        "/// Every generated robot, in the order they were configured.\npub static ROBOTS: &[{rt}::registry::RobotInfo] = &[\n{entries}];"
    );
    let _ = writeln!(
        s,
        "/// Runs `f` on the generated robot `name` with its own type (no dynamic dispatch).\n\
         pub fn with_robot<F: {rt}::registry::RobotFn>(name: &str, f: F) -> Result<F::Output, {rt}::registry::UnknownRobot> {{\n\
         \x20   let _ = &f;\n\
         \x20   match name {{\n{arms}        _ => Err({rt}::registry::UnknownRobot {{ name: name.to_string(), known: ROBOTS.iter().map(|r| r.name).collect() }}),\n    }}\n}}"
    );
    s
}
