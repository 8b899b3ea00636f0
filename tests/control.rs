//! The controllers and the experiment: ideal tracking, the error dynamics of eq 36, the
//! two-equilibria fix, eq 2 vs one RNEA, generic vs generated closed loops, singularities,
//! non-finite input, the trajectory, the null space.

mod common;

use udq::experiment::{self, Backend, ExperimentConfig};
use udq::runtime::algebra::{Quat, Twist, UnitDualQuat, Vec3};
use udq::runtime::control::{
    coupled, decoupled, pose_error, ControlError, Desired, Redundancy, ResolvedAcceleration,
    ScrewTrajectory, TaskLaw, TaskState,
};
use udq::runtime::sim::{Plant, PlantConfig, SimError};
use udq::runtime::{GenericChain, Kinodynamics};

/// The paper's experiment (`experiments/baxter_paper.toml`) with the robot started on the
/// trajectory.
fn paper_on_path() -> ExperimentConfig {
    let mut c = experiment::default_config_for("baxter_right").unwrap();
    c.trajectory.robot_start_position = None;
    c.trajectory.robot_start_quaternion = None;
    c
}

fn short_config(ideal: bool) -> ExperimentConfig {
    let mut c = paper_on_path();
    c.trajectory.duration = Some(6.0);
    c.trajectory.hold = Some(1.0);
    if ideal {
        c.plant = PlantConfig::ideal();
    }
    c
}

fn baxter_setup(cfg: ExperimentConfig) -> experiment::Setup {
    experiment::setup("baxter_right", common::model("baxter_right"), cfg).unwrap()
}

#[test]
fn ideal_plant_both_laws_track_below_1e_6_after_the_transient() {
    // the experiment as specified (T = 20 s), started on the path, ideal plant
    let s = baxter_setup(ExperimentConfig {
        plant: PlantConfig::ideal(),
        ..paper_on_path()
    });
    for law in [
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        TaskLaw::Decoupled { kp: 190.0, kv: 6.0 },
    ] {
        let log = experiment::run(&s, law.name(), law, Backend::Generated).unwrap();
        let sum = experiment::summarize(&log, 2.0);
        assert!(
            sum.max_pos_m < 1e-6 && sum.max_orient_rad < 1e-6,
            "{}: {sum:?}",
            law.name()
        );
        // and the start really is on the trajectory
        assert!(log.rows[0].e_pos < 1e-10 && log.rows[0].e_orient < 1e-10);
    }
}

