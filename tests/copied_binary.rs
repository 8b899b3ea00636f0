//! A `udq` binary copied into an empty directory, far from the checkout it was built in,
//! still runs `track`, `crosscheck --robot`, `eval --robot` and `tune`: generated robots carry
//! their constant model as code, and the tuning cache is data inside the binary (or a
//! file the user names with `--cache`). Nothing is read from the source tree.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fresh_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("udq-copied-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The binary, copied into `dir`.
fn copied_udq(dir: &Path) -> PathBuf {
    let exe = dir.join("udq");
    std::fs::copy(env!("CARGO_BIN_EXE_udq"), &exe).unwrap();
    exe
}

/// "Text file busy" (Linux and macOS).
const ETXTBSY: i32 = 26;

fn run(exe: &Path, cwd: &Path, args: &[&str]) -> Output {
    // A copy just written can be "busy" for a moment: while one test thread writes its
    // copy, another may fork a child that inherits the open file until it execs
    // (ETXTBSY). Retry then, as build tools do.
    let mut tries = 0;
    let o = loop {
        match Command::new(exe)
            .args(args)
            .current_dir(cwd)
            .env_remove("UDQ_ROBOTS")
            .output()
        {
            Err(e) if e.raw_os_error() == Some(ETXTBSY) && tries < 50 => {
                tries += 1;
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            r => break r.unwrap(),
        }
    };
    assert!(
        o.status.success(),
        "udq {args:?} failed:\n{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn kp_kv_row(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .find(|l| l.starts_with("Kp/Kv"))
        .unwrap_or_else(|| panic!("no Kp/Kv row in\n{stdout}"))
        .split_whitespace()
        .skip(1)
        .map(str::to_string)
        .collect()
}

#[test]
fn a_copied_binary_runs_track_crosscheck_and_eval() {
    let dir = fresh_dir("run");
    let exe = copied_udq(&dir);
    // a cases file the user brings along (the only input read from disk)
    std::fs::copy(
        common::repo().join("tests/data/ur5.json"),
        dir.join("ur5.json"),
    )
    .unwrap();

    let o = run(
        &exe,
        &dir,
        &["track", "--duration", "2", "--hold", "0", "--no-plots"],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    // no cache file under this directory: the tuned columns have the bundled cache's gains
    let bundled: toml::Value = toml::from_str(
        &std::fs::read_to_string(common::repo().join("tuning/baxter_right.toml")).unwrap(),
    )
    .unwrap();
    let g = |law: &str| {
        let (kp, kv) = (bundled[law]["kp"].as_float(), bundled[law]["kv"].as_float());
        format!("{}/{}", kp.unwrap(), kv.unwrap())
    };
    assert_eq!(
        kp_kv_row(&stdout),
        [
            "190/6".to_string(),
            "190/6".into(),
            "270/7.5".into(),
            "190/6".into(),
            g("coupled"),
            g("decoupled")
        ],
        "{stdout}"
    );
    assert!(dir.join("out/track-baxter_right/table.json").is_file());

    let o = run(
        &exe,
        &dir,
        &["crosscheck", "--robot", "baxter_right", "--states", "50"],
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("rnea"));

    run(
        &exe,
        &dir,
        &[
            "eval",
            "--robot",
            "ur5",
            "--cases",
            "ur5.json",
            "--out",
            "ur5-out.json",
        ],
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ur5-out.json")).unwrap()).unwrap();
    assert!(v["cases"].as_array().is_some_and(|c| !c.is_empty()));
    // and nothing of the build's checkout is named in what it wrote
    let text = std::fs::read_to_string(dir.join("ur5-out.json")).unwrap();
    assert!(!text.contains(common::repo().to_str().unwrap()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn track_reads_the_cache_that_tune_writes_where_the_user_says() {
    let dir = fresh_dir("cache");
    let exe = copied_udq(&dir);
    let cache = "robot = \"baxter_right\"\nweight = 10.0\ncoupled_cost = 0.02\ndecoupled_cost = 0.02\nevaluations = 1\n\n[coupled]\nkp = 150.0\nkv = 20.0\n\n[decoupled]\nkp = 333.0\nkv = 11.0\n";
    std::fs::write(dir.join("my-cache.toml"), cache).unwrap();
    let o = run(
        &exe,
        &dir,
        &[
            "track",
            "--duration",
            "1",
            "--hold",
            "0",
            "--no-plots",
            "--cache",
            "my-cache.toml",
        ],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(kp_kv_row(&stdout)[5], "333/11", "{stdout}");
    // the default place is tuning/ROBOT.toml under the current directory
    std::fs::create_dir_all(dir.join("tuning")).unwrap();
    std::fs::write(
        dir.join("tuning/baxter_right.toml"),
        cache.replace("333.0", "444.0"),
    )
    .unwrap();
    let o = run(
        &exe,
        &dir,
        &["track", "--duration", "1", "--hold", "0", "--no-plots"],
    );
    assert_eq!(kp_kv_row(&String::from_utf8_lossy(&o.stdout))[5], "444/11");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tune_writes_its_cache_where_the_user_says_and_track_reads_it() {
    let dir = fresh_dir("tune");
    let exe = copied_udq(&dir);
    let short = ["--duration", "3", "--hold", "0", "--no-plots"];
    let args: Vec<&str> = ["tune"]
        .iter()
        .chain(&short)
        .chain(&["--cache", "sub/mine.toml"])
        .copied()
        .collect();
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    run(&exe, &dir, &args);
    let text = std::fs::read_to_string(dir.join("sub/mine.toml")).unwrap();
    let cache: toml::Value = toml::from_str(&text).unwrap();
    let (kp, kv) = (
        cache["decoupled"]["kp"].as_float().unwrap(),
        cache["decoupled"]["kv"].as_float().unwrap(),
    );
    // nothing else was written: not tuning/ here, not the checkout's tuning/
    assert!(!dir.join("tuning").exists());
    let args: Vec<&str> = ["track"]
        .iter()
        .chain(&short)
        .chain(&["--cache", "sub/mine.toml"])
        .copied()
        .collect();
    let o = run(&exe, &dir, &args);
    let row = kp_kv_row(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(row[5], format!("{kp}/{kv}"), "{row:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
