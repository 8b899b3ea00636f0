//! The paper's experiment (section 4) in simulation: the end effector turns a quarter
//! turn about a fixed vertical line while one of its axes keeps pointing at the line;
//! the coupled UDQ law and the decoupled law (with the same gains, and with tuned gains)
//! track it at 200 Hz on a plant that differs from the controller's model.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::Instant;
use udq_runtime::algebra::{Mat3, Quat, Twist, UnitDualQuat, Vec3};
use udq_runtime::control::{
    quaternion_error, solve_ik, tracking_errors, Desired, Redundancy, ResolvedAcceleration,
    ScrewTrajectory, TaskLaw,
};
use udq_runtime::kinematics::spatial_to_conventional;
use udq_runtime::sim::{Plant, PlantConfig, Rng};
use udq_runtime::{ChainModel, GenericChain, JointKind, Kinodynamics};

/// Proportional and derivative gains (scalar times identity).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    pub kp: f64,
    pub kv: f64,
}

/// Where the end effector starts and which line it turns about. Missing fields take the
/// robot's defaults ([`default_config_for`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryConfig {
    /// A point of the line (base frame, m).
    pub line_point: Option<[f64; 3]>,
    /// The line's direction (base frame).
    pub line_direction: Option<[f64; 3]>,
    /// Start position of the end effector (m).
    pub start_position: Option<[f64; 3]>,
    /// Start orientation, rotation matrix by rows.
    pub start_rotation: Option<[[f64; 3]; 3]>,
    /// Start orientation as a unit quaternion `(w, x, y, z)` (instead of
    /// `start_rotation`).
    pub start_quaternion: Option<[f64; 4]>,
    /// The IK seed (joint angles near the start pose).
    pub seed: Option<Vec<f64>>,
    /// Total angle (rad), default pi/2.
    pub angle: Option<f64>,
    /// Motion time T (s), default 18.
    pub duration: Option<f64>,
    /// Hold after the motion (s), default 2.
    pub hold: Option<f64>,
    /// Total simulated time (s), default `duration + hold`. Longer than that, the turn
    /// does not stop: it goes back and forth (each leg the cubic over `duration`) for the
    /// whole run, so that long runs keep moving.
    pub run_time: Option<f64>,
    /// Start the robot this far (m, base frame) from the trajectory's start instead of on it.
    pub start_offset: Option<[f64; 3]>,
    /// Start the robot at this pose instead (position, m, and unit quaternion `(w, x, y,
    /// z)`, both given), reached by inverse kinematics from the on-path configuration.
    pub robot_start_position: Option<[f64; 3]>,
    pub robot_start_quaternion: Option<[f64; 4]>,
}

/// Null-space and damping parameters (see `udq_runtime::control::Redundancy`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RedundancyConfig {
    pub epsilon: f64,
    pub lambda_max: f64,
    pub null_kp: f64,
    pub null_kd: f64,
    /// Joint-limit avoidance in the null space: gain (0, the default, turns it off) and
    /// the zone's width inside each limit (rad).
    pub limit_kp: f64,
    pub limit_margin: f64,
}

impl Default for RedundancyConfig {
    fn default() -> Self {
        let r = Redundancy::new(vec![]);
        Self {
            epsilon: r.epsilon,
            lambda_max: r.lambda_max,
            null_kp: r.null_kp,
            null_kd: r.null_kd,
            limit_kp: r.limit_kp,
            limit_margin: r.limit_margin,
        }
    }
}

