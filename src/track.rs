//! `udq track`: the three runs of the paper's Table 1, the table, CSV logs, figures and
//! JSON; and the tuning cache that feeds the Decoupled-opt column.

use crate::experiment::{self, ExperimentConfig, Gains, Path as DynPath, RunLog, Setup, Summary};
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
/// there is no cache file: `(robot, TOML text)`.
pub const BUNDLED_TUNE_CACHES: &[(&str, &str)] =
    &[("baxter_right", include_str!("../tuning/baxter_right.toml"))];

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
    match BUNDLED_TUNE_CACHES.iter().find(|(r, _)| *r == robot) {
        Some((_, text)) => {
            let c = parse_tune_cache(text, "the bundled tuning cache")?;
            Ok(Some((c, CacheSource::Bundled)))
        }
        None => Ok(None),
    }
}

/// One column of the table.
pub struct Column {
    pub key: &'static str,
    pub title: &'static str,
    pub law: TaskLaw,
}

/// The three columns: Coupled, Decoupled with the coupled gains, Decoupled with tuned gains.
pub fn columns(cfg: &ExperimentConfig, opt: Gains) -> Vec<Column> {
    vec![
        Column {
            key: "coupled",
            title: "Coupled",
            law: TaskLaw::Coupled {
                kp: cfg.coupled.kp,
                kv: cfg.coupled.kv,
            },
        },
        Column {
            key: "decoupled_same",
            title: "Decoup_same",
            law: TaskLaw::Decoupled {
                kp: cfg.decoupled_same.kp,
                kv: cfg.decoupled_same.kv,
            },
        },
        Column {
            key: "decoupled_opt",
            title: "Decoup_opt",
            law: TaskLaw::Decoupled {
                kp: opt.kp,
                kv: opt.kv,
            },
        },
    ]
}

/// Runs the columns (in parallel, one thread per column, at most the number of cores).
pub fn run_columns(setup: &Setup, cols: &[Column], path: DynPath) -> Result<Vec<RunLog>, String> {
    let started = Instant::now();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<RunLog, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = cols
            .iter()
            .map(|c| {
                let done = &done;
                s.spawn(move || {
                    let r = experiment::run(setup, c.key, c.law, path);
                    done.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    r
                })
            })
            .collect();
        // a progress line once the runs take more than a second
        s.spawn(|| {
            let mut last = 0;
            while done.load(std::sync::atomic::Ordering::SeqCst) < cols.len() {
                std::thread::sleep(std::time::Duration::from_millis(100));
                let secs = started.elapsed().as_secs();
                if secs >= 1 && secs != last {
                    last = secs;
                    eprint!(
                        "\r  simulating: {} of {} runs done, {secs} s",
                        done.load(std::sync::atomic::Ordering::SeqCst),
                        cols.len()
                    );
                }
            }
            if last > 0 {
                eprintln!();
            }
        });
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a simulation thread panicked".into()))
            })
            .collect()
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

/// The Table-1 layout.
pub fn table(cols: &[Column], sums: &[Summary]) -> String {
    let mut s = String::new();
    let head: Vec<String> = cols.iter().map(|c| format!("{:>12}", c.title)).collect();
    s.push_str(&format!("{:<24}{}\n", "", head.join("")));
    let gains: Vec<String> = cols
        .iter()
        .map(|c| {
            let (kp, kv) = c.law.gains();
            format!("{:>12}", format!("{kp}/{kv}"))
        })
        .collect();
    s.push_str(&format!("{:<24}{}\n", "Kp/Kv", gains.join("")));
    let g = |v: f64, digits: usize| {
        if v != 0.0 && v.abs() < 10f64.powi(-(digits as i32) + 1) {
            format!("{v:.2e}")
        } else {
            format!("{v:.digits$}")
        }
    };
    let line = |name: &str, f: &dyn Fn(&Summary) -> String| {
        let v: Vec<String> = sums.iter().map(|x| format!("{:>12}", f(x))).collect();
        format!("{name:<24}{}\n", v.join(""))
    };
    s.push_str(&line("RMSE orient (rad)", &|x| g(x.rmse_orient_rad, 4)));
    s.push_str(&line("StD orient (rad)", &|x| g(x.std_orient_rad, 4)));
    s.push_str(&line("RMSE pos (m)", &|x| g(x.rmse_pos_m, 5)));
    s.push_str(&line("StD pos (m)", &|x| g(x.std_pos_m, 5)));
    s.push_str(&line("max orient (rad)", &|x| g(x.max_orient_rad, 4)));
    s.push_str(&line("max pos (m)", &|x| g(x.max_pos_m, 5)));
    s.push_str(&line("RMS torque (N m)", &|x| {
        format!("{:.3}", x.rms_torque_nm)
    }));
    s.push_str(&line("ticks clipped", &|x| {
        format!("{:.1}%", 100.0 * x.clipped_fraction)
    }));
    s.push_str(&line("tick median (us)", &|x| {
        format!("{:.2}", x.tick_us_median)
    }));
    s.push_str(&line("tick p99 (us)", &|x| format!("{:.2}", x.tick_us_p99)));
    s.push_str(&line("tick max (us)", &|x| format!("{:.2}", x.tick_us_max)));
    s
}
