//! The `udq` command line.

use clap::{Args, FromArgMatches, Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use udq::cases;
use udq::runtime::batch::BatchOptions;
use udq::runtime::registry::RobotFn;
use udq::runtime::{model::chain_from_urdf_file, ChainModel, GenericChain, Kinodynamics};

#[derive(Parser)]
#[command(
    name = "udq",
    version,
    about = "Task-space control of serial arms with unit dual quaternions"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate every quantity of the reference format at the cases of a JSON file.
    Eval(EvalArgs),
    /// Evaluate the cases of a reference file and compare with the values it holds.
    Verify(EvalArgs),
    /// List the robots with generated code (the manifest the build read).
    Robots,
    /// Generate the robot-specific module for any URDF chain, outside the build.
    Codegen(CodegenArgs),
    /// Compare a robot's generated code with the generic path on random states.
    Crosscheck(CrosscheckArgs),
    /// The paper's experiment: coupled vs decoupled tracking in simulation (Table 1).
    Track(TrackArgs),
    /// Search the gains of both laws for the experiment and cache the optimum.
    Tune(TuneArgs),
    /// Each law over a grid of Kp at a fixed damping ratio: the orientation / position
    /// trade-off curves (table, JSON, sweep.svg).
    Sweep(SweepArgs),
    /// The turn made short of torque (effort limits scaled, faster turns), each law
    /// clipped and torque-bounded (table, JSON, bound_sweep.svg).
    BoundSweep(BoundSweepArgs),
    /// Fit the plant's free parameters to one hardware log (the coupled run) and predict
    /// the others' Table-1 rows with it (needs --logs).
    Calibrate(CalibrateArgs),
    /// Table 1 from the authors' hardware logs (a folder with their three CSV files).
    /// `--logs DIR` and the experiment's `[logs]` table say which files.
    PaperTable(TrackArgs),
}

#[derive(Args)]
struct TuneArgs {
    #[command(flatten)]
    track: TrackArgs,
    /// The cost is RMSE orient (rad) + WEIGHT * RMSE pos (m).
    #[arg(long, default_value_t = 10.0)]
    weight: f64,
    /// Parallel simulations [default: the number of cores].
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Args)]
struct CalibrateArgs {
    #[command(flatten)]
    track: TrackArgs,
    /// The column whose log the fit uses; the other logged columns are held out.
    #[arg(long, default_value = "coupled")]
    fit: String,
    /// Simulations the fit may run.
    #[arg(long, default_value_t = 400)]
    evaluations: usize,
    /// Where to write the fitted plant (TOML; `udq track --plant FILE` reads it).
    #[arg(long, default_value = "plant-fitted.toml")]
    write: PathBuf,
}

