//! The robot manifest (`robots/robots.toml`): which URDF chains udq knows by name.
//!
//! ```toml
//! [[robot]]
//! name = "baxter_right"   # module / --robot name
//! urdf = "baxter.urdf"    # relative to this manifest
//! base = "base"
//! tip  = "right_hand_link"
//! ```

use crate::model::{chain_from_urdf_file, ChainModel, ModelError};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The environment variable that points the build (and the command line) at another
/// manifest.
pub const MANIFEST_ENV: &str = "UDQ_ROBOTS";

/// One `[[robot]]` entry, with its URDF path resolved against the manifest's folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotEntry {
    pub name: String,
    pub urdf: PathBuf,
    pub base: String,
    pub tip: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: String,
    urdf: PathBuf,
    base: String,
    tip: String,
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

fn is_identifier(s: &str) -> bool {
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
            robots.push(RobotEntry {
                urdf: dir.join(&r.urdf),
                name: r.name,
                base: r.base,
                tip: r.tip,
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

    /// Loads the chain model of one entry.
    pub fn load_model(&self, entry: &RobotEntry) -> Result<ChainModel, ManifestError> {
        chain_from_urdf_file(&entry.urdf, &entry.base, &entry.tip).map_err(|source| {
            ManifestError::Model {
                path: self.path.clone(),
                robot: entry.name.clone(),
                urdf: entry.urdf.clone(),
                source: Box::new(source),
            }
        })
    }
}
