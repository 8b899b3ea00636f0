//! `udq sweep`: the laws over a stiffness grid at a fixed damping ratio. Started on the
//! path, the decoupled law of eq 39 with the coupled law's gains has about twice its
//! orientation error at every stiffness, and with its orientation gain doubled (matched
//! stiffness) the same error as the coupled law: the factor of two of the README.

mod common;

use udq::experiment::{self, Backend};
use udq::sweep;

#[test]
fn at_matched_stiffness_the_laws_track_alike_and_eq_39_at_equal_gains_is_twice_off() {
    let mut cfg = experiment::default_config_for("baxter_right").unwrap();
    cfg.trajectory.robot_start_position = None;
    cfg.trajectory.robot_start_quaternion = None;
    cfg.trajectory.duration = Some(6.0);
    let s = experiment::setup("baxter_right", common::model("baxter_right"), cfg).unwrap();
    let kps = sweep::log_grid(100.0, 300.0, 3).unwrap();
    let zeta = sweep::paper_damping_ratio();
    assert!((zeta - 0.2176).abs() < 1e-4);
    let curves = sweep::sweep(&s, &kps, zeta, Backend::Generated).unwrap();
    let keys: Vec<&str> = curves.iter().map(|(l, _)| l.form.key()).collect();
    assert_eq!(keys, ["coupled", "decoupled", "decoupled_matched"]);
    let orient = |law: usize, k: usize| {
        let p = &curves[law].1[k];
        assert!(p.stable(), "{:?} at Kp {}", curves[law].0, p.kp);
        assert!((p.kv - 2.0 * zeta * p.kp.sqrt()).abs() < 1e-12);
        p.result.as_ref().unwrap().rmse_orient_rad
    };
    for (k, kp) in kps.iter().enumerate() {
        let (c, d, m) = (orient(0, k), orient(1, k), orient(2, k));
        assert!((1.7..2.3).contains(&(d / c)), "Kp {kp}: {d} / {c}");
        assert!((m / c - 1.0).abs() < 0.02, "Kp {kp}: {m} / {c}");
    }
    // stiffer is better in this range, for every law
    for law in 0..3 {
        assert!(orient(law, 2) < orient(law, 0));
    }
    let json = sweep::to_json(&curves, zeta);
    assert_eq!(json["decoupled_matched"].as_array().unwrap().len(), 3);
    assert!(json["coupled"][0]["rmse_pos_m"].as_f64().unwrap() > 0.0);
    assert!(sweep::log_grid(10.0, 5.0, 4).is_err());
    assert!(sweep::sweep(&s, &kps, f64::NAN, Backend::Generated).is_err());
}
