//! Resolved-acceleration control: the commanded task acceleration becomes joint
//! accelerations through a damped least-squares inverse of the screw Jacobian, plus a
//! null-space term, and joint torques through inverse dynamics (eq 2).
//!
//! A tick allocates nothing: the controller sizes its buffers once, at construction, and
//! writes what it computed into a caller-provided [`Tick`] ([`ResolvedAcceleration::new_tick`]).
//! It is generic over its [`Kinodynamics`] (static dispatch); the boxed form
//! `ResolvedAcceleration<Box<dyn Kinodynamics + Send>>` serves callers that pick the
//! implementation at run time.

use super::bounded::{BoundState, BoundedSolver, Keep, TorqueBound};
use super::dls::DampedLeastSquares;
use super::laws::{TaskLaw, TaskState};
use super::trajectory::Desired;
use super::ControlError;
use crate::algebra::{Twist, UnitDualQuat};
use crate::interface::Kinodynamics;
use crate::scalar::fma;

/// How redundancy and singularities are handled.
///
/// Damping rule (variable damping, Nakamura and Hanafusa 1986, Maciejewski and Klein
/// 1988): with `sigma_min` the smallest singular value of the 6 x n Jacobian, the damping
/// `lambda^2 = (1 - (sigma_min / epsilon)^2) lambda_max^2` when `sigma_min < epsilon` and 0
/// otherwise, and `J# = J^T (J J^T + lambda^2 I)^-1` (n >= 6; `(J^T J + lambda^2 I)^-1 J^T`
/// for n < 6), computed without an SVD ([`super::dls`]). Far from singularities `J#` is
/// the exact pseudo-inverse; near one, the accelerations along the vanishing directions
/// are bounded by `|a| / (2 lambda_max)`.
///
/// Null space (n > 6): `qdd_0 = Kp_null (q_rest - q) - Kd_null qd + Kp_limit w(q)` enters as
/// `N qdd_0 = qdd_0 - J^+ (J qdd_0)` with the undamped pseudo-inverse `J^+`, so
/// `J N qdd_0 = 0` and the term cannot disturb the task; only where `J J^T` is singular to
/// working precision does the damped inverse stand in, with `|J N qdd_0| <= |J qdd_0|`
/// ([`super::dls`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Redundancy {
    pub epsilon: f64,
    pub lambda_max: f64,
    pub null_kp: f64,
    pub null_kd: f64,
    /// The posture the null-space term pulls towards.
    pub rest: Vec<f64>,
    /// Joint-limit avoidance (off at 0, the default): within `limit_margin` of a URDF
    /// position limit, a joint is pushed back by `limit_kp` times its depth into the
    /// margin, `w_i(q) = max(0, lower_i + m - q_i) - max(0, q_i - (upper_i - m))`, the
    /// gradient of the potential `1/2 sum w_i^2`. Like the rest posture it acts in the
    /// null space only, so it cannot disturb the task, and it has no effect on arms
    /// with 6 joints or fewer.
    pub limit_kp: f64,
    /// The width (rad, or m for prismatic joints) of that zone.
    pub limit_margin: f64,
}

impl Default for Redundancy {
    /// [`Redundancy::non_redundant`].
    fn default() -> Self {
        Self::non_redundant()
    }
}

impl Redundancy {
    /// Defaults: `epsilon = 0.04`, `lambda_max = 0.04`, `Kp_null = 10`, `Kd_null = 2 sqrt(10)`.
    pub fn new(rest: Vec<f64>) -> Self {
        Self {
            epsilon: 0.04,
            lambda_max: 0.04,
            null_kp: 10.0,
            null_kd: 2.0 * 10f64.sqrt(),
            rest,
            limit_kp: 0.0,
            limit_margin: 0.1,
        }
    }

    /// The settings of [`Self::new`] without a rest posture, for an arm that is not
    /// redundant (6 joints or fewer), where the null-space settings do nothing: the
    /// damping settings are the only ones that act. A controller of a redundant arm
    /// refuses it ([`Self::check`]: it needs the posture its null space pulls towards).
    pub fn non_redundant() -> Self {
        Self::new(Vec::new())
    }

