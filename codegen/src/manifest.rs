//! The robot manifest (`robots/robots.toml`): which URDF chains to generate, by name.
//!
//! ```toml
//! [[robot]]
//! name = "baxter_right"   # module / --robot name
//! urdf = "baxter.urdf"    # relative to this manifest
//! base = "base"
//! tip  = "right_hand_link"
//! snap_angles = 1e-9      # optional: rpy angles this close to a multiple of pi/2 are exact
//! gravity = [0.0, 9.81, 0.0]  # optional: m/s^2 in the base frame (default [0, 0, -9.81])
//! ```

use serde::Deserialize;
use std::path::{Path, PathBuf};
use udq_runtime::model::{
    chain_from_urdf_file_with, check_gravity, ChainModel, ModelError, UrdfOptions,
};

/// The environment variable that points this workspace's build (`udq-generated`) at
/// another manifest.
pub const MANIFEST_ENV: &str = "UDQ_ROBOTS";

/// One robot to generate: a `[[robot]]` entry, or a builder's `.robot(..)`.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotEntry {
    /// Module and robot name (a lower-case identifier).
    pub name: String,
    /// The URDF, resolved (against the manifest's folder, or the crate's).
    pub urdf: PathBuf,
    /// The URDF as the generated code names it: relative to the manifest (or crate), with
    /// `/` separators, so that the output does not depend on where the checkout is.
    pub urdf_display: String,
    pub base: String,
    pub tip: String,
    /// Rpy angles within this distance (rad) of a multiple of pi/2 are taken as exactly
    /// that multiple (off when `None`; see [`UrdfOptions::snap_angles`]).
    pub snap_angles: Option<f64>,
    /// The gravity acceleration in the base frame, m/s^2 (`None`: `(0, 0, -9.81)`; see
    /// [`UrdfOptions::gravity`]): a constant of the generated code.
    pub gravity: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: String,
    urdf: PathBuf,
    base: String,
    tip: String,
    #[serde(default)]
    snap_angles: Option<f64>,
    #[serde(default)]
    gravity: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    #[serde(default)]
    robot: Vec<RawEntry>,
}

/// A manifest problem, naming the file and (where there is one) the robot entry.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    #[error("cannot read robot manifest {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("robot manifest {path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("robot manifest {path}, robot '{robot}': {message}")]
    Entry {
        path: PathBuf,
        robot: String,
        message: String,
    },
    #[error("robot manifest {path}, robot '{robot}' ({urdf}): {source}")]
    Model {
        path: PathBuf,
        robot: String,
        urdf: PathBuf,
        #[source]
        source: Box<ModelError>,
    },
}

/// A parsed manifest.
#[derive(Clone, Debug)]
pub struct Manifest {
    pub path: PathBuf,
    pub robots: Vec<RobotEntry>,
}

/// A path for generated code: `/`-separated; an absolute one reduced to its file name, so
/// that no machine's directory layout ends up in the output.
pub(crate) fn display_relative(p: &Path) -> String {
    if p.is_absolute() {
        return p
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
    }
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// A snapping tolerance must be finite, non-negative and well below a quarter turn.
pub(crate) fn check_snap(t: f64) -> Result<(), String> {
    if t.is_finite() && (0.0..=1e-3).contains(&t) {
        Ok(())
    } else {
        Err(format!(
            "snap_angles = {t}: must be between 0 and 1e-3 rad (it is a rounding tolerance)"
        ))
    }
}

pub(crate) fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some('a'..='z' | '_'))
        && c.all(|ch| matches!(ch, 'a'..='z' | '0'..='9' | '_'))
        && s != "_"
}

impl Manifest {
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ManifestError> {
        let path = path.as_ref().to_path_buf();
        let text = std::fs::read_to_string(&path).map_err(|source| ManifestError::Io {
            path: path.clone(),
            source,
        })?;
        Self::parse(&text, &path)
    }

    /// Parses manifest text; URDF paths are resolved against `path`'s folder.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ManifestError> {
        let raw: RawManifest = toml::from_str(text).map_err(|e| ManifestError::Invalid {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut robots: Vec<RobotEntry> = Vec::with_capacity(raw.robot.len());
        for r in raw.robot {
            let entry_err = |message: String| ManifestError::Entry {
                path: path.to_path_buf(),
                robot: r.name.clone(),
                message,
            };
            if !is_identifier(&r.name) {
                return Err(entry_err(
                    "a robot name must be a lower-case identifier ([a-z_][a-z0-9_]*)".into(),
                ));
            }
            if robots.iter().any(|e| e.name == r.name) {
                return Err(entry_err("the name is used by an earlier entry".into()));
            }
            if let Some(t) = r.snap_angles {
                check_snap(t).map_err(entry_err)?;
            }
            if let Some(g) = r.gravity {
                check_gravity(g).map_err(|e| entry_err(e.to_string()))?;
            }
            robots.push(RobotEntry {
                urdf: dir.join(&r.urdf),
                urdf_display: display_relative(&r.urdf),
                name: r.name,
                base: r.base,
                tip: r.tip,
                snap_angles: r.snap_angles,
                gravity: r.gravity,
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            robots,
        })
    }

    pub fn get(&self, name: &str) -> Option<&RobotEntry> {
        self.robots.iter().find(|r| r.name == name)
    }

    /// Loads the chain model of one entry (with its `snap_angles`).
    pub fn load_model(&self, entry: &RobotEntry) -> Result<ChainModel, ManifestError> {
        entry.load_model().map_err(|source| ManifestError::Model {
            path: self.path.clone(),
            robot: entry.name.clone(),
            urdf: entry.urdf.clone(),
            source: Box::new(source),
        })
    }
}

impl RobotEntry {
    /// Reads the entry's chain from its URDF, with its angle snapping and gravity.
    pub fn load_model(&self) -> Result<ChainModel, ModelError> {
        chain_from_urdf_file_with(
            &self.urdf,
            &self.base,
            &self.tip,
            &UrdfOptions {
                snap_angles: self.snap_angles,
                gravity: self.gravity,
                ..UrdfOptions::default()
            },
        )
    }
}