#[test]
fn the_error_decays_as_the_linear_dynamics_of_eq_36() {
    // Ideal plant, a pose held still, the arm started 1 cm off; control at 1 kHz so that
    // the sampled loop is close to the continuous one. Each component of ln x_e must follow
    // L'' + Kv L' + Kp L = 0 from L(0), L'(0) = 0.
    let model = common::model("baxter_right");
    let (kp, kv) = (190.0, 6.0);
    let s = baxter_setup(short_config(true));
    let target = s.trajectory.start;
    let mut kd = GenericChain::new(model.clone());
    let off = UnitDualQuat::from_rotation_translation(
        target.rotation(),
        target.translation() + Vec3::new(0.01, -0.005, 0.004),
    );
    let q0 = udq::runtime::control::solve_ik(&mut kd, &off, &s.q_start_on_path, 1e-13).unwrap();
    let law = TaskLaw::Coupled { kp, kv };
    let mut ctrl = ResolvedAcceleration::new(
        GenericChain::new(model.clone()),
        law,
        Redundancy::new(s.q_start_on_path.clone()),
    )
    .unwrap();
    let mut tick = ctrl.new_tick();
    let mut plant = Plant::new(&model, PlantConfig::ideal(), &q0);
    let des = Desired::at_rest(target);
    let dt = 1e-3;
    let l0 = pose_error(&target, &kd.fk(&q0).unwrap()).ln().to_array();
    let (zeta, wn) = (kv / (2.0 * kp.sqrt()), kp.sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let norm0 = l0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * dt;
        let x = ctrl.fk(&plant.q).unwrap();
        let l = pose_error(&target, &x).ln().to_array();
        let f = (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        for i in 0..6 {
            worst = worst.max((l[i] - l0[i] * f).abs());
        }
        ctrl.tick(&plant.q.clone(), &plant.qd.clone(), &des, &mut tick)
            .unwrap();
        plant.step(&tick.tau, dt, 1, k, t).unwrap();
    }
    assert!(
        worst < 0.03 * norm0,
        "deviation from eq 36: {worst:e} of {norm0:e}"
    );
    // the error did decay (e^{-3 t} at t = 2 s is 0.25 %)
    let l_end = pose_error(&target, &ctrl.fk(&plant.q).unwrap())
        .ln()
        .to_array();
    assert!(l_end.iter().all(|v| v.abs() < 0.01 * norm0));
}

#[test]
fn the_two_equilibria_fix_takes_the_short_way() {
    // x_c = identity; x_d a turn of 270 deg about +z, written with r_w < 0. The short way
    // is -90 deg about z: the commanded angular acceleration must be about -z.
    let (s, c) = (135f64.to_radians().sin(), 135f64.to_radians().cos());
    let x_d = UnitDualQuat::from_rotation(Quat::new(c, 0.0, 0.0, s));
    assert!(x_d.rotation().w < 0.0);
    let cur = TaskState {
        pose: UnitDualQuat::identity(),
        twist: Twist::zero(),
    };
    let des = Desired::at_rest(x_d);
    let terms = coupled(190.0, 6.0, &cur, &des);
    assert!(terms.x_e.rotation().w >= 0.0);
    let a = terms.accel.re;
    assert!(a.z < 0.0 && a.x.abs() < 1e-12 && a.y.abs() < 1e-12, "{a:?}");
    // 2 Kp ln x_e with |ln| = pi/4: the quarter turn, not three quarters
    assert!(
        (a.z + 2.0 * 190.0 * std::f64::consts::FRAC_PI_4).abs() < 1e-9,
        "{}",
        a.z
    );
    // the decoupled law's quaternion error is sign-fixed as well
    let ad = decoupled(190.0, 6.0, &cur, &des).re;
    assert!(ad.z < 0.0, "{ad:?}");
}

#[test]
fn at_the_desired_state_both_laws_command_the_feedforward() {
    let s = baxter_setup(short_config(true));
    let des = s.trajectory.sample(3.0);
    let cur = TaskState {
        pose: des.pose,
        twist: des.twist,
    };
    for law in [
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        TaskLaw::Decoupled { kp: 270.0, kv: 7.5 },
    ] {
        let a = law.acceleration(&cur, &des);
        let d = common::max_abs_diff(&a.to_array(), &des.accel.to_array());
        assert!(d < 1e-12, "{}: {d:e}", law.name());
    }
}

#[test]
fn eq_2_form_equals_one_rnea_and_generic_equals_generated() {
    let s = baxter_setup(short_config(false));
    for law in [
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        TaskLaw::Decoupled { kp: 190.0, kv: 6.0 },
    ] {
        let mut ctrl = ResolvedAcceleration::new(
            udq::generated::robot("baxter_right").unwrap(),
            law,
            Redundancy::new(s.q_start_on_path.clone()),
        )
        .unwrap();
        ctrl.set_lookahead(0.0025).unwrap();
        let mut tick = ctrl.new_tick();
        let mut rng = common::Rng::new(3);
        for _ in 0..50 {
            let (q, qd, _) = rng.state(&s.model);
            let des = s.trajectory.sample(rng.uniform(0.0, 18.0));
            ctrl.tick(&q, &qd, &des, &mut tick).unwrap();
            let eq2 = ctrl
                .torque_eq2(&tick.dynamics_q, &tick.dynamics_qd, &tick.qdd)
                .unwrap();
            let d = common::max_abs_diff(&eq2, &tick.tau_unclipped);
            assert!(d < 1e-9, "{d:e}");
        }
    }
    // the closed loops of the two paths are the same trajectory
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let a = experiment::run(&s, "a", law, Backend::Generic).unwrap();
    let b = experiment::run(&s, "b", law, Backend::Generated).unwrap();
    assert_eq!(a.rows.len(), b.rows.len());
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        assert!((ra.e_pos - rb.e_pos).abs() < 1e-9 && (ra.e_orient - rb.e_orient).abs() < 1e-9);
        assert!(common::max_abs_diff(&ra.tau, &rb.tau) < 1e-9);
    }
}

