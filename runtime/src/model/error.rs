//! Errors met while reading a robot description.

use std::path::PathBuf;

/// Why a URDF (or a part of it) cannot be turned into a chain model. Every variant names
/// the file, link or joint at fault.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("malformed URDF: {0}")]
    Parse(String),
    #[error("the URDF passes the limit of {limit} {what} (at line {line}); real robot descriptions stay far below it (UrdfOptions::xml raises it)")]
    XmlLimit {
        what: &'static str,
        limit: usize,
        line: usize,
    },
    #[error("the {role} link '{link}' is not defined in the URDF")]
    UnknownLink { role: &'static str, link: String },
    #[error(
        "joint '{joint}' refers to the {role} link '{link}', which is not defined in the URDF"
    )]
    DanglingJoint {
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("link '{link}' is the child of more than one joint ('{first}' and '{second}'): a URDF must be a tree")]
    NotATree {
        link: String,
        first: String,
        second: String,
    },
    #[error("link '{link}' is defined more than once")]
    DuplicateLink { link: String },
    #[error("joint '{joint}' is defined more than once")]
    DuplicateJoint { joint: String },
    #[error("the links {links} form a cycle (through the joints {joints}): a URDF must be a tree")]
    Cycle { links: String, joints: String },
    #[error("the URDF has {count} root links ({roots}): a URDF must be one tree")]
    MultipleRoots { count: usize, roots: String },
    #[error("the tip link '{tip}' is not below the base link '{base}' in the URDF tree")]
    TipNotBelowBase { base: String, tip: String },
    #[error("joint '{joint}' on the path from base to tip is {kind}; only revolute, continuous, prismatic and fixed joints can be in a serial chain")]
    UnsupportedJoint { joint: String, kind: String },
    #[error("joint '{joint}' on the path from base to tip mimics '{leader}'; mimic joints cannot be chain joints")]
    MimicOnPath { joint: String, leader: String },
    #[error("movable joint '{joint}' has a zero axis")]
    ZeroAxis { joint: String },
    #[error("non-finite number in {what}")]
    NonFinite { what: String },
    #[error("link '{link}' has negative mass {mass}")]
    NegativeMass { link: String, mass: f64 },
    #[error("link '{link}' has an inertia tensor that is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e})")]
    InertiaNotPsd { link: String, min_eigenvalue: f64 },
    #[error("joint '{joint}' has lower limit {lower} above upper limit {upper}")]
    InvalidLimits {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("the path from '{base}' to '{tip}' has no movable joint")]
    NoMovableJoint { base: String, tip: String },
}