fn run_calibrate(a: &CalibrateArgs) -> Result<(), String> {
    use udq::calibrate;
    let t = &a.track;
    let Some(dir) = &t.logs else {
        return Err("udq calibrate needs --logs DIR (the hardware logs to fit)".into());
    };
    let setup = experiment_setup(t)?;
    let cols = udq::track::columns(&setup.config, None);
    let logged: Vec<(&udq::track::Column, udq::paper::HardwareLog)> = cols
        .iter()
        .zip(udq::track::read_column_logs(&setup.config, &cols, dir)?)
        .filter_map(|(c, l)| l.map(|l| (c, l)))
        .collect();
    let Some((fit_col, fit_log)) = logged.iter().find(|(c, _)| c.key == a.fit) else {
        return Err(format!(
            "--fit {}: the experiment has no log for that column",
            a.fit
        ));
    };
    eprintln!(
        "udq calibrate: fitting {} plant parameters to the {} log ({} samples), at most {} simulations ...",
        calibrate::PARAMETERS.len(),
        fit_col.key,
        fit_log.samples.len(),
        a.evaluations
    );
    let base = setup.config.plant.clone();
    let started = std::time::Instant::now();
    let before = calibrate::cost(&setup, &base, fit_col.law, fit_log);
    let mut f =
        |x: &[f64]| calibrate::cost(&setup, &calibrate::plant_at(&base, x), fit_col.law, fit_log);
    let (x, best, evals) =
        calibrate::nelder_mead(&mut f, &calibrate::point_of(&base), a.evaluations);
    let fitted = calibrate::plant_at(&base, &x);
    println!(
        "misfit to the {} log: {before:.4} with the experiment's plant, {best:.4} fitted ({evals} simulations, {:.0} s)",
        fit_col.key,
        started.elapsed().as_secs_f64()
    );
    for p in &calibrate::PARAMETERS {
        println!(
            "  {:<28} {:.4}  (range {} to {})",
            p.name,
            p.value(&fitted),
            p.range.0,
            p.range.1
        );
    }
    let mut rows = Vec::new();
    for (c, log) in &logged {
        let mut s = setup.clone();
        s.config.plant = fitted.clone();
        let run = udq::experiment::run(&s, c.key, c.law, udq::experiment::Path::Generated)?;
        rows.push(calibrate::Comparison {
            key: c.key.to_string(),
            fitted: c.key == fit_col.key,
            hardware: log.stats(setup.config.transient)?,
            simulated: udq::experiment::summarize(&run, setup.config.transient),
        });
    }
    print!("{}", calibrate::comparison_table(&rows));
    let text = format!(
        "# The plant fitted by `udq calibrate --fit {}` to the {} hardware log only ({} simulations,\n# misfit {best:.4}, {before:.4} before); `udq track --plant FILE` runs it.\n{}",
        a.fit,
        fit_col.key,
        evals,
        toml::to_string(&fitted).map_err(|e| e.to_string())?
    );
    if let Some(d) = a.write.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| e.to_string())?;
    }
    std::fs::write(&a.write, text)
        .map_err(|e| format!("cannot write {}: {e}", a.write.display()))?;
    println!("wrote the fitted plant to {}", a.write.display());
    Ok(())
}

#[derive(Args)]
struct SweepArgs {
    #[command(flatten)]
    track: TrackArgs,
    /// Smallest Kp of the grid.
    #[arg(long, default_value_t = 50.0)]
    kp_min: f64,
    /// Largest Kp of the grid.
    #[arg(long, default_value_t = 800.0)]
    kp_max: f64,
    /// Number of stiffnesses (log-spaced).
    #[arg(long, default_value_t = 9)]
    points: usize,
    /// Damping ratio Kv / (2 sqrt(Kp)) [default: the paper's 190 / 6, 0.218].
    #[arg(long)]
    zeta: Option<f64>,
}

fn run_sweep(a: &SweepArgs) -> Result<(), String> {
    let t = &a.track;
    let setup = experiment_setup(t)?;
    let kps = udq::sweep::log_grid(a.kp_min, a.kp_max, a.points)?;
    let zeta = a.zeta.unwrap_or_else(udq::sweep::paper_damping_ratio);
    eprintln!(
        "udq sweep: {} laws x {} stiffnesses, damping ratio {zeta:.4}, t >= {} s ...",
        udq::sweep::SweepLaw::ALL.len(),
        kps.len(),
        setup.config.transient
    );
    let curves = udq::sweep::sweep(&setup, &kps, zeta, dyn_path(t.dynamics))?;
    print!("{}", udq::sweep::table(&curves));
    let out = t
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("sweep-{}", t.robot)));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&udq::sweep::to_json(&curves, zeta))
        .unwrap_or_default()
        + "\n";
    std::fs::write(out.join("sweep.json"), &json).map_err(|e| e.to_string())?;
    if let Some(j) = &t.json {
        std::fs::write(j, &json).map_err(|e| format!("cannot write {}: {e}", j.display()))?;
    }
    if !t.no_plots {
        udq::plots::sweep_figure(&out.join("sweep.svg"), &curves, zeta)
            .map_err(|e| format!("figure: {e}"))?;
    }
    println!("wrote sweep.json and sweep.svg to {}", out.display());
    Ok(())
}

