//! `udq bound-sweep`: the turn short of torque, each law clipped and torque-bounded.

use super::track::{experiment_config, TrackArgs};
use super::write_json;
use anyhow::{Context, Result};
use clap::Args;
use std::path::Path;

#[derive(Args)]
pub(crate) struct BoundSweepArgs {
    #[command(flatten)]
    pub(crate) track: TrackArgs,
    /// Effort limit scales (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = udq::bound_sweep::EFFORT_SCALES)]
    pub(crate) scales: Vec<f64>,
    /// Motion times of the turn (s, comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = udq::bound_sweep::DURATIONS)]
    pub(crate) durations: Vec<f64>,
    /// The bounded law's rules to run beside clipping (comma separated: nearest,
    /// direction, feedforward).
    #[arg(long, value_delimiter = ',', default_value = "nearest", value_parser = parse_keep)]
    pub(crate) keep: Vec<udq::runtime::control::Keep>,
}

pub(crate) fn parse_keep(s: &str) -> Result<udq::runtime::control::Keep, String> {
    udq::runtime::control::Keep::from_name(s)
        .ok_or_else(|| format!("rule '{s}': expected nearest, direction or feedforward"))
}

pub(crate) fn run_bound_sweep(a: &BoundSweepArgs) -> Result<()> {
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
        t.dynamics,
    )?;
    print!("{}", udq::bound_sweep::table(&points));
    let out = t
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("bound-sweep-{}", t.robot)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    write_json(
        &udq::bound_sweep::to_json(&points, &a.scales, &a.durations),
        &out.join("bound_sweep.json"),
        t.json.as_deref(),
    )?;
    if t.no_plots {
        println!("wrote bound_sweep.json to {}", out.display());
    } else {
        udq::plots::bound_sweep_figure(&out.join("bound_sweep.svg"), &points, &a.durations)
            .context("figure")?;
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