    /// Finite settings, `epsilon > 0`, the rest non-negative, a rest posture of `n` entries
    /// (or none, for `n <= 6`: [`Self::non_redundant`]).
    pub fn check(&self, n: usize) -> Result<(), ControlError> {
        ControlError::check_sign("redundancy epsilon", self.epsilon, true)?;
        for (what, v) in [
            ("redundancy lambda_max", self.lambda_max),
            ("redundancy null_kp", self.null_kp),
            ("redundancy null_kd", self.null_kd),
            ("redundancy limit_kp", self.limit_kp),
            ("redundancy limit_margin", self.limit_margin),
        ] {
            ControlError::check_sign(what, v, false)?;
        }
        if self.rest.is_empty() && n > 6 {
            return Err(ControlError::NoRestPosture { dof: n });
        }
        // (no rest posture is left only for n <= 6, where it is not read)
        if !self.rest.is_empty() && self.rest.len() != n {
            return Err(ControlError::Length {
                what: "rest posture",
                len: self.rest.len(),
                dof: n,
            });
        }
        ControlError::check_finite("rest posture", &self.rest)
    }
}

/// What one controller tick produced. Made once for a controller
/// ([`ResolvedAcceleration::new_tick`] or [`Tick::new`]) and overwritten by every tick,
/// so that ticking allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Torques sent to the joints, within the effort limits: clipped, or from the
    /// torque-bounded law ([`TorqueBound`]).
    pub tau: Vec<f64>,
    /// The unbounded law's torques (before clipping or bounding).
    pub tau_unclipped: Vec<f64>,
    /// How many joints were clipped ([`TorqueBound::Clip`], or a bounded tick's
    /// fallback; 0 when the bounded law acted).
    pub clipped: usize,
    /// The commanded joint accelerations: `qdd*` of the unbounded law, or the bounded
    /// law's solution.
    pub qdd: Vec<f64>,
    /// What the torque bound did ([`BoundState::scale`] is 1 when it did nothing).
    pub bound: BoundState,
    /// The commanded task acceleration.
    pub accel: Twist<f64>,
    /// The measured task state used.
    pub state: TaskState,
    /// The joint state the inverse dynamics was evaluated at (the measured one, or the
    /// one predicted `lookahead` seconds ahead).
    pub dynamics_q: Vec<f64>,
    pub dynamics_qd: Vec<f64>,
    /// The smallest singular value of the Jacobian when [`Self::sigma_min_exact`];
    /// otherwise a certified lower bound of it, at least `epsilon` (no damping acted and
    /// the exact value was not needed). See [`super::dls`].
    pub sigma_min: f64,
    pub sigma_min_exact: bool,
    /// The damping `lambda` applied.
    pub damping: f64,
}

impl Tick {
    /// Buffers for an `n`-joint controller.
    pub fn new(n: usize) -> Self {
        Self {
            tau: vec![0.0; n],
            tau_unclipped: vec![0.0; n],
            clipped: 0,
            qdd: vec![0.0; n],
            bound: BoundState::default(),
            accel: Twist::zero(),
            state: TaskState {
                pose: UnitDualQuat::identity(),
                twist: Twist::zero(),
            },
            dynamics_q: vec![0.0; n],
            dynamics_qd: vec![0.0; n],
            sigma_min: 0.0,
            sigma_min_exact: false,
            damping: 0.0,
        }
    }

    fn dof_ok(&self, n: usize) -> bool {
        [
            self.tau.len(),
            self.tau_unclipped.len(),
            self.qdd.len(),
            self.dynamics_q.len(),
            self.dynamics_qd.len(),
        ]
        .iter()
        .all(|&l| l == n)
    }
}

