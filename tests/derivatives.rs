//! The dynamics derivatives (`rnea_derivatives`, `aba_derivatives`, `mass_matrix_inverse`)
//! on both paths, checked three ways: against Pinocchio 4.1 (tests/data, 1e-9 + 1e-9 |ref|
//! per entry), against central finite differences of the functions they differentiate, on
//! every robot of the manifest, and against the identities `d qdd = -M^-1 d tau` at
//! `qdd = ABA(q, qd, tau)` and `M^-1 M = I`.

mod common;

use udq::cases;
use udq::runtime::{EvalError, GenericChain, Kinodynamics};

/// The generic path and, where the robot is generated, the generated one.
fn both_paths(robot: &str) -> Vec<Box<dyn Kinodynamics + Send>> {
    let mut v: Vec<Box<dyn Kinodynamics + Send>> =
        vec![Box::new(GenericChain::new(common::model(robot)))];
    if let Ok(g) = udq::generated::robot(robot) {
        v.push(g);
    }
    v
}

/// `(d tau/d q, d tau/d qd)` into fresh n x n buffers.
fn rnea_derivatives(
    kd: &mut dyn Kinodynamics,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let n = kd.dof();
    let (mut dq, mut dqd) = (vec![0.0; n * n], vec![0.0; n * n]);
    kd.rnea_derivatives(q, qd, qdd, &mut dq, &mut dqd).unwrap();
    (dq, dqd)
}

/// `(d qdd/d q, d qdd/d qd, M^-1)` into fresh n x n buffers.
fn aba_derivatives(
    kd: &mut dyn Kinodynamics,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = kd.dof();
    let (mut aq, mut aqd, mut minv) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
    kd.aba_derivatives(q, qd, tau, &mut aq, &mut aqd, &mut minv)
        .unwrap();
    (aq, aqd, minv)
}

const KEYS: [&str; 5] = [
    "rnea_dq",
    "rnea_dqd",
    "aba_dq",
    "aba_dqd",
    "mass_matrix_inverse",
];