#[derive(Args)]
struct BoundSweepArgs {
    #[command(flatten)]
    track: TrackArgs,
    /// Effort limit scales (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = udq::bound_sweep::EFFORT_SCALES)]
    scales: Vec<f64>,
    /// Motion times of the turn (s, comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = udq::bound_sweep::DURATIONS)]
    durations: Vec<f64>,
    /// The bounded law's rules to run beside clipping (comma separated: nearest,
    /// direction, feedforward).
    #[arg(long, value_delimiter = ',', default_value = "nearest", value_parser = parse_keep)]
    keep: Vec<udq::runtime::control::Keep>,
}

fn parse_keep(s: &str) -> Result<udq::runtime::control::Keep, String> {
    udq::runtime::control::Keep::from_name(s)
        .ok_or_else(|| format!("rule '{s}': expected nearest, direction or feedforward"))
}

fn run_bound_sweep(a: &BoundSweepArgs) -> Result<(), String> {
    let t = &a.track;
    let cfg = experiment_config(t)?;
    let (_, model) = udq::generated_robot(&t.robot)?;
    eprintln!(
        "udq bound-sweep: {} effort scales x {} motion times x 2 laws x {} bound modes ...",
        a.scales.len(),
        a.durations.len(),
        1 + a.keep.len()
    );
    let started = std::time::Instant::now();
    let points = udq::bound_sweep::bound_sweep(
        &t.robot,
        &cfg,
        &model,
        &a.scales,
        &a.durations,
        &a.keep,
        dyn_path(t.dynamics),
    )?;
    print!("{}", udq::bound_sweep::table(&points));
    let out = t
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("bound-sweep-{}", t.robot)));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json =
        serde_json::to_string_pretty(&udq::bound_sweep::to_json(&points, &a.scales, &a.durations))
            .map_err(|e| format!("bound_sweep.json: {e}"))?
            + "\n";
    let file = out.join("bound_sweep.json");
    std::fs::write(&file, &json).map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    if let Some(j) = &t.json {
        std::fs::write(j, &json).map_err(|e| format!("cannot write {}: {e}", j.display()))?;
    }
    if t.no_plots {
        println!("wrote bound_sweep.json to {}", out.display());
    } else {
        udq::plots::bound_sweep_figure(&out.join("bound_sweep.svg"), &points, &a.durations)
            .map_err(|e| format!("figure: {e}"))?;
        println!(
            "wrote bound_sweep.json and bound_sweep.svg to {}",
            out.display()
        );
    }
    eprintln!(
        "  {} runs in {:.1} s",
        points.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn run_tune(a: &TuneArgs) -> Result<(), String> {
    let t = &a.track;
    let setup = experiment_setup(t)?;
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if !(a.weight.is_finite() && a.weight >= 0.0) {
        return Err(format!(
            "--weight must be a non-negative number, not {}",
            a.weight
        ));
    }
    eprintln!(
        "udq tune: {} on {threads} threads, cost = RMSE orient + {} * RMSE pos ...",
        t.robot, a.weight
    );
    let started = std::time::Instant::now();
    let cache = udq::tune::tune(&setup, a.weight, dyn_path(t.dynamics), threads)?;
    println!(
        "coupled:   Kp {:>7} Kv {:>6}  cost {:.5}\ndecoupled: Kp {:>7} Kv {:>6}  cost {:.5}\n({} simulations in {:.0} s)",
        cache.coupled.kp, cache.coupled.kv, cache.coupled_cost, cache.decoupled.kp, cache.decoupled.kv,
        cache.decoupled_cost, cache.evaluations, started.elapsed().as_secs_f64()
    );
    let path = t
        .cache
        .clone()
        .unwrap_or_else(|| udq::track::tune_cache_path(&t.robot));
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    }
    let text = format!(
        "# Written by `udq tune` (plant: {}); the tuned columns of `udq track` read it.\n{}",
        if setup.config.plant.is_ideal() {
            "ideal"
        } else {
            "default perturbed"
        },
        toml::to_string(&cache).map_err(|e| e.to_string())?
    );
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("cached in {}", path.display());
    Ok(())
}

