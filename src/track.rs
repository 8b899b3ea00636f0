//! `udq track`: the runs of the paper's Table 1 and the columns it did not have, the
//! table, CSV logs, figures and JSON; and the tuning cache that feeds the tuned columns.

use crate::experiment::{
    self, Backend, BoundMode, ExperimentConfig, Gains, RunLog, Setup, Summary,
};
use crate::laws::{self, Form, GainsFrom, LAWS};
use anyhow::{anyhow, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use udq_runtime::control::TaskLaw;

/// The cached result of `udq tune` for one robot: the gains and cost it found for each
/// form it searches ([`crate::laws::tuned_forms`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneCache {
    pub robot: String,
    /// The cost that was minimised: `rmse_orient_rad + weight * rmse_pos_m`.
    pub weight: f64,
    /// In the file, a table of gains per form (`[coupled]`) and its cost beside it
    /// (`coupled_cost = ..`).
    #[serde(flatten)]
    pub tuned: TunedForms,
    /// How many simulations the search ran.
    pub evaluations: usize,
}

/// What `udq tune` found for one form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuned {
    pub form: Form,
    pub gains: Gains,
    pub cost: f64,
}

/// One [`Tuned`] per form the tuner searches, in the table's order.
#[derive(Clone, Debug, PartialEq)]
pub struct TunedForms(pub Vec<Tuned>);

impl TuneCache {
    /// What the search found for `form`, if it searched it.
    pub fn get(&self, form: Form) -> Option<&Tuned> {
        self.tuned.0.iter().find(|t| t.form == form)
    }
}

impl Serialize for TunedForms {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(2 * self.0.len()))?;
        for t in &self.0 {
            m.serialize_entry(t.form.key(), &t.gains)?;
            m.serialize_entry(&format!("{}_cost", t.form.key()), &t.cost)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for TunedForms {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        // every other key of the file comes here (flatten): each is a form's table or its
        // cost, and each form needs both
        let map = std::collections::BTreeMap::<String, toml::Value>::deserialize(d)?;
        let mut out = Vec::new();
        for form in laws::tuned_forms() {
            let k = form.key();
            let gains: Gains = map
                .get(k)
                .ok_or_else(|| D::Error::custom(format!("missing field `{k}`")))?
                .clone()
                .try_into()
                .map_err(|e| D::Error::custom(format!("[{k}]: {e}")))?;
            let ck = format!("{k}_cost");
            let cost = map
                .get(&ck)
                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                .ok_or_else(|| D::Error::custom(format!("missing number `{ck}`")))?;
            out.push(Tuned { form, gains, cost });
        }
        let known = |key: &str| {
            laws::tuned_forms().any(|f| key == f.key() || key == format!("{}_cost", f.key()))
        };
        if let Some(k) = map.keys().find(|k| !known(k)) {
            return Err(D::Error::custom(format!("unknown field `{k}`")));
        }
        Ok(TunedForms(out))
    }
}

/// Where `udq tune` writes and `udq track` looks for a robot's tuning cache by default:
/// `tuning/ROBOT.toml` under the current directory.
pub fn tune_cache_path(robot: &str) -> PathBuf {
    Path::new("tuning").join(format!("{robot}.toml"))
}

/// The tuning caches compiled into the binary (`tuning/` of the repository), used when
/// there is no cache file; each names its robot.
pub const BUNDLED_TUNE_CACHES: &[&str] = &[include_str!("../tuning/baxter_right.toml")];

fn parse_tune_cache(text: &str, origin: &str) -> Result<TuneCache> {
    toml::from_str(text).with_context(|| origin.to_string())
}

/// The cache at `path`, if there is a file.
pub fn load_tune_cache(path: &Path) -> Result<Option<TuneCache>> {
    match std::fs::read_to_string(path) {
        Ok(t) => parse_tune_cache(&t, &path.display().to_string()).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(anyhow!("cannot read {}: {e}", path.display())),
    }
}

/// Where a cache came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CacheSource {
    File(PathBuf),
    Bundled,
}

/// The cache at `path`, or else the bundled one for `robot`: `None` when there is
/// neither.
pub fn find_tune_cache(path: &Path, robot: &str) -> Result<Option<(TuneCache, CacheSource)>> {
    if let Some(c) = load_tune_cache(path)? {
        return Ok(Some((c, CacheSource::File(path.to_path_buf()))));
    }
    for text in BUNDLED_TUNE_CACHES {
        let c = parse_tune_cache(text, "the bundled tuning cache")?;
        if c.robot == robot {
            return Ok(Some((c, CacheSource::Bundled)));
        }
    }
    Ok(None)
}

/// One column of the table: a law of [`LAWS`] with the gains it runs with.
pub struct Column {
    /// Its name everywhere: the table's heading (with `*` for tuned gains), its key in
    /// `table.json`, its CSV log's file name and its line in the figures.
    pub key: &'static str,
    pub law: TaskLaw,
    /// Clipped (the paper's columns) or torque-bounded.
    pub bound: BoundMode,
}

