#![allow(clippy::needless_range_loop)]
//! The torque-bounded law (issue 20): on random Baxter and Panda states with random task
//! commands, many of them infeasible, its solution satisfies every bound, is optimal
//! (checked against Clarabel, a general interior-point solver used only here, and by
//! the KKT conditions), equals the unbounded law when that is feasible, keeps the
//! commanded direction, does not depend on the warm start, and fails over cleanly.

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};
use udq::runtime::algebra::{Twist, UnitDualQuat};
use udq::runtime::control::{
    ControlError, Desired, Keep, LimitBounds, Redundancy, ResolvedAcceleration, TaskLaw,
    TorqueBound,
};
use udq::runtime::{GenericChain, Kinodynamics};

type Ctl = ResolvedAcceleration<GenericChain>;

/// A controller on `robot` with its effort limits scaled by `scale`.
fn controller(robot: &str, bound: TorqueBound, scale: f64, gravity_compensated: bool) -> Ctl {
    let model = common::model(robot);
    let n = model.dof();
    let rest = vec![0.1; n];
    let kd = GenericChain::new(model);
    let mut c = ResolvedAcceleration::new(
        kd,
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        Redundancy::new(rest),
    )
    .unwrap();
    c.scale_effort_limits(scale).unwrap();
    c.set_torque_bound(bound).unwrap();
    c.set_gravity_compensated(gravity_compensated);
    c
}

/// A random task command: a pose up to ~0.5 rad of joint motion away, a random twist
/// and a random (often large) desired acceleration.
fn command(rng: &mut common::Rng, ctl: &mut Ctl, q: &[f64]) -> Desired {
    let qt: Vec<f64> = q.iter().map(|v| v + rng.uniform(-0.5, 0.5)).collect();
    let pose: UnitDualQuat<f64> = ctl.fk(&qt).unwrap();
    let big = rng.uniform(0.0, 40.0);
    let t: [f64; 6] = core::array::from_fn(|_| rng.uniform(-1.0, 1.0));
    let a: [f64; 6] = core::array::from_fn(|_| rng.uniform(-big, big));
    Desired {
        pose,
        twist: Twist::from_array(t),
        accel: Twist::from_array(a),
    }
}

/// Everything the reference problem needs, computed from the model's own functions
/// (not from the controller's internals): `J`, `J_dot qd`, `M`, `h`, `qdd_0`.
struct Problem {
    n: usize,
    j: DMatrix<f64>,
    jdqd: DVector<f64>,
    m: DMatrix<f64>,
    h: DVector<f64>,
    qdd0: DVector<f64>,
    effort: Vec<f64>,
}

fn problem(ctl: &mut Ctl, q: &[f64], qd: &[f64], gravity_compensated: bool) -> Problem {
    let n = q.len();
    let effort = ctl.effort_limits().to_vec();
    let r = ctl.redundancy().clone();
    let kd = ctl.kinodynamics();
    let mut jac = vec![0.0; 6 * n];
    let (_, jdqd) = kd.kinematics(q, qd, &mut jac).unwrap();
    let mut m = vec![0.0; n * n];
    kd.mass_matrix(q, &mut m).unwrap();
    let mut h = vec![0.0; n];
    kd.nonlinear(q, qd, &mut h).unwrap();
    if gravity_compensated {
        let mut g = vec![0.0; n];
        kd.gravity(q, &mut g).unwrap();
        for (h, g) in h.iter_mut().zip(&g) {
            *h -= g;
        }
    }
    let qdd0 = (0..n)
        .map(|i| r.null_kp * (r.rest[i] - q[i]) - r.null_kd * qd[i])
        .collect::<Vec<_>>();
    Problem {
        n,
        j: DMatrix::from_column_slice(6, n, &jac),
        jdqd: DVector::from_column_slice(&jdqd),
        m: DMatrix::from_row_slice(n, n, &m),
        h: DVector::from_vec(h),
        qdd0: DVector::from_vec(qdd0),
        effort,
    }
}

impl Problem {
    /// The unbounded law's joint accelerations for the task acceleration `a`
    /// (undamped): `J^+ (a - J_dot qd) + (1 - J^+ J) qdd_0`.
    fn unbounded(&self, a: &DVector<f64>) -> DVector<f64> {
        let jp = self.j.clone().pseudo_inverse(1e-12).unwrap();
        let n = self.n;
        &jp * (a - &self.jdqd) + (DMatrix::identity(n, n) - &jp * &self.j) * &self.qdd0
    }

