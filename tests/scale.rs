//! Scale: the generic path is sized at run time, so a 2000-joint chain and a 20 MB URDF
//! (tens of thousands of links off the base) load and evaluate. Both files are generated
//! here, not committed. No timing is asserted (speed is for the benchmarks); the test
//! checks that the results are right at that size.

mod common;

use std::fmt::Write;
use udq::runtime::algebra::Transform;
use udq::runtime::kinematics::joint_transform;
use udq::runtime::model::{chain_from_urdf_str, transform_to_udq};
use udq::runtime::{GenericChain, Kinodynamics};

#[test]
fn a_2000_joint_chain_loads_and_evaluates() {
    let n = 2000;
    let m = chain_from_urdf_str(&common::long_chain(n), "l0", &format!("l{n}")).unwrap();
    assert_eq!(m.dof(), n);
    let mut rng = common::Rng::new(7);
    let q: Vec<f64> = (0..n).map(|_| rng.uniform(-0.05, 0.05)).collect();
    let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-0.1, 0.1)).collect();
    let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-0.1, 0.1)).collect();
    let mut c = GenericChain::new(m.clone());

    // FK as a product of screw displacements (eq 18) equals the product of local joint
    // transforms (an independent path through the same constants).
    let x = c.fk(&q).unwrap();
    let mut t = Transform::identity();
    for (j, &qi) in m.params.joints.iter().zip(&q) {
        t = t.compose(&joint_transform(j, qi));
    }
    let t = t.compose(&m.params.tip);
    let y = transform_to_udq(&t);
    let s = if x.rotation().dot(y.rotation()) < 0.0 {
        -1.0
    } else {
        1.0
    };
    assert!(common::max_abs_diff(&x.to_array().map(|e| e * s), &y.to_array()) < 1e-10);

    // RNEA = M qdd + h, and ABA inverts RNEA, at n = 2000.
    let (mut tau, mut h, mut mm) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
    c.rnea(&q, &qd, &qdd, &mut tau).unwrap();
    c.nonlinear(&q, &qd, &mut h).unwrap();
    c.mass_matrix(&q, &mut mm).unwrap();
    let scale = tau.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(scale > 1.0, "the test chain carries load ({scale})");
    for i in (0..n).step_by(97) {
        let mq: f64 = (0..n).map(|j| mm[i * n + j] * qdd[j]).sum();
        assert!((tau[i] - mq - h[i]).abs() < 1e-9 * scale, "joint {i}");
    }
    let mut acc = vec![0.0; n];
    c.aba(&q, &qd, &tau, &mut acc).unwrap();
    let mut back = vec![0.0; n];
    c.rnea(&q, &qd, &acc, &mut back).unwrap();
    assert!(common::max_abs_diff(&back, &tau) < 1e-8 * scale);
    let mut jac = vec![0.0; 6 * n];
    c.jacobian(&q, &mut jac).unwrap();
    assert!(jac.iter().all(|v| v.is_finite()));
}

/// The UR5 arm with `extra` irrelevant links hung off its fixed root (`world`), each with a
/// visual mesh and an inertial, until the file passes `bytes`.
fn cluttered_ur5(bytes: usize) -> (String, usize) {
    let ur5 = std::fs::read_to_string(common::repo().join("robots/ur5.urdf")).unwrap();
    let end = ur5.rfind("</robot>").unwrap();
    let mut s = String::with_capacity(bytes + ur5.len());
    s.push_str(&ur5[..end]);
    let mut k = 0;
    while s.len() < bytes {
        let _ = write!(
            s,
            r#"<link name="clutter_{k}"><visual><origin xyz="{k}.5 0 0" rpy="0 0 0"/><geometry><mesh filename="package://clutter/meshes/part_{k}.dae" scale="1 1 1"/></geometry><material name="grey_{k}"><color rgba="0.5 0.5 0.5 1"/></material></visual><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="clutter_joint_{k}" type="fixed"><parent link="world"/><child link="clutter_{k}"/><origin xyz="{k} 0 0"/></joint>
"#
        );
        k += 1;
    }
    s.push_str("</robot>\n");
    (s, k)
}

#[test]
fn a_20_mb_urdf_with_thousands_of_irrelevant_links() {
    let (text, extra) = cluttered_ur5(20 << 20);
    assert!(
        text.len() >= 20 << 20 && extra > 10_000,
        "{} bytes, {extra} links",
        text.len()
    );
    let big = chain_from_urdf_str(&text, "base_link", "tool0").unwrap();
    let small = common::model("ur5");
    assert_eq!(big.params, small.params, "the clutter changes no parameter");
    assert_eq!(
        big.links_fixed_to_base.len(),
        small.links_fixed_to_base.len()
    );
    let mut c = GenericChain::new(big);
    let q = [0.1, -0.4, 0.8, 0.2, -0.3, 0.5];
    let mut tau = [0.0; 6];
    c.rnea(&q, &[0.1; 6], &[0.2; 6], &mut tau).unwrap();
    let mut tau_small = [0.0; 6];
    GenericChain::new(small)
        .rnea(&q, &[0.1; 6], &[0.2; 6], &mut tau_small)
        .unwrap();
    assert_eq!(tau, tau_small);
}
