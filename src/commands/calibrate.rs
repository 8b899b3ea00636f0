//! `udq calibrate`: fit the plant to one hardware log and predict the other columns.

use super::track::{experiment_setup, TrackArgs};
use anyhow::{anyhow, Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct CalibrateArgs {
    #[command(flatten)]
    pub(crate) track: TrackArgs,
    /// The column whose log the fit uses; the other logged columns are held out.
    #[arg(long, default_value = "coupled")]
    pub(crate) fit: String,
    /// Simulations the fit may run.
    #[arg(long, default_value_t = 400)]
    pub(crate) evaluations: usize,
    /// Where to write the fitted plant (TOML; `udq track --plant FILE` reads it).
    #[arg(long, default_value = "plant-fitted.toml")]
    pub(crate) write: PathBuf,
}

pub(crate) fn run_calibrate(a: &CalibrateArgs) -> Result<()> {
    use udq::calibrate;
    let t = &a.track;
    let Some(dir) = &t.logs else {
        return Err(anyhow!(
            "udq calibrate needs --logs DIR (the hardware logs to fit)"
        ));
    };
    let setup = experiment_setup(t)?;
    let cols = udq::track::columns(&setup.config, None);
    let logged: Vec<(&udq::track::Column, udq::paper::HardwareLog)> = cols
        .iter()
        .zip(udq::track::read_column_logs(&setup.config, &cols, dir)?)
        .filter_map(|(c, l)| l.map(|l| (c, l)))
        .collect();
    let Some((fit_col, fit_log)) = logged.iter().find(|(c, _)| c.key == a.fit) else {
        return Err(anyhow!(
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
    // a progress bar on a terminal: one step per simulation of the fit
    let bar = udq::experiment::progress_bar(a.evaluations, "calibrate");
    let mut f = |x: &[f64]| {
        bar.inc(1);
        calibrate::cost(&setup, &calibrate::plant_at(&base, x), fit_col.law, fit_log)
    };
    let (x, best, evals) =
        calibrate::nelder_mead(&mut f, &calibrate::point_of(&base), a.evaluations);
    bar.finish_and_clear();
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
        let run = udq::experiment::run(&s, c.key, c.law, udq::experiment::Backend::Generated)?;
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
        toml::to_string(&fitted).context("the fitted plant as TOML")?
    );
    if let Some(d) = a.write.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    std::fs::write(&a.write, text)
        .with_context(|| format!("cannot write {}", a.write.display()))?;
    println!("wrote the fitted plant to {}", a.write.display());
    Ok(())
}
