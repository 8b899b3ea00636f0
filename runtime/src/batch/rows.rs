//! Blocks of states, row by row: what [`Kinodynamics::eval_rows`] computes, in `core`
//! only (generated modules implement it without `std`).
//!
//! A block holds `count` states of a function: input `k` is a row-major `(count, n)`
//! array (state `s` in entries `s n .. (s + 1) n`), output `k` a row-major
//! `(count, len)` array, `len` from its [`Shape`](crate::functions::Shape). A state whose
//! evaluation fails (a non-finite input, a singular mass matrix) is reported with its
//! index and the [`EvalError`] a single call would return, its outputs are set to NaN,
//! and every other state is computed as if it were alone.

use crate::functions::{Function, FunctionId};
use crate::interface::{all_finite, check_input, EvalError, Kinodynamics};

/// The most input or output arrays of any function of the table.
pub const MAX_ARGS: usize = 3;

const _: () = {
    let mut k = 0;
    while k < crate::functions::FUNCTIONS.len() {
        let f = &crate::functions::FUNCTIONS[k];
        assert!(f.inputs.len() <= MAX_ARGS && f.outputs.len() <= MAX_ARGS);
        k += 1;
    }
};

/// The number of states in a block of function `spec` on an `n`-joint chain, after
/// checking the number of arrays and that each is a whole number of rows, all of the
/// same count ([`EvalError::Rows`] names the first that is not).
pub fn row_count(
    spec: &Function,
    n: usize,
    inputs: &[&[f64]],
    outputs: &[&mut [f64]],
) -> Result<usize, EvalError> {
    spec.check_arity(inputs.len(), outputs.len())?;
    let lens = spec
        .inputs
        .iter()
        .map(|k| (k.name(), n))
        .zip(inputs.iter().map(|x| x.len()))
        .chain(
            spec.outputs
                .iter()
                .map(|o| (o.name, o.shape.len(n)))
                .zip(outputs.iter().map(|y| y.len())),
        );
    let mut count = None;
    for ((arg, row), got) in lens {
        match count {
            None if row > 0 => {
                if got % row != 0 {
                    return Err(EvalError::Rows {
                        arg,
                        row,
                        got,
                        states: None,
                    });
                }
                count = Some(got / row);
            }
            Some(states) if got != states * row => {
                return Err(EvalError::Rows {
                    arg,
                    row,
                    got,
                    states: Some(states),
                });
            }
            _ => {}
        }
    }
    Ok(count.unwrap_or(0))
}

/// [`EvalError::Massless`] before a block of a function that divides by the mass matrix,
/// on a chain that has none (what every state would fail with); `first` is
/// [`Kinodynamics::massless_from`].
pub fn check_massless(spec: &Function, n: usize, first: Option<usize>) -> Result<(), EvalError> {
    match (spec.singular, first) {
        (Some(_), Some(first_joint)) => Err(EvalError::Massless {
            function: spec.name,
            first_joint,
            dof: n,
        }),
        _ => Ok(()),
    }
}

