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

/// A serial chain of `n` revolute joints with axes cycling through x, y, z and small
/// offsets and rotated inertial frames.
pub fn long_chain(n: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        let _ = writeln!(
            s,
            r#"<link name="l{i}"><inertial><origin xyz="0.001 0 0.005" rpy="0.1 0.2 0.3"/><mass value="0.05"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="4e-5"/></inertial></link>
<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/><origin xyz="0 0.0005 0.01" rpy="0 0 0.01"/><axis xyz="{ax}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
            p = i - 1,
            ax = ["1 0 0", "0 1 0", "0 0 1"][i % 3],
        );
    }
    s.push_str("</robot>\n");
    s
}

/// Runs a command, asserts that it succeeded (printing its output if not), returns its
/// stdout.
pub fn run_ok(cmd: &mut std::process::Command) -> String {
    let o = cmd.output().expect("the command runs");
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// A hand-written arm, world to tool: a turntable about z, a slide along x and an elbow
/// about a tilted axis, with a fixed camera on the slider and inertial frames rotated off
/// the link frames (`tests/swap_urdf.rs` builds code for it; `tests/derivatives.rs` runs
/// ABA on it).
pub const MY_ARM: &str = r#"<?xml version="1.0"?>
<robot name="my_arm">
  <link name="world"/>
  <link name="base"><inertial><mass value="3"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="turntable">
    <inertial><origin xyz="0.02 0.01 0.05" rpy="0.3 -0.2 0.9"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0005" izz="0.025"/></inertial>
  </link>
  <link name="slider">
    <inertial><origin xyz="0.1 0 0.02" rpy="1.2 0.4 -0.7"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0.0002" iyy="0.006" iyz="0" izz="0.005"/></inertial>
  </link>
  <link name="forearm">
    <inertial><origin xyz="0 0 0.15" rpy="0 0.5 0"/><mass value="0.6"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0008"/></inertial>
  </link>
  <link name="camera"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="tool"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.5"/></joint>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="turntable"/><origin xyz="0 0 0.1" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit effort="20" velocity="2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="turntable"/><child link="slider"/><origin xyz="0.05 0 0.2" rpy="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.3" effort="50" velocity="0.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="slider"/><child link="forearm"/><origin xyz="0.2 0 0" rpy="0 0 -0.4"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <joint name="camera_mount" type="fixed"><parent link="slider"/><child link="camera"/><origin xyz="0 0.05 0" rpy="0.2 0 0"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="forearm"/><child link="tool"/><origin xyz="0 0 0.3" rpy="0 1.5707963267948966 0"/></joint>
</robot>
"#;
