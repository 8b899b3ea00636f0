//! Mathematical and physical identities on random states of all four manifest robots,
//! and algebraic identities of the UDQ algebra (proptest).

mod common;

use proptest::prelude::*;
use udq::runtime::algebra::{DualQuat, PureDualQuat, Quat, UnitDualQuat, Vec3};
use udq::runtime::dynamics::{kinetic_energy, potential_energy};
use udq::runtime::{ChainModel, GenericChain, JointKind, Kinodynamics, Workspace};

const ROBOTS: [&str; 4] = ["baxter_right", "baxter_left", "panda", "ur5"];

fn models() -> &'static [(String, ChainModel)] {
    static M: std::sync::OnceLock<Vec<(String, ChainModel)>> = std::sync::OnceLock::new();
    M.get_or_init(common::manifest_models)
}

/// A state from unit-interval fractions: q spans the joint range.
fn state(m: &ChainModel, fr: &[f64], qd: &[f64], qdd: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = m.dof();
    let q = m
        .joints
        .iter()
        .zip(fr)
        .map(|(j, f)| {
            let (lo, hi) = match j.kind {
                JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                _ => (j.limits.lower, j.limits.upper),
            };
            lo + f * (hi - lo)
        })
        .collect();
    (q, qd[..n].to_vec(), qdd[..n].to_vec())
}

fn udq_vec(x: &UnitDualQuat<f64>) -> [f64; 8] {
    x.to_array()
}

fn vec8_diff(a: [f64; 8], b: [f64; 8]) -> f64 {
    common::max_abs_diff(&a, &b)
}

fn twist_from_dx(dx: [f64; 8], x: &UnitDualQuat<f64>) -> [f64; 6] {
    // x_dot = 1/2 xi x  =>  xi = 2 x_dot x*
    let xi = DualQuat::from_array(dx) * x.as_dual_quat().conj();
    let a = xi.scale(2.0).to_array();
    [a[1], a[2], a[3], a[5], a[6], a[7]]
}

fn arb_state() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        0..ROBOTS.len(),
        prop::collection::vec(0.0..1.0f64, 7),
        prop::collection::vec(-1.0..1.0f64, 7),
        prop::collection::vec(-1.0..1.0f64, 7),
    )
}

fn arb_udq() -> impl Strategy<Value = UnitDualQuat<f64>> {
    (
        prop::array::uniform3(-1.0..1.0f64),
        -3.2..3.2f64,
        prop::array::uniform3(-2.0..2.0f64),
    )
        .prop_map(|(ax, ang, t)| {
            let a = Vec3::new(ax[0], ax[1], ax[2] + 1e-3);
            let a = a.scale(1.0 / a.norm());
            let (s, c) = (ang / 2.0).sin_cos();
            UnitDualQuat::from_rotation_translation(
                Quat::from_parts(c, a.scale(s)),
                Vec3::new(t[0], t[1], t[2]),
            )
        })
}

