//! `udq bound-sweep`: the paper's turn made short of torque, by weaker joints (the URDF
//! effort limits scaled) and by a faster turn, run with each law clipped and
//! torque-bounded. Which of the two keeps the arm on its path when it cannot follow the
//! command, and where bounding does not help.

use crate::experiment::{self, Backend, BoundMode, ExperimentConfig, Gains, Setup, Summary};
use crate::laws::{self, Law};
use anyhow::Result;
use udq_runtime::control::Keep;

/// The effort scales and motion times of the study (issue 20).
pub const EFFORT_SCALES: [f64; 4] = [1.0, 0.6, 0.4, 0.25];
pub const DURATIONS: [f64; 4] = [20.0, 8.0, 4.0, 2.0];

/// Hold after the turn (s), so that settling counts too.
pub const HOLD: f64 = 2.0;

/// The gains a law of the study runs with: its own in the experiment (the coupled law's
/// and `decoupled_same`'s, the paper's).
pub fn gains_of(law: &Law, cfg: &ExperimentConfig) -> Gains {
    cfg.gains.of(law).unwrap_or(Gains { kp: 0.0, kv: 0.0 })
}

/// One run of the study: the condition, the controller, the statistics (or why it failed).
#[derive(Clone, Debug)]
pub struct BoundPoint {
    pub effort_scale: f64,
    pub duration: f64,
    /// A law of [`crate::laws::LAWS`] marked `bound_sweep`, named by its form.
    pub law: &'static Law,
    /// The bounded law's rule (`None` when clipping).
    pub keep: Option<Keep>,
    pub result: Result<Summary, String>,
}

/// A bound mode's name in tables and legends: `clip` (`None`), or `bounded` with its rule
/// (`bounded/nearest`, ...).
pub fn mode_name(keep: Option<Keep>) -> String {
    match keep {
        None => "clip".into(),
        Some(k) => format!("bounded/{}", k.name()),
    }
}

impl BoundPoint {
    /// Clipped or bounded.
    pub fn bound(&self) -> BoundMode {
        match self.keep {
            None => BoundMode::Clip,
            Some(_) => BoundMode::Bounded,
        }
    }
    /// `clip`, or `bounded` with its rule (`bounded/nearest`, ...).
    pub fn mode(&self) -> String {
        mode_name(self.keep)
    }

    /// The run finished and stayed near the path (max errors below 0.5 rad and 0.25 m,
    /// the bound `udq sweep` and `udq tune` use).
    pub fn stable(&self) -> bool {
        self.result.as_ref().is_ok_and(|s| {
            s.rmse_orient_rad.is_finite() && s.max_orient_rad < 0.5 && s.max_pos_m < 0.25
        })
    }
}

/// The experiment of one condition: the base experiment (for the paper's, the robot
/// starts 0.2 m off the path, as in the authors' runs: the recovery is where the torques
/// saturate), the turn over `duration` then [`HOLD`], statistics over the whole run (a
/// 2 s turn would lie inside the paper's 2 s transient), the effort limits scaled.
pub fn condition(base: &ExperimentConfig, effort_scale: f64, duration: f64) -> ExperimentConfig {
    let mut c = base.clone();
    c.trajectory.duration = Some(duration);
    c.trajectory.hold = Some(HOLD);
    c.trajectory.run_time = None;
    c.transient = 0.0;
    c.control.effort_scale = effort_scale;
    c
}

