//! `udq track` (and the settings `tune`, `sweep`, `bound-sweep`, `calibrate` and
//! `paper-table` share): the paper's experiment in simulation.

use super::{parse_backend, write_json};
use anyhow::{anyhow, Context, Result};
use clap::{Args, FromArgMatches};
use std::path::{Path, PathBuf};
use udq::runtime::Backend;

#[derive(Args, Clone)]
pub(crate) struct TrackArgs {
    // (see `TrackArgs::parse_from` for the defaults of a bare `udq`)
    /// A generated robot.
    #[arg(long, default_value = "baxter_right")]
    pub(crate) robot: String,
    /// Which kinematics / dynamics the controllers run on.
    #[arg(long, default_value = "generated", value_name = "generated|generic", value_parser = parse_backend)]
    pub(crate) dynamics: Backend,
    /// An ideal plant: no model error, friction, noise or delay.
    #[arg(long)]
    pub(crate) ideal: bool,
    /// Experiment configuration (TOML, see README); flags override it.
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
    /// Output folder for CSV logs and figures [default: out/track-ROBOT].
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Also write the table as JSON here.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Motion time T (s).
    #[arg(long)]
    pub(crate) duration: Option<f64>,
    /// Hold after the motion (s).
    #[arg(long)]
    pub(crate) hold: Option<f64>,
    /// Total simulated time (s) [default: motion time + hold]. Longer than that, the turn
    /// repeats back and forth (each leg the cubic over the motion time) for the whole
    /// run; CSV logs are written as the run goes and the statistics accumulate, so memory
    /// does not grow with the run.
    #[arg(long, value_name = "SECONDS")]
    pub(crate) run_time: Option<f64>,
    /// Run only these columns (keys as in table.json, comma separated: coupled,
    /// decoupled_same, decoupled_opt, decoupled_matched, coupled_bounded,
    /// decoupled_bounded, coupled_tuned, decoupled_tuned).
    #[arg(long, value_delimiter = ',')]
    pub(crate) columns: Option<Vec<String>>,
    /// Start this far (m, "dx,dy,dz" in the base frame) off the trajectory.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "DX,DY,DZ"
    )]
    pub(crate) start_offset: Option<Vec<f64>>,
    /// Start the robot on the trajectory (drop the experiment's robot start pose and start
    /// offset).
    #[arg(long, conflicts_with = "start_offset")]
    pub(crate) start_on_path: bool,
    /// Controller rate (Hz) [default: 200, or the config's control_rate]. The
    /// simulator's rate (sim_rate) must be a whole multiple of it.
    #[arg(long)]
    pub(crate) control_rate: Option<f64>,
    /// Seed of the plant's model error and noise.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Tuning cache: `udq tune` writes it; `udq track` reads it for its tuned columns
    /// (coupled_tuned, decoupled_tuned; decoupled_opt keeps the paper's gains) [default:
    /// tuning/ROBOT.toml under the current directory; without that file, track uses the
    /// cache compiled into udq, if it has one for the robot].
    #[arg(long = "cache", alias = "tuning", value_name = "FILE")]
    pub(crate) cache: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    pub(crate) no_plots: bool,
    /// A folder with the hardware logs the experiment names (its `[logs]` table): their
    /// statistics go into the table beside the simulation's, their error curves into the
    /// figures, and their desired poses are checked against the experiment's trajectory.
    #[arg(long, value_name = "DIR")]
    pub(crate) logs: Option<PathBuf>,
    /// A plant file (TOML, the keys of the config's [plant] table, as `udq calibrate`
    /// writes it) that replaces the experiment's plant.
    #[arg(long, value_name = "FILE")]
    pub(crate) plant: Option<PathBuf>,
    /// Scale the URDF effort limits (controller and plant) by this ([control]
    /// effort_scale).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub(crate) effort_scale: Option<f64>,
    /// clip: the paper's columns only; bounded: also coupled_bounded and decoupled_bounded,
    /// the torque-bounded law ([control] torque_bound).
    #[arg(long, value_name = "clip|bounded", value_parser = parse_bound)]
    pub(crate) torque_bound: Option<udq::experiment::BoundMode>,
}

