//! The controllers from Python: `Arm.controller(...)` makes a resolved-acceleration
//! controller (coupled eq 35 or decoupled eq 39, torque law eq 2) on its own copy of the
//! arm, static dispatch kept; `ScrewTrajectory` is the paper's desired motion.

use crate::errors::{eval_error, raise};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;
use udq_runtime::control::{
    tracking_errors, ControlError, Desired, DlsError, Keep, LimitBounds, Redundancy,
    ResolvedAcceleration, ScrewTrajectory, TaskLaw, Tick, TorqueBound,
};
use udq_runtime::{DualQuat, Kinodynamics, Twist, UnitDualQuat, Vec3};

/// A controller of either path behind one face.
pub trait Ctl: Send {
    fn tick(
        &mut self,
        q: &[f64],
        qd: &[f64],
        des: &Desired,
        out: &mut Tick,
    ) -> Result<(), ControlError>;
    fn new_tick(&self) -> Tick;
}

impl<K: Kinodynamics + Send> Ctl for ResolvedAcceleration<K> {
    fn tick(
        &mut self,
        q: &[f64],
        qd: &[f64],
        des: &Desired,
        out: &mut Tick,
    ) -> Result<(), ControlError> {
        ResolvedAcceleration::tick(self, q, qd, des, out)
    }
    fn new_tick(&self) -> Tick {
        ResolvedAcceleration::new_tick(self)
    }
}

/// A controller's settings beside its law and redundancy.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub gravity_compensated: bool,
    pub lookahead: f64,
    pub bound: TorqueBound,
    /// The URDF effort limits scaled by this.
    pub effort_scale: f64,
}

/// Makes a controller on a copy of `kd`.
pub fn make<K: Kinodynamics + Clone + Send + 'static>(
    kd: &K,
    law: TaskLaw,
    redundancy: Redundancy,
    settings: Settings,
) -> Result<Box<dyn Ctl>, ControlError> {
    let mut c = ResolvedAcceleration::new(kd.clone(), law, redundancy)?;
    c.set_gravity_compensated(settings.gravity_compensated);
    c.set_lookahead(settings.lookahead)?;
    c.scale_effort_limits(settings.effort_scale)?;
    c.set_torque_bound(settings.bound)?;
    Ok(Box::new(c))
}

/// The torque bound named `mode` (`"clip"` or `"bounded"`), with the bounded law's rule
/// `keep` and its optional joint-limit bounds `(period, max_deceleration)`.
pub fn torque_bound(mode: &str, keep: &str, limits: Option<(f64, f64)>) -> PyResult<TorqueBound> {
    let keep = Keep::from_name(keep).ok_or_else(|| {
        PyValueError::new_err(format!(
            "keep must be \"nearest\", \"direction\" or \"feedforward\", got {keep:?}"
        ))
    })?;
    let limits = limits.map(|(period, max_deceleration)| LimitBounds {
        period,
        max_deceleration,
    });
    match (mode, limits) {
        ("clip", None) => Ok(TorqueBound::Clip),
        ("clip", Some(_)) => Err(PyValueError::new_err(
            "limit_bounds act in the bounded law: pass torque_bound=\"bounded\"",
        )),
        ("bounded", limits) => Ok(TorqueBound::Bounded { keep, limits }),
        (other, _) => Err(PyValueError::new_err(format!(
            "torque_bound must be \"clip\" or \"bounded\", got {other:?}"
        ))),
    }
}

/// A [`ControlError`] as the exception a Python user would catch.
pub fn control_error(py: Python<'_>, e: &ControlError) -> PyErr {
    match e {
        ControlError::Eval(e) => eval_error(py, "controller", e),
        ControlError::NonFinite { .. } | ControlError::Solve(DlsError::NonFinite) => {
            raise(py, "NonFiniteError", e.to_string(), &[])
        }
        ControlError::IkDidNotConverge { .. } => raise(py, "Error", e.to_string(), &[]),
        ControlError::OutOfRange { .. }
        | ControlError::Length { .. }
        | ControlError::State { .. }
        | ControlError::TickBuffers { .. }
        | ControlError::NoRestPosture { .. }
        | ControlError::TooManyJoints { .. }
        | ControlError::ZeroDirection
        | ControlError::Solve(_) => PyValueError::new_err(e.to_string()),
    }
}

