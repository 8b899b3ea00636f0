//! The paper's experiment as the authors ran it (`experiments/baxter_paper.toml`): the
//! default for baxter_right, the logs' desired trajectory and start pose, the paper's
//! three gain columns and the columns it did not have. The logged values below are copied
//! from the authors' hardware logs (not shipped, see `experiments/baxter_paper.toml`),
//! each with the file and time stamp it comes from, so this passes in any clone.

mod common;

use udq::experiment::{self, ExperimentConfig, Gains};
use udq::runtime::algebra::{Quat, UnitDualQuat, Vec3};
use udq::runtime::control::{tracking_errors, TaskLaw};
use udq::runtime::{GenericChain, Kinodynamics};

fn paper() -> ExperimentConfig {
    experiment::default_config_for("baxter_right").unwrap()
}

fn pose(p: [f64; 3], q: [f64; 4]) -> UnitDualQuat<f64> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    UnitDualQuat::from_rotation_translation(
        Quat::new(q[0] / n, q[1] / n, q[2] / n, q[3] / n),
        Vec3::from_f64(p),
    )
}

#[test]
fn baxter_runs_the_bundled_paper_experiment_by_default() {
    let c = paper();
    assert_eq!(c.robot.as_deref(), Some("baxter_right"));
    assert_eq!(c.gains.get("coupled"), Some(Gains { kp: 190.0, kv: 6.0 }));
    assert_eq!(
        c.gains.get("decoupled_same"),
        Some(Gains { kp: 190.0, kv: 6.0 })
    );
    assert_eq!(
        c.gains.get("decoupled_opt"),
        Some(Gains { kp: 270.0, kv: 7.5 })
    );
    assert_eq!(c.control_rate, 200.0);
    assert_eq!(c.transient, 2.0);
    assert_eq!(c.trajectory.duration, Some(20.0));
    assert_eq!(c.trajectory.hold, Some(0.0));
    // the columns: the paper's three, then the matched one (Kp_o = 2 Kp, Kv_o = Kv)
    let cols = udq::track::columns(&c, None);
    let keys: Vec<&str> = cols.iter().map(|c| c.key).collect();
    assert_eq!(
        keys,
        [
            "coupled",
            "decoupled_same",
            "decoupled_opt",
            "decoupled_matched"
        ]
    );
    assert_eq!(cols[2].law, TaskLaw::Decoupled { kp: 270.0, kv: 7.5 });
    assert_eq!(cols[3].law.gains(), (190.0, 6.0));
    assert_eq!(cols[3].law.orientation_gains(), (380.0, 6.0));
    // other arms have no bundled experiment: their trajectory is derived from the arm
    assert_eq!(
        experiment::default_config_for("ur5").unwrap(),
        ExperimentConfig::default()
    );
}

#[test]
fn the_robot_starts_at_the_logs_first_measured_pose() {
    let s = experiment::setup("baxter_right", common::model("baxter_right"), paper()).unwrap();
    // dq_190_6_20secs.csv, t = 0.00235872: the first measured pose
    let logged = pose(
        [0.155389, -1.01551, 0.255761],
        [-0.0607312, -0.0355167, 0.992667, -0.0982896],
    );
    let x0 = GenericChain::new(s.model.clone()).fk(&s.q_start).unwrap();
    let (ep, eo) = tracking_errors(&logged, &x0);
    assert!(ep < 1e-3 && eo < 0.1f64.to_radians(), "{ep} m, {eo} rad");
    // about 0.2 m from the trajectory's start, as in the logs
    let (ep, _) = tracking_errors(&s.trajectory.start, &x0);
    assert!((ep - 0.2042).abs() < 1e-3, "{ep}");
    // a run starts there, and its statistics start after the 2 s transient
    let mut c = paper();
    c.trajectory.duration = Some(2.5);
    let s = experiment::setup("baxter_right", common::model("baxter_right"), c).unwrap();
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let log = experiment::run(&s, "coupled", law, experiment::Backend::Generated).unwrap();
    let r0 = &log.rows[0];
    let x = pose(r0.p_c, r0.quat_c);
    let (ep, eo) = tracking_errors(&logged, &x);
    assert!(ep < 1e-3 && eo < 0.1f64.to_radians(), "{ep} m, {eo} rad");
    let all = experiment::summarize(&log, 0.0);
    let window = experiment::summarize(&log, 2.0);
    assert!(window.max_pos_m < all.max_pos_m && all.max_pos_m > 0.2);
}

