//! The controller ticks the Python package is checked against
//! (`python/tests/data/controller_ticks.json`, read by `python/tests/test_control.py`):
//! this test recomputes every tick of the file with the Rust controller and fails if a
//! torque moved by more than 1e-12 (relative to the vector's size), so the file cannot go stale. `UDQ_BLESS=1` rewrites it.

mod common;

use serde_json::{json, Value};
use udq::runtime::algebra::Vec3;
use udq::runtime::control::{
    Redundancy, ResolvedAcceleration, ScrewTrajectory, TaskLaw, TorqueBound,
};
use udq::runtime::{GenericChain, Kinodynamics};

const FILE: &str = "python/tests/data/controller_ticks.json";

/// The laws of the fixture: name, law, the Python settings, and for the torque-bounded
/// one the effort scale that makes its bounds act.
fn laws() -> Vec<(&'static str, TaskLaw, Value, Option<f64>)> {
    let plain = [
        (
            "coupled",
            TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
            json!({"law": "coupled", "kp": 190.0, "kv": 6.0}),
        ),
        (
            "decoupled",
            TaskLaw::Decoupled { kp: 190.0, kv: 6.0 },
            json!({"law": "decoupled", "kp": 190.0, "kv": 6.0}),
        ),
        (
            "decoupled_separate",
            TaskLaw::DecoupledSeparate {
                kp: 270.0,
                kv: 7.5,
                kp_orient: 540.0,
                kv_orient: 7.5,
            },
            json!({"law": "decoupled", "kp": 270.0, "kv": 7.5, "kp_orient": 540.0, "kv_orient": 7.5}),
        ),
    ];
    let mut v: Vec<_> = plain.into_iter().map(|(n, l, s)| (n, l, s, None)).collect();
    v.push((
        "coupled_bounded",
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        json!({"law": "coupled", "kp": 190.0, "kv": 6.0, "torque_bound": "bounded", "effort_scale": 0.1}),
        Some(0.1),
    ));
    v
}

fn arm(path: &str) -> Box<dyn Kinodynamics + Send> {
    match path {
        "generated" => udq::generated::robot("baxter_right").unwrap(),
        _ => Box::new(GenericChain::new((udq::generated::info("baxter_right")
            .unwrap()
            .model)())),
    }
}

/// The middle of each joint's range: the Python controller's default rest posture.
fn midpoints(kd: &dyn Kinodynamics) -> Vec<f64> {
    (0..kd.dof())
        .map(|i| {
            let l = kd.joint_limits(i);
            0.5 * (l.lower + l.upper)
        })
        .collect()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Every tick of the fixture, computed now (inputs made from a fixed seed).
fn compute() -> Value {
    let q0 = [-0.3321, -0.7317, -0.5357, 1.1298, 0.2911, 1.0684, -1.6456];
    let mut kd = arm("generated");
    let start = kd.fk(&q0).unwrap();
    let trajectory = json!({
        "point": [0.15, -0.5, 0.0], "direction": [0.0, 0.0, 1.0],
        "start": start.to_array().to_vec(), "angle": std::f64::consts::FRAC_PI_2, "duration": 20.0,
    });
    let traj = ScrewTrajectory::new(
        Vec3::new(0.15, -0.5, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        start,
        std::f64::consts::FRAC_PI_2,
        20.0,
    )
    .unwrap();
    let mut rng = common::Rng::new(20261217);
    let states: Vec<(f64, Vec<f64>, Vec<f64>)> = (0..4)
        .map(|k| {
            let q = q0.iter().map(|x| x + rng.uniform(-0.1, 0.1)).collect();
            let qd = (0..7).map(|_| rng.uniform(-0.3, 0.3)).collect();
            (0.5 + 2.0 * k as f64, q, qd)
        })
        .collect();
    let mut cases = Vec::new();
    for path in ["generated", "generic"] {
        for (name, law, settings, bounded) in laws() {
            for gravity_compensated in [false, true] {
                let kd = arm(path);
                let rest = midpoints(&*kd);
                let mut c = ResolvedAcceleration::new(kd, law, Redundancy::new(rest)).unwrap();
                c.set_gravity_compensated(gravity_compensated);
                if let Some(scale) = bounded {
                    c.scale_effort_limits(scale).unwrap();
                    c.set_torque_bound(TorqueBound::BOUNDED).unwrap();
                }
                let mut out = c.new_tick();
                for (t, q, qd) in &states {
                    c.tick(q, qd, &traj.sample(*t), &mut out).unwrap();
                    cases.push(json!({
                        "path": path, "name": name, "settings": settings,
                        "gravity_compensated": gravity_compensated,
                        "t": t, "q": q, "qd": qd,
                        "tau": out.tau, "tau_unclipped": out.tau_unclipped, "qdd": out.qdd,
                        "at_bound": out.bound.at_bound() || out.clipped > 0,
                    }));
                }
            }
        }
    }
    json!({
        "about": "Ticks of udq's Rust controller on baxter_right (tests/python_ticks.rs writes and checks this file; python/tests/test_control.py reproduces it)",
        "trajectory": trajectory,
        "cases": cases,
    })
}

#[test]
fn python_controller_fixture_is_what_the_rust_controller_computes() {
    let now = compute();
    let path = common::repo().join(FILE);
    if std::env::var_os("UDQ_BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{FILE}: {e} (UDQ_BLESS=1 writes it)"));
    let file: Value = serde_json::from_str(&text).unwrap();
    // numbers compared to 1 ulp or so: serde_json's reader (without its float_roundtrip
    // feature) may miss the written value by one ulp, which Python's does not
    let t = &file["trajectory"];
    for key in ["point", "direction", "start"] {
        let d = common::max_abs_diff(&f64s(&t[key]), &f64s(&now["trajectory"][key]));
        assert!(
            d <= 1e-15,
            "{FILE}: the trajectory's {key} changed (UDQ_BLESS=1)"
        );
    }
    let (a, b) = (
        file["cases"].as_array().unwrap(),
        now["cases"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        for key in ["path", "name", "settings", "gravity_compensated", "t"] {
            assert_eq!(x[key], y[key], "case {k}: {key}");
        }
        for key in ["q", "qd"] {
            assert!(common::max_abs_diff(&f64s(&x[key]), &f64s(&y[key])) <= 1e-15);
        }
        // relative to the size of the vector (accelerations reach 1e3)
        for key in ["tau", "tau_unclipped", "qdd"] {
            let want = f64s(&y[key]);
            let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let d = common::max_abs_diff(&f64s(&x[key]), &want);
            assert!(
                d <= 1e-12 * scale,
                "case {k}: {key} moved by {d} (UDQ_BLESS=1 if deliberate)"
            );
        }
    }
}
