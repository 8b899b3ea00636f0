//! Edge cases of the UDQ algebra: exp / ln at zero rotation, pure translation and near a
//! half turn; screw parameters; the sign conventions.

mod common;

use std::f64::consts::PI;
use udq::runtime::algebra::{PureDualQuat, Quat, UnitDualQuat, Vec3};

fn rot_trans(axis: [f64; 3], angle: f64, t: [f64; 3]) -> UnitDualQuat<f64> {
    let a = Vec3::new(axis[0], axis[1], axis[2]);
    let a = a.scale(1.0 / a.norm());
    let (s, c) = (angle / 2.0).sin_cos();
    UnitDualQuat::from_rotation_translation(
        Quat::from_parts(c, a.scale(s)),
        Vec3::new(t[0], t[1], t[2]),
    )
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    let d = common::max_abs_diff(a, b);
    assert!(d <= tol, "{a:?} vs {b:?}: {d:e}");
}

#[test]
fn ln_of_identity_is_zero() {
    let l = UnitDualQuat::<f64>::identity().ln();
    assert_eq!(l.to_array(), [0.0; 6]);
}

#[test]
fn pure_translation_ln_is_half_translation() {
    let x = rot_trans([0.0, 0.0, 1.0], 0.0, [0.3, -0.2, 0.9]);
    let l = x.ln();
    assert_close(&l.to_array(), &[0.0, 0.0, 0.0, 0.15, -0.1, 0.45], 1e-16);
    assert_close(&UnitDualQuat::exp(l).to_array(), &x.to_array(), 1e-16);
}

#[test]
fn tiny_rotations_are_smooth() {
    // ln and exp stay accurate across the Taylor-series switch (|phi|^2 = 1e-6).
    for angle in [1e-12, 1e-9, 1e-6, 1.9e-3, 2.1e-3, 1e-2] {
        let x = rot_trans([0.3, -0.5, 0.8], angle, [0.4, 0.1, -0.7]);
        let l = x.ln();
        assert!((2.0 * l.re.norm() - angle).abs() < 1e-15 * (1.0 + angle) + 1e-17);
        assert_close(&UnitDualQuat::exp(l).to_array(), &x.to_array(), 2e-16);
    }
}

#[test]
fn half_turn_and_beyond() {
    for angle in [PI - 1e-9, PI, PI + 1e-9, 0.999 * PI] {
        let x = rot_trans([1.0, 2.0, -0.5], angle, [0.2, 0.0, 0.3]).shortest();
        let back = UnitDualQuat::exp(x.ln());
        assert_close(&back.to_array(), &x.to_array(), 1e-14);
        // on the short branch the angle never exceeds pi
        assert!(2.0 * x.ln().re.norm() <= PI + 1e-12);
    }
}

#[test]
fn ln_on_the_long_branch() {
    // w < 0 (not sign-fixed): phi = pi - 2 atan(s / (1 - w)) must still equal
    // atan2(s, w), i.e. half the rotation angle, and exp must undo ln
    for angle in [
        PI + 1e-9,
        PI + 0.5,
        1.5 * PI,
        2.0 * PI - 1e-3,
        2.0 * PI - 1e-7,
    ] {
        let x = rot_trans([0.2, -0.9, 0.4], angle, [0.5, -0.3, 0.1]);
        assert!(x.to_array()[0] < 0.0);
        let l = x.ln();
        assert!(
            (2.0 * l.re.norm() - angle).abs() < 1e-14,
            "{angle}: {}",
            2.0 * l.re.norm()
        );
        // towards a full turn ln is ill-conditioned: d / sinc(phi) amplifies rounding
        let phi = angle / 2.0;
        let tol = 1e-15 * phi / phi.sin();
        assert_close(&UnitDualQuat::exp(l).to_array(), &x.to_array(), tol);
    }
}

#[test]
fn screw_parameters_of_a_known_screw() {
    // Rotation by 0.8 rad about the line through (0, 1, 0) along z, with 0.3 along it.
    let l = Vec3::new(0.0, 0.0, 1.0);
    let p = Vec3::new(0.0, 1.0, 0.0);
    let m = p.cross(l);
    let (theta, d): (f64, f64) = (0.8, 0.3);
    let xi = PureDualQuat::new(
        l.scale(theta / 2.0),
        (l.scale(d) + m.scale(theta)).scale(0.5),
    );
    let x = UnitDualQuat::exp(xi);
    let sp = x.screw_parameters();
    assert!((sp.theta - theta).abs() < 1e-15);
    assert!((sp.d - d).abs() < 1e-15);
    assert_close(&sp.l.to_array(), &l.to_array(), 1e-15);
    assert_close(&sp.m.to_array(), &m.to_array(), 1e-15);
    // the point on the axis does not move
    assert_close(
        &x.transform_point(p + l.scale(5.0)).to_array(),
        &(p + l.scale(5.0 + d)).to_array(),
        1e-14,
    );
    // the line is mapped onto itself
    let line = PureDualQuat::new(l, m);
    assert_close(&x.transform_line(line).to_array(), &line.to_array(), 1e-15);
}

