//! `udq._udq.Arm`: one arm (generated or generic) and the call of any function of the
//! table on it, for one state or a batch.

use crate::control::{self, control_error, Controller, Ctl};
use crate::convert::{batch_dims, float64, returned, single_output, states};
use crate::errors::{batch_error, eval_error, raise};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Mutex;
use udq_runtime::batch::{eval_batch, BatchError, BatchOptions, MAX_ARGS};
use udq_runtime::control::{ControlError, Redundancy, TaskLaw};
use udq_runtime::registry::RobotFn;
use udq_runtime::{FunctionId, GenericChain, JointKind, JointLimits, Kinodynamics, FUNCTIONS};

/// An arm of either path behind one object-safe face, keeping the batch path's static
/// dispatch (generated robots' lane kernels) inside.
trait Held: Send {
    fn kd(&mut self) -> &mut dyn Kinodynamics;
    fn batch(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
        opts: &BatchOptions,
    ) -> Result<(), BatchError>;
    fn controller(
        &self,
        law: TaskLaw,
        redundancy: Redundancy,
        settings: control::Settings,
    ) -> Result<Box<dyn Ctl>, ControlError>;
}

struct Typed<K>(K);

impl<K: Kinodynamics + Clone + Send + 'static> Held for Typed<K> {
    fn kd(&mut self) -> &mut dyn Kinodynamics {
        &mut self.0
    }
    fn batch(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
        opts: &BatchOptions,
    ) -> Result<(), BatchError> {
        eval_batch(&mut self.0, f, inputs, outputs, opts)
    }
    fn controller(
        &self,
        law: TaskLaw,
        redundancy: Redundancy,
        settings: control::Settings,
    ) -> Result<Box<dyn Ctl>, ControlError> {
        control::make(&self.0, law, redundancy, settings)
    }
}

struct Make;
impl RobotFn for Make {
    type Output = Box<dyn Held>;
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) -> Box<dyn Held> {
        Box::new(Typed(robot))
    }
}

/// An arm: a generated robot or a generic chain. Use it through `udq.Robot` and
/// `udq.Chain`, which add one method per function of the table.
#[pyclass(module = "udq._udq", frozen)]
pub struct Arm {
    inner: Mutex<Box<dyn Held>>,
    dof: usize,
    path: &'static str,
    joint_names: Vec<String>,
    joint_kinds: Vec<JointKind>,
    /// As the URDF gives them.
    limits: Vec<JointLimits>,
    /// Gravity in the base frame, m/s^2.
    gravity: [f64; 3],
}

impl Arm {
    fn new(mut held: Box<dyn Held>, gravity: [f64; 3]) -> Arm {
        let kd = held.kd();
        let dof = kd.dof();
        let joint_names = (0..dof).map(|i| kd.joint_name(i).to_string()).collect();
        let joint_kinds = (0..dof).map(|i| kd.joint_kind(i)).collect();
        let limits = (0..dof).map(|i| kd.joint_limits(i)).collect();
        let path = kd.backend().name();
        Arm {
            inner: Mutex::new(held),
            dof,
            path,
            joint_names,
            joint_kinds,
            limits,
            gravity,
        }
    }
}

fn unknown_robot(py: Python<'_>, e: udq_generated::UnknownRobot) -> PyErr {
    let known = e.known.clone().into_pyobject(py).map(|k| k.into_any());
    match known {
        Ok(k) => raise(py, "UnknownRobotError", e.to_string(), &[("known", k)]),
        Err(err) => err,
    }
}

/// The generated robot `name` of this build.
#[pyfunction]
pub fn generated_robot(py: Python<'_>, name: &str) -> PyResult<Arm> {
    let info = udq_generated::info(name).map_err(|e| unknown_robot(py, e))?;
    let gravity = (info.model)().gravity();
    udq_generated::with_robot(name, Make)
        .map(|held| Arm::new(held, gravity))
        .map_err(|e| unknown_robot(py, e))
}

/// The generic path on the chain the generated robot `name` was made from.
#[pyfunction]
pub fn registry_chain(py: Python<'_>, name: &str) -> PyResult<Arm> {
    let info = udq_generated::info(name).map_err(|e| unknown_robot(py, e))?;
    let model = (info.model)();
    let gravity = model.gravity();
    Ok(Arm::new(Box::new(Typed(GenericChain::new(model))), gravity))
}

