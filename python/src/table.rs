//! The function table, exported: `udq._udq.functions()` is what the Python half makes its
//! methods, docstrings and stubs from.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use udq_runtime::{Shape, FUNCTIONS};

/// The name Python uses for an output's shape.
pub fn shape_name(s: Shape) -> &'static str {
    match s {
        Shape::Pose => "pose",
        Shape::Twist => "twist",
        Shape::Joints => "joints",
        Shape::Jacobian => "jacobian",
        Shape::JointMatrix => "joint_matrix",
    }
}

/// Every function of the table, in table order (the index is the id `Arm.eval` takes):
/// a dict with `name`, `doc`, `inputs` (names), `input_keys` (their keys in the
/// reference-case format, `tests/data/README.md`), `outputs` (a dict each: `name`,
/// `shape`, `case_key` or `None`) and `singular` (whether it divides by the mass matrix).
#[pyfunction]
pub fn functions(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    FUNCTIONS
        .iter()
        .enumerate()
        .map(|(id, f)| {
            let d = PyDict::new(py);
            d.set_item("id", id)?;
            d.set_item("name", f.name)?;
            d.set_item("doc", f.doc)?;
            let inputs: Vec<&str> = f.inputs.iter().map(|k| k.name()).collect();
            d.set_item("inputs", inputs)?;
            let keys: Vec<&str> = f.inputs.iter().map(|k| k.case_key()).collect();
            d.set_item("input_keys", keys)?;
            let outputs = f
                .outputs
                .iter()
                .map(|o| {
                    let od = PyDict::new(py);
                    od.set_item("name", o.name)?;
                    od.set_item("shape", shape_name(o.shape))?;
                    od.set_item("case_key", o.case_key)?;
                    Ok(od)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("outputs", outputs)?;
            d.set_item("singular", f.singular.is_some())?;
            Ok(d)
        })
        .collect()
}