#[test]
fn near_a_singularity_the_torques_stay_bounded() {
    let model = common::model("baxter_right");
    // elbow and wrist straight: the arm is singular
    let q = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut kd = GenericChain::new(model.clone());
    let x = kd.fk(&q).unwrap();
    // a desired pose 0.5 m beyond the stretched arm, moving fast
    let far = UnitDualQuat::from_rotation_translation(
        x.rotation(),
        x.translation() + Vec3::new(0.5, -0.5, 0.0),
    );
    let des = Desired {
        pose: far,
        twist: Twist::from_array([0.0, 0.0, 1.0, 0.5, 0.0, 0.0]),
        accel: Twist::zero(),
    };
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let mut ctrl = ResolvedAcceleration::new(kd, law, Redundancy::new(q.clone())).unwrap();
    let mut tick = ctrl.new_tick();
    ctrl.tick(&q, &[0.0; 7], &des, &mut tick).unwrap();
    assert!(
        tick.sigma_min < 0.04 && tick.damping > 0.0,
        "{} {}",
        tick.sigma_min,
        tick.damping
    );
    let effort = ctrl.effort_limits().to_vec();
    for (t, e) in tick.tau.iter().zip(&effort) {
        assert!(t.is_finite() && t.abs() <= *e);
    }
    // the damped inverse bounds the commanded accelerations: |qdd| <= |a|/(2 lambda) + |null|
    let a = tick
        .accel
        .to_array()
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    let qdd = tick.qdd.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(qdd <= a / (2.0 * tick.damping) + 1.0, "{qdd} vs {a}");
}

#[test]
fn the_null_space_term_does_not_disturb_the_task() {
    let s = baxter_setup(short_config(true));
    let mut rng = common::Rng::new(11);
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let mut with = ResolvedAcceleration::new(
        udq::generated::robot("baxter_right").unwrap(),
        law,
        Redundancy::new(s.q_start_on_path.clone()),
    )
    .unwrap();
    let mut none = Redundancy::new(s.q_start_on_path.clone());
    none.null_kp = 0.0;
    none.null_kd = 0.0;
    let mut without =
        ResolvedAcceleration::new(udq::generated::robot("baxter_right").unwrap(), law, none)
            .unwrap();
    let mut kd = udq::generated::robot("baxter_right").unwrap();
    let (mut a, mut b) = (with.new_tick(), without.new_tick());
    for _ in 0..30 {
        let (q, qd, _) = rng.state(&s.model);
        let des = s.trajectory.sample(5.0);
        with.tick(&q, &qd, &des, &mut a).unwrap();
        without.tick(&q, &qd, &des, &mut b).unwrap();
        let diff: Vec<f64> = a.qdd.iter().zip(&b.qdd).map(|(x, y)| x - y).collect();
        assert!(diff.iter().any(|v| v.abs() > 1e-6), "the null term acts");
        let mut j = vec![0.0; 42];
        kd.jacobian(&q, &mut j).unwrap();
        let task = udq::runtime::control::twist_of(&j, &diff).to_array();
        assert!(task.iter().all(|v| v.abs() < 1e-9), "{task:?}");
    }
}

