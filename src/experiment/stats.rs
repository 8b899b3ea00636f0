//! What a run logs and the statistics taken of it: rows, moments, the tick histogram,
//! the Table-1 summary.

use super::*;

/// One logged control tick (errors from the true, not the measured, state).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub t: f64,
    pub p_d: [f64; 3],
    pub p_c: [f64; 3],
    pub quat_d: [f64; 4],
    pub quat_c: [f64; 4],
    /// `p_d - p_c` (m).
    pub pos_err: [f64; 3],
    /// Rotation vector of `q_d q_c*` (rad).
    pub orient_err: [f64; 3],
    /// End-effector point velocity error (m/s) and angular velocity error (rad/s).
    pub lin_vel_err: [f64; 3],
    pub ang_vel_err: [f64; 3],
    pub e_pos: f64,
    pub e_orient: f64,
    pub tau: Vec<f64>,
    /// Joints clipped this tick.
    pub clipped: usize,
    /// A bound shaped the torques: a joint clipped, or a bound active in the bounded law.
    pub at_bound: bool,
    /// The bounded law's `s*`, the share of the command realised (1 when clipping).
    pub scale: f64,
    /// `max_i |tau_i| / limit_i` of the torques sent.
    pub torque_ratio: f64,
    pub sigma_min: f64,
    pub tick_ns: u64,
    /// `| |x x*| - 1 |` of the pose the controller computed this tick: the larger of
    /// `|r.r - 1|` and `|2 r.d|` for `x = r + eps d` (0 for an exactly unit dual
    /// quaternion).
    pub pose_norm_err: f64,
}

/// A whole run.
#[derive(Clone, Debug)]
pub struct RunLog {
    pub name: String,
    pub law: TaskLaw,
    /// The ticks kept in memory, for the figures and the comparison with hardware logs:
    /// every tick up to [`KEPT_ROWS`] ticks, every `stride`-th beyond (the CSV log has
    /// them all).
    pub rows: Vec<Row>,
    pub stride: usize,
    /// Every tick's statistics over `t >= transient` (the configured one), accumulated as
    /// the run went.
    pub stats: RunStats,
    /// Ticks after which the plant stood beyond a URDF position limit, and the first of
    /// them: `(time, joint name, position)`.
    pub limit_violations: usize,
    pub first_limit_violation: Option<(f64, String, f64)>,
    /// Wall-clock time of the whole simulation (s).
    pub wall_s: f64,
}

/// How many ticks a run keeps in memory before it keeps only every few (see
/// [`RunLog::rows`]): 100 s at 200 Hz. Runs of any length then take bounded memory.
pub const KEPT_ROWS: usize = 20_000;

/// The Table-1 statistics of a run (and a few more).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub rmse_orient_rad: f64,
    pub std_orient_rad: f64,
    pub rmse_pos_m: f64,
    pub std_pos_m: f64,
    pub max_orient_rad: f64,
    pub max_pos_m: f64,
    pub rms_torque_nm: f64,
    pub tick_us_median: f64,
    /// 99th percentile and maximum of the controller tick's wall time (us).
    pub tick_us_p99: f64,
    pub tick_us_max: f64,
    /// Fraction of ticks in which at least one torque was clipped.
    pub clipped_fraction: f64,
    /// Fraction of ticks with a bound active or a joint clipped.
    pub ticks_at_bound: f64,
    /// The largest `|tau_i| / limit_i` commanded over the run.
    pub max_torque_ratio: f64,
    /// The smallest and the mean share `s*` of the command the bounded law realised (1
    /// when clipping).
    pub min_scale: f64,
    pub mean_scale: f64,
    /// Ticks after which a joint stood beyond its URDF position limit, and the time (s)
    /// of the first (`None` when there was none).
    pub limit_violation_ticks: usize,
    pub first_limit_violation_s: Option<f64>,
    /// The largest `| |x x*| - 1 |` of the controller's poses over every tick.
    pub max_pose_norm_err: f64,
}