/// A resolved-acceleration controller over a [`Kinodynamics`] implementation `K`.
///
/// The law, the redundancy settings and the look-ahead are checked when they are set
/// ([`Self::new`], [`Self::set_law`], ...), never again per tick.
#[derive(Clone, Debug)]
pub struct ResolvedAcceleration<K> {
    kd: K,
    law: TaskLaw,
    redundancy: Redundancy,
    lookahead: f64,
    dls: DampedLeastSquares,
    effort: Vec<f64>,
    /// URDF position limits (infinite for continuous joints), for joint-limit avoidance
    /// and the bounded law's limit bounds.
    position_limits: Vec<(f64, f64)>,
    /// URDF velocity limits, for the bounded law's limit bounds.
    velocity_limits: Vec<f64>,
    jac: Vec<f64>,
    qdd_0: Vec<f64>,
    /// The plant compensates gravity itself: command `RNEA - g`.
    gravity_compensated: bool,
    gravity: Vec<f64>,
    torque_bound: TorqueBound,
    /// The bounded law's solver, made when the law is first asked for.
    bounded: Option<Box<BoundedSolver>>,
}

/// Every effort limit positive (infinity for none): the first that is not, named.
fn check_effort_limits(limits: impl Iterator<Item = f64>) -> Result<(), ControlError> {
    match limits.enumerate().find(|(_, e)| e.is_nan() || *e <= 0.0) {
        Some((i, e)) => Err(ControlError::OutOfRange {
            what: "effort limit",
            index: Some(i),
            value: e,
            must: "positive",
        }),
        None => Ok(()),
    }
}

impl<K: Kinodynamics> ResolvedAcceleration<K> {
    pub fn new(kd: K, law: TaskLaw, redundancy: Redundancy) -> Result<Self, ControlError> {
        law.check()?;
        let n = kd.dof();
        redundancy.check(n)?;
        // as the URDF reader does: a limit that is not positive (or NaN) is no limit
        let effort = (0..n)
            .map(|i| match kd.joint_limits(i).effort {
                e if e > 0.0 => e,
                _ => f64::INFINITY,
            })
            .collect();
        let position_limits = (0..n)
            .map(|i| kd.joint_limits(i).position_bounds(kd.joint_kind(i)))
            .collect();
        let velocity_limits = (0..n).map(|i| kd.joint_limits(i).velocity).collect();
        Ok(Self {
            dls: DampedLeastSquares::new(redundancy.epsilon, redundancy.lambda_max),
            position_limits,
            velocity_limits,
            kd,
            law,
            redundancy,
            lookahead: 0.0,
            effort,
            jac: vec![0.0; 6 * n],
            qdd_0: vec![0.0; n],
            gravity_compensated: false,
            gravity: vec![0.0; n],
            torque_bound: TorqueBound::Clip,
            bounded: None,
        })
    }

    /// How the torques are kept within the effort limits: clipped (the default) or by
    /// the torque-bounded law ([`super::bounded`]; at most
    /// [`super::bounded::MAX_BOUNDED_JOINTS`] joints).
    pub fn set_torque_bound(&mut self, bound: TorqueBound) -> Result<(), ControlError> {
        bound.check(self.dof())?;
        let bounded = matches!(bound, TorqueBound::Bounded { .. });
        if bounded && self.bounded.is_none() {
            self.bounded = Some(Box::new(BoundedSolver::new(self.dof())));
        }
        // the bounded law reuses the damped solve's factor of J J^T
        self.dls.set_keep_factor(bounded);
        self.torque_bound = bound;
        Ok(())
    }
    pub fn torque_bound(&self) -> TorqueBound {
        self.torque_bound
    }
    /// The bounded law's solver (its warm start can be turned off), once
    /// [`Self::set_torque_bound`] has asked for the law.
    pub fn bounded_solver(&mut self) -> Option<&mut BoundedSolver> {
        self.bounded.as_deref_mut()
    }

    /// Replaces the effort limits (one per joint, positive; infinity for none). They
    /// start as the URDF's.
    pub fn set_effort_limits(&mut self, limits: &[f64]) -> Result<(), ControlError> {
        if limits.len() != self.dof() {
            return Err(ControlError::Length {
                what: "effort limits",
                len: limits.len(),
                dof: self.dof(),
            });
        }
        check_effort_limits(limits.iter().copied())?;
        self.effort.copy_from_slice(limits);
        Ok(())
    }