#[derive(Args, Clone)]
struct TrackArgs {
    // (see `TrackArgs::parse_from` for the defaults of a bare `udq`)
    /// A generated robot.
    #[arg(long, default_value = "baxter_right")]
    robot: String,
    /// Which kinematics / dynamics the controllers run on.
    #[arg(long, value_enum, default_value = "generated")]
    dynamics: Dynamics,
    /// An ideal plant: no model error, friction, noise or delay.
    #[arg(long)]
    ideal: bool,
    /// Experiment configuration (TOML, see README); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder for CSV logs and figures [default: out/track-ROBOT].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the table as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Motion time T (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Hold after the motion (s).
    #[arg(long)]
    hold: Option<f64>,
    /// Total simulated time (s) [default: motion time + hold]. Longer than that, the turn
    /// repeats back and forth (each leg the cubic over the motion time) for the whole
    /// run; CSV logs are written as the run goes and the statistics accumulate, so memory
    /// does not grow with the run.
    #[arg(long, value_name = "SECONDS")]
    run_time: Option<f64>,
    /// Run only these columns (keys as in table.json, comma separated: coupled,
    /// decoupled_same, decoupled_opt, decoupled_matched, coupled_bounded,
    /// decoupled_bounded, coupled_tuned, decoupled_tuned).
    #[arg(long, value_delimiter = ',')]
    columns: Option<Vec<String>>,
    /// Start this far (m, "dx,dy,dz" in the base frame) off the trajectory.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "DX,DY,DZ"
    )]
    start_offset: Option<Vec<f64>>,
    /// Start the robot on the trajectory (drop the experiment's robot start pose and start
    /// offset).
    #[arg(long, conflicts_with = "start_offset")]
    start_on_path: bool,
    /// Controller rate (Hz) [default: 200, or the config's control_rate]. The
    /// simulator's rate (sim_rate) must be a whole multiple of it.
    #[arg(long)]
    control_rate: Option<f64>,
    /// Seed of the plant's model error and noise.
    #[arg(long)]
    seed: Option<u64>,
    /// Tuning cache: `udq tune` writes it; `udq track` reads it for its tuned columns
    /// (coupled_tuned, decoupled_tuned; Decoup_opt keeps the paper's gains) [default:
    /// tuning/ROBOT.toml under the current directory; without that file, track uses the
    /// cache compiled into udq, if it has one for the robot].
    #[arg(long = "cache", alias = "tuning", value_name = "FILE")]
    cache: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    no_plots: bool,
    /// A folder with the hardware logs the experiment names (its `[logs]` table): their
    /// statistics go into the table beside the simulation's, their error curves into the
    /// figures, and their desired poses are checked against the experiment's trajectory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// A plant file (TOML, the keys of the config's [plant] table, as `udq calibrate`
    /// writes it) that replaces the experiment's plant.
    #[arg(long, value_name = "FILE")]
    plant: Option<PathBuf>,
    /// Scale the URDF effort limits (controller and plant) by this ([control]
    /// effort_scale).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    effort_scale: Option<f64>,
    /// clip: the paper's columns only; bounded: also Coupled_bounded and Decoup_bounded,
    /// the torque-bounded law ([control] torque_bound).
    #[arg(long, value_name = "clip|bounded", value_parser = parse_bound)]
    torque_bound: Option<udq::experiment::BoundMode>,
}

fn parse_bound(s: &str) -> Result<udq::experiment::BoundMode, String> {
    udq::experiment::BoundMode::parse(s)
}

