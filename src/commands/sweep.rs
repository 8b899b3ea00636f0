//! `udq sweep`: each law over a grid of Kp at a fixed damping ratio.

use super::track::{experiment_setup, TrackArgs};
use super::write_json;
use anyhow::{Context, Result};
use clap::Args;
use std::path::Path;

#[derive(Args)]
pub(crate) struct SweepArgs {
    #[command(flatten)]
    pub(crate) track: TrackArgs,
    /// Smallest Kp of the grid.
    #[arg(long, default_value_t = 50.0)]
    pub(crate) kp_min: f64,
    /// Largest Kp of the grid.
    #[arg(long, default_value_t = 800.0)]
    pub(crate) kp_max: f64,
    /// Number of stiffnesses (log-spaced).
    #[arg(long, default_value_t = 9)]
    pub(crate) points: usize,
    /// Damping ratio Kv / (2 sqrt(Kp)) [default: the paper's 190 / 6, 0.218].
    #[arg(long)]
    pub(crate) zeta: Option<f64>,
}

pub(crate) fn run_sweep(a: &SweepArgs) -> Result<()> {
    let t = &a.track;
    let setup = experiment_setup(t)?;
    let kps = udq::sweep::log_grid(a.kp_min, a.kp_max, a.points)?;
    let zeta = a.zeta.unwrap_or_else(udq::sweep::paper_damping_ratio);
    eprintln!(
        "udq sweep: {} laws x {} stiffnesses, damping ratio {zeta:.4}, t >= {} s ...",
        udq::laws::swept().count(),
        kps.len(),
        setup.config.transient
    );
    let curves = udq::sweep::sweep(&setup, &kps, zeta, t.dynamics)?;
    print!("{}", udq::sweep::table(&curves));
    let out = t
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("sweep-{}", t.robot)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    write_json(
        &udq::sweep::to_json(&curves, zeta),
        &out.join("sweep.json"),
        t.json.as_deref(),
    )?;
    if !t.no_plots {
        udq::plots::sweep_figure(&out.join("sweep.svg"), &curves, zeta).context("figure")?;
    }
    println!("wrote sweep.json and sweep.svg to {}", out.display());
    Ok(())
}