#[test]
fn screw_parameters_of_a_pure_translation() {
    let x = rot_trans([1.0, 0.0, 0.0], 0.0, [0.0, 3.0, 4.0]);
    let sp = x.screw_parameters();
    assert_eq!(sp.theta, 0.0);
    assert!((sp.d - 5.0).abs() < 1e-15);
    assert_close(&sp.l.to_array(), &[0.0, 0.6, 0.8], 1e-15);
}

#[test]
fn shortest_picks_nonnegative_scalar_part_and_same_pose() {
    let x = rot_trans([0.0, 1.0, 0.0], 1.0, [1.0, 2.0, 3.0]).negated();
    assert!(x.rotation().w < 0.0);
    let s = x.shortest();
    assert!(s.rotation().w > 0.0);
    assert_close(
        &s.translation().to_array(),
        &x.translation().to_array(),
        1e-15,
    );
    assert_close(s.to_matrix4().as_slice(), x.to_matrix4().as_slice(), 1e-15);
}

#[test]
fn canonical_sign_rule_when_scalar_part_is_zero() {
    // A half turn about -y: r = (0, 0, -1, 0) -> canonical (0, 0, 1, 0).
    let x = UnitDualQuat::from_rotation(Quat::new(0.0, 0.0, -1.0, 0.0));
    assert_eq!(x.canonical().rotation().to_array(), [0.0, 0.0, 1.0, 0.0]);
}

#[test]
fn normalize_makes_unit_and_rejects_zero() {
    use udq::runtime::algebra::DualQuat;
    let x = DualQuat::<f64>::from_array([2.0, 0.0, 0.0, 0.0, 0.1, 0.3, 0.0, 0.0]);
    let u = x.normalize().unwrap();
    let n = u.as_dual_quat().norm();
    assert!((n.re - 1.0).abs() < 1e-15 && n.du.abs() < 1e-15);
    assert!(DualQuat::from_array([0.0; 8]).normalize().is_err());
    assert!(
        DualQuat::from_array([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .normalize()
            .is_err()
    );
    assert!(UnitDualQuat::from_rotation_translation_checked(
        Quat::new(2.0, 0.0, 0.0, 0.0),
        Vec3::zeros()
    )
    .is_err());
}

/// `I^a = I^A - U U^T / D` with `U = I^A S`, `D = S^T U` has `I^a S = 0`: for `S = +-e_k`
/// its row and column `k` are rounding residues, which `zero_row_column(k)` replaces by
/// exact zeros, leaving every other entry as it was.
#[test]
fn the_articulated_inertia_update_annihilates_the_joint_axis() {
    use udq::runtime::algebra::{ArticulatedInertia, Motion, RigidInertia, Sym3, Transform};
    let body = RigidInertia::from_com(
        1.3,
        Vec3::new(0.05, -0.02, 0.11),
        Sym3 {
            xx: 0.02,
            yy: 0.03,
            zz: 0.025,
            xy: 0.001,
            xz: -0.002,
            yz: 0.0005,
        },
    );
    let child = RigidInertia::from_com(
        0.7,
        Vec3::new(-0.03, 0.04, 0.02),
        Sym3 {
            xx: 0.004,
            yy: 0.006,
            zz: 0.005,
            xy: 0.0,
            xz: 0.0002,
            yz: 0.0,
        },
    );
    let q: Quat<f64> = Quat::new(0.8, 0.3, -0.4, 0.5);
    let q = q.scale(1.0 / q.norm_squared().sqrt());
    let x = Transform {
        rot: q.to_rotation_matrix(),
        trans: Vec3::new(0.1, 0.2, -0.05),
    };
    // an articulated inertia with full blocks: a body plus another carried through `x`
    let ia = ArticulatedInertia::from_rigid(&body)
        .add(&ArticulatedInertia::from_rigid(&child).to_parent(&x));
    let entries = |m: &ArticulatedInertia<f64>| -> [[f64; 6]; 6] {
        let mut e = [[0.0; 6]; 6];
        for c in 0..6 {
            let mut v = [0.0; 6];
            v[c] = 1.0;
            let s = Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
            let f = m.mul_motion(&s);
            for (r, x) in [f.n.x, f.n.y, f.n.z, f.f.x, f.f.y, f.f.z]
                .into_iter()
                .enumerate()
            {
                e[r][c] = x;
            }
        }
        e
    };
    let scale = entries(&ia)
        .iter()
        .flatten()
        .fold(0.0f64, |s, x| s.max(x.abs()));
    for k in 0..6 {
        for sign in [1.0, -1.0] {
            let mut v = [0.0; 6];
            v[k] = sign;
            let s = Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
            let u = ia.mul_motion(&s);
            let i_a = ia.sub_outer(&u, 1.0 / u.dot_motion(&s));
            let mut zeroed = i_a;
            zeroed.zero_row_column(k);
            let (before, after) = (entries(&i_a), entries(&zeroed));
            for r in 0..6 {
                for c in 0..6 {
                    if r == k || c == k {
                        assert!(
                            before[r][c].abs() <= 1e-15 * scale,
                            "k {k}: ({r}, {c}) = {:e}",
                            before[r][c]
                        );
                        assert_eq!(after[r][c], 0.0, "k {k}: ({r}, {c})");
                    } else {
                        assert_eq!(after[r][c], before[r][c], "k {k}: ({r}, {c})");
                    }
                }
            }
        }
    }
}
