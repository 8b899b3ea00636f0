//! `udq calibrate`: the optimiser, the misfit, the fitted parameters' mapping, the plant
//! features the fit can move (a payload, wrist friction), and the command end to end on
//! logs written in the authors' format (theirs are not shipped).

mod common;

use udq::calibrate::{self, PARAMETERS};
use udq::experiment::{self, Backend};
use udq::paper::{HardwareLog, LogSample};
use udq::runtime::control::TaskLaw;
use udq::runtime::sim::{Plant, PlantConfig};
use udq::runtime::{GenericChain, Kinodynamics};

#[test]
fn nelder_mead_finds_the_minimum_of_a_bowl_inside_the_box() {
    let target = [0.3, 0.7, 0.55];
    let mut f = |x: &[f64]| {
        x.iter()
            .zip(&target)
            .enumerate()
            .map(|(i, (a, b))| (1.0 + i as f64) * (a - b).powi(2))
            .sum::<f64>()
    };
    let (x, v, evals) = calibrate::nelder_mead(&mut f, &[0.9, 0.1, 0.1], 400);
    assert!(v < 1e-8, "{v} at {x:?}");
    assert!(evals <= 400);
    // a minimum outside the box ends on its face
    let mut g = |x: &[f64]| (x[0] - 1.5).powi(2) + (x[1] - 0.5).powi(2);
    let (x, _, _) = calibrate::nelder_mead(&mut g, &[0.2, 0.2], 300);
    assert!(
        (x[0] - 1.0).abs() < 1e-3 && (x[1] - 0.5).abs() < 1e-2,
        "{x:?}"
    );
    // NaN counts as infinitely bad, not as a minimum
    let mut h = |x: &[f64]| {
        if x[0] > 0.6 {
            f64::NAN
        } else {
            (x[0] - 0.6).powi(2)
        }
    };
    let (x, v, _) = calibrate::nelder_mead(&mut h, &[0.1], 200);
    assert!(v.is_finite() && x[0] <= 0.6 && x[0] > 0.55, "{x:?} {v}");
}

#[test]
fn parameters_map_to_the_plant_and_back() {
    let base = PlantConfig::default();
    let x = vec![0.25; PARAMETERS.len()];
    let p = calibrate::plant_at(&base, &x);
    for (par, v) in PARAMETERS.iter().zip(calibrate::point_of(&p)) {
        assert!((v - 0.25).abs() < 1e-12, "{}", par.name);
        let (lo, hi) = par.range;
        assert!((par.value(&p) - (lo + 0.25 * (hi - lo))).abs() < 1e-12);
    }
    // what the fit does not move stays
    assert_eq!(p.delay_ticks, base.delay_ticks);
    assert_eq!(p.seed, base.seed);
    assert_eq!(p.position_noise, base.position_noise);
}

/// A log in the authors' format from a simulated run: its misfit to that run is zero,
/// and to a different run it is not.
fn as_log(run: &experiment::RunLog) -> HardwareLog {
    HardwareLog {
        samples: run
            .rows
            .iter()
            .map(|r| LogSample {
                t: r.t,
                p_c: r.p_c,
                q_c: r.quat_c,
                p_d: r.p_d,
                q_d: r.quat_d,
                v_c: [0.0; 3],
                w_c: [0.0; 3],
                v_d: [0.0; 3],
                w_d: [0.0; 3],
            })
            .collect(),
    }
}

#[test]
fn the_misfit_is_zero_on_its_own_run_and_the_fit_recovers_a_payload() {
    let mut cfg = experiment::default_config_for("baxter_right").unwrap();
    cfg.trajectory.duration = Some(3.0);
    let s = experiment::setup("baxter_right", common::model("baxter_right"), cfg).unwrap();
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    // the "hardware": the experiment's plant carrying 1.2 kg at the tip
    let mut truth = s.clone();
    truth.config.plant.payload_mass = 1.2;
    let run = experiment::run(&truth, "truth", law, Backend::Generated).unwrap();
    let log = as_log(&run);
    assert!(calibrate::misfit(&run, &log) < 1e-9);
    let plain = experiment::run(&s, "plain", law, Backend::Generated).unwrap();
    assert!(calibrate::misfit(&plain, &log) > 0.05);
    // fitting the payload alone (the other parameters at the truth) finds it
    let k = PARAMETERS
        .iter()
        .position(|p| p.name == "payload_mass")
        .unwrap();
    let x_truth = calibrate::point_of(&truth.config.plant);
    let mut f = |y: &[f64]| {
        let mut x = x_truth.clone();
        x[k] = y[0];
        calibrate::cost(&s, &calibrate::plant_at(&s.config.plant, &x), law, &log)
    };
    let (y, v, _) = calibrate::nelder_mead(&mut f, &[0.0], 40);
    let (lo, hi) = PARAMETERS[k].range;
    let mass = lo + (hi - lo) * y[0];
    assert!(
        (mass - 1.2).abs() < 0.02 && v < 0.02,
        "{mass} kg, misfit {v}"
    );
}