impl TrackArgs {
    fn parse_from(args: [&str; 1]) -> Self {
        let cmd = <TrackArgs as Args>::augment_args(clap::Command::new("track"));
        let m = cmd.get_matches_from(args);
        <TrackArgs as FromArgMatches>::from_arg_matches(&m).expect("defaults parse")
    }
}

fn experiment_config(a: &TrackArgs) -> Result<udq::experiment::ExperimentConfig, String> {
    let mut cfg = match &a.config {
        Some(p) => udq::experiment::read_config(p)?,
        None => udq::experiment::default_config_for(&a.robot)?,
    };
    if let Some(p) = &a.plant {
        let t =
            std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        cfg.plant = toml::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))?;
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
            return Err(format!(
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
fn experiment_setup(a: &TrackArgs) -> Result<udq::experiment::Setup, String> {
    let (_, model) = udq::generated_robot(&a.robot)?;
    udq::experiment::setup(&a.robot, model, experiment_config(a)?)
}

fn dyn_path(d: Dynamics) -> udq::experiment::Path {
    match d {
        Dynamics::Generic => udq::experiment::Path::Generic,
        Dynamics::Generated => udq::experiment::Path::Generated,
    }
}

fn run_track(a: &TrackArgs) -> Result<(), String> {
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
            return Err(format!(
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
        match a.dynamics {
            Dynamics::Generic => "generic",
            Dynamics::Generated => "generated",
        },
        plant,
        setup.config.control_rate,
    );
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("track-{}", a.robot)));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let logs = track::run_columns(&setup, &cols, dyn_path(a.dynamics), Some(&out))?;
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
    let json = serde_json::Value::Object(json);
    std::fs::write(
        out.join("table.json"),
        serde_json::to_string_pretty(&json).unwrap_or_default() + "\n",
    )
    .map_err(|e| e.to_string())?;
    if let Some(j) = &a.json {
        std::fs::write(
            j,
            serde_json::to_string_pretty(&json).unwrap_or_default() + "\n",
        )
        .map_err(|e| format!("cannot write {}: {e}", j.display()))?;
    }
    if !a.no_plots {
        udq::plots::figures(&out, &setup, &logs, &hw, &names)
            .map_err(|e| format!("figures: {e}"))?;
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

#[derive(Args)]
struct CrosscheckArgs {
    /// A generated robot (see `udq robots`).
    #[arg(long)]
    robot: String,
    /// Number of random states.
    #[arg(long, default_value_t = 1000)]
    states: usize,
    /// Largest accepted relative difference.
    #[arg(long, default_value_t = 1e-12)]
    tolerance: f64,
    /// For a robot generated with `snap_angles`: largest accepted relative difference
    /// against the generic path on the chain as the URDF writes it.
    #[arg(long, default_value_t = 1e-8)]
    snap_tolerance: f64,
}

/// Prints one cross check and fails when its largest difference exceeds `tolerance`.
fn report_cross_check(
    r: &udq::crosscheck::CrossCheck,
    what: &str,
    tolerance: f64,
    within: &str,
) -> Result<(), String> {
    println!(
        "{what}, {} random states, max relative difference:",
        r.states
    );
    for (f, d) in &r.worst {
        println!("  {f:<13} {d:.2e}");
    }
    if r.max() > tolerance {
        return Err(format!(
            "{what}: largest difference {:.2e} exceeds {tolerance:e}",
            r.max()
        ));
    }
    println!("all within {tolerance:e}{within}");
    Ok(())
}

fn run_crosscheck(a: &CrosscheckArgs) -> Result<(), String> {
    let (info, model) = udq::generated_robot(&a.robot)?;
    let mut generated = (info.make)();
    let mut generic = GenericChain::new(model);
    let r = udq::crosscheck::cross_check(generated.as_mut(), &mut generic, a.states, 0x5EED)?;
    report_cross_check(
        &r,
        &format!("{}: generated vs generic", a.robot),
        a.tolerance,
        "",
    )?;
    if let (Some(snap), Some(as_written), Some(counts_aw)) = (
        info.snap_angles,
        info.model_as_written.as_ref(),
        info.op_counts_as_written,
    ) {
        println!("snap_angles = {snap:e}: operations per call, snapped / as written:");
        for ((f, c), (_, w)) in info.op_counts.iter().zip(counts_aw) {
            println!("  {f:<13} {:>6} / {:>6}", c.total(), w.total());
        }
        let mut unsnapped = GenericChain::new(ChainModel::from_const(as_written));
        let r = udq::crosscheck::cross_check(generated.as_mut(), &mut unsnapped, a.states, 0x5EED)?;
        report_cross_check(
            &r,
            "generated (snapped) vs generic on the chain as written",
            a.snap_tolerance,
            " of the chain as written",
        )?;
    }
    Ok(())
}

/// Which implementation evaluates a manifest robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Dynamics {
    Generic,
    Generated,
}

#[derive(Args)]
struct EvalArgs {
    /// URDF file of the robot (generic path).
    #[arg(long, requires_all = ["base", "tip"], conflicts_with = "robot")]
    urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long)]
    base: Option<String>,
    /// Tip link of the chain.
    #[arg(long)]
    tip: Option<String>,
    /// A generated robot (see `udq robots`), instead of --urdf/--base/--tip.
    #[arg(long)]
    robot: Option<String>,
    /// With --robot: evaluate through the generated module or the generic path.
    #[arg(long, value_enum, default_value = "generated")]
    dynamics: Dynamics,
    /// Cases file in the format of tests/data/README.md.
    #[arg(long)]
    cases: PathBuf,
    /// Write the output here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Evaluate only these functions (comma-separated names of `udq robots`); the cases
    /// then need only the inputs they read [default: every function with a key in the
    /// format].
    #[arg(long, value_delimiter = ',')]
    functions: Vec<String>,
    /// Threads for the batch evaluation (0: every core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

#[derive(Args)]
struct CodegenArgs {
    #[arg(long)]
    urdf: PathBuf,
    #[arg(long)]
    base: String,
    #[arg(long)]
    tip: String,
    /// Module name [default: the URDF file stem].
    #[arg(long)]
    name: Option<String>,
    /// Output file [default: standard output].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Take rpy angles within this distance (rad) of a multiple of pi/2 as exact.
    #[arg(long)]
    snap_angles: Option<f64>,
    /// The path by which the generated code names the runtime crate.
    #[arg(long, default_value = "udq_runtime")]
    runtime_crate: String,
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The chain named on the command line: (robot name, URDF file name, model, evaluator).
type Chain = (String, String, ChainModel, Box<dyn Kinodynamics>);

fn load_chain(a: &EvalArgs) -> Result<Chain, String> {
    if let Some(urdf) = &a.urdf {
        let (base, tip) = (
            a.base.as_deref().unwrap_or(""),
            a.tip.as_deref().unwrap_or(""),
        );
        let model = chain_from_urdf_file(urdf, base, tip).map_err(|e| e.to_string())?;
        let file = file_name(urdf);
        let name = Path::new(&file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let kd = Box::new(GenericChain::new(model.clone()));
        return Ok((name, file, model, kd));
    }
    let Some(robot) = &a.robot else {
        return Err(
            "name the chain with --urdf FILE --base LINK --tip LINK, or --robot NAME".into(),
        );
    };
    let (info, model) = udq::generated_robot(robot)?;
    let kd: Box<dyn Kinodynamics> = match a.dynamics {
        Dynamics::Generated => (info.make)(),
        Dynamics::Generic => Box::new(GenericChain::new(model.clone())),
    };
    Ok((robot.clone(), file_name(Path::new(info.urdf)), model, kd))
}

/// The functions `--functions` names (every function of the format without it).
fn eval_functions(names: &[String]) -> Result<Vec<&'static udq::runtime::Function>, String> {
    let all = cases::format_functions();
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|name| {
            all.iter().copied().find(|f| f.name == name).ok_or_else(|| {
                let known: Vec<&str> = all.iter().map(|f| f.name).collect();
                format!(
                    "--functions: no function '{name}' (functions: {})",
                    known.join(", ")
                )
            })
        })
        .collect()
}

/// `cases::evaluate_batch` on a generated robot, with its own type.
struct EvalCases<'a> {
    cases: &'a [cases::CaseInput],
    functions: &'a [&'static udq::runtime::Function],
    opts: BatchOptions,
}