#[test]
fn non_finite_state_desired_pose_or_gain_is_rejected() {
    let s = baxter_setup(short_config(true));
    let q = s.q_start_on_path.clone();
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let mut ctrl = ResolvedAcceleration::new(
        Box::new(GenericChain::new(s.model.clone())) as Box<dyn Kinodynamics + Send>,
        law,
        Redundancy::new(q.clone()),
    )
    .unwrap();
    let mut tick = ctrl.new_tick();
    let des = s.trajectory.sample(1.0);
    let mut bad_q = q.clone();
    bad_q[3] = f64::NAN;
    assert!(
        matches!(ctrl.tick(&bad_q, &[0.0; 7], &des, &mut tick), Err(ControlError::NonFinite { what: "q", index: Some(3), value }) if value.is_nan())
    );
    let mut bad_qd = vec![0.0; 7];
    bad_qd[0] = f64::INFINITY;
    assert!(
        matches!(ctrl.tick(&q, &bad_qd, &des, &mut tick), Err(ControlError::NonFinite { what: "qd", index: Some(0), value }) if value == f64::INFINITY)
    );
    let mut bad_des = des;
    bad_des.accel = Twist::from_array([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]);
    let e = ctrl.tick(&q, &[0.0; 7], &bad_des, &mut tick).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NonFinite {
                what: "desired acceleration",
                index: Some(1),
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "desired acceleration[1] is not finite (NaN)");
    // gains are checked when they are set, and a refused law leaves the old one in place
    assert!(matches!(
        ctrl.set_law(TaskLaw::Decoupled {
            kp: f64::NAN,
            kv: 1.0,
        }),
        Err(ControlError::NonFinite {
            what: "gain Kp",
            index: None,
            ..
        })
    ));
    assert_eq!(ctrl.law(), law);
    assert!(matches!(
        ctrl.set_lookahead(f64::NAN),
        Err(ControlError::NonFinite {
            what: "lookahead",
            ..
        })
    ));
    let e = ctrl.set_lookahead(-1.0).unwrap_err();
    assert_eq!(e.to_string(), "lookahead = -1 must be non-negative");
    let mut bad_r = Redundancy::new(q.clone());
    bad_r.lambda_max = f64::INFINITY;
    assert!(matches!(
        ctrl.set_redundancy(bad_r),
        Err(ControlError::NonFinite {
            what: "redundancy lambda_max",
            ..
        })
    ));
    bad_r = Redundancy::new(q.clone());
    bad_r.epsilon = 0.0;
    assert!(matches!(
        ctrl.set_redundancy(bad_r),
        Err(ControlError::OutOfRange {
            what: "redundancy epsilon",
            must: "positive",
            ..
        })
    ));
    // a Tick sized for another arm is refused, not resized
    let mut small = udq::runtime::control::Tick::new(3);
    assert!(matches!(
        ctrl.tick(&q, &[0.0; 7], &des, &mut small),
        Err(ControlError::TickBuffers { dof: 7 })
    ));
    ctrl.tick(&q, &[0.0; 7], &des, &mut tick).unwrap();
    assert!(ResolvedAcceleration::new(
        GenericChain::new(s.model.clone()),
        TaskLaw::Coupled { kp: -1.0, kv: 1.0 },
        Redundancy::new(q.clone())
    )
    .is_err());
    assert!(ScrewTrajectory::new(
        Vec3::new(0.0, f64::NAN, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        s.trajectory.start,
        1.0,
        1.0
    )
    .is_err());
    // a plant fed a non-finite torque stops and names the tick
    let mut plant = Plant::new(&s.model, PlantConfig::ideal(), &q);
    let mut tau = vec![0.0; 7];
    tau[2] = f64::NAN;
    let e = plant.step(&tau, 0.005, 5, 17, 0.085).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::NonFinite { tick: 17, .. } | SimError::Dynamics { tick: 17, .. }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("tick 17"));
}

