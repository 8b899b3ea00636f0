//! `udq calibrate`: fits the simulated plant's free parameters to one hardware log (the
//! coupled run) by minimising the difference between the simulated and the logged error
//! curves, then predicts the other logs' Table-1 rows with the fitted plant (they are the
//! held-out test: the fit never sees them).

use crate::experiment::{self, Backend, RunLog, Setup};
use crate::paper::{HardwareLog, LogStats};
use udq_runtime::control::TaskLaw;
use udq_runtime::sim::PlantConfig;

/// One fitted parameter: its name and range.
pub struct Parameter {
    pub name: &'static str,
    pub range: (f64, f64),
    set: fn(&mut PlantConfig, f64),
    get: fn(&PlantConfig) -> f64,
}

/// The parameters the fit moves, with their search ranges. Everything else of the plant
/// (noise, delay, gravity compensation on or off, the seed) stays as the experiment
/// says.
pub const PARAMETERS: [Parameter; 7] = [
    Parameter {
        name: "actuator_time_constant",
        range: (0.0, 0.08),
        set: |p, v| p.actuator_time_constant = v,
        get: |p| p.actuator_time_constant,
    },
    Parameter {
        name: "viscous",
        range: (0.0, 10.0),
        set: |p, v| p.viscous = v,
        get: |p| p.viscous,
    },
    Parameter {
        name: "coulomb",
        range: (0.0, 2.0),
        set: |p, v| p.coulomb = v,
        get: |p| p.coulomb,
    },
    Parameter {
        name: "coulomb_wrist",
        range: (0.0, 2.0),
        set: |p, v| p.coulomb_wrist = Some(v),
        get: |p| p.coulomb_wrist.unwrap_or(p.coulomb),
    },
    Parameter {
        name: "mass_error",
        range: (0.0, 0.3),
        set: |p, v| p.mass_error = v,
        get: |p| p.mass_error,
    },
    Parameter {
        name: "gravity_compensation_error",
        range: (0.0, 0.3),
        set: |p, v| p.gravity_compensation_error = v,
        get: |p| p.gravity_compensation_error,
    },
    Parameter {
        name: "payload_mass",
        range: (0.0, 3.0),
        set: |p, v| p.payload_mass = v,
        get: |p| p.payload_mass,
    },
];

impl Parameter {
    /// Its value in a plant.
    pub fn value(&self, p: &PlantConfig) -> f64 {
        (self.get)(p)
    }
}

/// The plant at the normalised point `x` (each coordinate clamped to [0, 1]).
pub fn plant_at(base: &PlantConfig, x: &[f64]) -> PlantConfig {
    let mut p = base.clone();
    for (par, &v) in PARAMETERS.iter().zip(x) {
        let (lo, hi) = par.range;
        (par.set)(&mut p, lo + (hi - lo) * v.clamp(0.0, 1.0));
    }
    p
}

/// The normalised point of a plant.
pub fn point_of(p: &PlantConfig) -> Vec<f64> {
    PARAMETERS
        .iter()
        .map(|par| {
            let (lo, hi) = par.range;
            (((par.get)(p) - lo) / (hi - lo)).clamp(0.0, 1.0)
        })
        .collect()
}

/// The error curves of a simulated run at the logged time stamps (linear interpolation
/// of the 200 Hz run), up to the end of the run.
fn sim_at(log: &RunLog, t: f64) -> Option<(f64, f64)> {
    let rows = &log.rows;
    let dt = rows.get(1)?.t - rows[0].t;
    let k = (t - rows[0].t) / dt;
    if k.is_nan() || k < 0.0 || k > (rows.len() - 1) as f64 {
        return None;
    }
    let i = (k.floor() as usize).min(rows.len() - 2);
    let a = k - i as f64;
    let (r0, r1) = (&rows[i], &rows[i + 1]);
    Some((
        r0.e_pos + a * (r1.e_pos - r0.e_pos),
        r0.e_orient + a * (r1.e_orient - r0.e_orient),
    ))
}

