//! `udq.track(...)`: an experiment file run as `udq track` runs it (the same setup, the
//! same columns, the same simulator), its table returned to Python.

use crate::errors::raise;
use pyo3::prelude::*;
use std::path::PathBuf;
use udq::experiment::{self, Backend};
use udq::track;

/// Runs the experiment `config` (a TOML file; `None`: the bundled experiment of `robot`)
/// on the robot it names (or `robot`), with the ideal plant if `ideal`, on the
/// `dynamics` path; returns JSON text: the robot, the settings and, per column of the
/// table, its key, title, law, gains and Table-1 statistics. The simulation runs
/// without the GIL.
#[pyfunction]
#[pyo3(signature = (config=None, robot=None, ideal=false, dynamics="generated"))]
pub fn track_json(
    py: Python<'_>,
    config: Option<PathBuf>,
    robot: Option<String>,
    ideal: bool,
    dynamics: &str,
) -> PyResult<String> {
    // the whole chain of context ("reading exp.toml: cannot read ...: No such file")
    let error = |e: anyhow::Error| raise(py, "Error", udq::error_chain(&e), &[]);
    let path = match Backend::from_name(dynamics) {
        Some(b) => b,
        None => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "dynamics must be \"generated\" or \"generic\", got {dynamics:?}"
            )))
        }
    };
    let mut cfg = match &config {
        Some(p) => experiment::read_config(p).map_err(error)?,
        None => experiment::default_config_for(robot.as_deref().unwrap_or("baxter_right"))
            .map_err(error)?,
    };
    // an experiment written for another robot is refused by experiment::setup
    let robot = robot
        .or_else(|| cfg.robot.clone())
        .unwrap_or_else(|| "baxter_right".to_string());
    if ideal {
        cfg.plant = udq::runtime::sim::PlantConfig::ideal();
    }
    let (_, model) = udq::generated_robot(&robot).map_err(error)?;
    let setup = experiment::setup(&robot, model, cfg).map_err(error)?;
    let tuned = track::find_tune_cache(&track::tune_cache_path(&robot), &robot).map_err(error)?;
    let cols = track::columns(&setup.config, tuned.as_ref().map(|(c, _)| c));
    let logs = py
        .detach(|| track::run_columns(&setup, &cols, path, None))
        .map_err(error)?;
    let columns: Vec<serde_json::Value> = cols
        .iter()
        .zip(&logs)
        .map(|(c, log)| {
            let (kp, kv) = c.law.gains();
            let (kp_orient, kv_orient) = c.law.orientation_gains();
            serde_json::json!({
                "key": c.key,
                "title": c.title(),
                "law": c.law.name(),
                "kp": kp, "kv": kv, "kp_orient": kp_orient, "kv_orient": kv_orient,
                "summary": log.summary(),
            })
        })
        .collect();
    let out = serde_json::json!({
        "robot": robot,
        "dynamics": dynamics,
        "ideal_plant": setup.config.plant.is_ideal(),
        "control_rate": setup.config.control_rate,
        "transient": setup.config.transient,
        "columns": columns,
    });
    serde_json::to_string(&out).map_err(|e| error(e.into()))
}