#[test]
fn the_trajectory_is_the_papers() {
    let s = baxter_setup(paper_on_path());
    let tr = &s.trajectory;
    assert_eq!(tr.angle_at(0.0), (0.0, 0.0, 0.0));
    let (th, thd, _) = tr.angle_at(20.0);
    assert!((th - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && thd == 0.0);
    assert_eq!(tr.angle_at(25.0).0, std::f64::consts::FRAC_PI_2);
    let axis = Vec3::new(0.15, -0.50, 0.0);
    for k in 0..=20 {
        let t = 20.0 * k as f64 / 20.0;
        let d = tr.sample(t);
        let p = d.pose.translation();
        // on a circle of radius 0.40 about the line, at z = 0.15 (to the 6 digits the logs
        // give the start pose in)
        let r = ((p.x - axis.x).powi(2) + (p.y - axis.y).powi(2)).sqrt();
        assert!(
            (r - 0.40).abs() < 1e-6 && (p.z - 0.15).abs() < 1e-12,
            "t {t}: r {r}"
        );
        // the end effector's y axis points at the line
        let y = d.pose.rotation_matrix().col(1);
        let to_line = Vec3::new(axis.x - p.x, axis.y - p.y, 0.0).scale(1.0 / r);
        assert!((y.dot(to_line) - 1.0).abs() < 1e-9, "t {t}");
        // the twist is the derivative of the pose: x_dot = 1/2 omega x
        let h = 1e-5;
        let (xp, xm) = (
            tr.sample(t + h).pose.to_array(),
            tr.sample(t - h).pose.to_array(),
        );
        let dx: Vec<f64> = xp
            .iter()
            .zip(xm)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect();
        let pred = (d.twist.to_dual_quat() * *d.pose.as_dual_quat())
            .scale(0.5)
            .to_array();
        if t > 0.0 && t < 20.0 {
            assert!(common::max_abs_diff(&dx, &pred) < 1e-8, "t {t}");
        }
    }
    // the start configuration is on the start pose and near the paper's q0 (whose own
    // pose is 0.15 m from the start pose)
    let x0 = GenericChain::new(s.model.clone()).fk(&s.q_start).unwrap();
    let (ep, eo) = udq::runtime::control::tracking_errors(&tr.start, &x0);
    assert!(ep < 1e-12 && eo < 1e-12);
    let q0 = [-0.3321, -0.7317, -0.5357, 1.1298, 0.2911, 1.0684, -1.6456];
    assert!(
        s.q_start.iter().zip(&q0).all(|(a, b)| (a - b).abs() < 0.5),
        "{:?}",
        s.q_start
    );
}

#[test]
fn a_start_offset_is_corrected() {
    let mut c = short_config(false);
    c.trajectory.start_offset = Some([0.0, 0.05, 0.05]);
    let s = baxter_setup(c);
    let log = experiment::run(
        &s,
        "coupled",
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        Backend::Generated,
    )
    .unwrap();
    assert!((log.rows[0].e_pos - 0.05 * 2f64.sqrt()).abs() < 1e-9);
    // the transient clips torques; from 5 s on the run tracks as well as one started on
    // the trajectory, within 2 mm (it ends in another null-space posture, which matters on
    // a plant whose masses differ from the model's)
    let nominal = experiment::run(
        &baxter_setup(short_config(false)),
        "c",
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        Backend::Generated,
    )
    .unwrap();
    let after = |l: &experiment::RunLog| {
        l.rows
            .iter()
            .filter(|r| r.t >= 5.0)
            .map(|r| r.e_pos)
            .fold(0.0, f64::max)
    };
    assert!(
        (after(&log) - after(&nominal)).abs() < 2e-3,
        "{} vs {}",
        after(&log),
        after(&nominal)
    );
}

#[test]
fn other_arms_get_a_reachable_default_experiment() {
    for robot in ["panda", "ur5"] {
        let mut c = ExperimentConfig::default();
        c.trajectory.duration = Some(6.0);
        c.trajectory.hold = Some(1.0);
        c.plant = PlantConfig::ideal();
        let s = experiment::setup(robot, common::model(robot), c).unwrap();
        let log = experiment::run(
            &s,
            "coupled",
            TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
            Backend::Generated,
        )
        .unwrap();
        let sum = experiment::summarize(&log, 2.0);
        assert!(
            sum.max_pos_m < 1e-5 && sum.max_orient_rad < 1e-5,
            "{robot}: {sum:?}"
        );
    }
}

#[test]
fn statistics_follow_the_papers_recipe() {
    // RMSE and population standard deviation
    let (rms, std) = experiment::rmse_std(&[1.0, 2.0, 3.0, 4.0]);
    assert!((rms - 7.5f64.sqrt()).abs() < 1e-15);
    assert!((std - 1.25f64.sqrt()).abs() < 1e-15);
    // tick-time quantiles from the constant-memory histogram: within its 0.1 % precision
    let mut h = experiment::TickHistogram::default();
    for ns in 1..=10_000u64 {
        h.push(ns * 100);
    }
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(
        rel(h.quantile_us(0.5), 500.0) < 0.001,
        "{}",
        h.quantile_us(0.5)
    );
    assert!(
        rel(h.quantile_us(0.99), 990.0) < 0.001,
        "{}",
        h.quantile_us(0.99)
    );
    assert_eq!(h.quantile_us(1.0), 1000.0);
    // the tuning cost rejects runs that clip or wander off
    let mut s = experiment::Summary {
        rmse_orient_rad: 0.1,
        std_orient_rad: 0.0,
        rmse_pos_m: 0.01,
        std_pos_m: 0.0,
        max_orient_rad: 0.2,
        max_pos_m: 0.02,
        rms_torque_nm: 1.0,
        tick_us_median: 1.0,
        tick_us_p99: 1.0,
        tick_us_max: 1.0,
        clipped_fraction: 0.0,
        ticks_at_bound: 0.0,
        max_torque_ratio: 0.5,
        min_scale: 1.0,
        mean_scale: 1.0,
        limit_violation_ticks: 0,
        first_limit_violation_s: None,
        max_pose_norm_err: 0.0,
    };
    assert_eq!(udq::tune::cost(&s, 10.0), Some(0.2));
    s.clipped_fraction = 0.05;
    assert_eq!(udq::tune::cost(&s, 10.0), None);
    s.clipped_fraction = 0.0;
    s.limit_violation_ticks = 1;
    assert_eq!(udq::tune::cost(&s, 10.0), None);
}

/// The factor of two between the laws' orientation stiffness: for a small rotation error
/// theta n at rest, the coupled law's `2 Kp ln x_e` commands `Kp theta n`, eq 39's
/// `Kp vec(q_e)` commands `Kp sin(theta / 2) n ~ Kp theta n / 2`, so eq 39 with `Kp_o = 2 Kp`
/// (the decoupled_matched column) commands what the coupled law does, to O(theta^3).
#[test]
fn the_decoupled_orientation_stiffness_is_half_the_coupled_one() {
    let (kp, kv) = (190.0, 6.0);
    let n = Vec3::new(1.0, 2.0, 3.0).scale(1.0 / 14f64.sqrt());
    for theta in [1e-3f64, 1e-2, 0.05] {
        let (s, c) = (0.5 * theta).sin_cos();
        let x_d = UnitDualQuat::from_rotation(Quat::new(c, s * n.x, s * n.y, s * n.z));
        let cur = TaskState {
            pose: UnitDualQuat::identity(),
            twist: Twist::zero(),
        };
        let des = Desired::at_rest(x_d);
        let w = |law: TaskLaw| law.acceleration(&cur, &des).re;
        let coupled = w(TaskLaw::Coupled { kp, kv });
        assert!((coupled - n.scale(kp * theta)).norm() < 1e-12 * kp);
        let same = w(TaskLaw::Decoupled { kp, kv });
        let matched = w(TaskLaw::DecoupledSeparate {
            kp,
            kv,
            kp_orient: 2.0 * kp,
            kv_orient: kv,
        });
        let rel = |a: Vec3<f64>, b: Vec3<f64>| (a - b).norm() / b.norm();
        // sin(theta / 2) / (theta / 2) = 1 - theta^2 / 24 + ...
        let bound = theta * theta / 24.0 * 1.01;
        assert!(rel(same.scale(2.0), coupled) <= bound, "theta {theta}");
        assert!(rel(matched, coupled) <= bound, "theta {theta}");
        // with equal gains the separate form is eq 39 itself
        let equal = w(TaskLaw::DecoupledSeparate {
            kp,
            kv,
            kp_orient: kp,
            kv_orient: kv,
        });
        assert_eq!(equal.to_array(), same.to_array());
    }
    assert!(TaskLaw::DecoupledSeparate {
        kp,
        kv,
        kp_orient: -1.0,
        kv_orient: kv
    }
    .check()
    .is_err());
}

/// A plant that compensates gravity itself (Baxter's firmware): with an exact
/// compensation model it holds any posture under zero command; the controller then
/// commands RNEA minus its model's gravity; and a run with both tracks as well as without.
#[test]
fn gravity_compensation_by_the_plant() {
    let model = common::model("baxter_right");
    let q0 = [0.3, -0.6, 0.2, 1.2, -0.4, 0.8, 0.1];
    let exact = PlantConfig {
        gravity_compensation: true,
        gravity_compensation_error: 0.0,
        ..PlantConfig::ideal()
    };
    let mut plant = Plant::new(&model, exact, &q0);
    for k in 0..200 {
        plant
            .step(&[0.0; 7], 0.005, 5, k, 0.005 * k as f64)
            .unwrap();
    }
    let drift = plant
        .q
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-9, "{drift}");
    // without the compensation the arm falls
    let mut falls = Plant::new(&model, PlantConfig::ideal(), &q0);
    falls.step(&[0.0; 7], 0.005, 5, 0, 0.0).unwrap();
    assert!(falls.qd.iter().map(|v| v.abs()).fold(0.0, f64::max) > 1e-2);
    // the command is RNEA - g
    let s = baxter_setup(short_config(true));
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let red = Redundancy::new(s.q_start_on_path.clone());
    let mut a =
        ResolvedAcceleration::new(GenericChain::new(model.clone()), law, red.clone()).unwrap();
    let mut b = ResolvedAcceleration::new(GenericChain::new(model.clone()), law, red).unwrap();
    b.set_gravity_compensated(true);
    assert!(b.gravity_compensated() && !a.gravity_compensated());
    let (mut ta, mut tb) = (a.new_tick(), b.new_tick());
    let qd = [0.05; 7];
    let des = s.trajectory.sample(1.0);
    a.tick(&q0, &qd, &des, &mut ta).unwrap();
    b.tick(&q0, &qd, &des, &mut tb).unwrap();
    let mut g = vec![0.0; 7];
    GenericChain::new(model.clone())
        .gravity(&q0, &mut g)
        .unwrap();
    for (i, gi) in g.iter().enumerate() {
        let d = ta.tau_unclipped[i] - tb.tau_unclipped[i] - gi;
        assert!(d.abs() < 1e-9, "joint {i}: {d}");
    }
    // closed loop, default plant with the compensation: tracks like the plain plant
    let mut c = short_config(false);
    c.plant.gravity_compensation = true;
    let log = experiment::run(&baxter_setup(c), "c", law, Backend::Generated).unwrap();
    let sum = experiment::summarize(&log, 2.0);
    assert!(
        sum.rmse_pos_m < 0.01 && sum.rmse_orient_rad < 0.1,
        "{sum:?}"
    );
}

