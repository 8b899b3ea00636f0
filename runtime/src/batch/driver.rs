//! [`eval_batch`]: the checks, the split over threads, and the per-state report.

use super::pool::{lock, Pool};
use super::rows::{check_massless, row_count, MAX_ARGS};
use crate::functions::FunctionId;
use crate::interface::{EvalError, Kinodynamics};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// How a batch is run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchOptions {
    /// Threads to split the states over: 1 (the default) runs on the calling thread and
    /// spawns nothing; 0 takes every core (`std::thread::available_parallelism`).
    pub threads: usize,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self { threads: 1 }
    }
}

impl BatchOptions {
    /// `threads` threads (0: every core).
    pub const fn threads(threads: usize) -> Self {
        Self { threads }
    }
    /// Every core.
    pub const fn all_cores() -> Self {
        Self { threads: 0 }
    }
    /// The number of threads a batch of `states` runs on: no more than there are
    /// groups of [`CHUNK_ALIGN`] states.
    fn resolve(&self, states: usize) -> usize {
        let want = match self.threads {
            0 => std::thread::available_parallelism().map_or(1, |t| t.get()),
            t => t,
        };
        want.min(states.div_ceil(CHUNK_ALIGN)).max(1)
    }
}

/// Threads get whole multiples of the widest lane count, so that no lane group is cut.
const CHUNK_ALIGN: usize = 8;

/// One state that failed, with the error a single call on it returns.
#[derive(Clone, Debug, PartialEq)]
pub struct StateError {
    /// Its row in the arrays.
    pub state: usize,
    pub error: EvalError,
}