fn arb_pure() -> impl Strategy<Value = PureDualQuat<f64>> {
    prop::array::uniform6(-2.0..2.0f64).prop_map(PureDualQuat::from_array)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn fk_is_unit((r, fr, qd, qdd) in arb_state()) {
        let (_, m) = &models()[r];
        let (q, _, _) = state(m, &fr, &qd, &qdd);
        let x = GenericChain::new(m.clone()).fk(&q).unwrap();
        let xx = *x.as_dual_quat() * x.as_dual_quat().conj();
        let id = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        prop_assert!(vec8_diff(xx.to_array(), id) < 1e-14, "{:?}", xx);
        let n = x.as_dual_quat().norm();
        prop_assert!((n.re - 1.0).abs() < 1e-14 && n.du.abs() < 1e-14);
    }

    #[test]
    fn jacobian_matches_finite_differences_of_fk((r, fr, qd, qdd) in arb_state()) {
        let (name, m) = &models()[r];
        let (q, _, _) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let x = c.fk(&q).unwrap();
        let mut jac = vec![0.0; 6 * n];
        c.jacobian(&q, &mut jac).unwrap();
        let h = 1e-6;
        for i in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let (xp, xm) = (udq_vec(&c.fk(&qp).unwrap()), udq_vec(&c.fk(&qm).unwrap()));
            let dx: Vec<f64> = xp.iter().zip(xm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            let fd = twist_from_dx(dx.try_into().unwrap(), &x);
            let d = common::max_abs_diff(&fd, &jac[6 * i..6 * i + 6]);
            prop_assert!(d < 1e-7, "{name} column {i}: {d:e}");
        }
    }

    #[test]
    fn frame_propagation_jacobian_equals_eq_19_21((r, fr, qd, qdd) in arb_state()) {
        use udq::runtime::kinematics::{forward_kinematics, screw_jacobian, screw_jacobian_adjoint};
        use udq::runtime::Twist;
        let (name, m) = &models()[r];
        let (q, _, _) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let (mut a, mut b) = (vec![Twist::zero(); n], vec![Twist::zero(); n]);
        let xa = screw_jacobian(&m.params, &q, &mut a);
        let xb = screw_jacobian_adjoint(&m.params, &q, &mut b);
        let xf = forward_kinematics(&m.params, &q);
        for i in 0..n {
            prop_assert!(common::max_abs_diff(&a[i].to_array(), &b[i].to_array()) < 1e-14, "{name} column {i}");
        }
        let s = if xa.rotation().dot(xb.rotation()) < 0.0 { -1.0 } else { 1.0 };
        prop_assert!(common::max_abs_diff(&xa.to_array().map(|v| v * s), &xb.to_array()) < 1e-14);
        prop_assert_eq!(xb.to_array(), xf.to_array());
    }

    #[test]
    fn jacobian_dot_matches_finite_differences_of_jacobian((r, fr, qd, qdd) in arb_state()) {
        let (name, m) = &models()[r];
        let (q, qd, _) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let mut jdot = vec![0.0; 6 * n];
        c.jacobian_dot(&q, &qd, &mut jdot).unwrap();
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let (mut jp, mut jm) = (vec![0.0; 6 * n], vec![0.0; 6 * n]);
        c.jacobian(&qp, &mut jp).unwrap();
        c.jacobian(&qm, &mut jm).unwrap();
        let fd: Vec<f64> = jp.iter().zip(&jm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let d = common::max_abs_diff(&fd, &jdot);
        prop_assert!(d < 1e-7, "{name}: {d:e}");
        // and J_dot qd is the product
        let jdqd = c.jdot_qd(&q, &qd).unwrap();
        for k in 0..6 {
            let p: f64 = (0..n).map(|i| jdot[6 * i + k] * qd[i]).sum();
            prop_assert!((p - jdqd[k]).abs() < 1e-13);
        }
    }

    #[test]
    fn tip_jacobians_match_finite_differences_of_the_tip_point((r, fr, qd, qdd) in arb_state()) {
        // along q(t) = q + qd t + qdd t^2/2: the tip origin's velocity is the linear rows
        // of J_tip qd, its acceleration those of J_tip qdd + J_tip_dot qd (finite
        // differences of FK); the angular rows are the screw Jacobian's; J_tip_dot is the
        // finite difference of J_tip along qd
        let (name, m) = &models()[r];
        let (q, qd, qdd) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let at = |t: f64| -> Vec<f64> {
            (0..n).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect()
        };
        let h = 1e-4;
        let p0 = c.fk(&q).unwrap().translation();
        let pp = c.fk(&at(h)).unwrap().translation();
        let pm = c.fk(&at(-h)).unwrap().translation();
        let fd_v = (pp - pm).scale(0.5 / h).to_array();
        let fd_a = (pp + pm - p0.scale(2.0)).scale(1.0 / (h * h)).to_array();
        let (mut jt, mut jtd, mut js) = (vec![0.0; 6 * n], vec![0.0; 6 * n], vec![0.0; 6 * n]);
        c.jacobian_tip(&q, &mut jt).unwrap();
        c.jacobian_tip_dot(&q, &qd, &mut jtd).unwrap();
        c.jacobian(&q, &mut js).unwrap();
        let v = udq::runtime::control::twist_of(&jt, &qd).to_array();
        let a: Vec<f64> = (0..6)
            .map(|k| (0..n).map(|i| jt[6 * i + k] * qdd[i] + jtd[6 * i + k] * qd[i]).sum())
            .collect();
        prop_assert!(common::max_abs_diff(&v[3..], &fd_v) < 1e-7, "{name} velocity");
        prop_assert!(common::max_abs_diff(&a[3..], &fd_a) < 2e-5, "{name} acceleration");
        for i in 0..n {
            prop_assert_eq!(&jt[6 * i..6 * i + 3], &js[6 * i..6 * i + 3]);
        }
        let e = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + e * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - e * b).collect();
        let (mut jp, mut jm) = (vec![0.0; 6 * n], vec![0.0; 6 * n]);
        c.jacobian_tip(&qp, &mut jp).unwrap();
        c.jacobian_tip(&qm, &mut jm).unwrap();
        let fd: Vec<f64> = jp.iter().zip(&jm).map(|(a, b)| (a - b) / (2.0 * e)).collect();
        let d = common::max_abs_diff(&fd, &jtd);
        prop_assert!(d < 1e-7, "{name}: {d:e}");
    }

    #[test]
    fn rnea_equals_mass_matrix_times_qdd_plus_h((r, fr, qd, qdd) in arb_state()) {
        let (name, m) = &models()[r];
        let (q, qd, qdd) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let (mut tau, mut mm, mut h, mut g, mut zero_qd) =
            (vec![0.0; n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        c.rnea(&q, &qd, &qdd, &mut tau).unwrap();
        c.mass_matrix(&q, &mut mm).unwrap();
        c.nonlinear(&q, &qd, &mut h).unwrap();
        c.gravity(&q, &mut g).unwrap();
        c.nonlinear(&q, &vec![0.0; n], &mut zero_qd).unwrap();
        for i in 0..n {
            let mq: f64 = (0..n).map(|j| mm[i * n + j] * qdd[j]).sum();
            prop_assert!((tau[i] - mq - h[i]).abs() < 1e-11, "{name} joint {i}");
            prop_assert!((zero_qd[i] - g[i]).abs() < 1e-12);
            for j in 0..n {
                prop_assert_eq!(mm[i * n + j], mm[j * n + i]);
            }
        }
        // M is positive definite: Cholesky succeeds.
        let mat = nalgebra::DMatrix::from_row_slice(n, n, &mm);
        prop_assert!(mat.cholesky().is_some(), "{name}: M not positive definite");
    }

    #[test]
    fn aba_inverts_rnea((r, fr, qd, qdd) in arb_state(), tau_s in prop::collection::vec(-5.0..5.0f64, 7)) {
        let (name, m) = &models()[r];
        let (q, qd, qdd) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let tau_in = &tau_s[..n];
        let (mut acc, mut tau) = (vec![0.0; n], vec![0.0; n]);
        c.aba(&q, &qd, tau_in, &mut acc).unwrap();
        c.rnea(&q, &qd, &acc, &mut tau).unwrap();
        let d = common::max_abs_diff(&tau, tau_in);
        prop_assert!(d < 1e-9, "{name}: rnea(aba(tau)) - tau = {d:e}");
        // and the other way round, relative to |qdd|
        c.rnea(&q, &qd, &qdd, &mut tau).unwrap();
        c.aba(&q, &qd, &tau, &mut acc).unwrap();
        let d = common::max_abs_diff(&acc, &qdd);
        prop_assert!(d < 1e-8, "{name}: aba(rnea(qdd)) - qdd = {d:e}");
    }

    #[test]
    fn power_balance((r, fr, qd, qdd) in arb_state()) {
        // d/dt (T + U) = qd . tau along q(t) = q + qd t + qdd t^2 / 2.
        let (name, m) = &models()[r];
        let (q, qd, qdd) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut ws = Workspace::new(&m.params);
        let mut energy = |t: f64| {
            let qt: Vec<f64> = (0..n).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect();
            let qdt: Vec<f64> = (0..n).map(|i| qd[i] + qdd[i] * t).collect();
            kinetic_energy(&m.params, &mut ws, &qt, &qdt) + potential_energy(&m.params, &qt)
        };
        let h = 1e-4;
        let de = (-energy(2.0 * h) + 8.0 * energy(h) - 8.0 * energy(-h) + energy(-2.0 * h)) / (12.0 * h);
        let mut tau = vec![0.0; n];
        GenericChain::new(m.clone()).rnea(&q, &qd, &qdd, &mut tau).unwrap();
        let power: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
        prop_assert!((de - power).abs() < 1e-7 * (1.0 + power.abs()), "{name}: dE/dt {de} vs qd.tau {power}");
        // T = 1/2 qd^T M qd
        let mut mm = vec![0.0; n * n];
        GenericChain::new(m.clone()).mass_matrix(&q, &mut mm).unwrap();
        let t2: f64 = (0..n).map(|i| (0..n).map(|j| qd[i] * mm[i * n + j] * qd[j]).sum::<f64>()).sum();
        let t = kinetic_energy(&m.params, &mut ws, &q, &qd);
        prop_assert!((t - 0.5 * t2).abs() < 1e-13 * (1.0 + t));
    }

    #[test]
    fn spatial_and_conventional_acceleration_agree_with_fk((r, fr, qd, qdd) in arb_state()) {
        // eq 22-24: along q(t) = q + qd t + qdd t^2/2 the tip point's velocity and
        // acceleration (finite differences of FK) are spatial_to_conventional of
        // (J qd, J qdd + J_dot qd); conventional_to_spatial inverts it.
        use udq::runtime::kinematics::{conventional_to_spatial, spatial_to_conventional};
        let (name, m) = &models()[r];
        let (q, qd, qdd) = state(m, &fr, &qd, &qdd);
        let n = m.dof();
        let mut c = GenericChain::new(m.clone());
        let pos = |c: &mut GenericChain, t: f64| {
            let qt: Vec<f64> = (0..n).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect();
            c.fk(&qt).unwrap().translation()
        };
        let h = 1e-4;
        let (p0, pp, pm) = (pos(&mut c, 0.0), pos(&mut c, h), pos(&mut c, -h));
        let fd_v = (pp - pm).scale(0.5 / h);
        let fd_a = (pp + pm - p0.scale(2.0)).scale(1.0 / (h * h));
        let mut j = vec![0.0; 6 * n];
        c.jacobian(&q, &mut j).unwrap();
        let twist = udq::runtime::control::twist_of(&j, &qd);
        let jdqd = c.jdot_qd(&q, &qd).unwrap();
        let jqdd = udq::runtime::control::twist_of(&j, &qdd).to_array();
        let accel = PureDualQuat::from_array(std::array::from_fn(|k| jqdd[k] + jdqd[k]));
        let (v, a) = spatial_to_conventional(p0, &twist, &accel);
        prop_assert!(common::max_abs_diff(&v.to_array(), &fd_v.to_array()) < 1e-7, "{name} velocity");
        prop_assert!(common::max_abs_diff(&a.to_array(), &fd_a.to_array()) < 2e-5, "{name} acceleration");
        let (t2, a2) = conventional_to_spatial(p0, twist.re, v, accel.re, a);
        prop_assert!(common::max_abs_diff(&t2.to_array(), &twist.to_array()) < 1e-13);
        prop_assert!(common::max_abs_diff(&a2.to_array(), &accel.to_array()) < 1e-12);
    }

    #[test]
    fn exp_ln_round_trip(x in arb_udq()) {
        let x = x.shortest();
        let y = UnitDualQuat::exp(x.ln());
        prop_assert!(vec8_diff(y.to_array(), x.to_array()) < 1e-12, "{:?} vs {:?}", y, x);
    }

    #[test]
    fn ln_exp_round_trip(xi in arb_pure()) {
        // ln is the inverse of exp on the branch |xi.re| < pi/2 taken by `shortest`
        let k = 1.5 / xi.re.norm().max(1.5);
        let xi = PureDualQuat::new(xi.re.scale(k), xi.du);
        let back = UnitDualQuat::exp(xi).ln();
        prop_assert!(common::max_abs_diff(&back.to_array(), &xi.to_array()) < 1e-11);
    }

    #[test]
    fn ad_is_a_homomorphism(x in arb_udq(), y in arb_udq(), xi in arb_pure()) {
        let lhs = (x * y).ad(xi);
        let rhs = x.ad(y.ad(xi));
        prop_assert!(common::max_abs_diff(&lhs.to_array(), &rhs.to_array()) < 1e-12);
        // the closed form equals the literal product x xi x* of eq 11
        let p = x.ad_product(xi).to_array();
        let a = x.ad(xi).to_array();
        prop_assert!(p[0].abs() < 1e-13 && p[4].abs() < 1e-13);
        let pv = [p[1], p[2], p[3], p[5], p[6], p[7]];
        prop_assert!(common::max_abs_diff(&pv, &a) < 1e-12);
    }

    #[test]
    fn vec_cross_is_the_spatial_cross_product(a in arb_pure(), b in arb_pure()) {
        // eq 12: (a b - b a)/2 as dual quaternion products ...
        let ab = a.to_dual_quat() * b.to_dual_quat();
        let ba = b.to_dual_quat() * a.to_dual_quat();
        let half = (ab - ba).scale(0.5).to_array();
        let c = a.cross(b).to_array();
        prop_assert!(half[0].abs() < 1e-14 && half[4].abs() < 1e-14);
        prop_assert!(common::max_abs_diff(&[half[1], half[2], half[3], half[5], half[6], half[7]], &c) < 1e-13);
        // ... equals Featherstone's crm(a) b = [[w]x 0; [v]x [w]x] b
        let sk = |v: Vec3<f64>| nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0);
        let mut crm = nalgebra::Matrix6::zeros();
        crm.fixed_view_mut::<3, 3>(0, 0).copy_from(&sk(a.re));
        crm.fixed_view_mut::<3, 3>(3, 3).copy_from(&sk(a.re));
        crm.fixed_view_mut::<3, 3>(3, 0).copy_from(&sk(a.du));
        let bv = nalgebra::Vector6::from_row_slice(&b.to_array());
        let f = crm * bv;
        prop_assert!(common::max_abs_diff(f.as_slice(), &c) < 1e-13);
    }

    #[test]
    fn udq_conversions_round_trip(x in arb_udq(), p in prop::array::uniform3(-1.0..1.0f64)) {
        let iso = x.to_isometry();
        let back = UnitDualQuat::from_isometry(&iso);
        prop_assert!(vec8_diff(back.to_array(), x.to_array()) < 1e-14);
        let m4 = UnitDualQuat::from_matrix4(&x.to_matrix4());
        let s = if m4.rotation().w * x.rotation().w < 0.0 { -1.0 } else { 1.0 };
        prop_assert!(common::max_abs_diff(&m4.to_array().map(|e| e * s), &x.to_array()) < 1e-13);
        let na = UnitDualQuat::from_nalgebra(&x.to_nalgebra());
        prop_assert_eq!(na.to_array(), x.to_array());
        // nalgebra agrees on the action on points
        let pv = Vec3::new(p[0], p[1], p[2]);
        let ours = x.transform_point(pv);
        let theirs = iso * nalgebra::Point3::new(p[0], p[1], p[2]);
        prop_assert!(common::max_abs_diff(&ours.to_array(), &[theirs.x, theirs.y, theirs.z]) < 1e-14);
        // x x* = 1
        let xx = (*x.as_dual_quat() * x.as_dual_quat().conj()).to_array();
        prop_assert!(vec8_diff(xx, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) < 1e-14);
    }
}

#[test]
fn manifest_has_the_four_robots() {
    let names: Vec<&str> = models().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ROBOTS);
}