    /// The torque rows `G x <= b` of `lo <= M qdd + h <= hi` in the unknowns `qdd`.
    fn torque_rows(&self) -> (Vec<Vec<f64>>, Vec<f64>) {
        let (mut g, mut b) = (vec![], vec![]);
        for i in 0..self.n {
            let row: Vec<f64> = (0..self.n).map(|j| self.m[(i, j)]).collect();
            g.push(row.clone());
            b.push(self.effort[i] - self.h[i]);
            g.push(row.iter().map(|v| -v).collect());
            b.push(self.effort[i] + self.h[i]);
        }
        (g, b)
    }

    /// The constraints over `(qdd, s)`: the 6 equalities `J qdd - s a = -J_dot qd` first,
    /// then the torque rows and `0 <= s <= 1`.
    fn scaled_rows(&self, a: &DVector<f64>) -> (Vec<Vec<f64>>, Vec<f64>) {
        let n = self.n;
        let mut rows: Vec<Vec<f64>> = vec![];
        let mut b = vec![];
        for k in 0..6 {
            let mut r: Vec<f64> = (0..n).map(|i| self.j[(k, i)]).collect();
            r.push(-a[k]);
            rows.push(r);
            b.push(-self.jdqd[k]);
        }
        let (g, gb) = self.torque_rows();
        for (mut r, v) in g.into_iter().zip(gb) {
            r.push(0.0);
            rows.push(r);
            b.push(v);
        }
        let mut up = vec![0.0; n + 1];
        up[n] = 1.0;
        rows.push(up.clone());
        b.push(1.0);
        up[n] = -1.0;
        rows.push(up);
        b.push(0.0);
        (rows, b)
    }

    /// Level 1 by Clarabel: `max s` over `(qdd, s)`, `J qdd - s a = -J_dot qd`, the torque
    /// bounds, `0 <= s <= 1`.
    fn reference_scale(&self, a: &DVector<f64>) -> Option<f64> {
        let n = self.n;
        let (rows, b) = self.scaled_rows(a);
        let p = CscMatrix::zeros((n + 1, n + 1));
        let mut c = vec![0.0; n + 1];
        c[n] = -1.0;
        let x = solve(&p, &c, &rows, &b, 6)?;
        Some(x[n])
    }

    /// Level 2 by Clarabel at `s`: `min |qdd - qdd*(s a)|^2 / 2`, `J qdd = s a - J_dot qd`,
    /// the torque bounds. Its optimal value.
    fn reference_distance(&self, a: &DVector<f64>, s: f64) -> Option<f64> {
        let n = self.n;
        let target = self.unbounded(&(a * s));
        let mut rows: Vec<Vec<f64>> = vec![];
        let mut b = vec![];
        for k in 0..6 {
            rows.push((0..n).map(|i| self.j[(k, i)]).collect());
            b.push(s * a[k] - self.jdqd[k]);
        }
        let (g, gb) = self.torque_rows();
        rows.extend(g);
        b.extend(gb);
        let p = CscMatrix::identity(n);
        let c: Vec<f64> = target.iter().map(|v| -v).collect();
        let x = solve(&p, &c, &rows, &b, 6)?;
        let x = DVector::from_vec(x);
        Some(0.5 * (x - target).norm_squared())
    }
}

impl Problem {
    /// [`Keep::Nearest`] by Clarabel: `min |qdd - qdd*(a)|^2 / 2` over `(qdd, s)`,
    /// `J qdd - s a = -J_dot qd`, the torque bounds, `0 <= s <= 1`: `(s, value)`.
    fn reference_nearest(&self, a: &DVector<f64>) -> Option<(f64, f64)> {
        let n = self.n;
        let target = self.unbounded(a);
        let (rows, b) = self.scaled_rows(a);
        let mut p = vec![vec![0.0; n + 1]; n + 1];
        for (i, row) in p.iter_mut().enumerate().take(n) {
            row[i] = 1.0;
        }
        let p = CscMatrix::from(p.iter().map(|r| r.iter()));
        let mut c: Vec<f64> = target.iter().map(|v| -v).collect();
        c.push(0.0);
        let x = solve(&p, &c, &rows, &b, 6)?;
        let qdd = DVector::from_column_slice(&x[..n]);
        Some((x[n], 0.5 * (qdd - target).norm_squared()))
    }
}