    /// Scales the effort limits by `scale` (finite and positive), as `udq track
    /// --effort-scale`, the experiment's `[control] effort_scale` and Python's
    /// `effort_scale` do: a weaker arm, or one pushed harder.
    pub fn scale_effort_limits(&mut self, scale: f64) -> Result<(), ControlError> {
        ControlError::check_sign("effort_scale", scale, true)?;
        check_effort_limits(self.effort.iter().map(|e| e * scale))?;
        for e in &mut self.effort {
            *e *= scale;
        }
        Ok(())
    }

    /// Whether the plant compensates gravity itself (as Baxter's firmware does): the
    /// command is then `RNEA(q, qd, qdd*) - g(q)` of the model, `M qdd* + C qd`, and the
    /// effort limits bound that command. Default false.
    pub fn set_gravity_compensated(&mut self, on: bool) {
        self.gravity_compensated = on;
    }
    pub fn gravity_compensated(&self) -> bool {
        self.gravity_compensated
    }

    pub fn dof(&self) -> usize {
        self.effort.len()
    }
    pub fn kinodynamics(&mut self) -> &mut K {
        &mut self.kd
    }
    pub fn effort_limits(&self) -> &[f64] {
        &self.effort
    }
    /// The Jacobian of the last [`Self::tick`] / [`Self::task_state`] call (6 x n,
    /// column-major).
    pub fn jacobian(&self) -> &[f64] {
        &self.jac
    }

    pub fn law(&self) -> TaskLaw {
        self.law
    }
    /// Replaces the law and its gains (finite, non-negative).
    pub fn set_law(&mut self, law: TaskLaw) -> Result<(), ControlError> {
        law.check()?;
        self.law = law;
        Ok(())
    }
    pub fn redundancy(&self) -> &Redundancy {
        &self.redundancy
    }
    /// Replaces the damping and null-space settings ([`Redundancy::check`]).
    pub fn set_redundancy(&mut self, redundancy: Redundancy) -> Result<(), ControlError> {
        redundancy.check(self.dof())?;
        self.dls = DampedLeastSquares::new(redundancy.epsilon, redundancy.lambda_max);
        self.dls
            .set_keep_factor(matches!(self.torque_bound, TorqueBound::Bounded { .. }));
        self.redundancy = redundancy;
        Ok(())
    }
    /// Sample-and-hold compensation (s).
    pub fn lookahead(&self) -> f64 {
        self.lookahead
    }
    /// Sample-and-hold compensation (s): the torque is held constant until the next tick,
    /// so it is evaluated at the state predicted this far ahead, `q + qd h + qdd* h^2 / 2`,
    /// `qd + qdd* h` (half the control period makes the hold error second order in the
    /// period). 0 (the default) evaluates at the measured state.
    pub fn set_lookahead(&mut self, h: f64) -> Result<(), ControlError> {
        ControlError::check_sign("lookahead", h, false)?;
        self.lookahead = h;
        Ok(())
    }

    /// Buffers for [`Self::tick`].
    pub fn new_tick(&self) -> Tick {
        Tick::new(self.dof())
    }

    /// Pose and spatial twist of the end effector.
    pub fn task_state(&mut self, q: &[f64], qd: &[f64]) -> Result<TaskState, ControlError> {
        let (pose, _) = self.kd.kinematics(q, qd, &mut self.jac)?;
        Ok(TaskState {
            pose,
            twist: twist_of(&self.jac, qd),
        })
    }