pub(crate) fn parse_bound(s: &str) -> Result<udq::experiment::BoundMode> {
    udq::experiment::BoundMode::parse(s)
}

impl TrackArgs {
    pub(crate) fn parse_from(args: [&str; 1]) -> Self {
        let cmd = <TrackArgs as Args>::augment_args(clap::Command::new("track"));
        let m = cmd.get_matches_from(args);
        <TrackArgs as FromArgMatches>::from_arg_matches(&m).expect("defaults parse")
    }
}

pub(crate) fn experiment_config(a: &TrackArgs) -> Result<udq::experiment::ExperimentConfig> {
    let mut cfg = match &a.config {
        Some(p) => udq::experiment::read_config(p)?,
        None => udq::experiment::default_config_for(&a.robot)?,
    };
    if let Some(p) = &a.plant {
        let t =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        cfg.plant = toml::from_str(&t).with_context(|| format!("{}", p.display()))?;
    }
    if a.ideal {
        cfg.plant = udq::runtime::sim::PlantConfig::ideal();
    }
    if let Some(r) = a.control_rate {
        cfg.control_rate = r;
        // keep the simulator a whole multiple faster than the controller
        if cfg.sim_rate < r || ((cfg.sim_rate / r) - (cfg.sim_rate / r).round()).abs() > 1e-9 {
            cfg.sim_rate = r * (cfg.sim_rate / r).ceil().max(1.0);
        }
    }
    if let Some(s) = a.seed {
        cfg.plant.seed = s;
    }
    if let Some(d) = a.duration {
        cfg.trajectory.duration = Some(d);
    }
    if let Some(h) = a.hold {
        cfg.trajectory.hold = Some(h);
    }
    if let Some(r) = a.run_time {
        cfg.trajectory.run_time = Some(r);
    }
    if let Some(e) = a.effort_scale {
        cfg.control.effort_scale = e;
    }
    if let Some(b) = a.torque_bound {
        cfg.control.torque_bound = b;
    }
    if a.start_on_path {
        cfg.trajectory.start_offset = None;
        cfg.trajectory.robot_start_position = None;
        cfg.trajectory.robot_start_quaternion = None;
    }
    if let Some(o) = &a.start_offset {
        let &[dx, dy, dz] = o.as_slice() else {
            return Err(anyhow!(
                "--start-offset takes three numbers, dx,dy,dz (m), got {} ({})",
                o.len(),
                o.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ));
        };
        cfg.trajectory.start_offset = Some([dx, dy, dz]);
        // an offset from the path replaces the experiment's own start pose
        cfg.trajectory.robot_start_position = None;
        cfg.trajectory.robot_start_quaternion = None;
    }
    Ok(cfg)
}

/// The robot's experiment as the flags and config say, set up (start configuration
/// solved, rates checked).
pub(crate) fn experiment_setup(a: &TrackArgs) -> Result<udq::experiment::Setup> {
    let (_, model) = udq::generated_robot(&a.robot)?;
    let cfg = experiment_config(a)?;
    udq::experiment::setup(&a.robot, model, cfg)
        .with_context(|| format!("setting up the experiment on {}", a.robot))
}