#[test]
fn derivatives_match_pinocchio_on_both_paths() {
    for robot in ["baxter_right", "panda", "ur5"] {
        let text = std::fs::read_to_string(common::repo().join(format!("tests/data/{robot}.json")))
            .unwrap();
        let model = common::model(robot);
        let (doc, inputs) = cases::parse_cases(&text, model.dof()).unwrap();
        let paths = both_paths(robot);
        assert_eq!(paths.len(), 2, "{robot} is generated");
        for mut kd in paths {
            let outputs = cases::evaluate_all_or_fail(kd.as_mut(), &inputs).unwrap();
            let out = cases::to_json(robot, "x", &model, &inputs, &outputs);
            for key in KEYS {
                let mut entries = 0;
                for (c, r) in out["cases"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(doc["cases"].as_array().unwrap())
                {
                    let (a, b) = (cases::flatten(&c[key]), cases::flatten(&r[key]));
                    assert_eq!(a.len(), model.dof() * model.dof(), "{robot} {key}");
                    assert_eq!(a.len(), b.len());
                    for (x, y) in a.iter().zip(&b) {
                        assert!(
                            (x - y).abs() <= 1e-9 + 1e-9 * y.abs(),
                            "{robot} {} {key}: {x} vs Pinocchio {y}",
                            kd.backend()
                        );
                        entries += 1;
                    }
                }
                assert_eq!(entries, 20 * model.dof() * model.dof());
            }
        }
    }
}

/// Column j of a derivative (row-major n x n) against the central difference
/// `(f(x + h e_j) - f(x - h e_j)) / 2h`, within `tol max(1, |column|)`.
fn check_column(
    what: &str,
    analytic: &[f64],
    j: usize,
    (plus, minus): (&[f64], &[f64]),
    h: f64,
    tol: f64,
) {
    let n = plus.len();
    let fd: Vec<f64> = plus
        .iter()
        .zip(minus)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect();
    let col: Vec<f64> = (0..n).map(|i| analytic[i * n + j]).collect();
    let scale = col.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = common::max_abs_diff(&col, &fd);
    assert!(
        err <= tol * scale,
        "{what}, column {j}: |analytic - finite difference| = {err:e} (scale {scale:e})\n  analytic {col:?}\n  fd       {fd:?}"
    );
}

#[test]
fn derivatives_match_finite_differences_on_every_robot() {
    let mut rng = common::Rng::new(2018);
    for (name, model) in common::manifest_models() {
        let n = model.dof();
        for mut kd in both_paths(&name) {
            let path = kd.backend();
            for _ in 0..10 {
                let (q, qd, qdd) = rng.state(&model);
                let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
                let (dq, dqd) = rnea_derivatives(kd.as_mut(), &q, &qd, &qdd);
                let (aq, aqd, minv) = aba_derivatives(kd.as_mut(), &q, &qd, &tau);
                let h = 1e-6;
                for j in 0..n {
                    let shifted = |x: &[f64], d: f64| {
                        let mut y = x.to_vec();
                        y[j] += d;
                        y
                    };
                    let (mut p, mut m) = (vec![0.0; n], vec![0.0; n]);
                    let rnea = |kd: &mut Box<dyn Kinodynamics + Send>,
                                q: &[f64],
                                qd: &[f64],
                                out: &mut [f64]| {
                        kd.rnea(q, qd, &qdd, out).unwrap()
                    };
                    rnea(&mut kd, &shifted(&q, h), &qd, &mut p);
                    rnea(&mut kd, &shifted(&q, -h), &qd, &mut m);
                    check_column(
                        &format!("{name} {path} d tau/d q"),
                        &dq,
                        j,
                        (&p, &m),
                        h,
                        1e-6,
                    );
                    rnea(&mut kd, &q, &shifted(&qd, h), &mut p);
                    rnea(&mut kd, &q, &shifted(&qd, -h), &mut m);
                    check_column(
                        &format!("{name} {path} d tau/d qd"),
                        &dqd,
                        j,
                        (&p, &m),
                        h,
                        1e-6,
                    );

                    kd.aba(&shifted(&q, h), &qd, &tau, &mut p).unwrap();
                    kd.aba(&shifted(&q, -h), &qd, &tau, &mut m).unwrap();
                    check_column(
                        &format!("{name} {path} d qdd/d q"),
                        &aq,
                        j,
                        (&p, &m),
                        h,
                        1e-5,
                    );
                    kd.aba(&q, &shifted(&qd, h), &tau, &mut p).unwrap();
                    kd.aba(&q, &shifted(&qd, -h), &tau, &mut m).unwrap();
                    check_column(
                        &format!("{name} {path} d qdd/d qd"),
                        &aqd,
                        j,
                        (&p, &m),
                        h,
                        1e-5,
                    );
                    kd.aba(&q, &qd, &shifted(&tau, h), &mut p).unwrap();
                    kd.aba(&q, &qd, &shifted(&tau, -h), &mut m).unwrap();
                    check_column(
                        &format!("{name} {path} d qdd/d tau"),
                        &minv,
                        j,
                        (&p, &m),
                        h,
                        1e-5,
                    );
                }
            }
        }
    }
}

fn matmul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            c[i * n + j] = (0..n).map(|k| a[i * n + k] * b[k * n + j]).sum();
        }
    }
    c
}

