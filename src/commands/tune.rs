//! `udq tune`: search the gains of both laws for the experiment and cache the optimum.

use super::track::{experiment_setup, TrackArgs};
use anyhow::{anyhow, Context, Result};
use clap::Args;

#[derive(Args)]
pub(crate) struct TuneArgs {
    #[command(flatten)]
    pub(crate) track: TrackArgs,
    /// The cost is RMSE orient (rad) + WEIGHT * RMSE pos (m).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) weight: f64,
    /// Parallel simulations [default: the number of cores].
    #[arg(long)]
    pub(crate) threads: Option<usize>,
}

pub(crate) fn run_tune(a: &TuneArgs) -> Result<()> {
    let t = &a.track;
    let setup = experiment_setup(t)?;
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if !(a.weight.is_finite() && a.weight >= 0.0) {
        return Err(anyhow!(
            "--weight must be a non-negative number, not {}",
            a.weight
        ));
    }
    eprintln!(
        "udq tune: {} on {threads} threads, cost = RMSE orient + {} * RMSE pos ...",
        t.robot, a.weight
    );
    let started = std::time::Instant::now();
    let cache = udq::tune::tune(&setup, a.weight, t.dynamics, threads)?;
    for t in &cache.tuned.0 {
        println!(
            "{:<11}Kp {:>7} Kv {:>6}  cost {:.5}",
            format!("{}:", t.form.key()),
            t.gains.kp,
            t.gains.kv,
            t.cost
        );
    }
    println!(
        "({} simulations in {:.0} s)",
        cache.evaluations,
        started.elapsed().as_secs_f64()
    );
    let path = t
        .cache
        .clone()
        .unwrap_or_else(|| udq::track::tune_cache_path(&t.robot));
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let text = format!(
        "# Written by `udq tune` (plant: {}); the tuned columns of `udq track` read it.\n{}",
        if setup.config.plant.is_ideal() {
            "ideal"
        } else {
            "default perturbed"
        },
        toml::to_string(&cache).context("the tuning cache as TOML")?
    );
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    println!("cached in {}", path.display());
    Ok(())
}
