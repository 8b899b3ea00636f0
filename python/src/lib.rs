//! udq from Python: the extension module `udq._udq` behind the `udq` package.
//!
//! This crate is the thin native half. It holds an arm (a generated robot or a generic
//! chain read from a URDF) and evaluates any function of the runtime's table
//! ([`FUNCTIONS`](udq_runtime::FUNCTIONS)) on numpy arrays: one state, or a batch of
//! states through [`eval_batch`](udq_runtime::batch::eval_batch) (SIMD lanes, threads)
//! with the GIL released. It exports the table itself ([`table::functions`]), from
//! which the Python half (`python/udq/`) makes one method per function, its docstring
//! and its type stub: no list of functions is kept by hand on either side.
//!
//! Nothing panics across the boundary: every failure becomes a Python exception of the
//! classes in `udq/_errors.py` ([`errors`]).

use pyo3::prelude::*;

mod arm;
mod control;
mod convert;
mod errors;
mod table;
mod track;

/// The names of the robots generated into this build (`udq.robots()`).
#[pyfunction]
fn robots() -> Vec<&'static str> {
    udq_generated::names()
}

/// The SIMD lanes batch calls run on with this CPU, e.g. `"avx2+fma (4 x f64)"`
/// (`UDQ_ISA=avx512|avx2|scalar` asks for a narrower one).
#[pyfunction]
fn batch_lanes() -> &'static str {
    udq_runtime::lanes::Isa::current().name()
}

#[pymodule]
fn _udq(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arm::Arm>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<control::Trajectory>()?;
    m.add_function(wrap_pyfunction!(robots, m)?)?;
    m.add_function(wrap_pyfunction!(batch_lanes, m)?)?;
    m.add_function(wrap_pyfunction!(arm::generated_robot, m)?)?;
    m.add_function(wrap_pyfunction!(arm::registry_chain, m)?)?;
    m.add_function(wrap_pyfunction!(arm::chain_from_urdf_string, m)?)?;
    m.add_function(wrap_pyfunction!(table::functions, m)?)?;
    m.add_function(wrap_pyfunction!(track::track_json, m)?)?;
    Ok(())
}