/// Every condition, law and bound mode (clipped, and bounded by each rule of `keeps`),
/// in parallel, one thread per core.
pub fn bound_sweep(
    robot: &str,
    base: &ExperimentConfig,
    model: &udq_runtime::ChainModel,
    scales: &[f64],
    durations: &[f64],
    keeps: &[Keep],
    path: Backend,
) -> Result<Vec<BoundPoint>> {
    let mut setups: Vec<(f64, f64, Setup)> = vec![];
    for &d in durations {
        for &e in scales {
            let s = experiment::setup(robot, model.clone(), condition(base, e, d))?;
            setups.push((e, d, s));
        }
    }
    let modes: Vec<Option<Keep>> = std::iter::once(None)
        .chain(keeps.iter().copied().map(Some))
        .collect();
    let jobs: Vec<(usize, &'static Law, Option<Keep>)> = (0..setups.len())
        .flat_map(|i| {
            let modes = &modes;
            laws::bound_swept().flat_map(move |l| modes.iter().map(move |&k| (i, l, k)))
        })
        .collect();
    let results =
        experiment::parallel_map(&jobs, experiment::cores(), "bound-sweep", |&(i, l, k)| {
            // a bounded run reads its rule from the setup's [control] keep
            let (s, bound) = match k {
                None => (std::borrow::Cow::Borrowed(&setups[i].2), BoundMode::Clip),
                Some(k) => {
                    let mut s = setups[i].2.clone();
                    s.config.control.keep = k;
                    (std::borrow::Cow::Owned(s), BoundMode::Bounded)
                }
            };
            let g = gains_of(l, &s.config);
            experiment::run_bounded_to(&s, l.form.key(), l.form.law(g.kp, g.kv), bound, path, None)
                .map(|log| experiment::summarize(&log, 0.0))
        });
    Ok(jobs
        .into_iter()
        .zip(results)
        .map(|((i, law, keep), r)| BoundPoint {
            effort_scale: setups[i].0,
            duration: setups[i].1,
            law,
            keep,
            result: r.map_err(|e| crate::error_chain(&e)),
        })
        .collect())
}

/// The study as a table: a row per condition and run, the errors, the share of ticks at
/// a bound, the largest `|tau| / limit`, the smallest scale and stability.
pub fn table(points: &[BoundPoint]) -> String {
    let mut s = format!(
        "{:>6}{:>7}  {:<10}{:<20}{:>13}{:>12}{:>13}{:>11}{:>10}{:>10}{:>10}  {}\n",
        "T (s)",
        "effort",
        "law",
        "bound",
        "RMSE or (rad)",
        "max or",
        "RMSE pos (m)",
        "max pos",
        "at bound",
        "max|t|/l",
        "min s*",
        "stable"
    );
    for p in points {
        let head = format!(
            "{:>6}{:>7}  {:<10}{:<20}",
            p.duration,
            p.effort_scale,
            p.law.form.key(),
            p.mode()
        );
        match &p.result {
            Ok(x) => s.push_str(&format!(
                "{head}{:>13.5}{:>12.5}{:>13.5}{:>11.5}{:>9.1}%{:>10.3}{:>10.3}  {}\n",
                x.rmse_orient_rad,
                x.max_orient_rad,
                x.rmse_pos_m,
                x.max_pos_m,
                100.0 * x.ticks_at_bound,
                x.max_torque_ratio,
                x.min_scale,
                if p.stable() { "yes" } else { "no" }
            )),
            Err(e) => s.push_str(&format!("{head}  failed: {e}\n")),
        }
    }
    s
}

/// The study as JSON: the grid, and a list of runs with their statistics (`Summary`'s
/// keys, with `ticks_at_bound` and `max_torque_ratio`), `stable`, or `error`.
pub fn to_json(points: &[BoundPoint], scales: &[f64], durations: &[f64]) -> serde_json::Value {
    let runs: Vec<serde_json::Value> = points
        .iter()
        .map(|p| {
            let mut o = serde_json::Map::new();
            o.insert("duration_s".into(), p.duration.into());
            o.insert("effort_scale".into(), p.effort_scale.into());
            o.insert("law".into(), p.law.form.key().into());
            o.insert("torque_bound".into(), p.bound().name().into());
            if let Some(k) = p.keep {
                o.insert("keep".into(), k.name().into());
            }
            o.insert("stable".into(), p.stable().into());
            experiment::insert_result(&mut o, &p.result);
            serde_json::Value::Object(o)
        })
        .collect();
    serde_json::json!({
        "effort_scales": scales,
        "durations_s": durations,
        "hold_s": HOLD,
        "statistics_over": "the whole run, from the experiment's start pose",
        "runs": runs,
    })
}
