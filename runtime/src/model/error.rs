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
    /// The URDF reader (urdf-rs) refused the file: its error is the source.
    #[error("malformed URDF: {0}")]
    Parse(#[source] urdf_rs::UrdfError),
    /// The XML library behind urdf-rs panicked (caught): its panic message.
    #[error("malformed URDF: the XML parser failed ({message})")]
    ParserPanicked { message: String },
    /// An attribute that declares the reserved namespace prefix `xmlns` (the XML parser
    /// panics on it, so the pre-scan refuses it).
    #[error("malformed URDF: line {line}: attribute '{name}' declares the reserved namespace prefix 'xmlns'")]
    ReservedNamespace { line: usize, name: String },
    #[error("the URDF passes the limit of {limit} {what} (at line {line}); real robot descriptions stay far below it (UrdfOptions::xml raises it)")]
    XmlLimit {
        what: &'static str,
        limit: usize,
        line: usize,
    },
    /// `links`: the URDF's link names, sorted, for the message's "did you mean" and list.
    #[error("the {role} link '{link}' is not defined in the URDF{}", link_hint(.link, .links))]
    UnknownLink {
        role: &'static str,
        link: String,
        links: Vec<String>,
    },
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

/// ` (did you mean 'X'? its links: a, b, ...)`: the closest link name by edit distance, if
/// one is close (at most a third of the name's length, at least 2 edits allowed), and the
/// first 20 link names.
fn link_hint(link: &str, links: &[String]) -> String {
    if links.is_empty() {
        return " (it defines no links)".into();
    }
    let allowed = (link.chars().count() / 3).max(2);
    let near = links
        .iter()
        .map(|l| (edit_distance(link, l), l))
        .filter(|(d, _)| *d <= allowed)
        .min();
    let mut s = String::from(" (");
    if let Some((_, l)) = near {
        s += &format!("did you mean '{l}'? ");
    }
    let shown: Vec<&str> = links.iter().take(20).map(|l| l.as_str()).collect();
    s += &format!("its {} links: {}", links.len(), shown.join(", "));
    if links.len() > shown.len() {
        s += ", ...";
    }
    s + ")"
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}
