//! Generated code against the generic path on random states: every function of the table
//! ([`FUNCTIONS`]), the largest difference relative to the size of the result.

use crate::cases::CaseInput;
use anyhow::{anyhow, Context, Result};
use udq_runtime::sim::{random_configuration, Rng};
use udq_runtime::{Function, Kinodynamics, FUNCTIONS};

/// The largest norm-wise relative difference of each function over the states.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossCheck {
    pub states: usize,
    pub worst: Vec<(&'static str, f64)>,
}

impl CrossCheck {
    pub fn max(&self) -> f64 {
        self.worst.iter().map(|(_, d)| *d).fold(0.0, f64::max)
    }
}

/// `max |a - b| / max(max |b|, 1e-300)` (1.0 for a shape mismatch, infinity for NaN).
pub fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return 1.0;
    }
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(
            0.0f64,
            |m, x| if x.is_nan() { f64::INFINITY } else { m.max(x) },
        );
    d / scale
}

/// Runs both implementations on `states` random states (q within the limits, continuous
/// joints in [-pi, pi], qd, qdd in [-1, 1], tau in [-5, 5]) from `seed`.
pub fn cross_check(
    a: &mut dyn Kinodynamics,
    b: &mut dyn Kinodynamics,
    states: usize,
    seed: u64,
) -> Result<CrossCheck> {
    let n = a.dof();
    if b.dof() != n {
        return Err(anyhow!("the two chains have {} and {} joints", n, b.dof()));
    }
    for i in 0..n {
        if a.joint_name(i) != b.joint_name(i) {
            return Err(anyhow!(
                "joint {i} is '{}' in one and '{}' in the other",
                a.joint_name(i),
                b.joint_name(i)
            ));
        }
    }
    let mut rng = Rng::new(seed);
    let mut worst = [0.0f64; FUNCTIONS.len()];
    let buffers = |f: &Function| -> Vec<Vec<f64>> { f.output_buffers(n) };
    for _ in 0..states {
        let state = CaseInput {
            q: random_configuration(a, &mut rng),
            qd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
            qdd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
            tau_in: (0..n).map(|_| rng.range(-5.0, 5.0)).collect(),
        };
        for (f, w) in FUNCTIONS.iter().zip(&mut worst) {
            let inputs: Vec<&[f64]> = f.inputs.iter().map(|&k| state.get(k)).collect();
            let eval = |kd: &mut dyn Kinodynamics| -> Result<Vec<f64>> {
                let mut out = buffers(f);
                let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
                kd.eval(f.id, &inputs, &mut refs)
                    .with_context(|| f.name.to_string())?;
                Ok(out.concat())
            };
            let (ra, rb) = (eval(a)?, eval(b)?);
            *w = w.max(relative_difference(&ra, &rb));
        }
    }
    Ok(CrossCheck {
        states,
        worst: FUNCTIONS.iter().map(|f| f.name).zip(worst).collect(),
    })
}
