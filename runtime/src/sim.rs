//! The simulated plant: forward dynamics of a chain integrated with RK4, with
//! optional model error, joint friction, encoder noise and actuation delay, so that a
//! controller built on the nominal model meets a robot that is not quite that model.

use crate::algebra::{RigidInertia, Sym3};
use crate::generic::GenericChain;
use crate::interface::{EvalError, Kinodynamics};
use crate::model::ChainModel;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng};
use rand_xoshiro::SplitMix64;

/// A small deterministic generator, so runs are reproducible from a seed: splitmix64
/// (rust-random's `rand_xoshiro::SplitMix64`, seeded with the seed as its state), uniform
/// numbers from its top 53 bits, normal ones by Box-Muller.
///
/// (`rand_distr`'s normal sampler is a ziggurat: another stream of noise for the same
/// seed, and so other figures in every table that a perturbed plant makes. Box-Muller
/// over the same bits keeps them.)
#[derive(Clone, Debug)]
pub struct Rng {
    bits: SplitMix64,
    spare: Option<f64>,
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self {
            bits: SplitMix64::seed_from_u64(seed),
            spare: None,
        }
    }
    pub fn next_u64(&mut self) -> u64 {
        self.bits.next_u64()
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1 = (1.0 - self.uniform()).max(1e-300);
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The default actuator lag (s).
pub const ACTUATOR_LAG: f64 = 0.015;

/// Joint positions drawn uniformly within the joint limits (continuous joints in
/// [-pi, pi]): the sampling rule of the reference data.
pub fn random_configuration(kd: &dyn Kinodynamics, rng: &mut Rng) -> Vec<f64> {
    (0..kd.dof())
        .map(|i| match kd.joint_kind(i) {
            crate::model::JointKind::Continuous => {
                rng.range(-std::f64::consts::PI, std::f64::consts::PI)
            }
            _ => {
                let l = kd.joint_limits(i);
                rng.range(l.lower, l.upper)
            }
        })
        .collect()
}

/// How the simulated robot differs from the controller's model. All of it is seeded.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Each body's mass and inertia scaled by `1 + e`, `e ~ U[-mass_error, mass_error]`
    /// (relative; the centre of mass stays).
    pub mass_error: f64,
    /// Viscous joint friction (N m s / rad, or N s / m).
    pub viscous: f64,
    /// Coulomb joint friction (N m), smoothed as `coulomb tanh(qd / coulomb_velocity)`.
    pub coulomb: f64,
    pub coulomb_velocity: f64,
    /// Standard deviation of the encoder noise on the measured positions (rad).
    pub position_noise: f64,
    /// Standard deviation of the noise on the measured velocities (rad/s).
    pub velocity_noise: f64,
    /// Control ticks between a measurement and the torque it produces taking effect.
    pub delay_ticks: usize,
    /// Time constant (s) of a first-order lag between commanded and delivered joint
    /// torque: the finite torque bandwidth of series-elastic actuators such as Baxter's.
    pub actuator_time_constant: f64,
    pub seed: u64,
    /// The plant compensates gravity itself, as Baxter's firmware does (and the paper's
    /// controller relied on): it adds the gravity torque of its own model, whose masses
    /// differ from the nominal ones by `U[-e, e]`, `e = gravity_compensation_error`, drawn
    /// independently of the plant's. The controller then commands `RNEA - g` of its model
    /// and its effort limits bound that command. Default off.
    pub gravity_compensation: bool,
    pub gravity_compensation_error: f64,
    /// Coulomb friction (N m) of the last three joints (a wrist), where it differs from
    /// `coulomb`; `None` (the default): `coulomb` everywhere.
    pub coulomb_wrist: Option<f64>,
    /// An unmodelled point mass (kg) at the tip frame's origin, carried by the plant only
    /// (a gripper or tool the URDF and the gravity compensation do not know). Default 0.
    pub payload_mass: f64,
}