#[test]
fn forward_dynamics_derivatives_are_minus_minv_times_inverse_dynamics_derivatives() {
    let mut rng = common::Rng::new(38);
    for (name, model) in common::manifest_models() {
        let n = model.dof();
        for mut kd in both_paths(&name) {
            for _ in 0..20 {
                let (q, qd, _) = rng.state(&model);
                let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
                let mut qdd = vec![0.0; n];
                kd.aba(&q, &qd, &tau, &mut qdd).unwrap();
                let (dq, dqd) = rnea_derivatives(kd.as_mut(), &q, &qd, &qdd);
                let (aq, aqd, minv) = aba_derivatives(kd.as_mut(), &q, &qd, &tau);
                let mut minv_direct = vec![0.0; n * n];
                kd.mass_matrix_inverse(&q, &mut minv_direct).unwrap();
                let mut m = vec![0.0; n * n];
                kd.mass_matrix(&q, &mut m).unwrap();
                let path = kd.backend();
                // the same M^-1 from both functions, symmetric
                assert!(common::max_abs_diff(&minv, &minv_direct) <= 1e-12 * norm(&minv));
                for i in 0..n {
                    for j in 0..n {
                        assert_eq!(minv_direct[i * n + j], minv_direct[j * n + i]);
                    }
                }
                // M^-1 M = I
                let e = distance_from_identity(&minv_direct, &m, n);
                assert!(e <= 1e-9, "{name} {path}: |M^-1 M - I| = {e:e}");
                // d qdd = -M^-1 d tau
                for (a, d) in [(&aq, &dq), (&aqd, &dqd)] {
                    let minus: Vec<f64> = matmul(&minv_direct, d, n).iter().map(|x| -x).collect();
                    let e = common::max_abs_diff(a, &minus);
                    assert!(e <= 1e-10 * norm(a).max(1.0), "{name} {path}: {e:e}");
                }
            }
        }
    }
}

/// `max |a b - I|` for n x n row-major `a`, `b`.
fn distance_from_identity(a: &[f64], b: &[f64], n: usize) -> f64 {
    let id: Vec<f64> = (0..n * n)
        .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
        .collect();
    common::max_abs_diff(&matmul(a, b, n), &id)
}

/// The UR5 with a point mass on its last joint axis: no inertia about that axis, so its
/// mass matrix is singular although every body has mass.
fn ur5_with_singular_mass_matrix() -> udq::runtime::ChainModel {
    let mut model = common::model("ur5");
    let last = model.params.joints.len() - 1;
    model.params.joints[last].inertia = udq::runtime::algebra::RigidInertia::from_com(
        1.0,
        udq::runtime::algebra::Vec3::zeros(),
        udq::runtime::algebra::Sym3::zeros(),
    );
    model
}

fn norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// A kinematics-only chain: the inverse dynamics derivatives are defined (all zero: no
/// body has mass), the two functions that divide by the mass matrix say which bodies are
/// massless instead of returning infinities.
#[test]
fn a_massless_chain_has_inverse_dynamics_derivatives_and_refuses_the_inverse() {
    let model = udq::runtime::model::chain_from_urdf_file(
        common::repo().join("codegen/tests/data/massless_arm.urdf"),
        "base",
        "tool",
    )
    .unwrap();
    let mut kd = GenericChain::new(model);
    let (q, qd) = ([0.4, -0.7], [0.2, 0.5]);
    let (mut dq, mut dqd) = ([1.0; 4], [1.0; 4]);
    kd.rnea_derivatives(&q, &qd, &[1.0, 2.0], &mut dq, &mut dqd)
        .unwrap();
    assert_eq!((dq, dqd), ([0.0; 4], [0.0; 4]));
    let mut minv = [0.0; 4];
    let e = kd.mass_matrix_inverse(&q, &mut minv).unwrap_err();
    assert!(
        matches!(
            e,
            EvalError::Massless {
                function: "mass_matrix_inverse",
                first_joint: 0,
                ..
            }
        ),
        "{e:?}"
    );
    let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
    let e = kd
        .aba_derivatives(&q, &qd, &[1.0, 1.0], &mut a, &mut b, &mut minv)
        .unwrap_err();
    assert!(
        matches!(
            e,
            EvalError::Massless {
                function: "aba_derivatives",
                ..
            }
        ),
        "{e:?}"
    );
}

