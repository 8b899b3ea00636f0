//! `udq tune`: searches the gains of each law for the experiment, minimising
//! `cost = RMSE orient (rad) + weight * RMSE pos (m)` over `t >= transient`, subject to:
//! the run completes (a diverging run is rejected), the velocity stays bounded (max errors
//! below 0.5 rad and 0.25 m), no more than 1 % of ticks clip a torque at its effort
//! limit, and no joint passes its position limit. Gains stay in the box [`KP_RANGE`] x [`KV_RANGE`]. A coarse log-spaced grid
//! (10 x 8), then two rounds of local refinement around the best;
//! simulations run in parallel across the cores.

use crate::experiment::{self, Backend, Gains, Setup, Summary};
use crate::laws::{self, Form};
use crate::track::{TuneCache, Tuned, TunedForms};
use anyhow::{bail, Context, Result};
use udq_runtime::control::TaskLaw;

/// The search box: Kp in [25, 800] (1/s^2), Kv in [2, 40] (1/s).
pub const KP_RANGE: (f64, f64) = (25.0, 800.0);
pub const KV_RANGE: (f64, f64) = (2.0, 40.0);

/// The cost of a run, or `None` when it breaks a constraint.
pub fn cost(s: &Summary, weight: f64) -> Option<f64> {
    let ok = s.rmse_orient_rad.is_finite()
        && s.max_orient_rad < 0.5
        && s.max_pos_m < 0.25
        && s.clipped_fraction <= 0.01
        && s.limit_violation_ticks == 0;
    ok.then_some(s.rmse_orient_rad + weight * s.rmse_pos_m)
}

fn evaluate(
    setup: &Setup,
    laws: &[TaskLaw],
    weight: f64,
    path: Backend,
    threads: usize,
) -> Vec<Option<f64>> {
    experiment::parallel_map(laws, threads, "tune", |&law| {
        experiment::run(setup, "tune", law, path)
            .ok()
            .and_then(|log| cost(&experiment::summarize(&log, setup.config.transient), weight))
    })
}

/// Searches the gains of one law; returns (gains, cost, evaluations).
pub fn search(
    setup: &Setup,
    form: Form,
    weight: f64,
    path: Backend,
    threads: usize,
) -> Result<(Gains, f64, usize)> {
    let kps: Vec<f64> = (0..10)
        .map(|i| 25.0 * (800.0f64 / 25.0).powf(i as f64 / 9.0))
        .collect();
    let kvs: Vec<f64> = (0..8)
        .map(|i| 2.0 * (40.0f64 / 2.0).powf(i as f64 / 7.0))
        .collect();
    let mut grid: Vec<(f64, f64)> = kps
        .iter()
        .flat_map(|&kp| kvs.iter().map(move |&kv| (kp, kv)))
        .collect();
    let mut best: Option<(f64, f64, f64)> = None;
    let mut evals = 0;
    let mut step = (800.0f64 / 25.0)
        .powf(1.0 / 9.0)
        .max((40.0f64 / 2.0).powf(1.0 / 7.0));
    for pass in 0..3usize {
        let laws: Vec<TaskLaw> = grid.iter().map(|&(kp, kv)| form.law(kp, kv)).collect();
        let costs = evaluate(setup, &laws, weight, path, threads);
        evals += laws.len();
        for (&(kp, kv), c) in grid.iter().zip(costs) {
            if let Some(c) = c {
                if best.is_none_or(|b| c < b.2) {
                    best = Some((kp, kv, c));
                }
            }
        }
        let Some((kp, kv, c)) = best else {
            bail!("no gains in the search range give a stable run within the torque limits");
        };
        eprintln!(
            "  round {}: {evals} runs so far, best Kp {kp:.1} Kv {kv:.2} cost {c:.5}",
            pass + 1
        );
        step = step.sqrt();
        let f = [1.0 / step, 1.0, step];
        grid = f
            .iter()
            .flat_map(|a| f.iter().map(move |b| (kp * a, kv * b)))
            .map(|(a, b)| {
                (
                    a.clamp(KP_RANGE.0, KP_RANGE.1),
                    b.clamp(KV_RANGE.0, KV_RANGE.1),
                )
            })
            .filter(|&(a, b)| (a, b) != (kp, kv))
            .collect();
        grid.dedup();
    }
    let (kp, kv, c) = best.context("no stable gains")?;
    let round = |x: f64| (x * 100.0).round() / 100.0;
    Ok((
        Gains {
            kp: round(kp),
            kv: round(kv),
        },
        c,
        evals,
    ))
}

/// Tunes every form the law table marks `tune` ([`laws::tuned_forms`]), in its order.
pub fn tune(setup: &Setup, weight: f64, path: Backend, threads: usize) -> Result<TuneCache> {
    let mut tuned = Vec::new();
    let mut evaluations = 0;
    for form in laws::tuned_forms() {
        let (gains, cost, e) = search(setup, form, weight, path, threads)?;
        tuned.push(Tuned { form, gains, cost });
        evaluations += e;
    }
    Ok(TuneCache {
        robot: setup.robot.clone(),
        weight,
        tuned: TunedForms(tuned),
        evaluations,
    })
}