/// Why a batch did not compute every state.
#[derive(Clone, Debug, PartialEq)]
pub enum BatchError {
    /// The call was refused before anything was written: an array of the wrong length
    /// ([`EvalError::Rows`]), the wrong number of arrays, or a massless chain.
    Call(EvalError),
    /// These states failed (in increasing order; their outputs are NaN); every other
    /// state's outputs are written.
    States {
        failed: Vec<StateError>,
        /// The number of states in the batch.
        states: usize,
    },
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Call(e) => e.fmt(f),
            BatchError::States { failed, states } => {
                write!(f, "{} of {states} states failed", failed.len())?;
                for s in failed.iter().take(3) {
                    write!(f, "; state {}: {}", s.state, s.error)?;
                }
                if failed.len() > 3 {
                    write!(f, "; ...")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for BatchError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BatchError::Call(e) => Some(e),
            BatchError::States { failed, .. } => failed
                .first()
                .map(|s| &s.error as &(dyn std::error::Error + 'static)),
        }
    }
}

impl From<EvalError> for BatchError {
    fn from(e: EvalError) -> Self {
        BatchError::Call(e)
    }
}

/// Evaluates function `f` on every state of row-major arrays: `inputs[k]` is `(N, n)`,
/// `outputs[k]` is `(N, len)` with `len` the length of output `k` of `f`'s table entry.
/// See the [module](self) docs for the lanes, the threads and the errors.
///
/// ```
/// # use udq_runtime::{batch::{eval_batch, BatchOptions}, model::chain_from_urdf_str, FunctionId, GenericChain};
/// # let urdf = r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><origin xyz="0 0 0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
/// # <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint></robot>"#;
/// let mut arm = GenericChain::new(chain_from_urdf_str(urdf, "a", "b")?);
/// let q = [0.1, 0.2, 0.3]; // three states of a one-joint arm
/// let (qd, qdd) = ([0.0; 3], [0.0; 3]);
/// let mut tau = [0.0; 3];
/// eval_batch(&mut arm, FunctionId::Rnea, &[&q, &qd, &qdd], &mut [&mut tau], &BatchOptions::default())?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn eval_batch<K: Kinodynamics + Clone + Send>(
    kd: &mut K,
    f: FunctionId,
    inputs: &[&[f64]],
    outputs: &mut [&mut [f64]],
    opts: &BatchOptions,
) -> Result<(), BatchError> {
    let spec = f.spec();
    let n = kd.dof();
    let states = row_count(spec, n, inputs, outputs)?;
    check_massless(spec, n, kd.massless_from())?;
    let threads = opts.resolve(states);
    let mut failed = Vec::new();
    if threads <= 1 {
        kd.eval_rows(f, inputs, outputs, &mut |state, error| {
            failed.push(StateError { state, error })
        })?;
    } else {
        failed = split(kd, f, n, states, threads, inputs, outputs)?;
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(BatchError::States { failed, states })
    }
}

/// One piece of a batch: its states' rows of every array.
struct Chunk<'a, 'b> {
    first: usize,
    inputs: [&'a [f64]; MAX_ARGS],
    outputs: [&'b mut [f64]; MAX_ARGS],
    result: Result<(), EvalError>,
    failed: Vec<StateError>,
}

/// Chunks per thread: the calling thread starts on them at once, and a worker that
/// starts late (a parked one) takes what is left, so nobody waits for a whole share.
const CHUNKS_PER_THREAD: usize = 4;

/// The batch in chunks of whole lane groups, taken in turn by the calling thread and
/// `threads - 1` workers ([`Pool`]), each with its own copy of `kd`.
fn split<K: Kinodynamics + Clone + Send>(
    kd: &K,
    f: FunctionId,
    n: usize,
    states: usize,
    threads: usize,
    inputs: &[&[f64]],
    outputs: &mut [&mut [f64]],
) -> Result<Vec<StateError>, EvalError> {
    let spec = f.spec();
    let per = states
        .div_ceil(threads * CHUNKS_PER_THREAD)
        .div_ceil(CHUNK_ALIGN)
        * CHUNK_ALIGN;
    let mut rest_in: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
    rest_in[..inputs.len()].copy_from_slice(inputs);
    let mut rest_out: [&mut [f64]; MAX_ARGS] = [&mut [], &mut [], &mut []];
    for (slot, y) in rest_out.iter_mut().zip(outputs.iter_mut()) {
        *slot = &mut y[..];
    }
    let mut chunks = Vec::with_capacity(states.div_ceil(per));
    let mut first = 0;
    while first < states {
        let m = per.min(states - first);
        let mut ci: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
        for (k, slot) in ci.iter_mut().enumerate().take(spec.inputs.len()) {
            let (head, tail) = rest_in[k].split_at(m * n);
            *slot = head;
            rest_in[k] = tail;
        }
        let mut co: [&mut [f64]; MAX_ARGS] = [&mut [], &mut [], &mut []];
        for (k, o) in spec.outputs.iter().enumerate() {
            let rest = std::mem::take(&mut rest_out[k]);
            let (head, tail) = rest.split_at_mut(m * o.shape.len(n));
            co[k] = head;
            rest_out[k] = tail;
        }
        chunks.push(Mutex::new(Chunk {
            first,
            inputs: ci,
            outputs: co,
            result: Ok(()),
            failed: Vec::new(),
        }));
        first += m;
    }
    let kds: Vec<Mutex<K>> = (0..threads).map(|_| Mutex::new(kd.clone())).collect();
    let (ni, no) = (spec.inputs.len(), spec.outputs.len());
    let next = AtomicUsize::new(0);
    let job = |who: usize| {
        let Some(kd) = kds.get(who) else { return };
        let mut kd = lock(kd);
        while let Some(c) = chunks.get(next.fetch_add(1, Ordering::Relaxed)) {
            let mut c = lock(c);
            let Chunk {
                first,
                inputs,
                outputs,
                result,
                failed,
            } = &mut *c;
            *result = kd.eval_rows(f, &inputs[..ni], &mut outputs[..no], &mut |s, error| {
                failed.push(StateError {
                    state: *first + s,
                    error,
                })
            });
        }
    };
    pool(threads).run(&job);
    let mut failed = Vec::new();
    for c in chunks {
        let c = c.into_inner().unwrap_or_else(|e| e.into_inner());
        c.result?;
        failed.extend(c.failed);
    }
    Ok(failed)
}

/// The pool of `threads - 1` workers (the calling thread is the other one), made once
/// per thread count and kept.
fn pool(threads: usize) -> Arc<Pool> {
    static POOLS: Mutex<Vec<(usize, Arc<Pool>)>> = Mutex::new(Vec::new());
    let mut pools = lock(&POOLS);
    if let Some((_, p)) = pools.iter().find(|(t, _)| *t == threads) {
        return p.clone();
    }
    let p = Arc::new(Pool::new(threads - 1));
    pools.push((threads, p.clone()));
    p
}