/// `min x'Px/2 + c'x` s.t. the first `eq` rows as equalities, the rest `<=`.
fn solve(
    p: &CscMatrix<f64>,
    c: &[f64],
    rows: &[Vec<f64>],
    b: &[f64],
    eq: usize,
) -> Option<Vec<f64>> {
    let a = CscMatrix::from(rows.iter().map(|r| r.iter()));
    let cones = [ZeroConeT(eq), NonnegativeConeT(rows.len() - eq)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .tol_ktratio(1e-10)
        .max_iter(400)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(p, c, &a, b, &cones, settings).ok()?;
    solver.solve();
    (solver.solution.status == SolverStatus::Solved).then(|| solver.solution.x.clone())
}

struct Outcome {
    cases: usize,
    bounded: usize,
    compared_scale: usize,
    compared_distance: usize,
}

/// The checks of one robot over `cases` random states and commands.
fn check_robot(robot: &str, seed: u64, cases: usize, keep: Keep) -> Outcome {
    let mut rng = common::Rng::new(seed);
    let model = common::model(robot);
    let mut out = Outcome {
        cases: 0,
        bounded: 0,
        compared_scale: 0,
        compared_distance: 0,
    };
    for case in 0..cases {
        let scale = rng.uniform(0.05, 1.0);
        let gc = case % 2 == 0;
        let bound = TorqueBound::Bounded { keep, limits: None };
        let mut b = controller(robot, bound, scale, gc);
        let mut u = controller(robot, TorqueBound::Clip, scale, gc);
        let (q, qd, _) = rng.state(&model);
        let qd: Vec<f64> = qd.iter().map(|v| v * 0.5).collect();
        let des = command(&mut rng, &mut b, &q);
        let mut tb = b.new_tick();
        let mut tu = u.new_tick();
        b.tick(&q, &qd, &des, &mut tb).unwrap();
        u.tick(&q, &qd, &des, &mut tu).unwrap();
        if tb.damping != 0.0 {
            continue; // the reference below is the undamped law
        }
        out.cases += 1;
        let pr = problem(&mut b, &q, &qd, gc);
        let effort = b.effort_limits().to_vec();
        // every torque within its bound, and tau = M qdd + h
        for i in 0..pr.n {
            assert!(
                tb.tau[i].abs() <= effort[i] * (1.0 + 1e-12),
                "{robot} case {case}: joint {i}"
            );
            assert!(tb.tau[i].is_finite() && tb.qdd[i].is_finite());
        }
        if tb.bound.infeasible || tb.bound.fallback {
            assert!(
                !tb.bound.fallback,
                "{robot} case {case}: solver fallback {:?}",
                tb.bound
            );
            continue;
        }
        let qdd = DVector::from_column_slice(&tb.qdd);
        let tau = &pr.m * &qdd + &pr.h;
        for i in 0..pr.n {
            assert!(
                (tau[i] - tb.tau[i]).abs() <= 1e-9 * effort[i].max(1.0),
                "{robot} case {case}: tau = M qdd + h at joint {i}: {} vs {}",
                tau[i],
                tb.tau[i]
            );
            assert!(
                tau[i].abs() <= effort[i] + 1e-9,
                "{robot} case {case}: M qdd + h within the bound"
            );
        }
        let a = DVector::from_column_slice(&tb.accel.to_array());
        // the scaled task acceleration keeps the commanded direction: J qdd + J_dot qd = s a
        let realised = &pr.j * &qdd + &pr.jdqd;
        let want = &a * tb.bound.scale;
        assert!(
            (&realised - &want).norm() <= 1e-9 * a.norm().max(1.0),
            "{robot} case {case}: realised {realised} vs s a {want}"
        );
        if !tb.bound.at_bound() {
            // feasible: the unbounded law's torques, bit for bit
            assert_eq!(tb.tau, tu.tau, "{robot} case {case}");
            assert_eq!(tu.clipped, 0);
            continue;
        }
        out.bounded += 1;
        if keep == Keep::Nearest {
            let target = pr.unbounded(&a);
            let ours = 0.5 * (&qdd - &target).norm_squared();
            let r = pr.reference_nearest(&a);
            if let Some((s_ref, d_ref)) = r {
                out.compared_scale += 1;
                out.compared_distance += 1;
                assert!(
                    (ours - d_ref).abs() <= 1e-8 * d_ref.max(1.0),
                    "{robot} case {case}: objective {ours} vs Clarabel {d_ref}"
                );
                assert!(
                    (s_ref - tb.bound.scale).abs() <= 1e-6,
                    "{robot} case {case}: s {} vs Clarabel {s_ref}",
                    tb.bound.scale
                );
            }
            let u1 = pr.unbounded(&a) - pr.unbounded(&(&a * 0.0));
            kkt(&pr, &qdd, &target, Some((&u1, tb.bound.scale)), robot, case);
            continue;
        }
        if let Some(s_ref) = pr.reference_scale(&a) {
            out.compared_scale += 1;
            assert!(
                (s_ref - tb.bound.scale).abs() <= 1e-8,
                "{robot} case {case}: s* {} vs Clarabel {s_ref}",
                tb.bound.scale
            );
        }
        let target = pr.unbounded(&(&a * tb.bound.scale));
        let ours = 0.5 * (&qdd - &target).norm_squared();
        if let Some(d_ref) = pr.reference_distance(&a, tb.bound.scale) {
            out.compared_distance += 1;
            assert!(
                (ours - d_ref).abs() <= 1e-8 * d_ref.max(1.0),
                "{robot} case {case}: level-2 objective {ours} vs Clarabel {d_ref}"
            );
        }
        kkt(&pr, &qdd, &target, None, robot, case);
    }
    out
}

/// KKT at our solution of `min |qdd - target|^2 / 2` over `qdd = base + B x`, with `B`
/// the null space of `J` (eigenvectors of `J^T J`, not the controller's QR) and, for
/// [`Keep::Nearest`] (`scaled = Some((u1, s))`), the column `u1 = J^+ a` in front (the
/// scale `s` free in `[0, 1]`): `B^T (qdd - target) + sum_r lambda_r B^T g_r = 0` over
/// the active rows `g_r` (torque rows, and `s <= 1` or `s >= 0`), `lambda >= 0`.
fn kkt(
    pr: &Problem,
    qdd: &DVector<f64>,
    target: &DVector<f64>,
    scaled: Option<(&DVector<f64>, f64)>,
    robot: &str,
    case: usize,
) {
    let n = pr.n;
    let mut basis: Vec<DVector<f64>> = vec![];
    if let Some((u1, _)) = scaled {
        basis.push(u1.clone());
    }
    // an orthonormal basis of null(J): the eigenvectors of J^T J of eigenvalue ~0
    let jtj = pr.j.transpose() * &pr.j;
    let eig = jtj.clone().symmetric_eigen();
    for k in 0..n {
        if eig.eigenvalues[k] <= 1e-10 * jtj.trace() {
            basis.push(eig.eigenvectors.column(k).into_owned());
        }
    }
    if basis.is_empty() {
        return;
    }
    let b = DMatrix::from_columns(&basis);
    let dim = b.ncols();
    let grad = b.transpose() * (qdd - target);
    let tau = &pr.m * qdd + &pr.h;
    let mut cols: Vec<DVector<f64>> = vec![];
    for i in 0..n {
        let e = pr.effort[i];
        let row = pr.m.row(i).transpose();
        if e - tau[i] <= 1e-8 * e.max(1.0) {
            cols.push(b.transpose() * &row);
        } else if tau[i] + e <= 1e-8 * e.max(1.0) {
            cols.push(-(b.transpose() * &row));
        }
    }
    if let Some((_, s)) = scaled {
        let mut e0 = DVector::zeros(dim);
        if s >= 1.0 - 1e-12 {
            e0[0] = 1.0;
            cols.push(e0);
        } else if s <= 1e-12 {
            e0[0] = -1.0;
            cols.push(e0);
        }
    }
    if cols.len() > dim {
        return; // a vertex: the only feasible point of its neighbourhood (Clarabel checks it)
    }
    let scale = (grad.norm() + target.norm()).max(1.0);
    if cols.is_empty() {
        assert!(
            grad.norm() <= 1e-8 * scale,
            "{robot} case {case}: stationary"
        );
        return;
    }
    let g = DMatrix::from_columns(&cols);
    // least-squares multipliers of grad + G lambda = 0 (unique: at most dim rows)
    let lam = g.clone().svd(true, true).solve(&(-&grad), 1e-12).unwrap();
    let res = &grad + &g * &lam;
    assert!(
        res.norm() <= 1e-7 * scale,
        "{robot} case {case}: KKT stationarity residual {}",
        res.norm()
    );
    for l in lam.iter() {
        assert!(
            *l >= -1e-7 * lam.amax().max(1.0),
            "{robot} case {case}: negative multiplier {l}"
        );
    }
}

#[test]
fn bounded_law_is_feasible_and_optimal_on_baxter_and_panda() {
    for (robot, seed, keep) in [
        ("baxter_right", 20, Keep::Nearest),
        ("panda", 21, Keep::Nearest),
        ("baxter_right", 22, Keep::Direction),
        ("panda", 23, Keep::Direction),
    ] {
        let o = check_robot(robot, seed, 300, keep);
        eprintln!(
            "{robot} {keep:?}: {} cases, {} at a bound, {} scales and {} objectives compared",
            o.cases, o.bounded, o.compared_scale, o.compared_distance
        );
        assert!(
            o.cases >= 200,
            "{robot}: too many damped cases ({})",
            o.cases
        );
        assert!(
            o.bounded >= o.cases / 4,
            "{robot}: few bounded cases ({})",
            o.bounded
        );
        assert!(
            o.compared_scale >= o.bounded * 9 / 10,
            "{robot}: Clarabel compared too few"
        );
        assert!(
            o.compared_distance >= o.bounded / 2,
            "{robot}: level-2 compared too few"
        );
    }
}

#[test]
fn warm_and_cold_starts_agree_along_a_motion() {
    for keep in [Keep::Nearest, Keep::Direction] {
        warm_and_cold(keep);
    }
}

fn warm_and_cold(keep: Keep) {
    let robot = "baxter_right";
    let model = common::model(robot);
    let mut rng = common::Rng::new(5);
    let bound = TorqueBound::Bounded { keep, limits: None };
    let mut warm = controller(robot, bound, 0.3, true);
    let mut cold = controller(robot, bound, 0.3, true);
    cold.bounded_solver().unwrap().warm_start = false;
    let (q0, _, _) = rng.state(&model);
    let des = command(&mut rng, &mut warm, &q0);
    let (mut tw, mut tc) = (warm.new_tick(), cold.new_tick());
    let mut bounded = 0;
    for k in 0..200 {
        let t = k as f64 * 0.005;
        let q: Vec<f64> = q0
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.2 * (t + i as f64).sin())
            .collect();
        let qd: Vec<f64> = (0..q.len()).map(|i| 0.2 * (t + i as f64).cos()).collect();
        warm.tick(&q, &qd, &des, &mut tw).unwrap();
        cold.tick(&q, &qd, &des, &mut tc).unwrap();
        bounded += usize::from(tw.bound.at_bound());
        assert_eq!(tw.bound.infeasible, tc.bound.infeasible);
        assert!((tw.bound.scale - tc.bound.scale).abs() <= 1e-10, "tick {k}");
        assert!(
            common::max_abs_diff(&tw.tau, &tc.tau) <= 1e-9,
            "tick {k}: {:?} vs {:?}",
            tw.tau,
            tc.tau
        );
    }
    assert!(bounded >= 100, "only {bounded} bounded ticks");
}

