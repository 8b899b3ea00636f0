//! The authors' hardware logs (`../shared/paper-data`, not shipped: they carry no
//! licence): reading them, Table 1 by their recipe (`e_p = |p_desired - p_current|`,
//! `e_o = 2 acos |w|` of `q_desired q_current*`, RMSE and population standard deviation
//! over the samples with `time >= 2 s`), and the comparison of a simulated experiment's
//! desired trajectory with the logged one.

use crate::experiment::{rmse_std, Setup};
use anyhow::{anyhow, Context, Result};
use std::path::Path;
use udq_runtime::algebra::{Quat, UnitDualQuat, Vec3};
use udq_runtime::control::tracking_errors;

/// One logged sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogSample {
    pub t: f64,
    pub p_c: [f64; 3],
    /// `(w, x, y, z)`.
    pub q_c: [f64; 4],
    pub p_d: [f64; 3],
    pub q_d: [f64; 4],
    /// End-effector point linear and angular velocity, measured and desired (base
    /// frame); zero when the log has no velocity columns.
    pub v_c: [f64; 3],
    pub w_c: [f64; 3],
    pub v_d: [f64; 3],
    pub w_d: [f64; 3],
}

impl LogSample {
    /// `|p_d - p_c|` (m) and `2 acos |w|` of `q_d q_c*` (rad), the recipe of Table 1.
    pub fn errors(&self) -> (f64, f64) {
        let d: Vec<f64> = (0..3).map(|k| self.p_d[k] - self.p_c[k]).collect();
        let ep = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let qd = Quat::new(self.q_d[0], self.q_d[1], self.q_d[2], self.q_d[3]);
        let qc = Quat::new(self.q_c[0], self.q_c[1], self.q_c[2], self.q_c[3]);
        let w = qd.dot(qc); // the scalar part of q_d q_c*
        (ep, 2.0 * w.abs().min(1.0).acos())
    }
    /// `|v_d - v_c|` (m/s) and `|w_d - w_c|` (rad/s).
    pub fn velocity_errors(&self) -> (f64, f64) {
        let n = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        (n(self.v_d, self.v_c), n(self.w_d, self.w_c))
    }
}

/// A whole log.
#[derive(Clone, Debug, PartialEq)]
pub struct HardwareLog {
    pub samples: Vec<LogSample>,
}

const POSE_COLUMNS: [&str; 15] = [
    "time",
    "x_current",
    "y_current",
    "z_current",
    "qw_current",
    "qx_current",
    "qy_current",
    "qz_current",
    "x_desired",
    "y_desired",
    "z_desired",
    "qw_desired",
    "qx_desired",
    "qy_desired",
    "qz_desired",
];

const VELOCITY_COLUMNS: [&str; 12] = [
    "x_curr_transVel",
    "y_curr_transVel",
    "z_curr_transVel",
    "x_curr_rotVel",
    "y_curr_rotVel",
    "z_curr_rotVel",
    "x_des_transVel",
    "y_des_transVel",
    "z_des_transVel",
    "x_des_rotVel",
    "y_des_rotVel",
    "z_des_rotVel",
];

/// Reads one log (CSV with a header, read by the `csv` crate: quoted fields, blank lines
/// and rows that end with a comma are fine). The pose columns are required; the velocity
/// columns are read when all of them are there.
pub fn parse_log(text: &str) -> Result<HardwareLog> {
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .context("the log's header")?
        .iter()
        .map(str::to_string)
        .collect();
    if header.iter().all(String::is_empty) {
        return Err(anyhow!("empty log"));
    }
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| anyhow!("the log has no column '{name}'"))
    };
    let pose: Vec<usize> = POSE_COLUMNS
        .iter()
        .map(|n| col(n))
        .collect::<Result<_, _>>()?;
    let vel: Option<Vec<usize>> = VELOCITY_COLUMNS.iter().map(|n| col(n).ok()).collect();
    let mut samples = Vec::new();
    for record in reader.records() {
        let f = record.context("the log")?;
        let line = f.position().map_or(0, |p| p.line());
        let num = |i: usize| {
            f.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow!("row {line}: column '{}' is not a finite number", header[i]))
        };
        let v: Vec<f64> = pose.iter().map(|&i| num(i)).collect::<Result<_, _>>()?;
        let w: Vec<f64> = match &vel {
            Some(idx) => idx.iter().map(|&i| num(i)).collect::<Result<_, _>>()?,
            None => vec![0.0; 12],
        };
        let a3 = |s: &[f64]| [s[0], s[1], s[2]];
        samples.push(LogSample {
            t: v[0],
            p_c: a3(&v[1..4]),
            q_c: [v[4], v[5], v[6], v[7]],
            p_d: a3(&v[8..11]),
            q_d: [v[11], v[12], v[13], v[14]],
            v_c: a3(&w[0..3]),
            w_c: a3(&w[3..6]),
            v_d: a3(&w[6..9]),
            w_d: a3(&w[9..12]),
        });
    }
    if samples.is_empty() {
        return Err(anyhow!("the log has no samples"));
    }
    Ok(HardwareLog { samples })
}

