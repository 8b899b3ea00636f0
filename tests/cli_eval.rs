//! `udq eval`: the command line end to end, and the cases-file errors (wrong vector
//! lengths, non-finite entries) named by case and key.

mod common;

use std::process::Command;
use udq::cases::{self, CasesError};

fn udq() -> Command {
    Command::new(env!("CARGO_BIN_EXE_udq"))
}

#[test]
fn eval_writes_every_key_and_matches_the_reference() {
    let dir = std::env::temp_dir().join(format!("udq-cli-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.json");
    let repo = common::repo();
    let status = udq()
        .args(["eval", "--urdf"])
        .arg(repo.join("robots/baxter.urdf"))
        .args(["--base", "base", "--tip", "right_hand_link", "--cases"])
        .arg(repo.join("tests/data/baxter_right.json"))
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let computed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo.join("tests/data/baxter_right.json")).unwrap(),
    )
    .unwrap();
    for key in [
        "robot",
        "base",
        "tip",
        "joints",
        "gravity",
        "joint_types",
        "urdf_path",
    ] {
        assert_eq!(computed[key], reference[key], "header key {key}");
    }
    let c0 = computed["cases"][0].as_object().unwrap();
    for key in cases::output_keys()
        .iter()
        .chain(&["q", "qd", "qdd", "tau_in"])
    {
        assert!(c0.contains_key(*key), "missing {key}");
    }
    for (k, d) in cases::compare(&computed, &reference) {
        assert!(d < 1e-9, "{k}: {d:e}");
    }
    // to stdout when --out is absent: the same document from the same (generic) path
    let o = udq()
        .args([
            "eval",
            "--robot",
            "baxter_right",
            "--dynamics",
            "generic",
            "--cases",
        ])
        .arg(repo.join("tests/data/baxter_right.json"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(stdout["cases"], computed["cases"]);
    // the generated path (SIMD lane kernels, which fuse multiply-adds) agrees to rounding
    let o = udq()
        .args(["eval", "--robot", "baxter_right", "--cases"])
        .arg(repo.join("tests/data/baxter_right.json"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let generated: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, d) in cases::compare(&generated, &computed) {
        assert!(d < 1e-9, "{k}: {d:e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn errors_go_to_stderr_with_nonzero_exit() {
    let repo = common::repo();
    let o = udq()
        .args(["eval", "--urdf"])
        .arg(repo.join("robots/baxter.urdf"))
        .args(["--base", "base", "--tip", "right_hand", "--cases"])
        .arg(repo.join("tests/data/baxter_right.json"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("tip link 'right_hand' is not defined"),
        "{err}"
    );

    let o = udq()
        .args(["eval", "--robot", "kuka", "--cases", "x.json"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no generated code for robot 'kuka'"));

    // a URDF that cannot be read: one line, naming the file and the cause once each
    let o = udq()
        .args([
            "eval",
            "--urdf",
            "/no/such/robot.urdf",
            "--base",
            "a",
            "--tip",
            "b",
        ])
        .arg("--cases")
        .arg(repo.join("tests/data/baxter_right.json"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("udq: error: cannot read URDF file /no/such/robot.urdf: "),
        "{err}"
    );
    assert_eq!(err.matches("/no/such/robot.urdf").count(), 1, "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
}

fn case_text(q: &str) -> String {
    format!(
        r#"{{"cases": [
        {{"q": [0,0,0,0,0,0], "qd": [0,0,0,0,0,0], "qdd": [0,0,0,0,0,0], "tau_in": [0,0,0,0,0,0]}},
        {{"q": {q}, "qd": [0,0,0,0,0,0], "qdd": [0,0,0,0,0,0], "tau_in": [0,0,0,0,0,0]}}]}}"#
    )
}

#[test]
fn wrong_vector_length_names_case_and_key() {
    let e = cases::parse_cases(&case_text("[0,0,0,0,0]"), 6).unwrap_err();
    match &e {
        CasesError::Shape {
            case,
            key,
            expected,
            ..
        } => assert_eq!((*case, *key, *expected), (1, "q", 6)),
        e => panic!("{e}"),
    }
    assert_eq!(
        e.to_string(),
        "case 1, key \"q\": expected an array of 6 numbers, found 5 entries"
    );
}

#[test]
fn non_finite_entries_name_case_key_and_index() {
    for (bad, shown) in [
        ("NaN", "\"NaN\""),
        ("Infinity", "\"Infinity\""),
        ("-Infinity", "\"-Infinity\""),
        ("null", "null"),
    ] {
        let e = cases::parse_cases(&case_text(&format!("[0,0,{bad},0,0,0]")), 6).unwrap_err();
        match &e {
            CasesError::NonFinite {
                case,
                key,
                index,
                value,
            } => {
                assert_eq!((*case, *key, *index), (1, "q", 2));
                assert_eq!(value, shown);
            }
            e => panic!("{bad}: {e}"),
        }
    }
    // a number too large for f64 is a JSON error, not a silent infinity
    assert!(cases::parse_cases(&case_text("[0,0,1e999,0,0,0]"), 6).is_err());
    // strings that merely contain the words are left alone
    let text = case_text("[0,0,0,0,0,0]").replacen(
        "{\"cases\"",
        "{\"note\": \"NaN Infinity\", \"cases\"",
        1,
    );
    assert!(cases::parse_cases(&text, 6).is_ok());
}

#[test]
fn missing_key_is_named() {
    let text = case_text("[0,0,0,0,0,0]").replace("\"tau_in\": [0,0,0,0,0,0]}]", "\"tau\": []}]");
    match cases::parse_cases(&text, 6).unwrap_err() {
        CasesError::Missing { case, key } => assert_eq!((case, key), (1, "tau_in")),
        e => panic!("{e}"),
    }
}

#[test]
fn cli_reports_bad_cases_file() {
    let dir = std::env::temp_dir().join(format!("udq-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.json");
    std::fs::write(&f, case_text("[0,0,0,0,0,NaN]")).unwrap();
    let o = udq()
        .args(["eval", "--robot", "ur5", "--cases"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("case 1, key \"q\"[5]: not a finite number"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A kinematics-only URDF (no inertias): `udq eval` writes every key it can (pose,
/// Jacobians, and the dynamics that need no inverse, zero for a massless chain), says on
/// stderr which it could not and why, naming the massless bodies, and exits non-zero with
/// a valid JSON file holding the computed keys.
#[test]
fn eval_on_a_kinematics_only_urdf_writes_what_it_can() {
    let dir = std::env::temp_dir().join(format!("udq-eval-massless-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = dir.join("cases.json");
    std::fs::write(
        &cases,
        r#"{"cases": [{"q": [0.4, -0.7], "qd": [0.2, 0.5], "qdd": [1, 2], "tau_in": [1, 1]},
                      {"q": [0, 0], "qd": [0, 0], "qdd": [0, 0], "tau_in": [0, 0]}]}"#,
    )
    .unwrap();
    let out = dir.join("out.json");
    let o = Command::new(env!("CARGO_BIN_EXE_udq"))
        .args(["eval", "--base", "base", "--tip", "tool", "--urdf"])
        .arg(common::repo().join("codegen/tests/data/massless_arm.urdf"))
        .arg("--cases")
        .arg(&cases)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success(), "a missing key is a failure");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("not written: qdd_aba (aba) in 2 of 2 cases")
            && stderr.contains("not written: aba_dq, aba_dqd (aba_derivatives) in 2 of 2 cases")
            && stderr.contains("not written: mass_matrix_inverse (mass_matrix_inverse)")
            && stderr.contains("'shoulder', 'elbow' have no mass or inertia"),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap())
        .expect("the file is valid JSON");
    let c0 = &v["cases"][0];
    for key in [
        "pose_udq",
        "pose_matrix",
        "jacobian",
        "jacobian_dot",
        "jdot_qd",
        "tau",
        "mass_matrix",
        "gravity_torque",
        "rnea_dq",
        "rnea_dqd",
    ] {
        assert!(c0.get(key).is_some(), "{key} missing");
    }
    for key in ["qdd_aba", "aba_dq", "aba_dqd", "mass_matrix_inverse"] {
        assert!(c0.get(key).is_none(), "{key} written");
    }
    assert_eq!(c0["tau"], serde_json::json!([0.0, 0.0]));
    std::fs::remove_dir_all(&dir).ok();
}

/// Output into a pipe that is closed early (`udq robots | head -1`) ends the process
/// quietly, as for any command-line tool: no panic message.
#[cfg(unix)]
#[test]
fn a_closed_output_pipe_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_udq"))
        .args(["robots"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `--functions` evaluates only the functions named, from cases that hold only the
/// inputs those read; `--threads` changes no byte of the output; an unknown name is an
/// error that lists the functions.
#[test]
fn eval_functions_and_threads() {
    let dir = std::env::temp_dir().join(format!("udq-cli-eval-fns-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let repo = common::repo();
    let reference = repo.join("tests/data/ur5.json");
    let run = |args: &[&str], cases: &std::path::Path| {
        udq()
            .args(["eval", "--robot", "ur5", "--cases"])
            .arg(cases)
            .args(args)
            .output()
            .unwrap()
    };
    // every function, on 1 and 2 threads: the same document
    let one = run(&["--threads", "1"], &reference);
    let two = run(&["--threads", "2"], &reference);
    assert!(one.status.success() && two.status.success());
    assert_eq!(one.stdout, two.stdout);
    let summary = String::from_utf8_lossy(&one.stderr);
    assert!(
        summary.contains("udq eval:") && summary.contains("generated path"),
        "{summary}"
    );
    // a pose needs q alone: cases with q and nothing else
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&reference).unwrap()).unwrap();
    let qs: Vec<serde_json::Value> = doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| serde_json::json!({"q": c["q"]}))
        .collect();
    let only_q = dir.join("only_q.json");
    std::fs::write(&only_q, serde_json::json!({"cases": qs}).to_string()).unwrap();
    let o = run(&["--functions", "fk,jacobian"], &only_q);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c0 = out["cases"][0].as_object().unwrap();
    let mut keys: Vec<&str> = c0.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(keys, ["jacobian", "pose_matrix", "pose_udq", "q"]);
    // the same values as the full evaluation
    let full: serde_json::Value = serde_json::from_slice(&one.stdout).unwrap();
    for key in ["pose_udq", "jacobian"] {
        assert_eq!(out["cases"][3][key], full["cases"][3][key], "{key}");
    }
    // a function that needs qd, from the same file: the missing key is named
    let o = run(&["--functions", "rnea"], &only_q);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing key \"qd\""));
    // an unknown function: the list of functions
    let o = run(&["--functions", "rnea,fwd_kin"], &reference);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no function 'fwd_kin'") && e.contains("aba_derivatives"),
        "{e}"
    );
}

/// The README's minimal cases file runs as the README says: only `q`, `--functions
/// fk,jacobian`, and the case comes back with the pose and the Jacobian.
#[test]
fn readme_minimal_cases_file() {
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let echo = readme
        .lines()
        .find(|l| l.starts_with("echo '{\"cases\""))
        .expect("the README shows a minimal cases file");
    let json = echo.split('\'').nth(1).unwrap();
    let command = readme
        .lines()
        .find(|l| l.starts_with("cargo run --release -- eval"))
        .expect("and the command that reads it");
    let args: Vec<&str> = command
        .trim_start_matches("cargo run --release -- ")
        .split_whitespace()
        .collect();
    let dir = std::env::temp_dir().join(format!("udq-readme-cases-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("q.json"), json).unwrap();
    let o = udq().args(&args).current_dir(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let case = out["cases"][0].as_object().unwrap();
    for key in ["pose_udq", "pose_matrix", "jacobian"] {
        assert!(case.contains_key(key), "{key} missing: {:?}", case.keys());
    }
    assert_eq!(case["jacobian"].as_array().unwrap().len(), 6);
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("udq eval:"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `--gravity`: the generic path under Pinocchio's changed gravity (tests/data/gravity);
/// a cases file made for another gravity is refused by `verify`; generated code, whose
/// gravity is built in, refuses another one and names the way out.
#[test]
fn eval_takes_a_gravity_on_the_generic_path() {
    let repo = common::repo();
    let cases = repo.join("tests/data/gravity/ur5.json");
    let run = |extra: &[&str]| {
        udq()
            .arg("verify")
            .args(extra)
            .arg("--cases")
            .arg(&cases)
            .output()
            .unwrap()
    };
    let urdf = repo.join("robots/ur5.urdf");
    let urdf = urdf.to_str().unwrap();
    let chain = ["--urdf", urdf, "--base", "base_link", "--tip", "tool0"];
    let o = run(&[&chain[..], &["--gravity", "2.5,-4,-8.5"]].concat());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("all within 1e-9") && stdout.contains("gravity_torque"),
        "{stdout}"
    );
    // without it: the file says which gravity it was made for
    let o = run(&chain);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("states gravity [2.5, -4.0, -8.5]") && stderr.contains("--gravity"),
        "{stderr}"
    );
    // a generated robot: only through the generic path
    let o = run(&["--robot", "ur5", "--gravity", "2.5,-4,-8.5"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("generated with gravity [0.0, 0.0, -9.81]")
            && stderr.contains("--dynamics generic"),
        "{stderr}"
    );
    let o = run(&[
        "--robot",
        "ur5",
        "--dynamics",
        "generic",
        "--gravity",
        "2.5,-4,-8.5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // a malformed vector
    let o = run(&[&chain[..], &["--gravity", "0,9.81"]].concat());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.contains("three numbers"),
        "{stderr}"
    );
}
