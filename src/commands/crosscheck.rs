//! `udq crosscheck`: a robot's generated code against the generic path on random states.

use anyhow::{anyhow, Result};
use clap::Args;
use udq::runtime::{ChainModel, GenericChain};

#[derive(Args)]
pub(crate) struct CrosscheckArgs {
    /// A generated robot (see `udq robots`).
    #[arg(long)]
    pub(crate) robot: String,
    /// Number of random states.
    #[arg(long, default_value_t = 1000)]
    pub(crate) states: usize,
    /// Largest accepted relative difference.
    #[arg(long, default_value_t = 1e-12)]
    pub(crate) tolerance: f64,
    /// For a robot generated with `snap_angles`: largest accepted relative difference
    /// against the generic path on the chain as the URDF writes it.
    #[arg(long, default_value_t = 1e-8)]
    pub(crate) snap_tolerance: f64,
}

/// Prints one cross check and fails when its largest difference exceeds `tolerance`.
pub(crate) fn report_cross_check(
    r: &udq::crosscheck::CrossCheck,
    what: &str,
    tolerance: f64,
    within: &str,
) -> Result<()> {
    println!(
        "{what}, {} random states, max relative difference:",
        r.states
    );
    for (f, d) in &r.worst {
        println!("  {f:<13} {d:.2e}");
    }
    if r.max() > tolerance {
        return Err(anyhow!(
            "{what}: largest difference {:.2e} exceeds {tolerance:e}",
            r.max()
        ));
    }
    println!("all within {tolerance:e}{within}");
    Ok(())
}

pub(crate) fn run_crosscheck(a: &CrosscheckArgs) -> Result<()> {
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