/// The plant never passes a URDF position limit silently: a limit tightened across the
/// paper trajectory's wrist motion is counted, with the first tick and the joint, in the
/// run and its statistics; the unmodified run has none.
#[test]
fn joint_limit_violations_are_reported() {
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let s = baxter_setup(short_config(true));
    let clean = experiment::run(&s, "c", law, Backend::Generic).unwrap();
    assert_eq!(clean.limit_violations, 0);
    assert_eq!(
        experiment::summarize(&clean, 2.0).first_limit_violation_s,
        None
    );
    // right_w2 turns from about -1.79 to -1.88 rad in the first 6 s of the turn
    let mut tight = s.clone();
    let w2 = tight
        .model
        .joints
        .iter()
        .position(|j| j.name == "right_w2")
        .unwrap();
    tight.model.joints[w2].limits.lower = -1.82;
    let log = experiment::run(&tight, "c", law, Backend::Generic).unwrap();
    let (t, joint, q) = log.first_limit_violation.clone().expect("a violation");
    assert_eq!(joint, "right_w2");
    assert!(q < -1.82 && t > 0.5 && t < 6.0, "{t} {q}");
    assert!(log.limit_violations > 10);
    let sum = experiment::summarize(&log, 2.0);
    assert_eq!(sum.limit_violation_ticks, log.limit_violations);
    assert_eq!(sum.first_limit_violation_s, Some(t));
}

