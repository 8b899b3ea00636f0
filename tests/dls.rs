//! The SVD-free damped least squares of the controller (`runtime/src/control/dls.rs`)
//! against nalgebra's SVD: the smallest singular value (with its stated error bound), the
//! damped inverse, the null-space term and its exactness, the n < 6 form on a 5-joint arm.

mod common;

use nalgebra::{DMatrix, DVector};
use udq::runtime::control::dls::{DampedLeastSquares, DlsError, PROJECTION_FLOOR, SIGMA_TOL};
use udq::runtime::control::{Desired, Redundancy, ResolvedAcceleration, TaskLaw};
use udq::runtime::model::chain_from_urdf_file;
use udq::runtime::sim::{Plant, PlantConfig};
use udq::runtime::{GenericChain, Kinodynamics};

const EPS: f64 = 0.04;
const LMAX: f64 = 0.04;

/// A 6 x n matrix `U diag(s) V^T` with random orthogonal U, V (column-major slice).
fn with_singular_values(rng: &mut common::Rng, n: usize, s: &[f64]) -> Vec<f64> {
    let rand = |rng: &mut common::Rng, r: usize, c: usize| {
        DMatrix::from_fn(r, c, |_, _| rng.uniform(-1.0, 1.0))
    };
    let u = rand(rng, 6, 6).qr().q();
    let v = rand(rng, n, n).qr().q();
    let k = 6.min(n);
    let mut d = DMatrix::zeros(6, n);
    for i in 0..k {
        d[(i, i)] = s[i];
    }
    let j = u * d * v.transpose();
    j.as_slice().to_vec()
}

/// The smallest singular value of J from the eigenvalues of its Gram matrix (`J J^T`
/// for n >= 6, `J^T J` below), and that matrix's trace.
fn reference_sigma_min(jac: &[f64]) -> (f64, f64) {
    let n = jac.len() / 6;
    let j = DMatrix::from_column_slice(6, n, jac);
    let g = if n >= 6 {
        &j * j.transpose()
    } else {
        j.transpose() * &j
    };
    let trace = g.trace();
    (g.symmetric_eigenvalues().min().max(0.0).sqrt(), trace)
}

/// Whether nalgebra's SVD of J is trustworthy: it recomposes J. (nalgebra 0.33 loses
/// accuracy near small singular values, dimforge/nalgebra#1172: on some of the
/// rank-deficient matrices here `U S V^T` misses J by 1e-3.)
fn svd_recomposes(jac: &[f64]) -> bool {
    let n = jac.len() / 6;
    let j = DMatrix::from_column_slice(6, n, jac);
    let re = j.clone().svd(true, true).recompose().unwrap();
    (re - &j).abs().max() <= 1e-12 * (1.0 + j.abs().max())
}

/// The damped solution in SVD form: `V diag(s / (s^2 + l^2)) U^T b + (1 - V V^T) qdd_0`
/// (the exact projector; where `J J^T` is singular to rounding, the damped stand-in
/// `qdd_0 - J# J qdd_0`).
fn svd_reference(jac: &[f64], b: &[f64; 6], qdd_0: Option<&[f64]>, lambda2: f64) -> Vec<f64> {
    let n = jac.len() / 6;
    let j = DMatrix::from_column_slice(6, n, jac);
    let q0 = DVector::from_column_slice(qdd_0.unwrap_or(&vec![0.0; n]));
    let svd = j.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let s = &svd.singular_values;
    let trace: f64 = s.iter().map(|x| x * x).sum();
    let exact = s.min().powi(2) >= PROJECTION_FLOOR * trace;
    let damped = |r: DVector<f64>| {
        let utr = u.transpose() * r;
        let c = DVector::from_fn(s.len(), |i, _| s[i] / (s[i] * s[i] + lambda2) * utr[i]);
        vt.transpose() * c
    };
    let b = DVector::from_column_slice(b);
    let out = if exact {
        damped(b) + &q0 - vt.transpose() * (&vt * &q0)
    } else {
        damped(b - &j * &q0) + &q0
    };
    out.iter().copied().collect()
}