#[test]
fn feedforward_rule_keeps_the_feedforward_part() {
    let robot = "panda";
    let model = common::model(robot);
    let mut rng = common::Rng::new(9);
    let keep = TorqueBound::Bounded {
        keep: Keep::Feedforward,
        limits: None,
    };
    let mut kept = 0;
    for _ in 0..200 {
        let mut c = controller(robot, keep, 0.3, true);
        let (q, qd, _) = rng.state(&model);
        let des = command(&mut rng, &mut c, &q);
        let mut t = c.new_tick();
        c.tick(&q, &qd, &des, &mut t).unwrap();
        if t.damping != 0.0 || !t.bound.at_bound() || t.bound.keep != Keep::Feedforward {
            continue;
        }
        kept += 1;
        let pr = problem(&mut c, &q, &qd, true);
        let law = c.law();
        let state = t.state;
        let ff = DVector::from_column_slice(&law.feedforward(&state, &des).to_array());
        let a = DVector::from_column_slice(&t.accel.to_array());
        let want = &ff + (&a - &ff) * t.bound.scale;
        let realised = &pr.j * DVector::from_column_slice(&t.qdd) + &pr.jdqd;
        assert!((realised - &want).norm() <= 1e-9 * a.norm().max(1.0));
    }
    assert!(kept >= 20, "only {kept} cases kept the feed-forward part");
}