/// The arrays of states `start .. start + m` of a block, as a kernel reads them.
#[inline(always)]
fn group<'a, 'b>(
    spec: &Function,
    n: usize,
    inputs: &[&'a [f64]],
    outputs: &'b mut [&mut [f64]],
    start: usize,
    m: usize,
) -> ([&'a [f64]; MAX_ARGS], [&'b mut [f64]; MAX_ARGS]) {
    let mut gi: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
    for (slot, x) in gi.iter_mut().zip(inputs) {
        *slot = &x[start * n..(start + m) * n];
    }
    let mut go: [&mut [f64]; MAX_ARGS] = [&mut [], &mut [], &mut []];
    for ((slot, y), o) in go.iter_mut().zip(outputs.iter_mut()).zip(spec.outputs) {
        let len = o.shape.len(n);
        *slot = &mut y[start * len..(start + m) * len];
    }
    (gi, go)
}

/// State `s` failed with `error`: reported, and its outputs set to NaN.
fn fail(
    spec: &Function,
    n: usize,
    outputs: &mut [&mut [f64]],
    s: usize,
    error: EvalError,
    failed: &mut dyn FnMut(usize, EvalError),
) {
    for (y, o) in outputs.iter_mut().zip(spec.outputs) {
        let len = o.shape.len(n);
        y[s * len..(s + 1) * len].fill(f64::NAN);
    }
    failed(s, error);
}

/// What a single call would have refused of state `s`, after a lane kernel computed it:
/// a non-finite input ([`check_input`]), or for a function with a
/// [`singular`](Function::singular) name, a non-finite output.
fn state_error(
    spec: &Function,
    n: usize,
    inputs: &[&[f64]],
    outputs: &[&mut [f64]],
    s: usize,
) -> Option<EvalError> {
    for (k, x) in spec.inputs.iter().zip(inputs) {
        if let Err(e) = check_input(k.name(), &x[s * n..(s + 1) * n], n) {
            return Some(e);
        }
    }
    let what = spec.singular?;
    let finite = outputs.iter().zip(spec.outputs).all(|(y, o)| {
        let len = o.shape.len(n);
        all_finite(&y[s * len..(s + 1) * len])
    });
    (!finite).then_some(EvalError::Singular { what })
}

/// A block through a lane kernel: `kernel(inputs, outputs)` computes the states of
/// blocks of at most `lanes` rows (a shorter tail reads and writes only its own rows:
/// [`gather`](crate::lanes::gather) repeats its last row in the missing lanes). The
/// lanes are independent, so a bad state changes nothing in its neighbours; each state
/// is then checked as [`Kinodynamics::eval`] would have checked it.
pub fn lane_rows(
    spec: &Function,
    n: usize,
    lanes: usize,
    inputs: &[&[f64]],
    outputs: &mut [&mut [f64]],
    failed: &mut dyn FnMut(usize, EvalError),
    mut kernel: impl FnMut(&[&[f64]], &mut [&mut [f64]]),
) -> Result<(), EvalError> {
    let count = row_count(spec, n, inputs, outputs)?;
    let (ni, no) = (spec.inputs.len(), spec.outputs.len());
    let lanes = lanes.max(1);
    // the usual case, every input of the block finite, checked in one pass over each
    // array (a check per group of rows cost 7-8 % of a batched `rnea`); the groups are
    // then checked one by one only if some input is not
    let inputs_finite = inputs.iter().all(|x| all_finite_wide(x));
    let mut start = 0;
    while start < count {
        let m = lanes.min(count - start);
        let clean = {
            let (gi, mut go) = group(spec, n, inputs, outputs, start, m);
            kernel(&gi[..ni], &mut go[..no]);
            // and every output finite too where that is what a single call checks
            (inputs_finite || gi[..ni].iter().all(|x| all_finite_wide(x)))
                && (spec.singular.is_none() || go[..no].iter().all(|y| all_finite_wide(y)))
        };
        if clean {
            start += m;
            continue;
        }
        for s in start..start + m {
            if let Some(e) = state_error(spec, n, inputs, outputs, s) {
                fail(spec, n, outputs, s, e, failed);
            }
        }
        start += m;
    }
    Ok(())
}

/// [`all_finite`] compiled for the instruction set the lane kernels run on. The rest of
/// the batch path is compiled for the build's baseline: in a default build (no
/// `target-cpu`), SSE2: two entries per instruction where AVX-512 takes eight, for
/// checks that read every input (and the outputs of the functions that can be
/// singular). Measured in docs/speed.md (the Zen 5 sitting).
#[inline]
fn all_finite_wide(x: &[f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    match crate::lanes::Isa::current() {
        // SAFETY: Isa::current() names only an instruction set the CPU has
        crate::lanes::Isa::Avx512 => return unsafe { all_finite_avx512(x) },
        crate::lanes::Isa::Avx2 => return unsafe { all_finite_avx2(x) },
        crate::lanes::Isa::Scalar => {}
    }
    all_finite(x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn all_finite_avx512(x: &[f64]) -> bool {
    all_finite(x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn all_finite_avx2(x: &[f64]) -> bool {
    all_finite(x)
}

/// A block state by state through [`Kinodynamics::eval`] (the default
/// [`Kinodynamics::eval_rows`], and generated code's where the CPU has no lane kernels).
pub fn scalar_rows<K: Kinodynamics + ?Sized>(
    kd: &mut K,
    f: FunctionId,
    inputs: &[&[f64]],
    outputs: &mut [&mut [f64]],
    failed: &mut dyn FnMut(usize, EvalError),
) -> Result<(), EvalError> {
    let spec = f.spec();
    let n = kd.dof();
    let count = row_count(spec, n, inputs, outputs)?;
    check_massless(spec, n, kd.massless_from())?;
    let (ni, no) = (spec.inputs.len(), spec.outputs.len());
    for s in 0..count {
        let result = {
            let (gi, mut go) = group(spec, n, inputs, outputs, s, 1);
            kd.eval(f, &gi[..ni], &mut go[..no])
        };
        if let Err(e) = result {
            fail(spec, n, outputs, s, e, failed);
        }
    }
    Ok(())
}