/// A chain whose mass matrix is singular although its bodies have mass (the last body's
/// inertia is zero about its own joint axis) is reported as singular by name, not
/// answered with non-finite numbers.
#[test]
fn a_singular_mass_matrix_is_a_typed_error() {
    let model = ur5_with_singular_mass_matrix();
    let n = model.dof();
    let mut kd = GenericChain::new(model);
    let q = vec![0.3; n];
    let mut minv = vec![0.0; n * n];
    let e = kd.mass_matrix_inverse(&q, &mut minv).unwrap_err();
    assert!(
        matches!(
            e,
            EvalError::Singular {
                what: "the inverse mass matrix"
            }
        ),
        "{e:?}"
    );
    let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
    let e = kd
        .aba_derivatives(&q, &q, &q, &mut a, &mut b, &mut minv)
        .unwrap_err();
    assert!(matches!(e, EvalError::Singular { .. }), "{e:?}");
}

#[test]
fn the_traced_parts_of_the_derivatives_end_where_their_epilogues_start() {
    // What the generator traces (functions::evaluate_traced) leaves what the entries'
    // Epilogue says: for rnea_derivatives the passes' `terms`, on which derivative_sweep
    // gives d tau/d(q, qd); for aba_derivatives the same `terms` at qdd = ABA(q, qd, tau)
    // and M^-1, on which the sweep and then the products (dense::neg_product) give what
    // evaluate gives.
    use udq::runtime::algebra::dense::neg_product;
    use udq::runtime::dynamics::sweep::{derivative_sweep, TERMS_PER_JOINT};
    use udq::runtime::functions::{evaluate, evaluate_traced, Epilogue, FunctionId};
    use udq::runtime::Workspace;
    let (rd, ad) = (FunctionId::RneaDerivatives, FunctionId::AbaDerivatives);
    assert_eq!(rd.spec().epilogue, Some(Epilogue::DerivativeSweep));
    assert_eq!(ad.spec().epilogue, Some(Epilogue::SweepThenNegMinvProducts));
    assert!(udq::runtime::FUNCTIONS
        .iter()
        .all(|g| g.epilogue.is_none() || g.id == rd || g.id == ad));
    let mut rng = common::Rng::new(39);
    for (name, model) in common::manifest_models() {
        let n = model.dof();
        assert_eq!(
            Epilogue::DerivativeSweep.terms(n),
            Some(TERMS_PER_JOINT * n)
        );
        assert_eq!(
            Epilogue::SweepThenNegMinvProducts.terms(n),
            Some(TERMS_PER_JOINT * n)
        );
        assert_eq!(Epilogue::DerivativeSweep.products(), (&[][..], 0));
        assert_eq!(
            Epilogue::SweepThenNegMinvProducts.products(),
            (&[0, 1][..], 2)
        );
        let mut ws = Workspace::new(&model.params);
        let mut generic = GenericChain::new(model.clone());
        for _ in 0..10 {
            let (q, qd, qdd_in) = rng.state(&model);
            let tau: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
            let mut qdd = vec![0.0; n];
            generic.aba(&q, &qd, &tau, &mut qdd).unwrap();

            // rnea_derivatives: `terms`, then the sweep
            let (dq, dqd) = rnea_derivatives(&mut generic, &q, &qd, &qdd_in);
            let i: [&[f64]; 3] = [&q, &qd, &qdd_in];
            let mut terms = vec![f64::NAN; TERMS_PER_JOINT * n];
            evaluate_traced(rd, &model.params, &mut ws, &i, &mut [&mut terms]);
            let (mut sq, mut sqd) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
            derivative_sweep(n, &mut terms, &mut sq, &mut sqd);
            let mut whole = rd.spec().output_buffers(n);
            let mut o: Vec<&mut [f64]> = whole.iter_mut().map(|v| &mut v[..]).collect();
            evaluate(rd, &model.params, &mut ws, &i, &mut o);
            assert_eq!((&whole[0], &whole[1]), (&sq, &sqd), "{name}");
            assert_eq!((&sq, &sqd), (&dq, &dqd), "{name}");

            // aba_derivatives: `terms` at ABA's qdd and M^-1, then the sweep (d tau/d(q,
            // qd) at that qdd), then the products
            let (dq, dqd) = rnea_derivatives(&mut generic, &q, &qd, &qdd);
            let i: [&[f64]; 3] = [&q, &qd, &tau];
            let mut terms = vec![f64::NAN; TERMS_PER_JOINT * n];
            let mut minv = vec![f64::NAN; n * n];
            evaluate_traced(ad, &model.params, &mut ws, &i, &mut [&mut terms, &mut minv]);
            let (mut sq, mut sqd) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
            derivative_sweep(n, &mut terms, &mut sq, &mut sqd);
            let mut whole = vec![vec![0.0; n * n]; 3];
            let mut o: Vec<&mut [f64]> = whole.iter_mut().map(|v| &mut v[..]).collect();
            evaluate(ad, &model.params, &mut ws, &i, &mut o);
            for (t, d) in [(&sq, &dq), (&sqd, &dqd)] {
                let e = common::max_abs_diff(t, d);
                assert!(e <= 1e-10 * norm(d).max(1.0), "{name}: {e:e}");
            }
            assert_eq!(minv, whole[2]);
            for (k, t) in [&sq, &sqd].into_iter().enumerate() {
                let mut product = vec![0.0; n * n];
                neg_product(n, &minv, t, &mut product);
                assert_eq!(product, whole[k], "{name}: output {k}");
            }
        }
    }
}