/// The same damped solution by nalgebra's dense Cholesky: `J^T (J J^T + l^2)^-1 b` plus
/// `(1 - J^T (J J^T)^-1 J) qdd_0` (n >= 6), `(J^T J + l^2)^-1 J^T b` (n < 6).
fn dense_reference(jac: &[f64], b: &[f64; 6], qdd_0: Option<&[f64]>, lambda2: f64) -> Vec<f64> {
    let n = jac.len() / 6;
    let j = DMatrix::from_column_slice(6, n, jac);
    let b = DVector::from_column_slice(b);
    if n < 6 {
        let a = j.transpose() * &j + DMatrix::identity(n, n) * lambda2;
        return a
            .cholesky()
            .unwrap()
            .solve(&(j.transpose() * b))
            .as_slice()
            .to_vec();
    }
    let jjt = &j * j.transpose();
    let a = &jjt + DMatrix::identity(6, 6) * lambda2;
    let mut out = j.transpose() * a.clone().cholesky().unwrap().solve(&b);
    if let Some(q0) = qdd_0 {
        let q0 = DVector::from_column_slice(q0);
        let trace = jjt.trace();
        let exact = jjt.clone().symmetric_eigenvalues().min() >= PROJECTION_FLOOR * trace;
        let y = if exact {
            jjt.clone().cholesky().unwrap().solve(&(&j * &q0))
        } else {
            a.cholesky().unwrap().solve(&(&j * &q0))
        };
        out += &q0 - j.transpose() * y;
    }
    out.as_slice().to_vec()
}

fn damping2(sigma: f64) -> f64 {
    if sigma < EPS {
        (1.0 - (sigma / EPS).powi(2)) * LMAX * LMAX
    } else {
        0.0
    }
}

/// Checks one Jacobian; returns whether sigma_min was computed (not just bounded).
fn check_one(dls: &mut DampedLeastSquares, jac: &[f64], rng: &mut common::Rng, what: &str) -> bool {
    let n = jac.len() / 6;
    let b: [f64; 6] = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
    let q0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let null = (n > 6).then_some(q0.as_slice());
    let mut out = vec![f64::NAN; n];
    let info = dls.solve(jac, &b, null, &mut out).unwrap();
    let (sigma, trace) = reference_sigma_min(jac);
    let floor = 64.0 * f64::EPSILON * trace + 1e-14 * trace;
    let (est2, ref2) = (info.sigma_min.powi(2), sigma * sigma);
    if info.sigma_min_exact {
        // the stated bound: 0 <= est^2 - sigma^2 <= tol sigma^2 + floor (to rounding)
        assert!(
            est2 - ref2 >= -floor && est2 - ref2 <= SIGMA_TOL * ref2 + floor,
            "{what}: sigma_min {} vs SVD {sigma} (rel {:.1e})",
            info.sigma_min,
            (info.sigma_min - sigma) / sigma
        );
    } else {
        // a certified lower bound, and one that rules damping out
        assert!(
            est2 <= ref2 * (1.0 + 1e-12) + floor && info.sigma_min >= EPS,
            "{what}: bound {} vs SVD {sigma}",
            info.sigma_min
        );
        assert!(sigma >= EPS, "{what}: skipped although sigma = {sigma}");
    }
    // the damping follows the rule with the true sigma (to the bound above)
    let l2 = damping2(sigma);
    assert!(
        (info.damping.powi(2) - l2).abs() <= 2.0 * SIGMA_TOL * LMAX * LMAX + 1e-12,
        "{what}: damping {} vs {}",
        info.damping,
        l2.sqrt()
    );
    // the solution equals the SVD form of the same damped inverse (where nalgebra's SVD
    // is right)
    let cond = if sigma > 0.0 {
        1.0 / sigma.max(LMAX)
    } else {
        1.0 / LMAX
    };
    // the null-space projection carries rounding amplified by cond(J J^T), as any
    // pseudo-inverse does (both sides here)
    let null_tol = match null {
        Some(q0) if sigma > 0.0 => {
            let kappa = trace / (sigma * sigma);
            16.0 * f64::EPSILON * kappa * (1.0 + q0.iter().map(|v| v * v).sum::<f64>().sqrt())
        }
        _ => 0.0,
    };
    if svd_recomposes(jac) {
        let reference = svd_reference(jac, &b, null, info.damping.powi(2));
        let scale = reference.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let d = common::max_abs_diff(&out, &reference);
        assert!(
            d <= 1e-9 * scale * cond + null_tol,
            "{what}: solution off the SVD form by {d:e} (scale {scale:e}, sigma {sigma:e})"
        );
    }
    // tight: nalgebra's dense Cholesky of the same normal equations
    let dense = dense_reference(jac, &b, null, info.damping.powi(2));
    let d = common::max_abs_diff(&out, &dense);
    let scale = dense.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    assert!(
        d <= 1e-11 * scale * cond + null_tol,
        "{what}: solution off the dense form by {d:e} (scale {scale:e}, sigma {sigma:e})"
    );
    info.sigma_min_exact
}

