//! The torque bound on the command line: `udq track --torque-bound bounded --effort-scale`
//! adds the bounded columns with their bound statistics; `udq bound-sweep` writes its
//! table, JSON and figure; bad values are clear errors.

mod common;

use std::process::Command;

fn udq() -> Command {
    Command::new(env!("CARGO_BIN_EXE_udq"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("udq-{name}-{}", std::process::id()))
}

#[test]
fn track_with_the_bounded_law_and_scaled_limits() {
    let dir = tmp("track-bounded");
    let json = dir.join("t.json");
    let stdout = common::run_ok(
        udq()
            .args([
                "track",
                "--duration",
                "3",
                "--hold",
                "0.5",
                "--no-plots",
                "--torque-bound",
                "bounded",
                "--effort-scale",
                "0.4",
                "--columns",
                "coupled,coupled_bounded,decoupled_bounded",
                "--out",
            ])
            .arg(&dir)
            .arg("--json")
            .arg(&json),
    );
    for key in [
        "coupled_bounded",
        "decoupled_bounded",
        "ticks at a bound",
        "max |tau| / limit",
    ] {
        assert!(stdout.contains(key), "{key} missing:\n{stdout}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["coupled"]["torque_bound"], "clip");
    assert_eq!(v["coupled_bounded"]["torque_bound"], "bounded");
    for col in ["coupled", "coupled_bounded", "decoupled_bounded"] {
        let ratio = v[col]["max_torque_ratio"].as_f64().unwrap();
        let at = v[col]["ticks_at_bound"].as_f64().unwrap();
        assert!(ratio <= 1.0 + 1e-12 && ratio > 0.5, "{col}: {ratio}");
        // 0.4 x the limits, starting 0.2 m off the path: the bound acts
        assert!(at > 0.0 && at < 1.0, "{col}: {at}");
    }
    assert!(v["coupled_bounded"]["min_scale"].as_f64().unwrap() < 1.0);
    assert_eq!(v["coupled"]["min_scale"].as_f64(), Some(1.0));
    // the CSV carries each tick's bound
    let csv = std::fs::read_to_string(dir.join("coupled_bounded.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (at, scale, ratio) = (col("at_bound"), col("scale"), col("torque_ratio"));
    let mut bounded = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let s: f64 = f[scale].parse().unwrap();
        let r: f64 = f[ratio].parse().unwrap();
        assert!((0.0..=1.0).contains(&s) && r <= 1.0 + 1e-12, "{line}");
        bounded += usize::from(f[at] == "1");
    }
    assert!(bounded > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bound_sweep_writes_table_json_and_figure() {
    let dir = tmp("bound-sweep");
    let stdout = common::run_ok(
        udq()
            .args([
                "bound-sweep",
                "--scales",
                "1,0.3",
                "--durations",
                "3",
                "--keep",
                "nearest,direction",
                "--out",
            ])
            .arg(&dir),
    );
    assert!(stdout.contains("bounded/nearest") && stdout.contains("bounded/direction"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bound_sweep.json")).unwrap())
            .unwrap();
    let runs = v["runs"].as_array().unwrap();
    // 2 scales x 1 duration x 2 laws x (clip + 2 rules)
    assert_eq!(runs.len(), 12);
    for r in runs {
        let ratio = r["max_torque_ratio"].as_f64().unwrap();
        assert!(ratio <= 1.0 + 1e-12, "{r}");
        assert!(r["stable"].is_boolean());
    }
    let weak: Vec<_> = runs
        .iter()
        .filter(|r| r["effort_scale"].as_f64() == Some(0.3))
        .collect();
    assert!(weak
        .iter()
        .all(|r| r["ticks_at_bound"].as_f64().unwrap() > 0.0));
    let svg = std::fs::read_to_string(dir.join("bound_sweep.svg")).unwrap();
    assert!(svg.contains("coupled bounded/nearest") && svg.contains("decoupled clip"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_bound_settings_are_clear_errors() {
    for (args, want) in [
        (vec!["--torque-bound", "soft"], "expected clip or bounded"),
        (
            vec!["--effort-scale", "0"],
            "effort_scale = 0 must be positive",
        ),
        (
            vec!["--effort-scale", "-1"],
            "effort_scale = -1 must be positive",
        ),
    ] {
        let o = udq()
            .arg("track")
            .args(&args)
            .args(["--duration", "1", "--no-plots", "--out"])
            .arg(tmp("bad-bound"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    }
}