impl Default for PlantConfig {
    /// The default plant: 10 % mass / inertia error, 0.7 N m s/rad viscous friction (the
    /// `damping` of Baxter's URDF), 0.3 N m Coulomb friction, 2e-4 rad encoder noise
    /// (Baxter's 14-bit encoders resolve 3.8e-4 rad), 5e-3 rad/s velocity noise, one tick
    /// of delay, and a 15 ms torque lag.
    fn default() -> Self {
        Self {
            mass_error: 0.10,
            viscous: 0.7,
            coulomb: 0.3,
            coulomb_velocity: 0.01,
            position_noise: 2e-4,
            velocity_noise: 5e-3,
            delay_ticks: 1,
            actuator_time_constant: ACTUATOR_LAG,
            seed: 2020,
            gravity_compensation: false,
            gravity_compensation_error: 0.05,
            payload_mass: 0.0,
            coulomb_wrist: None,
        }
    }
}

impl PlantConfig {
    /// The plant is exactly the model: no error, friction, noise or delay.
    pub fn ideal() -> Self {
        Self {
            mass_error: 0.0,
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_velocity: 0.01,
            position_noise: 0.0,
            velocity_noise: 0.0,
            delay_ticks: 0,
            actuator_time_constant: 0.0,
            seed: 0,
            gravity_compensation: false,
            gravity_compensation_error: 0.0,
            payload_mass: 0.0,
            coulomb_wrist: None,
        }
    }
    pub fn is_ideal(&self) -> bool {
        self.mass_error == 0.0
            && self.viscous == 0.0
            && self.coulomb == 0.0
            && self.position_noise == 0.0
            && self.velocity_noise == 0.0
            && self.delay_ticks == 0
            && self.actuator_time_constant == 0.0
            && (!self.gravity_compensation || self.gravity_compensation_error == 0.0)
            && self.payload_mass == 0.0
            && self.coulomb_wrist.unwrap_or(0.0) == 0.0
    }
}

/// Why the simulation stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("the simulated state is not finite at tick {tick} (t = {time:.4} s): the closed loop diverged")]
    NonFinite { tick: usize, time: f64 },
    /// The plant's forward dynamics (or its firmware's gravity model) refused the state;
    /// `source` says why.
    #[error("forward dynamics failed at tick {tick}: {source}")]
    Dynamics {
        tick: usize,
        #[source]
        source: EvalError,
    },
}

/// Scales each body's mass and inertia by `1 + e`, `e ~ U[-error, error]` drawn from `rng`
/// (the centre of mass stays).
fn scale_inertias(model: &mut ChainModel, error: f64, rng: &mut Rng) {
    for j in &mut model.params.joints {
        let s = 1.0 + error * (2.0 * rng.uniform() - 1.0);
        j.inertia = j.inertia.map(|v| v * s);
    }
}

/// The simulated robot.
pub struct Plant {
    chain: GenericChain,
    /// The plant's own gravity compensation (its own model), if it has one.
    firmware: Option<GenericChain>,
    gravity: Vec<f64>,
    pub config: PlantConfig,
    rng: Rng,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The torque the actuators deliver (lags the command).
    pub tau_delivered: Option<Vec<f64>>,
}

impl Plant {
    /// A plant from the controller's nominal model, perturbed as `config` says.
    pub fn new(nominal: &ChainModel, config: PlantConfig, q0: &[f64]) -> Self {
        let mut rng = Rng::new(config.seed);
        let mut model = nominal.clone();
        scale_inertias(&mut model, config.mass_error, &mut rng);
        if config.payload_mass != 0.0 {
            let tip = model.params.tip.trans;
            if let Some(last) = model.params.joints.last_mut() {
                let point = RigidInertia::from_com(config.payload_mass, tip, Sym3::zeros());
                last.inertia = last.inertia.add(&point);
            }
        }
        let firmware = config.gravity_compensation.then(|| {
            let mut fw_rng = Rng::new(config.seed ^ 0x6772_6176_6974_7900);
            let mut fw = nominal.clone();
            scale_inertias(&mut fw, config.gravity_compensation_error, &mut fw_rng);
            GenericChain::new(fw)
        });
        Self {
            chain: GenericChain::new(model),
            firmware,
            gravity: vec![0.0; q0.len()],
            config,
            rng,
            q: q0.to_vec(),
            qd: vec![0.0; q0.len()],
            tau_delivered: None,
        }
    }

    /// What the encoders report.
    pub fn measure(&mut self) -> (Vec<f64>, Vec<f64>) {
        let (pn, vn) = (self.config.position_noise, self.config.velocity_noise);
        let q = self.q.iter().map(|v| v + pn * self.rng.normal()).collect();
        let qd = self.qd.iter().map(|v| v + vn * self.rng.normal()).collect();
        (q, qd)
    }