#[test]
fn limits_that_cannot_hold_gravity_fall_back_to_clipping_flagged() {
    let robot = "baxter_right";
    let model = common::model(robot);
    let mut rng = common::Rng::new(3);
    let mut c = controller(robot, TorqueBound::BOUNDED, 0.01, false);
    let mut clip = controller(robot, TorqueBound::Clip, 0.01, false);
    for _ in 0..20 {
        let (q, qd, _) = rng.state(&model);
        let des = command(&mut rng, &mut c, &q);
        let mut t = c.new_tick();
        c.tick(&q, &qd, &des, &mut t).unwrap();
        assert!(
            t.bound.infeasible,
            "0.01 x the effort limits cannot hold Baxter's arm"
        );
        // the documented fallback: what clipping commands
        let mut tc = clip.new_tick();
        clip.tick(&q, &qd, &des, &mut tc).unwrap();
        assert_eq!(t.tau, tc.tau);
        for (tau, e) in t.tau.iter().zip(c.effort_limits()) {
            assert!(tau.is_finite() && tau.abs() <= *e);
        }
        assert!(t.clipped > 0);
    }
}

#[test]
fn singular_arm_and_non_finite_state() {
    let robot = "baxter_right";
    let mut c = controller(robot, TorqueBound::BOUNDED, 0.2, true);
    let n = c.dof();
    // the arm stretched straight: a singular Jacobian, damped
    let q = vec![0.0; n];
    let qd = vec![0.3; n];
    let pose = c.fk(&q).unwrap();
    let des = Desired {
        pose,
        twist: Twist::zero(),
        accel: Twist::from_array([30.0, -20.0, 10.0, 5.0, 5.0, -5.0]),
    };
    let mut t = c.new_tick();
    c.tick(&q, &qd, &des, &mut t).unwrap();
    assert!(t.damping > 0.0, "the stretched arm is singular");
    for (tau, e) in t.tau.iter().zip(c.effort_limits()) {
        assert!(tau.is_finite() && tau.abs() <= *e);
    }
    let mut bad = q.clone();
    bad[2] = f64::NAN;
    assert!(matches!(
        c.tick(&bad, &qd, &des, &mut t),
        Err(ControlError::NonFinite {
            what: "q",
            index: Some(2),
            ..
        })
    ));
    // too many joints for the fixed buffers is a typed error, not a panic
    let big =
        udq::runtime::model::chain_from_urdf_str(&common::long_chain(13), "l0", "l13").unwrap();
    let mut c = ResolvedAcceleration::new(
        GenericChain::new(big),
        TaskLaw::Coupled { kp: 1.0, kv: 1.0 },
        Redundancy::new(vec![0.0; 13]),
    )
    .unwrap();
    assert!(matches!(
        c.set_torque_bound(TorqueBound::BOUNDED),
        Err(ControlError::TooManyJoints { dof: 13, max: 12 })
    ));
}