/// The misfit of a simulated run to a log: the root mean square over the logged samples
/// of the position and orientation error differences, each divided by the log's RMS
/// error (so that both count alike).
pub fn misfit(sim: &RunLog, hw: &HardwareLog) -> f64 {
    let errs: Vec<(f64, f64, f64)> = hw
        .samples
        .iter()
        .map(|s| {
            let (p, o) = s.errors();
            (s.t, p, o)
        })
        .collect();
    let rms = |f: fn(&(f64, f64, f64)) -> f64| {
        (errs.iter().map(|e| f(e).powi(2)).sum::<f64>() / errs.len().max(1) as f64).sqrt()
    };
    let (sp, so) = (rms(|e| e.1).max(1e-9), rms(|e| e.2).max(1e-9));
    let mut sum = 0.0;
    let mut n = 0usize;
    for &(t, p, o) in &errs {
        if let Some((ps, os)) = sim_at(sim, t) {
            sum += ((ps - p) / sp).powi(2) + ((os - o) / so).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        return f64::INFINITY;
    }
    (sum / n as f64).sqrt()
}

/// The cost of a plant: the misfit of the law's run on it (infinite when the run
/// fails).
pub fn cost(setup: &Setup, plant: &PlantConfig, law: TaskLaw, hw: &HardwareLog) -> f64 {
    let mut s = setup.clone();
    s.config.plant = plant.clone();
    match experiment::run(&s, "calibrate", law, Backend::Generated) {
        Ok(log) => misfit(&log, hw),
        Err(_) => f64::INFINITY,
    }
}

/// Nelder-Mead on [0, 1]^d (points clamped), from `x0` with initial steps of 0.25,
/// for at most `budget` evaluations of `f`. Returns the best point, its value and the
/// number of evaluations.
pub fn nelder_mead(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    budget: usize,
) -> (Vec<f64>, f64, usize) {
    let d = x0.len();
    let clamp = |x: Vec<f64>| -> Vec<f64> { x.into_iter().map(|v| v.clamp(0.0, 1.0)).collect() };
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(d + 1);
    let x0 = clamp(x0.to_vec());
    let v0 = eval(&x0, &mut evals);
    simplex.push((x0.clone(), v0));
    for i in 0..d {
        let mut x = x0.clone();
        x[i] = if x[i] + 0.25 <= 1.0 {
            x[i] + 0.25
        } else {
            x[i] - 0.25
        };
        let v = eval(&x, &mut evals);
        simplex.push((x, v));
    }
    while evals < budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let spread = simplex[d].1 - simplex[0].1;
        if spread.is_finite() && spread < 1e-4 * simplex[0].1.abs().max(1e-12) {
            break;
        }
        let centroid: Vec<f64> = (0..d)
            .map(|k| simplex[..d].iter().map(|(x, _)| x[k]).sum::<f64>() / d as f64)
            .collect();
        let worst = simplex[d].clone();
        let along = |t: f64| -> Vec<f64> {
            clamp(
                (0..d)
                    .map(|k| centroid[k] + t * (worst.0[k] - centroid[k]))
                    .collect(),
            )
        };
        let xr = along(-1.0);
        let vr = eval(&xr, &mut evals);
        if vr < simplex[0].1 {
            let xe = along(-2.0);
            let ve = eval(&xe, &mut evals);
            simplex[d] = if ve < vr { (xe, ve) } else { (xr, vr) };
        } else if vr < simplex[d - 1].1 {
            simplex[d] = (xr, vr);
        } else {
            let (xc, vc) = if vr < worst.1 {
                let x = along(-0.5);
                let v = eval(&x, &mut evals);
                (x, v)
            } else {
                let x = along(0.5);
                let v = eval(&x, &mut evals);
                (x, v)
            };
            if vc < worst.1.min(vr) {
                simplex[d] = (xc, vc);
            } else {
                // shrink towards the best
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    let x: Vec<f64> = (0..d).map(|k| best[k] + 0.5 * (s.0[k] - best[k])).collect();
                    let v = eval(&x, &mut evals);
                    *s = (x, v);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, v, evals)
}

/// One row of the comparison: a column's logged and simulated Table-1 statistics.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub key: String,
    pub fitted: bool,
    pub hardware: LogStats,
    pub simulated: experiment::Summary,
}

impl Comparison {
    /// `simulated / hardware - 1` of RMSE orient, StD orient, RMSE pos, StD pos.
    pub fn relative(&self) -> [f64; 4] {
        let (h, s) = (&self.hardware, &self.simulated);
        [
            s.rmse_orient_rad / h.rmse_orient_rad - 1.0,
            s.std_orient_rad / h.std_orient_rad - 1.0,
            s.rmse_pos_m / h.rmse_pos_m - 1.0,
            s.std_pos_m / h.std_pos_m - 1.0,
        ]
    }
}

/// The comparison as a table.
pub fn comparison_table(rows: &[Comparison]) -> String {
    let mut s = format!(
        "{:<26}{:>14}{:>14}{:>14}{:>14}\n",
        "", "RMSE orient", "StD orient", "RMSE pos", "StD pos"
    );
    for r in rows {
        let tag = if r.fitted { "fitted" } else { "held out" };
        let h = &r.hardware;
        let m = &r.simulated;
        s.push_str(&format!(
            "{:<26}{:>14.4}{:>14.4}{:>14.5}{:>14.5}\n",
            format!("{} hardware", r.key),
            h.rmse_orient_rad,
            h.std_orient_rad,
            h.rmse_pos_m,
            h.std_pos_m
        ));
        s.push_str(&format!(
            "{:<26}{:>14.4}{:>14.4}{:>14.5}{:>14.5}\n",
            format!("{} sim ({tag})", r.key),
            m.rmse_orient_rad,
            m.std_orient_rad,
            m.rmse_pos_m,
            m.std_pos_m
        ));
        let rel = r.relative();
        s.push_str(&format!(
            "{:<26}{:>13.0}%{:>13.0}%{:>13.0}%{:>13.0}%\n",
            "  sim vs hardware",
            100.0 * rel[0],
            100.0 * rel[1],
            100.0 * rel[2],
            100.0 * rel[3]
        ));
    }
    s
}
