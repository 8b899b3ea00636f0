//! `udq track` end to end: the table, the JSON, CSV logs and SVG figures; `--ideal`; a
//! clear error for an unknown robot or a bad configuration.

mod common;

use std::process::Command;

fn udq() -> Command {
    Command::new(env!("CARGO_BIN_EXE_udq"))
}

/// The JSON file `track --json` wrote.
fn read_json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn track_writes_table_json_csv_and_figures() {
    let dir = std::env::temp_dir().join(format!("udq-track-{}", std::process::id()));
    let json = dir.join("t.json");
    let o = udq()
        .args(["track", "--duration", "3", "--hold", "0.5", "--out"])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stdout}{stderr}");
    // standard error is not a terminal here: no progress bar (no carriage returns, no
    // escape sequences), only the lines that say what ran
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}') && !stderr.contains("[===="),
        "{stderr:?}"
    );
    assert!(stderr.contains("udq track: baxter_right"), "{stderr}");
    for key in [
        "coupled",
        "decoupled_same",
        "decoupled_opt",
        "decoupled_matched",
        "decoupled_tuned*",
        "Kp/Kv orient",
        "RMSE orient (rad)",
        "StD pos (m)",
        "tick median (us)",
        "tick p99 (us)",
        "tick max (us)",
    ] {
        assert!(stdout.contains(key), "{key} missing:\n{stdout}");
    }
    let v = read_json(&json);
    // every column carries its gains: the paper's three, the matched one, the tuned ones
    let gains = |col: &str| (v[col]["kp"].as_f64(), v[col]["kv"].as_f64());
    assert_eq!(gains("coupled"), (Some(190.0), Some(6.0)));
    assert_eq!(gains("decoupled_same"), (Some(190.0), Some(6.0)));
    assert_eq!(gains("decoupled_opt"), (Some(270.0), Some(7.5)));
    assert_eq!(gains("decoupled_matched"), (Some(190.0), Some(6.0)));
    assert_eq!(v["decoupled_matched"]["kp_orient"].as_f64(), Some(380.0));
    assert_eq!(v["decoupled_matched"]["kv_orient"].as_f64(), Some(6.0));
    assert!(v["decoupled_opt"].get("kp_orient").is_none());
    for col in ["coupled_tuned", "decoupled_tuned"] {
        assert!(gains(col).0.is_some() && gains(col).1.is_some(), "{col}");
    }
    for col in [
        "coupled",
        "decoupled_same",
        "decoupled_opt",
        "decoupled_matched",
        "coupled_tuned",
        "decoupled_tuned",
    ] {
        for key in [
            "rmse_orient_rad",
            "std_orient_rad",
            "rmse_pos_m",
            "std_pos_m",
            "max_orient_rad",
            "max_pos_m",
            "rms_torque_nm",
            "tick_us_median",
            "tick_us_p99",
            "tick_us_max",
        ] {
            let x = v[col][key].as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite() && x >= 0.0, "{col}.{key} = {x}");
        }
        let t = |k: &str| v[col][k].as_f64().unwrap();
        assert!(
            t("tick_us_median") <= t("tick_us_p99") && t("tick_us_p99") <= t("tick_us_max"),
            "{col}: tick quantiles out of order"
        );
    }
    for f in [
        "coupled.csv",
        "decoupled_same.csv",
        "decoupled_opt.csv",
        "decoupled_matched.csv",
    ] {
        let csv = std::fs::read_to_string(dir.join(f)).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines.len(),
            1 + 701,
            "{f}: 3.5 s at 200 Hz plus the first tick"
        );
        assert!(lines[0].starts_with("t,px_d") && lines[0].contains("tau_right_w2"));
    }
    for f in [
        "pose_error.svg",
        "velocity_error.svg",
        "error_norms.svg",
        "joint_torques.svg",
        "trajectory.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("polyline") && svg.len() > 10_000,
            "{f}"
        );
    }
    // Fig 5: one bar per joint and column
    let bars = std::fs::read_to_string(dir.join("torque_std.svg")).unwrap();
    assert!(bars.matches("<rect").count() >= 7 * 4, "torque_std.svg");
    // units as the paper draws them
    let norms = std::fs::read_to_string(dir.join("error_norms.svg")).unwrap();
    assert!(norms.contains("\nmm\n") && norms.contains("\ndeg\n"));
    // the coupled curve (the first column's colour, wider) is drawn last in each of the
    // four panels, so that no coinciding column hides it: of the data curves (polylines
    // of more than two points; legend marks have two), every sixth is it
    let curves: Vec<&str> = norms
        .split("<polyline")
        .skip(1)
        .filter(|p| {
            let pts = p
                .split("points=\"")
                .nth(1)
                .and_then(|r| r.split('"').next());
            pts.is_some_and(|pts| pts.split_whitespace().count() > 2)
        })
        .collect();
    let columns = 6;
    assert_eq!(curves.len(), 4 * columns, "{} data curves", curves.len());
    for (k, c) in curves.iter().enumerate() {
        let coupled = c.contains("stroke=\"#1F77B4\" stroke-width=\"2\"");
        assert_eq!(coupled, k % columns == columns - 1, "curve {k}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `--logs DIR`: hardware statistics beside the simulation's, the desired trajectory
/// checked against every logged sample, hardware curves in the figures. The authors' logs
/// are not shipped, so the test writes logs in their format: the experiment's own desired
/// trajectory, and a measured pose 10 mm off it along x.
#[test]
fn track_with_hardware_logs() {
    let dir = std::env::temp_dir().join(format!("udq-track-logs-{}", std::process::id()));
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let mut cfg = udq::experiment::default_config_for("baxter_right").unwrap();
    cfg.trajectory.duration = Some(3.0);
    let files: Vec<(String, String)> = cfg.logs.clone().into_iter().collect();
    assert_eq!(files.len(), 3);
    let setup = udq::experiment::setup("baxter_right", common::model("baxter_right"), cfg).unwrap();
    let mut csv = String::from("time,x_current,y_current,z_current,qw_current,qx_current,qy_current,qz_current,x_desired,y_desired,z_desired,qw_desired,qx_desired,qy_desired,qz_desired,normError,\n");
    for k in 0..=400 {
        let t = 0.05 * k as f64;
        let x = setup.trajectory.sample(t).pose;
        let (p, q) = (x.translation(), x.rotation());
        csv.push_str(&format!(
            "{t},{},{},{},{},{},{},{},{},{},{},{},{},{},{},0,\n",
            p.x + 0.01,
            p.y,
            p.z,
            q.w,
            q.v.x,
            q.v.y,
            q.v.z,
            p.x,
            p.y,
            p.z,
            q.w,
            q.v.x,
            q.v.y,
            q.v.z
        ));
    }
    for (_, f) in &files {
        std::fs::write(logs.join(f), &csv).unwrap();
    }
    let json = dir.join("t.json");
    let o = udq()
        .args(["track", "--duration", "3", "--logs"])
        .arg(&logs)
        .arg("--out")
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("over 401 samples: max 0.00 mm"), "{stdout}");
    let row = stdout
        .lines()
        .find(|l| l.starts_with("hardware RMSE pos"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let cells: Vec<&str> = row.split_whitespace().skip(3).collect();
    assert_eq!(cells[..4], ["0.01000", "0.01000", "0.01000", "-"], "{row}");
    let v = read_json(&json);
    let h = &v["decoupled_opt"]["hardware"];
    assert!((h["rmse_pos_m"].as_f64().unwrap() - 0.01).abs() < 1e-12);
    assert!(h["rmse_orient_rad"].as_f64().unwrap() < 1e-6);
    assert!(v["decoupled_matched"].get("hardware").is_none());
    let norms = std::fs::read_to_string(dir.join("error_norms.svg")).unwrap();
    assert!(norms.contains("coupled (hardware)"));
    // udq paper-table: Table 1 of the same logs, one row per logged column
    let o = udq()
        .args(["paper-table", "--logs"])
        .arg(&logs)
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{table}");
    for (row, title) in rows
        .iter()
        .zip(["coupled", "decoupled_same", "decoupled_opt"])
    {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!((cells[0], cells[4]), (title, "0.0100"), "{table}");
    }
    // --columns with --logs: the logs are checked against the whole table, the kept
    // column keeps its own log
    let o = udq()
        .args([
            "track",
            "--duration",
            "1",
            "--no-plots",
            "--columns",
            "coupled",
            "--logs",
        ])
        .arg(&logs)
        .arg("--out")
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = read_json(&json);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["coupled"]);
    assert!(v["coupled"]["hardware"]["rmse_pos_m"].is_number());
    // a missing log is an error naming the file
    std::fs::remove_file(logs.join(&files[0].1)).unwrap();
    let o = udq()
        .args(["track", "--duration", "1", "--no-plots", "--logs"])
        .arg(&logs)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(&files[0].1));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ideal_track_on_the_generic_path() {
    let dir = std::env::temp_dir().join(format!("udq-track-ideal-{}", std::process::id()));
    let json = dir.join("t.json");
    let o = udq()
        .args([
            "track",
            "--ideal",
            "--start-on-path",
            "--dynamics",
            "generic",
            "--no-plots",
            "--duration",
            "4",
            "--hold",
            "0",
            "--out",
        ])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = read_json(&json);
    assert!(v["coupled"]["max_pos_m"].as_f64().unwrap() < 1e-5);
    std::fs::remove_dir_all(&dir).ok();
}

/// `--start-offset` takes the documented `dx,dy,dz` (negative numbers too), and a wrong
/// count is a clear error.
#[test]
fn start_offset_takes_dx_dy_dz() {
    let dir = std::env::temp_dir().join(format!("udq-track-offset-{}", std::process::id()));
    let json = dir.join("t.json");
    let run = |offset: &str| {
        udq()
            .args(["track", "--ideal", "--no-plots", "--columns", "coupled"])
            .args([
                "--duration",
                "1",
                "--hold",
                "0",
                "--start-offset",
                offset,
                "--out",
            ])
            .arg(&dir)
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap()
    };
    let o = run("0.02,-0.01,0");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the first tick's position error is the offset's length
    let csv = std::fs::read_to_string(dir.join("coupled.csv")).unwrap();
    let mut lines = csv.lines();
    let col = lines
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "e_pos")
        .unwrap();
    let e0: f64 = lines
        .next()
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap();
    assert!((e0 - 0.02f64.hypot(0.01)).abs() < 1e-9, "{e0}");
    // --no-plots writes no figures, and says so
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("wrote CSV logs and table.json to"), "{out}");
    let o = run("0.1,0");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--start-offset takes three numbers, dx,dy,dz (m), got 2 (0.1,0)"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn track_errors_are_clear() {
    let o = udq().args(["track", "--robot", "atlas"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no generated code for robot 'atlas'"));
    let dir = std::env::temp_dir().join(format!("udq-track-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "control_rate = 200.0\nsim_rate = 700.0\n").unwrap();
    let o = udq()
        .args(["track", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("whole multiple of control_rate"));
    std::fs::write(&cfg, "[plant]\nmass_eror = 0.1\n").unwrap();
    let o = udq()
        .args(["track", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("mass_eror"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn paper_table_follows_the_recipe() {
    // a synthetic log in the authors' format: constant 1 cm position error and a rotation
    // error of 0.1 rad about z from t = 2 s, larger errors before (ignored)
    let mut csv = String::from("time,x_current,y_current,z_current,qw_current,qx_current,qy_current,qz_current,x_desired,y_desired,z_desired,qw_desired,qx_desired,qy_desired,qz_desired,normError,\n");
    for k in 0..800 {
        let t = k as f64 * 0.005;
        let (e, a) = if t < 2.0 { (0.5, 1.0) } else { (0.01, 0.1) };
        let (s, c) = (a / 2.0f64).sin_cos();
        csv.push_str(&format!(
            "{t},0.1,{},0.3,1,0,0,0,0.1,{},0.3,{c},0,0,{s},0,\n",
            -0.5,
            -0.5 + e
        ));
    }
    let s = udq::paper::log_stats(&csv, 2.0).unwrap();
    assert_eq!(s.samples, 400, "the samples of t >= 2 s");
    assert!((s.rmse_pos_m - 0.01).abs() < 1e-12 && s.std_pos_m < 1e-12);
    assert!((s.rmse_orient_rad - 0.1).abs() < 1e-12 && s.std_orient_rad < 1e-12);
    assert!(udq::paper::log_stats("time,x\n0,1\n", 0.0)
        .unwrap_err()
        .to_string()
        .contains("no column 'x_current'"));
}

#[test]
fn track_at_1_khz() {
    let dir = std::env::temp_dir().join(format!("udq-track-1k-{}", std::process::id()));
    let json = dir.join("t.json");
    let o = udq()
        .args([
            "track",
            "--ideal",
            "--start-on-path",
            "--control-rate",
            "1000",
            "--no-plots",
            "--duration",
            "2",
            "--hold",
            "0.5",
            "--out",
        ])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("1000 Hz control"), "{stderr}");
    // one row per 1 ms tick
    let csv = std::fs::read_to_string(dir.join("coupled.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2501);
    // the ideal plant tracks (the 2 s motion is fast, so the bar is looser than at T = 18 s)
    let v = read_json(&json);
    let e = v["coupled"]["max_pos_m"].as_f64().unwrap();
    assert!(e < 1e-4, "{e}");
    // a rate the simulator cannot follow is refused with a message
    for bad in ["0", "-5", "NaN"] {
        let o = udq()
            .args([
                "track",
                "--no-plots",
                &format!("--control-rate={bad}"),
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("control_rate"), "{bad}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