    /// One tick: measured `(q, qd)` and the desired motion in, clipped torques (and what
    /// led to them) out, into `out`. Allocates nothing, not even to report an error.
    ///
    /// `qdd* = J# (a - J_dot qd) + N qdd_0`, `tau = RNEA(q, qd, qdd*)` (at the state
    /// [`Self::lookahead`] ahead), which equals the eq-2 form `H qdd* + C qd + G`
    /// ([`Self::torque_eq2`]) in one pass.
    pub fn tick(
        &mut self,
        q: &[f64],
        qd: &[f64],
        des: &Desired,
        out: &mut Tick,
    ) -> Result<(), ControlError> {
        let n = self.dof();
        if q.len() != n || qd.len() != n {
            return Err(ControlError::State {
                q: q.len(),
                qd: qd.len(),
                dof: n,
            });
        }
        if !out.dof_ok(n) {
            return Err(ControlError::TickBuffers { dof: n });
        }
        ControlError::check_finite("q", q)?;
        ControlError::check_finite("qd", qd)?;
        des.check()?;
        let (pose, jdqd) = self.kd.kinematics(q, qd, &mut self.jac)?;
        let state = TaskState {
            pose,
            twist: twist_of(&self.jac, qd),
        };
        let null = if n > 6 {
            let r = &self.redundancy;
            for (i, q0) in self.qdd_0.iter_mut().enumerate() {
                *q0 = r.null_kp * (r.rest[i] - q[i]) - r.null_kd * qd[i];
            }
            if r.limit_kp > 0.0 {
                let m = r.limit_margin;
                for (q0, (&qi, &(lo, hi))) in self
                    .qdd_0
                    .iter_mut()
                    .zip(q.iter().zip(&self.position_limits))
                {
                    let w = (lo + m - qi).max(0.0) - (qi - (hi - m)).max(0.0);
                    *q0 += r.limit_kp * w;
                }
            }
            Some(self.qdd_0.as_slice())
        } else {
            None
        };
        // the law runs once J J^T is factored (it needs only J), so that the two overlap
        let law = self.law;
        let mut accel = Twist::zero();
        let info = self
            .dls
            .solve_with(
                &self.jac,
                || {
                    accel = law.acceleration(&state, des);
                    let a = accel.to_array();
                    let mut b = [0.0; 6];
                    for k in 0..6 {
                        b[k] = a[k] - jdqd[k];
                    }
                    b
                },
                null,
                &mut out.qdd,
            )
            .map_err(ControlError::Solve)?;
        ControlError::check_finite("commanded joint acceleration", &out.qdd)?;
        let h = self.lookahead;
        for i in 0..n {
            out.dynamics_q[i] = q[i] + h * qd[i] + 0.5 * h * h * out.qdd[i];
            out.dynamics_qd[i] = qd[i] + h * out.qdd[i];
        }
        self.kd
            .rnea(&out.dynamics_q, &out.dynamics_qd, &out.qdd, &mut out.tau)?;
        if self.gravity_compensated {
            self.kd.gravity(&out.dynamics_q, &mut self.gravity)?;
            for (t, g) in out.tau.iter_mut().zip(&self.gravity) {
                *t -= g;
            }
        }
        let mut clipped = 0;
        for ((t, u), &e) in out
            .tau
            .iter_mut()
            .zip(&mut out.tau_unclipped)
            .zip(&self.effort)
        {
            *u = *t;
            clipped += usize::from(t.abs() > e);
        }
        out.bound = BoundState::default();
        if let (TorqueBound::Bounded { keep, limits }, Some(solver)) =
            (self.torque_bound, self.bounded.as_deref_mut())
        {
            let mut outside = clipped > 0;
            if let Some(lb) = limits {
                for i in 0..n {
                    let v = self.velocity_limits[i];
                    solver.acc[i] = lb.interval(q[i], qd[i], self.position_limits[i], v);
                    let (lo, hi) = solver.acc[i];
                    outside |= out.qdd[i] < lo || out.qdd[i] > hi;
                }
            }
            if outside {
                out.bound = bounded_tick(
                    &mut self.kd,
                    &self.dls,
                    solver,
                    BoundedInputs {
                        law,
                        state: &state,
                        des,
                        accel,
                        keep,
                        with_acc: limits.is_some(),
                        effort: &self.effort,
                        jac: &self.jac,
                        damping: info.damping,
                    },
                    out,
                )?;
                clipped = if out.bound.infeasible || out.bound.fallback {
                    clipped
                } else {
                    0
                };
            }
        }
        for (t, &e) in out.tau.iter_mut().zip(&self.effort) {
            *t = t.clamp(-e, e);
        }
        out.clipped = clipped;
        out.accel = accel;
        out.state = state;
        out.sigma_min = info.sigma_min;
        out.sigma_min_exact = info.sigma_min_exact;
        out.damping = info.damping;
        Ok(())
    }