/// RMSE and population standard deviation (the recipe of the paper's logs).
pub fn rmse_std(v: &[f64]) -> (f64, f64) {
    let mut m = Moments::default();
    v.iter().for_each(|&x| m.push(x));
    (m.rms(), m.std())
}

/// Running mean, variance (Welford) and mean square of a series.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    n: usize,
    mean: f64,
    m2: f64,
    sum_sq: f64,
}

impl Moments {
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.sum_sq += x * x;
    }
    /// Root mean square (NaN for no samples).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }
    /// Population standard deviation (NaN for no samples).
    pub fn std(&self) -> f64 {
        (self.m2 / self.n as f64).sqrt()
    }
}

/// Tick wall times in an HDR histogram (the `hdrhistogram` crate: 1 ns to 100 s, three
/// significant digits, so quantiles within 0.1 %) in constant memory, and the exact
/// maximum.
#[derive(Clone, Debug, PartialEq)]
pub struct TickHistogram {
    h: hdrhistogram::Histogram<u32>,
    /// The histogram gives its maximum to its precision only.
    max_ns: u64,
}

impl Default for TickHistogram {
    fn default() -> Self {
        Self {
            // bounds and precision are constants within hdrhistogram's limits
            h: hdrhistogram::Histogram::new_with_bounds(1, 100_000_000_000, 3)
                .expect("valid histogram bounds"),
            max_ns: 0,
        }
    }
}

impl TickHistogram {
    pub fn push(&mut self, ns: u64) {
        // beyond 100 s (a stalled machine) the tick counts as 100 s
        self.h.saturating_record(ns.max(1));
        self.max_ns = self.max_ns.max(ns);
    }
    /// The `p` quantile (us); the maximum (`p >= 1`) exactly.
    pub fn quantile_us(&self, p: f64) -> f64 {
        if self.h.is_empty() {
            return 0.0;
        }
        if p >= 1.0 {
            return self.max_ns as f64 / 1e3;
        }
        (self.h.value_at_quantile(p) as f64 / 1e3).min(self.max_ns as f64 / 1e3)
    }
}

/// The statistics of a run, accumulated row by row in memory that does not grow with the
/// run: the tracking errors over `t >= transient`, the torques, the tick times, clipping
/// and the poses' unit norm. [`summarize`] and the simulation both fold rows through it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunStats {
    pub transient: f64,
    orient: Moments,
    pos: Moments,
    max_orient: f64,
    max_pos: f64,
    /// Per joint, over the window (the paper's Fig 5).
    tau_window: Vec<Moments>,
    tau_sq_sum: f64,
    tau_count: usize,
    ticks: TickHistogram,
    rows: usize,
    clipped_rows: usize,
    bound_rows: usize,
    max_torque_ratio: f64,
    min_scale: f64,
    scale_sum: f64,
    max_pose_norm_err: f64,
}

impl RunStats {
    pub fn new(transient: f64, joints: usize) -> Self {
        Self {
            transient,
            orient: Moments::default(),
            pos: Moments::default(),
            max_orient: 0.0,
            max_pos: 0.0,
            tau_window: vec![Moments::default(); joints],
            tau_sq_sum: 0.0,
            tau_count: 0,
            ticks: TickHistogram::default(),
            rows: 0,
            clipped_rows: 0,
            bound_rows: 0,
            max_torque_ratio: 0.0,
            min_scale: 1.0,
            scale_sum: 0.0,
            max_pose_norm_err: 0.0,
        }
    }