#[test]
fn a_payload_weighs_on_the_joints_and_wrist_friction_acts_on_the_last_three() {
    let model = common::model("baxter_right");
    let q0 = [0.3, -0.6, 0.2, 1.2, -0.4, 0.8, 0.1];
    // the gravity torque that holds the plant still grows by the payload's weight
    // times its lever arm: hold it with the nominal gravity and it sags
    let mut g = vec![0.0; 7];
    GenericChain::new(model.clone())
        .gravity(&q0, &mut g)
        .unwrap();
    let heavy = PlantConfig {
        payload_mass: 1.0,
        ..PlantConfig::ideal()
    };
    let mut p = Plant::new(&model, heavy, &q0);
    p.step(&g, 0.005, 5, 0, 0.0).unwrap();
    let sag: f64 = p.qd.iter().map(|v| v.abs()).sum();
    assert!(sag > 1e-3, "{sag}");
    let mut still = Plant::new(&model, PlantConfig::ideal(), &q0);
    still.step(&g, 0.005, 5, 0, 0.0).unwrap();
    assert!(still.qd.iter().all(|v| v.abs() < 1e-9));
    // wrist friction: a joint spun at 1 rad/s under zero net torque slows by its own friction
    let spin = |cfg: PlantConfig| {
        let mut p = Plant::new(&model, cfg, &q0);
        p.qd = vec![1.0; 7];
        let mut gg = vec![0.0; 7];
        GenericChain::new(model.clone())
            .gravity(&q0, &mut gg)
            .unwrap();
        let mut nominal = Plant::new(&model, PlantConfig::ideal(), &q0);
        nominal.qd = vec![1.0; 7];
        p.step(&gg, 0.001, 1, 0, 0.0).unwrap();
        nominal.step(&gg, 0.001, 1, 0, 0.0).unwrap();
        (0..7)
            .map(|i| nominal.qd[i] - p.qd[i])
            .collect::<Vec<f64>>()
    };
    let wrist_only = spin(PlantConfig {
        coulomb: 0.0,
        coulomb_wrist: Some(2.0),
        ..PlantConfig::ideal()
    });
    assert!(wrist_only[4..].iter().all(|d| *d > 1e-4), "{wrist_only:?}");
    // the shoulder and elbow feel the wrist's friction only through the coupling of the
    // mass matrix, much less than the wrist itself
    let wrist_effect = wrist_only[6].abs();
    assert!(
        wrist_only[..2].iter().all(|d| d.abs() < wrist_effect),
        "{wrist_only:?}"
    );
}

#[test]
fn the_command_fits_writes_a_plant_file_and_track_reads_it() {
    let dir = std::env::temp_dir().join(format!("udq-calibrate-{}", std::process::id()));
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let mut cfg = experiment::default_config_for("baxter_right").unwrap();
    cfg.trajectory.duration = Some(2.0);
    let files = cfg.logs.clone();
    let s = experiment::setup("baxter_right", common::model("baxter_right"), cfg).unwrap();
    // logs in the authors' format: each column's own simulated run, at 200 Hz
    for c in udq::track::columns(&s.config, None) {
        let Some(f) = files.get(c.key) else { continue };
        let run = experiment::run(&s, c.key, c.law, Backend::Generated).unwrap();
        let mut csv = String::from("time,x_current,y_current,z_current,qw_current,qx_current,qy_current,qz_current,x_desired,y_desired,z_desired,qw_desired,qx_desired,qy_desired,qz_desired,\n");
        for r in &run.rows {
            let v: Vec<String> = std::iter::once(r.t)
                .chain(r.p_c)
                .chain(r.quat_c)
                .chain(r.p_d)
                .chain(r.quat_d)
                .map(|x| format!("{x:e}"))
                .collect();
            csv.push_str(&(v.join(",") + ",\n"));
        }
        std::fs::write(logs.join(f), csv).unwrap();
    }
    let plant = dir.join("fitted.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_udq"))
        .args([
            "calibrate",
            "--duration",
            "2",
            "--evaluations",
            "12",
            "--logs",
        ])
        .arg(&logs)
        .arg("--write")
        .arg(&plant)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // the logs are the experiment's own plant: the fit starts at misfit zero
    assert!(
        stdout.contains("misfit to the coupled log: 0.0000"),
        "{stdout}"
    );
    assert!(stdout.contains("coupled sim (fitted)"), "{stdout}");
    assert!(stdout.contains("decoupled_same sim (held out)"), "{stdout}");
    assert!(stdout.contains("decoupled_opt sim (held out)"), "{stdout}");
    let text = std::fs::read_to_string(&plant).unwrap();
    let p: PlantConfig = toml::from_str(&text).unwrap();
    assert!(p.gravity_compensation);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_udq"))
        .args(["track", "--duration", "1", "--no-plots", "--plant"])
        .arg(&plant)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // without logs it says what it needs
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_udq"))
        .args(["calibrate"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs --logs"));
    std::fs::remove_dir_all(&dir).ok();
}