/// Everything an experiment run depends on; loadable from TOML (`--config`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The robot the experiment is written for, if it is for one (a bundled experiment
    /// is picked by it; running it on another robot is an error).
    pub robot: Option<String>,
    pub trajectory: TrajectoryConfig,
    /// Controller rate (Hz), default 200.
    pub control_rate: f64,
    /// Integration rate of the simulator (Hz), default 1000 (RK4), a multiple of the
    /// control rate.
    pub sim_rate: f64,
    /// Statistics are taken over `t >= transient` (s), default 2.
    pub transient: f64,
    pub coupled: Gains,
    pub decoupled_same: Gains,
    /// The paper's tuned gains of the decoupled law (Decoup_opt), default 270 / 7.5.
    pub decoupled_opt: Gains,
    pub plant: PlantConfig,
    pub redundancy: RedundancyConfig,
    /// Evaluate the torque at the state predicted half a control period ahead
    /// (sample-and-hold compensation), default true.
    pub hold_compensation: bool,
    /// Hardware logs of the experiment, by column key (`coupled`, `decoupled_same`, ...):
    /// file names in the folder `udq track --logs DIR` names.
    pub logs: std::collections::BTreeMap<String, String>,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self {
            robot: None,
            trajectory: TrajectoryConfig::default(),
            control_rate: 200.0,
            sim_rate: 1000.0,
            transient: 2.0,
            coupled: Gains { kp: 190.0, kv: 6.0 },
            decoupled_same: Gains { kp: 190.0, kv: 6.0 },
            decoupled_opt: Gains { kp: 270.0, kv: 7.5 },
            plant: PlantConfig::default(),
            redundancy: RedundancyConfig::default(),
            hold_compensation: true,
            logs: Default::default(),
        }
    }
}

/// A fully resolved experiment for one robot.
#[derive(Clone, Debug)]
pub struct Setup {
    pub robot: String,
    pub model: ChainModel,
    pub trajectory: ScrewTrajectory,
    pub hold: f64,
    /// Total simulated time (s): `duration + hold`, or the configured `run_time`.
    pub run_time: f64,
    /// Joint angles on the trajectory's start pose.
    pub q_start_on_path: Vec<f64>,
    /// Where the robot actually starts (with the offset, if any).
    pub q_start: Vec<f64>,
    pub config: ExperimentConfig,
}

/// The experiments bundled with udq (`experiments/`): `(file name, TOML text)`.
pub const BUNDLED_EXPERIMENTS: &[(&str, &str)] = &[(
    "baxter_paper.toml",
    include_str!("../experiments/baxter_paper.toml"),
)];

/// Parses an experiment configuration (TOML); `origin` names it in errors.
pub fn parse_config(text: &str, origin: &str) -> Result<ExperimentConfig, String> {
    toml::from_str(text).map_err(|e| format!("{origin}: {e}"))
}

/// Reads and parses the experiment file `path` (`udq track --config`, `udq.track` from
/// Python); errors name the file.
pub fn read_config(path: &std::path::Path) -> Result<ExperimentConfig, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_config(&text, &path.display().to_string())
}

/// The bundled experiment written for `robot`, if there is one: what `udq track` runs
/// without `--config`.
pub fn bundled_for(robot: &str) -> Result<Option<ExperimentConfig>, String> {
    for (name, text) in BUNDLED_EXPERIMENTS {
        let cfg = parse_config(text, &format!("bundled experiment {name}"))?;
        if cfg.robot.as_deref() == Some(robot) {
            return Ok(Some(cfg));
        }
    }
    Ok(None)
}

/// The bundled experiment for `robot`, else the default configuration (a trajectory
/// derived from the arm's workspace).
pub fn default_config_for(robot: &str) -> Result<ExperimentConfig, String> {
    Ok(bundled_for(robot)?.unwrap_or_default())
}

fn smallest_singular_value(kd: &mut dyn Kinodynamics, q: &[f64]) -> f64 {
    let mut j = vec![0.0; 6 * kd.dof()];
    match kd.jacobian(q, &mut j) {
        Ok(()) => sigma_min_of(&j),
        Err(_) => 0.0,
    }
}