/// The desired pose of the logs at ten instants over the 20 s, against the trajectory of
/// the bundled experiment: within 0.5 mm and 2e-3 rad (the logs' time stamps are off the
/// desired samples by up to about one control period).
#[test]
fn the_desired_trajectory_is_the_logs() {
    let s = experiment::setup("baxter_right", common::model("baxter_right"), paper()).unwrap();
    // dq_190_6_20secs.csv: time, x_desired y_desired z_desired, qw qx qy qz _desired
    let logged: [(f64, [f64; 3], [f64; 4]); 10] = [
        (
            0.00235872,
            [0.268208, -0.882135, 0.15],
            [6.05448e-17, -0.149438, 0.988771, -9.15045e-18],
        ),
        (
            2.22481,
            [0.288571, -0.875231, 0.15],
            [6.0277e-17, -0.175959, 0.984397, -1.07744e-17],
        ),
        (
            4.44495,
            [0.341014, -0.851445, 0.15],
            [5.93451e-17, -0.246361, 0.969178, -1.50852e-17],
        ),
        (
            6.66952,
            [0.409831, -0.804118, 0.15],
            [5.74458e-17, -0.346197, 0.938162, -2.11985e-17],
        ),
        (
            8.88974,
            [0.476414, -0.731201, 0.15],
            [5.43901e-17, -0.459346, 0.888257, -2.81268e-17],
        ),
        (
            11.1147,
            [0.525026, -0.639124, 0.15],
            [5.02667e-17, -0.571047, 0.820917, -3.49666e-17],
        ),
        (
            13.3345,
            [0.547683, -0.542991, 0.15],
            [4.55652e-17, -0.668028, 0.744136, -4.09049e-17],
        ),
        (
            15.5598,
            [0.547936, -0.459419, 0.15],
            [4.10428e-17, -0.742109, 0.670279, -4.54411e-17],
        ),
        (
            17.7795,
            [0.537967, -0.402625, 0.15],
            [3.76607e-17, -0.788492, 0.615046, -4.82812e-17],
        ),
        (
            20.0049,
            [0.532146, -0.381829, 0.15],
            [3.63436e-17, -0.804807, 0.593537, -4.92802e-17],
        ),
    ];
    for (t, p, q) in logged {
        let d = s.trajectory.sample(t);
        let (ep, eo) = tracking_errors(&pose(p, q), &d.pose);
        assert!(ep < 0.5e-3 && eo < 2e-3, "t = {t}: {ep} m, {eo} rad");
    }
}

#[test]
fn an_experiment_names_its_robot_and_no_robot_is_special_in_code() {
    let e = experiment::setup("ur5", common::model("ur5"), paper())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("written for robot 'baxter_right', not 'ur5'"),
        "{e}"
    );
    // the experiment and table code name no robot: the paper's setup is data
    let mut files: Vec<std::path::PathBuf> = ["src/track.rs", "src/tune.rs", "src/bound_sweep.rs"]
        .iter()
        .map(|f| common::repo().join(f))
        .collect();
    for e in std::fs::read_dir(common::repo().join("src/experiment")).unwrap() {
        files.push(e.unwrap().path());
    }
    assert!(files.len() >= 6, "the experiment module's files: {files:?}");
    for path in &files {
        let f = path.display();
        let text = std::fs::read_to_string(path).unwrap();
        for info in udq::generated::ROBOTS {
            assert!(
                !text.contains(&format!("\"{}\"", info.name)),
                "{f} names robot {}",
                info.name
            );
        }
    }
    // both a start rotation and a start quaternion, or half a robot start pose, are refused
    let mut c = paper();
    c.trajectory.start_rotation = Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let e = experiment::setup("baxter_right", common::model("baxter_right"), c)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not both"), "{e}");
    let mut c = paper();
    c.trajectory.robot_start_quaternion = None;
    let e = experiment::setup("baxter_right", common::model("baxter_right"), c)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robot_start_position and robot_start_quaternion"),
        "{e}"
    );
    let mut c = paper();
    c.trajectory.start_quaternion = Some([0.5, 0.5, 0.5, 0.6]);
    let e = experiment::setup("baxter_right", common::model("baxter_right"), c)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unit quaternion"), "{e}");
}
