//! The closed-loop simulation of one controller (and the pool that runs several).

use super::*;
use anyhow::{Context, Result};

/// `f` over `items` on `threads` worker threads (rayon's work stealing), results in
/// `items` order, with a progress bar for `what` on a terminal (indicatif; nothing when
/// standard error is not one). A panic in `f` is resumed on the caller, as a plain
/// iterator would.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    what: &str,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    use rayon::prelude::*;
    let bar = progress_bar(items.len(), what);
    let step = |x: &T| {
        let r = f(x);
        bar.inc(1);
        r
    };
    let out = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.clamp(1, items.len().max(1)))
        .build()
    {
        Ok(pool) => pool.install(|| items.par_iter().map(step).collect()),
        // no threads to be had: the same map on this one
        Err(_) => items.iter().map(step).collect(),
    };
    bar.finish_and_clear();
    out
}

/// A progress bar of `len` steps on standard error, drawn only when it is a terminal.
pub fn progress_bar(len: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "  {msg} [{bar:30}] {pos}/{len} ({elapsed}, about {eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}

/// The number of cores, for [`parallel_map`].
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Simulates one controller on the setup, on the chosen path. The controller is
/// statically dispatched on either path (the generated robot through
/// [`udq_generated::with_robot`]).
pub fn run(setup: &Setup, name: &str, law: TaskLaw, path: Backend) -> Result<RunLog> {
    run_to(setup, name, law, path, None)
}

/// [`run`], writing every tick to the CSV file `csv` as it goes ([`csv_header`],
/// [`write_csv_line`]).
pub fn run_to(
    setup: &Setup,
    name: &str,
    law: TaskLaw,
    path: Backend,
    csv: Option<&std::path::Path>,
) -> Result<RunLog> {
    run_bounded_to(setup, name, law, BoundMode::Clip, path, csv)
}

/// [`run_to`] with the torques kept within the effort limits by `bound` (the
/// configuration's `[control]` settings say how).
pub fn run_bounded_to(
    setup: &Setup,
    name: &str,
    law: TaskLaw,
    bound: BoundMode,
    path: Backend,
    csv: Option<&std::path::Path>,
) -> Result<RunLog> {
    let spec = RunSpec {
        name,
        law,
        bound,
        csv,
    };
    match path {
        Backend::Generic => run_with(setup, spec, GenericChain::new(setup.model.clone())),
        Backend::Generated => {
            struct Run<'a>(&'a Setup, RunSpec<'a>);
            impl udq_generated::RobotFn for Run<'_> {
                type Output = Result<RunLog>;
                fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) -> Self::Output {
                    run_with(self.0, self.1, robot)
                }
            }
            udq_generated::with_robot(&setup.robot, Run(setup, spec))?
        }
    }
}

/// One run's controller and where its log goes.
#[derive(Clone, Copy, Debug)]
pub struct RunSpec<'a> {
    pub name: &'a str,
    pub law: TaskLaw,
    pub bound: BoundMode,
    pub csv: Option<&'a std::path::Path>,
}

/// The smallest singular value of a 6 x n column-major Jacobian (0 for n < 6), for the
/// logs (the controller itself never needs it above epsilon): from the eigenvalues of
/// `J J^T`, not from nalgebra's SVD, which loses accuracy near small singular values
/// (dimforge/nalgebra#1172).
pub fn sigma_min_of(jac: &[f64]) -> f64 {
    let n = jac.len() / 6;
    if n < 6 {
        return 0.0;
    }
    let j = nalgebra::DMatrix::from_column_slice(6, n, jac);
    (&j * j.transpose())
        .symmetric_eigenvalues()
        .min()
        .max(0.0)
        .sqrt()
}