/// The manifest robots and `common::long_chain`s of `DENSE_INVERSE_MAX_DOF` and one more
/// joints: both sides of the switch between the dense and the articulated-body algorithms.
fn models_around_the_dense_switch() -> Vec<(String, udq::runtime::ChainModel)> {
    use udq::runtime::dynamics::derivatives::DENSE_INVERSE_MAX_DOF;
    let mut models = common::manifest_models();
    for n in [DENSE_INVERSE_MAX_DOF, DENSE_INVERSE_MAX_DOF + 1] {
        let long = udq::runtime::model::chain_from_urdf_str(
            &common::long_chain(n),
            "l0",
            &format!("l{n}"),
        )
        .unwrap();
        models.push((format!("long_chain({n})"), long));
    }
    models
}

/// `mass_matrix_inverse` runs one of two algorithms by the joint count alone: the
/// `L D L^T` inverse of CRBA's `M` up to `DENSE_INVERSE_MAX_DOF` joints, the
/// articulated-body sweeps above. Both give `M^-1` (they agree, and `M^-1 M = I`) on the
/// manifest robots and on chains just below and above the switch, the dispatch picks by
/// `n` (bit for bit, also through the generic path's `eval`), and both turn a singular
/// mass matrix into non-finite numbers.
#[test]
fn both_inverse_mass_matrix_algorithms_give_the_inverse() {
    use udq::runtime::dynamics::derivatives::{
        mass_matrix_inverse, mass_matrix_inverse_articulated, mass_matrix_inverse_dense,
        DENSE_INVERSE_MAX_DOF,
    };
    use udq::runtime::workspace::Workspace;
    let models = models_around_the_dense_switch();
    let mut rng = common::Rng::new(41);
    for (name, model) in models {
        let n = model.dof();
        let p = &model.params;
        let mut ws = Workspace::new(p);
        let mut kd = GenericChain::new(model.clone());
        for _ in 0..10 {
            let (q, _, _) = rng.state(&model);
            let (mut dense, mut art, mut picked, mut via_eval, mut m) = (
                vec![0.0; n * n],
                vec![0.0; n * n],
                vec![0.0; n * n],
                vec![0.0; n * n],
                vec![0.0; n * n],
            );
            mass_matrix_inverse_dense(p, &mut ws, &q, &mut dense);
            mass_matrix_inverse_articulated(p, &mut ws, &q, &mut art);
            mass_matrix_inverse(p, &mut ws, &q, &mut picked);
            kd.mass_matrix_inverse(&q, &mut via_eval).unwrap();
            kd.mass_matrix(&q, &mut m).unwrap();
            let expected = if n <= DENSE_INVERSE_MAX_DOF {
                &dense
            } else {
                &art
            };
            assert_eq!(&picked, expected, "{name}");
            assert_eq!(&via_eval, expected, "{name}");
            let scale = norm(&art);
            let e = common::max_abs_diff(&dense, &art);
            assert!(e <= 1e-11 * scale, "{name}: {e:e} against {scale:e}");
            for (which, inv) in [("dense", &dense), ("articulated", &art)] {
                let e = distance_from_identity(inv, &m, n);
                assert!(e <= 1e-9, "{name} {which}: |M^-1 M - I| = {e:e}");
            }
        }
    }
    let model = ur5_with_singular_mass_matrix();
    let n = model.dof();
    let mut ws = Workspace::new(&model.params);
    let q = vec![0.3; n];
    let (mut dense, mut art) = (vec![0.0; n * n], vec![0.0; n * n]);
    mass_matrix_inverse_dense(&model.params, &mut ws, &q, &mut dense);
    mass_matrix_inverse_articulated(&model.params, &mut ws, &q, &mut art);
    assert!(dense.iter().any(|x| !x.is_finite()), "{dense:?}");
    assert!(art.iter().any(|x| !x.is_finite()), "{art:?}");
}