/// The columns: every law of [`LAWS`], in its order, with its gains (the experiment's, or
/// the tuning cache's for a tuned law); the bounded laws when the experiment asks for them
/// (`[control] torque_bound = "bounded"`), the tuned laws when there is a tuning cache.
pub fn columns(cfg: &ExperimentConfig, tuned: Option<&TuneCache>) -> Vec<Column> {
    LAWS.iter()
        .filter(|l| l.bound == BoundMode::Clip || cfg.control.torque_bound == BoundMode::Bounded)
        .filter_map(|l| {
            let g = match l.gains {
                GainsFrom::Tuned(form) => tuned?.get(form)?.gains,
                _ => cfg.gains.of(l)?,
            };
            Some(Column {
                key: l.key,
                law: l.form.law(g.kp, g.kv),
                bound: l.bound,
            })
        })
        .collect()
}

/// The hardware log of each column that the experiment's `[logs]` table names, read from
/// `dir` (`None` for the others). An experiment without logs, or naming a column the
/// table does not have, is an error.
pub fn read_column_logs(
    cfg: &ExperimentConfig,
    cols: &[Column],
    dir: &Path,
) -> Result<Vec<Option<crate::paper::HardwareLog>>> {
    if cfg.logs.is_empty() {
        return Err(anyhow!(
            "--logs: the experiment names no logs (its [logs] table)"
        ));
    }
    if let Some(k) = cfg.logs.keys().find(|k| !cols.iter().any(|c| c.key == *k)) {
        return Err(anyhow!(
            "[logs] names a column '{k}' that the table does not have"
        ));
    }
    cols.iter()
        .map(|c| {
            cfg.logs
                .get(c.key)
                .map(|f| crate::paper::read_log(&dir.join(f)))
                .transpose()
        })
        .collect()
}

/// Table 1 from the hardware logs the experiment's `[logs]` table names, read from `dir`:
/// one row per logged column, over `t >= transient`.
pub fn table_from_logs(cfg: &ExperimentConfig, dir: &Path) -> Result<String> {
    let cols = columns(cfg, None);
    let logs = read_column_logs(cfg, &cols, dir)?;
    let mut out = format!(
        "{:<16} {:>8} {:>12} {:>12} {:>12} {:>12}\n",
        "", "samples", "RMSE orient", "StD orient", "RMSE pos", "StD pos"
    );
    for (c, log) in cols.iter().zip(&logs) {
        let Some(log) = log else { continue };
        let s = log
            .stats(cfg.transient)
            .with_context(|| c.key.to_string())?;
        out.push_str(&format!(
            "{:<16} {:>8} {:>12.4} {:>12.4} {:>12.4} {:>12.4}\n",
            c.key, s.samples, s.rmse_orient_rad, s.std_orient_rad, s.rmse_pos_m, s.std_pos_m
        ));
    }
    Ok(out)
}

/// One column of the JSON table: its gains (`kp`, `kv`, and `kp_orient` / `kv_orient`
/// where the orientation gains differ) beside the statistics.
pub fn column_json(
    c: &Column,
    s: &Summary,
    hw: Option<&crate::paper::LogStats>,
) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    let (kp, kv) = c.law.gains();
    m.insert("law".into(), c.law.name().into());
    m.insert("torque_bound".into(), c.bound.name().into());
    m.insert("kp".into(), kp.into());
    m.insert("kv".into(), kv.into());
    let (kp_o, kv_o) = c.law.orientation_gains();
    if (kp_o, kv_o) != (kp, kv) {
        m.insert("kp_orient".into(), kp_o.into());
        m.insert("kv_orient".into(), kv_o.into());
    }
    if let Ok(serde_json::Value::Object(stats)) = serde_json::to_value(s) {
        m.extend(stats);
    }
    if let Some(h) = hw {
        m.insert(
            "hardware".into(),
            serde_json::json!({
                "samples": h.samples,
                "rmse_orient_rad": h.rmse_orient_rad,
                "std_orient_rad": h.std_orient_rad,
                "rmse_pos_m": h.rmse_pos_m,
                "std_pos_m": h.std_pos_m,
            }),
        );
    }
    serde_json::Value::Object(m)
}

/// Runs the columns in parallel on at most as many threads as there are cores, so that
/// the tick timings of one run are not taken while another run holds its core.
/// With `csv_dir`, each run writes its log `KEY.csv` there as it goes.
pub fn run_columns(
    setup: &Setup,
    cols: &[Column],
    path: Backend,
    csv_dir: Option<&Path>,
) -> Result<Vec<RunLog>> {
    let started = Instant::now();
    let results = experiment::parallel_map(cols, experiment::cores(), "simulating", |c| {
        let csv = csv_dir.map(|d| d.join(format!("{}.csv", c.key)));
        experiment::run_bounded_to(setup, c.key, c.law, c.bound, path, csv.as_deref())
    });
    if started.elapsed().as_secs_f64() > 1.0 {
        eprintln!(
            "  simulated {} runs in {:.1} s",
            cols.len(),
            started.elapsed().as_secs_f64()
        );
    }
    results.into_iter().collect()
}