/// The law named `law` with its gains.
pub fn task_law(
    law: &str,
    kp: f64,
    kv: f64,
    kp_orient: Option<f64>,
    kv_orient: Option<f64>,
) -> PyResult<TaskLaw> {
    match (law, kp_orient, kv_orient) {
        ("coupled", None, None) => Ok(TaskLaw::Coupled { kp, kv }),
        ("coupled", _, _) => Err(PyValueError::new_err(
            "the coupled law has one pair of gains (kp, kv): kp_orient and kv_orient are for law=\"decoupled\"",
        )),
        ("decoupled", None, None) => Ok(TaskLaw::Decoupled { kp, kv }),
        ("decoupled", ko, vo) => Ok(TaskLaw::DecoupledSeparate {
            kp,
            kv,
            kp_orient: ko.unwrap_or(kp),
            kv_orient: vo.unwrap_or(kv),
        }),
        (other, _, _) => Err(PyValueError::new_err(format!(
            "law must be \"coupled\" or \"decoupled\", got {other:?}"
        ))),
    }
}

const REDUNDANCY_KEYS: [&str; 7] = [
    "rest",
    "epsilon",
    "lambda_max",
    "null_kp",
    "null_kd",
    "limit_kp",
    "limit_margin",
];

/// The redundancy settings from a dict (missing keys take [`Redundancy::new`]'s
/// defaults; the rest posture defaults to `rest`).
pub fn redundancy(settings: Option<&Bound<'_, PyDict>>, rest: Vec<f64>) -> PyResult<Redundancy> {
    let mut r = Redundancy::new(rest);
    let Some(d) = settings else { return Ok(r) };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "rest" => r.rest = v.extract()?,
            "epsilon" => r.epsilon = v.extract()?,
            "lambda_max" => r.lambda_max = v.extract()?,
            "null_kp" => r.null_kp = v.extract()?,
            "null_kd" => r.null_kd = v.extract()?,
            "limit_kp" => r.limit_kp = v.extract()?,
            "limit_margin" => r.limit_margin = v.extract()?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown redundancy setting {other:?} (known: {})",
                    REDUNDANCY_KEYS.join(", ")
                )))
            }
        }
    }
    Ok(r)
}

fn fixed<const N: usize>(what: &str, v: Vec<f64>) -> PyResult<[f64; N]> {
    <[f64; N]>::try_from(v.as_slice())
        .map_err(|_| PyValueError::new_err(format!("{what} has {} entries, expected {N}", v.len())))
}

/// A unit dual quaternion from 8 numbers: normalised if within 1e-6 of unit norm,
/// refused otherwise (a pose that is not one is a caller's error, not a rounding).
pub fn unit_pose(py: Python<'_>, what: &str, v: Vec<f64>) -> PyResult<UnitDualQuat<f64>> {
    let a = fixed::<8>(what, v)?;
    if a.iter().any(|x| !x.is_finite()) {
        return Err(raise(
            py,
            "NonFiniteError",
            format!("{what} is not finite: {a:?}"),
            &[],
        ));
    }
    let x = DualQuat::from_array(a);
    // |x|^2 = |r|^2 + eps 2 r.d
    let nn = x.norm_squared();
    let (norm, dot) = (nn.re.sqrt(), 0.5 * nn.du);
    if (norm - 1.0).abs() > 1e-6 || dot.abs() > 1e-6 {
        return Err(PyValueError::new_err(format!(
            "{what} is not a unit dual quaternion [rw, rx, ry, rz, dw, dx, dy, dz]: |r| = {norm}, r.d = {dot}"
        )));
    }
    x.normalize()
        .map_err(|_| PyValueError::new_err(format!("{what} is degenerate")))
}

fn desired(py: Python<'_>, pose: Vec<f64>, twist: Vec<f64>, accel: Vec<f64>) -> PyResult<Desired> {
    Ok(Desired {
        pose: unit_pose(py, "desired pose", pose)?,
        twist: Twist::from_array(fixed::<6>("desired twist", twist)?),
        accel: Twist::from_array(fixed::<6>("desired accel", accel)?),
    })
}