    pub fn push(&mut self, r: &Row) {
        self.rows += 1;
        if r.t >= self.transient - 1e-9 {
            self.orient.push(r.e_orient);
            self.pos.push(r.e_pos);
            self.max_orient = self.max_orient.max(r.e_orient);
            self.max_pos = self.max_pos.max(r.e_pos);
            for (m, &t) in self.tau_window.iter_mut().zip(&r.tau) {
                m.push(t);
            }
        }
        self.tau_sq_sum += r.tau.iter().map(|t| t * t).sum::<f64>();
        self.tau_count += r.tau.len();
        self.ticks.push(r.tick_ns);
        self.clipped_rows += usize::from(r.clipped > 0);
        self.bound_rows += usize::from(r.at_bound);
        self.max_torque_ratio = self.max_torque_ratio.max(r.torque_ratio);
        self.min_scale = self.min_scale.min(r.scale);
        self.scale_sum += r.scale;
        self.max_pose_norm_err = self.max_pose_norm_err.max(r.pose_norm_err);
    }

    /// The standard deviation of joint `j`'s torque over the window.
    pub fn torque_std(&self, j: usize) -> f64 {
        self.tau_window.get(j).map_or(f64::NAN, Moments::std)
    }

    pub fn summary(
        &self,
        limit_violations: usize,
        first_limit_violation_s: Option<f64>,
    ) -> Summary {
        Summary {
            rmse_orient_rad: self.orient.rms(),
            std_orient_rad: self.orient.std(),
            rmse_pos_m: self.pos.rms(),
            std_pos_m: self.pos.std(),
            max_orient_rad: self.max_orient,
            max_pos_m: self.max_pos,
            rms_torque_nm: (self.tau_sq_sum / self.tau_count.max(1) as f64).sqrt(),
            tick_us_median: self.ticks.quantile_us(0.5),
            tick_us_p99: self.ticks.quantile_us(0.99),
            tick_us_max: self.ticks.quantile_us(1.0),
            clipped_fraction: self.clipped_rows as f64 / self.rows.max(1) as f64,
            ticks_at_bound: self.bound_rows as f64 / self.rows.max(1) as f64,
            max_torque_ratio: self.max_torque_ratio,
            min_scale: self.min_scale,
            mean_scale: if self.rows == 0 {
                1.0
            } else {
                self.scale_sum / self.rows as f64
            },
            limit_violation_ticks: limit_violations,
            first_limit_violation_s,
            max_pose_norm_err: self.max_pose_norm_err,
        }
    }
}

impl RunLog {
    /// The statistics over every tick of the run, with its configured transient.
    pub fn summary(&self) -> Summary {
        self.summary_of(&self.stats)
    }

    /// The statistics over `t >= transient`: the ones accumulated over every tick for the
    /// run's own transient, else those of the rows the run kept (all of them for runs of
    /// up to [`KEPT_ROWS`] ticks).
    pub fn stats_for(&self, transient: f64) -> std::borrow::Cow<'_, RunStats> {
        if transient == self.stats.transient {
            return std::borrow::Cow::Borrowed(&self.stats);
        }
        let n = self.rows.first().map_or(0, |r| r.tau.len());
        let mut st = RunStats::new(transient, n);
        self.rows.iter().for_each(|r| st.push(r));
        std::borrow::Cow::Owned(st)
    }

    fn summary_of(&self, st: &RunStats) -> Summary {
        st.summary(
            self.limit_violations,
            self.first_limit_violation.as_ref().map(|v| v.0),
        )
    }
}

/// The statistics over `t >= transient` ([`RunLog::stats_for`]).
pub fn summarize(log: &RunLog, transient: f64) -> Summary {
    log.summary_of(&log.stats_for(transient))
}

/// A run's statistics (`Summary`'s keys) or its error (`error`) into a JSON object.
pub fn insert_result(
    o: &mut serde_json::Map<String, serde_json::Value>,
    r: &Result<Summary, String>,
) {
    match r {
        Ok(x) => {
            if let Ok(serde_json::Value::Object(stats)) = serde_json::to_value(x) {
                o.extend(stats);
            }
        }
        Err(e) => {
            o.insert("error".into(), e.clone().into());
        }
    }
}
