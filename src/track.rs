//! `udq track`: the runs of the paper's Table 1 and the columns it did not have, the
//! table, CSV logs, figures and JSON; and the tuning cache that feeds the tuned columns.

use crate::experiment::{
    self, Backend, BoundMode, ExperimentConfig, Gains, RunLog, Setup, Summary,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use udq_runtime::control::TaskLaw;

/// The cached result of `udq tune` for one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneCache {
    pub robot: String,
    /// The cost that was minimised: `rmse_orient_rad + weight * rmse_pos_m`.
    pub weight: f64,
    pub coupled: Gains,
    pub coupled_cost: f64,
    pub decoupled: Gains,
    pub decoupled_cost: f64,
    /// How many simulations the search ran.
    pub evaluations: usize,
}

/// Where `udq tune` writes and `udq track` looks for a robot's tuning cache by default:
/// `tuning/ROBOT.toml` under the current directory.
pub fn tune_cache_path(robot: &str) -> PathBuf {
    Path::new("tuning").join(format!("{robot}.toml"))
}

/// The tuning caches compiled into the binary (`tuning/` of the repository), used when
/// there is no cache file; each names its robot.
pub const BUNDLED_TUNE_CACHES: &[&str] = &[include_str!("../tuning/baxter_right.toml")];

fn parse_tune_cache(text: &str, origin: &str) -> Result<TuneCache, String> {
    toml::from_str(text).map_err(|e| format!("{origin}: {e}"))
}

/// The cache at `path`, if there is a file.
pub fn load_tune_cache(path: &Path) -> Result<Option<TuneCache>, String> {
    match std::fs::read_to_string(path) {
        Ok(t) => parse_tune_cache(&t, &path.display().to_string()).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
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
pub fn find_tune_cache(
    path: &Path,
    robot: &str,
) -> Result<Option<(TuneCache, CacheSource)>, String> {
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

/// One column of the table.
pub struct Column {
    /// Its name everywhere: the table's heading (with `*` for tuned gains), its key in
    /// `table.json`, its CSV log's file name and its line in the figures.
    pub key: &'static str,
    pub law: TaskLaw,
    /// Clipped (the paper's columns) or torque-bounded.
    pub bound: BoundMode,
}

/// The columns: the paper's three (`coupled`, `decoupled_same` with the coupled gains,
/// `decoupled_opt` with the paper's tuned gains: the paper's Coupled, Decoup_same and
/// Decoup_opt), then `decoupled_matched` (eq 39 with the orientation gain
/// doubled, `Kp_o = 2 Kp`, whose small-error stiffness equals the coupled law's) and,
/// when there is a tuning cache, each law with the gains `udq tune` found on this
/// simulation.
pub fn columns(cfg: &ExperimentConfig, tuned: Option<&TuneCache>) -> Vec<Column> {
    let (c, same, opt) = (cfg.coupled, cfg.decoupled_same, cfg.decoupled_opt);
    let mut cols = vec![
        Column {
            key: "coupled",
            law: TaskLaw::Coupled { kp: c.kp, kv: c.kv },
            bound: BoundMode::Clip,
        },
        Column {
            key: "decoupled_same",
            law: TaskLaw::Decoupled {
                kp: same.kp,
                kv: same.kv,
            },
            bound: BoundMode::Clip,
        },
        Column {
            key: "decoupled_opt",
            law: TaskLaw::Decoupled {
                kp: opt.kp,
                kv: opt.kv,
            },
            bound: BoundMode::Clip,
        },
        Column {
            key: "decoupled_matched",
            law: TaskLaw::DecoupledSeparate {
                kp: c.kp,
                kv: c.kv,
                kp_orient: 2.0 * c.kp,
                kv_orient: c.kv,
            },
            bound: BoundMode::Clip,
        },
    ];
    if cfg.control.torque_bound == BoundMode::Bounded {
        cols.push(Column {
            key: "coupled_bounded",
            law: TaskLaw::Coupled { kp: c.kp, kv: c.kv },
            bound: BoundMode::Bounded,
        });
        cols.push(Column {
            key: "decoupled_bounded",
            law: TaskLaw::Decoupled {
                kp: same.kp,
                kv: same.kv,
            },
            bound: BoundMode::Bounded,
        });
    }
    if let Some(t) = tuned {
        cols.push(Column {
            key: "coupled_tuned",
            law: TaskLaw::Coupled {
                kp: t.coupled.kp,
                kv: t.coupled.kv,
            },
            bound: BoundMode::Clip,
        });
        cols.push(Column {
            key: "decoupled_tuned",
            law: TaskLaw::Decoupled {
                kp: t.decoupled.kp,
                kv: t.decoupled.kv,
            },
            bound: BoundMode::Clip,
        });
    }
    cols
}

/// The hardware log of each column that the experiment's `[logs]` table names, read from
/// `dir` (`None` for the others). An experiment without logs, or naming a column the
/// table does not have, is an error.
pub fn read_column_logs(
    cfg: &ExperimentConfig,
    cols: &[Column],
    dir: &Path,
) -> Result<Vec<Option<crate::paper::HardwareLog>>, String> {
    if cfg.logs.is_empty() {
        return Err("--logs: the experiment names no logs (its [logs] table)".into());
    }
    if let Some(k) = cfg.logs.keys().find(|k| !cols.iter().any(|c| c.key == *k)) {
        return Err(format!(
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
) -> Result<Vec<RunLog>, String> {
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
        if self.key.ends_with("_tuned") {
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