impl RobotFn for EvalCases<'_> {
    type Output = Vec<cases::CaseOutput>;
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, mut robot: K) -> Self::Output {
        cases::evaluate_batch(&mut robot, self.cases, self.functions, &self.opts)
    }
}

fn run_eval(a: &EvalArgs, verify: bool) -> Result<(), String> {
    let started = std::time::Instant::now();
    let (name, file, model, kd) = load_chain(a)?;
    let functions = eval_functions(&a.functions)?;
    let text = std::fs::read_to_string(&a.cases)
        .map_err(|e| format!("cannot read cases file {}: {e}", a.cases.display()))?;
    let (doc, inputs) = cases::parse_cases_for(&text, model.dof(), &cases::inputs_of(&functions))
        .map_err(|e| format!("{}: {e}", a.cases.display()))?;
    let robot = doc["robot"].as_str().map(str::to_owned).unwrap_or(name);
    let opts = BatchOptions::threads(a.threads);
    let outputs = match (&a.robot, kd.path()) {
        (Some(r), "generated") => udq::generated::with_robot(
            r,
            EvalCases {
                cases: &inputs,
                functions: &functions,
                opts,
            },
        )
        .map_err(|e| e.to_string())?,
        _ => cases::evaluate_batch(
            &mut GenericChain::new(model.clone()),
            &inputs,
            &functions,
            &opts,
        ),
    };
    eprintln!(
        "udq eval: {} function(s) x {} case(s) of {robot} ({} path, {} joints, {}) in {:.0} ms",
        functions.len(),
        inputs.len(),
        kd.path(),
        model.dof(),
        if kd.path() == "generated" {
            udq::runtime::lanes::Isa::current().name()
        } else {
            "scalar"
        },
        started.elapsed().as_secs_f64() * 1e3
    );
    let failures = cases::failure_report(kd.as_ref(), &outputs);
    for f in &failures {
        eprintln!("udq eval: {f}");
    }
    let out = cases::to_json(&robot, &file, &model, &inputs, &outputs);
    if verify {
        let diffs = cases::compare(&out, &doc);
        if diffs.is_empty() {
            return Err(format!(
                "{} holds no reference values to compare with",
                a.cases.display()
            ));
        }
        println!(
            "{robot}: {} cases, {} joints, {} path; max |udq - reference| per key:",
            inputs.len(),
            model.dof(),
            kd.path()
        );
        let mut worst: f64 = 0.0;
        for (k, d) in &diffs {
            println!("  {k:<15} {d:.3e}");
            worst = worst.max(*d);
        }
        let tol = 1e-9;
        if worst > tol {
            return Err(format!("largest difference {worst:.3e} exceeds {tol:e}"));
        }
        println!("all within {tol:e}");
        return failures_to_result(&failures);
    }
    let s = serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?;
    match &a.out {
        Some(p) => {
            std::fs::write(p, s + "\n").map_err(|e| format!("cannot write {}: {e}", p.display()))?
        }
        None => println!("{s}"),
    }
    failures_to_result(&failures)
}