pub(crate) fn run_track(a: &TrackArgs) -> Result<()> {
    use udq::track;
    let cache_path = a
        .cache
        .clone()
        .unwrap_or_else(|| track::tune_cache_path(&a.robot));
    let tuned = track::find_tune_cache(&cache_path, &a.robot)?;
    match &tuned {
        Some((_, track::CacheSource::File(p))) => {
            eprintln!("tuned columns: gains from {}", p.display())
        }
        Some((_, track::CacheSource::Bundled)) => {
            eprintln!("tuned columns: gains from the tuning cache bundled with udq")
        }
        None => eprintln!(
            "note: no tuning cache at {}; no tuned columns (run `udq tune`)",
            cache_path.display()
        ),
    }
    let setup = experiment_setup(a)?;
    let mut cols = track::columns(&setup.config, tuned.as_ref().map(|(c, _)| c));
    // the hardware logs of the columns that have one, read (and checked against the whole
    // table) before any column is dropped or simulated
    let mut hw: Vec<Option<udq::paper::HardwareLog>> = match &a.logs {
        Some(dir) => track::read_column_logs(&setup.config, &cols, dir)?,
        None => cols.iter().map(|_| None).collect(),
    };
    if let Some(keep) = &a.columns {
        if let Some(k) = keep
            .iter()
            .find(|k| !cols.iter().any(|c| c.key == k.as_str()))
        {
            let known: Vec<&str> = cols.iter().map(|c| c.key).collect();
            return Err(anyhow!(
                "--columns: no column '{k}' (this run has {})",
                known.join(", ")
            ));
        }
        (cols, hw) = cols
            .into_iter()
            .zip(hw)
            .filter(|(c, _)| keep.iter().any(|k| k == c.key))
            .unzip();
    }
    let plant = if setup.config.plant.is_ideal() {
        "ideal plant"
    } else {
        "perturbed plant (model error, friction, noise, delay)"
    };
    let motion = if setup.trajectory.back_and_forth {
        format!(
            "T = {} s, back and forth for {} s",
            setup.trajectory.duration, setup.run_time
        )
    } else {
        format!(
            "T = {} s + {} s hold",
            setup.trajectory.duration, setup.hold
        )
    };
    eprintln!(
        "udq track: {} ({} joints), {} dynamics, {}, {:.0} Hz control, {motion}",
        a.robot,
        setup.model.dof(),
        a.dynamics,
        plant,
        setup.config.control_rate,
    );
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("track-{}", a.robot)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let logs = track::run_columns(&setup, &cols, a.dynamics, Some(&out))?;
    let sums: Vec<_> = logs.iter().map(|l| l.summary()).collect();
    for (l, s) in logs.iter().zip(&sums) {
        eprintln!(
            "  {}: {:.0} s simulated in {:.2} s ({:.2} ms per simulated second), max | |x x*| - 1 | = {:.1e}",
            l.name,
            setup.run_time,
            l.wall_s,
            1e3 * l.wall_s / setup.run_time,
            s.max_pose_norm_err
        );
    }
    if let Some(mb) = udq::experiment::peak_memory_mb() {
        eprintln!("  peak memory {mb:.0} MB");
    }
    for l in &logs {
        if let Some((t, joint, q)) = &l.first_limit_violation {
            eprintln!(
                "warning: {}: joint '{joint}' passed its URDF position limit at t = {t:.3} s (q = {q:.4}); {} ticks beyond a limit in all",
                l.name, l.limit_violations
            );
        }
    }
    for (c, log) in cols.iter().zip(&hw) {
        let (Some(log), Some(file)) = (log, setup.config.logs.get(c.key)) else {
            continue;
        };
        let d = udq::paper::check_desired(&setup, log);
        println!(
            "{file}: desired pose vs the experiment's trajectory over {} samples: max {:.2} mm, {:.1e} rad (at t = {:.2} s)",
            d.samples,
            1e3 * d.max_pos_m,
            d.max_orient_rad,
            d.worst_t
        );
    }
    let hw_stats: Vec<Option<udq::paper::LogStats>> = hw
        .iter()
        .map(|l| {
            l.as_ref()
                .map(|l| l.stats(setup.config.transient))
                .transpose()
        })
        .collect::<Result<_, _>>()?;
    println!("Table 1 (simulation, t >= {} s):", setup.config.transient);
    print!("{}", track::table(&cols, &sums, &hw_stats));
    let names: Vec<String> = setup.model.joints.iter().map(|j| j.name.clone()).collect();
    let mut json = serde_json::Map::new();
    for ((c, s), h) in cols.iter().zip(&sums).zip(&hw_stats) {
        json.insert(c.key.to_string(), track::column_json(c, s, h.as_ref()));
    }
    write_json(
        &serde_json::Value::Object(json),
        &out.join("table.json"),
        a.json.as_deref(),
    )?;
    if !a.no_plots {
        udq::plots::figures(&out, &setup, &logs, &hw, &names)
            .with_context(|| format!("drawing the figures in {}", out.display()))?;
    }
    println!(
        "wrote {} to {}",
        if a.no_plots {
            "CSV logs and table.json"
        } else {
            "CSV logs, table.json and figures"
        },
        out.display()
    );
    Ok(())
}