impl Column {
    /// The table's heading: the key, with `*` when the gains are `udq tune`'s.
    pub fn title(&self) -> String {
        if laws::law(self.key).is_some_and(|l| matches!(l.gains, GainsFrom::Tuned(_))) {
            format!("{}*", self.key)
        } else {
            self.key.to_string()
        }
    }
}

/// The width of a column of the table (the longest key and a margin).
const W: usize = 18;

/// The Table-1 layout; with hardware logs (`hw`, per column), their statistics in rows
/// beside the simulation's.
pub fn table(cols: &[Column], sums: &[Summary], hw: &[Option<crate::paper::LogStats>]) -> String {
    let mut s = String::new();
    let head: Vec<String> = cols.iter().map(|c| format!("{:>W$}", c.title())).collect();
    s.push_str(&format!("{:<24}{}\n", "", head.join("")));
    let gains: Vec<String> = cols
        .iter()
        .map(|c| {
            let (kp, kv) = c.law.gains();
            format!("{:>W$}", format!("{kp}/{kv}"))
        })
        .collect();
    s.push_str(&format!("{:<24}{}\n", "Kp/Kv", gains.join("")));
    if cols
        .iter()
        .any(|c| c.law.orientation_gains() != c.law.gains())
    {
        let orient: Vec<String> = cols
            .iter()
            .map(|c| {
                let (kp, kv) = c.law.orientation_gains();
                format!("{:>W$}", format!("{kp}/{kv}"))
            })
            .collect();
        s.push_str(&format!("{:<24}{}\n", "Kp/Kv orient", orient.join("")));
    }
    let g = |v: f64, digits: usize| {
        if v != 0.0 && v.abs() < 10f64.powi(-(digits as i32) + 1) {
            format!("{v:.2e}")
        } else {
            format!("{v:.digits$}")
        }
    };
    let line = |name: &str, f: &dyn Fn(&Summary) -> String| {
        let v: Vec<String> = sums.iter().map(|x| format!("{:>W$}", f(x))).collect();
        format!("{name:<24}{}\n", v.join(""))
    };
    s.push_str(&line("RMSE orient (rad)", &|x| g(x.rmse_orient_rad, 4)));
    s.push_str(&line("StD orient (rad)", &|x| g(x.std_orient_rad, 4)));
    s.push_str(&line("RMSE pos (m)", &|x| g(x.rmse_pos_m, 5)));
    s.push_str(&line("StD pos (m)", &|x| g(x.std_pos_m, 5)));
    if hw.iter().any(Option::is_some) {
        type Pick = fn(&crate::paper::LogStats) -> f64;
        let rows: [(&str, Pick, usize); 4] = [
            ("hardware RMSE orient", |x| x.rmse_orient_rad, 4),
            ("hardware StD orient", |x| x.std_orient_rad, 4),
            ("hardware RMSE pos", |x| x.rmse_pos_m, 5),
            ("hardware StD pos", |x| x.std_pos_m, 5),
        ];
        for (name, pick, digits) in rows {
            let v: Vec<String> = (0..cols.len())
                .map(|i| match hw.get(i).copied().flatten() {
                    Some(x) => format!("{:>W$}", g(pick(&x), digits)),
                    None => format!("{:>W$}", "-"),
                })
                .collect();
            s.push_str(&format!("{name:<24}{}\n", v.join("")));
        }
    }
    s.push_str(&line("max orient (rad)", &|x| g(x.max_orient_rad, 4)));
    s.push_str(&line("max pos (m)", &|x| g(x.max_pos_m, 5)));
    s.push_str(&line("RMS torque (N m)", &|x| {
        format!("{:.3}", x.rms_torque_nm)
    }));
    s.push_str(&line("ticks clipped", &|x| {
        format!("{:.1}%", 100.0 * x.clipped_fraction)
    }));
    if cols.iter().any(|c| c.bound == BoundMode::Bounded) {
        s.push_str(&line("ticks at a bound", &|x| {
            format!("{:.1}%", 100.0 * x.ticks_at_bound)
        }));
        s.push_str(&line("min scale s*", &|x| format!("{:.3}", x.min_scale)));
    }
    s.push_str(&line("max |tau| / limit", &|x| {
        format!("{:.3}", x.max_torque_ratio)
    }));
    s.push_str(&line(
        "ticks past a limit",
        &|x| match x.first_limit_violation_s {
            Some(t) => format!("{} (t {t:.2})", x.limit_violation_ticks),
            None => "0".to_string(),
        },
    ));
    s.push_str(&line("tick median (us)", &|x| {
        format!("{:.2}", x.tick_us_median)
    }));
    s.push_str(&line("tick p99 (us)", &|x| format!("{:.2}", x.tick_us_p99)));
    s.push_str(&line("tick max (us)", &|x| format!("{:.2}", x.tick_us_max)));
    if cols.iter().any(|c| c.key.ends_with("_tuned")) {
        s.push_str("* gains tuned by `udq tune` on this simulation, not the paper's\n");
    }
    s
}