/// Every key that could be computed is written, each function that could not be has been
/// reported on stderr, and then the exit status is non-zero.
fn failures_to_result(failures: &[String]) -> Result<(), String> {
    if failures.is_empty() {
        return Ok(());
    }
    Err(format!(
        "{} function(s) could not be evaluated; every other key was written",
        failures.len()
    ))
}

fn run_robots() -> Result<(), String> {
    let robots = udq::generated::ROBOTS;
    if robots.is_empty() {
        println!("no generated robots (the manifest the build read lists none)");
    }
    for r in robots {
        println!(
            "{:<14} {} joints  {} -> {}  ({})",
            r.name, r.dof, r.base, r.tip, r.urdf
        );
        // operations per call of every generated function, in table order
        let ops: Vec<String> = r
            .op_counts
            .iter()
            .map(|(f, c)| format!("{f} {}", c.total()))
            .collect();
        for line in ops.chunks(5) {
            println!("    ops: {}", line.join(", "));
        }
    }
    // what the batch path runs on here (the lane kernels are chosen at run time)
    use udq::runtime::lanes::Isa;
    let isa = Isa::current();
    let compiled: Vec<&str> = [Isa::Avx512, Isa::Avx2]
        .iter()
        .filter(|_| cfg!(target_arch = "x86_64"))
        .map(|i| i.name())
        .collect();
    println!(
        "batch lanes: {} on this CPU (lane kernels in this build: {}; UDQ_ISA=avx512|avx2|scalar picks a narrower one)",
        isa.name(),
        if compiled.is_empty() { "none, scalar only".to_string() } else { compiled.join(", ") }
    );
    Ok(())
}

