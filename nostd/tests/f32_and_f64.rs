//! The no_std crate's generated UR5 module called in f64 and f32: f64 agrees with the
//! generic path (std) to rounding, and f32 with f64 to single precision. The stated
//! tolerance for f32: a norm-wise relative difference (max |f32 - f64| / max |f64|) of
//! at most 2e-5 for every function on 200 random states (measured worst 2.8e-6, jdot_qd;
//! printed with --nocapture).

use udq_nostd::ur5;
use udq_runtime::sim::Rng;
use udq_runtime::{ChainModel, GenericChain, Kinodynamics};

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// Every function of the module in scalar type S, its outputs flattened to f64.
fn all_functions<S: udq_runtime::Scalar + Into<f64>>(
    q: [S; 6],
    qd: [S; 6],
    qdd: [S; 6],
    tau: [S; 6],
) -> Vec<(&'static str, Vec<f64>)> {
    let z = S::zero();
    let f = |v: &[S]| v.iter().map(|&x| x.into()).collect::<Vec<f64>>();
    let mut out = Vec::new();
    let mut pose = [z; 8];
    ur5::fk(&q, &mut pose);
    out.push(("fk", f(&pose)));
    let mut j = [z; 36];
    ur5::jacobian(&q, &mut j);
    out.push(("jacobian", f(&j)));
    ur5::jacobian_dot(&q, &qd, &mut j);
    out.push(("jacobian_dot", f(&j)));
    let mut a = [z; 6];
    ur5::jdot_qd(&q, &qd, &mut a);
    out.push(("jdot_qd", f(&a)));
    let mut v = [z; 6];
    ur5::rnea(&q, &qd, &qdd, &mut v);
    out.push(("rnea", f(&v)));
    let mut m = [z; 36];
    ur5::mass_matrix(&q, &mut m);
    out.push(("mass_matrix", f(&m)));
    ur5::nonlinear(&q, &qd, &mut v);
    out.push(("nonlinear", f(&v)));
    ur5::gravity(&q, &mut v);
    out.push(("gravity", f(&v)));
    ur5::aba(&q, &qd, &tau, &mut v);
    out.push(("aba", f(&v)));
    out
}

fn states() -> Vec<[[f64; 6]; 4]> {
    let mut rng = Rng::new(7);
    (0..200)
        .map(|_| {
            let mut s = [[0.0; 6]; 4];
            for (k, v) in s.iter_mut().enumerate() {
                let r = [3.0, 1.0, 1.0, 5.0][k];
                for x in v.iter_mut() {
                    *x = rng.range(-r, r);
                }
            }
            s
        })
        .collect()
}

#[test]
fn f64_agrees_with_the_generic_path() {
    let mut generic = GenericChain::new(ChainModel::from_const(&ur5::MODEL));
    for [q, qd, qdd, tau] in states() {
        let mine = all_functions(q, qd, qdd, tau);
        let mut t = [0.0; 6];
        generic.rnea(&q, &qd, &qdd, &mut t).unwrap();
        assert!(rel(&mine[4].1, &t) < 1e-13);
        generic.aba(&q, &qd, &tau, &mut t).unwrap();
        assert!(rel(&mine[8].1, &t) < 1e-12);
        let x = generic.fk(&q).unwrap().to_array();
        assert!(rel(&mine[0].1, &x) < 1e-14);
        // and the Kinodynamics impl of the no_std module is the same code, bit for bit
        // unless it runs the AVX2 + FMA copy (a build without FMA on a CPU with it),
        // which differs by roundings
        let mut r = ur5::Robot;
        r.mass_matrix(&q, &mut [0.0; 36]).unwrap();
        let mut m = [0.0; 36];
        r.mass_matrix(&q, &mut m).unwrap();
        if udq_runtime::lanes::fma_kernels() {
            assert!(rel(&m, &mine[5].1) < 1e-13);
        } else {
            assert_eq!(m.to_vec(), mine[5].1);
        }
    }
}

#[test]
fn f32_agrees_with_f64_to_single_precision() {
    let mut worst = vec![0.0f64; 9];
    for [q, qd, qdd, tau] in states() {
        let c = |v: [f64; 6]| v.map(|x| x as f32);
        let d = all_functions(q, qd, qdd, tau);
        let s = all_functions(c(q), c(qd), c(qdd), c(tau));
        for (k, ((name, a), (_, b))) in s.iter().zip(&d).enumerate() {
            let r = rel(a, b);
            assert!(r.is_finite(), "{name}: not finite");
            worst[k] = worst[k].max(r);
        }
    }
    let names = [
        "fk",
        "jacobian",
        "jacobian_dot",
        "jdot_qd",
        "rnea",
        "mass_matrix",
        "nonlinear",
        "gravity",
        "aba",
    ];
    for (n, w) in names.iter().zip(&worst) {
        println!("f32 vs f64 {n:<13} {w:.1e}");
        assert!(*w <= 2e-5, "{n}: f32 differs from f64 by {w:e} (relative)");
    }
    // the single-precision helper is the same function
    let t = udq_nostd::rnea_f32(&[0.1; 6], &[0.2; 6], &[0.3; 6]);
    let u = udq_nostd::rnea_f64(&[0.1; 6], &[0.2; 6], &[0.3; 6]);
    let t: Vec<f64> = t.iter().map(|&x| x as f64).collect();
    assert!(rel(&t, &u) < 1e-4);
}
