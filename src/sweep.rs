//! `udq sweep`: each law over a grid of stiffness Kp with the damping ratio held fixed
//! (`Kv = 2 zeta sqrt(Kp)`), orientation RMSE against position RMSE: the trade-off curve
//! of each law, so that one sees whether coupling wins at every stiffness or only at the
//! paper's gains. Its curves are the forms of the laws of [`crate::laws::LAWS`] marked
//! `sweep`, named by their forms (`coupled`, `decoupled`, `decoupled_matched`).

use crate::experiment::{self, Backend, Setup, Summary};
use crate::laws::{self, Law};
use anyhow::{anyhow, Result};

/// The damping ratio of the paper's gains, `Kv / (2 sqrt(Kp))` at 190 / 6.
pub fn paper_damping_ratio() -> f64 {
    6.0 / (2.0 * 190f64.sqrt())
}

/// `n` stiffnesses log-spaced over `[lo, hi]`.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Result<Vec<f64>> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo && n >= 2) {
        return Err(anyhow!(
            "the Kp range must be 0 < lo < hi with at least 2 points, not [{lo}, {hi}] x {n}"
        ));
    }
    Ok((0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect())
}

/// One point of a curve: the gains and the statistics, or why the run failed.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    pub kp: f64,
    pub kv: f64,
    pub result: Result<Summary, String>,
}

impl SweepPoint {
    /// Whether the run stayed near the trajectory (max errors below 0.5 rad and 0.25 m
    /// after the transient, the bound `udq tune` uses): the sampled loop, with its delay
    /// and torque lag, goes unstable at high stiffness.
    pub fn stable(&self) -> bool {
        self.result.as_ref().is_ok_and(|s| {
            s.rmse_orient_rad.is_finite() && s.max_orient_rad < 0.5 && s.max_pos_m < 0.25
        })
    }
}

/// Runs every law at every stiffness (in parallel, one thread per core).
pub fn sweep(
    setup: &Setup,
    kps: &[f64],
    zeta: f64,
    path: Backend,
) -> Result<Vec<(&'static Law, Vec<SweepPoint>)>> {
    if !(zeta.is_finite() && zeta > 0.0) {
        return Err(anyhow!(
            "the damping ratio must be a positive number, not {zeta}"
        ));
    }
    let jobs: Vec<(&Law, f64, f64)> = laws::swept()
        .flat_map(|l| kps.iter().map(move |&kp| (l, kp, 2.0 * zeta * kp.sqrt())))
        .collect();
    let results = experiment::parallel_map(&jobs, experiment::cores(), "sweep", |&(l, kp, kv)| {
        experiment::run(setup, l.form.key(), l.form.law(kp, kv), path)
            .map(|log| experiment::summarize(&log, setup.config.transient))
    });
    let mut out: Vec<(&'static Law, Vec<SweepPoint>)> =
        laws::swept().map(|l| (l, Vec::new())).collect();
    for ((l, kp, kv), result) in jobs.into_iter().zip(results) {
        if let Some((_, v)) = out.iter_mut().find(|(x, _)| x.key == l.key) {
            v.push(SweepPoint {
                kp,
                kv,
                result: result.map_err(|e| crate::error_chain(&e)),
            });
        }
    }
    Ok(out)
}

/// The sweep as a table: one row per stiffness, RMSE orient (rad) and pos (m) per law.
pub fn table(curves: &[(&'static Law, Vec<SweepPoint>)]) -> String {
    let mut s = format!("{:>9}{:>8}", "Kp", "Kv");
    for (l, _) in curves {
        s.push_str(&format!("{:>30}", format!("{} orient/pos", l.form.key())));
    }
    s.push('\n');
    let rows = curves.first().map_or(0, |(_, v)| v.len());
    for i in 0..rows {
        let p0 = &curves[0].1[i];
        s.push_str(&format!("{:>9.1}{:>8.2}", p0.kp, p0.kv));
        for (_, v) in curves {
            let cell = match &v[i].result {
                Ok(x) => format!(
                    "{}{:.4} / {:.5}",
                    if v[i].stable() { "" } else { "unstable " },
                    x.rmse_orient_rad,
                    x.rmse_pos_m
                ),
                Err(_) => "failed".to_string(),
            };
            s.push_str(&format!("{cell:>30}"));
        }
        s.push('\n');
    }
    s
}

/// The sweep as JSON: per law, a list of `{kp, kv, rmse_orient_rad, rmse_pos_m, ...}`
/// (or `{kp, kv, error}`).
pub fn to_json(curves: &[(&'static Law, Vec<SweepPoint>)], zeta: f64) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    m.insert("damping_ratio".into(), zeta.into());
    for (l, v) in curves {
        let pts: Vec<serde_json::Value> = v
            .iter()
            .map(|p| {
                let mut o = serde_json::Map::new();
                o.insert("kp".into(), p.kp.into());
                o.insert("kv".into(), p.kv.into());
                o.insert("stable".into(), p.stable().into());
                experiment::insert_result(&mut o, &p.result);
                serde_json::Value::Object(o)
            })
            .collect();
        m.insert(l.form.key().into(), pts.into());
    }
    serde_json::Value::Object(m)
}