fn run_codegen(a: &CodegenArgs) -> Result<(), String> {
    let name = a.name.clone().unwrap_or_else(|| {
        a.urdf
            .file_stem()
            .map(|s| {
                s.to_string_lossy()
                    .replace(['-', '.', ' '], "_")
                    .to_lowercase()
            })
            .unwrap_or_else(|| "robot".into())
    });
    let cwd = std::env::current_dir().map_err(|e| e.to_string())?;
    let mut b = udq::codegen::configure()
        .base_dir(cwd)
        .robot(name, &a.urdf, &a.base, &a.tip)
        .runtime_crate(&a.runtime_crate)
        .emit_rerun_if_changed(false);
    if let Some(t) = a.snap_angles {
        b = b.snap_angles(t);
    }
    let g = b.generate().map_err(|e| e.to_string())?;
    let code = &g[0].code;
    match &a.out {
        Some(p) => {
            std::fs::write(p, code).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            eprintln!("wrote {} ({} lines)", p.display(), code.lines().count());
            Ok(())
        }
        None => {
            print!("{code}");
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    // a closed output pipe ends the process, as for any command-line tool, instead of
    // making println! panic
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of a signal, before any thread starts
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Eval(a)) => run_eval(a, false),
        Some(Command::Verify(a)) => run_eval(a, true),
        Some(Command::Robots) => run_robots(),
        Some(Command::Codegen(a)) => run_codegen(a),
        Some(Command::Crosscheck(a)) => run_crosscheck(a),
        Some(Command::Track(a)) => run_track(a),
        Some(Command::Tune(a)) => run_tune(a),
        Some(Command::Sweep(a)) => run_sweep(a),
        Some(Command::BoundSweep(a)) => run_bound_sweep(a),
        Some(Command::Calibrate(a)) => run_calibrate(a),
        Some(Command::PaperTable(a)) => match &a.logs {
            Some(dir) => experiment_config(a)
                .and_then(|cfg| udq::paper::table_from_logs(&cfg, dir))
                .map(|t| print!("{t}")),
            None => Err("udq paper-table needs --logs DIR (the authors' hardware logs)".into()),
        },
        None => {
            // the main job: `udq track` with its defaults (Baxter's right arm)
            let a = TrackArgs::parse_from(["track"]);
            run_track(&a)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("udq: error: {e}");
            ExitCode::FAILURE
        }
    }
}
