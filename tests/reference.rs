//! Every algorithm of the generic path against Pinocchio 4.1 reference values
//! (tests/data, see its README): 1e-9 absolute, pose_udq up to overall sign; and the
//! dynamics under another gravity (tests/data/gravity, Pinocchio with its gravity set).

mod common;

use udq::cases;
use udq::runtime::GenericChain;

fn check(robot: &str) {
    let model = common::model(robot);
    let path = common::repo().join(format!("tests/data/{robot}.json"));
    let text = std::fs::read_to_string(&path).unwrap();
    let (doc, inputs) = cases::parse_cases(&text, model.dof()).unwrap();
    assert_eq!(inputs.len(), 20);
    // The file's joint order is the model's.
    let names: Vec<&str> = doc["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, model.joint_names());
    let mut chain = GenericChain::new(model.clone());
    let outputs = cases::evaluate_all_or_fail(&mut chain, &inputs).unwrap();
    let out = cases::to_json(robot, "x.urdf", &model, &inputs, &outputs);
    let diffs = cases::compare(&out, &doc);
    let keys: Vec<&str> = diffs.iter().map(|(k, _)| *k).collect();
    assert_eq!(keys, cases::output_keys(), "every key is compared");
    for (k, d) in diffs {
        assert!(d <= 1e-9, "{robot} {k}: max abs diff {d:e}");
    }
    // The lumped bodies agree with the reference's informational masses.
    let bodies = doc["bodies"].as_array().unwrap();
    for (b, rb) in model.bodies.iter().zip(bodies) {
        let m = rb["mass"].as_f64().unwrap();
        assert!(
            (b.mass - m).abs() < 1e-12,
            "{robot} body {} mass {} vs {m}",
            b.joint,
            b.mass
        );
        let rl: Vec<&str> = rb["links"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let mut a = b.links.clone();
        let mut r: Vec<String> = rl.iter().map(|s| s.to_string()).collect();
        a.sort();
        r.sort();
        assert_eq!(a, r, "{robot} body {} links", b.joint);
    }
}

#[test]
fn baxter_right_matches_pinocchio() {
    check("baxter_right");
}

#[test]
fn panda_matches_pinocchio() {
    check("panda");
}

#[test]
fn ur5_matches_pinocchio() {
    check("ur5");
}

/// The dynamics under the gravity of tests/data/gravity/ROBOT.json (every component
/// nonzero), set on the model, against Pinocchio's under the same gravity; and not what
/// the default gravity gives (so the setting is what is tested).
fn check_gravity(robot: &str) {
    let path = common::repo().join(format!("tests/data/gravity/{robot}.json"));
    let text = std::fs::read_to_string(&path).unwrap();
    let upright = common::model(robot);
    let (doc, inputs) = cases::parse_cases(&text, upright.dof()).unwrap();
    let g: Vec<f64> = doc["gravity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let g = [g[0], g[1], g[2]];
    assert!(g.iter().all(|c| c.abs() > 1.0), "{g:?}");
    let model = upright.clone().with_gravity(g).unwrap();
    assert_eq!(model.gravity(), g);
    let mut chain = GenericChain::new(model.clone());
    let outputs = cases::evaluate_all_or_fail(&mut chain, &inputs).unwrap();
    let out = cases::to_json(robot, "x.urdf", &model, &inputs, &outputs);
    assert_eq!(out["gravity"], doc["gravity"]);
    let diffs = cases::compare(&out, &doc);
    let keys: Vec<&str> = diffs.iter().map(|(k, _)| *k).collect();
    let want = [
        "tau",
        "nonlinear",
        "gravity_torque",
        "qdd_aba",
        "rnea_dq",
        "aba_dq",
    ];
    assert_eq!(keys, want, "the dynamics keys are compared");
    for (k, d) in diffs {
        assert!(
            d <= 1e-9,
            "{robot} {k} under gravity {g:?}: max abs diff {d:e}"
        );
    }
    let mut chain = GenericChain::new(upright.clone());
    let outputs = cases::evaluate_all_or_fail(&mut chain, &inputs).unwrap();
    let out = cases::to_json(robot, "x.urdf", &upright, &inputs, &outputs);
    for (k, d) in cases::compare(&out, &doc) {
        assert!(
            d > 1e-2,
            "{robot} {k}: the default gravity gives the same ({d:e})"
        );
    }
}

#[test]
fn dynamics_under_another_gravity_match_pinocchio() {
    for robot in ["baxter_right", "panda", "ur5"] {
        check_gravity(robot);
    }
}

#[test]
fn a_non_finite_gravity_is_refused() {
    let e = common::model("ur5")
        .with_gravity([0.0, f64::NAN, -9.81])
        .unwrap_err();
    assert!(e.to_string().contains("gravity"), "{e}");
}

#[test]
fn comparison_detects_a_wrong_value() {
    // The comparison itself must fail on a perturbed file (guards against a vacuous test).
    let model = common::model("ur5");
    let text = std::fs::read_to_string(common::repo().join("tests/data/ur5.json")).unwrap();
    let (mut doc, inputs) = cases::parse_cases(&text, model.dof()).unwrap();
    let mut chain = GenericChain::new(model.clone());
    let outputs = cases::evaluate_all_or_fail(&mut chain, &inputs).unwrap();
    let out = cases::to_json("ur5", "ur5.urdf", &model, &inputs, &outputs);
    let t = doc["cases"][3]["tau"][2].as_f64().unwrap();
    doc["cases"][3]["tau"][2] = serde_json::json!(t + 1e-6);
    let diffs = cases::compare(&out, &doc);
    let tau = diffs.iter().find(|(k, _)| *k == "tau").unwrap().1;
    assert!(tau > 9e-7 && tau < 1.1e-6, "{tau}");
}
