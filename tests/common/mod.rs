//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use udq::codegen::Manifest;
use udq::runtime::ChainModel;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn manifest() -> Manifest {
    Manifest::load(repo().join("robots/robots.toml")).expect("bundled manifest loads")
}

/// Every robot of the bundled manifest, loaded.
pub fn manifest_models() -> Vec<(String, ChainModel)> {
    let m = manifest();
    m.robots
        .iter()
        .map(|e| {
            (
                e.name.clone(),
                m.load_model(e).expect("bundled robot loads"),
            )
        })
        .collect()
}

pub fn model(name: &str) -> ChainModel {
    let m = manifest();
    m.load_model(m.get(name).expect("robot in manifest"))
        .unwrap()
}

/// The runtime's seeded generator, with the test helpers on top.
pub struct Rng(pub udq::runtime::sim::Rng);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(udq::runtime::sim::Rng::new(seed))
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.range(lo, hi)
    }
    /// A random state: q within the joint limits (continuous: [-pi, pi]), qd, qdd in
    /// [-1, 1].
    pub fn state(&mut self, m: &ChainModel) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let q = udq::runtime::sim::random_configuration(
            &udq::runtime::GenericChain::new(m.clone()),
            &mut self.0,
        );
        let n = m.dof();
        let qd = (0..n).map(|_| self.uniform(-1.0, 1.0)).collect();
        let qdd = (0..n).map(|_| self.uniform(-1.0, 1.0)).collect();
        (q, qd, qdd)
    }
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