/// A default trajectory for any arm, derived from its reachable workspace: among 300
/// seeded random configurations (joint ranges shrunk by 20 %), the best-conditioned one
/// (largest smallest singular value of the Jacobian) whose tip is above the base and from
/// which the quarter turn stays reachable; the line is vertical, 0.2 m from the tip along
/// the tip axis that is most horizontal (so that axis points at the line).
pub fn derived_defaults(model: &ChainModel) -> Result<TrajectoryConfig, String> {
    let mut kd = GenericChain::new(model.clone());
    let n = model.dof();
    let mut rng = Rng::new(7);
    let mut candidates: Vec<(f64, Vec<f64>)> = (0..300)
        .map(|_| {
            let q: Vec<f64> = model
                .joints
                .iter()
                .map(|j| {
                    let (lo, hi) = match j.kind {
                        JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                        _ => (j.limits.lower, j.limits.upper),
                    };
                    let (lo, hi) = (
                        lo.max(-2.0 * std::f64::consts::PI),
                        hi.min(2.0 * std::f64::consts::PI),
                    );
                    let mid = 0.5 * (lo + hi);
                    mid + 0.8 * (hi - lo) * (rng.uniform() - 0.5)
                })
                .collect();
            (smallest_singular_value(&mut kd, &q), q)
        })
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, q) in candidates.into_iter().take(40) {
        let Ok(x) = kd.fk(&q) else { continue };
        let p = x.translation();
        if p.z < 0.0 {
            continue;
        }
        let r = x.rotation_matrix();
        let (axis, horiz) = (0..3)
            .map(|c| (c, (r.m[0][c].powi(2) + r.m[1][c].powi(2)).sqrt()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if horiz < 0.5 {
            continue;
        }
        let h = Vec3::new(r.m[0][axis] / horiz, r.m[1][axis] / horiz, 0.0);
        let c = p + h.scale(0.2);
        let cfg = TrajectoryConfig {
            line_point: Some([c.x, c.y, 0.0]),
            line_direction: Some([0.0, 0.0, 1.0]),
            start_position: Some(p.to_array()),
            start_rotation: Some(r.m),
            seed: Some(q.clone()),
            angle: Some(std::f64::consts::FRAC_PI_2),
            duration: Some(18.0),
            hold: Some(2.0),
            ..Default::default()
        };
        let Ok(traj) = trajectory_from(&cfg) else {
            continue;
        };
        let mut seed = q.clone();
        let ok = (0..=8).all(|k| {
            let des = traj.sample(traj.duration * k as f64 / 8.0);
            match solve_ik(&mut kd, &des.pose, &seed, 1e-9) {
                Ok(qs) => {
                    let ok = smallest_singular_value(&mut kd, &qs) > 0.02;
                    seed = qs;
                    ok
                }
                Err(_) => false,
            }
        });
        if ok && n > 0 {
            return Ok(cfg);
        }
    }
    Err("no well-conditioned start pose with a reachable quarter turn found; give the trajectory in a config file".into())
}

fn rotation_from_matrix(what: &str, m: [[f64; 3]; 3]) -> Result<Quat<f64>, String> {
    let rot = Quat::from_rotation_matrix(&Mat3 { m });
    // the matrix must be a rotation
    let back = rot.to_rotation_matrix();
    let dev = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| (back.m[i][j] - m[i][j]).abs())
        .fold(0.0, f64::max);
    if dev.is_nan() || dev >= 1e-6 {
        return Err(format!(
            "{what} is not a rotation matrix (off by {dev:.1e})"
        ));
    }
    Ok(rot)
}

/// A unit quaternion `(w, x, y, z)` given to 6 digits or so: its norm must be 1 within
/// 1e-4 (then it is normalised).
fn rotation_from_quaternion(what: &str, q: [f64; 4]) -> Result<Quat<f64>, String> {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-4 {
        return Err(format!(
            "{what} must be a unit quaternion (w, x, y, z); its norm is {norm}"
        ));
    }
    Ok(Quat::new(
        q[0] / norm,
        q[1] / norm,
        q[2] / norm,
        q[3] / norm,
    ))
}

fn trajectory_from(cfg: &TrajectoryConfig) -> Result<ScrewTrajectory, String> {
    let (Some(lp), Some(ld), Some(sp)) = (cfg.line_point, cfg.line_direction, cfg.start_position)
    else {
        return Err(
            "the trajectory needs line_point, line_direction, start_position and start_rotation (or start_quaternion)"
                .into(),
        );
    };
    let rot = match (cfg.start_rotation, cfg.start_quaternion) {
        (Some(_), Some(_)) => {
            return Err("give start_rotation or start_quaternion, not both".into());
        }
        (Some(sr), None) => rotation_from_matrix("start_rotation", sr)?,
        (None, Some(q)) => rotation_from_quaternion("start_quaternion", q)?,
        (None, None) => {
            return Err("the trajectory needs start_rotation or start_quaternion".into());
        }
    };
    let start = UnitDualQuat::from_rotation_translation(rot, Vec3::from_f64(sp));
    ScrewTrajectory::new(
        Vec3::from_f64(lp),
        Vec3::from_f64(ld),
        start,
        cfg.angle.unwrap_or(std::f64::consts::FRAC_PI_2),
        cfg.duration.unwrap_or(18.0),
    )
    .map_err(|e| e.to_string())
}