/// A joint driven as hard as the acceleration bounds allow, towards its limit, at 200 Hz:
/// it never crosses the limit or its velocity limit.
#[test]
fn limit_bounds_never_cross_a_limit() {
    let lb = LimitBounds {
        period: 0.005,
        max_deceleration: 20.0,
    };
    let mut rng = common::Rng::new(11);
    for _ in 0..200 {
        let (lo, hi) = (-1.0, rng.uniform(-0.5, 2.0));
        let vmax = rng.uniform(0.5, 3.0);
        let mut q = rng.uniform(lo, hi);
        let mut qd = rng.uniform(-vmax, vmax);
        for _ in 0..400 {
            let (a_lo, a_hi) = lb.interval(q, qd, (lo, hi), vmax);
            assert!(a_lo <= a_hi);
            // the hardest push the bounds allow, alternating direction now and then
            let a = if rng.uniform(0.0, 1.0) < 0.9 {
                a_hi
            } else {
                a_lo
            };
            let a = a.clamp(-1e3, 1e3);
            q += qd * lb.period + 0.5 * a * lb.period * lb.period;
            qd += a * lb.period;
            assert!(
                q <= hi + 1e-9 && q >= lo - 1e-9,
                "q = {q} outside [{lo}, {hi}]"
            );
            assert!(qd.abs() <= vmax + 1e-9, "qd = {qd}");
        }
    }
}