/// Forward dynamics (the table's `aba`) runs one of two algorithms by the joint count
/// alone, as `mass_matrix_inverse` does: CRBA's `M`, RNEA's `h` and the `L D L^T` solve
/// up to `DENSE_INVERSE_MAX_DOF` joints, ABA above. Both invert RNEA (`RNEA(q, qd, qdd)
/// = tau`) and agree on the manifest robots and on chains just below and above the
/// switch; the dispatch picks by `n` (bit for bit, also through the generic path's
/// `eval`); both turn a singular mass matrix into non-finite numbers, which `eval`
/// reports as singular.
#[test]
fn both_forward_dynamics_algorithms_invert_rnea() {
    use udq::runtime::dynamics::derivatives::DENSE_INVERSE_MAX_DOF;
    use udq::runtime::dynamics::{aba, aba::forward_dynamics_dense, forward_dynamics, rnea};
    use udq::runtime::workspace::Workspace;
    let models = models_around_the_dense_switch();
    let mut rng = common::Rng::new(43);
    for (name, model) in models {
        let n = model.dof();
        let p = &model.params;
        let mut ws = Workspace::new(p);
        let mut kd = GenericChain::new(model.clone());
        for _ in 0..10 {
            let (q, qd, qdd) = rng.state(&model);
            let mut tau = vec![0.0; n];
            rnea(p, &mut ws, &q, &qd, &qdd, &mut tau);
            let (mut dense, mut art, mut picked, mut via_eval) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            forward_dynamics_dense(p, &mut ws, &q, &qd, &tau, &mut dense);
            aba(p, &mut ws, &q, &qd, &tau, &mut art);
            forward_dynamics(p, &mut ws, &q, &qd, &tau, &mut picked);
            kd.aba(&q, &qd, &tau, &mut via_eval).unwrap();
            let expected = if n <= DENSE_INVERSE_MAX_DOF {
                &dense
            } else {
                &art
            };
            assert_eq!(&picked, expected, "{name}");
            assert_eq!(&via_eval, expected, "{name}");
            let scale = norm(&qdd).max(1.0);
            for (which, x) in [("dense", &dense), ("articulated", &art)] {
                let e = common::max_abs_diff(x, &qdd);
                assert!(e <= 1e-9 * scale, "{name} {which}: {e:e} from RNEA's qdd");
            }
            let e = common::max_abs_diff(&dense, &art);
            assert!(e <= 1e-10 * scale, "{name}: the two differ by {e:e}");
        }
    }
    let model = ur5_with_singular_mass_matrix();
    let n = model.dof();
    let mut ws = Workspace::new(&model.params);
    let (q, qd, tau) = (vec![0.3; n], vec![0.1; n], vec![1.0; n]);
    let (mut dense, mut art) = (vec![0.0; n], vec![0.0; n]);
    forward_dynamics_dense(&model.params, &mut ws, &q, &qd, &tau, &mut dense);
    aba(&model.params, &mut ws, &q, &qd, &tau, &mut art);
    assert!(dense.iter().all(|x| !x.is_finite()), "{dense:?}");
    assert!(art.iter().any(|x| !x.is_finite()), "{art:?}");
    let mut out = vec![0.0; n];
    let err = GenericChain::new(model).aba(&q, &qd, &tau, &mut out);
    assert!(
        matches!(
            err,
            Err(EvalError::Singular {
                what: "forward dynamics"
            })
        ),
        "{err:?}"
    );
}