    fn acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        if let Some(fw) = &mut self.firmware {
            fw.gravity(q, &mut self.gravity)?;
        }
        let c = &self.config;
        let n = tau.len();
        let net: Vec<f64> = tau
            .iter()
            .zip(qd)
            .zip(&self.gravity)
            .enumerate()
            .map(|(i, ((t, v), g))| {
                let coulomb = match c.coulomb_wrist {
                    Some(w) if i + 3 >= n => w,
                    _ => c.coulomb,
                };
                t + g - c.viscous * v - coulomb * (v / c.coulomb_velocity).tanh()
            })
            .collect();
        self.chain.aba(q, qd, &net, out)
    }

    /// Advances the state by `dt` under constant torque `tau`, in `substeps` RK4 steps.
    pub fn step(
        &mut self,
        tau: &[f64],
        dt: f64,
        substeps: usize,
        tick: usize,
        time: f64,
    ) -> Result<(), SimError> {
        let n = self.q.len();
        let h = dt / substeps as f64;
        let err = |source| SimError::Dynamics { tick, source };
        let (mut k1, mut k2, mut k3, mut k4) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let lag = self.config.actuator_time_constant;
        let mut delivered = self.tau_delivered.take().unwrap_or_else(|| tau.to_vec());
        let alpha = if lag > 0.0 {
            1.0 - (-h / lag).exp()
        } else {
            1.0
        };
        for _ in 0..substeps {
            for (d, t) in delivered.iter_mut().zip(tau) {
                *d += alpha * (t - *d);
            }
            let tau = &delivered[..];
            let (q, qd) = (self.q.clone(), self.qd.clone());
            if !q.iter().chain(&qd).all(|v| v.is_finite()) {
                return Err(SimError::NonFinite { tick, time });
            }
            self.acceleration(&q, &qd, tau, &mut k1).map_err(err)?;
            let q2: Vec<f64> = (0..n).map(|i| q[i] + 0.5 * h * qd[i]).collect();
            let v2: Vec<f64> = (0..n).map(|i| qd[i] + 0.5 * h * k1[i]).collect();
            self.acceleration(&q2, &v2, tau, &mut k2).map_err(err)?;
            let q3: Vec<f64> = (0..n).map(|i| q[i] + 0.5 * h * v2[i]).collect();
            let v3: Vec<f64> = (0..n).map(|i| qd[i] + 0.5 * h * k2[i]).collect();
            self.acceleration(&q3, &v3, tau, &mut k3).map_err(err)?;
            let q4: Vec<f64> = (0..n).map(|i| q[i] + h * v3[i]).collect();
            let v4: Vec<f64> = (0..n).map(|i| qd[i] + h * k3[i]).collect();
            self.acceleration(&q4, &v4, tau, &mut k4).map_err(err)?;
            for i in 0..n {
                self.q[i] = q[i] + h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                self.qd[i] = qd[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        self.tau_delivered = Some(delivered);
        if !self.q.iter().chain(&self.qd).all(|v| v.is_finite()) {
            return Err(SimError::NonFinite { tick, time });
        }
        Ok(())
    }
}

#[cfg(test)]
mod rng_tests {
    use super::Rng;

    #[test]
    fn the_generator_is_splitmix64() {
        // the published splitmix64 outputs for the seed 1234567 (Vigna's splitmix64.c)
        let mut r = Rng::new(1234567);
        let v: Vec<u64> = (0..5).map(|_| r.next_u64()).collect();
        assert_eq!(
            v,
            [
                6457827717110365317,
                3203168211198807973,
                9817491932198370423,
                4593380528125082431,
                16408922859458223821
            ]
        );
        // uniform in [0, 1) from the top 53 bits, normal with mean 0 and variance 1
        let mut r = Rng::new(7);
        let u: Vec<f64> = (0..20000).map(|_| r.uniform()).collect();
        assert!(u.iter().all(|x| (0.0..1.0).contains(x)));
        let n: Vec<f64> = (0..20000).map(|_| r.normal()).collect();
        let mean = n.iter().sum::<f64>() / n.len() as f64;
        let var = n.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.03,
            "{mean} {var}"
        );
    }
}
