//! The experiment file: its schema (TOML, `--config`), its defaults and the bundled
//! experiments.

use super::*;
pub use crate::laws::{BoundMode, GainTables, Gains};
use anyhow::{anyhow, Context, Result};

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

/// `[control]`: the torque bound and the effort limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// `"clip"` (default) or `"bounded"`. The paper's columns always clip (so that Table 1
    /// is the authors' law); `"bounded"` adds the columns `coupled_bounded` and
    /// `decoupled_bounded` (the coupled and `decoupled_same` gains, bounded) to `udq track`.
    pub torque_bound: BoundMode,
    /// What the bounded law keeps when the command is infeasible.
    pub keep: Keep,
    /// The URDF effort limits scaled by this for the controller (and the torques the
    /// plant accepts), default 1.
    pub effort_scale: f64,
    /// Joint position and velocity limits as acceleration bounds in the bounded law
    /// (`LimitBounds`, viability form, the control period as its horizon), default off.
    pub limit_bounds: bool,
    /// The deceleration (rad/s^2) the viability bound counts on, default 20.
    pub max_deceleration: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            torque_bound: BoundMode::Clip,
            keep: Keep::Nearest,
            effort_scale: 1.0,
            limit_bounds: false,
            max_deceleration: 20.0,
        }
    }
}

impl ControlConfig {
    /// The runtime's setting for a run in `mode` at `control_rate` (Hz).
    pub fn torque_bound(&self, mode: BoundMode, control_rate: f64) -> TorqueBound {
        match mode {
            BoundMode::Clip => TorqueBound::Clip,
            BoundMode::Bounded => TorqueBound::Bounded {
                keep: self.keep,
                limits: self.limit_bounds.then(|| LimitBounds {
                    period: 1.0 / control_rate,
                    max_deceleration: self.max_deceleration,
                }),
            },
        }
    }

    /// A positive, finite effort scale and deceleration.
    pub fn check(&self) -> Result<()> {
        for (what, v) in [
            ("effort_scale", self.effort_scale),
            ("max_deceleration", self.max_deceleration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(anyhow!("[control] {what} = {v} must be positive"));
            }
        }
        Ok(())
    }
}

/// Everything an experiment run depends on; loadable from TOML (`--config`).
///
/// (Unknown keys are refused by [`GainTables`], which the keys that are not settings reach:
/// serde's `deny_unknown_fields` does not combine with `flatten`.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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
    /// The gains of the laws of [`crate::laws::LAWS`] that take theirs from the file:
    /// tables named after them (`[coupled]`, `[decoupled_same]`, `[decoupled_opt]`), at
    /// the table's defaults when left out (the paper's 190 / 6, and 270 / 7.5 for
    /// `decoupled_opt`, the paper's Decoup_opt).
    #[serde(flatten)]
    pub gains: GainTables,
    pub plant: PlantConfig,
    pub redundancy: RedundancyConfig,
    /// Evaluate the torque at the state predicted half a control period ahead
    /// (sample-and-hold compensation), default true.
    pub hold_compensation: bool,
    /// How torques are kept within the effort limits, and the limits themselves.
    pub control: ControlConfig,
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
            gains: GainTables::default(),
            plant: PlantConfig::default(),
            redundancy: RedundancyConfig::default(),
            hold_compensation: true,
            control: ControlConfig::default(),
            logs: Default::default(),
        }
    }
}

/// The experiments bundled with udq (`experiments/`): `(file name, TOML text)`.
pub const BUNDLED_EXPERIMENTS: &[(&str, &str)] = &[(
    "baxter_paper.toml",
    include_str!("../../experiments/baxter_paper.toml"),
)];

/// Parses an experiment configuration (TOML); `origin` names it in errors.
pub fn parse_config(text: &str, origin: &str) -> Result<ExperimentConfig> {
    toml::from_str(text).with_context(|| origin.to_string())
}

/// Reads and parses the experiment file `path` (`udq track --config`, `udq.track` from
/// Python); errors name the file.
pub fn read_config(path: &std::path::Path) -> Result<ExperimentConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_config(&text, &path.display().to_string())
}

/// The bundled experiment written for `robot`, if there is one: what `udq track` runs
/// without `--config`.
pub fn bundled_for(robot: &str) -> Result<Option<ExperimentConfig>> {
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
pub fn default_config_for(robot: &str) -> Result<ExperimentConfig> {
    Ok(bundled_for(robot)?.unwrap_or_default())
}
