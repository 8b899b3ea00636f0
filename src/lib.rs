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

/// An error and its causes on one line, `outer: inner: ...`, as the command line and
/// Python's `udq.track` print it. A cause whose text the line already holds is left out
/// (an error whose message quotes its source, such as a URDF file that cannot be read,
/// would otherwise say it twice).
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if line.contains(&s) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&s);
    }
    line
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_error_chain_says_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = udq_runtime::model::ModelError::Io {
            path: "/robot.urdf".into(),
            source: io,
        };
        let e = anyhow::Error::new(e).context("loading the chain");
        assert_eq!(
            super::error_chain(&e),
            "loading the chain: cannot read URDF file /robot.urdf: no such file"
        );
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(super::error_chain(&e), "outer: inner");
    }
}