/// Fills the missing trajectory fields with the robot's defaults, solves the start
/// configuration, and checks the rates.
pub fn setup(robot: &str, model: ChainModel, config: ExperimentConfig) -> Result<Setup, String> {
    if let Some(r) = &config.robot {
        if r != robot {
            return Err(format!(
                "the experiment is written for robot '{r}', not '{robot}'"
            ));
        }
    }
    let t = &config.trajectory;
    let defaults = if t.line_point.is_some()
        && t.line_direction.is_some()
        && t.start_position.is_some()
        && (t.start_rotation.is_some() || t.start_quaternion.is_some())
    {
        TrajectoryConfig::default()
    } else {
        derived_defaults(&model)?
    };
    let t = &config.trajectory;
    let merged = TrajectoryConfig {
        line_point: t.line_point.or(defaults.line_point),
        line_direction: t.line_direction.or(defaults.line_direction),
        start_position: t.start_position.or(defaults.start_position),
        start_rotation: t.start_rotation.or(if t.start_quaternion.is_some() {
            None
        } else {
            defaults.start_rotation
        }),
        start_quaternion: t.start_quaternion.or(defaults.start_quaternion),
        seed: t.seed.clone().or(defaults.seed),
        angle: t.angle.or(defaults.angle),
        duration: t.duration.or(defaults.duration),
        hold: t.hold.or(defaults.hold),
        run_time: t.run_time,
        start_offset: t.start_offset.or(defaults.start_offset),
        robot_start_position: t.robot_start_position,
        robot_start_quaternion: t.robot_start_quaternion,
    };
    for (what, v) in [
        ("control_rate", config.control_rate),
        ("sim_rate", config.sim_rate),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{what} must be a positive number, not {v}"));
        }
    }
    let ratio = config.sim_rate / config.control_rate;
    if (ratio - ratio.round()).abs() > 1e-9 || ratio < 1.0 {
        return Err(format!(
            "sim_rate ({}) must be a whole multiple of control_rate ({})",
            config.sim_rate, config.control_rate
        ));
    }
    let mut trajectory = trajectory_from(&merged)?;
    let hold = merged.hold.unwrap_or(2.0);
    if !(hold.is_finite() && hold >= 0.0) {
        return Err(format!("hold must be a non-negative number, not {hold}"));
    }
    let run_time = match merged.run_time {
        None => trajectory.duration + hold,
        Some(r) if r.is_finite() && r > 0.0 => {
            if r > trajectory.duration + hold {
                trajectory = trajectory.repeated();
            }
            r
        }
        Some(r) => return Err(format!("run_time must be a positive number, not {r}")),
    };
    let n = model.dof();
    let seed = merged.seed.clone().unwrap_or_else(|| vec![0.0; n]);
    if seed.len() != n {
        return Err(format!(
            "the IK seed has {} entries for {n} joints",
            seed.len()
        ));
    }
    let mut kd = GenericChain::new(model.clone());
    let q_on = solve_ik(&mut kd, &trajectory.start, &seed, 1e-12).map_err(|e| e.to_string())?;
    let robot_start = match (merged.robot_start_position, merged.robot_start_quaternion) {
        (Some(p), Some(q)) => Some(UnitDualQuat::from_rotation_translation(
            rotation_from_quaternion("robot_start_quaternion", q)?,
            Vec3::from_f64(p),
        )),
        (None, None) => None,
        _ => {
            return Err(
                "give both robot_start_position and robot_start_quaternion, or neither".into(),
            )
        }
    };
    let q_start = match (robot_start, merged.start_offset) {
        (Some(_), Some(off)) if off.iter().any(|v| *v != 0.0) => {
            return Err("give robot_start_* or start_offset, not both".into());
        }
        (Some(x), _) => {
            solve_ik(&mut kd, &x, &q_on, 1e-12).map_err(|e| format!("robot start pose: {e}"))?
        }
        (None, Some(off)) if off.iter().any(|v| *v != 0.0) => {
            let x0 = trajectory.start;
            let moved = UnitDualQuat::from_rotation_translation(
                x0.rotation(),
                x0.translation() + Vec3::from_f64(off),
            );
            solve_ik(&mut kd, &moved, &q_on, 1e-12).map_err(|e| format!("start offset: {e}"))?
        }
        (None, _) => q_on.clone(),
    };
    Ok(Setup {
        robot: robot.to_string(),
        model,
        trajectory,
        hold,
        run_time,
        q_start_on_path: q_on,
        q_start,
        config: ExperimentConfig {
            trajectory: merged,
            ..config
        },
    })
}