#[test]
fn sigma_min_and_the_solution_match_the_svd_on_random_and_near_singular_jacobians() {
    let mut rng = common::Rng::new(42);
    let mut exact = 0;
    let mut skipped = 0;
    for n in [6usize, 7, 9, 3, 5] {
        let k = 6.min(n);
        let mut dls = DampedLeastSquares::new(EPS, LMAX);
        for trial in 0..200 {
            // singular values: random, one or two small ones, exact zeros, clustered
            let mut s: Vec<f64> = (0..k).map(|_| rng.uniform(0.05, 2.0)).collect();
            match trial % 8 {
                0 => s[k - 1] = 10f64.powf(rng.uniform(-9.0, -1.0)),
                1 => {
                    s[k - 1] = 10f64.powf(rng.uniform(-6.0, -1.3));
                    s[0] = s[k - 1] * (1.0 + 1e-3);
                }
                2 => s[k - 1] = 0.0,
                3 => s[k - 1] = EPS * rng.uniform(0.9, 1.1),
                4 => s[k - 1] = EPS * rng.uniform(1.0, 3.0),
                5 => s.iter_mut().for_each(|v| *v = 0.03 * (1.0 + 1e-6 * *v)),
                _ => {}
            }
            let jac = with_singular_values(&mut rng, n, &s);
            if check_one(
                &mut dls,
                &jac,
                &mut rng,
                &format!("n {n} trial {trial} s {s:?}"),
            ) {
                exact += 1;
            } else {
                skipped += 1;
            }
        }
    }
    // both branches are exercised
    assert!(
        exact > 100 && skipped > 100,
        "exact {exact}, skipped {skipped}"
    );
}

#[test]
fn baxter_jacobians_along_random_states_and_at_the_stretched_singularity() {
    let model = common::model("baxter_right");
    let mut kd = GenericChain::new(model.clone());
    let mut rng = common::Rng::new(5);
    let mut dls = DampedLeastSquares::new(EPS, LMAX);
    let mut jac = vec![0.0; 42];
    for i in 0..300 {
        let (q, _, _) = rng.state(&model);
        kd.jacobian(&q, &mut jac).unwrap();
        check_one(&mut dls, &jac, &mut rng, &format!("random state {i}"));
    }
    // stretched arm: singular; sigma_min is computed, damping is (almost) lambda_max
    kd.jacobian(&[0.0; 7], &mut jac).unwrap();
    assert!(check_one(&mut dls, &jac, &mut rng, "q = 0"));
    // along a slow motion near the singularity the warm start needs few iterations
    let mut worst = 0;
    for k in 0..50 {
        let q: Vec<f64> = (0..7)
            .map(|i| 1e-3 * (k as f64) * (i as f64 + 1.0) * 0.1)
            .collect();
        kd.jacobian(&q, &mut jac).unwrap();
        let mut out = vec![0.0; 7];
        let info = dls.solve(&jac, &[0.1; 6], None, &mut out).unwrap();
        assert!(info.sigma_min_exact);
        if k > 0 {
            worst = worst.max(info.iterations);
        }
    }
    assert!(worst <= 8, "warm-started iterations: {worst}");
}

#[test]
fn the_null_space_term_is_exact_unless_the_jacobian_is_singular_to_rounding() {
    let mut rng = common::Rng::new(9);
    let (mut exact, mut bounded) = (0, 0);
    for trial in 0..300 {
        let n = 7 + trial % 3;
        let mut s: Vec<f64> = (0..6).map(|_| rng.uniform(0.05, 2.0)).collect();
        match trial % 3 {
            1 => s[5] = 10f64.powf(rng.uniform(-4.0, -1.4)),
            2 => s[5] = 0.0,
            _ => {}
        }
        let jac = with_singular_values(&mut rng, n, &s);
        let j = DMatrix::from_column_slice(6, n, &jac);
        let q0: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let mut dls = DampedLeastSquares::new(EPS, LMAX);
        // with b = 0 the solve returns N qdd_0 alone
        let mut out = vec![0.0; n];
        let info = dls.solve(&jac, &[0.0; 6], Some(&q0), &mut out).unwrap();
        let nq = DVector::from_column_slice(&out);
        let task = (&j * &nq).norm();
        let jq = &j * DVector::from_column_slice(&q0);
        let jq0 = jq.norm();
        if s[5] > 0.0 {
            // damped or not: the posture term leaves the task alone
            assert!(
                task <= 1e-9,
                "trial {trial} (s {:e}, damping {}): |J N qdd_0| = {task:e}",
                s[5],
                info.damping
            );
            // and N is the orthogonal projector onto the null space: N qdd_0 = q0 - V V^T q0
            let vt = j.clone().svd(false, true).v_t.unwrap();
            let q0v = DVector::from_column_slice(&q0);
            let proj = &q0v - vt.transpose() * (&vt * &q0v);
            // to rounding amplified by cond(J J^T), along directions J maps to ~0
            let kappa = (s.iter().fold(0.0f64, |m, v| m.max(*v)) / s[5]).powi(2);
            let d = (&nq - proj).norm();
            let tol = (1e-12 + 16.0 * f64::EPSILON * kappa) * (1.0 + q0v.norm());
            assert!(d <= tol, "trial {trial} (s {:e}): {d:e} > {tol:e}", s[5]);
            exact += 1;
        } else {
            // singular to rounding: the damped stand-in, bounded by |J qdd_0| and equal to
            // lambda^2 (J J^T + lambda^2 I)^-1 J qdd_0
            assert!(info.damping > 0.0);
            assert!(
                task <= jq0 * (1.0 + 1e-12),
                "trial {trial}: {task:e} > {jq0:e}"
            );
            let l2 = info.damping.powi(2);
            let a = &j * j.transpose() + DMatrix::identity(6, 6) * l2;
            let leak = a.cholesky().unwrap().solve(&jq) * l2;
            assert!(
                ((&j * &nq) - leak).norm() <= 1e-9 * (1.0 + jq0),
                "trial {trial}"
            );
            bounded += 1;
        }
    }
    assert!(exact > 150 && bounded > 50);
}