/// The statistics of one log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogStats {
    pub samples: usize,
    pub rmse_orient_rad: f64,
    pub std_orient_rad: f64,
    pub rmse_pos_m: f64,
    pub std_pos_m: f64,
}

impl HardwareLog {
    /// Table 1's statistics over `t >= transient`.
    pub fn stats(&self, transient: f64) -> Result<LogStats> {
        let (ep, eo): (Vec<f64>, Vec<f64>) = self
            .samples
            .iter()
            .filter(|s| s.t >= transient)
            .map(LogSample::errors)
            .unzip();
        if ep.is_empty() {
            return Err(anyhow!("no samples with time >= {transient} s"));
        }
        let (ro, so) = rmse_std(&eo);
        let (rp, sp) = rmse_std(&ep);
        Ok(LogStats {
            samples: ep.len(),
            rmse_orient_rad: ro,
            std_orient_rad: so,
            rmse_pos_m: rp,
            std_pos_m: sp,
        })
    }
}

/// Reads one log and takes Table 1's statistics over `t >= transient`.
pub fn log_stats(text: &str, transient: f64) -> Result<LogStats> {
    parse_log(text)?.stats(transient)
}

/// Reads a log file.
pub fn read_log(path: &Path) -> Result<HardwareLog> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_log(&text).with_context(|| format!("{}", path.display()))
}

/// How far the experiment's desired trajectory is from a log's desired pose: the largest
/// position (m) and orientation (rad) difference over every logged sample, and the time
/// of the largest orientation difference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesiredCheck {
    pub samples: usize,
    pub max_pos_m: f64,
    pub max_orient_rad: f64,
    pub worst_t: f64,
}

pub fn check_desired(setup: &Setup, log: &HardwareLog) -> DesiredCheck {
    let mut c = DesiredCheck {
        samples: 0,
        max_pos_m: 0.0,
        max_orient_rad: 0.0,
        worst_t: 0.0,
    };
    for s in &log.samples {
        let q = s.q_d;
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        let logged = UnitDualQuat::from_rotation_translation(
            Quat::new(q[0] / n, q[1] / n, q[2] / n, q[3] / n),
            Vec3::from_f64(s.p_d),
        );
        let (ep, eo) = tracking_errors(&logged, &setup.trajectory.sample(s.t).pose);
        c.samples += 1;
        c.max_pos_m = c.max_pos_m.max(ep);
        if eo > c.max_orient_rad {
            c.max_orient_rad = eo;
            c.worst_t = s.t;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        POSE_COLUMNS.join(",")
    }

    fn row(t: f64) -> String {
        let mut v = vec![format!("{t}")];
        v.extend(["0.1", "0.2", "0.3", "1", "0", "0", "0"].map(String::from));
        v.extend(["0.1", "0.25", "0.3", "1", "0", "0", "0"].map(String::from));
        v.join(",")
    }

    #[test]
    fn a_log_with_blank_lines_trailing_commas_and_spaces_reads() {
        // the authors' files end rows with a comma; a quoted header field and padding
        // are what a spreadsheet writes
        let text = format!(
            "{},\n{},\n\n {} ,\n",
            header().replacen("time", "\"time\"", 1),
            row(0.0),
            row(0.005)
        );
        let log = parse_log(&text).unwrap();
        assert_eq!(log.samples.len(), 2);
        assert_eq!(log.samples[1].t, 0.005);
        assert_eq!(log.samples[0].p_d, [0.1, 0.25, 0.3]);
        assert_eq!(log.samples[0].q_c, [1.0, 0.0, 0.0, 0.0]);
        // no velocity columns: zeros
        assert_eq!(log.samples[0].v_c, [0.0; 3]);
    }

    #[test]
    fn a_bad_log_names_the_row_and_the_column() {
        let text = format!(
            "{}\n{}\n{}\n",
            header(),
            row(0.0),
            row(0.005).replace("0.25", "nan")
        );
        let e = parse_log(&text).unwrap_err();
        assert_eq!(
            e.to_string(),
            "row 3: column 'y_desired' is not a finite number"
        );
        let text = format!(
            "{}\n{}\n",
            header().replace("qz_desired", "qz_des"),
            row(0.0)
        );
        assert_eq!(
            parse_log(&text).unwrap_err().to_string(),
            "the log has no column 'qz_desired'"
        );
        assert_eq!(parse_log("").unwrap_err().to_string(), "empty log");
    }
}