/// One logged control tick (errors from the true, not the measured, state).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub t: f64,
    pub p_d: [f64; 3],
    pub p_c: [f64; 3],
    pub quat_d: [f64; 4],
    pub quat_c: [f64; 4],
    /// `p_d - p_c` (m).
    pub pos_err: [f64; 3],
    /// Rotation vector of `q_d q_c*` (rad).
    pub orient_err: [f64; 3],
    /// End-effector point velocity error (m/s) and angular velocity error (rad/s).
    pub lin_vel_err: [f64; 3],
    pub ang_vel_err: [f64; 3],
    pub e_pos: f64,
    pub e_orient: f64,
    pub tau: Vec<f64>,
    pub clipped: usize,
    pub sigma_min: f64,
    pub tick_ns: u64,
    /// `| |x x*| - 1 |` of the pose the controller computed this tick: the larger of
    /// `|r.r - 1|` and `|2 r.d|` for `x = r + eps d` (0 for an exactly unit dual
    /// quaternion).
    pub pose_norm_err: f64,
}

/// A whole run.
#[derive(Clone, Debug)]
pub struct RunLog {
    pub name: String,
    pub law: TaskLaw,
    /// The ticks kept in memory, for the figures and the comparison with hardware logs:
    /// every tick up to [`KEPT_ROWS`] ticks, every `stride`-th beyond (the CSV log has
    /// them all).
    pub rows: Vec<Row>,
    pub stride: usize,
    /// Every tick's statistics over `t >= transient` (the configured one), accumulated as
    /// the run went.
    pub stats: RunStats,
    /// Ticks after which the plant stood beyond a URDF position limit, and the first of
    /// them: `(time, joint name, position)`.
    pub limit_violations: usize,
    pub first_limit_violation: Option<(f64, String, f64)>,
    /// Wall-clock time of the whole simulation (s).
    pub wall_s: f64,
}

/// How many ticks a run keeps in memory before it keeps only every few (see
/// [`RunLog::rows`]): 100 s at 200 Hz. Runs of any length then take bounded memory.
pub const KEPT_ROWS: usize = 20_000;

/// The Table-1 statistics of a run (and a few more).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub rmse_orient_rad: f64,
    pub std_orient_rad: f64,
    pub rmse_pos_m: f64,
    pub std_pos_m: f64,
    pub max_orient_rad: f64,
    pub max_pos_m: f64,
    pub rms_torque_nm: f64,
    pub tick_us_median: f64,
    /// 99th percentile and maximum of the controller tick's wall time (us).
    pub tick_us_p99: f64,
    pub tick_us_max: f64,
    /// Fraction of ticks in which at least one torque was clipped.
    pub clipped_fraction: f64,
    /// Ticks after which a joint stood beyond its URDF position limit, and the time (s)
    /// of the first (`None` when there was none).
    pub limit_violation_ticks: usize,
    pub first_limit_violation_s: Option<f64>,
    /// The largest `| |x x*| - 1 |` of the controller's poses over every tick.
    pub max_pose_norm_err: f64,
}

/// RMSE and population standard deviation (the recipe of the paper's logs).
pub fn rmse_std(v: &[f64]) -> (f64, f64) {
    let mut m = Moments::default();
    v.iter().for_each(|&x| m.push(x));
    (m.rms(), m.std())
}

/// Running mean, variance (Welford) and mean square of a series.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    n: usize,
    mean: f64,
    m2: f64,
    sum_sq: f64,
}

impl Moments {
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.sum_sq += x * x;
    }
    /// Root mean square (NaN for no samples).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }
    /// Population standard deviation (NaN for no samples).
    pub fn std(&self) -> f64 {
        (self.m2 / self.n as f64).sqrt()
    }
}