/// The generic path on the chain from link `base` to link `tip` of a URDF document, under
/// `gravity` (base frame, m/s^2; default (0, 0, -9.81)).
#[pyfunction]
#[pyo3(signature = (text, base, tip, gravity=None))]
pub fn chain_from_urdf_string(
    py: Python<'_>,
    text: &str,
    base: &str,
    tip: &str,
    gravity: Option<[f64; 3]>,
) -> PyResult<Arm> {
    let opts = udq_runtime::model::UrdfOptions {
        gravity,
        ..Default::default()
    };
    match udq_runtime::model::chain_from_urdf_str_with(text, base, tip, &opts) {
        Ok(model) => {
            let gravity = model.gravity();
            Ok(Arm::new(Box::new(Typed(GenericChain::new(model))), gravity))
        }
        Err(e) => {
            // the variant's name (`UnknownLink`, `Parse`, ...) as the exception's `kind`
            let debug = format!("{e:?}");
            let kind = debug
                .split(|c: char| !c.is_alphanumeric())
                .next()
                .unwrap_or("")
                .to_string();
            let kind = kind.into_pyobject(py)?.into_any();
            Err(raise(py, "ModelError", e.to_string(), &[("kind", kind)]))
        }
    }
}

#[pymethods]
impl Arm {
    /// The number of movable joints `n`.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }
    /// Gravity in the base frame, m/s^2, `(gx, gy, gz)`.
    #[getter]
    fn gravity_vector(&self) -> (f64, f64, f64) {
        let [x, y, z] = self.gravity;
        (x, y, z)
    }
    /// `"generated"` or `"generic"`.
    #[getter]
    fn path(&self) -> &'static str {
        self.path
    }
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }
    /// `"revolute"`, `"continuous"` or `"prismatic"` per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.joint_kinds.iter().map(|k| k.as_str()).collect()
    }
    /// `{lower, upper, velocity, effort}`, each a list of n floats.
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let column = |f: fn(&JointLimits) -> f64| self.limits.iter().map(f).collect::<Vec<_>>();
        d.set_item("lower", column(|l| l.lower))?;
        d.set_item("upper", column(|l| l.upper))?;
        d.set_item("velocity", column(|l| l.velocity))?;
        d.set_item("effort", column(|l| l.effort))?;
        Ok(d)
    }

    /// Evaluates function `function` (its index in `functions()`) on `inputs` (a tuple in
    /// the order of its table entry, each `(n,)` or all `(N, n)`); returns its output, or
    /// a tuple of them. A batch runs on `threads` threads (0: every core) without the GIL.
    #[pyo3(signature = (function, inputs, threads=1))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        function: usize,
        inputs: &Bound<'py, PyTuple>,
        threads: isize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let spec = FUNCTIONS.get(function).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no function {function} (the table has {})",
                FUNCTIONS.len()
            ))
        })?;
        let name = spec.name;
        if inputs.len() != spec.inputs.len() {
            let names: Vec<&str> = spec.inputs.iter().map(|k| k.name()).collect();
            return Err(PyTypeError::new_err(format!(
                "{name}() takes {} array(s) ({}), got {}",
                names.len(),
                names.join(", "),
                inputs.len()
            )));
        }
        let threads = usize::try_from(threads).map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: threads must be >= 0 (0: every core), got {threads}"
            ))
        })?;
        let n = self.dof;
        let ni = spec.inputs.len();
        let mut arrays: [Option<Bound<'py, PyArrayDyn<f64>>>; MAX_ARGS] = [None, None, None];
        for (slot, x) in arrays.iter_mut().zip(inputs.iter()) {
            *slot = Some(float64(&x)?);
        }
        let arrays: Vec<&Bound<'py, PyArrayDyn<f64>>> = arrays[..ni].iter().flatten().collect();
        let mut names: [&str; MAX_ARGS] = [""; MAX_ARGS];
        let mut shapes: [&[usize]; MAX_ARGS] = [&[]; MAX_ARGS];
        for (k, a) in arrays.iter().enumerate() {
            names[k] = spec.inputs[k].name();
            shapes[k] = a.shape();
        }
        match states(name, &names[..ni], &shapes[..ni], n)? {
            None => self.eval_single(py, spec, &arrays),
            Some(count) => self.eval_batch(py, spec, &arrays, count, threads),
        }
    }

    /// A resolved-acceleration controller on a copy of this arm: `law` `"coupled"`
    /// (eq 35) or `"decoupled"` (eq 39; `kp_orient` / `kv_orient` give its orientation
    /// its own gains), torque law eq 2, redundancy settings from a dict (the rest
    /// posture defaults to the middle of the joint ranges, 0 for continuous joints),
    /// the torque evaluated `lookahead` seconds ahead (sample-and-hold compensation), the
    /// torques clipped or bounded (`torque_bound`, `keep`, `limit_bounds`) within the
    /// effort limits scaled by `effort_scale`.
    #[pyo3(signature = (law, kp, kv, kp_orient=None, kv_orient=None, redundancy=None, gravity_compensated=false, lookahead=0.0, torque_bound="clip", keep="nearest", effort_scale=1.0, limit_bounds=None))]
    #[allow(clippy::too_many_arguments)]
    fn controller(
        &self,
        py: Python<'_>,
        law: &str,
        kp: f64,
        kv: f64,
        kp_orient: Option<f64>,
        kv_orient: Option<f64>,
        redundancy: Option<&Bound<'_, PyDict>>,
        gravity_compensated: bool,
        lookahead: f64,
        torque_bound: &str,
        keep: &str,
        effort_scale: f64,
        limit_bounds: Option<(f64, f64)>,
    ) -> PyResult<Controller> {
        let settings = control::Settings {
            gravity_compensated,
            lookahead,
            bound: control::torque_bound(torque_bound, keep, limit_bounds)?,
            effort_scale,
        };
        let law = control::task_law(law, kp, kv, kp_orient, kv_orient)?;
        let rest = self
            .limits
            .iter()
            .zip(&self.joint_kinds)
            .map(|(l, &kind)| match l.position_bounds(kind) {
                (lo, hi) if lo.is_finite() && hi.is_finite() => 0.5 * (lo + hi),
                _ => 0.0,
            })
            .collect();
        let redundancy = control::redundancy(redundancy, rest)?;
        let ctl = self
            .lock()
            .controller(law, redundancy, settings)
            .map_err(|e| control_error(py, &e))?;
        Ok(Controller::new(ctl))
    }

    fn __repr__(&self) -> String {
        format!("<udq arm: {} joints, {} path>", self.dof, self.path)
    }
}