/// Simulates one controller on the setup with the given kinematics / dynamics.
pub fn run_with<K: Kinodynamics>(setup: &Setup, spec: RunSpec<'_>, kd: K) -> Result<RunLog> {
    use std::io::Write;
    let RunSpec {
        name,
        law,
        bound,
        csv,
    } = spec;
    let started = Instant::now();
    let cfg = &setup.config;
    let n = setup.model.dof();
    let r = cfg.redundancy;
    let redundancy = Redundancy {
        epsilon: r.epsilon,
        lambda_max: r.lambda_max,
        null_kp: r.null_kp,
        null_kd: r.null_kd,
        rest: setup.q_start_on_path.clone(),
        limit_kp: r.limit_kp,
        limit_margin: r.limit_margin,
    };
    let mut ctrl = ResolvedAcceleration::new(kd, law, redundancy)?;
    if cfg.hold_compensation {
        ctrl.set_lookahead(0.5 / cfg.control_rate)?;
    }
    ctrl.set_gravity_compensated(cfg.plant.gravity_compensation);
    ctrl.scale_effort_limits(cfg.control.effort_scale)?;
    // the plant accepts the same scaled limits
    let effort = ctrl.effort_limits().to_vec();
    ctrl.set_torque_bound(cfg.control.torque_bound(bound, cfg.control_rate))?;
    let mut plant = Plant::new(&setup.model, cfg.plant.clone(), &setup.q_start);
    let dt = 1.0 / cfg.control_rate;
    let substeps = (cfg.sim_rate / cfg.control_rate).round() as usize;
    let total = setup.run_time;
    let ticks = (total * cfg.control_rate).round() as usize + 1;
    // before the first tick takes effect the robot holds itself against gravity; the
    // torques in flight are a ring of `delay_ticks` buffers
    let mut hold = vec![0.0; n];
    if !cfg.plant.gravity_compensation {
        ctrl.kinodynamics().gravity(&setup.q_start, &mut hold)?;
    }
    let mut queue: VecDeque<Vec<f64>> = (0..cfg.plant.delay_ticks).map(|_| hold.clone()).collect();
    let mut tick = ctrl.new_tick();
    let mut applied = hold.clone();
    let stride = ticks.div_ceil(KEPT_ROWS);
    let mut rows = Vec::with_capacity(ticks.div_ceil(stride));
    let mut stats = RunStats::new(cfg.transient, n);
    let joint_names: Vec<String> = setup.model.joints.iter().map(|j| j.name.clone()).collect();
    let mut csv = match csv {
        Some(p) => {
            let f = std::fs::File::create(p)
                .with_context(|| format!("cannot create {}", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            w.write_all(csv_header(&joint_names).as_bytes())
                .with_context(|| format!("{}", p.display()))?;
            Some((w, p))
        }
        None => None,
    };
    // the URDF position limits the plant must not pass silently (continuous joints have none)
    let limits: Vec<(f64, f64)> = setup
        .model
        .joints
        .iter()
        .map(|j| j.limits.position_bounds(j.kind))
        .collect();
    let (mut limit_violations, mut first_limit_violation) = (0usize, None);
    for k in 0..ticks {
        let t = k as f64 * dt;
        let (qm, qdm) = plant.measure();
        let des = setup.trajectory.sample(t);
        let t0 = Instant::now();
        ctrl.tick(&qm, &qdm, &des, &mut tick)
            .with_context(|| format!("{name}: controller failed at tick {k} (t = {t:.3} s)"))?;
        let tick_ns = t0.elapsed().as_nanos() as u64;
        let sigma_min = if tick.sigma_min_exact {
            tick.sigma_min
        } else {
            sigma_min_of(ctrl.jacobian())
        };
        let truth = ctrl
            .task_state(&plant.q, &plant.qd)
            .with_context(|| format!("{name}: tick {k}"))?;
        let r = row(
            t,
            &des,
            &truth.pose,
            &truth.twist,
            &tick.tau,
            TickBound::of(&tick, &effort),
            sigma_min,
            tick_ns,
            pose_norm_err(&tick.state.pose),
        );
        stats.push(&r);
        if let Some((w, p)) = &mut csv {
            write_csv_line(w, &r).with_context(|| format!("{}", p.display()))?;
        }
        if k % stride == 0 {
            rows.push(r);
        }
        // the actuators deliver at most their (scaled) limits: a no-op for both bound
        // modes, whose torques are within them
        for (t, e) in tick.tau.iter_mut().zip(&effort) {
            *t = t.clamp(-e, *e);
        }
        match queue.pop_front() {
            Some(mut oldest) => {
                applied.copy_from_slice(&oldest);
                oldest.copy_from_slice(&tick.tau);
                queue.push_back(oldest);
            }
            None => applied.copy_from_slice(&tick.tau),
        }
        plant
            .step(&applied, dt, substeps, k, t)
            .with_context(|| name.to_string())?;
        if let Some(i) = (0..n).find(|&i| plant.q[i] < limits[i].0 || plant.q[i] > limits[i].1) {
            limit_violations += 1;
            if first_limit_violation.is_none() {
                let joint = setup.model.joints[i].name.clone();
                first_limit_violation = Some((t + dt, joint, plant.q[i]));
            }
        }
    }
    if let Some((mut w, p)) = csv {
        w.flush().with_context(|| format!("{}", p.display()))?;
    }
    Ok(RunLog {
        name: name.to_string(),
        law,
        rows,
        stride,
        stats,
        limit_violations,
        first_limit_violation,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The process's peak resident memory (MB), where the system reports it (Linux).
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// `| |x x*| - 1 |` of a dual quaternion `x = r + eps d`: `x x* = r.r + eps 2 r.d`
/// ([`DualQuat::norm_squared`](udq_runtime::algebra::DualQuat::norm_squared)), so the
/// larger of `|r.r - 1|` and `|2 r.d|`.
pub fn pose_norm_err(x: &UnitDualQuat<f64>) -> f64 {
    let nn = x.as_dual_quat().norm_squared();
    (nn.re - 1.0).abs().max(nn.du.abs())
}

/// What the torque bound did in one tick, for its row.
#[derive(Clone, Copy, Debug)]
struct TickBound {
    clipped: usize,
    at_bound: bool,
    scale: f64,
    torque_ratio: f64,
}

impl TickBound {
    fn of(tick: &udq_runtime::control::Tick, effort: &[f64]) -> Self {
        let torque_ratio = tick
            .tau
            .iter()
            .zip(effort)
            .filter(|(_, e)| e.is_finite())
            .map(|(t, e)| t.abs() / e)
            .fold(0.0, f64::max);
        Self {
            clipped: tick.clipped,
            at_bound: tick.clipped > 0 || tick.bound.at_bound(),
            scale: tick.bound.scale,
            torque_ratio,
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn row(
    t: f64,
    des: &Desired,
    x_c: &UnitDualQuat<f64>,
    w_c: &Twist<f64>,
    tau: &[f64],
    bound: TickBound,
    sigma_min: f64,
    tick_ns: u64,
    pose_norm_err: f64,
) -> Row {
    let (e_pos, e_orient) = tracking_errors(&des.pose, x_c);
    let (p_d, p_c) = (des.pose.translation(), x_c.translation());
    let (pd_d, _) = spatial_to_conventional(p_d, &des.twist, &Twist::zero());
    let (pd_c, _) = spatial_to_conventional(p_c, w_c, &Twist::zero());
    let qe = quaternion_error(des.pose.rotation(), x_c.rotation());
    // rotation vector of q_d q_c*: angle e_orient about the unit vector part
    let s = qe.norm();
    let rv = if s > 0.0 {
        qe.scale(e_orient / s)
    } else {
        qe.scale(2.0)
    };
    Row {
        t,
        p_d: p_d.to_array(),
        p_c: p_c.to_array(),
        quat_d: des.pose.rotation().to_array(),
        quat_c: x_c.rotation().to_array(),
        pos_err: (p_d - p_c).to_array(),
        orient_err: rv.to_array(),
        lin_vel_err: (pd_d - pd_c).to_array(),
        ang_vel_err: (des.twist.re - w_c.re).to_array(),
        e_pos,
        e_orient,
        tau: tau.to_vec(),
        clipped: bound.clipped,
        at_bound: bound.at_bound,
        scale: bound.scale,
        torque_ratio: bound.torque_ratio,
        sigma_min,
        tick_ns,
        pose_norm_err,
    }
}