/// Tick wall times in logarithmic bins 0.5 % wide from 1 ns to 100 s: quantiles within
/// 0.5 % in constant memory.
#[derive(Clone, Debug, PartialEq)]
pub struct TickHistogram {
    bins: Vec<u32>,
    count: usize,
    max_ns: u64,
}

impl Default for TickHistogram {
    fn default() -> Self {
        Self {
            bins: vec![0; Self::bin(u64::MAX) + 1],
            count: 0,
            max_ns: 0,
        }
    }
}

impl TickHistogram {
    const RATIO: f64 = 1.005;
    fn bin(ns: u64) -> usize {
        let ns = (ns.max(1) as f64).min(1e11);
        (ns.ln() / Self::RATIO.ln()).floor() as usize
    }
    pub fn push(&mut self, ns: u64) {
        self.bins[Self::bin(ns)] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }
    /// The `p` quantile (us): the geometric middle of its bin; the maximum exactly.
    pub fn quantile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        if p >= 1.0 {
            return self.max_ns as f64 / 1e3;
        }
        let rank = ((self.count as f64 - 1.0) * p).round() as usize;
        let mut seen = 0usize;
        for (b, &c) in self.bins.iter().enumerate() {
            seen += c as usize;
            if seen > rank {
                let ns = Self::RATIO.powf(b as f64 + 0.5);
                return (ns / 1e3).min(self.max_ns as f64 / 1e3);
            }
        }
        self.max_ns as f64 / 1e3
    }
}

/// The statistics of a run, accumulated row by row in memory that does not grow with the
/// run: the tracking errors over `t >= transient`, the torques, the tick times, clipping
/// and the poses' unit norm. [`summarize`] and the simulation both fold rows through it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunStats {
    pub transient: f64,
    orient: Moments,
    pos: Moments,
    max_orient: f64,
    max_pos: f64,
    /// Per joint, over the window (the paper's Fig 5).
    tau_window: Vec<Moments>,
    tau_sq_sum: f64,
    tau_count: usize,
    ticks: TickHistogram,
    rows: usize,
    clipped_rows: usize,
    max_pose_norm_err: f64,
}

impl RunStats {
    pub fn new(transient: f64, joints: usize) -> Self {
        Self {
            transient,
            orient: Moments::default(),
            pos: Moments::default(),
            max_orient: 0.0,
            max_pos: 0.0,
            tau_window: vec![Moments::default(); joints],
            tau_sq_sum: 0.0,
            tau_count: 0,
            ticks: TickHistogram::default(),
            rows: 0,
            clipped_rows: 0,
            max_pose_norm_err: 0.0,
        }
    }

    pub fn push(&mut self, r: &Row) {
        self.rows += 1;
        if r.t >= self.transient - 1e-9 {
            self.orient.push(r.e_orient);
            self.pos.push(r.e_pos);
            self.max_orient = self.max_orient.max(r.e_orient);
            self.max_pos = self.max_pos.max(r.e_pos);
            for (m, &t) in self.tau_window.iter_mut().zip(&r.tau) {
                m.push(t);
            }
        }
        self.tau_sq_sum += r.tau.iter().map(|t| t * t).sum::<f64>();
        self.tau_count += r.tau.len();
        self.ticks.push(r.tick_ns);
        self.clipped_rows += usize::from(r.clipped > 0);
        self.max_pose_norm_err = self.max_pose_norm_err.max(r.pose_norm_err);
    }

    /// The standard deviation of joint `j`'s torque over the window.
    pub fn torque_std(&self, j: usize) -> f64 {
        self.tau_window.get(j).map_or(f64::NAN, Moments::std)
    }

    pub fn summary(
        &self,
        limit_violations: usize,
        first_limit_violation_s: Option<f64>,
    ) -> Summary {
        Summary {
            rmse_orient_rad: self.orient.rms(),
            std_orient_rad: self.orient.std(),
            rmse_pos_m: self.pos.rms(),
            std_pos_m: self.pos.std(),
            max_orient_rad: self.max_orient,
            max_pos_m: self.max_pos,
            rms_torque_nm: (self.tau_sq_sum / self.tau_count.max(1) as f64).sqrt(),
            tick_us_median: self.ticks.quantile_us(0.5),
            tick_us_p99: self.ticks.quantile_us(0.99),
            tick_us_max: self.ticks.quantile_us(1.0),
            clipped_fraction: self.clipped_rows as f64 / self.rows.max(1) as f64,
            limit_violation_ticks: limit_violations,
            first_limit_violation_s,
            max_pose_norm_err: self.max_pose_norm_err,
        }
    }
}

