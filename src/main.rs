//! The `udq` command line.

use anyhow::anyhow;
mod commands;

use clap::{Parser, Subcommand};
use commands::bound_sweep::{run_bound_sweep, BoundSweepArgs};
use commands::calibrate::{run_calibrate, CalibrateArgs};
use commands::codegen::{run_codegen, CodegenArgs};
use commands::crosscheck::{run_crosscheck, CrosscheckArgs};
use commands::eval::{run_eval, EvalArgs};
use commands::robots::run_robots;
use commands::sweep::{run_sweep, SweepArgs};
use commands::track::{experiment_config, run_track, TrackArgs};
use commands::tune::{run_tune, TuneArgs};
use std::process::ExitCode;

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
                .and_then(|cfg| udq::track::table_from_logs(&cfg, dir))
                .map(|t| print!("{t}")),
            None => Err(anyhow!(
                "udq paper-table needs --logs DIR (the authors' hardware logs)"
            )),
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
            eprintln!("udq: error: {}", udq::error_chain(&e));
            ExitCode::FAILURE
        }
    }
}
