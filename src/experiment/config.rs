//! The experiment file: its schema (TOML, `--config`), its defaults and the bundled
//! experiments.

use super::*;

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

/// The experiments bundled with udq (`experiments/`): `(file name, TOML text)`.
pub const BUNDLED_EXPERIMENTS: &[(&str, &str)] = &[(
    "baxter_paper.toml",
    include_str!("../../experiments/baxter_paper.toml"),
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
