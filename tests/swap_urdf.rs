//! The "swap the URDF" promise, tested end to end: the workspace is built (in a separate
//! target folder) against a temporary manifest that lists only a hand-written arm, and the
//! resulting `udq` generates code for exactly that arm, which agrees with the generic path.
//! A broken manifest entry stops the build with one clear message.

mod common;

use std::path::Path;
use std::process::Command;

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// `cargo build --bin udq` against `manifest`, as a user would run it (no RUSTFLAGS, and
/// not CI's clippy wrapper), unoptimised and without debug info: what is tested is which
/// arms get generated and that they agree, not their speed, and this separate build
/// compiles every dependency from scratch (most of the test's time).
fn build(repo: &Path, target: &Path, manifest: &Path) -> std::process::Output {
    cargo()
        .current_dir(repo)
        .args(["build", "--quiet", "--bin", "udq"])
        .args(["--config", "profile.dev.opt-level=0"])
        .args(["--config", "profile.dev.package.\"*\".opt-level=0"])
        .args(["--config", "profile.dev.debug=false"])
        .env("UDQ_ROBOTS", manifest)
        .env("CARGO_TARGET_DIR", target)
        .env_remove("RUSTFLAGS")
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("CLIPPY_ARGS")
        .output()
        .expect("cargo runs")
}

#[test]
fn a_manifest_of_your_own_arm_builds_and_runs() {
    let repo = common::repo();
    let work = repo.join("target").join("swap-urdf-test");
    let target = work.join("target");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("my_arm.urdf"), common::MY_ARM).unwrap();
    let manifest = work.join("robots.toml");
    // your own arm, and the UR5 with its quarter turns snapped (the opt-in snap_angles;
    // the UR5 rather than Baxter: the smallest manifest arm with quarter turns; most of
    // this separate build's time is its dependencies, built from scratch, not the arm)
    std::fs::write(
        &manifest,
        format!(
            "[[robot]]\nname = \"my_arm\"\nurdf = \"my_arm.urdf\"\nbase = \"world\"\ntip = \"tool\"\n\n\
             [[robot]]\nname = \"ur5_snapped\"\nurdf = \"{}\"\nbase = \"base_link\"\ntip = \"tool0\"\nsnap_angles = 1e-9\n",
            repo.join("robots/ur5.urdf").display()
        ),
    )
    .unwrap();

    let o = build(&repo, &target, &manifest);
    assert!(
        o.status.success(),
        "build failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let udq = target.join("debug").join("udq");

    let listing = common::run_ok(Command::new(&udq).arg("robots"));
    // one line per robot, then its operation counts (indented), derivatives included
    assert_eq!(
        listing
            .lines()
            .filter(|l| !l.starts_with(' ') && !l.starts_with("batch lanes:"))
            .count(),
        2,
        "{listing}"
    );
    // and, last, the lanes the batch path runs on
    assert!(
        listing.lines().last().unwrap().starts_with("batch lanes:"),
        "{listing}"
    );
    assert!(listing.contains("rnea_derivatives "), "{listing}");
    assert!(
        listing.starts_with("my_arm ") && listing.contains("3 joints"),
        "{listing}"
    );

    // `udq crosscheck --robot ROBOT --states 1000`, which must succeed: its stdout
    let crosscheck = |robot: &str| {
        common::run_ok(Command::new(&udq).args([
            "crosscheck",
            "--robot",
            robot,
            "--states",
            "1000",
        ]))
    };
    let out = crosscheck("my_arm");
    assert!(
        out.contains("all within 1e-12") && out.contains("aba"),
        "{out}"
    );

    // Snapping: fewer operations, every function within 1e-8 of the chain as written,
    // on 1000 random states (crosscheck fails otherwise)
    let out = crosscheck("ur5_snapped");
    assert!(
        out.contains("all within 1e-8 of the chain as written"),
        "{out}"
    );
    let rnea: Vec<u64> = out
        .lines()
        .find(|l| l.trim_start().starts_with("rnea") && l.contains(" / "))
        .unwrap_or_else(|| panic!("no rnea count line:\n{out}"))
        .split(|c: char| !c.is_ascii_digit())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect();
    assert!(
        rnea[0] < rnea[1],
        "snapping did not reduce RNEA's operations: {out}"
    );
    println!("{out}");

    // The default robots are not there, and asking for one is a clear error.
    let o = Command::new(&udq)
        .args(["crosscheck", "--robot", "baxter_right"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no generated code for robot 'baxter_right' (generated: my_arm, ur5_snapped)"),
        "{err}"
    );

    // A broken entry stops the build with one message naming file, entry and problem.
    let bad = work.join("bad.toml");
    std::fs::write(
        &bad,
        "[[robot]]\nname = \"broken\"\nurdf = \"my_arm.urdf\"\nbase = \"world\"\ntip = \"gripper\"\n",
    )
    .unwrap();
    let o = build(&repo, &target, &bad);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml")
            && err.contains("robot 'broken'")
            && err.contains("the tip link 'gripper' is not defined"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