/// Joint-limit avoidance in the null space: with right_e0's upper limit tightened to
/// 0.03 rad above its start, the paper's turn drives it through the limit for over a
/// thousand ticks; with the avoidance term on (limit_kp 200, margin 0.1 rad) the arm uses
/// its redundancy to stay inside at every tick, and the task is tracked about as well.
/// The term is off unless asked for, in the paper experiment too. (On the generated path
/// the controller reads the limits the module was generated with, so the tightened limit
/// is tried on the generic path.)
#[test]
fn joint_limit_avoidance_keeps_the_arm_inside_a_limit_the_task_would_cross() {
    assert_eq!(paper_on_path().redundancy.limit_kp, 0.0);
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let mut s = baxter_setup(short_config(false));
    let e0 = s
        .model
        .joints
        .iter()
        .position(|j| j.name == "right_e0")
        .unwrap();
    s.model.joints[e0].limits.upper = s.q_start[e0] + 0.03;
    let off = experiment::run(&s, "off", law, Backend::Generic).unwrap();
    let (_, joint, _) = off
        .first_limit_violation
        .clone()
        .expect("the task crosses it");
    assert_eq!(joint, "right_e0");
    assert!(off.limit_violations > 500, "{}", off.limit_violations);
    let mut on = s.clone();
    on.config.redundancy.limit_kp = 200.0;
    on.config.redundancy.limit_margin = 0.1;
    // (the generic path: the generated robot carries the URDF's own limits)
    let log = experiment::run(&on, "on", law, Backend::Generic).unwrap();
    assert_eq!(log.limit_violations, 0, "{:?}", log.first_limit_violation);
    let (a, b) = (off.summary(), log.summary());
    assert!(
        b.rmse_orient_rad < 1.2 * a.rmse_orient_rad && b.rmse_pos_m < 1.2 * a.rmse_pos_m,
        "{a:?}\n{b:?}"
    );
    // a negative gain or margin is refused
    let mut bad = on.clone();
    bad.config.redundancy.limit_margin = -0.1;
    assert!(experiment::run(&bad, "bad", law, Backend::Generic)
        .unwrap_err()
        .to_string()
        .contains("limit_margin"));
}