/// A resolved-acceleration controller (use it through `udq.ResolvedAcceleration`).
#[pyclass(module = "udq._udq", frozen)]
pub struct Controller {
    inner: Mutex<(Box<dyn Ctl>, Tick)>,
}

impl Controller {
    pub fn new(ctl: Box<dyn Ctl>) -> Self {
        let tick = ctl.new_tick();
        Controller {
            inner: Mutex::new((ctl, tick)),
        }
    }
}

fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

#[pymethods]
impl Controller {
    /// One tick: the measured `q`, `qd` and the desired pose (8), twist (6) and
    /// acceleration (6); the torques, or with `full` a dict of what led to them.
    #[pyo3(signature = (q, qd, pose, twist, accel, full=false))]
    #[allow(clippy::too_many_arguments)]
    fn tick<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
        pose: Vec<f64>,
        twist: Vec<f64>,
        accel: Vec<f64>,
        full: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let des = desired(py, pose, twist, accel)?;
        let mut guard = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        let (ctl, out) = &mut *guard;
        ctl.tick(&q, &qd, &des, out)
            .map_err(|e| control_error(py, &e))?;
        if !full {
            return Ok(array(py, &out.tau));
        }
        let d = PyDict::new(py);
        d.set_item("tau", array(py, &out.tau))?;
        d.set_item("tau_unclipped", array(py, &out.tau_unclipped))?;
        d.set_item("clipped", out.clipped)?;
        d.set_item("qdd", array(py, &out.qdd))?;
        d.set_item("accel", array(py, &out.accel.to_array()))?;
        d.set_item("pose", array(py, &out.state.pose.to_array()))?;
        d.set_item("twist", array(py, &out.state.twist.to_array()))?;
        d.set_item("sigma_min", out.sigma_min)?;
        d.set_item("damping", out.damping)?;
        let b = PyDict::new(py);
        b.set_item("scale", out.bound.scale)?;
        b.set_item("active", out.bound.active)?;
        b.set_item("iterations", out.bound.iterations)?;
        b.set_item("keep", out.bound.keep.name())?;
        b.set_item("infeasible", out.bound.infeasible)?;
        b.set_item("fallback", out.bound.fallback)?;
        b.set_item("at_bound", out.bound.at_bound() || out.clipped > 0)?;
        d.set_item("bound", b)?;
        let (position, orientation) = tracking_errors(&des.pose, &out.state.pose);
        d.set_item("position_error", position)?;
        d.set_item("orientation_error", orientation)?;
        Ok(d.into_any())
    }
}

/// The paper's desired motion: a turn by `angle` about the line through `point` along
/// `direction`, from the pose `start`, by a rest-to-rest cubic over `duration` seconds.
#[pyclass(module = "udq._udq", frozen)]
pub struct Trajectory {
    traj: ScrewTrajectory,
}

#[pymethods]
impl Trajectory {
    #[new]
    #[pyo3(signature = (point, direction, start, angle, duration, back_and_forth=false))]
    fn new(
        py: Python<'_>,
        point: Vec<f64>,
        direction: Vec<f64>,
        start: Vec<f64>,
        angle: f64,
        duration: f64,
        back_and_forth: bool,
    ) -> PyResult<Self> {
        let p = Vec3::from_array(fixed::<3>("point", point)?);
        let l = Vec3::from_array(fixed::<3>("direction", direction)?);
        let start = unit_pose(py, "start", start)?;
        let traj = ScrewTrajectory::new(p, l, start, angle, duration)
            .map_err(|e| control_error(py, &e))?;
        Ok(Trajectory {
            traj: if back_and_forth {
                traj.repeated()
            } else {
                traj
            },
        })
    }

    /// The desired `(pose, twist, accel)` at time `t` (s).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        if !t.is_finite() {
            return Err(raise(
                py,
                "NonFiniteError",
                format!("time t = {t} is not finite"),
                &[],
            ));
        }
        let d = self.traj.sample(t);
        Ok((
            array(py, &d.pose.to_array()),
            array(py, &d.twist.to_array()),
            array(py, &d.accel.to_array()),
        ))
    }
}