impl RunLog {
    /// The statistics over every tick of the run, with its configured transient.
    pub fn summary(&self) -> Summary {
        self.summary_of(&self.stats)
    }

    /// The statistics over `t >= transient`: the ones accumulated over every tick for the
    /// run's own transient, else those of the rows the run kept (all of them for runs of
    /// up to [`KEPT_ROWS`] ticks).
    pub fn stats_for(&self, transient: f64) -> std::borrow::Cow<'_, RunStats> {
        if transient == self.stats.transient {
            return std::borrow::Cow::Borrowed(&self.stats);
        }
        let n = self.rows.first().map_or(0, |r| r.tau.len());
        let mut st = RunStats::new(transient, n);
        self.rows.iter().for_each(|r| st.push(r));
        std::borrow::Cow::Owned(st)
    }

    fn summary_of(&self, st: &RunStats) -> Summary {
        st.summary(
            self.limit_violations,
            self.first_limit_violation.as_ref().map(|v| v.0),
        )
    }
}

/// The statistics over `t >= transient` ([`RunLog::stats_for`]).
pub fn summarize(log: &RunLog, transient: f64) -> Summary {
    log.summary_of(&log.stats_for(transient))
}

/// `f` over `items` on at most `threads` worker threads (each takes the next item when it
/// is done), results in `items` order; `None` for an item whose worker panicked. `done`
/// counts the finished items, for a progress line.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    done: &std::sync::atomic::AtomicUsize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<Option<R>> {
    use std::sync::atomic::Ordering::SeqCst;
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, items.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, SeqCst);
                let Some(item) = items.get(k) else { break };
                let r = f(item);
                if let Ok(mut slot) = slots[k].lock() {
                    *slot = Some(r);
                }
                done.fetch_add(1, SeqCst);
            });
        }
    });
    slots
        .into_iter()
        .map(|s| s.into_inner().ok().flatten())
        .collect()
}

/// The number of cores, for [`parallel_map`].
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Which implementation the controller runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    Generic,
    Generated,
}

/// Simulates one controller on the setup, on the chosen path. The controller is
/// statically dispatched on either path (the generated robot through
/// [`udq_generated::with_robot`]).
pub fn run(setup: &Setup, name: &str, law: TaskLaw, path: Path) -> Result<RunLog, String> {
    run_to(setup, name, law, path, None)
}