/// ABA sets row and column `k` of `I^a` to zero where the subspace is `+-e_k` (on
/// `common::MY_ARM`, k = 2 for the turntable about z, also turned to -z, 3 for the slide
/// along x, none for the tilted elbow). With or without those zeros it inverts RNEA and
/// agrees with `M^-1 (tau - h)`, on that arm and on every manifest robot (whose axes all
/// lie on coordinate axes).
#[test]
fn aba_with_the_joint_rows_of_the_articulated_inertia_zeroed() {
    use udq::runtime::model::chain_from_urdf_str;
    let turned = common::MY_ARM.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 -1"/>"#);
    assert_ne!(turned, common::MY_ARM);
    let mut models = vec![];
    for (name, urdf) in [("my_arm", common::MY_ARM), ("my_arm about -z", &turned)] {
        let arm = chain_from_urdf_str(urdf, "world", "tool").unwrap();
        let idx: Vec<_> = arm.params.joints.iter().map(|j| j.subspace_index).collect();
        assert_eq!(idx, [Some(2), Some(3), None], "{name}");
        models.push((name.to_string(), arm));
    }
    let mut rng = common::Rng::new(11);
    for name in ["baxter_right", "panda", "ur5"] {
        let m = common::model(name);
        assert!(
            m.params.joints.iter().all(|j| j.subspace_index.is_some()),
            "{name}"
        );
        models.push((name.to_string(), m));
    }
    for (name, model) in models {
        let n = model.dof();
        let mut kd = GenericChain::new(model.clone());
        for _ in 0..20 {
            let (q, qd, qdd) = rng.state(&model);
            let mut tau = vec![0.0; n];
            kd.rnea(&q, &qd, &qdd, &mut tau).unwrap();
            let mut back = vec![0.0; n];
            kd.aba(&q, &qd, &tau, &mut back).unwrap();
            let scale = qdd.iter().fold(1.0f64, |s, x| s.max(x.abs()));
            let e = common::max_abs_diff(&back, &qdd);
            assert!(e <= 1e-10 * scale, "{name}: ABA(RNEA(qdd)) off by {e:e}");
            let (mut minv, mut h) = (vec![0.0; n * n], vec![0.0; n]);
            kd.mass_matrix_inverse(&q, &mut minv).unwrap();
            kd.nonlinear(&q, &qd, &mut h).unwrap();
            let dense: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| minv[i * n + j] * (tau[j] - h[j])).sum())
                .collect();
            let e = common::max_abs_diff(&back, &dense);
            assert!(
                e <= 1e-10 * scale,
                "{name}: ABA against M^-1 (tau - h): {e:e}"
            );
        }
    }
}
