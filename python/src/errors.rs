//! udq's errors as Python exceptions. The classes live in `udq/_errors.py` (so that they
//! can inherit from both `udq.Error` and the builtin a Python user would catch, such as
//! `ValueError`); this module raises them with udq's messages.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use udq_runtime::batch::BatchError;
use udq_runtime::EvalError;

/// An instance of the class `class` of `udq._errors` made with `message`, with the given
/// attributes set. Should the module be missing (a broken install), a RuntimeError.
pub fn raise(
    py: Python<'_>,
    class: &str,
    message: String,
    attrs: &[(&str, Bound<'_, PyAny>)],
) -> PyErr {
    let made = (|| -> PyResult<Bound<'_, PyAny>> {
        let cls = py.import("udq._errors")?.getattr(class)?;
        let e = cls.call1((message.clone(),))?;
        for (k, v) in attrs {
            e.setattr(*k, v)?;
        }
        Ok(e)
    })();
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(err) => PyRuntimeError::new_err(format!(
            "{message} (and udq._errors.{class} could not be raised: {err})"
        )),
    }
}

/// A single call's [`EvalError`]: `NonFiniteError` (naming the input and entry),
/// `SingularError`, or `ValueError` for a wrong length.
pub fn eval_error(py: Python<'_>, function: &str, e: &EvalError) -> PyErr {
    let message = format!("{function}: {e}");
    match e {
        EvalError::NonFinite { .. } => raise(py, "NonFiniteError", message, &[]),
        EvalError::Singular { .. } | EvalError::Massless { .. } => {
            raise(py, "SingularError", message, &[])
        }
        _ => PyValueError::new_err(message),
    }
}

/// A batch call's error. A refused call is raised as a single call's error; failed
/// states as `udq.BatchError` with `failed` (a list of `(state, exception)`, in state
/// order), `states` (the batch size) and `result` (the outputs, NaN in the failed rows).
pub fn batch_error<'py>(
    py: Python<'py>,
    function: &str,
    e: &BatchError,
    result: Bound<'py, PyAny>,
) -> PyErr {
    match e {
        BatchError::Call(e) => eval_error(py, function, e),
        BatchError::States { failed, states } => {
            let list = (|| -> PyResult<Bound<'py, PyList>> {
                let list = PyList::empty(py);
                for s in failed {
                    let err = eval_error(py, &format!("{function}, state {}", s.state), &s.error);
                    list.append((s.state, err.value(py).clone()))?;
                }
                Ok(list)
            })();
            let list = match list {
                Ok(l) => l,
                Err(err) => return err,
            };
            let Ok(states_count) = states.into_pyobject(py);
            raise(
                py,
                "BatchError",
                format!("{function}: {e}"),
                &[
                    ("failed", list.into_any()),
                    ("states", states_count.into_any()),
                    ("result", result),
                ],
            )
        }
    }
}