/// [`run`], writing every tick to the CSV file `csv` as it goes ([`csv_header`],
/// [`write_csv_line`]).
pub fn run_to(
    setup: &Setup,
    name: &str,
    law: TaskLaw,
    path: Path,
    csv: Option<&std::path::Path>,
) -> Result<RunLog, String> {
    match path {
        Path::Generic => run_with(
            setup,
            name,
            law,
            GenericChain::new(setup.model.clone()),
            csv,
        ),
        Path::Generated => {
            struct Run<'a>(&'a Setup, &'a str, TaskLaw, Option<&'a std::path::Path>);
            impl udq_generated::RobotFn for Run<'_> {
                type Output = Result<RunLog, String>;
                fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) -> Self::Output {
                    run_with(self.0, self.1, self.2, robot, self.3)
                }
            }
            udq_generated::with_robot(&setup.robot, Run(setup, name, law, csv))
                .map_err(|e| e.to_string())?
        }
    }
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
pub fn run_with<K: Kinodynamics>(
    setup: &Setup,
    name: &str,
    law: TaskLaw,
    kd: K,
    csv: Option<&std::path::Path>,
) -> Result<RunLog, String> {
    use std::io::Write;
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
    let mut ctrl = ResolvedAcceleration::new(kd, law, redundancy).map_err(|e| e.to_string())?;
    if cfg.hold_compensation {
        ctrl.set_lookahead(0.5 / cfg.control_rate)
            .map_err(|e| e.to_string())?;
    }
    ctrl.set_gravity_compensated(cfg.plant.gravity_compensation);
    let mut plant = Plant::new(&setup.model, cfg.plant.clone(), &setup.q_start);
    let dt = 1.0 / cfg.control_rate;
    let substeps = (cfg.sim_rate / cfg.control_rate).round() as usize;
    let total = setup.run_time;
    let ticks = (total * cfg.control_rate).round() as usize + 1;
    // before the first tick takes effect the robot holds itself against gravity; the
    // torques in flight are a ring of `delay_ticks` buffers
    let mut hold = vec![0.0; n];
    if !cfg.plant.gravity_compensation {
        ctrl.kinodynamics()
            .gravity(&setup.q_start, &mut hold)
            .map_err(|e| e.to_string())?;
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
                .map_err(|e| format!("cannot create {}: {e}", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            w.write_all(csv_header(&joint_names).as_bytes())
                .map_err(|e| format!("{}: {e}", p.display()))?;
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
            .map_err(|e| format!("{name}: controller failed at tick {k} (t = {t:.3} s): {e}"))?;
        let tick_ns = t0.elapsed().as_nanos() as u64;
        let sigma_min = if tick.sigma_min_exact {
            tick.sigma_min
        } else {
            sigma_min_of(ctrl.jacobian())
        };
        let truth = ctrl
            .task_state(&plant.q, &plant.qd)
            .map_err(|e| format!("{name}: tick {k}: {e}"))?;
        let r = row(
            t,
            &des,
            &truth.pose,
            &truth.twist,
            &tick.tau,
            tick.clipped,
            sigma_min,
            tick_ns,
            pose_norm_err(&tick.state.pose),
        );
        stats.push(&r);
        if let Some((w, p)) = &mut csv {
            write_csv_line(w, &r).map_err(|e| format!("{}: {e}", p.display()))?;
        }
        if k % stride == 0 {
            rows.push(r);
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
            .map_err(|e| format!("{name}: {e}"))?;
        if let Some(i) = (0..n).find(|&i| plant.q[i] < limits[i].0 || plant.q[i] > limits[i].1) {
            limit_violations += 1;
            if first_limit_violation.is_none() {
                let joint = setup.model.joints[i].name.clone();
                first_limit_violation = Some((t + dt, joint, plant.q[i]));
            }
        }
    }
    if let Some((mut w, p)) = csv {
        w.flush().map_err(|e| format!("{}: {e}", p.display()))?;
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

#[allow(clippy::too_many_arguments)]
fn row(
    t: f64,
    des: &Desired,
    x_c: &UnitDualQuat<f64>,
    w_c: &Twist<f64>,
    tau: &[f64],
    clipped: usize,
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
        clipped,
        sigma_min,
        tick_ns,
        pose_norm_err,
    }
}

/// The CSV log's header line (with its newline).
pub fn csv_header(joint_names: &[String]) -> String {
    let mut s = String::from(
        "t,px_d,py_d,pz_d,px,py,pz,qw_d,qx_d,qy_d,qz_d,qw,qx,qy,qz,ex,ey,ez,erx,ery,erz,evx,evy,evz,ewx,ewy,ewz,e_pos,e_orient",
    );
    for j in joint_names {
        s.push_str(&format!(",tau_{j}"));
    }
    s.push_str(",clipped,sigma_min,tick_ns,pose_norm_err\n");
    s
}

/// One tick of the CSV log (with its newline).
pub fn write_csv_line(w: &mut impl std::io::Write, r: &Row) -> std::io::Result<()> {
    write!(w, "{:.3}", r.t)?;
    for v in r
        .p_d
        .iter()
        .chain(&r.p_c)
        .chain(&r.quat_d)
        .chain(&r.quat_c)
        .chain(&r.pos_err)
        .chain(&r.orient_err)
        .chain(&r.lin_vel_err)
        .chain(&r.ang_vel_err)
        .chain([&r.e_pos, &r.e_orient])
        .chain(&r.tau)
    {
        write!(w, ",{v:e}")?;
    }
    writeln!(
        w,
        ",{},{:e},{},{:e}",
        r.clipped, r.sigma_min, r.tick_ns, r.pose_norm_err
    )
}
