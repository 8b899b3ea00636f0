//! The commands, one module each (cargo's layout): its arguments and its `run`.
//! `main.rs` only parses and dispatches.

pub(crate) mod bound_sweep;
pub(crate) mod calibrate;
pub(crate) mod codegen;
pub(crate) mod crosscheck;
pub(crate) mod eval;
pub(crate) mod robots;
pub(crate) mod sweep;
pub(crate) mod track;
pub(crate) mod tune;

use anyhow::{Context, Result};
use std::path::Path;
use udq::runtime::Backend;

/// `--dynamics generic|generated`.
pub(crate) fn parse_backend(s: &str) -> Result<Backend, String> {
    s.parse().map_err(|e| format!("'{s}': {e}"))
}

/// Three comma-separated numbers.
pub(crate) fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e} (three numbers, x,y,z)"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        [_, _, _] => Err(format!("'{s}': every component must be finite")),
        _ => Err(format!("'{s}': three numbers x,y,z, got {}", v.len())),
    }
}

/// Writes `value` as pretty JSON (with a final newline) to `file` and, when asked (the
/// commands' `--json`), to `also`: the error names the file.
pub(crate) fn write_json(
    value: &serde_json::Value,
    file: &Path,
    also: Option<&Path>,
) -> Result<()> {
    let text =
        serde_json::to_string_pretty(value).with_context(|| format!("{}", file.display()))? + "\n";
    for f in std::iter::once(file).chain(also) {
        std::fs::write(f, &text).with_context(|| format!("cannot write {}", f.display()))?;
    }
    Ok(())
}

pub(crate) fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}