impl Arm {
    /// One state, with the GIL held throughout: no Python code runs until it returns, so
    /// the inputs are read in place.
    fn eval_single<'py>(
        &self,
        py: Python<'py>,
        spec: &'static udq_runtime::Function,
        arrays: &[&Bound<'py, PyArrayDyn<f64>>],
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        let mut ins: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
        for (slot, a) in ins.iter_mut().zip(arrays) {
            // SAFETY: aligned and C-contiguous (float64 made sure); the GIL is held for
            // the whole call, so nothing can write the array while it is read
            *slot = unsafe { a.as_slice()? };
        }
        let mut outs: [Option<Bound<'py, PyAny>>; MAX_ARGS] = [None, None, None];
        let mut slots: [&mut [f64]; MAX_ARGS] = [&mut [], &mut [], &mut []];
        for (k, o) in spec.outputs.iter().enumerate() {
            outs[k] = Some(single_output(py, o.shape, n));
        }
        for (slot, a) in slots.iter_mut().zip(outs.iter().flatten()) {
            let a = a.cast::<PyArrayDyn<f64>>()?;
            // SAFETY: made just above, not yet shared with Python
            *slot = unsafe { a.as_slice_mut()? };
        }
        let no = spec.outputs.len();
        self.lock()
            .kd()
            .eval(spec.id, &ins[..arrays.len()], &mut slots[..no])
            .map_err(|e| eval_error(py, spec.name, &e))?;
        packed(py, outs.into_iter().flatten().collect())
    }

    /// A batch of `count` states, without the GIL (the inputs are borrowed read-only
    /// for the call, as rust-numpy tracks it).
    fn eval_batch<'py>(
        &self,
        py: Python<'py>,
        spec: &'static udq_runtime::Function,
        arrays: &[&Bound<'py, PyArrayDyn<f64>>],
        count: usize,
        threads: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        let readonly: Vec<PyReadonlyArrayDyn<'py, f64>> =
            arrays.iter().map(|a| a.readonly()).collect();
        let outs: Vec<Bound<'py, PyArrayDyn<f64>>> = spec
            .outputs
            .iter()
            .map(|o| PyArrayDyn::<f64>::zeros(py, batch_dims(o.shape, n, count), false))
            .collect();
        let mut ins: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
        for (slot, a) in ins.iter_mut().zip(&readonly) {
            *slot = a.as_slice()?;
        }
        let ins = &ins[..readonly.len()];
        let mut slots: [&mut [f64]; MAX_ARGS] = [&mut [], &mut [], &mut []];
        for (slot, a) in slots.iter_mut().zip(&outs) {
            // SAFETY: each array was made just above and is not yet shared with Python
            *slot = unsafe { a.as_slice_mut()? };
        }
        let slots = &mut slots[..outs.len()];
        let opts = BatchOptions::threads(threads);
        let r = py.detach(|| self.lock().batch(spec.id, ins, slots, &opts));
        let made = spec
            .outputs
            .iter()
            .zip(outs)
            .map(|(o, a)| returned(o.shape, a))
            .collect::<PyResult<_>>()?;
        let result = packed(py, made)?;
        match r {
            Ok(()) => Ok(result),
            Err(e) => Err(batch_error(py, spec.name, &e, result)),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Box<dyn Held>> {
        // a panic inside a call cannot leave the arm half-updated: its state is its model
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A function's outputs as Python gets them: the array itself for one output, a tuple in
/// table order for several.
fn packed<'py>(py: Python<'py>, mut outs: Vec<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    if outs.len() == 1 {
        Ok(outs.remove(0))
    } else {
        Ok(PyTuple::new(py, outs)?.into_any())
    }
}