/// With limit bounds on, the commanded joint accelerations respect them in every tick.
#[test]
fn limit_bounds_enter_the_tick() {
    let robot = "panda";
    let model = common::model(robot);
    let lb = LimitBounds {
        period: 0.005,
        max_deceleration: 20.0,
    };
    let mut c = controller(
        robot,
        TorqueBound::Bounded {
            keep: Keep::Nearest,
            limits: Some(lb),
        },
        1.0,
        true,
    );
    let mut rng = common::Rng::new(13);
    let mut active = 0;
    for _ in 0..200 {
        let (q, qd, _) = rng.state(&model);
        let qd: Vec<f64> = qd.iter().map(|v| v * 2.0).collect();
        let des = command(&mut rng, &mut c, &q);
        let mut t = c.new_tick();
        c.tick(&q, &qd, &des, &mut t).unwrap();
        if t.bound.infeasible {
            continue;
        }
        assert!(!t.bound.fallback);
        active += usize::from(t.bound.at_bound());
        for i in 0..q.len() {
            let l = c.kinodynamics().joint_limits(i);
            let kind = c.kinodynamics().joint_kind(i);
            let (a_lo, a_hi) = lb.interval(q[i], qd[i], l.position_bounds(kind), l.velocity);
            assert!(
                t.qdd[i] >= a_lo - 1e-9 * a_lo.abs().max(1.0)
                    && t.qdd[i] <= a_hi + 1e-9 * a_hi.abs().max(1.0),
                "joint {i}: {} not in [{a_lo}, {a_hi}], {:?}",
                t.qdd[i],
                t.bound
            );
        }
    }
    assert!(active >= 20);
}

/// The bounded tick on every manifest robot, generated and generic: the same torques,
/// within the bounds.
#[test]
fn bounded_tick_on_every_manifest_robot_and_both_paths() {
    let mut rng = common::Rng::new(17);
    for (name, model) in common::manifest_models() {
        let n = model.dof();
        let make = |kd: Box<dyn Kinodynamics + Send>| {
            let mut c = ResolvedAcceleration::new(
                kd,
                TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
                Redundancy::new(vec![0.0; n]),
            )
            .unwrap();
            c.scale_effort_limits(0.2).unwrap();
            c.set_gravity_compensated(true);
            c.set_torque_bound(TorqueBound::BOUNDED).unwrap();
            c
        };
        let mut gen = make(udq::generated::robot(&name).unwrap());
        let mut gnc = make(Box::new(GenericChain::new(model.clone())));
        let (mut tg, mut tc) = (gen.new_tick(), gnc.new_tick());
        let mut bounded = 0;
        for _ in 0..40 {
            let (q, qd, _) = rng.state(&model);
            let qt: Vec<f64> = q.iter().map(|v| v + rng.uniform(-0.3, 0.3)).collect();
            let a: [f64; 6] = core::array::from_fn(|_| rng.uniform(-30.0, 30.0));
            let des = Desired {
                pose: gen.fk(&qt).unwrap(),
                twist: Twist::zero(),
                accel: Twist::from_array(a),
            };
            gen.tick(&q, &qd, &des, &mut tg).unwrap();
            gnc.tick(&q, &qd, &des, &mut tc).unwrap();
            bounded += usize::from(tg.bound.at_bound());
            assert_eq!(tg.bound.at_bound(), tc.bound.at_bound(), "{name}");
            let scale = tg.tau.iter().fold(1.0f64, |m, t| m.max(t.abs()));
            assert!(
                common::max_abs_diff(&tg.tau, &tc.tau) <= 1e-8 * scale,
                "{name}: generated {:?} vs generic {:?}",
                tg.tau,
                tc.tau
            );
            for (t, e) in tg.tau.iter().zip(gen.effort_limits()) {
                assert!(t.abs() <= *e, "{name}");
            }
        }
        assert!(bounded >= 10, "{name}: {bounded} bounded ticks");
    }
}
