//! numpy in and out: inputs taken as C-contiguous float64 (anything else converted by
//! `numpy.require`), their shapes checked against the function and the arm,
//! outputs allocated in the shapes the table gives.

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use udq_runtime::Shape;

/// `x` as an aligned C-contiguous float64 array: itself when it is one (no copy, no
/// borrow bookkeeping: the fast path of a single call), else a converted copy
/// (`numpy.require(x, float64, "CA")`, so a list or a 0-d value keeps its shape, and a
/// misaligned buffer, such as one unpickled from a byte stream, is realigned).
pub fn float64<'py>(x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() && a.is_aligned() {
            return Ok(a.clone());
        }
    }
    let py = x.py();
    let np = py.import("numpy")?;
    let converted = np
        .getattr("require")?
        .call1((x, np.getattr("float64")?, "CA"))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// A shape as Python prints it: `(7,)`, `(3, 7)`.
pub fn fmt_shape(s: &[usize]) -> String {
    match s {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The number of states of a call: `None` for one state (every input `(n,)`), `Some(N)`
/// for a batch (every input `(N, n)`). A `ValueError` names the first input that fits
/// neither, or disagrees with the first.
pub fn states(
    function: &str,
    names: &[&str],
    shapes: &[&[usize]],
    n: usize,
) -> PyResult<Option<usize>> {
    let mut batch: Option<Option<usize>> = None;
    for (name, shape) in names.iter().zip(shapes) {
        let this = match shape {
            [m] if *m == n => None,
            [b, m] if *m == n => Some(*b),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{function}: {name} has shape {}, expected ({n},) for one state or (N, {n}) for a batch",
                    fmt_shape(shape)
                )))
            }
        };
        match batch {
            None => batch = Some(this),
            Some(first) if first != this => {
                let want = match first {
                    None => format!("({n},)"),
                    Some(b) => format!("({b}, {n})"),
                };
                return Err(PyValueError::new_err(format!(
                    "{function}: {name} has shape {}, expected {want} like {}",
                    fmt_shape(shape),
                    names[0]
                )));
            }
            Some(_) => {}
        }
    }
    Ok(batch.flatten())
}

/// A new zeroed output array for one state: `(8,)`, `(6,)`, `(n,)`, `(n, n)`, or a
/// Jacobian `(6, n)` in Fortran order, whose memory is the runtime's layout (column `i`
/// at `[6 i .. 6 i + 6]`), as Pinocchio's are.
pub fn single_output(py: Python<'_>, shape: Shape, n: usize) -> Bound<'_, PyAny> {
    match shape {
        Shape::Pose => PyArray1::<f64>::zeros(py, 8, false).into_any(),
        Shape::Twist => PyArray1::<f64>::zeros(py, 6, false).into_any(),
        Shape::Joints => PyArray1::<f64>::zeros(py, n, false).into_any(),
        Shape::Jacobian => PyArray2::<f64>::zeros(py, [6, n], true).into_any(),
        Shape::JointMatrix => PyArray2::<f64>::zeros(py, [n, n], false).into_any(),
    }
}

/// The dimensions a batch output is allocated with, `(N, ...)`. A Jacobian is stored as
/// the runtime writes it, `(N, n, 6)` in C order, and returned with its last two axes
/// swapped, `(N, 6, n)` ([`returned`]).
pub fn batch_dims(shape: Shape, n: usize, states: usize) -> Vec<usize> {
    let mut dims = vec![states];
    match shape {
        Shape::Pose => dims.push(8),
        Shape::Twist => dims.push(6),
        Shape::Joints => dims.push(n),
        Shape::Jacobian => dims.extend([n, 6]),
        Shape::JointMatrix => dims.extend([n, n]),
    }
    dims
}

/// A batch output as returned: a Jacobian's last two axes swapped (a view), others as
/// they are.
pub fn returned<'py>(shape: Shape, a: Bound<'py, PyArrayDyn<f64>>) -> PyResult<Bound<'py, PyAny>> {
    match shape {
        Shape::Jacobian => a.call_method1("swapaxes", (-1, -2)),
        _ => Ok(a.into_any()),
    }
}