    /// The eq-2 form of the torque: `H(q) qdd + (C(q, qd) qd + G(q))`, from the mass
    /// matrix and the nonlinear effects (equal to `RNEA(q, qd, qdd)`). A check, not a hot
    /// path: it allocates its result.
    pub fn torque_eq2(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<Vec<f64>, ControlError> {
        let n = self.dof();
        let mut m = vec![0.0; n * n];
        self.kd.mass_matrix(q, &mut m)?;
        let mut h = vec![0.0; n];
        self.kd.nonlinear(q, qd, &mut h)?;
        Ok((0..n)
            .map(|i| (0..n).map(|j| m[i * n + j] * qdd[j]).sum::<f64>() + h[i])
            .collect())
    }

    /// The pose of the end effector at `q`.
    pub fn fk(&mut self, q: &[f64]) -> Result<UnitDualQuat<f64>, ControlError> {
        Ok(self.kd.fk(q)?)
    }
}

/// What [`bounded_tick`] needs of the tick.
struct BoundedInputs<'a> {
    law: TaskLaw,
    state: &'a TaskState,
    des: &'a Desired,
    accel: Twist<f64>,
    keep: Keep,
    with_acc: bool,
    effort: &'a [f64],
    jac: &'a [f64],
    /// The damping the tick's solve applied.
    damping: f64,
}

/// The bounded law once the unbounded command is known to leave the bounds: `out.qdd`
/// holds `qdd*` and `out.tau` / `out.tau_unclipped` its torques `tau*` at the dynamics
/// state.
/// Writes the bounded `qdd` and `tau` (`M qdd + h` at the same state,
/// `h = tau* - M qdd*`).
fn bounded_tick<K: Kinodynamics>(
    kd: &mut K,
    dls: &DampedLeastSquares,
    solver: &mut BoundedSolver,
    inp: BoundedInputs<'_>,
    out: &mut Tick,
) -> Result<BoundState, ControlError> {
    let n = out.qdd.len();
    kd.mass_matrix(&out.dynamics_q, &mut solver.m[..n * n])?;
    solver.null_space(inp.jac, dls.gram_factor());
    let mut keep = inp.keep;
    loop {
        // a_scaled, u1 = J# a_scaled, u0 = qdd* - u1
        let scaled = match keep {
            Keep::Direction | Keep::Nearest => inp.accel,
            Keep::Feedforward => inp.accel - inp.law.feedforward(inp.state, inp.des),
        };
        // undamped, J# = J^+ on the tick's own factor; damped, a second damped solve (on
        // a copy of the solver, so that its warm start stays the tick's)
        let b = scaled.to_array();
        let u1 = &mut solver.u1[..n];
        if !(inp.damping == 0.0 && dls.pseudo_inverse_on_factor(inp.jac, &b, u1)) {
            let mut d2 = dls.clone();
            d2.solve(inp.jac, &b, None, u1)?;
        }
        // out.qdd holds qdd* until a solve succeeds
        for i in 0..n {
            solver.u0[i] = out.qdd[i] - solver.u1[i];
        }
        let state = solver.solve(
            &out.tau_unclipped,
            inp.effort,
            inp.with_acc,
            keep,
            &mut out.qdd,
            &mut out.tau,
        );
        if state.infeasible && keep == Keep::Feedforward {
            keep = Keep::Nearest;
            continue;
        }
        // infeasible or a fallback: the solver wrote nothing, so out.qdd and out.tau are
        // still qdd* and tau*, exactly what clipping commands (the tick clips tau)
        return Ok(state);
    }
}

/// `J qd` for a column-major 6 x n Jacobian.
#[inline]
pub fn twist_of(jac: &[f64], qd: &[f64]) -> Twist<f64> {
    let mut t = [0.0; 6];
    for (col, &v) in jac.as_chunks::<6>().0.iter().zip(qd) {
        for k in 0..6 {
            t[k] = fma(col[k], v, t[k]);
        }
    }
    Twist::from_array(t)
}