#[test]
fn non_finite_or_undampable_jacobians_are_errors() {
    let mut dls = DampedLeastSquares::new(EPS, LMAX);
    let mut jac = vec![0.1; 42];
    jac[17] = f64::NAN;
    let mut out = vec![0.0; 7];
    assert_eq!(
        dls.solve(&jac, &[0.0; 6], None, &mut out),
        Err(DlsError::NonFinite)
    );
    // a Jacobian that does not fit the output
    assert_eq!(
        dls.solve(&[0.0; 36], &[0.0; 6], None, &mut out),
        Err(DlsError::Dimension { jac: 36, n: 7 })
    );
    // rank one, and no damping allowed
    let jac = vec![1.0; 42];
    let mut undamped = DampedLeastSquares::new(EPS, 0.0);
    assert_eq!(
        undamped.solve(&jac, &[1.0; 6], None, &mut out),
        Err(DlsError::Singular)
    );
    // with damping the same Jacobian is solved, finitely
    let info = dls.solve(&jac, &[1.0; 6], None, &mut out).unwrap();
    assert!(info.sigma_min_exact && info.sigma_min < 1e-6 && out.iter().all(|v| v.is_finite()));
}

#[test]
fn a_five_joint_arm_uses_the_n_by_n_form_and_converges_to_a_reachable_pose() {
    // UR5 up to its wrist_2 link: 5 joints
    let model = chain_from_urdf_file(
        common::repo().join("robots/ur5.urdf"),
        "base_link",
        "wrist_2_link",
    )
    .unwrap();
    assert_eq!(model.dof(), 5);
    let mut kd = GenericChain::new(model.clone());
    let q_target = [0.3, -1.2, 1.4, -0.8, 0.6];
    let target = kd.fk(&q_target).unwrap();
    let q0: Vec<f64> = q_target.iter().map(|v| v + 0.05).collect();
    let (kp, kv) = (100.0, 20.0);
    let mut ctrl = ResolvedAcceleration::new(
        GenericChain::new(model.clone()),
        TaskLaw::Coupled { kp, kv },
        Redundancy::new(q0.clone()),
    )
    .unwrap();
    let mut tick = ctrl.new_tick();
    let des = Desired::at_rest(target);
    // one tick: the commanded qdd is the least-squares solution (J^T J)^-1 J^T b
    ctrl.tick(&q0, &[0.0; 5], &des, &mut tick).unwrap();
    let mut jac = vec![0.0; 30];
    kd.jacobian(&q0, &mut jac).unwrap();
    let jdqd = kd.jdot_qd(&q0, &[0.0; 5]).unwrap();
    let a = tick.accel.to_array();
    let b: Vec<f64> = (0..6).map(|k| a[k] - jdqd[k]).collect();
    let j = DMatrix::from_column_slice(6, 5, &jac);
    let ls = j.clone().pseudo_inverse(1e-14).unwrap() * DVector::from_column_slice(&b);
    assert!(tick.sigma_min_exact || tick.sigma_min >= EPS);
    assert_eq!(tick.damping, 0.0, "sigma_min {}", tick.sigma_min);
    let d = common::max_abs_diff(&tick.qdd, ls.as_slice());
    assert!(d < 1e-9, "{d:e}");
    // closed loop on the ideal plant, 1 kHz: the reachable pose is reached
    let mut plant = Plant::new(&model, PlantConfig::ideal(), &q0);
    for k in 0..3000 {
        ctrl.tick(&plant.q.clone(), &plant.qd.clone(), &des, &mut tick)
            .unwrap();
        plant.step(&tick.tau, 1e-3, 1, k, k as f64 * 1e-3).unwrap();
    }
    let (ep, eo) = udq::runtime::control::tracking_errors(&target, &kd.fk(&plant.q).unwrap());
    assert!(ep < 1e-6 && eo < 1e-6, "{ep:e} m, {eo:e} rad");
}