/// A 6-joint arm needs no rest posture (`Redundancy::non_redundant`, also the default):
/// its ticks equal those with any rest posture, bit for bit, since the null space is
/// empty; a redundant arm refuses it with an error that says what it needs.
#[test]
fn a_non_redundant_arm_needs_no_rest_posture() {
    let model = common::model("ur5");
    let n = model.dof();
    assert_eq!(n, 6);
    let law = TaskLaw::Coupled {
        kp: 100.0,
        kv: 20.0,
    };
    let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.2 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64).cos()).collect();
    let make = |r: Redundancy| {
        ResolvedAcceleration::new(GenericChain::new(model.clone()), law, r).unwrap()
    };
    let mut plain = make(Redundancy::non_redundant());
    let mut with_rest = make(Redundancy::new(vec![1.0; n]));
    assert_eq!(Redundancy::default(), Redundancy::non_redundant());
    let start = plain.fk(&q).unwrap();
    let goal = UnitDualQuat::from_rotation_translation(
        start.rotation(),
        start.translation() + Vec3::new(0.05, 0.0, -0.05),
    );
    let des = Desired::at_rest(goal);
    let (mut a, mut b) = (plain.new_tick(), with_rest.new_tick());
    plain.tick(&q, &qd, &des, &mut a).unwrap();
    with_rest.tick(&q, &qd, &des, &mut b).unwrap();
    assert_eq!(a, b);
    assert!(a.tau.iter().any(|t| t.abs() > 1e-3), "{:?}", a.tau);
    // a 7-joint arm: refused, naming what is missing
    let baxter = common::model("baxter_right");
    let e = ResolvedAcceleration::new(GenericChain::new(baxter), law, Redundancy::default())
        .unwrap_err();
    assert!(
        e == ControlError::NoRestPosture { dof: 7 }
            && e.to_string().contains("needs a rest posture")
            && e.to_string().contains("7 entries"),
        "{e}"
    );
    // a rest posture of the wrong length is still wrong on a 6-joint arm
    let e = ResolvedAcceleration::new(
        GenericChain::new(model.clone()),
        law,
        Redundancy::new(vec![0.0; 5]),
    )
    .unwrap_err();
    assert!(e.to_string().contains("5 entries for 6 joints"), "{e}");
}
